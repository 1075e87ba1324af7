"""SODARL-style value network: an angular pedestrian grid around the robot, read by a small CNN.

After Liu et al., "Robot Navigation in Crowded Environments Using Deep Reinforcement Learning"
(IROS 2020), whose policy reads pedestrians as an angular grid (sectors x range bins) instead of a
list. The grid is built here from the shared robot-centric rows, so the planner is unchanged; the
sector axis wraps around (circular padding), the range axis does not.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import nn

from aemcarl.models.base import ValueNetwork
from aemcarl.models.common import mlp
from aemcarl.models.rows import ROBOT_DIM

RANGE_EDGES = (0.0, 1.0, 2.0, 3.0, 4.5, 6.0, 8.0)
"""Range bins (m, robot centre to human centre); humans beyond the last edge are not drawn."""


def angular_grid(rows: torch.Tensor, mask: torch.Tensor | None, sectors: int = 16,
                 edges: Sequence[float] = RANGE_EDGES) -> torch.Tensor:
    """(B, 3, sectors, bins) per cell: occupancy (1 if any human), mean vx and vy of its humans (robot frame).

    Sector 0 starts at angle -pi (behind the robot, which faces its goal along +x) and sectors go
    counter-clockwise.
    """
    px, py, vx, vy = (rows[..., ROBOT_DIM + k] for k in range(4))
    distance = torch.sqrt(px * px + py * py)
    sector = torch.floor((torch.atan2(py, px) + math.pi) / (2 * math.pi / sectors)).long() % sectors
    bounds = torch.tensor(edges, dtype=rows.dtype, device=rows.device)
    ring = torch.bucketize(distance, bounds, right=True) - 1
    bins = len(edges) - 1
    valid = (ring >= 0) & (ring < bins)
    if mask is not None:
        valid = valid & ~mask
    cell = (sector * bins + ring.clamp(0, bins - 1)).masked_fill(~valid, 0)
    weight = valid.to(rows.dtype)
    batch = rows.shape[0]
    count = rows.new_zeros(batch, sectors * bins).scatter_add_(1, cell, weight)
    mean_vx = rows.new_zeros(batch, sectors * bins).scatter_add_(1, cell, weight * vx) / count.clamp(min=1)
    mean_vy = rows.new_zeros(batch, sectors * bins).scatter_add_(1, cell, weight * vy) / count.clamp(min=1)
    grid = torch.stack([(count > 0).to(rows.dtype), mean_vx, mean_vy], dim=1)
    return grid.reshape(batch, 3, sectors, bins)


class AngularGridValue(ValueNetwork):
    """V(s) = MLP([CNN(angular grid), robot features]).

    CNN: two 3 x 3 convolutions (16 channels, ReLU; circular along the sectors), flattened to 64.

    Shape:
        rows (B, N, 13), mask (B, N) -> (B,)
    """

    def __init__(self, sectors: int = 16, edges: Sequence[float] = RANGE_EDGES, channels: int = 16,
                 feature_dim: int = 64, value_dims: Sequence[int] = (150, 100, 1)) -> None:
        super().__init__()
        self.sectors, self.edges = sectors, tuple(edges)
        bins = len(edges) - 1
        self.conv1 = nn.Conv2d(3, channels, 3)
        self.conv2 = nn.Conv2d(channels, channels, 3)
        self.project = nn.Linear(channels * sectors * bins, feature_dim)
        self.value = mlp(feature_dim + ROBOT_DIM, value_dims)

    @staticmethod
    def _pad(x: torch.Tensor) -> torch.Tensor:
        x = nn.functional.pad(x, (0, 0, 1, 1), mode="circular")  # sectors wrap around
        return nn.functional.pad(x, (1, 1, 0, 0))  # range does not

    def forward(self, rows: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:  # noqa: D102
        grid = angular_grid(rows, mask, self.sectors, self.edges)
        x = torch.relu(self.conv1(self._pad(grid)))
        x = torch.relu(self.conv2(self._pad(x)))
        features = torch.relu(self.project(x.flatten(1)))
        return self.value(torch.cat([features, rows[:, 0, :ROBOT_DIM]], dim=-1)).squeeze(-1)
