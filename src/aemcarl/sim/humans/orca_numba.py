"""A compiled float32 ORCA, operation for operation the RVO2 2.0 library's, static obstacles included.

Why: each call into RVO2 through Python costs ~0.3 us and a step of B envs needs ~8 calls per
agent; this kernel takes every agent of every env in one call. It reproduces RVO2's
`Agent::computeNeighbors` (the `max_neighbors` nearest within `neighbor_dist`, in insertion-sorted
order; the obstacle edges its obstacle k-d tree returns), `computeNewVelocity` (obstacle lines first,
kept hard by `linearProgram3`) and `linearProgram1-3` in float32 with RVO2's operation order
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
INF = np.float32(np.inf)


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
def _lp3(lines, n_lines, n_obstacle, begin, radius, result):
    distance = F0
    proj = np.empty((n_lines, 4), dtype=np.float32)
    temp = np.empty(2, dtype=np.float32)
    for i in range(begin, n_lines):
        dix, diy, pix, piy = lines[i, 0], lines[i, 1], lines[i, 2], lines[i, 3]
        if _det(dix, diy, pix - result[0], piy - result[1]) > distance:
            for j in range(n_obstacle):  # obstacle lines stay hard constraints
                for d in range(4):
                    proj[j, d] = lines[j, d]
            count = n_obstacle
            for j in range(n_obstacle, i):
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
def _obstacle_neighbours(ax, ay, range_sq, point, nxt, tree, root, stack, nb_idx, nb_dist):
    """Obstacle edges near (ax, ay), sorted by squared distance, into `nb_idx`; returns their count.

    RVO2's `queryObstacleTreeRecursive` (near side first, an edge only when the agent is on its right)
    and `insertObstacleNeighbor`, the recursion as an explicit stack in the same order.
    """
    count = 0
    if root < 0:
        return 0
    stack[0, 0], stack[0, 1] = root, 0
    top = 1
    while top > 0:
        top -= 1
        node, stage = stack[top, 0], stack[top, 1]
        o1 = tree[node, 0]
        o2 = nxt[o1]
        vx, vy = point[o2, 0] - point[o1, 0], point[o2, 1] - point[o1, 1]
        left_of = _det(point[o1, 0] - ax, point[o1, 1] - ay, vx, vy)
        if stage == 0:
            stack[top, 0], stack[top, 1] = node, 1
            top += 1
            child = tree[node, 1] if left_of >= F0 else tree[node, 2]
            if child >= 0:
                stack[top, 0], stack[top, 1] = child, 0
                top += 1
            continue
        dist_sq_line = left_of * left_of / (vx * vx + vy * vy)
        if dist_sq_line < range_sq:
            if left_of < F0:
                r = ((ax - point[o1, 0]) * vx + (ay - point[o1, 1]) * vy) / (vx * vx + vy * vy)
                if r < F0:
                    dx, dy = ax - point[o1, 0], ay - point[o1, 1]
                elif r > F1:
                    dx, dy = ax - point[o2, 0], ay - point[o2, 1]
                else:
                    dx, dy = ax - (point[o1, 0] + r * vx), ay - (point[o1, 1] + r * vy)
                dist_sq = dx * dx + dy * dy
                if dist_sq < range_sq:
                    i = count
                    count += 1
                    while i != 0 and dist_sq < nb_dist[i - 1]:
                        nb_dist[i] = nb_dist[i - 1]
                        nb_idx[i] = nb_idx[i - 1]
                        i -= 1
                    nb_dist[i] = dist_sq
                    nb_idx[i] = o1
            child = tree[node, 2] if left_of >= F0 else tree[node, 1]
            if child >= 0:
                stack[top, 0], stack[top, 1] = child, 0
                top += 1
    return count


@numba.njit(cache=True, inline="always")
def _put(lines, n, dx, dy, px, py):
    lines[n, 0], lines[n, 1], lines[n, 2], lines[n, 3] = dx, dy, px, py
    return n + 1


@numba.njit(cache=True, inline="always")
def _legs(rx, ry, dist_sq, radius_sq, ra):
    """The left and right tangent legs (unit, float32) from the agent to a vertex at (rx, ry), as RVO2 forms them."""
    leg = np.sqrt(dist_sq - radius_sq)
    inv = F1 / dist_sq
    return ((rx * leg - ry * ra) * inv, (rx * ra + ry * leg) * inv,
            (rx * leg + ry * ra) * inv, (-rx * ra + ry * leg) * inv)


@numba.njit(cache=True)
def _obstacle_lines(ax, ay, vx, vy, ra, inv_tho, point, direction, nxt, prev, convex, nb_idx, n_nb, lines):
    """RVO2's obstacle ORCA lines of one agent (`Agent::computeNewVelocity`, first part); returns their count."""
    n = 0
    radius_sq = ra * ra
    scale = ra * inv_tho
    for k in range(n_nb):
        o1 = nb_idx[k]
        o2 = nxt[o1]
        r1x, r1y = point[o1, 0] - ax, point[o1, 1] - ay
        r2x, r2y = point[o2, 0] - ax, point[o2, 1] - ay
        covered = False
        for j in range(n):
            c1 = _det(inv_tho * r1x - lines[j, 2], inv_tho * r1y - lines[j, 3], lines[j, 0], lines[j, 1]) - inv_tho * ra
            c2 = _det(inv_tho * r2x - lines[j, 2], inv_tho * r2y - lines[j, 3], lines[j, 0], lines[j, 1]) - inv_tho * ra
            if c1 >= -EPS and c2 >= -EPS:
                covered = True
                break
        if covered:
            continue
        dist_sq1 = r1x * r1x + r1y * r1y
        dist_sq2 = r2x * r2x + r2y * r2y
        ox, oy = point[o2, 0] - point[o1, 0], point[o2, 1] - point[o1, 1]
        s = (-r1x * ox + -r1y * oy) / (ox * ox + oy * oy)
        lx, ly = -r1x - s * ox, -r1y - s * oy
        dist_sq_line = lx * lx + ly * ly
        if s < F0 and dist_sq1 <= radius_sq:  # collision with the left vertex
            if convex[o1]:
                inv = F1 / np.sqrt(r1y * r1y + r1x * r1x)
                n = _put(lines, n, -r1y * inv, r1x * inv, F0, F0)
            continue
        if s > F1 and dist_sq2 <= radius_sq:  # collision with the right vertex
            if convex[o2] and _det(r2x, r2y, direction[o2, 0], direction[o2, 1]) >= F0:
                inv = F1 / np.sqrt(r2y * r2y + r2x * r2x)
                n = _put(lines, n, -r2y * inv, r2x * inv, F0, F0)
            continue
        if s >= F0 and s <= F1 and dist_sq_line <= radius_sq:  # collision with the edge
            n = _put(lines, n, -direction[o1, 0], -direction[o1, 1], F0, F0)
            continue
        if s < F0 and dist_sq_line <= radius_sq:  # seen obliquely: the left vertex defines the obstacle
            if not convex[o1]:
                continue
            o2 = o1
            llx, lly, rlx, rly = _legs(r1x, r1y, dist_sq1, radius_sq, ra)
        elif s > F1 and dist_sq_line <= radius_sq:  # the right vertex defines it
            if not convex[o2]:
                continue
            o1 = o2
            llx, lly, rlx, rly = _legs(r2x, r2y, dist_sq2, radius_sq, ra)
        else:
            if convex[o1]:
                llx, lly, _, _ = _legs(r1x, r1y, dist_sq1, radius_sq, ra)
            else:
                llx, lly = -direction[o1, 0], -direction[o1, 1]
            if convex[o2]:
                _, _, rlx, rly = _legs(r2x, r2y, dist_sq2, radius_sq, ra)
            else:
                rlx, rly = direction[o1, 0], direction[o1, 1]
        left_neighbour = prev[o1]
        left_foreign = False
        right_foreign = False
        if convex[o1] and _det(llx, lly, -direction[left_neighbour, 0], -direction[left_neighbour, 1]) >= F0:
            llx, lly = -direction[left_neighbour, 0], -direction[left_neighbour, 1]
            left_foreign = True
        if convex[o2] and _det(rlx, rly, direction[o2, 0], direction[o2, 1]) <= F0:
            rlx, rly = direction[o2, 0], direction[o2, 1]
            right_foreign = True
        lcx, lcy = inv_tho * (point[o1, 0] - ax), inv_tho * (point[o1, 1] - ay)
        rcx, rcy = inv_tho * (point[o2, 0] - ax), inv_tho * (point[o2, 1] - ay)
        cvx, cvy = rcx - lcx, rcy - lcy
        same = o1 == o2
        t = HALF if same else ((vx - lcx) * cvx + (vy - lcy) * cvy) / (cvx * cvx + cvy * cvy)
        t_left = (vx - lcx) * llx + (vy - lcy) * lly
        t_right = (vx - rcx) * rlx + (vy - rcy) * rly
        if (t < F0 and t_left < F0) or (same and t_left < F0 and t_right < F0):  # the left cut-off circle
            wx, wy = vx - lcx, vy - lcy
            inv = F1 / np.sqrt(wx * wx + wy * wy)
            ux, uy = wx * inv, wy * inv
            n = _put(lines, n, uy, -ux, lcx + scale * ux, lcy + scale * uy)
            continue
        if t > F1 and t_right < F0:  # the right cut-off circle
            wx, wy = vx - rcx, vy - rcy
            inv = F1 / np.sqrt(wx * wx + wy * wy)
            ux, uy = wx * inv, wy * inv
            n = _put(lines, n, uy, -ux, rcx + scale * ux, rcy + scale * uy)
            continue
        if t < F0 or t > F1 or same:
            d_cut = INF
        else:
            ex, ey = vx - (lcx + t * cvx), vy - (lcy + t * cvy)
            d_cut = ex * ex + ey * ey
        if t_left < F0:
            d_left = INF
        else:
            ex, ey = vx - (lcx + t_left * llx), vy - (lcy + t_left * lly)
            d_left = ex * ex + ey * ey
        if t_right < F0:
            d_right = INF
        else:
            ex, ey = vx - (rcx + t_right * rlx), vy - (rcy + t_right * rly)
            d_right = ex * ex + ey * ey
        if d_cut <= d_left and d_cut <= d_right:  # the cut-off line
            dx, dy = -direction[o1, 0], -direction[o1, 1]
            n = _put(lines, n, dx, dy, lcx + scale * -dy, lcy + scale * dx)
            continue
        if d_left <= d_right:  # the left leg
            if left_foreign:
                continue
            n = _put(lines, n, llx, lly, lcx + scale * -lly, lcy + scale * llx)
            continue
        if right_foreign:  # the right leg
            continue
        dx, dy = -rlx, -rly
        n = _put(lines, n, dx, dy, rcx + scale * -dy, rcy + scale * dx)
    return n


