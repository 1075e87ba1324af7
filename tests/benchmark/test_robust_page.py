"""The robust suites' sections and the deployable tables compute what they claim from their inputs."""

import json

import numpy as np

from aemcarl.benchmark import deployable_page, robust_page
from aemcarl.cli import main


def test_robust_targets_reads_every_seed_and_states_each_gap(tmp_path):
    targets = robust_page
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
    assert targets.ensemble_replay_table(tmp_path) == ""  # no ensemble played


def test_the_ensemble_on_a_recording_is_paired_with_each_seed(tmp_path):
    wins = {"0": 6, "1": 9, "2": 8}  # of 10 crossings, the first N won
    episodes = {s: [{"case": c, "outcome": "success" if c < n else "collision"} for c in range(10)]
                for s, n in wins.items()}
    seeds = {s: {"success_rate": n / 10} for s, n in wins.items()}
    (tmp_path / "aemcarl_robust-eth_univ.json").write_text(json.dumps({"seeds": seeds, "episodes": episodes}))
    ensemble = [{"case": c, "outcome": "success" if c < 10 else "collision"} for c in range(10)]
    (tmp_path / "aemcarl_robust@ensemble-eth_univ.json").write_text(json.dumps(
        {"success_rate": 1.0, "collision_rate": 0.0, "episodes": ensemble}))
    table = robust_page.ensemble_replay_table(tmp_path)
    row = next(line for line in table.splitlines() if line.startswith("| aemcarl_robust@ensemble | eth_univ |"))
    assert "| 1.000 | 0.000 | +0.233 |" in row  # against the seeds' mean 0.767
    assert "+0.400 (0.12) / +0.100 (1) / +0.200 (0.5)" in row  # exact McNemar, 4 / 1 / 2 discordant: p = 2 / 2^4, ...


def test_robust_section_merges_the_two_suites_and_shows_a_shared_cell_once():
    section = robust_page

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


def test_report_robust_targets_refuses_a_missing_replays_folder(tmp_path, capsys):
    page = tmp_path / "results.md"
    page.write_text(f"{robust_page.TARGETS_BEGIN}\nold\n{robust_page.TARGETS_END}\n")
    assert main(["report", "robust-targets", "--results", str(tmp_path / "none"), "--out", str(page)]) == 2
    assert "no folder" in capsys.readouterr().err and "old" in page.read_text()
    (tmp_path / "replays").mkdir()
    assert main(["report", "robust-targets", "--results", str(tmp_path / "replays"), "--out", str(page)]) == 0
    assert "| aemcarl_robust, circle crossing |" in page.read_text()


def test_report_deployable_reads_its_suite_from_the_folder(tmp_path, capsys):
    folder = tmp_path / "results"
    folder.mkdir()
    (folder / "suite.json").write_text(json.dumps({"name": "deployable_robust"}))
    rows = [{"cell": f"{policy}|circle_crossing|5|invisible", "policy": policy, "humans": 5, "case": c,
             "outcome": "success" if c < wins else "collision"}
            for policy, wins in (("aemcarl_robust", 9), ("aemcarl_robust_cv", 6)) for c in range(10)]
    (folder / "episodes.jsonl").write_text("\n".join(json.dumps(r) for r in rows) + "\n")
    page = tmp_path / "robot.md"
    begin, end = deployable_page.markers("deployable_robust")
    page.write_text(f"{begin}\n{end}\n")
    assert main(["report", "deployable", "--results", str(folder), "--out", str(page)]) == 0
    text = page.read_text()
    assert "| aemcarl_robust | ground truth (oracle) | 0.900 (n=10) |" in text
    assert "| aemcarl_robust vs aemcarl_robust_cv | +0.300 (0.25) |" in text  # 3 discordant cases, McNemar exact
    (folder / "suite.json").write_text(json.dumps({"name": "robust"}))
    assert main(["report", "deployable", "--results", str(folder), "--out", str(page)]) == 2
    assert "not a results folder of `aemcarl benchmark --suite deployable" in capsys.readouterr().err
