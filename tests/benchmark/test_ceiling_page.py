"""The ceiling page: rows from the (cached) clairvoyant planner, the policies against it, a figure."""

import json

from aemcarl.benchmark.ceiling_page import (
    Setting,
    blame_section,
    case_outcomes,
    ceiling_figure,
    ceiling_page,
    ceiling_rows,
    collision_blame,
    crowdnav_section,
    kept_fault_section,
    policy_success,
    recorded_crowdnav_success,
    search_section,
    write_fault_section,
)
from aemcarl.cli import main

TINY = (Setting("5 humans", 5, None, 3), Setting("10 humans", 10, None, 3))


def test_rows_page_and_figure(tmp_path):
    rows = ceiling_rows(TINY, (0.0, 0.2), cache=tmp_path / "cache", progress=False)
    assert [(r["setting"], r["margin"]) for r in rows] == [("5 humans", 0.0), ("5 humans", 0.2), ("10 humans", 0.0),
                                                            ("10 humans", 0.2)]
    assert all(r["cases"] == 3 and 0 <= r["ceiling"] <= 1 for r in rows)
    again = ceiling_rows(TINY, (0.0, 0.2), cache=tmp_path / "cache", progress=False)
    assert all(r["computed"] == 0 for r in again)  # the second time only reads
    results = tmp_path / "bench"
    results.mkdir()
    (results / "summary.json").write_text(json.dumps({"protocol": {"preset": "paper"}, "cells": [
        {"policy": "sarl", "scenario": "circle_crossing", "recording": None, "humans": 5, "visible": False,
         "human_policy": None, "success_rate": 0.5}]}))
    success = policy_success([results])
    page = ceiling_page(rows, success)
    assert "| 5 humans | 0 | 3 |" in page and "| SARL | " in page
    ceiling_figure(rows, tmp_path / "f.png", success)
    assert (tmp_path / "f.png").stat().st_size > 1000


def test_an_unknown_page_is_a_one_line_error(capsys):
    assert main(["report", "ceilings"]) == 2
    assert "unknown report page 'ceilings'" in capsys.readouterr().err


def test_cached_only_searches_nothing(tmp_path):
    rows = ceiling_rows(TINY[:1], (0.0,), cache=tmp_path / "empty", progress=False, only_cached=True)
    assert rows[0]["ceiling"] is None and not (tmp_path / "empty").exists()
    assert "| 5 humans | 0 | 3 | not computed yet |" in ceiling_page(rows)


def test_the_blame_section_reads_who_closed_the_gap_from_each_result(tmp_path):
    """Collision and at-fault rates per policy and setting; the result with more episodes wins a tie."""
    folder = tmp_path / "robust"
    folder.mkdir()
    (folder / "summary.json").write_text(json.dumps({"protocol": {"preset": "paper"}, "cells": [
        {"policy": "orca", "scenario": "replay", "recording": "eth_univ", "humans": None, "visible": False,
         "human_policy": None, "n_episodes": 100, "collision_rate": 0.4, "collision_at_fault": 0.1},
        {"policy": "orca", "scenario": "circle_crossing", "recording": None, "humans": 5, "visible": False,
         "human_policy": "orca", "n_episodes": 100, "collision_rate": 0.5, "collision_at_fault": 0.2}]}))
    evaluated = tmp_path / "orca_5.json"
    evaluated.write_text(json.dumps({"policy": "orca", "n_episodes": 500, "collision_rate": 0.526,
                                     "collision_at_fault": 0.106, "protocol": {
                                         "time_step": 0.2, "human_policy": "orca", "scenario": "circle_crossing",
                                         "human_num": 5, "robot_visible": False}}))
    blame = collision_blame([folder, evaluated])
    assert blame[("orca", "5 humans")] == {"n": 500, "collision": 0.526, "at_fault": 0.106}
    assert blame[("orca", "replay eth_univ")]["at_fault"] == 0.1
    section = blame_section(blame)
    assert "| ORCA | 0.526 / 0.106 (20%) | 0.400 / 0.100 (25%) |" in section
    assert "5 humans: 500; replay eth_univ: 100." in section


