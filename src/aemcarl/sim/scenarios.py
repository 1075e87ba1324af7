"""Seeded initial states, drawn exactly as CrowdNav draws them (see docs/protocol.md).

Each case draws from its own `np.random.RandomState(seed)`, which yields the same legacy MT19937
stream as CrowdNav's `np.random.seed(seed)` + `np.random.random()`, so case k here is case k
there. The rejection loops keep CrowdNav's rule and draw order and run compiled over a prefix of
that stream (`scenario_kernels.place_humans`).
"""

from __future__ import annotations

import threading
import warnings
from typing import NamedTuple

import numpy as np

from aemcarl.errors import ConfigError, ScenarioError, unknown_name
from aemcarl.sim.config import OBSTACLE_SCENES, SimConfig
from aemcarl.sim.scenario_kernels import CIRCLE, SQUARE, STATIC, place_humans

CASE_FIELDS = ("px", "py", "gx", "gy", "radius", "v_pref")
WIDEN_ABOVE = 20
"""Crowds up to this size use the configured circle exactly (CrowdNav's cases, bit for bit)."""
RADIUS_PER_HUMAN = 0.25
"""Above `WIDEN_ABOVE` humans the crossing circle's radius is at least this many metres per human."""
SLOW_PLACEMENT_DRAWS = 100_000_000
"""Draws after which a placement warns that it is slow (a few seconds here)."""


class SlowPlacementWarning(UserWarning):
    """A case's humans have taken unusually many draws to place (the crowd nearly fills its scene)."""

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
    obstacles: tuple[np.ndarray, ...] = ()
    """Static obstacles: polygons (V, 2), counter-clockwise, or walls (2, 2) (`sim.obstacles`)."""


def case_seed(phase: str, case: int) -> int:
    """Seed of case `case` of `phase`, as in CrowdNav."""
    if phase not in PHASE_OFFSETS:
        raise unknown_name("phase", phase, PHASE_OFFSETS)
    if not 0 <= case < PHASE_SIZES[phase]:
        raise ConfigError(f"case {case!r} is out of range for phase {phase!r}: 0 <= case < {PHASE_SIZES[phase]}")
    return PHASE_OFFSETS[phase] + case


_STATIC_COUNTS = {0: 0.05, 1: 0.2, 2: 0.2, 3: 0.3, 4: 0.1, 5: 0.15}
_DYNAMIC_COUNTS = {1: 0.3, 2: 0.3, 3: 0.2, 4: 0.1, 5: 0.1}


def _mixed_kinds(u: np.ndarray) -> tuple[np.ndarray, bool]:
    """CrowdNav's `mixed`: 20% static obstacles in a 4 x 8 box, else 1-5 crossing humans (2 circle first)."""
    static = u[0] < 0.2
    prob = u[1]
    count = 0
    for key, value in sorted((_STATIC_COUNTS if static else _DYNAMIC_COUNTS).items()):
        if prob - value <= 0:
            count = key
            break
        prob -= value
    if static:
        return np.full(count, STATIC), True
    return np.array([CIRCLE if i < 2 else SQUARE for i in range(count)], dtype=np.int64), False


_GENERATORS = threading.local()


def _seeded(seed: int) -> np.random.RandomState:
    """Re-seed this thread's RandomState: the stream of `RandomState(seed)` at 1/60 of its set-up cost."""
    rng = getattr(_GENERATORS, "rng", None)
    if rng is None:
        rng = _GENERATORS.rng = np.random.RandomState()
    rng.seed(seed)
    return rng


def crossing_radius(cfg: SimConfig, human_num: int) -> float:
    """The circle of a circle crossing with `human_num` humans: `cfg.circle_radius`, widened for large crowds.

    Up to `WIDEN_ABOVE` (20) humans it is `cfg.circle_radius`, so CrowdNav's cases stay bit-exact. Above,
    with `cfg.widen_circle`, it is max(circle_radius, 0.25 m x humans): the density along the circle of 16
    humans on CrowdNav's 4 m circle, which the rejection rule fills quickly (30 humans: 7.5 m).
    """
    if cfg.widen_circle and human_num > WIDEN_ABOVE:
        return max(cfg.circle_radius, RADIUS_PER_HUMAN * human_num)
    return cfg.circle_radius


