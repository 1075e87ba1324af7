import numpy as np
import pytest

from aemcarl.policies.rvo import RVOPolicy, time_to_collision
from aemcarl.sim import CrowdSim, make_config
from aemcarl.sim.scenarios import Case


def test_time_to_collision_by_hand():
    # 5 m apart, closing at 2 m/s, radii summing to 1 m: contact after (5 - 1) / 2 = 2 s
    t = time_to_collision(np.array([5.0, 0.0]), np.array([2.0, 0.0]), np.array(1.0))
    assert t == pytest.approx(2.0)
    assert time_to_collision(np.array([5.0, 0.0]), np.array([-2.0, 0.0]), np.array(1.0)) == np.inf  # separating
    assert time_to_collision(np.array([5.0, 0.0]), np.array([0.0, 2.0]), np.array(1.0)) == np.inf  # passing by
    assert time_to_collision(np.array([0.5, 0.0]), np.array([0.0, 0.0]), np.array(1.0)) == 0.0  # overlapping


def test_rvo_avoids_a_head_on_agent():
    """Robot and one (reciprocating, ORCA) human swap ends of an 8 m line, head on."""
    cfg = make_config("paper", human_num=1, human_policy="orca", robot_visible=True)
    sim = CrowdSim(cfg)
    sim.reset([Case(robot=np.array([0.0, -4.0, 0.0, 4.0, 0.3, 1.0]),
                    humans=np.array([[0.0, 4.0, 0.0, -4.0, 0.3, 1.0]]))])
    policy = RVOPolicy(cfg.time_step)
    lateral, event = [], None
    for _ in range(int(cfg.time_limit / cfg.time_step)):
        result = sim.step(policy.act_batch(sim))
        lateral.append(abs(sim.state.robot_pos[0, 0]))
        if result.event[0] >= 2:
            event = int(result.event[0])
            break
    from aemcarl.sim.dynamics import Event

    assert event == Event.SUCCESS
    assert max(lateral) > 0.05  # it stepped aside (the human takes the other half)
