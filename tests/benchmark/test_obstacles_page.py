"""The obstacles section: seed means, wall hits and the targets judged from a suite's records."""

import json
from pathlib import Path

import pytest

from aemcarl.benchmark.obstacles_page import (
    BEGIN,
    END,
    cells,
    figure_rows,
    obstacles_section,
    success_figure,
    write_obstacles_section,
)
from aemcarl.benchmark.report import label
from aemcarl.errors import ConfigError

SCENES = ("corridor", "doorway")


def _folder(tmp_path: Path, success: dict[str, dict[tuple[str, int], list[bool]]], walls: int = 0,
            weights: dict[str, str] | None = None) -> Path:
    """A results folder whose episodes give each policy these outcomes per (scene, humans); `walls` wall hits.

    `weights`: the fingerprint each policy's episodes carry (None, a scripted policy's, where not given).
    """
    rows, episodes = [], []
    for policy, by_cell in success.items():
        for (scene, humans), outcomes in by_cell.items():
            n = len(outcomes)
            hits = walls if policy.startswith("aemcarl_obstacles") else 0
            rate = sum(outcomes) / n
            rows.append({"policy": policy, "scenario": scene, "humans": humans, "recording": None, "visible": False,
                         "n_episodes": n, "success_rate": rate, "success_rate_ci": [rate, rate],
                         "collision_rate": 1 - rate,
                         "collision_obstacle_rate": hits / n})
            episodes += [{"cell": f"{policy}|{scene}|{humans}|invisible", "policy": policy, "scenario": scene,
                          "humans": humans, "case": case, "weights": (weights or {}).get(policy),
                          "outcome": "success" if ok else "collision"} for case, ok in enumerate(outcomes)]
    (tmp_path / "summary.json").write_text(json.dumps({"cells": rows}))
    (tmp_path / "episodes.jsonl").write_text("\n".join(json.dumps(e) for e in episodes) + "\n")
    return tmp_path


def _outcomes(successes: int, n: int = 20) -> list[bool]:
    return [True] * successes + [False] * (n - successes)


def test_seed_mean_row_and_spread(tmp_path):
    folder = _folder(tmp_path, {"aemcarl_obstacles@0": {("corridor", 10): _outcomes(20)},
                                "aemcarl_obstacles@1": {("corridor", 10): _outcomes(18)},
                                "orca": {("corridor", 10): _outcomes(8)}})
    table = cells(json.loads((folder / "summary.json").read_text())["cells"])
    mean = table[("aemcarl_obstacles", "corridor", 10)]
    assert mean.success == pytest.approx(0.95) and mean.spread == pytest.approx(0.05)
    assert table[("aemcarl_obstacles@0", "corridor", 10)].spread is None


def test_one_seed_shipped_so_far_is_its_policy_row_without_a_spread(tmp_path):
    folder = _folder(tmp_path, {"aemcarl_obstacles@0": {("corridor", 10): _outcomes(17)},
                                "orca": {("corridor", 10): _outcomes(8)}})
    table = cells(json.loads((folder / "summary.json").read_text())["cells"])
    assert table[("aemcarl_obstacles", "corridor", 10)] == table[("aemcarl_obstacles@0", "corridor", 10)]
    assert "success >= 0.95, corridor, 10 humans | 0.850 (0.15, 0.00) | short by 0.100" in obstacles_section(folder)


def test_targets_judged_on_the_seed_mean(tmp_path):
    cell_outcomes = {(scene, n): _outcomes(19 if n == 10 else 17) for scene in SCENES for n in (10, 20)}
    folder = _folder(tmp_path, {"aemcarl_obstacles@0": cell_outcomes, "aemcarl_obstacles@1": cell_outcomes,
                                "orca": {key: _outcomes(5) for key in cell_outcomes}})
    text = obstacles_section(folder)
    assert "| success >= 0.95, corridor, 10 humans | 0.950 +- 0.00 (0.05, 0.00) | met |" in text
    assert "| success >= 0.90, doorway, 20 humans | 0.850 +- 0.00 (0.15, 0.00) | short by 0.050 |" in text
    assert "4 of 4 cells above" in text and "| met |" in text.split("above ORCA")[1].splitlines()[0]
    # paired case by case with ORCA: at 20 humans 12 cases only the network wins, none only ORCA (2 * 0.5^12)
    assert "largest paired p 0.00049" in text


def test_wall_hits_and_a_cell_below_orca_fail_their_targets(tmp_path):
    folder = _folder(tmp_path, {"aemcarl_obstacles": {("corridor", 10): _outcomes(6), ("doorway", 10): _outcomes(20)},
                                "orca": {("corridor", 10): _outcomes(8), ("doorway", 10): _outcomes(4)}}, walls=1)
    text = obstacles_section(folder)
    assert "1 of 2 cells above (not: corridor 10)" in text
    assert "at most 0.050 (corridor, 10 humans) | not met |" in text
    assert "| success >= 0.90, corridor, 20 humans | not played | - |" in text


