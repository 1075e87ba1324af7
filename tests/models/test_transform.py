import math

import torch

from aemcarl.models.transform import local_maps, robot_centric, world_frame
from aemcarl.policies.value_planner import FeatureSpec, features


def test_robot_centric_matches_hand_computed_values():
    # robot at (1, 1) heading to goal (1, 5): the frame's x-axis is world +y
    robot = torch.tensor([[1.0, 1.0, 0.5, 0.2, 0.3, 1.0, 5.0, 1.0, 0.0]])
    humans = torch.tensor([[[3.0, 2.0, -1.0, 0.0, 0.4]]])
    row = robot_centric(robot, humans)[0, 0]
    # rotation by -90 deg: world (x, y) -> frame (y, -x)
    expected = [4.0, 1.0, 0.0, 0.3, 0.2, -0.5, 1.0, -2.0, 0.0, 1.0, 0.4, math.sqrt(5), 0.7]
    torch.testing.assert_close(row, torch.tensor(expected), atol=1e-6, rtol=0)


def test_unicycle_theta_is_relative_to_goal_direction():
    robot = torch.tensor([[0.0, 0.0, 0.0, 0.0, 0.3, 0.0, 4.0, 1.0, 0.0]])
    humans = torch.zeros(1, 1, 5)
    assert abs(float(robot_centric(robot, humans, unicycle=True)[0, 0, 2]) + math.pi / 2) < 1e-6
    assert float(robot_centric(robot, humans)[0, 0, 2]) == 0.0


def test_local_map_cells_and_velocities():
    # human 0 walks +x; human 1 is 0.5 m ahead of it and walks +y; human 2 is far away
    humans = torch.tensor([[[0.0, 0.0, 1.0, 0.0, 0.3], [0.5, 0.0, 0.0, 1.0, 0.3], [9.0, 9.0, 1.0, 0.0, 0.3]]])
    mask = torch.tensor([[False, False, False]])
    maps = local_maps(humans, mask).reshape(1, 3, 16, 3)
    # in human 0's frame, human 1 is at (0.5, 0): cell x = floor(0.5 + 2) = 2, y = floor(0 + 2) = 2 -> index 10
    assert maps[0, 0, 10, 0] == 1 and maps[0, 0, :, 0].sum() == 1
    torch.testing.assert_close(maps[0, 0, 10, 1:], torch.tensor([0.0, 1.0]), atol=1e-6, rtol=0)
    assert maps[0, 2].abs().sum() == 0  # nobody near human 2
    masked = local_maps(humans, torch.tensor([[False, True, False]])).reshape(1, 3, 16, 3)
    assert masked[0, 0].abs().sum() == 0


def test_world_frame_rows_are_the_raw_states_side_by_side():
    robot = torch.tensor([[1.0, 1.0, 0.5, 0.2, 0.3, 1.0, 5.0, 1.0, 0.0]])
    humans = torch.tensor([[[3.0, 2.0, -1.0, 0.0, 0.4], [0.0, 0.0, 0.0, 0.0, 0.3]]])
    rows = world_frame(robot, humans)
    assert rows.shape == (1, 2, 14)
    torch.testing.assert_close(rows[0, 1], torch.cat([robot[0], humans[0, 1]]))
    mask = torch.tensor([[False, True]])
    got, got_mask = features(robot, humans, mask, FeatureSpec(frame="world"))
    torch.testing.assert_close(got, rows)
    assert got_mask is mask
