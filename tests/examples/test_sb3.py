"""The SB3 example: a CI smoke test on a few thousand steps, and the learning test (slow-marked)."""

import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "examples"))

import sb3_ppo  # noqa: E402


def test_ppo_trains_on_the_batched_env_and_evaluates():
    model = sb3_ppo.train(humans=1, steps=2048)
    rates = sb3_ppo.evaluate(model, humans=1, cases=3)
    assert set(rates) == {"success", "collision", "timeout"} and sum(rates.values()) == pytest.approx(1.0)


def test_the_adapter_hands_sb3_terminal_observations_and_progress_rewards():
    envs = sb3_ppo.make_vec_env(humans=1, num_envs=4)
    envs.seed(0)
    obs = envs.reset()
    assert obs.shape == (4, 14)
    ended = 0
    for _ in range(200):
        envs.step_async([5] * 4)  # straight at the goal, full speed
        obs, reward, done, infos = envs.step_wait()
        assert reward.max() <= 0.25 + 1.0 + 1e-6  # at most one step of progress plus the success reward
        for b in done.nonzero()[0]:
            assert infos[b]["terminal_observation"].shape == (14,) and infos[b]["event"] in (
                "success", "collision", "timeout")
            ended += 1
    assert ended >= 4
    envs.close()


@pytest.mark.slow
def test_ppo_learns_to_reach_the_goal_in_an_easy_crowd():
    """The issue's easy setting: 0-1 humans per episode (drawn per seed), 100 test cases."""
    model = sb3_ppo.train(humans="0-1", steps=500_000, seed=0)
    assert sb3_ppo.evaluate(model, humans="0-1", cases=100)["success"] >= 0.90
