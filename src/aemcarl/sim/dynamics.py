"""One simulation step as pure batched numpy: robot motion, swept collision test, outcome.

The same functions serve the Gymnasium env, the batched env and the lookahead planner: a step
of B envs is `evaluate_step` with one candidate per env, a lookahead is `evaluate_step` with all
81 candidates per env. Every formula follows CrowdNav's operation order, so results agree with
it to the bit wherever numpy's elementwise IEEE arithmetic is what CrowdNav computes.
"""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

import numpy as np

from aemcarl.sim.config import SimConfig
from aemcarl.sim.state import CrowdState


class Event(IntEnum):
    """What a step ended in; `DANGER` is a non-terminal step closer than the discomfort distance."""

    NOTHING = 0
    DANGER = 1
    SUCCESS = 2
    COLLISION = 3
    TIMEOUT = 4

    @property
    def terminal(self) -> bool:
        return self >= Event.SUCCESS


OUTCOME_NAMES = {Event.SUCCESS: "success", Event.COLLISION: "collision", Event.TIMEOUT: "timeout"}


class RobotMotion(NamedTuple):
    """Robot after executing candidate actions; leading dims (B, K)."""

    pos: np.ndarray  # (B, K, 2)
    vel: np.ndarray  # (B, K, 2) velocity during (and after) the step
    theta: np.ndarray  # (B, K)
    sweep_vel: np.ndarray  # (B, K, 2) velocity along the step, used by the collision sweep


def robot_motion(state: CrowdState, actions: np.ndarray, kinematics: str, dt: float) -> RobotMotion:
    """Propagate the robot by each candidate action (B, K, 2) for one step of `dt` s.

    Holonomic actions are (vx, vy); unicycle actions are (speed, turn): theta' = theta + turn,
    p' = p + v (cos theta', sin theta') dt. The heading is stored modulo 2 pi as CrowdNav does.
    """
    pos = state.robot_pos[:, None, :]
    if kinematics == "holonomic":
        vel = actions
        new_pos = pos + vel * dt
        theta = np.broadcast_to(state.robot_theta[:, None], actions.shape[:2])
        return RobotMotion(new_pos, vel, theta, vel)
    speed, turn = actions[..., 0], actions[..., 1]
    heading = state.robot_theta[:, None] + turn
    new_pos = np.stack(
        [pos[..., 0] + np.cos(heading) * speed * dt, pos[..., 1] + np.sin(heading) * speed * dt], axis=-1
    )
    theta = heading % (2 * np.pi)
    vel = np.stack([speed * np.cos(theta), speed * np.sin(theta)], axis=-1)
    # During the step the robot moves along `heading`; the collision sweep uses that velocity.
    sweep_vel = np.stack([speed * np.cos(heading), speed * np.sin(heading)], axis=-1)
    return RobotMotion(new_pos, vel, theta, sweep_vel)


def swept_clearance(state: CrowdState, robot_vel: np.ndarray, dt: float) -> np.ndarray:
    """(B, K, N) smallest boundary distance between robot and each human during the step.

    The humans' relative motion over dt (their current velocity minus the robot's) is a segment;
    its closest distance to the origin minus both radii is the clearance (negative = collision).
    Padded humans get +inf.
    """
    rel = state.human_pos - state.robot_pos[:, None, :]  # (B, N, 2)
    px, py = rel[:, None, :, 0], rel[:, None, :, 1]  # (B, 1, N)
    vx = state.human_vel[:, None, :, 0] - robot_vel[..., 0:1]  # (B, K, N)
    vy = state.human_vel[:, None, :, 1] - robot_vel[..., 1:2]
    ex, ey = px + vx * dt, py + vy * dt
    sx, sy = ex - px, ey - py
    denom = sx * sx + sy * sy
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(denom == 0, 0.0, ((0 - px) * sx + (0 - py) * sy) / denom)
    u = np.clip(u, 0.0, 1.0)
    cx, cy = px + u * sx, py + u * sy
    dist = np.sqrt(cx * cx + cy * cy)
    clearance = dist - state.human_radius[:, None, :] - state.robot_radius[:, None, None]
    return np.where(state.human_mask[:, None, :], np.inf, clearance)


class StepOutcome(NamedTuple):
    """Result of candidate actions; leading dims (B, K)."""

    event: np.ndarray  # (B, K) int, `Event` values
    d_min: np.ndarray  # (B, K) smallest clearance over humans (inf with no humans)
    collision: np.ndarray  # (B, K) bool
    reached_goal: np.ndarray  # (B, K) bool
    motion: RobotMotion


def evaluate_step(state: CrowdState, actions: np.ndarray, cfg: SimConfig) -> StepOutcome:
    """Outcome of executing each candidate action (B, K, 2) from `state`, humans at current velocity."""
    dt = cfg.time_step
    motion = robot_motion(state, actions, cfg.kinematics, dt)
    clearance = swept_clearance(state, motion.sweep_vel, dt)
    collision = (clearance < 0).any(axis=-1)
    d_min = clearance.min(axis=-1, initial=np.inf)
    to_goal = motion.pos - state.robot_goal[:, None, :]
    reached = np.sqrt(to_goal[..., 0] * to_goal[..., 0] + to_goal[..., 1] * to_goal[..., 1]) < (
        state.robot_radius[:, None]
    )
    timeout = np.broadcast_to((state.time >= cfg.time_limit - 1)[:, None], collision.shape)
    danger = d_min < cfg.reward.discomfort_dist
    if cfg.outcome_order == "timeout_first":  # CrowdNav: a collision on the last step reads as timeout
        conditions = [timeout, collision, reached, danger]
        choices = [Event.TIMEOUT, Event.COLLISION, Event.SUCCESS, Event.DANGER]
    else:
        conditions = [collision, reached, timeout, danger]
        choices = [Event.COLLISION, Event.SUCCESS, Event.TIMEOUT, Event.DANGER]
    event = np.select(conditions, [int(c) for c in choices], default=int(Event.NOTHING))
    return StepOutcome(event, d_min, collision, reached, motion)


def human_overlaps(state: CrowdState) -> np.ndarray:
    """(B,) number of overlapping human pairs at the current positions (counted, not penalised)."""
    delta = state.human_pos[:, :, None, :] - state.human_pos[:, None, :, :]
    dist = np.sqrt((delta * delta).sum(-1)) - state.human_radius[:, :, None] - state.human_radius[:, None, :]
    valid = ~(state.human_mask[:, :, None] | state.human_mask[:, None, :])
    upper = np.triu(np.ones(dist.shape[1:], dtype=bool), k=1)
    return ((dist < 0) & valid & upper).sum(axis=(1, 2))
