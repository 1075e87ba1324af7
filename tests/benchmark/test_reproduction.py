"""The reproduction page's verdicts: seeds counted, paired tests on the shared cases, claims held or not."""

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aemcarl.benchmark.reproduction import (
    CLAIMS,
    RESAMPLES,
    Claim,
    SeedResult,
    reproduction_page,
    seed_difference,
    seed_mean_difference,
    verdict,
)
from aemcarl.benchmark.suite import load_suite
from aemcarl.cli import main
from aemcarl.errors import ConfigError


def _successes(rate: float, count: int, cases: int = 200, shift: int = 0) -> list[dict[int, bool]]:
    return [{c: (c + 7 * s + shift) % 100 < 100 * rate for c in range(cases)} for s in range(count)]


def _seeds(rate: float, count: int, cases: int = 200, shift: int = 0) -> list[SeedResult]:
    return [SeedResult.from_cases({c: (ok, 0, 1) for c, ok in seed.items()})
            for seed in _successes(rate, count, cases, shift)]


def test_a_claim_is_reproduced_only_with_three_seeds_and_a_significant_paired_win():
    strong = {"aemcarl": {20: _seeds(0.8, 3)}, "sarl": {20: _seeds(0.5, 3)}}
    claim = Claim("beats SARL", "aemcarl", ("sarl",), target=0.74, crowds=(20,))
    assert verdict(claim, strong)[0] == "reproduced"
    weak = {"aemcarl": {20: _seeds(0.5, 3)}, "sarl": {20: _seeds(0.8, 3)}}
    result, findings, gaps, split = verdict(claim, weak)
    assert result == "not reproduced" and not gaps
    assert split == "against it: the paper's 0.74 at 20 humans, sarl at 20 humans"
    assert any(f.row == "aemcarl - sarl" and f.humans == 20 and f.cell.startswith("-0.300 (p ") for f in findings)
    assert verdict(claim, {"aemcarl": {20: _seeds(0.8, 1)}})[0] == "not testable here yet"
    assert verdict(claim, {"aemcarl": {20: _seeds(0.8, 3)}, "sarl": {20: _seeds(0.5, 1)}})[0] == "not testable here yet"
    lucky = {"aemcarl": {20: _seeds(0.8, 3)}, "sarl": {20: _seeds(0.95, 1)}}  # a significant loss to one seed
    assert verdict(Claim("beats SARL", "aemcarl", ("sarl",), crowds=(20,)), lucky)[0] == "not testable here yet"
    mixed = {"aemcarl": {5: _seeds(0.5, 3), 20: _seeds(0.8, 3)}, "sarl": {5: _seeds(0.8, 3), 20: _seeds(0.5, 3)}}
    result, _, _, split = verdict(Claim("beats SARL", "aemcarl", ("sarl",), crowds=(5, 20)), mixed)
    assert result == "not reproduced" and split == "against it: sarl at 5 humans; for it: sarl at 20 humans"
    tied = {"aemcarl": {5: _seeds(0.6, 3), 20: _seeds(0.8, 3)},
            "sarl": {5: _seeds(0.6, 3, shift=1), 20: _seeds(0.5, 3)}}
    result, _, _, split = verdict(Claim("beats SARL", "aemcarl", ("sarl",), crowds=(5, 20)), tied)
    assert result == "not shown (within the noise)"
    assert split == "for it: sarl at 20 humans; within the noise: sarl at 5 humans"
    diff, p = seed_mean_difference(_successes(0.6, 3), _successes(0.6, 3, shift=1))  # {case: success} alone
    assert abs(diff) < 0.02 and p > 0.05
    assert seed_mean_difference(_seeds(0.6, 3), _seeds(0.6, 3, shift=1)) == (diff, p)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.lists(st.booleans(), min_size=4, max_size=4), min_size=1, max_size=3),
       st.lists(st.lists(st.booleans(), min_size=4, max_size=4), min_size=1, max_size=3))