def test_the_search_section_pairs_the_planner_with_each_policy_case_by_case(tmp_path):
    protocol = {"time_step": 0.2, "human_policy": "orca", "scenario": "circle_crossing", "human_num": 20,
                "robot_visible": False}
    for name, wins, lookahead in (("search_cv", [1, 1, 1, 1, 0], None), ("sarl_paper", [1, 0, 0, 1, 0], None),
                                  ("aemcarl_robust", [0, 0, 1, 1, 1], "constant_velocity")):
        episodes = [{"case": c, "outcome": "success" if w else "collision"} for c, w in enumerate(wins)]
        (tmp_path / f"{name}.json").write_text(json.dumps(
            {"policy": name, "protocol": {**protocol, "lookahead": lookahead}, "episodes": episodes}))
    outcomes = case_outcomes(sorted(tmp_path.glob("*.json")))
    assert outcomes[("aemcarl_robust (constant_velocity)", "20 humans")] == {0: False, 1: False, 2: True, 3: True,
                                                                             4: True}
    section = search_section(outcomes, [{"humans": 20, "decisions": 9, "p50_ms": 90.0, "p99_ms": 150.0,
                                         "period_ms": 200.0, "p99_over_period": 0.75}])
    assert "| 20 humans | SARL (paper preset) | 5 | 0.800 | 0.400 | +0.400 | 5.0e-01 |" in section
    assert "| 20 humans | AEMCARL (robust) (constant_velocity) | 5 | 0.800 | 0.600 | +0.200 |" in section
    assert "| 20 | 9 | 90.0 | 150.0 | 200 | 0.75 |" in section


def test_ceiling_flags_are_refused_by_the_reproduction_page(capsys):
    assert main(["report", "reproduction", "--latency", "x.json"]) == 2
    assert "--latency belong to `report ceiling`" in capsys.readouterr().err


def test_the_crowdnav_section_sets_its_checkpoints_against_their_own_preset():
    rows = [{"humans": 5, "ceiling": 1.0, "solvable": 500, "exhausted": 0, "mean_arrival": 9.1, "cases": 500,
             "search_core_seconds": 50.0}, {"humans": 10, "ceiling": None, "cases": 500}]
    section = crowdnav_section(rows, {5: {"sarl": 0.98}, 10: {"sarl": 0.932}})
    assert "| 5 | 1.000 | 500 | 0 | 9.10 | 0.10 |" in section and "| 10 | not computed yet |" in section
    assert "| SARL | 0.980 (0.980) |" in section
    shipped = recorded_crowdnav_success()
    assert set(shipped[5]) >= {"sarl", "lm_sarl", "lstm_rl", "cadrl"}


def _fault_folder(tmp_path, at_fault: float):
    folder = tmp_path / f"fault{at_fault}"
    folder.mkdir()
    (folder / "summary.json").write_text(json.dumps({"protocol": {"preset": "paper"}, "cells": [
        {"policy": "cadrl", "scenario": "circle_crossing", "recording": None, "humans": 20, "visible": False,
         "human_policy": None, "n_episodes": 100, "collision_rate": 0.31, "collision_at_fault": at_fault}]}))
    return folder


def test_the_fault_section_is_appended_once_replaced_after_and_kept_by_the_ceiling_page(tmp_path):
    page = tmp_path / "ceiling.md"
    page.write_text("# The ceiling\n\nrows\n")
    write_fault_section(page, [_fault_folder(tmp_path, 0.2)])
    first = page.read_text()
    assert first.startswith("# The ceiling\n\nrows\n") and "| CADRL | 0.310 / 0.200 (65%) |" in first
    write_fault_section(page, [_fault_folder(tmp_path, 0.1)])
    second = page.read_text()
    assert second.count("every policy of the paper suite") == 1 and "| CADRL | 0.310 / 0.100 (32%) |" in second
    kept = kept_fault_section(page)
    assert kept.startswith("<!-- fault table") and kept.rstrip().endswith("<!-- end fault table -->")
    assert "0.310 / 0.100" in kept and "rows" not in kept
    assert kept_fault_section(tmp_path / "absent.md") == ""


def test_the_fault_page_refuses_no_results_and_a_folder_that_is_not_one(tmp_path, capsys):
    assert main(["report", "fault"]) == 2
    assert "--results takes the results folders" in capsys.readouterr().err
    assert main(["report", "fault", "--results", str(tmp_path)]) == 2
    assert "neither a folder `aemcarl benchmark` wrote" in capsys.readouterr().err
    assert main(["report", "fault", "--results", str(_fault_folder(tmp_path, 0.2)),
                 "--out", str(tmp_path / "none.md")]) == 2
    assert "no page there" in capsys.readouterr().err
