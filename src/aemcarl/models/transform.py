"""The one robot-centric transform (CrowdNav's `rotate`) and LM-SARL's local maps, batched in torch.

Frame: origin at the robot, x-axis from the robot to its goal. The row layout it writes is
defined in `aemcarl.models.rows`. It lives with the networks (torch, no simulator) so that every
layer above, the planner, the trainer and the env wrappers, shares this one transform.
"""

from __future__ import annotations

import torch

from aemcarl.models.rows import ROBOT_DIM, WORLD_ROBOT_DIM


def robot_centric(robot: torch.Tensor, humans: torch.Tensor, unicycle: bool = False) -> torch.Tensor:
    """(..., N, 13) rows from robot full states (..., 9) and human observable states (..., N, 5).

    Robot fields: px, py, vx, vy, radius, gx, gy, v_pref, theta; human fields: px, py, vx, vy, radius.
    """
    dx, dy = robot[..., 5] - robot[..., 0], robot[..., 6] - robot[..., 1]
    rot = torch.atan2(dy, dx)
    cos, sin = torch.cos(rot), torch.sin(rot)
    d_goal = torch.sqrt(dx * dx + dy * dy)
    vx = robot[..., 2] * cos + robot[..., 3] * sin
    vy = robot[..., 3] * cos - robot[..., 2] * sin
    theta = robot[..., 8] - rot if unicycle else torch.zeros_like(rot)
    robot_part = torch.stack([d_goal, robot[..., 7], theta, robot[..., 4], vx, vy], dim=-1)
    c, s = cos[..., None], sin[..., None]
    rel_x = humans[..., 0] - robot[..., None, 0]
    rel_y = humans[..., 1] - robot[..., None, 1]
    px1 = rel_x * c + rel_y * s
    py1 = rel_y * c - rel_x * s
    vx1 = humans[..., 2] * c + humans[..., 3] * s
    vy1 = humans[..., 3] * c - humans[..., 2] * s
    radius1 = humans[..., 4]
    distance = torch.sqrt(rel_x * rel_x + rel_y * rel_y)
    human_part = torch.stack(
        [px1, py1, vx1, vy1, radius1, distance, robot[..., None, 4] + radius1], dim=-1
    )
    return torch.cat([robot_part[..., None, :].expand(*human_part.shape[:-1], ROBOT_DIM), human_part], dim=-1)


def world_frame(robot: torch.Tensor, humans: torch.Tensor) -> torch.Tensor:
    """(..., N, 14) rows [robot full state (9) | human observable state (5)], untransformed.

    RGL's input; kept to show the robot-centric rows are no worse (policy `rgl_linear_world`).
    """
    return torch.cat([robot[..., None, :].expand(*humans.shape[:-1], WORLD_ROBOT_DIM), humans], dim=-1)


def local_maps(humans: torch.Tensor, mask: torch.Tensor, cell_num: int = 4, cell_size: float = 1.0) -> torch.Tensor:
    """(..., N, cell_num^2 * 3) LM-SARL maps: around each human, in its velocity frame, the other humans.

    Per cell, interleaved: occupancy (1 if anyone), and their mean velocity (vx, vy) in the frame of
    the human's velocity (CrowdNav's `build_occupancy_maps` with 3 channels). Padded humans
    (`mask` True) appear in no map and get zero maps.
    """
    pos, vel = humans[..., 0:2], humans[..., 2:4]
    rel = pos[..., None, :, :] - pos[..., :, None, :]  # [.., i, j] = p_j - p_i
    heading = torch.atan2(vel[..., 1], vel[..., 0])  # (..., N)
    rotation = torch.atan2(rel[..., 1], rel[..., 0]) - heading[..., :, None]
    distance = torch.sqrt((rel * rel).sum(-1))
    ox, oy = torch.cos(rotation) * distance, torch.sin(rotation) * distance
    ix = torch.floor(ox / cell_size + cell_num / 2)
    iy = torch.floor(oy / cell_size + cell_num / 2)
    n = humans.shape[-2]
    eye = torch.eye(n, dtype=torch.bool, device=humans.device)
    valid = (ix >= 0) & (ix < cell_num) & (iy >= 0) & (iy < cell_num) & ~eye
    valid = valid & ~mask[..., None, :] & ~mask[..., :, None]
    index = (cell_num * iy + ix).clamp(0, cell_num**2 - 1).long()
    onehot = torch.nn.functional.one_hot(index, cell_num**2).to(humans.dtype) * valid[..., None]  # (.., i, j, C)
    speed = torch.sqrt((vel * vel).sum(-1))
    v_rot = torch.atan2(vel[..., 1], vel[..., 0])[..., None, :] - heading[..., :, None]  # (.., i, j)
    other_vx = torch.cos(v_rot) * speed[..., None, :]
    other_vy = torch.sin(v_rot) * speed[..., None, :]
    count = onehot.sum(-2)  # (.., i, C)
    mean_vx = (onehot * other_vx[..., None]).sum(-2) / count.clamp(min=1)
    mean_vy = (onehot * other_vy[..., None]).sum(-2) / count.clamp(min=1)
    occupancy = (count > 0).to(humans.dtype)
    return torch.stack([occupancy, mean_vx, mean_vy], dim=-1).flatten(-2)


def from_robot_frame(robot: torch.Tensor, local: torch.Tensor) -> torch.Tensor:
    """World-frame (..., N, 4) px, py, vx, vy of robot-frame ones (the inverse of `robot_centric`'s frame)."""
    dx, dy = robot[..., 5] - robot[..., 0], robot[..., 6] - robot[..., 1]
    rot = torch.atan2(dy, dx)
    c, s = torch.cos(rot)[..., None], torch.sin(rot)[..., None]
    px, py, vx, vy = local.unbind(-1)
    return torch.stack([robot[..., None, 0] + px * c - py * s, robot[..., None, 1] + px * s + py * c,
                        vx * c - vy * s, vx * s + vy * c], dim=-1)