def test_the_difference_alone_is_the_paired_tests_difference(a, b):
    """`seed_difference` skips the bootstrap, not the pairing: the same number `seed_mean_difference` reports."""
    mine, theirs = ([dict(enumerate(seed)) for seed in side] for side in (a, b))
    assert seed_difference(mine, theirs) == seed_mean_difference(mine, theirs)[0]
    assert seed_difference(mine, [{0: True}]) is None  # fewer than two shared cases: nothing to pair


def test_the_page_from_a_results_folder(tmp_path):
    folder = tmp_path / "results"
    folder.mkdir()
    rows = [{"cell": f"{policy}|circle_crossing|{humans}|invisible", "policy": policy, "humans": humans, "case": c,
             "outcome": "success" if ok else "collision", "steps": 50, "danger_steps": 0 if ok else 10,
             "time": 10.0 + c % 2 if ok else 4.0}
            for policy, rate in (("aemcarl@0", 0.9), ("aemcarl@1", 0.8), ("aemcarl@2", 0.85), ("orca", 0.4))
            for humans in (5, 20) for c, ok in _successes(rate, 1, 100)[0].items()]
    (folder / "episodes.jsonl").write_text("\n".join(json.dumps(r) for r in rows) + "\n")
    page = reproduction_page(folder, [], tmp_path / "figures", "aemcarl report reproduction")
    orca_times = [10.0 + c % 2 for c, ok in _successes(0.4, 1, 100)[0].items() if ok]  # successes' times only
    assert f"| ORCA | 0.43 / 0.57 / 10.93 | 0.400 / 0.600 / {sum(orca_times) / len(orca_times):.2f} | 0.400 |" in page
    assert "0.850 +- 0.050 (0.900 / 0.800 / 0.850)" in page and page.count("Verdict:") == len(CLAIMS) + 1
    assert "| ORCA | 1 | 0.120 | - | - | 0.120 |" in page  # its danger: 10 of 50 steps in each of its 60 failures
    assert {p.name for p in (tmp_path / "figures").iterdir()} >= {"reproduction_crowds.png",
                                                                  "reproduction_ablations.png"}
    assert main(["report", "reproduction", "--results", str(tmp_path), "--out", str(tmp_path / "r.md")]) == 2
    assert main(["report", "reproduction", "--out", str(tmp_path / "s.md")]) == 0  # the shipped recorded rates
    assert "aemcarl_gru1" in (tmp_path / "s.md").read_text() or "GRU" in (tmp_path / "s.md").read_text()


def test_the_reproduction_suite_ships():
    suite = load_suite("reproduction")
    names = {p.name for p in suite.policies}
    assert suite.cases == 500 and {"aemcarl@2", "sarl_paper@2"} <= names
    ablations = ("aemcarl_gru1", "aemcarl_gru2", "aemcarl_gru3", "aemcarl_vanilla")
    assert {f"{a}@{s}" for a in ablations for s in range(3)} <= names  # the ablations' verdicts take three seeds


def test_unsettled_comparisons_are_merged_over_crowd_sizes_and_subjects():
    claim = Claim("beats the fixed depths", "aemcarl", ("gru1", "gru2"), crowds=(5, 20))
    data = {"aemcarl": {h: _seeds(0.9, 3) for h in (5, 20)}, "gru1": {h: _seeds(0.7, 1) for h in (5, 20)},
            "gru2": {5: _seeds(0.7, 1)}}
    result, findings, gaps, _ = verdict(claim, data)
    assert result == "not testable here yet"
    assert gaps == ["gru1 has 1 of 3 seeds at 5, 20 humans", "gru2 has 1 of 3 seeds at 5 humans",
                    "gru2 not measured at 20 humans"]
    assert findings[0].cell == f"+0.200 (p < {1 / RESAMPLES:g})"  # no resample reverses it
    cells = {(f.row, f.humans) for f in findings}
    assert cells == {("aemcarl - gru1", 5), ("aemcarl - gru2", 5), ("aemcarl - gru1", 20)}
    page = reproduction_page(None, [], None, "aemcarl report reproduction")
    assert "| aemcarl - aemcarl_gru1 |" in page
    seed_gaps = [line for line in page.splitlines() if line.startswith("- why: ") and " of 3 seeds at " in line]
    for ablation in ("aemcarl_gru1", "aemcarl_gru2", "aemcarl_gru3"):  # whatever the shipped seeds: one line each
        assert sum(f"{ablation}," in line or f"{ablation} ha" in line for line in seed_gaps) <= 1


