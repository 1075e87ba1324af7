import math

import pytest
import torch

from aemcarl.models.angular import AngularGridValue, angular_grid
from aemcarl.models.graph import GCNValue, RGLValue


def crowd(batch=3, humans=5, seed=0, columns=13, robot_dim=6):
    torch.manual_seed(seed)
    rows = torch.randn(batch, humans, columns)
    rows[:, :, :robot_dim] = rows[:, :1, :robot_dim]  # one robot per state
    return rows


def world_rgl():
    return RGLValue(robot_dim=9, human_dim=5)


@pytest.mark.parametrize("model_cls", [RGLValue, GCNValue, AngularGridValue, world_rgl])
def test_values_ignore_the_order_of_humans_and_padding(model_cls):
    model = model_cls().eval()
    rows = crowd(columns=14, robot_dim=9) if model_cls is world_rgl else crowd()  # world frame: 9 robot + 5 human
    perm = torch.tensor([3, 0, 4, 1, 2])
    torch.testing.assert_close(model(rows), model(rows[:, perm]), atol=1e-5, rtol=1e-5)
    padded = torch.cat([rows, torch.randn(3, 2, rows.shape[-1])], dim=1)
    mask = torch.tensor([[False] * 5 + [True] * 2] * 3)
    torch.testing.assert_close(model(padded, mask), model(rows), atol=1e-5, rtol=1e-5)
    assert model(rows).shape == (3,)


def test_rgl_relation_is_the_embedded_gaussian_softmax():
    model = RGLValue().eval()
    rows = crowd(batch=1, humans=2)
    model(rows)
    with torch.no_grad():
        g = model.graph
        x = torch.cat([g.robot_embed(rows[:, 0, :6])[:, None], g.human_embed(rows[..., 6:13])], dim=1)
        expected = torch.softmax(g.similarity(x) @ x.transpose(1, 2), dim=-1)[:, 0, 1:]
    torch.testing.assert_close(model.last_attention, expected)


def test_angular_grid_by_hand():
    rows = torch.zeros(1, 3, 13)
    rows[0, 0, 6:10] = torch.tensor([1.5, 0.0, -1.0, 0.0])  # ahead, 1.5 m: sector of angle 0, ring [1, 2)
    rows[0, 1, 6:10] = torch.tensor([0.0, 2.5, 0.0, 1.0])  # left, 2.5 m: angle pi/2, ring [2, 3)
    rows[0, 2, 6:10] = torch.tensor([20.0, 0.0, 0.0, 0.0])  # beyond the last ring: not drawn
    grid = angular_grid(rows, None, sectors=4, edges=(0.0, 1.0, 2.0, 3.0))
    occupied = torch.nonzero(grid[0, 0]).tolist()
    # sectors start at -pi: angle 0 -> sector 2, angle pi/2 -> sector 3
    assert occupied == [[2, 1], [3, 2]]
    assert grid[0, 1, 2, 1] == -1.0 and grid[0, 2, 3, 2] == 1.0
    assert math.isclose(float(grid.sum()), 2.0)  # occupancy 2, velocities cancel: -1 + 1
