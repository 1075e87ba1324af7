"""Helbing's social force model, batched in numpy.

D. Helbing and P. Molnar, "Social force model for pedestrian dynamics", Phys. Rev. E 51, 1995,
with the circular repulsion and anisotropic field of view of Helbing, Farkas and Vicsek (Nature
2000) / Johansson et al. (2007). Per unit mass:

    a_i = (v0_i e_i - v_i) / tau + sum_j A exp((r_ij - d_ij) / B) w(phi_ij) n_ij

with e_i the goal direction (shrinking within 1 m of the goal, as ORCA humans do), r_ij the sum
of radii, d_ij the centre distance, n_ij the unit vector from j to i and
w = lambda + (1 - lambda) (1 + cos phi_ij) / 2 the weight of neighbours in front.
Speeds are capped at v_pref.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aemcarl.sim.config import SimConfig
from aemcarl.sim.humans.base import HumanStep, goal_direction, integrate, register
from aemcarl.sim.state import CrowdState


@dataclass(frozen=True)
class SocialForceParams:
    """Model constants (paper symbols in brackets)."""

    relaxation_time: float = 0.5
    """[tau] s to reach the desired velocity."""
    strength: float = 2.0
    """[A] m/s^2 repulsion at contact."""
    range: float = 0.3
    """[B] m decay length of the repulsion."""
    anisotropy: float = 0.35
    """[lambda] weight of neighbours behind (1 = isotropic)."""


def social_force_acceleration(
    pos: np.ndarray, vel: np.ndarray, desired_vel: np.ndarray, radius: np.ndarray, absent: np.ndarray,
    params: SocialForceParams = SocialForceParams(),  # noqa: B008
) -> np.ndarray:
    """(B, M, 2) accelerations of M agents; `absent` (B, M) agents exert and feel nothing."""
    drive = (desired_vel - vel) / params.relaxation_time
    delta = pos[:, :, None, :] - pos[:, None, :, :]  # i minus j
    dist = np.sqrt((delta * delta).sum(-1))
    normal = delta / np.maximum(dist, 1e-9)[..., None]
    radii = radius[:, :, None] + radius[:, None, :]
    magnitude = params.strength * np.exp((radii - dist) / params.range)
    speed = np.sqrt((vel * vel).sum(-1))
    heading = vel / np.maximum(speed, 1e-9)[..., None]
    cos_phi = -(heading[:, :, None, :] * normal).sum(-1)  # > 0 when j is ahead of i
    weight = params.anisotropy + (1 - params.anisotropy) * (1 + cos_phi) / 2
    pair = ~(absent[:, :, None] | absent[:, None, :]) & ~np.eye(pos.shape[1], dtype=bool)
    repulsion = np.where(pair[..., None], (magnitude * weight)[..., None] * normal, 0.0).sum(axis=2)
    return np.where(absent[..., None], 0.0, drive + repulsion)


@register("social_force")
class SocialForceHumans:
    """Humans driven by social forces; the visible robot repels them like another pedestrian."""

    def __init__(self, cfg: SimConfig, params: SocialForceParams | None = None) -> None:
        self.cfg = cfg
        self.params = params or SocialForceParams()

    def step(self, state: CrowdState) -> HumanStep:
        """Semi-implicit Euler step of `social_force_acceleration`."""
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
        new_vel = state.human_vel + accel * dt
        speed = np.sqrt((new_vel * new_vel).sum(-1))
        cap = np.minimum(1.0, state.human_v_pref / np.maximum(speed, 1e-12))
        return integrate(state, new_vel * cap[..., None], dt)
