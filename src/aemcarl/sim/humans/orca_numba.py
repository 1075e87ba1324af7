"""A compiled float32 ORCA, operation for operation the RVO2 2.0 library's (agents only, no obstacles).

Why: each call into RVO2 through Python costs ~0.3 us and a step of B envs needs ~8 calls per
agent; this kernel takes every agent of every env in one call. It reproduces RVO2's
`Agent::computeNeighbors` (the `max_neighbors` nearest within `neighbor_dist`, in insertion-sorted
order), `computeNewVelocity` and `linearProgram1-3` in float32 with RVO2's operation order
(division as multiplication by a reciprocal, as its `Vector2::operator/` does). It is checked
bit for bit against the RVO2 library (`tests/sim/test_orca_backends.py`): equal up to exact
distance ties in the neighbour order, which RVO2's k-d tree breaks by its own traversal.
"""

from __future__ import annotations

import numba
import numpy as np

F0 = np.float32(0.0)
F1 = np.float32(1.0)
HALF = np.float32(0.5)
EPS = np.float32(1e-5)


@numba.njit(cache=True, inline="always")
def _det(ax, ay, bx, by):
    return ax * by - ay * bx


@numba.njit(cache=True)
def _lp1(lines, line_no, radius, opt_x, opt_y, direction_opt, result):
    dx, dy, px, py = lines[line_no, 0], lines[line_no, 1], lines[line_no, 2], lines[line_no, 3]
    dot = px * dx + py * dy
    disc = dot * dot + radius * radius - (px * px + py * py)
    if disc < F0:
        return False
    sq = np.sqrt(disc)
    t_left = -dot - sq
    t_right = -dot + sq
    for i in range(line_no):
        denominator = _det(dx, dy, lines[i, 0], lines[i, 1])
        numerator = _det(lines[i, 0], lines[i, 1], px - lines[i, 2], py - lines[i, 3])
        if abs(denominator) <= EPS:
            if numerator < F0:
                return False
            continue
        t = numerator / denominator
        if denominator >= F0:
            t_right = min(t_right, t)
        else:
            t_left = max(t_left, t)
        if t_left > t_right:
            return False
    if direction_opt:
        if opt_x * dx + opt_y * dy > F0:
            result[0] = px + t_right * dx
            result[1] = py + t_right * dy
        else:
            result[0] = px + t_left * dx
            result[1] = py + t_left * dy
    else:
        t = dx * (opt_x - px) + dy * (opt_y - py)
        if t < t_left:
            result[0] = px + t_left * dx
            result[1] = py + t_left * dy
        elif t > t_right:
            result[0] = px + t_right * dx
            result[1] = py + t_right * dy
        else:
            result[0] = px + t * dx
            result[1] = py + t * dy
    return True


@numba.njit(cache=True)
def _lp2(lines, n_lines, radius, opt_x, opt_y, direction_opt, result):
    if direction_opt:
        result[0] = opt_x * radius
        result[1] = opt_y * radius
    elif opt_x * opt_x + opt_y * opt_y > radius * radius:
        inv = F1 / np.sqrt(opt_x * opt_x + opt_y * opt_y)
        result[0] = (opt_x * inv) * radius
        result[1] = (opt_y * inv) * radius
    else:
        result[0] = opt_x
        result[1] = opt_y
    temp = np.empty(2, dtype=np.float32)
    for i in range(n_lines):
        if _det(lines[i, 0], lines[i, 1], lines[i, 2] - result[0], lines[i, 3] - result[1]) > F0:
            temp[0], temp[1] = result[0], result[1]
            if not _lp1(lines, i, radius, opt_x, opt_y, direction_opt, result):
                result[0], result[1] = temp[0], temp[1]
                return i
    return n_lines


@numba.njit(cache=True)
def _lp3(lines, n_lines, begin, radius, result):
    distance = F0
    proj = np.empty((n_lines, 4), dtype=np.float32)
    temp = np.empty(2, dtype=np.float32)
    for i in range(begin, n_lines):
        dix, diy, pix, piy = lines[i, 0], lines[i, 1], lines[i, 2], lines[i, 3]
        if _det(dix, diy, pix - result[0], piy - result[1]) > distance:
            count = 0
            for j in range(i):
                djx, djy, pjx, pjy = lines[j, 0], lines[j, 1], lines[j, 2], lines[j, 3]
                determinant = _det(dix, diy, djx, djy)
                if abs(determinant) <= EPS:
                    if dix * djx + diy * djy > F0:
                        continue
                    qx = HALF * (pix + pjx)
                    qy = HALF * (piy + pjy)
                else:
                    s = _det(djx, djy, pix - pjx, piy - pjy) / determinant
                    qx = pix + s * dix
                    qy = piy + s * diy
                ex, ey = djx - dix, djy - diy
                inv = F1 / np.sqrt(ex * ex + ey * ey)
                proj[count, 0] = ex * inv
                proj[count, 1] = ey * inv
                proj[count, 2] = qx
                proj[count, 3] = qy
                count += 1
            temp[0], temp[1] = result[0], result[1]
            if _lp2(proj, count, radius, -diy, dix, True, result) < count:
                result[0], result[1] = temp[0], temp[1]
            distance = _det(dix, diy, pix - result[0], piy - result[1])


