import numpy as np

from aemcarl.sim import CrowdSim, SimConfig, sample_episode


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
