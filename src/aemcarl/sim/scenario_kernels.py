"""Compiled rejection loops of the crossing scenarios, consuming a pre-drawn uniform stream.

A case owns its RandomState, so the stream can be drawn ahead in chunks: the loop reads it in
CrowdNav's order and, when a chunk runs out, stops at a candidate boundary with its progress
saved, and resumes on the next chunk. Some cases need tens of millions of draws (at 20 humans a
late human can take 10^7 rejected candidates); chunks keep that in bounded memory.
"""

from __future__ import annotations

import numba
import numpy as np

CIRCLE, SQUARE, STATIC = 0, 1, 2
STATIC_WIDTH, STATIC_HEIGHT = 4.0, 8.0
"""CrowdNav's box of static obstacles in the `mixed` scenario."""

# progress vector: human index, stage, radius, v_pref, sign, start x, start y
NEED_ATTRIBUTES, NEED_SIDE, NEED_START, NEED_GOAL = 0.0, 1.0, 2.0, 3.0


@numba.njit(cache=True, inline="always")
def _clear(px, py, r, agents, count, disc, use_pos, use_goal):
    for j in range(count):
        limit = r + agents[j, 4] + disc
        if use_pos:
            dx, dy = px - agents[j, 0], py - agents[j, 1]
            if np.sqrt(dx * dx + dy * dy) < limit:
                return False
        if use_goal:
            dx, dy = px - agents[j, 2], py - agents[j, 3]
            if np.sqrt(dx * dx + dy * dy) < limit:
                return False
    return True


@numba.njit(cache=True, nogil=True)
def place_humans(
    u, kinds, agents, progress, randomize, radius0, v_pref0, circle_radius, square_width, disc,
):
    """Place humans of `kinds` into `agents` rows 1.. (row 0: the robot), reading the chunk `u`.

    `progress` (7,) carries the state between chunks; returns how many draws of `u` were consumed.
    All humans are placed when progress[0] == len(kinds). Rows are px, py, gx, gy, radius, v_pref.
    """
    n = kinds.shape[0]
    total = u.shape[0]
    c = 0
    while int(progress[0]) < n:
        h = int(progress[0])
        kind = kinds[h]
        stage = progress[1]
        if stage == NEED_ATTRIBUTES:
            if randomize:  # Human.sample_random_attributes: v_pref then radius
                if c + 2 > total:
                    return c
                progress[3] = 0.5 + (1.5 - 0.5) * u[c]
                progress[2] = 0.3 + (0.5 - 0.3) * u[c + 1]
                c += 2
            else:
                progress[2], progress[3] = radius0, v_pref0
            progress[1] = NEED_START if kind == CIRCLE else NEED_SIDE
            continue
        r, v = progress[2], progress[3]
        if stage == NEED_SIDE:
            if c + 1 > total:
                return c
            progress[4] = -1.0 if u[c] > 0.5 else 1.0
            c += 1
            progress[1] = NEED_START
            continue
        sign = progress[4]
        done = False
        if stage == NEED_START:
            if kind == CIRCLE:
                while c + 3 <= total:
                    angle = u[c] * np.pi * 2
                    px = circle_radius * np.cos(angle) + (u[c + 1] - 0.5) * v
                    py = circle_radius * np.sin(angle) + (u[c + 2] - 0.5) * v
                    c += 3
                    if _clear(px, py, r, agents, h + 1, disc, True, True):
                        agents[h + 1, 0], agents[h + 1, 1], agents[h + 1, 2], agents[h + 1, 3] = px, py, -px, -py
                        done = True
                        break
            else:
                width = square_width if kind == SQUARE else STATIC_WIDTH
                height = square_width if kind == SQUARE else STATIC_HEIGHT
                while c + 2 <= total:
                    px = u[c] * width * 0.5 * sign
                    py = (u[c + 1] - 0.5) * height
                    c += 2
                    if _clear(px, py, r, agents, h + 1, disc, True, False):
                        agents[h + 1, 0], agents[h + 1, 1] = px, py
                        if kind == STATIC:
                            agents[h + 1, 2], agents[h + 1, 3] = px, py
                            done = True
                        else:
                            progress[1] = NEED_GOAL
                        break
                if not done and progress[1] == NEED_GOAL:
                    continue
        else:  # NEED_GOAL, square crossing only
            while c + 2 <= total:
                gx = u[c] * square_width * 0.5 * -sign
                gy = (u[c + 1] - 0.5) * square_width
                c += 2
                if _clear(gx, gy, r, agents, h + 1, disc, False, True):
                    agents[h + 1, 2], agents[h + 1, 3] = gx, gy
                    done = True
                    break
        if not done:
            return c
        agents[h + 1, 4], agents[h + 1, 5] = r, v
        progress[0] += 1
        progress[1] = NEED_ATTRIBUTES
    return c
