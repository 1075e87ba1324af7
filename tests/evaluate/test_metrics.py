import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from aemcarl.evaluate.metrics import EpisodeRecord, summarize, wilson_interval


def rec(outcome, time, steps, ret, sep, length, danger, intrusion=0, jerk=0.0):
    return EpisodeRecord(0, 0, outcome, time, steps, ret, sep, length, danger, intrusion, jerk)


def test_summary_on_hand_built_records():
    records = [
        rec("success", 10.0, 40, 0.5, 0.3, 9.0, 0, 2),
        rec("success", 12.0, 48, 0.4, 0.1, 11.0, 4, 8),
        rec("collision", 3.0, 12, -0.25, -0.1, 3.0, 2, 6),
        rec("timeout", 24.25, 97, 0.0, 0.5, 2.0, 0, 0),
    ]
    s = summarize(records)
    assert s["success_rate"] == 0.5 and s["collision_rate"] == 0.25 and s["timeout_rate"] == 0.25
    assert s["nav_time"] == pytest.approx(11.0)  # successes only
    assert s["path_length"] == pytest.approx(10.0)  # successes only
    assert s["discounted_return"] == pytest.approx((0.5 + 0.4 - 0.25) / 4)
    assert s["danger_frequency"] == pytest.approx(6 / (40 + 48 + 12 + 97))  # divisor: all steps
    assert s["intrusion_share"] == pytest.approx(16 / 197)
    assert s["min_separation"] == pytest.approx(0.2)
    lo, hi = s["nav_time_ci"]
    assert lo < 11.0 < hi


@given(st.integers(0, 1000), st.integers(1, 1000))
def test_wilson_interval_holds_its_rate(successes, n):
    successes = min(successes, n)
    low, high = wilson_interval(successes, n)
    assert 0.0 <= low <= successes / n <= high <= 1.0
    assert (low == 0.0) == (successes == 0) and (high == 1.0) == (successes == n)


def test_wilson_interval_covers_true_rate():
    rng = np.random.default_rng(0)
    for p in (0.05, 0.5, 0.9):
        hits = sum(lo <= p <= hi for lo, hi in (wilson_interval(int(rng.binomial(200, p)), 200) for _ in range(400)))
        assert hits / 400 >= 0.92


def test_metrics_of_a_scripted_episode_equal_hand_computed_values():
    """The linear robot alone: (0, -4) to (0, 4) at 1 m/s, dt 0.25 s, done within 0.3 m of the goal."""
    from aemcarl.evaluate import run_episodes
    from aemcarl.policies import LinearPolicy
    from aemcarl.sim import make_config

    cfg = make_config("crowdnav", human_num=0)
    (record,), _ = run_episodes(LinearPolicy(), cfg, "test", [0], batch_size=1)
    steps = 31  # first k with 4 - (-4 + 0.25 k) < 0.3
    assert record.outcome == "success" and record.steps == steps
    assert record.time == pytest.approx(steps * 0.25)
    assert record.path_length == pytest.approx(steps * 0.25)
    assert record.discounted_return == pytest.approx(0.9 ** ((steps - 1) * 0.25 * 1.0))
    assert record.danger_steps == 0 and record.jerk == pytest.approx(0.0)
    s = summarize([record])
    assert s["success_rate"] == 1.0 and s["danger_frequency"] == 0.0 and s["nav_time"] == pytest.approx(7.75)


def test_jerk_and_gru_usage_on_hand_built_records():
    a = EpisodeRecord(0, 0, "success", 10.0, 40, 0.5, 0.3, 9.0, 0, 0, 2.0, gru_steps=[0, 2, 6, 2])
    b = EpisodeRecord(1, 1, "success", 12.0, 48, 0.4, 0.1, 11.0, 0, 0, 4.0, gru_steps=[0, 0, 5, 5])
    s = summarize([a, b])
    assert s["jerk"] == pytest.approx(3.0)
    assert s["gru_usage"] == pytest.approx({"1": 2 / 20, "2": 11 / 20, "3": 7 / 20})


def test_mean_and_ratio_intervals_cover_the_truth_in_simulation():
    from aemcarl.evaluate.metrics import ratio_interval, t_interval

    rng = np.random.default_rng(1)
    trials = 1000
    mean_hits = ratio_hits = 0
    for _ in range(trials):
        times = rng.gamma(20.0, 0.55, size=60)  # nav-time-like, true mean 11
        _, lo, hi = t_interval(times)
        mean_hits += lo <= 11.0 <= hi
        steps = rng.integers(30, 90, size=80)
        danger = rng.binomial(steps, 0.1)  # true per-step rate 0.1
        _, lo, hi = ratio_interval(danger, steps)
        ratio_hits += lo <= 0.1 <= hi
    assert mean_hits / trials >= 0.93 and ratio_hits / trials >= 0.93  # nominal 0.95


def test_parallel_evaluation_equals_one_process_bit_for_bit():
    from aemcarl.evaluate import run_episodes
    from aemcarl.evaluate.parallel import run_episodes_parallel
    from aemcarl.policies.loading import load_policy
    from aemcarl.sim import make_config

    cfg = make_config("crowdnav", human_num=5)
    policy, _ = load_policy("sarl", cfg)
    single, _ = run_episodes(policy, cfg, "test", range(24))
    assert run_episodes_parallel("sarl", cfg, "test", range(24), workers=2) == single


def test_evaluate_writes_json_and_csv(tmp_path, capsys):
    import csv
    import json

    from aemcarl.cli import main

    for name in ("result.json", "result.csv"):
        assert main(["evaluate", "--policy", "orca", "--cases", "6", "--workers", "1", "--no-progress",
                     "--out", str(tmp_path / name)]) == 0
    data = json.loads((tmp_path / "result.json").read_text())
    rows = list(csv.DictReader(open(tmp_path / "result.csv")))
    assert len(data["episodes"]) == len(rows) == 6
    assert [r["outcome"] for r in rows] == [e["outcome"] for e in data["episodes"]]
    assert "wrote" in capsys.readouterr().out
