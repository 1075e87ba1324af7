"""The paired seeds section: seeds grouped into methods, an ensemble paired with its own seeds only."""

import json

from aemcarl.benchmark.compare import method_of
from aemcarl.benchmark.seeds_page import BEGIN, END, seeds_table, write_seeds_section
from aemcarl.cli import main

WINS = {  # per policy, the successes of cases 0..5 at 5 humans
    "aemcarl@0": [1, 1, 0, 0, 1, 1],
    "aemcarl@1": [1, 1, 1, 0, 1, 0],
    "aemcarl@ensemble": [1, 1, 1, 1, 1, 1],
    "rgl_linear": [1, 0, 0, 0, 1, 1],
}


def _folder(tmp_path, policies=WINS, listed=None):
    folder = tmp_path / "seeds"
    folder.mkdir()
    rows = [{"cell": f"{p}|circle_crossing|5|invisible", "policy": p, "humans": 5, "case": c,
             "outcome": "success" if w else "collision"} for p, wins in policies.items() for c, w in enumerate(wins)]
    (folder / "episodes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    (folder / "suite.json").write_text(json.dumps({"cases": 6, "humans": [5],
                                                   "policies": listed or list(WINS)}))
    return folder


def test_a_seed_belongs_to_its_method_and_an_ensemble_to_none():
    assert method_of("aemcarl@2") == "aemcarl" and method_of("aemcarl@ensemble") == "aemcarl@ensemble"
    assert method_of("rgl_linear") == "rgl_linear"


def test_the_ensemble_is_paired_with_each_seed_and_their_mean_only(tmp_path):
    table = seeds_table(_folder(tmp_path))
    assert "| **aemcarl** (mean +- std) | 2 | **0.667 +- 0.000** |" in table
    assert "| aemcarl@ensemble | 1 | 1.000 (n=6) |" in table
    assert "| aemcarl@ensemble vs aemcarl@0 | +0.333 (0.5) |" in table  # 2 cases only the ensemble won
    assert "| aemcarl@ensemble vs aemcarl@1 | +0.333 (0.5) |" in table
    assert "**aemcarl@ensemble vs aemcarl** (seed means) | **+0.333**" in table
    assert "aemcarl@ensemble vs rgl_linear" not in table and "| aemcarl@0 vs rgl_linear |" in table


def test_a_policy_of_the_suite_not_played_yet_is_named_and_left_out(tmp_path):
    folder = _folder(tmp_path, {p: WINS[p] for p in ("aemcarl@0", "aemcarl@ensemble")},
                     listed=[*WINS, "sarl_paper@0"])
    table = seeds_table(folder)
    assert "| aemcarl@ensemble vs aemcarl@0 |" in table
    assert "Not played yet: aemcarl@1, rgl_linear, sarl_paper@0." in table


def test_the_section_goes_between_its_markers_and_bad_input_is_refused(tmp_path, capsys):
    page = tmp_path / "results.md"
    page.write_text(f"# Results\n\n{BEGIN}\nold\n{END}\n\n## Figures\n")
    write_seeds_section(page, _folder(tmp_path))
    text = page.read_text()
    assert "old" not in text and "## Training seeds, paired" in text and text.endswith("## Figures\n")
    assert main(["report", "seeds"]) == 2
    assert "--results takes one results folder" in capsys.readouterr().err
    assert main(["report", "seeds", "--results", str(tmp_path / "none")]) == 2
    assert "holds no episodes.jsonl" in capsys.readouterr().err