CROWD_STREAM = 0x63726F77  # "crow": the crowd-size draw has its own stream, apart from CrowdNav's


def episode_crowd(cfg: SimConfig, seed: int) -> int:
    """The crowd size of the episode with `seed`: `cfg.human_num`, or uniform in [human_num_min, human_num]."""
    if cfg.human_num_min is None:
        return cfg.human_num
    return int(np.random.default_rng([seed, CROWD_STREAM]).integers(cfg.human_num_min, cfg.human_num + 1))


def robot_start(cfg: SimConfig, human_num: int | None = None) -> np.ndarray:
    """Robot row: from (0, -R) to (0, R), R the crossing circle's radius."""
    radius = crossing_radius(cfg, cfg.human_num if human_num is None else human_num)
    return np.array([0.0, -radius, 0.0, radius, cfg.robot_radius, cfg.robot_v_pref])


def sample_case(seed: int, cfg: SimConfig, scenario: str | None = None, human_num: int | None = None) -> Case:
    """Initial state of the episode with `seed`, drawn in CrowdNav's exact order."""
    scenario = cfg.scenario if scenario is None else scenario
    human_num = episode_crowd(cfg, seed) if human_num is None else human_num
    if scenario == "lively":
        return lively_case(seed, cfg, human_num)
    if scenario in OBSTACLE_SCENES:
        from aemcarl.sim.scenes import scene_case

        return scene_case(seed, cfg, scenario, human_num)
    if scenario not in ("circle_crossing", "square_crossing", "mixed"):
        raise ConfigError(f"scenario {scenario!r} has no seeded sampler (replay episodes come from a recording)")
    radius = crossing_radius(cfg, human_num) if scenario == "circle_crossing" else cfg.circle_radius
    robot = robot_start(cfg, human_num if scenario == "circle_crossing" else 0)
    rng = _seeded(seed)
    u = rng.random_sample(64 * (human_num + 1))
    randomize = cfg.randomize_attributes
    if scenario == "mixed":
        kinds, static = _mixed_kinds(u)
        u, randomize = u[2:], randomize and not static
        if static and len(kinds) == 0:  # CrowdNav puts one idle human far behind the robot
            idle = np.array([[0.0, -10.0, 0.0, -10.0, cfg.human_radius, cfg.human_v_pref]])
            return Case(robot=robot, humans=idle)
    else:
        kinds = np.full(human_num, CIRCLE if scenario == "circle_crossing" else SQUARE, dtype=np.int64)
    agents = np.zeros((len(kinds) + 1, 6))
    agents[0] = robot
    progress = np.zeros(7)
    drawn, warned = 0, False
    while True:
        used = place_humans(
            u, kinds, agents, progress, randomize, cfg.human_radius, cfg.human_v_pref,
            radius, cfg.square_width, cfg.reward.discomfort_dist,
        )
        if int(progress[0]) == len(kinds):
            return Case(robot=robot, humans=agents[1:].copy())
        drawn += used
        if drawn >= cfg.placement_draws:
            raise ScenarioError(_crowded_message(scenario, len(kinds), int(progress[0]), seed, cfg))
        if not warned and drawn >= SLOW_PLACEMENT_DRAWS:
            warned = True
            warnings.warn(f"{scenario}: placing {len(kinds)} humans for seed {seed} has taken {drawn:,} draws "
                          f"({int(progress[0])} placed); it gives up at placement_draws={cfg.placement_draws:,}",
                          SlowPlacementWarning, stacklevel=2)
        # the same stream, continued, in bounded chunks (doubling: a 4x growth drew far more than it used)
        u = np.concatenate([u[used:], rng.random_sample(max(2048, min(len(u), 1 << 20)))])


def _crowded_message(scenario: str, humans: int, placed: int, seed: int, cfg: SimConfig) -> str:
    """What to change when CrowdNav's rule cannot place a crowd."""
    room = (f"a larger circle (circle_radius, now {crossing_radius(cfg, humans):g} m)" if scenario == "circle_crossing"
            else f"a larger square (square_width, now {cfg.square_width:g} m)")
    return (f"scenario {scenario}: could not place {humans} humans (seed {seed}, {placed} placed) within "
            f"placement_draws={cfg.placement_draws:,} draws of CrowdNav's rejection rule; use {room}, "
            f"fewer humans, or a larger placement_draws")


