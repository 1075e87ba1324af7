"""The clairvoyant planner: the earliest collision-free arrival in a case whose people ignore the robot.

With an invisible robot (any human model that does not see it) or a replayed recording, the
people's whole future is fixed by the test case: `roll_out` plays it once with the simulator.
Whether a path to the goal exists within the time limit is then a search problem, and `solve`
answers it with A* over space-time: a node is the robot's position (and heading, unicycle) at a
step, an edge one of the protocol's own actions (81 holonomic; the unicycle table), judged by the
simulator's own compiled step (`kernels.step_outcome`: swept collision with each person's current
velocity, goal within the robot's radius, CrowdNav's timeout at global float time >= limit - 1).
The heuristic (steps at full speed to within the robot's radius of the goal) never overestimates,
so the first arrival popped is the earliest on the search's graph. Nodes are merged on a grid of
`grid` metres per step, which makes the search finite and approximate: `verify` replays every plan
through the ordinary simulator step, and only a replayed success counts. The ceiling is therefore
a lower bound of what is achievable, never a search artefact.

`margin` asks for a clearance of at least `margin` metres at every step (0: the protocol's own
rule, a clearance below 0 is a collision; 0.1 / 0.2: solvable comfortably).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from aemcarl.errors import ConfigError
from aemcarl.plan.kernels import space_time_search
from aemcarl.sim.actions import action_table
from aemcarl.sim.config import SimConfig
from aemcarl.sim.kernels import obstacle_clearance
from aemcarl.sim.scenarios import Case
from aemcarl.sim.simulator import CrowdSim

DEFAULT_GRID = 0.05
"""Metres per grid cell of the search (5 cm: a tenth of the smallest holonomic step at full speed)."""
HEADING_BINS = 64
"""Heading cells of a unicycle search (of 2 pi)."""
DEFAULT_EXPANSIONS = 200_000
"""Nodes a search may expand before it gives up (the case then counts as not shown solvable)."""


def reactive_reason(cfg: SimConfig) -> str:
    """Why the people of `cfg` react to the robot ('' when they do not: a clairvoyant plan exists)."""
    if cfg.scenario == "replay":
        return ""
    if cfg.human_policy == "mixed":
        return "a mixed crowd holds people who see the robot"
    if cfg.robot_visible:
        return "the robot is visible: the people react to it, so their future depends on the plan"
    return ""


def require_non_reactive(cfg: SimConfig) -> None:
    """A one-line ConfigError unless the people's future is independent of the robot."""
    why = reactive_reason(cfg)
    if why:
        raise ConfigError(f"no clairvoyant plan in a reactive setting: {why} (use an invisible robot or a replay)")


@dataclass(frozen=True)
class CrowdFuture:
    """The people of one case at every step, as the simulator moves them, and the robot's start.

    Shape: `pos`, `vel` (T, N, 2), `mask` (T, N) True where a slot is empty, `time` (T,) the
    simulator's accumulated float time before each step, `radius` (N,). Step k judges a robot action
    against `pos[k]` moving at `vel[k]`.
    """

    pos: np.ndarray
    vel: np.ndarray
    mask: np.ndarray
    time: np.ndarray
    radius: np.ndarray
    robot_pos: np.ndarray
    robot_theta: float
    robot_goal: np.ndarray
    robot_radius: float
    robot_v_pref: float
    obstacle_vertices: np.ndarray | None = None
    """(V, 2) static obstacles (`sim.obstacles` packing); None or V = 0 on an open plane."""
    obstacle_next: np.ndarray | None = None
    """(V,) the vertex ending each vertex's edge, -1 = padding."""

    @property
    def steps(self) -> int:
        """Steps in the future (the last is the step at which the episode times out)."""
        return len(self.time)


def _obstacles_of(future: CrowdFuture) -> tuple[np.ndarray, np.ndarray]:
    """The future's obstacle arrays for the compiled search (empty on an open plane)."""
    if future.obstacle_vertices is None:
        return np.zeros((0, 2)), np.zeros(0, dtype=np.int64)
    return np.ascontiguousarray(future.obstacle_vertices), np.ascontiguousarray(future.obstacle_next)


def roll_out(cfg: SimConfig, case: Case) -> CrowdFuture:
    """The people's future in `case`, stepped by the simulator with the robot standing still (they ignore it)."""
    require_non_reactive(cfg)
    sim = CrowdSim(cfg, batch_size=1)
    sim.reset([case])
    timeout_at = cfg.episode_time_limit - 1
    pos, vel, mask, times = [], [], [], []
    s = sim.state
    robot = (s.robot_pos[0].copy(), float(s.robot_theta[0]), s.robot_goal[0].copy(), float(s.robot_radius[0]),
             float(s.robot_v_pref[0]))
    radius = s.human_radius[0].copy()
    while True:
        s = sim.state
        pos.append(s.human_pos[0].copy())
        vel.append(s.human_vel[0].copy())
        mask.append(s.human_mask[0].copy())
        times.append(float(s.time[0]))
        if s.time[0] >= timeout_at:
            break
        sim.step(np.zeros((1, 2)))
    return CrowdFuture(np.array(pos), np.array(vel), np.array(mask), np.array(times), radius, *robot,
                       s.obstacle_vertices[0].copy(), s.obstacle_next[0].copy())