def _danger(rate: float, count: int, cases: int = 200, shift: int = 0) -> list:
    """Seeds whose every case takes 100 steps, `rate` x 100 of them in danger, give or take a few per case."""
    return [SeedResult.from_cases({c: (True, int(100 * rate) + (c + s + shift) % 5 - 2, 100) for c in range(cases)})
            for s in range(count)]


def test_a_danger_claim_holds_where_the_method_is_lower_and_is_pooled_over_steps():
    claim = Claim("lowest danger", "aemcarl", ("sarl",), crowds=(20,), metric="danger_frequency")
    assert verdict(claim, {"aemcarl": {20: _danger(0.1, 3)}, "sarl": {20: _danger(0.2, 3)}})[0] == "reproduced"
    result, findings, _, _ = verdict(claim, {"aemcarl": {20: _danger(0.3, 3)}, "sarl": {20: _danger(0.2, 3)}})
    assert result == "not reproduced" and findings[0].cell.startswith("+0.100")
    # pooled, as the paper defines it: a long episode weighs more than a short one
    seed = SeedResult.from_cases({0: (True, 10, 100), 1: (False, 9, 10)})
    assert seed.rates["danger_frequency"] == 19 / 110 and seed.rates["success_rate"] == 0.5


def test_a_recorded_evaluation_keeps_its_per_case_outcomes_and_pairs(tmp_path):
    import shutil

    from aemcarl.policies.loading import shipped_checkpoint

    weights = tmp_path / "sarl.pt"
    shutil.copy(shipped_checkpoint("sarl"), weights)
    shutil.copy(shipped_checkpoint("sarl").with_suffix(".json"), weights.with_suffix(".json"))
    assert main(["evaluate", "--policy", "sarl", "--checkpoint", str(weights), "--preset", "paper", "--humans", "10",
                 "--cases", "6", "--workers", "1", "--no-progress", "--record"]) == 0
    recorded = json.loads(weights.with_suffix(".json").read_text())["test_metrics_by_humans"]["10"]
    outcomes = recorded["outcomes"]
    assert outcomes["case"] == "0,1,2,3,4,5" and len(outcomes["success"]) == len(outcomes["steps"].split(",")) == 6
    seed = SeedResult.from_recorded(recorded)  # the rates it computes are the ones recorded
    assert seed.rates["success_rate"] == recorded["success_rate"]
    assert abs(seed.rates["danger_frequency"] - recorded["danger_frequency"]) < 1e-12
    assert seed_mean_difference([seed], [seed]) == (0.0, 1.0)  # paired: the same cases, no difference
    rates_only = SeedResult.from_recorded({k: v for k, v in recorded.items() if k != "outcomes"})
    assert rates_only.cases is None and seed_mean_difference([rates_only], [seed]) is None


def _study_run(folder, reward: dict, success: float, seed: int = 0, policy: str = "aemcarl", cases: int = 100):
    """A training run folder of the reward study, its best.json holding a recorded evaluation at 20 humans."""
    folder.mkdir(parents=True)
    overrides = {"reward": {"kind": "adaptive", **reward}} if reward else {}
    flags = "".join(f" --{key.replace('_', '-')} {value}" for key, value in reward.items())
    command = (f"aemcarl train --policy {policy} --preset paper --seeds {seed} --out {folder.parent}{flags} "
               "--episodes 2000")
    (folder / "config.json").write_text(json.dumps({"train": {"policy": policy, "seed": seed,
                                                              "sim_overrides": overrides}, "command": command}))
    wins = _successes(success, 1, cases, shift=seed)[0]
    outcomes = {"case": ",".join(map(str, range(cases))),
                "success": "".join("1" if wins[c] else "0" for c in range(cases)),
                "danger_steps": ",".join(["0"] * cases), "steps": ",".join(["50"] * cases)}
    (folder / "best.json").write_text(json.dumps({"test_metrics_by_humans": {"20": {
        "success_rate": sum(wins.values()) / cases, "danger_frequency": 0.0, "outcomes": outcomes}}}))


