"""The table scripts of docs/results.md compute what they claim from their inputs."""

import importlib.util
import json
from pathlib import Path

import numpy as np

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _script(name: str):
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_robust_targets_reads_every_seed_and_states_each_gap(tmp_path):
    targets = _script("robust_targets")
    metrics = targets._seed_metrics()
    table = targets.circle_table()
    for seed in targets.SEEDS:
        row = next(line for line in table.splitlines() if line.startswith(f"| success, seed {seed} |"))
        assert f"{metrics[seed]['20']['success_rate']:.3f}" in row
    twenty = [metrics[s]["20"]["success_rate"] for s in targets.SEEDS]
    gap = next(line for line in table.splitlines() if line.startswith("| success: mean short by"))
    assert f"{0.93 - np.mean(twenty):.3f}" in gap
    sarl = targets._seed_metrics("sarl_robust")
    sarl_twenty = [sarl[s]["20"]["success_rate"] for s in targets.SEEDS if "20" in sarl[s]]
    versus = next(line for line in table.splitlines() if line.startswith("| aemcarl_robust mean - sarl_robust mean"))
    assert f"{np.mean(twenty) - np.mean(sarl_twenty):+.3f}" in versus  # seed means, each over its shipped seeds
    seeds = {"0": {"success_rate": 0.9}, "1": {"success_rate": 0.96}, "2": {"success_rate": 0.93}}
    (tmp_path / "aemcarl_robust-eth_univ.json").write_text(json.dumps({"seeds": seeds}))
    (tmp_path / "orca-eth_univ.json").write_text(json.dumps({"success_rate": 0.735}))
    (tmp_path / "sarl_robust-eth_univ.json").write_text(json.dumps({"seeds": {"0": {"success_rate": 0.2},
                                                                               "1": {"success_rate": 0.4}}}))
    replay = targets.replay_table(tmp_path).splitlines()
    eth = next(line for line in replay if line.startswith("| eth_univ |"))
    assert "0.930 +- 0.030" in eth and "| 0.020 |" in eth and "+0.195" in eth  # mean, short by, mean - ORCA
    assert "| 0.300 +- 0.141 |" in eth  # sarl_robust over its seeds
    assert next(line for line in replay if line.startswith("| ucy_zara01 |")).count("-") >= 9  # not played yet


def test_replay_failures_classifies_every_collision():
    failures = _script("replay_failures")
    speeds = failures.speed_percentiles("ucy_zara01")
    assert 0 < speeds["p10"] < speeds["p50"] < speeds["p90"] and 0 <= speeds["above_1_m_s"] <= 1
    row = failures.collisions("linear", "ucy_zara01", 6)  # walking straight: some crossings end in a collision
    kinds = row["collisions"]
    assert row["cases"] == 6 and row["collision_rate"] > 0
    assert kinds["entered_within_1s"] + kinds["present_1s_before"] == round(row["collision_rate"] * 6)
    assert 0 <= kinds["faster_than_robot"] <= round(row["collision_rate"] * 6)
    json.dumps(row)  # --json writes the rows as they are


def test_robust_section_merges_the_two_suites_and_shows_a_shared_cell_once():
    section = _script("robust_section")

    def row(policy, scenario, humans, human_policy="orca", recording=None, success=0.5):
        return {"policy": policy, "scenario": scenario, "recording": recording, "humans": humans,
                "human_policy": human_policy, "success_rate": success, "collision_rate": 0.25, "freezing_rate": 0.0}

    sweep = {"cells": [row("orca", "circle_crossing", n) for n in (5, 20, 30)]
             + [row("orca", "replay", None, None, "eth_univ", 0.7)]}
    kinds = {"cells": [row("orca", "circle_crossing", 20), row("orca", "lively", 20, "social_force", success=0.1)]}
    cells = section.merged([sweep, kinds])["cells"]
    assert len(cells) == 5  # the 20-human ORCA circle of both suites once
    text = section.section({"cells": cells})
    assert "### circle_crossing, orca humans" in text and "### kinds of crowd, 20 humans" in text
    assert "| lively, social_force |" in text
    assert "0.10 (0.25, 0.00)" in text and "eth_univ" in text