@dataclass(frozen=True)
class Plan:
    """A search's answer for one case: the actions of the earliest arrival found, or none."""

    actions: np.ndarray | None
    """(S, 2) the actions, in the simulator's action units; None when no arrival was found."""
    expansions: int
    seconds: float
    exhausted: bool = False
    """True when the search gave up at its expansion limit (the case is then not shown either way)."""
    partial: np.ndarray | None = None
    """Without an arrival: the actions to the deepest node nearest the goal (a receding horizon's plan)."""

    @property
    def solved(self) -> bool:
        """Whether the search found an arrival (before replay)."""
        return self.actions is not None


def solve(future: CrowdFuture, cfg: SimConfig, margin: float | np.ndarray = 0.0, grid: float = DEFAULT_GRID,
          max_expansions: int = DEFAULT_EXPANSIONS, horizon: int | None = None, wall_margin: float = 0.0) -> Plan:
    """A* over space-time for the earliest step at which the robot reaches its goal with `margin` clearance.

    `margin` is one clearance (m) to people for every step or one per step (T,); `horizon` stops the search at
    that many steps (the plan then leads to the deepest node nearest the goal when no arrival is found).
    `wall_margin` (m) is the clearance every step keeps from the static obstacles (0: the simulator's rule,
    not touching one); from a start already closer than that, steps keep at least the start's clearance.
    """
    margins = np.broadcast_to(np.asarray(margin, dtype=np.float64), (future.steps,))
    if not (np.isfinite(margins).all() and (margins >= 0).all()):
        raise ConfigError(f"margin must be a clearance >= 0 m, got {margin!r}")
    if not (math.isfinite(wall_margin) and wall_margin >= 0):
        raise ConfigError(f"wall_margin must be a clearance >= 0 m, got {wall_margin!r}")
    vertices, following = _obstacles_of(future)
    if wall_margin > 0 and following.shape[0]:  # a robot already nearer the wall may still move off or along it
        x, y = float(future.robot_pos[0]), float(future.robot_pos[1])
        wall_margin = min(wall_margin, max(obstacle_clearance(x, y, x, y, future.robot_radius, vertices, following),
                                           0.0))
    start = time.perf_counter()
    table = np.ascontiguousarray(action_table(cfg.kinematics, cfg.robot_v_pref, cfg.speed_samples,
                                              cfg.rotation_samples))
    unicycle = cfg.kinematics == "unicycle"
    speeds = np.abs(table[:, 0]) if unicycle else np.hypot(table[:, 0], table[:, 1])
    reach = float(speeds.max()) * cfg.time_step
    status, chain, expansions = space_time_search(
        future.pos, future.vel, future.mask, future.time, future.radius, float(future.robot_pos[0]),
        float(future.robot_pos[1]), future.robot_theta, float(future.robot_goal[0]), float(future.robot_goal[1]),
        future.robot_radius, table, unicycle, cfg.time_step, cfg.episode_time_limit - 1,
        cfg.outcome_order == "timeout_first", np.ascontiguousarray(margins), grid, HEADING_BINS, reach,
        future.steps if horizon is None else horizon, max_expansions, horizon is None, vertices, following,
        float(wall_margin))
    seconds = time.perf_counter() - start
    if status == 1:
        return Plan(table[chain], int(expansions), seconds, partial=None)
    return Plan(None, int(expansions), seconds, exhausted=status == -1, partial=table[chain])


@dataclass(frozen=True)
class Replay:
    """A plan played through the ordinary simulator step."""

    event: str
    """How the episode ended: success, collision, timeout (or `running` if the plan ended first)."""
    steps: int
    time: float
    """Seconds of simulated time to the end."""
    min_clearance: float
    """Smallest clearance over the played steps (m)."""


def verify(cfg: SimConfig, case: Case, actions: np.ndarray) -> Replay:
    """Play `actions` from `case` in a fresh `CrowdSim`; what the simulator says happened."""
    from aemcarl.sim.dynamics import event_name, is_terminal

    sim = CrowdSim(cfg, batch_size=1)
    sim.reset([case])
    clearance = math.inf
    for step, action in enumerate(actions, start=1):
        result = sim.step(np.asarray(action, dtype=np.float64)[None])
        clearance = min(clearance, float(result.d_min[0]))
        if is_terminal(result.event[0]):
            return Replay(event_name(result.event[0]), step, float(sim.state.time[0]), clearance)
    return Replay("running", len(actions), float(sim.state.time[0]), clearance)


@dataclass(frozen=True)
class CaseCeiling:
    """The clairvoyant answer for one case: solvable (a verified plan) or not shown so."""

    case: int
    solvable: bool
    arrival: float | None
    """Seconds to the goal of the verified plan (None when not solvable)."""
    steps: int | None
    expansions: int
    seconds: float
    exhausted: bool
    min_clearance: float | None

    def to_dict(self) -> dict:
        """JSON-ready."""
        return dict(self.__dict__)


def ceiling_of(cfg: SimConfig, case_number: int, case: Case, margin: float = 0.0, grid: float = DEFAULT_GRID,
               max_expansions: int = DEFAULT_EXPANSIONS) -> CaseCeiling:
    """Roll out, search and verify one case; solvable only if the replayed plan succeeds with the margin."""
    start = time.perf_counter()
    future = roll_out(cfg, case)
    plan = solve(future, cfg, margin, grid, max_expansions)
    if plan.actions is None:
        return CaseCeiling(case_number, False, None, None, plan.expansions, time.perf_counter() - start,
                           plan.exhausted, None)
    replay = verify(cfg, case, plan.actions)
    solvable = replay.event == "success" and replay.min_clearance >= margin
    return CaseCeiling(case_number, solvable, replay.time if solvable else None, replay.steps if solvable else None,
                       plan.expansions, time.perf_counter() - start, plan.exhausted, replay.min_clearance)
