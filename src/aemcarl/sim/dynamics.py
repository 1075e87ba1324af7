"""One simulation step, batched: robot motion, swept collision test, outcome.

The same functions serve the Gymnasium env, the batched env and the lookahead planner: a step
of B envs is `evaluate_step` with one candidate per env, a lookahead is `evaluate_step` with all
81 candidates per env. Every formula follows CrowdNav's operation order, so results agree with
it to the bit wherever numpy's elementwise IEEE arithmetic is what CrowdNav computes.
"""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

import numpy as np

from aemcarl.sim import kernels
from aemcarl.sim.config import SimConfig
from aemcarl.sim.state import CrowdState


class Event(IntEnum):
    """What a step ended in; `DANGER` is a non-terminal step closer than the discomfort distance."""

    NOTHING = 0
    DANGER = 1
    SUCCESS = 2
    COLLISION = 3
    TIMEOUT = 4
    COLLISION_OBSTACLE = 5
    """The robot hit a static obstacle (a wall, a pillar): it ends the episode like a collision with a person."""


OUTCOME_NAMES = {Event.SUCCESS: "success", Event.COLLISION: "collision", Event.TIMEOUT: "timeout",
                 Event.COLLISION_OBSTACLE: "collision"}
"""The outcome of an episode, by the event that ended it (a wall hit is a collision; records say which)."""
_SUCCESS, _COLLISION, _TIMEOUT = int(Event.SUCCESS), int(Event.COLLISION), int(Event.TIMEOUT)
_COLLISION_OBSTACLE = int(Event.COLLISION_OBSTACLE)
"""Plain ints for the per-step comparisons (an Enum member lookup costs microseconds on every step)."""


def is_terminal(event: np.ndarray | int) -> np.ndarray:
    """Whether events end the episode (success, either collision, timeout); elementwise."""
    return np.asarray(event) >= _SUCCESS


def is_collision(event: np.ndarray | int) -> np.ndarray:
    """Whether events are collisions, with a person or with an obstacle; elementwise."""
    event = np.asarray(event)
    return (event == _COLLISION) | (event == _COLLISION_OBSTACLE)


def terminated_truncated(event: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gymnasium's flags: terminated on success or either collision, truncated on timeout."""
    event = np.asarray(event)
    return (event == _SUCCESS) | is_collision(event), event == _TIMEOUT


def event_name(event: int) -> str:
    """`success`, `collision`, `collision_obstacle`, `timeout`, `danger` or `nothing`."""
    event = Event(int(event))
    return event.name.lower() if event == Event.COLLISION_OBSTACLE else OUTCOME_NAMES.get(event, event.name.lower())


class RobotMotion(NamedTuple):
    """Robot after executing candidate actions; leading dims (B, K)."""

    pos: np.ndarray  # (B, K, 2)
    vel: np.ndarray  # (B, K, 2) velocity during (and after) the step
    theta: np.ndarray  # (B, K)


class StepOutcome(NamedTuple):
    """Result of candidate actions; leading dims (B, K)."""

    event: np.ndarray  # (B, K) int, `Event` values
    d_min: np.ndarray  # (B, K) smallest clearance over humans (inf with no humans)
    collision: np.ndarray  # (B, K) bool, with a person or an obstacle
    reached_goal: np.ndarray  # (B, K) bool
    motion: RobotMotion
    wall_clearance: np.ndarray | None = None  # (B, K) smallest gap to static obstacles (inf with none)


def evaluate_step(state: CrowdState, actions: np.ndarray, cfg: SimConfig) -> StepOutcome:
    """Outcome of executing each candidate action (B, K, 2) from `state`, humans at current velocity.

    Robot: holonomic p' = p + v dt; unicycle theta' = theta + turn, p' = p + v (cos, sin)(theta') dt.
    Collision: per human, the relative motion over dt (human's current velocity minus the robot's)
    is a segment; its closest distance to the origin minus both radii is the clearance, and a
    negative clearance is a collision. d_min is the smallest clearance (inf with no humans).
    Goal: the robot's end position within its radius of the goal. Events are ranked by
    `cfg.outcome_order`; timeout is global time >= episode_time_limit - 1 (CrowdNav).
    Static obstacles: the robot's disc swept along its step against every edge (`wall_clearance`,
    negative = `Event.COLLISION_OBSTACLE`; a person hit in the same step is reported instead).
    """
    pos, vel, theta, d_min, wall, collision, reached, event = kernels.step_outcome(
        state.robot_pos, state.robot_theta, state.robot_goal, state.robot_radius, state.human_pos,
        state.human_vel, state.human_radius, state.human_mask, state.time, np.ascontiguousarray(actions),
        cfg.kinematics == "unicycle", cfg.time_step, cfg.episode_time_limit - 1, cfg.reward.discomfort_dist,
        cfg.outcome_order == "timeout_first", state.obstacle_vertices, state.obstacle_next,
    )
    return StepOutcome(event, d_min, collision, reached, RobotMotion(pos, vel, theta), wall)


def human_overlaps(state: CrowdState) -> np.ndarray:
    """(B,) number of overlapping human pairs at the current positions (counted, not penalised)."""
    return kernels.overlap_counts(state.human_pos, state.human_radius, state.human_mask)
