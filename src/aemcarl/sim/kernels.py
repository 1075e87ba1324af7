"""Compiled loops behind `dynamics.evaluate_step` and `human_overlaps`.

Numpy spends microseconds per operation on arrays this small; one compiled pass over (B, K, N)
does the same IEEE float64 arithmetic in CrowdNav's operation order without that overhead.
"""

from __future__ import annotations

import numba
import numpy as np


def compiled_cache_present() -> bool:
    """Whether numba's on-disk cache already holds these kernels (else the first call compiles them)."""
    from pathlib import Path

    cache = Path(numba.config.CACHE_DIR) if numba.config.CACHE_DIR else Path(__file__).parent / "__pycache__"
    return cache.is_dir() and any(cache.rglob("kernels.step_outcome-*.nbi"))


@numba.njit(cache=True, inline="always")
def candidate_outcome(rx, ry, robot_theta, goal_x, goal_y, robot_radius, human_pos, human_vel, human_radius,
                      human_mask, a0, a1, unicycle, dt):
    """One candidate action from one robot state: (px, py, vx, vy, theta, clearance, collided, at goal).

    Holonomic (a0, a1) = (vx, vy); unicycle (a0, a1) = (speed, turn). The people (N, 2) are swept
    at their current velocities; the clearance is inf with nobody present. The one place of the
    protocol's step rule: the simulator, its lookahead and the clairvoyant search all call it.
    """
    if unicycle:
        heading = robot_theta + a1
        px = rx + np.cos(heading) * a0 * dt
        py = ry + np.sin(heading) * a0 * dt
        theta = heading % (2 * np.pi)
        svx, svy = a0 * np.cos(heading), a0 * np.sin(heading)
        vx, vy = a0 * np.cos(theta), a0 * np.sin(theta)
    else:
        vx, vy = a0, a1
        svx, svy = vx, vy
        px, py = rx + vx * dt, ry + vy * dt
        theta = robot_theta
    best = np.inf
    hit = False
    for i in range(human_pos.shape[0]):
        if human_mask[i]:
            continue
        hx, hy = human_pos[i, 0] - rx, human_pos[i, 1] - ry
        wx, wy = human_vel[i, 0] - svx, human_vel[i, 1] - svy
        ex, ey = hx + wx * dt, hy + wy * dt
        sx, sy = ex - hx, ey - hy
        denom = sx * sx + sy * sy
        u = 0.0
        if denom != 0:
            u = ((0 - hx) * sx + (0 - hy) * sy) / denom
            u = min(max(u, 0.0), 1.0)
        cx, cy = hx + u * sx, hy + u * sy
        clearance = np.sqrt(cx * cx + cy * cy) - human_radius[i] - robot_radius
        if clearance < 0:
            hit = True
        best = min(best, clearance)
    gx, gy = px - goal_x, py - goal_y
    at_goal = np.sqrt(gx * gx + gy * gy) < robot_radius
    return px, py, vx, vy, theta, best, hit, at_goal


@numba.njit(cache=True, inline="always")
def closest_on_segment(px, py, ax, ay, bx, by):
    """The point of the segment (a, b) closest to (px, py)."""
    sx, sy = bx - ax, by - ay
    denom = sx * sx + sy * sy
    u = 0.0
    if denom > 0:
        u = min(max(((px - ax) * sx + (py - ay) * sy) / denom, 0.0), 1.0)
    return ax + u * sx, ay + u * sy


@numba.njit(cache=True, inline="always")
def _point_segment(px, py, ax, ay, bx, by):
    """Distance from (px, py) to the segment (a, b)."""
    cx, cy = closest_on_segment(px, py, ax, ay, bx, by)
    return np.sqrt((cx - px) * (cx - px) + (cy - py) * (cy - py))


@numba.njit(cache=True, inline="always")
def segment_distance(p0x, p0y, p1x, p1y, ax, ay, bx, by):
    """Distance between the segments (p0, p1) and (a, b): 0 where they cross."""
    d1x, d1y, d2x, d2y = p1x - p0x, p1y - p0y, bx - ax, by - ay
    denom = d1x * d2y - d1y * d2x
    if denom != 0:
        t = ((ax - p0x) * d2y - (ay - p0y) * d2x) / denom
        u = ((ax - p0x) * d1y - (ay - p0y) * d1x) / denom
        if 0.0 <= t <= 1.0 and 0.0 <= u <= 1.0:
            return 0.0
    return min(min(_point_segment(p0x, p0y, ax, ay, bx, by), _point_segment(p1x, p1y, ax, ay, bx, by)),
               min(_point_segment(ax, ay, p0x, p0y, p1x, p1y), _point_segment(bx, by, p0x, p0y, p1x, p1y)))


