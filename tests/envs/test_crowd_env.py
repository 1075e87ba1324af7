import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import aemcarl  # noqa: F401
from aemcarl.envs import BatchedCrowdEnv, CrowdNavEnv
from aemcarl.errors import ConfigError
from aemcarl.policies import OrcaPolicy

CONFIGS = [
    {},
    {"render_mode": "rgb_array"},
    {"action_type": "continuous"},
    {"kinematics": "unicycle"},
    {"kinematics": "unicycle", "action_type": "continuous", "robot_visible": True},
    {"robot_visible": True, "human_num": 10, "scenario": "square_crossing", "train_scenario": "square_crossing"},
    {"scenario": "mixed", "train_scenario": "mixed", "human_policy": "social_force"},
    {"scenario": "replay", "recording": "ucy_zara01"},
    {"preset": "paper", "human_policy": "linear"},
]


@pytest.mark.parametrize("kwargs", CONFIGS)
def test_check_env_passes_without_warnings(kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gym.make("aemcarl/CrowdNav-v0", **kwargs)
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


def rollout(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    frames = [obs]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        frames.append((obs, reward, info["event"]))
        if terminated or truncated:
            break
    return frames


def test_same_seed_same_rollout():
    rng = np.random.default_rng(0)
    actions = rng.integers(0, 81, size=120).tolist()
    a = rollout(CrowdNavEnv(), 1000, actions)
    b = rollout(CrowdNavEnv(), 1000, actions)
    assert len(a) == len(b)
    for fa, fb in zip(a[1:], b[1:], strict=True):
        np.testing.assert_array_equal(fa[0]["humans"], fb[0]["humans"])
        assert fa[1:] == fb[1:]


def test_case_option_equals_seed():
    env = CrowdNavEnv()
    o1, i1 = env.reset(options={"phase": "test", "case": 7})
    o2, i2 = env.reset(seed=1007)
    assert i1["seed"] == i2["seed"] == 1007
    np.testing.assert_array_equal(o1["humans"], o2["humans"])
    with pytest.raises(ConfigError, match="unknown reset option 'cas'"):
        env.reset(options={"cas": 3})


def test_info_carries_event_dmin_time_and_full_states():
    env = CrowdNavEnv()
    env.reset(options={"phase": "test", "case": 0})
    _, _, _, _, info = env.step(0)
    assert info["event"] in ("nothing", "danger")
    assert info["time"] == 0.25 and info["d_min"] > 0
    assert info["humans"].shape == (5, 8)


def test_unicycle_episode_moves_forward():
    env = CrowdNavEnv(kinematics="unicycle", human_num=0)
    env.reset(seed=5)
    # action 1 + 7 * 5 + 4 = rotation index 7 (near zero turn), full speed
    index = 1 + 7 * 5 + 4
    for _ in range(10):
        obs, _, terminated, truncated, _ = env.step(index)
    assert obs["robot"][1] > -4 + 2.0
    assert not (terminated or truncated)


def test_visible_robot_mode_is_seen_by_humans():
    policy = OrcaPolicy(0.25)
    finals = []
    for visible in (False, True):
        env = CrowdNavEnv(action_type="continuous", robot_visible=visible)
        obs, _ = env.reset(options={"phase": "test", "case": 2})
        for _ in range(15):
            obs, *_ = env.step(policy.act(obs))
        finals.append(obs["humans"])
    assert not np.array_equal(finals[0], finals[1])


@pytest.mark.parametrize("kwargs", [{}, {"robot_visible": True, "human_num": 10}])
def test_batched_equals_single_bit_for_bit(kwargs):
    """100 seeded episodes, ORCA robot: a batch of 16 envs and single envs give identical trajectories."""
    seeds = list(range(2000, 2100))
    policy = OrcaPolicy(0.25)
    single = {}
    for seed in seeds:
        env = CrowdNavEnv(action_type="continuous", **kwargs)
        obs, _ = env.reset(seed=seed)
        steps = []
        while True:
            obs, reward, terminated, truncated, info = env.step(policy.act(obs))
            steps.append((obs["robot"].copy(), obs["humans"].copy(), reward, info["event"]))
            if terminated or truncated:
                break
        single[seed] = steps
    batched = BatchedCrowdEnv(16, seeds, action_type="continuous", **kwargs)
    obs, info = batched.reset()
    record = {seed: [] for seed in seeds}
    batch_policy = OrcaPolicy(0.25)
    while batched.active.any():
        seeds_now = batched.episode_seeds.copy()
        active = batched.active.copy()
        obs_next, reward, terminated, truncated, info = batched.step(batch_policy.act_batch(batched.sim))
        done = terminated | truncated
        finals = info.get("_final_obs", np.zeros(16, dtype=bool))
        for b in np.flatnonzero(active):
            src = info["final_obs"][b] if finals[b] else {k: v[b] for k, v in obs_next.items()}
            record[seeds_now[b]].append((src["robot"].copy(), src["humans"].copy(), reward[b], info["event"][b]))
            assert done[b] == finals[b]
    for seed in seeds:
        assert len(record[seed]) == len(single[seed])
        for (r1, h1, w1, e1), (r2, h2, w2, e2) in zip(single[seed], record[seed], strict=True):
            np.testing.assert_array_equal(r1, r2)
            np.testing.assert_array_equal(h1, h2)
            assert w1 == w2 and e1 == e2
