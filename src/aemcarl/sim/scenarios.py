"""Seeded initial states, drawn exactly as CrowdNav draws them (DESIGN §2).

Each sampler takes its own `np.random.RandomState`, which yields the same legacy MT19937 stream as
CrowdNav's `np.random.seed(seed)` + `np.random.random()`, so case k here is case k there. The
rejection loops keep CrowdNav's rule but test a whole block of candidate draws at once and then
rewind the generator to just after the accepted one: same stream, a fraction of the Python work.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from aemcarl.errors import ConfigError, unknown_name
from aemcarl.sim.config import SimConfig

CASE_FIELDS = ("px", "py", "gx", "gy", "radius", "v_pref")
PHASE_OFFSETS = {"val": 0, "test": 1000, "train": 2000}
"""Seed of case k of a phase is offset + k (CrowdNav's counter_offset)."""
PHASE_SIZES = {"val": 100, "test": 500, "train": np.iinfo(np.uint32).max - 2000}


class Case(NamedTuple):
    """Initial state of one episode; rows are `CASE_FIELDS`."""

    robot: np.ndarray
    """(6,) robot px, py, gx, gy, radius, v_pref; it starts at rest with heading pi/2."""
    humans: np.ndarray
    """(N, 6) humans px, py, gx, gy, radius, v_pref; they start at rest."""
    start_time: float = 0.0
    """Replay scenarios: time (s) into the recording at which the episode starts."""
    human_ids: np.ndarray | None = None
    """Replay scenarios: the recorded pedestrian id behind each human row."""


def case_seed(phase: str, case: int) -> int:
    """Seed of case `case` of `phase`, as in CrowdNav."""
    if phase not in PHASE_OFFSETS:
        raise unknown_name("phase", phase, PHASE_OFFSETS)
    if not 0 <= case < PHASE_SIZES[phase]:
        raise ConfigError(f"case {case!r} is out of range for phase {phase!r}: 0 <= case < {PHASE_SIZES[phase]}")
    return PHASE_OFFSETS[phase] + case


class _Placer:
    """Agents placed so far: positions, goals and radii, grown one human at a time."""

    def __init__(self, robot: np.ndarray) -> None:
        self.rows = [robot]

    @property
    def array(self) -> np.ndarray:
        return np.asarray(self.rows)

    def clear_of(self, points: np.ndarray, radius: float, discomfort: float, columns: tuple) -> np.ndarray:
        """Which candidate points (K, 2) keep r + r_other + discomfort from every placed point."""
        placed = self.array
        clear = np.ones(len(points), dtype=bool)
        for col in columns:
            delta = points[:, None, :] - placed[None, :, col : col + 2]
            dist = np.sqrt(delta[..., 0] * delta[..., 0] + delta[..., 1] * delta[..., 1])
            clear &= np.all(dist >= (radius + placed[None, :, 4]) + discomfort, axis=1)
        return clear


class _Stream:
    """The uniform draws of one case's RandomState, fetched ahead in chunks and consumed in order.

    A case owns its generator, so numbers fetched but never consumed change nothing: rejection
    loops can test a whole block of candidates at once and consume exactly up to the accepted one.
    """

    def __init__(self, rng: np.random.RandomState) -> None:
        self.rng = rng
        self.buffer = rng.random_sample(256)
        self.cursor = 0

    def peek(self, count: int) -> np.ndarray:
        while self.cursor + count > len(self.buffer):
            self.buffer = np.concatenate([self.buffer[self.cursor :], self.rng.random_sample(max(count, 1024))])
            self.cursor = 0
        return self.buffer[self.cursor : self.cursor + count]

    def take(self, count: int = 1) -> np.ndarray:
        values = self.peek(count)
        self.cursor += count
        return values

    def random(self) -> float:
        return float(self.take(1)[0])


def _draw_until(stream: _Stream, draws: int, candidates: Callable, accept: Callable) -> np.ndarray:
    """Repeat `draws` uniform draws until a candidate is accepted, consuming exactly that many numbers."""
    block = 4
    while True:
        points = candidates(stream.peek(block * draws).reshape(block, draws))
        ok = np.flatnonzero(accept(points))
        if ok.size:
            stream.take((ok[0] + 1) * draws)
            return points[ok[0]]
        stream.take(block * draws)
        block = min(block * 4, 4096)


def _attributes(rng: _Stream, cfg: SimConfig) -> tuple[float, float]:
    if cfg.randomize_attributes:  # CrowdNav's Human.sample_random_attributes: v_pref, then radius
        v_pref = 0.5 + (1.5 - 0.5) * rng.random()  # = RandomState.uniform(0.5, 1.5)
        radius = 0.3 + (0.5 - 0.3) * rng.random()
        return radius, v_pref
    return cfg.human_radius, cfg.human_v_pref


def _circle_human(rng: _Stream, cfg: SimConfig, placed: _Placer) -> np.ndarray:
    radius, v_pref = _attributes(rng, cfg)
    d = cfg.reward.discomfort_dist

    def candidates(u: np.ndarray) -> np.ndarray:
        angle = u[:, 0] * np.pi * 2
        px = cfg.circle_radius * np.cos(angle) + (u[:, 1] - 0.5) * v_pref
        py = cfg.circle_radius * np.sin(angle) + (u[:, 2] - 0.5) * v_pref
        return np.stack([px, py], axis=1)

    start = _draw_until(rng, 3, candidates, lambda p: placed.clear_of(p, radius, d, (0, 2)))
    return np.array([start[0], start[1], -start[0], -start[1], radius, v_pref])


def _square_human(rng: _Stream, cfg: SimConfig, placed: _Placer) -> np.ndarray:
    radius, v_pref = _attributes(rng, cfg)
    d, w = cfg.reward.discomfort_dist, cfg.square_width
    sign = -1 if rng.random() > 0.5 else 1

    def side(s: int) -> Callable:
        return lambda u: np.stack([u[:, 0] * w * 0.5 * s, (u[:, 1] - 0.5) * w], axis=1)

    start = _draw_until(rng, 2, side(sign), lambda p: placed.clear_of(p, radius, d, (0,)))
    goal = _draw_until(rng, 2, side(-sign), lambda p: placed.clear_of(p, radius, d, (2,)))
    return np.array([start[0], start[1], goal[0], goal[1], radius, v_pref])


_STATIC_COUNTS = {0: 0.05, 1: 0.2, 2: 0.2, 3: 0.3, 4: 0.1, 5: 0.15}
_DYNAMIC_COUNTS = {1: 0.3, 2: 0.3, 3: 0.2, 4: 0.1, 5: 0.1}


def _mixed(rng: _Stream, cfg: SimConfig, placed: _Placer) -> None:
    """CrowdNav's `mixed`: 20% static obstacles in a 4 x 8 box, else 1-5 crossing humans."""
    static = rng.random() < 0.2
    prob = rng.random()
    count = 0
    for key, value in sorted((_STATIC_COUNTS if static else _DYNAMIC_COUNTS).items()):
        if prob - value <= 0:
            count = key
            break
        prob -= value
    if not static:
        for i in range(count):
            placed.rows.append((_circle_human if i < 2 else _square_human)(rng, cfg, placed))
        return
    radius, v_pref, d = cfg.human_radius, cfg.human_v_pref, cfg.reward.discomfort_dist
    if count == 0:  # CrowdNav puts one idle human far behind the robot
        placed.rows.append(np.array([0.0, -10.0, 0.0, -10.0, radius, v_pref]))
    for _ in range(count):
        sign = -1 if rng.random() > 0.5 else 1
        start = _draw_until(
            rng, 2, lambda u, s=sign: np.stack([u[:, 0] * 4 * 0.5 * s, (u[:, 1] - 0.5) * 8], axis=1),
            lambda p: placed.clear_of(p, radius, d, (0,)),
        )
        placed.rows.append(np.array([start[0], start[1], start[0], start[1], radius, v_pref]))


def robot_start(cfg: SimConfig) -> np.ndarray:
    """Robot row: from (0, -circle_radius) to (0, circle_radius)."""
    return np.array([0.0, -cfg.circle_radius, 0.0, cfg.circle_radius, cfg.robot_radius, cfg.robot_v_pref])


def sample_case(seed: int, cfg: SimConfig, scenario: str | None = None, human_num: int | None = None) -> Case:
    """Initial state of the episode with `seed`, drawn in CrowdNav's exact order."""
    scenario = cfg.scenario if scenario is None else scenario
    human_num = cfg.human_num if human_num is None else human_num
    rng = _Stream(np.random.RandomState(seed))
    placed = _Placer(robot_start(cfg))
    if scenario == "circle_crossing":
        for _ in range(human_num):
            placed.rows.append(_circle_human(rng, cfg, placed))
    elif scenario == "square_crossing":
        for _ in range(human_num):
            placed.rows.append(_square_human(rng, cfg, placed))
    elif scenario == "mixed":
        _mixed(rng, cfg, placed)
    else:
        raise ConfigError(f"scenario {scenario!r} has no seeded sampler (replay episodes come from a recording)")
    rows = placed.array
    return Case(robot=rows[0], humans=rows[1:].reshape(-1, 6))
