"""`BatchedCrowdEnv` as a Gymnasium 1.x vector env: spaces, seeding, same-step autoreset, make_vec, wrappers."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode
from gymnasium.wrappers.vector import RecordEpisodeStatistics

import aemcarl  # noqa: F401
from aemcarl.envs import BatchedCrowdEnv, CrowdNavEnv
from aemcarl.errors import ConfigError


def test_make_vec_builds_the_batched_env_with_batched_spaces():
    envs = gym.make_vec("aemcarl/CrowdNav-v0", num_envs=8, vectorization_mode="vector_entry_point", human_num=3)
    assert isinstance(envs.unwrapped, BatchedCrowdEnv) and envs.num_envs == 8
    assert envs.action_space == gym.spaces.MultiDiscrete([81] * 8)
    assert envs.observation_space["humans"].shape == (8, 3, 5)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    obs, info = envs.reset(seed=2000)
    assert envs.observation_space.contains(obs)
    assert info["seed"].tolist() == list(range(2000, 2008))
    obs, *_ = envs.step(envs.action_space.sample())
    assert envs.observation_space.contains(obs)
    envs.close()


def test_continuous_actions_have_a_batched_box():
    envs = BatchedCrowdEnv(4, action_type="continuous", kinematics="unicycle")
    assert isinstance(envs.single_action_space, gym.spaces.Box) and envs.action_space.shape == (4, 2)
    envs.reset(seed=0)
    envs.step(envs.action_space.sample())


def test_reset_seed_and_case_options_pick_the_episodes_a_single_env_plays():
    envs = BatchedCrowdEnv(3, human_num=4)
    obs, info = envs.reset(options={"phase": "test", "case": 7})
    assert info["seed"].tolist() == [1007, 1008, 1009]
    single = CrowdNavEnv(human_num=4)
    for b, seed in enumerate(info["seed"]):
        expected, _ = single.reset(seed=int(seed))
        np.testing.assert_array_equal(obs["humans"][b], expected["humans"])
    with pytest.raises(ConfigError, match="unknown reset option 'cases'"):
        envs.reset(options={"cases": 3})


def test_same_step_autoreset_reports_the_final_observation_and_starts_the_next_seed():
    envs = BatchedCrowdEnv(2, preset="paper", human_num=1)
    envs.reset(seed=5000)
    stop = np.zeros(2, dtype=int)  # standing still: both episodes time out together
    for _ in range(200):
        obs, reward, terminated, truncated, info = envs.step(stop)
        if (terminated | truncated).any():
            break
    assert truncated.all() and info["_final_obs"].all()
    assert info["final_info"]["seed"].tolist() == [5000, 5001]
    assert envs.episode_seeds.tolist() == [5002, 5003]
    assert info["final_obs"][0]["robot"][1] == pytest.approx(-4.0)  # the robot never moved
    assert obs["robot"][0][1] == pytest.approx(-4.0) and envs.sim.state.time.tolist() == [0.0, 0.0]


def test_record_episode_statistics_counts_whole_episodes():
    envs = RecordEpisodeStatistics(BatchedCrowdEnv(4, preset="paper", human_num=2))
    envs.reset(seed=100)
    episodes = []
    for _ in range(300):
        _, _, terminated, truncated, info = envs.step(np.full(4, 1))
        if "episode" in info:
            episodes.extend(info["episode"]["l"][info["_episode"]].tolist())
        if len(episodes) >= 4:
            break
    limit = int(envs.unwrapped.cfg.time_limit / envs.unwrapped.cfg.time_step)
    assert len(episodes) >= 4 and all(0 < n <= limit for n in episodes)


def test_scenario_given_to_gym_make_is_the_scenario_of_every_reset():
    env = gym.make("aemcarl/CrowdNav-v0", scenario="square_crossing", human_num=4)
    square = CrowdNavEnv(scenario="square_crossing", train_scenario="square_crossing", human_num=4)
    for seed in (None, 2003):
        obs, _ = env.reset(seed=seed)
        expected, _ = square.reset(seed=2000 if seed is None else seed)
        np.testing.assert_array_equal(obs["humans"], expected["humans"])
    assert env.unwrapped.cfg.train_scenario == "square_crossing"


def test_render_fps_follows_the_time_step_and_frames_reuse_one_figure():
    import matplotlib.pyplot as plt

    env = CrowdNavEnv(preset="paper", render_mode="rgb_array")
    assert env.metadata["render_fps"] == 5 and CrowdNavEnv(preset="crowdnav").metadata["render_fps"] == 4
    env.reset(seed=0)
    before = len(plt.get_fignums())
    frames = [env.render() for _ in range(3) if env.step(0)]
    assert len(plt.get_fignums()) == before + 1 and frames[0].shape[2] == 3
    env.close()
    assert len(plt.get_fignums()) == before


def test_robot_centric_wrapper_gives_the_rows_the_planner_reads():
    import torch

    from aemcarl.envs.wrappers import RobotCentric
    from aemcarl.models.transform import robot_centric

    env = RobotCentric(gym.make("aemcarl/CrowdNav-v0", human_num=3))
    check_env(env.unwrapped)
    rows, _ = env.reset(seed=1000)
    assert env.observation_space.contains(rows) and rows.shape == (3, 14)
    raw = env.unwrapped._observation()
    expected = robot_centric(torch.as_tensor(raw["robot"]), torch.as_tensor(raw["humans"])).numpy()
    np.testing.assert_allclose(rows[:, :13], expected, rtol=1e-6)
    rows, *_ = env.step(0)
    assert rows.dtype == np.float32 and not rows[:, 13].any()


def test_cases_drawn_ahead_give_the_same_episodes():
    """Prefetching (the default from 15 humans and 8 envs) changes when cases are drawn, never which."""
    runs = []
    for prefetch in (False, True):
        envs = BatchedCrowdEnv(8, human_num=16, action_type="continuous", prefetch=prefetch)
        assert envs.prefetch is prefetch
        obs, _ = envs.reset(seed=2000)
        trace = []
        for _ in range(60):
            goal = obs["robot"][:, 5:7] - obs["robot"][:, 0:2]
            obs, reward, terminated, truncated, info = envs.step(goal / np.linalg.norm(goal, axis=1, keepdims=True))
            trace.append((obs["humans"].copy(), reward.copy(), terminated | truncated, info["seed"].copy()))
        envs.close()
        runs.append(trace)
    assert sum(int(done.sum()) for _, _, done, _ in runs[0]) > 8  # resets happened
    for (h0, r0, d0, s0), (h1, r1, d1, s1) in zip(*runs, strict=True):
        np.testing.assert_array_equal(h0, h1)
        np.testing.assert_array_equal(r0, r1)
        np.testing.assert_array_equal(d0, d1)
        np.testing.assert_array_equal(s0, s1)


def test_prefetch_is_on_by_default_for_large_crowds_only():
    assert BatchedCrowdEnv(8, human_num=20).prefetch and not BatchedCrowdEnv(8, human_num=5).prefetch