def test_the_reward_study_reads_one_parameter_per_run_and_pairs_the_extreme_values(tmp_path, capsys):
    from aemcarl.benchmark.reproduction import study_commands, study_points, study_verdict

    for seed in range(3):
        _study_run(tmp_path / f"default/seed{seed}", {}, 0.5, seed)
        for parameter, low, high in (("dt_agent", 0.2, 0.8), ("dt_obstacle", 0.25, 1.0), ("beta", 1.0, 4.0)):
            _study_run(tmp_path / f"{parameter}_low/seed{seed}", {parameter: low}, 0.3, seed)
            _study_run(tmp_path / f"{parameter}_high/seed{seed}", {parameter: high}, 0.8, seed)
    runs = sorted(p for p in tmp_path.iterdir())
    points, missing = study_points(runs)
    assert study_commands(runs) == ["aemcarl train --policy aemcarl --preset paper --episodes 2000"]  # one command
    assert not missing and len(points[("beta", 2.0)]) == 3  # the default run is every parameter's default point
    assert len(points[("sigma_xy", 2.0)]) == 3 and ("sigma_xy", 1.0) not in points
    result, evidence = study_verdict(points, missing)
    assert result == "reproduced" and any(e.startswith("beta 4 - 1: +0.500 (paired") for e in evidence)
    assert any(e.endswith("seed by seed 0: +0.500, 1: +0.500, 2: +0.500") for e in evidence)  # seed s against s
    page = reproduction_page(None, [], None, "aemcarl report reproduction", runs)
    assert "| dt_agent | 0.8 | 3 | 0.800 +- 0.000 (0.800 / 0.800 / 0.800) |" in page
    # one seed at a value: not testable; a run that changes two parameters is refused
    (tmp_path / "one").mkdir()
    _study_run(tmp_path / "one/seed0", {"beta": 8.0}, 0.9)
    assert study_verdict(*study_points([*runs, tmp_path / "one"]))[0] == "not testable here yet"
    (tmp_path / "worse").mkdir()  # a significant loss of one seed settles nothing either
    _study_run(tmp_path / "worse/seed0", {"beta": 8.0}, 0.05)
    assert study_verdict(*study_points([*runs, tmp_path / "worse"]))[0] == "not testable here yet"
    (tmp_path / "split").mkdir()  # seeds that disagree: significant over the cases, yet not shown
    for seed, success in enumerate((0.3, 0.3, 0.75)):
        _study_run(tmp_path / f"split/seed{seed}", {"beta": 8.0}, success, seed)
    split = study_verdict(*study_points([*runs, tmp_path / "split"]))
    assert split[0] == "not shown (within the noise)"
    assert any(e.startswith("beta 8 - 1: +0.150 (paired, p = 0") and e.endswith("0: +0.000, 1: +0.000, 2: +0.450")
               for e in split[1])
    with pytest.raises(ConfigError, match="seed 0 of this point is given twice"):  # a folder and its seed's run
        study_points([*runs, tmp_path / "default/seed0"])
    _study_run(tmp_path / "two", {"beta": 3.0, "dt_agent": 0.3}, 0.5)
    assert main(["report", "reproduction", "--study", str(tmp_path / "two"), "--out", str(tmp_path / "r.md")]) == 2
    assert "at most one of dt_agent" in capsys.readouterr().err
    assert main(["report", "ceiling", "--study", str(tmp_path / "two"), "--out", str(tmp_path / "c.md")]) == 2
    assert "report ceiling: --study belong to `report reproduction`" in capsys.readouterr().err


def test_the_page_without_a_study_names_the_runs_it_needs():
    page = reproduction_page(None, [], None, "aemcarl report reproduction")
    assert "basically proportional" in page and "--study RUN..." in page and "--dt-agent T" in page


def test_case_outcomes_read_back_in_both_their_forms():
    from aemcarl.evaluate.metrics import read_case_outcomes

    compact = {"case": "3,4", "success": "10", "danger_steps": "2,0", "steps": "40,61"}
    lists = {"case": [3, 4], "success": "10", "danger_steps": [2, 0], "steps": [40, 61]}
    assert read_case_outcomes(compact) == read_case_outcomes(lists) == {3: (True, 2, 40), 4: (False, 0, 61)}


