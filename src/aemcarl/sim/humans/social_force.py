"""Helbing's social force model, batched in numpy.

D. Helbing and P. Molnar, "Social force model for pedestrian dynamics", Phys. Rev. E 51, 1995,
with the velocity-dependent elliptical repulsion ("specification II") and anisotropic field of view
of A. Johansson, D. Helbing, P. Shukla, "Specification of the social force pedestrian model by
evolutionary adjustment to video tracking data", Adv. Complex Syst. 10, 2007. Per unit mass:

    a_i = (v0_i e_i - v_i) / tau + sum_j A exp((r_ij - b_ij) / B) w(phi_ij) grad_d b_ij
    b_ij = 0.5 sqrt((|d| + |d - y|)^2 - |y|^2),  d = x_i - x_j,  y = (v_j - v_i) dt_s

with e_i the goal direction (shrinking within 1 m of the goal, as ORCA humans do), r_ij the sum
of radii and w = lambda + (1 - lambda) (1 + cos phi_ij) / 2 the weight of neighbours in front.
The ellipse stretched along the relative velocity makes pedestrians evade early. A perfectly
symmetric head-on pair still deadlocks in any deterministic social force model (real crowds break
the tie by convention), so, as a stated deviation, each repulsion gets a component of
`side_bias` times its size toward the walker's right (the pass-on-the-right convention).
Speeds are capped at v_pref. Static obstacles push with Helbing and Molnar's wall term and a step
never enters one (`walls`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aemcarl.sim.config import SimConfig
from aemcarl.sim.humans.base import HumanStep, goal_direction, integrate
from aemcarl.sim.humans.walls import slide_along_walls, wall_repulsion
from aemcarl.sim.state import CrowdState


@dataclass(frozen=True)
class SocialForceParams:
    """Model constants (paper symbols in brackets)."""

    relaxation_time: float = 0.5
    """[tau] s to reach the desired velocity."""
    strength: float = 5.0
    """[A] m/s^2 repulsion at contact."""
    range: float = 0.3
    """[B] m decay length of the repulsion."""
    anisotropy: float = 0.35
    """[lambda] weight of neighbours behind (1 = isotropic)."""
    lookahead: float = 0.5
    """[dt_s] s of relative motion the elliptical potential anticipates."""
    side_bias: float = 0.3
    """Share of each repulsion turned toward the walker's right (not in the papers; breaks head-on ties)."""


def social_force_acceleration(
    pos: np.ndarray, vel: np.ndarray, desired_vel: np.ndarray, radius: np.ndarray, absent: np.ndarray,
    params: SocialForceParams = SocialForceParams(),  # noqa: B008
) -> np.ndarray:
    """(B, M, 2) accelerations of M agents; `absent` (B, M) agents exert and feel nothing."""
    drive = (desired_vel - vel) / params.relaxation_time
    delta = pos[:, :, None, :] - pos[:, None, :, :]  # d = x_i - x_j
    dist = np.sqrt((delta * delta).sum(-1))
    normal = delta / np.maximum(dist, 1e-9)[..., None]
    y = (vel[:, None, :, :] - vel[:, :, None, :]) * params.lookahead  # (v_j - v_i) dt_s
    ahead = delta - y
    ahead_dist = np.sqrt((ahead * ahead).sum(-1))
    y_norm2 = (y * y).sum(-1)
    total = dist + ahead_dist
    semi_minor = 0.5 * np.sqrt(np.maximum(total * total - y_norm2, 1e-12))
    grad = (total / (4 * semi_minor))[..., None] * (normal + ahead / np.maximum(ahead_dist, 1e-9)[..., None])
    radii = radius[:, :, None] + radius[:, None, :]
    magnitude = params.strength * np.exp((radii - semi_minor) / params.range)
    speed = np.sqrt((vel * vel).sum(-1))
    heading = vel / np.maximum(speed, 1e-9)[..., None]
    cos_phi = -(heading[:, :, None, :] * normal).sum(-1)  # > 0 when j is ahead of i
    weight = params.anisotropy + (1 - params.anisotropy) * (1 + cos_phi) / 2
    right = np.stack([heading[..., 1], -heading[..., 0]], axis=-1)[:, :, None, :]  # walker i's right
    size = np.sqrt((grad * grad).sum(-1, keepdims=True))
    grad = grad + params.side_bias * size * right
    pair = ~(absent[:, :, None] | absent[:, None, :]) & ~np.eye(pos.shape[1], dtype=bool)
    repulsion = np.where(pair[..., None], (magnitude * weight)[..., None] * grad, 0.0).sum(axis=2)
    return np.where(absent[..., None], 0.0, drive + repulsion)


class SocialForceHumans:
    """Humans driven by social forces; the visible robot repels them like another pedestrian."""

    def __init__(self, cfg: SimConfig, params: SocialForceParams | None = None) -> None:
        self.cfg = cfg
        self.params = params or SocialForceParams()

    def step(self, state: CrowdState) -> HumanStep:
        """Semi-implicit Euler step of `social_force_acceleration`, walls pushing and then held (`walls`)."""
        dt = self.cfg.time_step
        desired = goal_direction(state) * state.human_v_pref[..., None]
        pos, vel, radius, absent = state.human_pos, state.human_vel, state.human_radius, state.human_mask
        if self.cfg.robot_visible:
            pos = np.concatenate([pos, state.robot_pos[:, None]], axis=1)
            vel = np.concatenate([vel, state.robot_vel[:, None]], axis=1)
            desired = np.concatenate([desired, state.robot_vel[:, None]], axis=1)
            radius = np.concatenate([radius, state.robot_radius[:, None]], axis=1)
            absent = np.concatenate([absent, np.zeros((state.batch_size, 1), dtype=bool)], axis=1)
        accel = social_force_acceleration(pos, vel, desired, radius, absent, self.params)[:, : state.human_num]
        if state.obstacle_slots:
            accel = accel + wall_repulsion(state)
        new_vel = state.human_vel + accel * dt
        speed = np.sqrt((new_vel * new_vel).sum(-1))
        cap = np.minimum(1.0, state.human_v_pref / np.maximum(speed, 1e-12))
        return integrate(state, slide_along_walls(state, new_vel * cap[..., None], dt), dt)
