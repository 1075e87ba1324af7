"""AEMCARL's adaptive collision-probability reward (paper Eq. 9-10), computed in closed form.

r = +1 on arrival, -0.25 on collision, otherwise -0.25 * beta * p_collision, where

    p_collision = sum_i  integral over (robot coverage disc  intersect  support disc of human i) of
                  N(x - x_i; sigma_xy) N(y - y_i; sigma_xy) N(wrap(theta(x, y) - theta_i); sigma_theta) dx dy

theta(x, y) is the direction from human i to (x, y), theta_i its heading; its support disc has radius
|v_i| dt_obstacle around its current position. The robot's coverage disc, for each candidate
velocity v, is centred at its predicted position p + v dt_agent with radius |v| dt_agent (paper:
"the radii of the circular area and phi_agent are v_o dt_obstacle and v_a dt_agent"); a robot
that stops covers nothing.

No grid: in polar coordinates about the human the position Gaussian integrates radially in closed
form, (1 / 2 pi) [exp(-a^2 / 2 sigma^2) - exp(-b^2 / 2 sigma^2)] for the part [a, b] of the ray at
angle phi inside both discs, leaving a 1-D integral over phi, taken by Gauss-Legendre quadrature
over the angular window in which the ray meets the coverage disc (phi = alpha + beta sin t, which
also tames the square-root behaviour at the window's edges). All candidates of all envs at once.
"""

from __future__ import annotations

import numba
import numpy as np

from aemcarl.sim.config import SimConfig
from aemcarl.sim.dynamics import Event, StepOutcome, is_collision
from aemcarl.sim.state import CrowdState

QUADRATURE_NODES = 32
_T, _W = np.polynomial.legendre.leggauss(QUADRATURE_NODES)
_T, _W = _T * (np.pi / 2), _W * (np.pi / 2)  # t in [-pi/2, pi/2]
_SIN_T, _COS_T_W = np.sin(_T), np.cos(_T) * _W


@numba.njit(cache=True)
def _mass(center, radius, human_pos, human_vel, human_mask, sigma_xy, sigma_theta, dt_obstacle, sin_t, cos_t_w):
    batch, k_count, n = center.shape[0], center.shape[1], human_pos.shape[1]
    out = np.zeros((batch, k_count))
    two_var = 2 * sigma_xy * sigma_xy
    two_var_theta = 2 * sigma_theta * sigma_theta
    norm_theta = 1.0 / (np.sqrt(2 * np.pi) * sigma_theta) / (2 * np.pi)
    for b in range(batch):
        for i in range(n):
            if human_mask[b, i]:
                continue
            vx, vy = human_vel[b, i, 0], human_vel[b, i, 1]
            rho = np.sqrt(vx * vx + vy * vy) * dt_obstacle
            if rho <= 0:
                continue
            heading = np.arctan2(vy, vx)
            hx, hy = human_pos[b, i, 0], human_pos[b, i, 1]
            for k in range(k_count):
                big_r = radius[b, k]
                if big_r <= 0:
                    continue
                wx, wy = hx - center[b, k, 0], hy - center[b, k, 1]
                dist = np.sqrt(wx * wx + wy * wy)
                if dist >= big_r + rho:  # the discs do not meet
                    continue
                alpha = np.arctan2(-wy, -wx)
                half = np.pi if dist <= big_r else np.arcsin(min(big_r / dist, 1.0))
                c0 = dist * dist - big_r * big_r
                total = 0.0
                for q in range(sin_t.shape[0]):
                    phi = alpha + half * sin_t[q]
                    proj = np.cos(phi) * wx + np.sin(phi) * wy
                    disc = proj * proj - c0
                    root = np.sqrt(disc) if disc > 0 else 0.0
                    lo = min(max(-proj - root, 0.0), rho)
                    hi = min(max(-proj + root, 0.0), rho)
                    if hi <= lo:
                        continue
                    radial = np.exp(-lo * lo / two_var) - np.exp(-hi * hi / two_var)
                    delta = (phi - heading + np.pi) % (2 * np.pi) - np.pi
                    total += radial * np.exp(-delta * delta / two_var_theta) * cos_t_w[q]
                out[b, k] += total * half * norm_theta
    return out


def collision_probability(
    center: np.ndarray, radius: np.ndarray, human_pos: np.ndarray, human_vel: np.ndarray, human_mask: np.ndarray,
    sigma_xy: float, sigma_theta: float, dt_obstacle: float,
) -> np.ndarray:
    """(B, K) predicted collision mass for coverage discs `center` (B, K, 2) of `radius` (B, K)."""
    return _mass(np.ascontiguousarray(center, dtype=np.float64), np.ascontiguousarray(radius, dtype=np.float64),
                 human_pos, human_vel, human_mask, sigma_xy, sigma_theta, dt_obstacle, _SIN_T, _COS_T_W)


class AdaptiveReward:
    """+1 arrival, -0.25 collision, otherwise -0.25 beta p_collision (defaults of the paper)."""

    def __init__(self, cfg: SimConfig) -> None:
        self.cfg = cfg.reward

    def __call__(self, state: CrowdState, outcome: StepOutcome) -> np.ndarray:
        """(B, K) rewards; p_collision uses each candidate's velocity and the humans' current state."""
        r = self.cfg
        vel = outcome.motion.vel
        center = state.robot_pos[:, None, :] + vel * r.dt_agent
        radius = np.sqrt((vel * vel).sum(-1)) * r.dt_agent
        p = collision_probability(center, radius, state.human_pos, state.human_vel, state.human_mask,
                                  r.sigma_xy, r.sigma_theta, r.dt_obstacle)
        shaped = r.collision_penalty * r.beta * p
        return np.select([outcome.event == Event.SUCCESS, is_collision(outcome.event)],
                         [r.success_reward, r.collision_penalty], default=shaped)