def test_the_paper_budget_is_paired_against_the_same_budget_and_the_default_one():
    from aemcarl.benchmark.reproduction import budget_table

    data = {"aemcarl_full": {20: _seeds(0.8, 1)}, "sarl_full": {20: _seeds(0.5, 1)},
            "aemcarl": {20: _seeds(0.8, 3, shift=3)}}
    table = budget_table(data)
    assert table[0] == "| success: A - B | 5 humans | 10 humans | 15 humans | 20 humans |"
    success = table[: table.index("")]  # the success table; the frequency in danger's follows
    assert table[len(success) + 1].startswith("| frequency in danger: A - B |")
    rows = {line.split(" | ")[0]: line for line in success if line.startswith(("| aemcarl_full", "| sarl_full"))}
    assert rows["| aemcarl_full - sarl_full"].endswith("| - | - | - | +0.300 (p < 0.0001) |")
    assert "| aemcarl_full - aemcarl | - | - | - | +0.000 (p = " in rows["| aemcarl_full - aemcarl"]
    assert "| sarl_full" not in rows  # sarl_paper unmeasured: no row
    assert budget_table({"aemcarl": {20: _seeds(0.8, 3)}}) == []


def test_the_budget_is_chosen_on_dense_crowds_for_both_methods_or_not_at_all():
    from aemcarl.benchmark.reproduction import chosen_budget

    def data(full: float, default: float) -> dict:
        seeds = {"aemcarl_full": (full, 1), "sarl_full": (full, 1), "aemcarl": (default, 3), "sarl_paper": (default, 3)}
        return {name: {h: _seeds(rate, count) for h in (15, 20)} for name, (rate, count) in seeds.items()}

    assert chosen_budget(data(0.4, 0.7)).startswith("**The budget chosen: the default (30,000 gradient steps).**")
    assert "aemcarl_full - aemcarl -0.300 at 15" in chosen_budget(data(0.4, 0.7))
    assert chosen_budget(data(0.9, 0.6)).startswith("**The budget chosen: the paper's.**")
    mixed = data(0.4, 0.7) | {"sarl_full": {h: _seeds(0.9, 1) for h in (15, 20)}}
    assert chosen_budget(mixed).startswith("**No budget is chosen by these runs**")
    assert chosen_budget({"aemcarl_full": {20: _seeds(0.4, 1)}}) is None  # not all measured yet


def test_orca_is_played_on_the_suites_cases_when_no_results_folder_is_given():
    from aemcarl.benchmark.reproduction import planner_rates, seed_rates
    from aemcarl.evaluate.runner import run_episodes
    from aemcarl.policies.loading import load_policy

    suite = load_suite("reproduction")
    played = planner_rates(cases=30)["orca"]
    assert tuple(sorted(played)) == tuple(suite.humans) and all(len(seeds) == 1 for seeds in played.values())
    cell = next(c for c in suite.cells() if c.policy == "orca" and c.humans == 10)
    cfg = cell.sim_config(suite.preset)
    records, _ = run_episodes(load_policy("orca", cfg)[0], cfg, "test", range(30), batch_size=1)
    assert played[10][0].cases == {r.case: (r.outcome == "success", r.danger_steps, r.steps) for r in records}
    page = reproduction_page(None, [], None, "aemcarl report reproduction", planner_cases=30)
    cfg5 = next(c for c in suite.cells() if c.policy == "orca" and c.humans == 5).sim_config(suite.preset)
    records, _ = run_episodes(load_policy("orca", cfg5)[0], cfg5, "test", range(30))
    collision = sum(r.outcome == "collision" for r in records) / 30
    seconds = [r.time for r in records if r.outcome == "success"]
    assert (f"| ORCA | 0.43 / 0.57 / 10.93 | {seed_rates(played[5])[0]:.3f} / {collision:.3f} / "
            f"{sum(seconds) / len(seconds):.2f} | {seed_rates(played[5])[0]:.3f} |") in page
    assert f"| ORCA | 1 | {seed_rates(played[5])[0]:.3f} |" in page  # in the crowd-size table too


