"""The space-time A* of the planners, compiled: one node expansion costs what its 81 x N clearances cost.

Nodes are robot poses at a step; an edge is one action judged by `aemcarl.sim.kernels.candidate_outcome`,
the simulator's own step rule. Nodes are merged per (step, grid cell, heading cell). The open list is
ordered by f = steps so far + steps still needed at full speed (never an overestimate), then the
deepest node, then the one nearest the goal, so on open ground the search runs straight to the goal.
"""

from __future__ import annotations

import heapq

import numba
import numpy as np
from numba import types
from numba.typed import Dict, List

from aemcarl.sim.kernels import candidate_outcome, obstacle_clearance

_CELL = 1 << 20
"""Offset of a cell index in a node key (21 bits per axis: +-52 km at 5 cm)."""


@numba.njit(cache=True)
def _to_go(d, radius, reach):
    return np.floor(max(d - radius, 0.0) / reach - 1e-9) + 1.0


@numba.njit(cache=True)
def space_time_search(pos, vel, mask, times, human_radius, start_x, start_y, start_theta, goal_x, goal_y,
                      robot_radius, actions, unicycle, dt, timeout_at, timeout_first, margins, grid, heading_bins,
                      reach, horizon, max_expansions, prune, obstacle_vertices, obstacle_next, wall_margin):
    """A* from the robot's start through the people's future (T steps) for the earliest arrival.

    `margins` (T,) is the clearance required at each step. With `horizon` < T the search stops at
    that depth: the leaves count as plan ends (a receding-horizon planner's use). `prune` drops nodes
    that cannot arrive before the last step even at full speed (a full search; never a receding one,
    whose leaves need not arrive). Static obstacles (packed vertices and next indices) forbid every step
    whose swept disc comes within `wall_margin` of an edge (0: touches one, the simulator's rule,
    `sim.kernels.obstacle_clearance`).

    Returns:
        (status, chain, expansions): status 1 an arrival, 0 no arrival (the chain leads to the deepest
        node nearest the goal, for a receding horizon; empty when the start is the deepest), -1 the
        expansion limit hit before either. `chain` holds the action indices from the start.

    """
    k_count = actions.shape[0]
    node_x, node_y, node_theta = List([start_x]), List([start_y]), List([start_theta])
    parent, via, depth = List([-1]), List([-1]), List([0])
    seen = Dict.empty(key_type=types.int64, value_type=types.boolean)
    d0 = np.hypot(start_x - goal_x, start_y - goal_y)
    heap = [(_to_go(d0, robot_radius, reach), 0, d0, 0, 0)]
    tie, expansions = 0, 0
    cand_a = np.empty(k_count, dtype=np.int64)
    cand_x, cand_y, cand_t = np.empty(k_count), np.empty(k_count), np.empty(k_count)
    cand_f, cand_d = np.empty(k_count), np.empty(k_count)
    n = pos.shape[1]
    near_pos, near_vel = np.empty((n, 2)), np.empty((n, 2))
    near_radius, near_mask = np.empty(n), np.zeros(n, dtype=np.bool_)
    step = 0.0  # the robot's largest displacement in one step
    for a in range(k_count):
        step = max(step, abs(actions[a, 0]) * dt if unicycle else np.hypot(actions[a, 0], actions[a, 1]) * dt)
    best_leaf, best_depth, best_d = 0, 0, d0
    walls = obstacle_next.shape[0] > 0
    last = min(horizon, len(times) - 1)
    while len(heap) > 0:
        f, neg_k, d, _, node = heapq.heappop(heap)
        if node < 0:
            return 1, _chain(parent, via, -node), expansions
        k = -neg_k
        if k > best_depth or (k == best_depth and d < best_d):
            best_leaf, best_depth, best_d = node, k, d
        if k >= last:
            continue
        if expansions >= max_expansions:
            return -1, _chain(parent, via, best_leaf), expansions
        expansions += 1
        rx, ry, rtheta = node_x[node], node_y[node], node_theta[node]
        timeout = times[k] >= timeout_at
        # Only people who could come within the margin during this step can change its verdict: one farther
        # than both displacements, both radii and the margin keeps a clearance above the margin whatever the action.
        near = 0
        for i in range(n):
            if mask[k, i]:
                continue
            gap = np.hypot(pos[k, i, 0] - rx, pos[k, i, 1] - ry) - human_radius[i] - robot_radius
            if gap - step - np.hypot(vel[k, i, 0], vel[k, i, 1]) * dt <= margins[k] + 1e-9:
                near_pos[near], near_vel[near] = pos[k, i], vel[k, i]
                near_radius[near], near_mask[near] = human_radius[i], False
                near += 1
        count = 0
        for a in range(k_count):
            px, py, _vx, _vy, theta, clearance, hit, at_goal = candidate_outcome(
                rx, ry, rtheta, goal_x, goal_y, robot_radius, near_pos[:near], near_vel[:near], near_radius[:near],
                near_mask[:near], actions[a, 0], actions[a, 1], unicycle, dt)
            if hit or clearance < margins[k]:
                continue
            if walls and obstacle_clearance(rx, ry, px, py, robot_radius, obstacle_vertices,
                                            obstacle_next) < wall_margin:
                continue
            if at_goal:
                if timeout and timeout_first:
                    continue
                node_x.append(px), node_y.append(py), node_theta.append(theta)
                parent.append(node), via.append(a), depth.append(k + 1)
                tie += 1
                heapq.heappush(heap, (float(k + 1), -(k + 1), 0.0, tie, -(len(node_x) - 1)))
                continue
            if timeout:
                continue
            dc = np.hypot(px - goal_x, py - goal_y)
            fc = (k + 1) + _to_go(dc, robot_radius, reach)
            if prune and fc - 1 > last:
                continue  # cannot arrive before the time limit even at full speed
            cand_a[count], cand_x[count], cand_y[count], cand_t[count] = a, px, py, theta
            cand_f[count], cand_d[count] = fc, dc
            count += 1
        # the most progressive child claims a cell first: a slow step that lands in the cell of 'stop' wins it
        order = np.argsort(cand_f[:count] + cand_d[:count] * 1e-4)
        for j in order:
            px, py, theta = cand_x[j], cand_y[j], cand_t[j]
            cx, cy = np.int64(np.floor(px / grid)), np.int64(np.floor(py / grid))
            ch = np.int64(np.floor(theta / (2 * np.pi / heading_bins))) % heading_bins if unicycle else 0
            key = (((np.int64(k + 1) * (2 * _CELL) + cx + _CELL) * (2 * _CELL) + cy + _CELL) * 128) + ch
            if key in seen:
                continue
            seen[key] = True
            node_x.append(px), node_y.append(py), node_theta.append(theta)
            parent.append(node), via.append(cand_a[j]), depth.append(k + 1)
            tie += 1
            heapq.heappush(heap, (cand_f[j], -(k + 1), cand_d[j], tie, len(node_x) - 1))
    return 0, _chain(parent, via, best_leaf), expansions


@numba.njit(cache=True)
def _chain(parent, via, node):
    out = []
    while parent[node] >= 0:
        out.append(via[node])
        node = parent[node]
    chain = np.empty(len(out), dtype=np.int64)
    for i in range(len(out)):
        chain[i] = out[len(out) - 1 - i]
    return chain