@numba.njit(cache=True)
def _solve_world(
    pos, vel, radius, max_speed, pref, group_start, solve, time_step, neighbor_dist, max_neighbors,
    time_horizon,
):
    """New velocities (M, 2) float32 of agents `solve`d; agents of group g are rows group_start[g]..[g+1]-1."""
    m = pos.shape[0]
    out = np.zeros((m, 2), dtype=np.float32)
    inv_horizon = F1 / time_horizon
    inv_step = F1 / time_step
    range_sq0 = neighbor_dist * neighbor_dist
    nb_idx = np.empty(max_neighbors, dtype=np.int64)
    nb_dist = np.empty(max_neighbors, dtype=np.float32)
    lines = np.empty((max_neighbors, 4), dtype=np.float32)
    result = np.empty(2, dtype=np.float32)
    for g in range(group_start.shape[0] - 1):
        lo, hi = group_start[g], group_start[g + 1]
        for a in range(lo, hi):
            if not solve[a]:
                continue
            ax, ay = pos[a, 0], pos[a, 1]
            # neighbours: insertion-sorted by squared distance, as Agent::insertAgentNeighbor
            count = 0
            range_sq = range_sq0
            for o in range(lo, hi):
                if o == a:
                    continue
                rx, ry = ax - pos[o, 0], ay - pos[o, 1]
                dist_sq = rx * rx + ry * ry
                if dist_sq < range_sq:
                    if count < max_neighbors:
                        count += 1
                    i = count - 1
                    while i != 0 and dist_sq < nb_dist[i - 1]:
                        nb_dist[i] = nb_dist[i - 1]
                        nb_idx[i] = nb_idx[i - 1]
                        i -= 1
                    nb_dist[i] = dist_sq
                    nb_idx[i] = o
                    if count == max_neighbors:
                        range_sq = nb_dist[count - 1]
            vx, vy, ra = vel[a, 0], vel[a, 1], radius[a]
            for k in range(count):
                o = nb_idx[k]
                rpx, rpy = pos[o, 0] - ax, pos[o, 1] - ay
                rvx, rvy = vx - vel[o, 0], vy - vel[o, 1]
                dist_sq = rpx * rpx + rpy * rpy
                comb = ra + radius[o]
                comb_sq = comb * comb
                if dist_sq > comb_sq:
                    wx, wy = rvx - inv_horizon * rpx, rvy - inv_horizon * rpy
                    w_len_sq = wx * wx + wy * wy
                    dot = wx * rpx + wy * rpy
                    if dot < F0 and dot * dot > comb_sq * w_len_sq:
                        w_len = np.sqrt(w_len_sq)
                        inv = F1 / w_len
                        ux_, uy_ = wx * inv, wy * inv
                        dirx, diry = uy_, -ux_
                        scale = comb * inv_horizon - w_len
                        ux, uy = scale * ux_, scale * uy_
                    else:
                        leg = np.sqrt(dist_sq - comb_sq)
                        inv = F1 / dist_sq
                        if _det(rpx, rpy, wx, wy) > F0:
                            dirx = (rpx * leg - rpy * comb) * inv
                            diry = (rpx * comb + rpy * leg) * inv
                        else:
                            dirx = -((rpx * leg + rpy * comb) * inv)
                            diry = -((-rpx * comb + rpy * leg) * inv)
                        proj = rvx * dirx + rvy * diry
                        ux, uy = proj * dirx - rvx, proj * diry - rvy
                else:
                    wx, wy = rvx - inv_step * rpx, rvy - inv_step * rpy
                    w_len = np.sqrt(wx * wx + wy * wy)
                    if w_len == F0:  # the same point and velocity: RVO2 divides by zero (NaN); push apart along x
                        ux_, uy_ = (F1 if a < o else -F1), F0
                    else:
                        inv = F1 / w_len
                        ux_, uy_ = wx * inv, wy * inv
                    dirx, diry = uy_, -ux_
                    scale = comb * inv_step - w_len
                    ux, uy = scale * ux_, scale * uy_
                lines[k, 0] = dirx
                lines[k, 1] = diry
                lines[k, 2] = vx + HALF * ux
                lines[k, 3] = vy + HALF * uy
            fail = _lp2(lines, count, max_speed[a], pref[a, 0], pref[a, 1], False, result)
            if fail < count:
                _lp3(lines, count, fail, max_speed[a], result)
            out[a, 0] = result[0]
            out[a, 1] = result[1]
    return out