def test_section_written_between_markers_and_kept_on_rewrite(tmp_path):
    (tmp_path / "results").mkdir()
    folder = _folder(tmp_path / "results", {"orca": {("doorway", 5): _outcomes(3)}})
    page = tmp_path / "results.md"
    page.write_text("# Results\n\n## Tables\n\n## Figures\n\n![x](x.png)\n")
    write_obstacles_section(page, folder)
    write_obstacles_section(page, folder)  # a second run replaces the section, it does not add one
    text = page.read_text()
    assert text.count(BEGIN) == 1 and text.count(END) == 1
    assert text.index(BEGIN) < text.index("## Figures") and "| ORCA | - | 0.150 (0.85, 0.00) |" not in text
    assert "| ORCA | 0.150 (0.85, 0.00) |" in text
    assert "success_vs_humans.png" not in text  # one crowd size: no line to draw


def test_the_figure_draws_a_seeded_policy_once_at_its_mean_with_its_seeds_range(tmp_path):
    by_seed = {"aemcarl_obstacles@0": (20, 10), "aemcarl_obstacles@1": (16, 12), "orca": (8, 2)}
    folder = _folder(tmp_path, {name: {("corridor", 10): _outcomes(at_10), ("corridor", 20): _outcomes(at_20)}
                                for name, (at_10, at_20) in by_seed.items()})
    rows = json.loads((folder / "summary.json").read_text())["cells"]
    drawn = figure_rows(rows, {("corridor", 10): 1.0})
    assert sorted(r["policy"] for r in drawn) == ["aemcarl_obstacles"] * 2 + ["orca"] * 2
    mean = next(r for r in drawn if r["policy"] == "aemcarl_obstacles" and r["humans"] == 10)
    assert mean["success_rate"] == pytest.approx(0.9) and mean["success_rate_ci"] == [0.8, 1.0]
    assert mean["ceiling"] == 1.0 and all("ceiling" not in r for r in drawn if r["humans"] == 20)
    assert success_figure(rows, {("corridor", 10): 1.0}, tmp_path / "f.png").stat().st_size > 0
    page = tmp_path / "results.md"
    page.write_text("# Results\n")
    assert "](figures/obstacles/success_vs_humans.png)" in write_obstacles_section(page, folder).read_text()
    assert (tmp_path / "figures" / "obstacles" / "success_vs_humans.png").stat().st_size > 0


def test_policies_played_under_older_wall_rules_are_named(tmp_path):
    from aemcarl.policies.base import WALL_RULES

    played = ("sarl_obstacles", "aemcarl_obstacles@0", "orca")
    folder = _folder(tmp_path, {name: {("corridor", 10): _outcomes(10)} for name in played},
                     weights={"sarl_obstacles": "0123456789ab",
                              "aemcarl_obstacles@0": f"ba9876543210+walls{WALL_RULES}"})
    text = obstacles_section(folder).replace(label("sarl_obstacles"), "SARL (obstacles)")
    line = next(line for line in text.splitlines() if line.startswith("Played under older wall rules"))
    assert line.endswith(": SARL (obstacles).")
    with open(folder / "episodes.jsonl", "a") as log:  # the default name, no longer played (its seeds are): not listed
        log.write(json.dumps({"cell": "aemcarl_obstacles|corridor|10|invisible", "policy": "aemcarl_obstacles",
                              "scenario": "corridor", "humans": 10, "case": 0, "outcome": "success",
                              "weights": "0123456789ab"}) + "\n")
    line = next(line for line in obstacles_section(folder).splitlines() if line.startswith("Played under older"))
    assert line.endswith(f": {label('sarl_obstacles')}.")
    (tmp_path / "fresh").mkdir()
    fresh = _folder(tmp_path / "fresh", {"orca": {("corridor", 10): _outcomes(10)}})
    assert "older wall rules" not in obstacles_section(fresh)


def test_bad_folder_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="no summary.json"):
        obstacles_section(tmp_path)


def test_a_cell_still_being_played_says_how_far_and_its_verdicts_are_so_far(tmp_path):
    folder = _folder(tmp_path, {"sarl_obstacles": {("corridor", 10): _outcomes(10, n=12)},
                                "orca": {("corridor", 10): _outcomes(8)}})
    text = obstacles_section(folder)
    assert "| SARL (obstacles) | 0.833 (0.17, 0.00; 12 of 20 played) |" in text.replace(
        label("sarl_obstacles"), "SARL (obstacles)")
    assert "short by 0.117 (the cell is still being played)" in text
    assert "| so far met |" in text and "| ORCA | 0.400 (0.60, 0.00) |" in text


def test_the_suite_policies_not_played_yet_are_named(tmp_path):
    folder = _folder(tmp_path, {"orca": {("corridor", 10): _outcomes(5)},
                                "aemcarl_obstacles@0": {("corridor", 10): _outcomes(18)}})
    assert "not played in this folder yet" not in obstacles_section(folder)  # no suite.json: nothing to compare
    (folder / "suite.json").write_text(json.dumps({"policies": ["orca", "search_cv", "aemcarl_obstacles@0",
                                                                "aemcarl_robust"]}))
    text = obstacles_section(folder)
    assert f"not played in this folder yet (`aemcarl benchmark --suite obstacles --only NAME` plays one): " \
        f"{label('search_cv')}, {label('aemcarl_robust')}." in text