LIVELY_STREAM = 0x6C697665  # "live": the lively scenario's own stream (it is not CrowdNav's)
STANDING_SHARE = 0.25
"""Expected share of a lively crowd that stands (goal = start: they wait, and step aside when pushed)."""
GROUP_SHARE = 0.4
"""Expected share of a lively crowd that walks in groups of 2 to 4."""
GROUP_SPACING = 0.8
"""Metres between neighbours of a group, side by side."""
PLACEMENT_TRIES = 200
"""Draws per human before a lively crowd gives that human up (the case then holds fewer)."""


def lively_case(seed: int, cfg: SimConfig, human_num: int) -> Case:
    """A crowd a robot meets: people crossing alone, groups of 2-4 walking side by side, people standing.

    On the crossing circle (`crossing_radius`): a single crosser starts at a random angle and heads for
    the opposite side; a group shares one start angle and one destination, its members side by side
    `GROUP_SPACING` apart, all at the group's speed; a standing person is anywhere inside 0.8 R, goal =
    start. Radii ~ U(0.25, 0.4) m, walking speeds ~ U(0.5, 1.5) m/s. No two people (nor the robot's
    start and goal) are closer than their radii plus `discomfort_dist`, at the start or at the goal;
    a person who cannot be placed in `PLACEMENT_TRIES` draws is left out. Seeded by its own stream.
    """
    rng = np.random.default_rng([seed, LIVELY_STREAM])
    radius = crossing_radius(cfg, human_num)
    robot = robot_start(cfg, human_num)
    disc = cfg.reward.discomfort_dist
    placed: list[np.ndarray] = []
    keep_clear = np.array([robot[[0, 1, 4]], robot[[2, 3, 4]]])  # (x, y, r): the robot's start and goal

    def clear(rows: np.ndarray) -> bool:
        """Whether rows (k, 6) keep clear of the robot's start and goal and of everyone placed."""
        for ends in (rows[:, 0:2], rows[:, 2:4]):
            gap = np.hypot(*(ends[:, None, :] - keep_clear[None, :, :2]).transpose(2, 0, 1))
            if (gap < keep_clear[None, :, 2] + rows[:, 4:5] + disc).any():
                return False
        if placed:
            others = np.array(placed)
            for a, b in ((slice(0, 2), slice(0, 2)), (slice(2, 4), slice(2, 4))):
                gap = np.hypot(*(rows[:, None, a] - others[None, :, b]).transpose(2, 0, 1))
                if (gap < rows[:, 4:5] + others[None, :, 4] + disc).any():
                    return False
        return True

    remaining = human_num
    while remaining > 0:
        role = rng.random()
        size = min(int(rng.integers(2, 5)), remaining) if STANDING_SHARE <= role < STANDING_SHARE + GROUP_SHARE else 1
        for _ in range(PLACEMENT_TRIES):
            speed = rng.uniform(0.5, 1.5)
            radii = rng.uniform(0.25, 0.4, size)
            if role < STANDING_SHARE:
                angle, distance = rng.uniform(0, 2 * np.pi), 0.8 * radius * np.sqrt(rng.random())
                start = distance * np.array([np.cos(angle), np.sin(angle)])
                rows = [np.array([*start, *start, radii[0], speed])]
            else:
                angle = rng.uniform(0, 2 * np.pi)
                heading = np.array([np.cos(angle), np.sin(angle)])
                side = np.array([-heading[1], heading[0]]) * GROUP_SPACING
                jitter = rng.uniform(-0.5, 0.5, 2)
                offsets = (np.arange(size) - (size - 1) / 2)[:, None] * side
                starts = radius * heading + jitter + offsets
                goals = -radius * heading - jitter + offsets
                rows = [np.array([*starts[i], *goals[i], radii[i], speed]) for i in range(size)]
            if clear(np.array(rows)) and _apart(rows, disc):
                placed.extend(rows)
                break
        remaining -= size
    humans = np.array(placed).reshape(-1, 6)
    return Case(robot=robot, humans=humans)


def _apart(rows: list[np.ndarray], disc: float) -> bool:
    """Whether the members of one group keep clear of each other at the start."""
    for i, a in enumerate(rows):
        for b in rows[i + 1:]:
            if np.hypot(*(a[0:2] - b[0:2])) < a[4] + b[4] + disc:
                return False
    return True
