"""Freezing (no progress toward the goal for > 5 s) and time near people are measured, never silent."""

import numpy as np
import pytest

from aemcarl.evaluate.metrics import EpisodeRecord, longest_stall, summarize
from aemcarl.evaluate.runner import run_episodes
from aemcarl.policies import LinearPolicy
from aemcarl.sim import make_config


def test_longest_stall_on_hand_built_distance_curves():
    assert longest_stall([8.0, 7.75, 7.5, 7.25], 0.25) == 0.0  # steady progress
    assert longest_stall([8.0] * 21, 0.25) == 5.0  # standing still for 20 steps
    assert longest_stall([8.0, 7.95, 7.9, 7.85, 7.5], 0.25) == 0.5  # creeping: 0.15 m after 3 steps counts
    assert longest_stall([8.0, 7.0, 7.5, 8.0, 7.5, 6.8], 0.5) == 1.5  # backing off and returning is no progress
    assert longest_stall([5.0], 0.25) == 0.0


def _record(outcome: str, stall: float, near: float) -> EpisodeRecord:
    return EpisodeRecord(case=0, seed=0, outcome=outcome, time=10.0, steps=40, discounted_return=0.0,
                         min_separation=0.1, path_length=8.0, danger_steps=0, intrusion_steps=0, jerk=0.0,
                         stall_time=stall, near_time=near)


def test_summary_counts_frozen_episodes_and_frozen_timeouts():
    summary = summarize([_record("timeout", 12.0, 1.0), _record("success", 6.0, 0.0), _record("success", 1.0, 2.0),
                         _record("collision", 0.0, 3.0)])
    assert summary["freezing_rate"] == 0.5 and summary["frozen_timeout_rate"] == 0.25
    assert summary["near_time"] == pytest.approx(1.5)


class StandStill(LinearPolicy):
    """A robot that never moves: every timeout is a freeze."""

    def act_batch(self, sim):  # noqa: ANN001, D102
        return np.zeros((sim.batch_size, 2))


def test_a_robot_that_stands_still_freezes_and_one_that_walks_does_not():
    cfg = make_config("paper", human_num=1)
    frozen, _ = run_episodes(StandStill(), cfg, "test", range(3))
    assert all(r.outcome == "timeout" and r.stall_time > 5.0 for r in frozen)
    assert summarize(frozen)["frozen_timeout_rate"] == 1.0
    walking, _ = run_episodes(LinearPolicy(), cfg, "test", range(3))
    assert all(r.stall_time <= 0.5 for r in walking)