@numba.njit(cache=True, nogil=True)
def orca_velocities(
    pos, vel, radius, max_speed, pref, present, solve, time_step, neighbor_dist, max_neighbors, time_horizon,
):
    """(B, A, 2) new velocities of agents `solve`d in B separate worlds of `present` agents.

    Inputs are float64 (B, A[, 2]) arrays, rounded to float32 on entry exactly as RVO2's
    `Vector2(float, float)` rounds Python floats; outputs are the float32 results widened to float64.
    """
    batch, agents = present.shape
    m = 0
    for b in range(batch):
        for a in range(agents):
            if present[b, a]:
                m += 1
    f_pos = np.empty((m, 2), dtype=np.float32)
    f_vel = np.empty((m, 2), dtype=np.float32)
    f_pref = np.empty((m, 2), dtype=np.float32)
    f_radius = np.empty(m, dtype=np.float32)
    f_speed = np.empty(m, dtype=np.float32)
    f_solve = np.empty(m, dtype=np.bool_)
    group_start = np.zeros(batch + 1, dtype=np.int64)
    row = 0
    for b in range(batch):
        for a in range(agents):
            if present[b, a]:
                for d in range(2):
                    f_pos[row, d] = np.float32(pos[b, a, d])
                    f_vel[row, d] = np.float32(vel[b, a, d])
                    f_pref[row, d] = np.float32(pref[b, a, d])
                f_radius[row] = np.float32(radius[b, a])
                f_speed[row] = np.float32(max_speed[b, a])
                f_solve[row] = solve[b, a]
                row += 1
        group_start[b + 1] = row
    flat = _solve_world(f_pos, f_vel, f_radius, f_speed, f_pref, group_start, f_solve, np.float32(time_step),
                        np.float32(neighbor_dist), max_neighbors, np.float32(time_horizon))
    out = np.zeros((batch, agents, 2))
    row = 0
    for b in range(batch):
        for a in range(agents):
            if present[b, a]:
                if solve[b, a]:
                    out[b, a, 0] = flat[row, 0]
                    out[b, a, 1] = flat[row, 1]
                row += 1
    return out


@numba.njit(cache=True, inline="always")
def _toward(ox, oy):
    """CrowdNav's ORCA preferred velocity: the goal offset, normalised only beyond 1 m."""
    speed = np.sqrt(ox * ox + oy * oy)
    if speed > 1:
        return ox / speed, oy / speed
    return ox, oy


@numba.njit(cache=True)
def human_world(
    human_pos, human_vel, human_goal, human_radius, human_v_pref, human_mask, robot_pos, robot_vel,
    robot_radius, robot_visible,
):
    """ORCA worlds of the humans (B, N [+ 1 visible robot]): pos, vel, radius, max speed, pref, present, solve."""
    batch, n = human_mask.shape
    agents = n + 1 if robot_visible else n
    pos = np.zeros((batch, agents, 2))
    vel = np.zeros((batch, agents, 2))
    pref = np.zeros((batch, agents, 2))
    radius = np.zeros((batch, agents))
    speed = np.zeros((batch, agents))
    present = np.zeros((batch, agents), dtype=np.bool_)
    for b in range(batch):
        for i in range(n):
            pos[b, i], vel[b, i] = human_pos[b, i], human_vel[b, i]
            radius[b, i], speed[b, i] = human_radius[b, i] + 0.01, human_v_pref[b, i]
            pref[b, i, 0], pref[b, i, 1] = _toward(human_goal[b, i, 0] - human_pos[b, i, 0],
                                                   human_goal[b, i, 1] - human_pos[b, i, 1])
            present[b, i] = not human_mask[b, i]
        if robot_visible:  # seen at its current velocity, its own goal unknown to the humans
            pos[b, n], vel[b, n] = robot_pos[b], robot_vel[b]
            radius[b, n], speed[b, n] = robot_radius[b] + 0.01, 1.0
            present[b, n] = True
    solve = present.copy()
    if robot_visible:
        solve[:, n] = False
    return pos, vel, radius, speed, pref, present, solve


@numba.njit(cache=True)
def robot_world(
    robot_pos, robot_vel, robot_goal, robot_radius, robot_v_pref, human_pos, human_vel, human_radius, human_mask,
    safety_space,
):
    """ORCA worlds of the robot (agent 0) among the observed humans, whose goals it does not know."""
    batch, n = human_mask.shape
    pos = np.zeros((batch, n + 1, 2))
    vel = np.zeros((batch, n + 1, 2))
    pref = np.zeros((batch, n + 1, 2))
    radius = np.zeros((batch, n + 1))
    speed = np.ones((batch, n + 1))
    present = np.zeros((batch, n + 1), dtype=np.bool_)
    solve = np.zeros((batch, n + 1), dtype=np.bool_)
    for b in range(batch):
        pos[b, 0], vel[b, 0] = robot_pos[b], robot_vel[b]
        radius[b, 0], speed[b, 0] = robot_radius[b] + 0.01 + safety_space, robot_v_pref[b]
        pref[b, 0, 0], pref[b, 0, 1] = _toward(robot_goal[b, 0] - robot_pos[b, 0], robot_goal[b, 1] - robot_pos[b, 1])
        present[b, 0], solve[b, 0] = True, True
        for i in range(n):
            pos[b, i + 1], vel[b, i + 1] = human_pos[b, i], human_vel[b, i]
            radius[b, i + 1] = human_radius[b, i] + 0.01 + safety_space
            present[b, i + 1] = not human_mask[b, i]
    return pos, vel, radius, speed, pref, present, solve
