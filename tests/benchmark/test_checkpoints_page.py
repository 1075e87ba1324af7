"""The shipped checkpoints' tables: written from the manifests, and the committed pages hold what they say."""

import shutil
from pathlib import Path

from aemcarl.benchmark.checkpoints_page import seed_command, write_checkpoint_tables
from aemcarl.cli import main

REPO = Path(__file__).resolve().parents[2]


def test_the_committed_tables_are_the_manifests(tmp_path):
    page, readme = tmp_path / "docs" / "checkpoints.md", tmp_path / "README.md"
    page.parent.mkdir()
    shutil.copy(REPO / "docs" / "checkpoints.md", page)
    shutil.copy(REPO / "README.md", readme)
    assert write_checkpoint_tables(page, readme) == [page, readme]
    assert page.read_text() == (REPO / "docs" / "checkpoints.md").read_text()
    assert readme.read_text() == (REPO / "README.md").read_text()


def test_the_report_command_writes_both_and_refuses_other_pages_flags(tmp_path, capsys, monkeypatch):
    (tmp_path / "docs").mkdir()
    shutil.copy(REPO / "docs" / "checkpoints.md", tmp_path / "docs" / "checkpoints.md")
    shutil.copy(REPO / "README.md", tmp_path / "README.md")
    monkeypatch.chdir(tmp_path)
    assert main(["report", "checkpoints"]) == 0
    assert "docs/checkpoints.md and README.md" in capsys.readouterr().out
    assert main(["report", "checkpoints", "--runs", "x"]) == 2
    assert "report checkpoints: --runs belong to other pages" in capsys.readouterr().err


def test_seeds_run_one_at_a_time_are_one_command_with_n():
    manifests = [{"command": f"aemcarl train --policy sarl --seeds {s} --out runs/x", "train": {"seed": s}}
                 for s in (0, 1)]
    assert seed_command(manifests) == "`aemcarl train --policy sarl --seeds N --out runs/x` (N = 0, 1, a run each)"


def test_an_ensembles_recording_is_a_row_paired_against_its_seeds_mean(tmp_path):
    import json

    from aemcarl.benchmark.checkpoints_page import seeds_table

    def recorded(successes: str) -> dict:
        cases = ",".join(map(str, range(len(successes))))
        return {"success_rate": successes.count("1") / len(successes), "collision_rate": successes.count("0") / 100,
                "command": "aemcarl evaluate --policy m@ensemble --preset paper --humans 20 --cases 100 --record",
                "outcomes": {"case": cases, "success": successes, "danger_steps": cases, "steps": cases}}

    (tmp_path / "m" / "seeds").mkdir(parents=True)
    for seed, successes in enumerate(("1" * 50 + "0" * 50, "1" * 60 + "0" * 40)):
        (tmp_path / "m" / "seeds" / f"m@{seed}.json").write_text(json.dumps(
            {"policy": "m", "command": f"aemcarl train --seeds {seed}", "train": {"seed": seed},
             "test_metrics_by_humans": {"20": recorded(successes)}}))
    (tmp_path / "m" / "ensemble").mkdir()
    (tmp_path / "m" / "ensemble" / "m@ensemble.json").write_text(json.dumps(
        {"policy": "m@ensemble", "ensemble_of": ["m@0", "m@1"], "test_metrics_by_humans": {"20": recorded("1" * 100)}}))
    rows = [line for line in seeds_table(tmp_path).splitlines() if line.startswith("| m@ensemble |")]
    assert rows[0].startswith("| m@ensemble | 0, 1 | success | - | - | - | 1.000; vs the seeds' mean +0.450 "
                              "(p < 0.0001), vs each seed +0.500 / +0.400 | plans with the mean value of the "
                              "seeds: `aemcarl evaluate --policy m@ensemble --preset paper --humans N --cases 100 "
                              "--record` |")
    assert rows[1].startswith("| m@ensemble | 0, 1 | collision | - | - | - | 0.000 |")
