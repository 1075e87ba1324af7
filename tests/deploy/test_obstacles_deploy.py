"""Static obstacles on the robot: the Navigator keeps off walls, ONNX graphs carry obstacle tokens, files load."""

import numpy as np
import pytest

from aemcarl.deploy import Navigator, RobotState
from aemcarl.deploy.contract import load_obstacles
from aemcarl.deploy.export import onnx_bytes, parity
from aemcarl.errors import ConfigError
from aemcarl.policies.registry import build_value_policy
from aemcarl.sim import make_config
from aemcarl.sim.dynamics import Event
from aemcarl.sim.simulator import lookahead


@pytest.fixture(scope="module")
def navigator():
    return Navigator.from_checkpoint("aemcarl")


def test_the_navigator_never_commands_into_a_wall_it_was_told_about(navigator):
    rng = np.random.default_rng(0)
    walls = np.array([[-1.0, -3.6, 1.0, -3.6]])  # across the route, 0.4 m ahead
    navigator.set_obstacles(walls)
    try:
        for _ in range(20):
            robot = RobotState(position=(rng.uniform(-0.8, 0.8), -4.0), velocity=(0.0, 0.0), goal=(0.0, 4.0))
            command = navigator.act(robot, [])
            from aemcarl.policies.base import state_from_observation

            state = state_from_observation({"robot": robot.as_row(), "humans": np.zeros((0, 5)), "obstacles": walls})
            look = lookahead(state, command[None], navigator.cfg, navigator._reward)
            assert look.outcome.event[0, 0] != Event.COLLISION_OBSTACLE
    finally:
        navigator.set_obstacles([])


def test_bad_obstacles_are_a_stop_with_the_reason(navigator):
    robot = RobotState(position=(0.0, -4.0), velocity=(0.0, 0.0), goal=(0.0, 4.0))
    decision = navigator.decide(robot, [], obstacles=[[0.0, 0.0, np.nan, 1.0]])
    assert decision.stopped and "finite" in decision.reason
    with pytest.raises(ValueError, match=r"\(M, 4\)"):
        navigator.act(robot, [], obstacles=[[1.0, 2.0]])


def test_an_obstacle_aware_network_exports_with_its_obstacle_inputs():
    cfg = make_config("paper", scenario="doorway", human_num=5)
    policy = build_value_policy("aemcarl_obstacles", cfg)
    report = parity(policy, onnx_bytes(policy, {"policy": "aemcarl_obstacles"}), states=24, crowds=(5,))
    assert report["same_action"] == report["states"] and report["max_value_difference"] < 1e-4


def test_obstacle_tokens_turn_with_the_robot_frame():
    """The same scene seen from a rotated world gives the same rows (the robot-centric transform is shared)."""
    cfg = make_config("paper", scenario="corridor", human_num=3)
    policy = build_value_policy("sarl_obstacles", cfg)
    from aemcarl.sim.simulator import CrowdSim, sample_episode

    sim = CrowdSim(cfg)
    case = sample_episode(cfg, "test", 2)[1]
    sim.reset([case])
    rows, mask = policy.state_rows(sim.state)
    turn = np.array([[0.0, -1.0], [1.0, 0.0]])
    turned = case._replace(robot=np.r_[case.robot[0:2] @ turn.T, case.robot[2:4] @ turn.T, case.robot[4:]],
                           humans=np.c_[case.humans[:, 0:2] @ turn.T, case.humans[:, 2:4] @ turn.T, case.humans[:, 4:]],
                           obstacles=tuple(p @ turn.T for p in case.obstacles))
    sim.reset([turned])
    sim.state.robot_theta[:] = np.pi  # headings turn too (holonomic rows ignore them)
    rows_turned, mask_turned = policy.state_rows(sim.state)
    assert rows.shape[1] == 3 + 8 and rows.shape[2] == 14
    assert (rows[0, 3:, -1] == 1).all() and (rows[0, :3, -1] == 0).all()
    np.testing.assert_allclose(rows_turned.numpy(), rows.numpy(), atol=1e-5)
    assert (mask == mask_turned).all()


def test_obstacle_files_load_from_json_and_yaml(tmp_path):
    (tmp_path / "a.json").write_text('{"segments": [[0, 0, 1, 0], [1, 0, 1, 1]]}')
    (tmp_path / "b.yaml").write_text("segments:\n  - [0, 0, 1, 0]  # a wall\n  - [1, 0, 1, 1]\n")
    np.testing.assert_array_equal(load_obstacles(tmp_path / "a.json"), load_obstacles(tmp_path / "b.yaml"))
    (tmp_path / "c.yaml").write_text("- [0, 0, 1]\n")
    with pytest.raises(ConfigError, match="x0, y0, x1, y1"):
        load_obstacles(tmp_path / "c.yaml")
    (tmp_path / "d.txt").write_text("[]")
    with pytest.raises(ConfigError, match=".json, .yaml or .yml"):
        load_obstacles(tmp_path / "d.txt")


def test_the_bridge_refuses_a_bad_obstacle_file_at_start(tmp_path, capsys):
    from aemcarl.cli import main

    (tmp_path / "walls.yaml").write_text("- [0, 0, 1]\n")
    assert main(["ros2", "--checkpoint", "aemcarl", "--obstacles", str(tmp_path / "walls.yaml"),
                 "--duration", "0.1"]) == 2
    assert "x0, y0, x1, y1" in capsys.readouterr().err