def test_a_recording_under_another_protocol_is_left_out_and_named(tmp_path):
    from aemcarl.benchmark.reproduction import off_protocol_notes, recorded_rates, suite_protocol

    paper = suite_protocol(20)
    assert paper["time_step"] == 0.2 and paper["outcome_order"] == "collision_first" and not paper["robot_visible"]
    crowdnav = {**paper, "time_step": 0.25, "time_limit": 25.0, "outcome_order": "timeout_first"}
    for name, protocol in (("lstm_rl_paper", crowdnav), ("rgl_linear", paper), ("lm_sarl_linear", None)):
        (tmp_path / name).mkdir()
        recorded = {"success_rate": 0.5, "danger_frequency": 0.1}
        if protocol is not None:  # an older recording without a protocol counts as the page's
            recorded["protocol"] = protocol
        (tmp_path / name / f"{name}.json").write_text(json.dumps({"test_metrics_by_humans": {"20": recorded}}))
    assert sorted(recorded_rates(tmp_path)) == ["lm_sarl_linear", "rgl_linear"]
    assert off_protocol_notes(tmp_path) == ["lstm_rl_paper at 20 humans (time_step 0.25 instead of 0.2, time_limit "
                                            "25.0 instead of 20.0, outcome_order timeout_first instead of "
                                            "collision_first)"]


def test_the_seed_ensembles_are_paired_with_each_other_and_with_their_own_seeds(tmp_path):
    from aemcarl.benchmark.reproduction import _ensemble_section

    def recorded(wins: int, cases: int = 100) -> dict:
        ids = ",".join(map(str, range(cases)))
        return {"success_rate": wins / cases, "outcomes": {"case": ids, "success": "1" * wins + "0" * (cases - wins),
                                                          "danger_steps": ",".join("0" * cases), "steps": ids}}

    for name, wins in (("aemcarl", 90), ("sarl_paper", 80)):
        (tmp_path / name / "ensemble").mkdir(parents=True)
        (tmp_path / name / "ensemble" / f"{name}@ensemble.json").write_text(json.dumps(
            {"policy": f"{name}@ensemble", "test_metrics_by_humans": {"20": recorded(wins)}}))
    seeds = {"aemcarl": {20: [SeedResult.from_recorded(recorded(w)) for w in (60, 70, 80)]},
             "sarl_paper": {20: [SeedResult.from_recorded(recorded(w)) for w in (75, 80, 85)]}}
    lines = _ensemble_section(seeds, checkpoints=tmp_path)
    row = next(line for line in lines if line.startswith("| 20 |"))
    assert row.startswith("| 20 | 0.900 | 0.800 | +0.100 (p < 0.0001) | +0.200 (p < 0.0001) | +0.000 (p = ")
    assert not any(line.startswith("| 5 |") for line in lines)  # a crowd without both ensembles is left out
    assert any(line.startswith("Claim 1 asked of the ensembles: at 20 humans the AEMCARL ensemble's 0.900 is above "
                               "the paper's 0.74, and aemcarl - sarl_paper ensembles is +0.100") for line in lines)
    (tmp_path / "sarl_paper" / "ensemble" / "sarl_paper@ensemble.json").unlink()
    assert _ensemble_section(seeds, checkpoints=tmp_path) == []  # one ensemble alone: no section


def test_the_one_step_note_stands_only_where_no_adaptive_token_halted_after_one_step():
    from aemcarl.benchmark.reproduction import _one_step_note

    def seed(one: float) -> SeedResult:
        return SeedResult({"success_rate": 1.0}, gru_usage={"1": one, "2": 0.5 - one, "3": 0.5})

    never = {"aemcarl": {5: [seed(0.0)] * 3}, "aemcarl_vanilla": {20: [seed(0.0)]}}
    note = _one_step_note(never)
    assert "in any of their 4 recordings" in note[0] and "1 - eps = 0.95" in note[0]
    assert _one_step_note({**never, "aemcarl_vanilla": {20: [seed(0.01)]}}) == []  # one token did
    assert _one_step_note({}) == []  # nothing recorded, nothing claimed
