"""Episode metrics, each defined once here, with 95% confidence intervals.

Definitions (an episode is a list of steps; d_min_t is the smallest robot-human clearance,
boundary to boundary, during step t):

- `success_rate`, `collision_rate`, `timeout_rate`: share of episodes ending so (Wilson interval).
- `nav_time`: mean episode time (s) over successful episodes only.
- `discounted_return`: sum_t gamma^(t dt v_pref) r_t with gamma 0.9 (CrowdNav), mean over all episodes.
- `danger_frequency`: steps with d_min_t < discomfort_dist (0.2 m) divided by all steps of all
  episodes (the divisor is every executed step, terminal steps included); interval over episodes.
- `min_separation`: per episode the smallest d_min_t (m), averaged over episodes (collisions included:
  their value is negative).
- `path_length`: robot path length (m), mean over successful episodes.
- `intrusion_share`: share of steps with d_min_t < 0.45 m (personal space, clearance), pooled like danger.
- `jerk`: per episode the mean norm of the robot's jerk (m/s^3) from its velocity sequence, mean over episodes.
- `freezing_rate`: share of episodes in which the robot went more than 5 s without getting 0.1 m closer
  to its goal than it had already been (the freezing-robot problem; Wilson interval). A timeout is
  then never silent: `frozen_timeout_rate` is the share of episodes that froze and timed out.
- `near_time`: seconds per episode with d_min_t < 0.5 m (time within half a metre of a person), mean
  over episodes.
- `collision_at_fault`: share of episodes ending in a collision the robot caused (`robot_at_fault`);
  `collision_rate` minus it are the collisions the people caused (Wilson interval).

Means use a Student-t interval over episodes; pooled step ratios use a ratio estimator with a
normal interval over episodes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

Z95 = 1.959963984540054
PERSONAL_SPACE = 0.45
"""Clearance (m) under which a step intrudes on personal space."""
NEAR = 0.5
"""Clearance (m) under which a step counts toward `near_time`."""
FREEZE_SECONDS = 5.0
"""A robot that goes longer than this without progress toward its goal has frozen."""
PROGRESS_MARGIN = 0.1
"""Metres closer to the goal than ever before that count as progress."""


@dataclass
class EpisodeRecord:
    """One finished episode."""

    case: int
    seed: int
    outcome: str  # success | collision | timeout
    time: float  # s, global time at the end
    steps: int
    discounted_return: float
    min_separation: float  # m, inf with no humans
    path_length: float  # m
    danger_steps: int
    intrusion_steps: int
    jerk: float  # m/s^3
    gru_steps: list[int] | None = None  # AEMCARL: histogram of GRU steps per token (index = steps)
    stall_time: float = 0.0  # s, the longest span without progress toward the goal (`longest_stall`)
    near_time: float = 0.0  # s within `NEAR` of a person
    at_fault: bool | None = None  # a collision the robot caused (`robot_at_fault`); None where not recorded
    obstacle_collision: bool | None = None  # the collision was with a static obstacle; None on an open plane
    wall_clearance: float | None = None  # m, the robot's smallest gap to any obstacle; None on an open plane

    def to_dict(self) -> dict:
        """JSON-ready dict (inf separation as null, no GRU histogram unless recorded)."""
        data = asdict(self)
        for key in ("gru_steps", "at_fault", "obstacle_collision", "wall_clearance"):
            if data[key] is None:
                del data[key]
        if not math.isfinite(data["min_separation"]):
            data["min_separation"] = None
        return data


def robot_at_fault(robot_pos: np.ndarray, robot_vel: np.ndarray, robot_radius: float, human_pos: np.ndarray,
                   human_vel: np.ndarray, human_radius: np.ndarray, dt: float) -> bool:
    """Whether the robot caused a collision of this step: who closed the gap at first contact.

    The step is swept as the simulator sweeps it: each person from `human_pos` (N, 2) at `human_vel`,
    the robot from `robot_pos` (2,) at `robot_vel` (its velocity during the step). For each person it
    touches, take the first moment of contact s in [0, dt] (s = 0 if they already overlap) and the
    unit normal n from the robot to the person then. The robot's closing speed is v_robot . n, the
    person's -v_person . n; the robot is at fault when it moves toward the person (closing speed > 0)
    at least as fast as the person moves toward it. So a robot standing still, backing away, or
    overtaken from behind is never at fault; ties (a head-on at equal speeds) are the robot's, the
    one agent here that is meant to avoid. The collision is the robot's if it is at fault with
    anyone it touched.
    """
    rel = np.asarray(human_pos, dtype=np.float64) - robot_pos
    w = np.asarray(human_vel, dtype=np.float64) - robot_vel
    reach = np.asarray(human_radius, dtype=np.float64) + robot_radius
    # |rel + w s| = reach: a s^2 + 2 b s + c = 0, first root in [0, dt]
    a = (w * w).sum(-1)
    b = (rel * w).sum(-1)
    c = (rel * rel).sum(-1) - reach**2
    disc = b * b - a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        first = np.where(a > 0, (-b - np.sqrt(np.maximum(disc, 0.0))) / a, np.inf)
    touching = (c < 0) | ((disc >= 0) & (first >= 0) & (first <= dt) & (a > 0))
    for i in np.flatnonzero(touching):
        s = 0.0 if c[i] < 0 else float(first[i])
        normal = rel[i] + w[i] * s
        size = float(np.hypot(*normal))
        if size == 0.0:
            normal, size = rel[i], float(np.hypot(*rel[i]))
        if size == 0.0:
            continue
        normal = normal / size
        robot_closing = float(np.dot(robot_vel, normal))
        person_closing = -float(np.dot(human_vel[i], normal))
        if robot_closing > 1e-9 and robot_closing >= person_closing:
            return True
    return False


def longest_stall(distances: Sequence[float], dt: float, margin: float = PROGRESS_MARGIN) -> float:
    """Longest time (s) over which the robot never got `margin` closer to its goal than it had already been.

    `distances` are the robot's distances to its goal at the start and after each step.
    """
    best, since, longest = math.inf, 0, 0
    for t, distance in enumerate(distances):
        if distance < best - margin or t == 0:
            best, since = distance, t
        longest = max(longest, t - since)
    return longest * dt


def discounted_return(rewards: Sequence[float], dt: float, v_pref: float, gamma: float = 0.9) -> float:
    """sum_t gamma^(t dt v_pref) r_t of one episode (CrowdNav's discounting per second at v_pref)."""
    rewards = np.asarray(rewards, dtype=np.float64)
    discount = gamma ** (np.arange(len(rewards)) * dt * v_pref)
    return float((discount * rewards).sum())


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial rate."""
    if n == 0:
        return (float("nan"), float("nan"))
    p = successes / n
    denom = 1 + z * z / n
    center = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # at 0 or n successes the bound is exactly the rate (the formula leaves a rounding error there)
    low = 0.0 if successes == 0 else max(0.0, center - half)
    high = 1.0 if successes == n else min(1.0, center + half)
    return (low, high)


def t_quantile(df: int, z: float = Z95) -> float:
    """0.975 quantile of Student's t with `df` degrees of freedom (exact for 1-2, Cornish-Fisher beyond)."""
    exact = {1: 12.706204736174698, 2: 4.302652729749464}
    if df in exact:
        return exact[df]
    terms = (
        (z**3 + z) / 4,
        (5 * z**5 + 16 * z**3 + 3 * z) / 96,
        (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / 384,
        (79 * z**9 + 776 * z**7 + 1482 * z**5 - 1920 * z**3 - 945 * z) / 92160,
    )
    return z + sum(term / df ** (k + 1) for k, term in enumerate(terms))


def t_interval(values: np.ndarray) -> tuple[float, float, float]:
    """Mean and 95% Student-t interval."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    n = len(values)
    if n == 0:
        return (float("nan"),) * 3
    mean = float(values.mean())
    if n == 1:
        return mean, mean, mean
    half = t_quantile(n - 1) * float(values.std(ddof=1)) / math.sqrt(n)
    return mean, mean - half, mean + half


def ratio_interval(numerators: np.ndarray, denominators: np.ndarray) -> tuple[float, float, float]:
    """Pooled ratio sum(num) / sum(den) with a delta-method normal interval over episodes."""
    num, den = np.asarray(numerators, float), np.asarray(denominators, float)
    n = len(num)
    if n == 0 or den.sum() == 0:
        return (float("nan"),) * 3
    ratio = float(num.sum() / den.sum())
    if n == 1:
        return ratio, ratio, ratio
    residual = num - ratio * den
    se = math.sqrt((residual ** 2).sum() / (n - 1) / n) / den.mean()
    return ratio, max(0.0, ratio - Z95 * se), ratio + Z95 * se


def summarize(records: list[EpisodeRecord]) -> dict:
    """The metrics of `records` with 95% intervals, under stable keys."""
    n = len(records)
    outcomes = np.array([r.outcome for r in records])
    summary: dict = {"n_episodes": n}
    for name in ("success", "collision", "timeout"):
        k = int((outcomes == name).sum())
        summary[f"{name}_rate"] = k / n if n else float("nan")
        summary[f"{name}_rate_ci"] = list(wilson_interval(k, n))
    success = outcomes == "success"

    def put(key: str, stats: tuple[float, float, float]) -> None:
        summary[key] = stats[0]
        summary[f"{key}_ci"] = [stats[1], stats[2]]

    put("nav_time", t_interval(np.array([r.time for r in records])[success]))
    put("discounted_return", t_interval(np.array([r.discounted_return for r in records])))
    steps = np.array([r.steps for r in records])
    put("danger_frequency", ratio_interval(np.array([r.danger_steps for r in records]), steps))
    put("intrusion_share", ratio_interval(np.array([r.intrusion_steps for r in records]), steps))
    put("min_separation", t_interval(np.array([r.min_separation for r in records])))
    put("path_length", t_interval(np.array([r.path_length for r in records])[success]))
    put("jerk", t_interval(np.array([r.jerk for r in records])))
    frozen = np.array([r.stall_time > FREEZE_SECONDS for r in records], dtype=bool)
    for key, hits in (("freezing_rate", frozen), ("frozen_timeout_rate", frozen & (outcomes == "timeout"))):
        k = int(hits.sum())
        summary[key] = k / n if n else float("nan")
        summary[f"{key}_ci"] = list(wilson_interval(k, n))
    put("near_time", t_interval(np.array([r.near_time for r in records])))
    if records and all(r.at_fault is not None for r in records):  # older records never classified their collisions
        k = sum(bool(r.at_fault) for r in records)
        summary["collision_at_fault"] = k / n
        summary["collision_at_fault_ci"] = list(wilson_interval(k, n))
    walled = [r for r in records if r.wall_clearance is not None]
    if walled:  # scenes with obstacles: wall hits apart (they count in collision_rate too), and the clearance
        k = sum(bool(r.obstacle_collision) for r in walled)
        summary["collision_obstacle_rate"] = k / n
        summary["collision_obstacle_rate_ci"] = list(wilson_interval(k, n))
        put("wall_clearance", t_interval(np.array([r.wall_clearance for r in walled])))
    histograms = [r.gru_steps for r in records if r.gru_steps is not None]
    if histograms:
        width = max(len(h) for h in histograms)
        total = np.zeros(width)
        for h in histograms:
            total[: len(h)] += h
        summary["gru_usage"] = {str(k): float(total[k] / total.sum()) for k in range(1, width) if total.sum()}
    return summary


def case_outcomes(records: list[EpisodeRecord]) -> dict:
    """The per-case part of a recorded evaluation, compact enough for a manifest: what paired tests read.

    One string per field, a value per case in case order: `case` and `danger_steps`, `steps` comma-separated,
    `success` one "1" or "0" per case (about 5 kB for 500 cases; `read_case_outcomes` reads it back).
    """
    ordered = sorted(records, key=lambda r: r.case)
    return {"case": ",".join(str(r.case) for r in ordered),
            "success": "".join("1" if r.outcome == "success" else "0" for r in ordered),
            "danger_steps": ",".join(str(r.danger_steps) for r in ordered),
            "steps": ",".join(str(r.steps) for r in ordered)}


def read_case_outcomes(outcomes: dict) -> dict[int, tuple[bool, int, int]]:
    """{case: (success, steps in danger, steps)} of `case_outcomes` (also of its first form, lists of ints)."""
    def ints(value: str | list) -> list[int]:
        return [int(v) for v in value.split(",")] if isinstance(value, str) else [int(v) for v in value]

    cases, danger, steps = ints(outcomes["case"]), ints(outcomes["danger_steps"]), ints(outcomes["steps"])
    return {case: (ok == "1", d, n) for case, ok, d, n in zip(cases, outcomes["success"], danger, steps, strict=True)}