@numba.njit(cache=True, inline="always")
def obstacle_clearance(rx, ry, px, py, robot_radius, vertices, following):
    """Smallest gap between the robot's disc swept from (rx, ry) to (px, py) and every obstacle edge.

    The robot-human sweep's rule for static obstacles: inf with none, < 0 a collision.
    """
    best = np.inf
    for v in range(following.shape[0]):
        n = following[v]
        if n < 0:
            continue
        gap = segment_distance(rx, ry, px, py, vertices[v, 0], vertices[v, 1], vertices[n, 0], vertices[n, 1])
        best = min(best, gap - robot_radius)
    return best


@numba.njit(cache=True)
def step_outcome(
    robot_pos, robot_theta, robot_goal, robot_radius, human_pos, human_vel, human_radius, human_mask,
    time, actions, unicycle, dt, timeout_at, discomfort, timeout_first, obstacle_vertices, obstacle_next,
):
    """Robot motion, swept clearance minima (people, obstacles), collision, goal and event of (B, K) actions.

    A collision with a person outranks one with an obstacle in the same step (event 3 over 5).
    """
    batch, k_count = actions.shape[0], actions.shape[1]
    new_pos = np.empty((batch, k_count, 2))
    new_vel = np.empty((batch, k_count, 2))
    new_theta = np.empty((batch, k_count))
    d_min = np.empty((batch, k_count))
    wall_min = np.full((batch, k_count), np.inf)
    collision = np.zeros((batch, k_count), dtype=np.bool_)
    reached = np.zeros((batch, k_count), dtype=np.bool_)
    event = np.zeros((batch, k_count), dtype=np.int64)
    walls = obstacle_next.shape[1] > 0
    for b in range(batch):
        timeout = time[b] >= timeout_at
        for k in range(k_count):
            px, py, vx, vy, theta, best, hit, at_goal = candidate_outcome(
                robot_pos[b, 0], robot_pos[b, 1], robot_theta[b], robot_goal[b, 0], robot_goal[b, 1], robot_radius[b],
                human_pos[b], human_vel[b], human_radius[b], human_mask[b], actions[b, k, 0], actions[b, k, 1],
                unicycle, dt)
            new_pos[b, k, 0], new_pos[b, k, 1] = px, py
            new_vel[b, k, 0], new_vel[b, k, 1] = vx, vy
            new_theta[b, k] = theta
            hit_wall = False
            if walls:
                gap = obstacle_clearance(robot_pos[b, 0], robot_pos[b, 1], px, py, robot_radius[b],
                                         obstacle_vertices[b], obstacle_next[b])
                wall_min[b, k] = gap
                hit_wall = gap < 0
            d_min[b, k], collision[b, k], reached[b, k] = best, hit or hit_wall, at_goal
            danger = best < discomfort
            crash = 3 if hit else 5 if hit_wall else 0
            if timeout_first:
                e = 4 if timeout else crash if crash else 2 if at_goal else 1 if danger else 0
            else:
                e = crash if crash else 2 if at_goal else 4 if timeout else 1 if danger else 0
            event[b, k] = e
    return new_pos, new_vel, new_theta, d_min, wall_min, collision, reached, event


@numba.njit(cache=True)
def overlap_counts(human_pos, human_radius, human_mask):
    """(B,) overlapping pairs of present humans."""
    batch, n = human_mask.shape
    out = np.zeros(batch, dtype=np.int64)
    for b in range(batch):
        for i in range(n):
            if human_mask[b, i]:
                continue
            for j in range(i + 1, n):
                if human_mask[b, j]:
                    continue
                dx, dy = human_pos[b, i, 0] - human_pos[b, j, 0], human_pos[b, i, 1] - human_pos[b, j, 1]
                if np.sqrt(dx * dx + dy * dy) - human_radius[b, i] - human_radius[b, j] < 0:
                    out[b] += 1
    return out
