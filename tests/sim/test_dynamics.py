import numpy as np
import pytest

from aemcarl.errors import ConfigError
from aemcarl.sim import CrowdState, Event, SimConfig, make_config
from aemcarl.sim.actions import action_table
from aemcarl.sim.dynamics import evaluate_step, human_overlaps
from aemcarl.sim.scenarios import Case


def one_human_state(human_pos, human_vel, robot_pos=(0.0, 0.0), time=0.0):
    case = Case(robot=np.array([*robot_pos, 0.0, 4.0, 0.3, 1.0]), humans=np.array([[*human_pos, 0.0, 0.0, 0.3, 1.0]]))
    s = CrowdState.from_cases([case])
    s.human_vel[0, 0] = human_vel
    s.time[:] = time
    return s


def test_action_table_speeds_and_order():
    table = action_table()
    assert table.shape == (81, 2) and np.all(table[0] == 0)
    speeds = np.hypot(table[1:6, 0], table[1:6, 1])
    np.testing.assert_allclose(speeds, [0.129, 0.286, 0.479, 0.713, 1.0], atol=1e-3)
    np.testing.assert_allclose(np.arctan2(table[6, 1], table[6, 0]), 2 * np.pi / 16)


def test_swept_collision_catches_a_pass_through():
    # human 2 m ahead moving at 10 m/s through the robot: both endpoints clear, the segment is not
    cfg = SimConfig()
    s = one_human_state((0.0, 1.5), (0.0, -12.0))
    out = evaluate_step(s, np.zeros((1, 1, 2)), cfg)
    assert out.d_min[0, 0] == pytest.approx(-0.6) and out.collision[0, 0]
    # a human 1 m to the side, still: clearance 1 - 0.6
    s = one_human_state((1.0, 0.0), (0.0, 0.0))
    out = evaluate_step(s, np.zeros((1, 1, 2)), cfg)
    assert out.d_min[0, 0] == pytest.approx(0.4) and not out.collision[0, 0]


def test_outcome_order_timeout_first_hides_last_step_collision():
    cfg = SimConfig()
    s = one_human_state((0.0, 0.5), (0.0, 0.0), time=24.0)
    assert evaluate_step(s, np.zeros((1, 1, 2)), cfg).event[0, 0] == Event.TIMEOUT
    natural = make_config("crowdnav", outcome_order="collision_first")
    assert evaluate_step(s, np.zeros((1, 1, 2)), natural).event[0, 0] == Event.COLLISION


def test_goal_danger_and_nothing():
    cfg = SimConfig()
    s = one_human_state((3.0, 0.0), (0.0, 0.0), robot_pos=(0.0, 3.8))
    out = evaluate_step(s, np.array([[[0.0, 1.0]]]), cfg)
    assert out.event[0, 0] == Event.SUCCESS
    s = one_human_state((0.75, 0.0), (0.0, 0.0))
    out = evaluate_step(s, np.zeros((1, 1, 2)), cfg)
    assert out.event[0, 0] == Event.DANGER and out.d_min[0, 0] == pytest.approx(0.15)
    s = one_human_state((3.0, 0.0), (0.0, 0.0))
    assert evaluate_step(s, np.zeros((1, 1, 2)), cfg).event[0, 0] == Event.NOTHING


def test_unicycle_turns_then_moves():
    cfg = SimConfig(kinematics="unicycle")
    s = one_human_state((3.0, 0.0), (0.0, 0.0))
    out = evaluate_step(s, np.array([[[1.0, np.pi / 4]]]), cfg)
    heading = np.pi / 2 + np.pi / 4
    np.testing.assert_allclose(out.motion.pos[0, 0], [np.cos(heading) * 0.25, np.sin(heading) * 0.25])
    np.testing.assert_allclose(out.motion.theta[0, 0], heading)


def test_human_overlaps_counted():
    case = Case(robot=np.array([0, -4, 0, 4, 0.3, 1.0]),
                humans=np.array([[0, 0, 0, 0, 0.3, 1], [0.5, 0, 0, 0, 0.3, 1], [3, 0, 0, 0, 0.3, 1]], float))
    assert human_overlaps(CrowdState.from_cases([case]))[0] == 1


@pytest.mark.parametrize("field,value,match", [
    ("time_step", 0.0, "time_step must be > 0"),
    ("human_radius", -0.1, "human_radius must be > 0"),
    ("human_num", -1, "human_num must be an integer >= 0"),
    ("scenario", "circle", "unknown scenario 'circle'"),
])
def test_bad_config_values(field, value, match):
    with pytest.raises(ConfigError, match=match):
        make_config("crowdnav", **{field: value})


def test_unknown_config_key_and_preset():
    with pytest.raises(ConfigError, match="unknown config key 'humans_num'.*did you mean 'human_num'"):
        make_config("crowdnav", humans_num=3)
    with pytest.raises(ConfigError, match="unknown preset 'papr'"):
        make_config("papr")
