"""How humans that are not ORCA's meet static obstacles: a wall force and a hard slide rule.

ORCA humans avoid obstacles inside their linear program (RVO2's rule, `orca_numba`). The other
models get two things here:

- `wall_repulsion`: Helbing and Molnar's wall term for social-force pedestrians, a push of
  `strength * exp((r - d) / range)` away from the nearest point of every edge closer than `reach`;
- `slide_along_walls`: the hard rule every velocity model ends with. A human whose step would bring
  its disc within its radius of an edge keeps only the velocity component along that edge (it slides);
  if sliding still enters an obstacle (a corner), it stops for this step. A human therefore never
  ends a step inside an obstacle, and a linear walker aimed at a wall slides along it or waits.
"""

from __future__ import annotations

import numba
import numpy as np

from aemcarl.sim.kernels import closest_on_segment
from aemcarl.sim.state import CrowdState

WALL_STRENGTH = 5.0
"""m/s^2 of the wall push at contact (the social force's person-person strength)."""
WALL_RANGE = 0.2
"""m decay length of the wall push (Helbing and Molnar's R)."""
WALL_REACH = 2.0
"""m beyond which an edge exerts no force."""


@numba.njit(cache=True)
def _nearest_gap(px, py, radius, vertices, following):
    """(gap, nx, ny): the smallest edge distance minus radius at (px, py) and the unit push away from that edge."""
    best, nx, ny = np.inf, 0.0, 0.0
    for v in range(following.shape[0]):
        n = following[v]
        if n < 0:
            continue
        cx, cy = closest_on_segment(px, py, vertices[v, 0], vertices[v, 1], vertices[n, 0], vertices[n, 1])
        dx, dy = px - cx, py - cy
        d = np.sqrt(dx * dx + dy * dy)
        if d - radius < best:
            best = d - radius
            if d > 0:
                nx, ny = dx / d, dy / d
    return best, nx, ny


@numba.njit(cache=True)
def slide_kernel(pos, vel, radius, mask, vertices, following, dt):
    """(B, N, 2) velocities that keep every human's disc out of every obstacle edge over the step."""
    out = vel.copy()
    for b in range(pos.shape[0]):
        if following.shape[1] == 0:
            continue
        for i in range(pos.shape[1]):
            if mask[b, i]:
                continue
            vx, vy = out[b, i, 0], out[b, i, 1]
            for _ in range(2):  # one slide, then a second for a corner
                gap, nx, ny = _nearest_gap(pos[b, i, 0] + vx * dt, pos[b, i, 1] + vy * dt, radius[b, i],
                                           vertices[b], following[b])
                if gap >= 0:
                    break
                into = vx * nx + vy * ny
                if into < 0:
                    vx, vy = vx - into * nx, vy - into * ny
                else:  # already moving away yet inside: the slide cannot help
                    vx, vy = 0.0, 0.0
            gap, _, _ = _nearest_gap(pos[b, i, 0] + vx * dt, pos[b, i, 1] + vy * dt, radius[b, i],
                                     vertices[b], following[b])
            if gap < 0:
                vx, vy = 0.0, 0.0
            out[b, i, 0], out[b, i, 1] = vx, vy
    return out


@numba.njit(cache=True)
def repulsion_kernel(pos, radius, mask, vertices, following, strength, decay, reach):
    """(B, N, 2) wall accelerations: from each edge within `reach`, strength exp((r - d) / decay) away from it."""
    out = np.zeros(pos.shape)
    for b in range(pos.shape[0]):
        for i in range(pos.shape[1]):
            if mask[b, i]:
                continue
            px, py = pos[b, i, 0], pos[b, i, 1]
            for v in range(following.shape[1]):
                n = following[b, v]
                if n < 0 or (following[b, n] == v and n < v):  # a wall's reverse edge pushes once
                    continue
                cx, cy = closest_on_segment(px, py, vertices[b, v, 0], vertices[b, v, 1], vertices[b, n, 0],
                                            vertices[b, n, 1])
                dx, dy = px - cx, py - cy
                d = np.sqrt(dx * dx + dy * dy)
                if d > reach or d == 0:
                    continue
                push = strength * np.exp((radius[b, i] - d) / decay)
                out[b, i, 0] += push * dx / d
                out[b, i, 1] += push * dy / d
    return out


def slide_along_walls(state: CrowdState, velocities: np.ndarray, dt: float) -> np.ndarray:
    """Velocities (B, N, 2) with every step that would enter an obstacle turned into a slide or a stop."""
    if state.obstacle_slots == 0:
        return velocities
    return slide_kernel(state.human_pos, np.ascontiguousarray(velocities, dtype=np.float64), state.human_radius,
                        state.human_mask, state.obstacle_vertices, state.obstacle_next, dt)


def wall_repulsion(state: CrowdState) -> np.ndarray:
    """(B, N, 2) social-force wall accelerations of every human (zeros on an open plane)."""
    if state.obstacle_slots == 0:
        return np.zeros(state.human_pos.shape)
    return repulsion_kernel(state.human_pos, state.human_radius, state.human_mask, state.obstacle_vertices,
                            state.obstacle_next, WALL_STRENGTH, WALL_RANGE, WALL_REACH)