@numba.njit(cache=True)
def _solve_world(
    pos, vel, radius, max_speed, pref, group_start, solve, time_step, neighbor_dist, max_neighbors,
    time_horizon, obstacles, roots, time_horizon_obst,
):
    """New velocities (M, 2) float32 of agents `solve`d; agents of group g are rows group_start[g]..[g+1]-1.

    `obstacles` are the flat RVO2 tables of every group (`sim.obstacles.rvo_batch`), group g's tree rooted
    at `roots[g]` (-1: none).
    """
    point, direction, nxt, prev, convex, tree = obstacles
    m = pos.shape[0]
    out = np.zeros((m, 2), dtype=np.float32)
    inv_horizon = F1 / time_horizon
    inv_step = F1 / time_step
    inv_tho = F1 / time_horizon_obst
    range_sq0 = neighbor_dist * neighbor_dist
    nb_idx = np.empty(max_neighbors, dtype=np.int64)
    nb_dist = np.empty(max_neighbors, dtype=np.float32)
    ob_idx = np.empty(point.shape[0], dtype=np.int64)
    ob_dist = np.empty(point.shape[0], dtype=np.float32)
    stack = np.empty((2 * tree.shape[0] + 2, 2), dtype=np.int64)
    lines = np.empty((point.shape[0] + max_neighbors, 4), dtype=np.float32)
    result = np.empty(2, dtype=np.float32)
    for g in range(group_start.shape[0] - 1):
        lo, hi = group_start[g], group_start[g + 1]
        for a in range(lo, hi):
            if not solve[a]:
                continue
            ax, ay = pos[a, 0], pos[a, 1]
            n_obst = 0
            if roots[g] >= 0:  # Agent::computeNeighbors: obstacles within time_horizon_obst * max_speed + radius
                reach = time_horizon_obst * max_speed[a] + radius[a]
                n_ob = _obstacle_neighbours(ax, ay, reach * reach, point, nxt, tree, roots[g], stack, ob_idx, ob_dist)
                n_obst = _obstacle_lines(ax, ay, vel[a, 0], vel[a, 1], radius[a], inv_tho, point, direction, nxt,
                                         prev, convex, ob_idx, n_ob, lines)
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
                lines[n_obst + k, 0] = dirx
                lines[n_obst + k, 1] = diry
                lines[n_obst + k, 2] = vx + HALF * ux
                lines[n_obst + k, 3] = vy + HALF * uy
            total = n_obst + count
            fail = _lp2(lines, total, max_speed[a], pref[a, 0], pref[a, 1], False, result)
            if fail < total:
                _lp3(lines, total, n_obst, fail, max_speed[a], result)
            out[a, 0] = result[0]
            out[a, 1] = result[1]
    return out


@numba.njit(cache=True, nogil=True)
def orca_velocities(
    pos, vel, radius, max_speed, pref, present, solve, time_step, neighbor_dist, max_neighbors, time_horizon,
    obstacles, roots, time_horizon_obst,
):
    """(B, A, 2) new velocities of agents `solve`d in B separate worlds of `present` agents.

    Inputs are float64 (B, A[, 2]) arrays, rounded to float32 on entry exactly as RVO2's
    `Vector2(float, float)` rounds Python floats; outputs are the float32 results widened to float64.
    `obstacles`, `roots`: every world's static obstacles as `sim.obstacles.rvo_batch` flattens them.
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
                        np.float32(neighbor_dist), max_neighbors, np.float32(time_horizon), obstacles, roots,
                        np.float32(time_horizon_obst))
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
