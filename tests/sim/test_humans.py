import numpy as np

from aemcarl.sim import CrowdSim, CrowdState, SimConfig, sample_episode
from aemcarl.sim.humans.social_force import SocialForceParams, social_force_acceleration
from aemcarl.sim.scenarios import Case


def pair_case(dx=0.0):
    return Case(robot=np.array([0.0, -20.0, 0.0, -19.0, 0.3, 1.0]),
                humans=np.array([[-4.0, 0.0, 4.0, dx, 0.3, 1.0], [4.0, dx, -4.0, 0.0, 0.3, 1.0]]))


def run_pair(policy, steps=50):
    cfg = SimConfig(human_policy=policy, time_step=0.25)
    sim = CrowdSim(cfg)
    sim.reset([pair_case(0.05)])
    closest, speeds = np.inf, []
    for _ in range(steps):
        sim.step(np.zeros((1, 2)))
        s = sim.state
        closest = min(closest, np.linalg.norm(s.human_pos[0, 0] - s.human_pos[0, 1]) - 0.6)
        speeds.append(np.linalg.norm(s.human_vel[0], axis=1).max())
    return sim.state, closest, max(speeds)


def test_social_force_head_on_pair_passes_within_speed_limit():
    state, closest, top_speed = run_pair("social_force", steps=60)
    assert closest > 0.0
    assert top_speed <= 1.0 + 1e-9
    np.testing.assert_allclose(state.human_pos[0, 0], [4.0, 0.05], atol=0.3)


def test_social_force_no_force_at_desired_velocity_alone():
    pos = np.array([[[0.0, 0.0]]])
    vel = np.array([[[1.0, 0.0]]])
    acc = social_force_acceleration(pos, vel, vel, np.array([[0.3]]), np.zeros((1, 1), bool))
    np.testing.assert_allclose(acc, 0.0)


def test_social_force_neighbour_in_front_pushes_back():
    pos = np.array([[[0.0, 0.0], [0.8, 0.0]]])
    vel = np.array([[[1.0, 0.0], [0.0, 0.0]]])
    acc = social_force_acceleration(pos, vel, vel, np.full((1, 2), 0.3), np.zeros((1, 2), bool))
    assert acc[0, 0, 0] < 0 and acc[0, 1, 0] > 0
    behind = social_force_acceleration(pos[:, ::-1], vel, vel, np.full((1, 2), 0.3), np.zeros((1, 2), bool))
    # the same neighbour behind the walker pushes less (anisotropy)
    assert abs(behind[0, 0, 0]) < abs(acc[0, 0, 0])
    assert SocialForceParams().anisotropy < 1


def test_orca_head_on_pair_passes_and_respects_v_pref():
    _, closest, top_speed = run_pair("orca")
    assert closest > -1e-6 and top_speed <= 1.0 + 1e-6


def test_linear_humans_walk_straight_and_stop_on_goal():
    state, _, top_speed = run_pair("linear", steps=40)
    np.testing.assert_allclose(state.human_pos[0, 0], [4.0, 0.05], atol=1e-9)
    assert top_speed <= 1.0 + 1e-12


def test_visible_robot_changes_human_motion():
    moves = []
    for visible in (False, True):
        cfg = SimConfig(robot_visible=visible)
        sim = CrowdSim(cfg)
        sim.reset([sample_episode(cfg, "test", 3)[1]])
        for _ in range(12):
            sim.step(np.array([[0.0, 1.0]]))
        moves.append(sim.state.human_pos.copy())
    assert not np.array_equal(moves[0], moves[1])


def test_padded_humans_do_not_move_or_collide():
    case = Case(robot=np.array([0.0, -4.0, 0.0, 4.0, 0.3, 1.0]), humans=np.array([[3.0, 0.0, -3.0, 0.0, 0.3, 1.0]]))
    s = CrowdState.from_cases([case], human_slots=3)
    assert s.human_mask.tolist() == [[False, True, True]]
    sim = CrowdSim(SimConfig(human_num=1))
    sim.reset([case])
    sim.state = sim.state.with_slots(3)
    result = sim.step(np.array([[0.0, 1.0]]))
    assert np.isfinite(result.d_min[0]) and np.all(sim.state.human_vel[0, 1:] == 0)
