import numpy as np
import pytest

from aemcarl.sim import CrowdSim, RewardConfig, SimConfig, make_config, sample_episode
from aemcarl.sim.rewards import make_reward


def test_lookahead_equals_stepping_each_candidate():
    cfg = SimConfig(human_num=10)
    sim = CrowdSim(cfg, batch_size=2)
    sim.reset([sample_episode(cfg, "test", k)[1] for k in (0, 1)])
    for _ in range(6):  # move into the crowd first
        sim.step(np.tile([[0.0, 0.7]], (2, 1)))
    look = sim.lookahead(sim.actions)
    assert look.reward.shape == (2, 81) and look.outcome.event.shape == (2, 81)
    saved = sim.state.copy()
    for k in range(0, 81, 7):
        probe = CrowdSim(cfg, batch_size=2)
        probe.reset([sample_episode(cfg, "test", c)[1] for c in (0, 1)])
        probe.state = saved.copy()
        result = probe.step(np.tile(sim.actions[k], (2, 1)))
        np.testing.assert_array_equal(result.reward, look.reward[:, k])
        np.testing.assert_array_equal(result.event, look.outcome.event[:, k])
        np.testing.assert_array_equal(probe.state.human_pos, look.humans.pos)
        np.testing.assert_array_equal(probe.state.robot_pos, look.outcome.motion.pos[:, k])


def test_constant_velocity_lookahead_moves_humans_by_v_dt():
    cfg = SimConfig()
    sim = CrowdSim(cfg)
    sim.reset([sample_episode(cfg, "test", 0)[1]])
    sim.step(np.zeros((1, 2)))
    look = sim.lookahead(sim.actions, human_model="constant_velocity")
    s = sim.state
    np.testing.assert_array_equal(look.humans.pos, s.human_pos + s.human_vel * cfg.time_step)


def test_ground_truth_lookahead_is_shared_with_the_step():
    cfg = SimConfig()
    sim = CrowdSim(cfg)
    sim.reset([sample_episode(cfg, "test", 4)[1]])
    look = sim.lookahead(sim.actions)
    sim.step(sim.actions[[3]])
    np.testing.assert_array_equal(sim.state.human_pos, look.humans.pos)


def _crowded(cfg, batch=3, steps=6):
    sim = CrowdSim(cfg, batch_size=batch)
    sim.reset([sample_episode(cfg, "test", k)[1] for k in range(batch)])
    for _ in range(steps):
        sim.step(np.tile([[0.0, 0.7]], (batch, 1)))
    return sim


@pytest.mark.parametrize("reward", ["vanilla", "adaptive"])
def test_a_step_after_a_lookahead_reuses_the_chosen_candidate_bit_for_bit(reward):
    cfg = make_config("paper", human_num=10, reward={"kind": reward})
    rng = np.random.default_rng(0)
    looked, fresh = _crowded(cfg), _crowded(cfg)
    for _ in range(15):
        look = looked.lookahead(looked.actions)
        chosen = rng.integers(0, len(looked.actions), looked.batch_size)
        a, b = looked.step(looked.actions[chosen]), fresh.step(fresh.actions[chosen])
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(a.reward, look.reward[np.arange(3), chosen])
        np.testing.assert_array_equal(looked.state.robot_rows(), fresh.state.robot_rows())
        np.testing.assert_array_equal(looked.state.human_rows(), fresh.state.human_rows())


def test_lookahead_with_a_planning_reward_and_its_next_states():
    cfg = make_config("paper", human_num=5)
    sim = _crowded(cfg, batch=2)
    adaptive = RewardConfig(kind="adaptive")
    look = sim.lookahead(sim.actions, reward=adaptive)
    expected = make_reward(make_config("paper", human_num=5, reward={"kind": "adaptive"}))(sim.state, look.outcome)
    np.testing.assert_array_equal(look.reward, expected)
    k = np.array([5, 40])
    child = look.next_state(sim.state, np.arange(2), k, cfg.time_step)
    np.testing.assert_array_equal(child.robot_rows(), look.robot[np.arange(2), k])
    np.testing.assert_array_equal(child.human_rows(), look.human_rows)
    sim.step(sim.actions[k])  # the step the lookahead predicted: same robot and humans
    np.testing.assert_array_equal(sim.state.robot_rows(), child.robot_rows())
    np.testing.assert_array_equal(sim.state.human_rows(), child.human_rows())
    np.testing.assert_array_equal(sim.state.time, child.time)


def test_assigning_a_state_drops_the_lookahead():
    cfg = SimConfig()
    sim = _crowded(cfg, batch=1, steps=2)
    saved = sim.state.copy()
    sim.lookahead(sim.actions)
    sim.step(sim.actions[[7]])
    sim.state = saved.copy()  # back in time: nothing cached from the later state may be reused
    again = CrowdSim(cfg)
    again.reset([sample_episode(cfg, "test", 0)[1]])
    again.state = saved.copy()
    for x, y in zip(sim.step(sim.actions[[12]]), again.step(again.actions[[12]]), strict=True):
        np.testing.assert_array_equal(x, y)


def test_on_an_open_plane_no_candidate_hits_a_wall_so_every_planned_value_is_crowdnavs():
    """The wall rule of `planned_values` leaves the CrowdNav protocol bit for bit: no wall, no change."""
    from aemcarl.policies.base import planned_values

    cfg = make_config("paper", human_num=10)
    sim = CrowdSim(cfg, batch_size=2)
    sim.reset([sample_episode(cfg, "test", k)[1] for k in (3, 4)])
    values = np.random.default_rng(0).normal(size=(2, 81))
    for _ in range(8):
        look = sim.lookahead(sim.actions)
        assert not look.wall_hit.any()
        ruled = planned_values(look.reward, values, 0.9, cfg.time_step, sim.state.robot_v_pref,
                               look.outcome.event)
        assert np.array_equal(ruled, planned_values(look.reward, values, 0.9, cfg.time_step, sim.state.robot_v_pref))
        sim.step(sim.actions[ruled.argmax(axis=1)])
