"""The robot-policy contract shared by ORCA, linear and every learned policy."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from aemcarl.errors import ConfigError
from aemcarl.sim.dynamics import Event
from aemcarl.sim.obstacles import pack, wall
from aemcarl.sim.simulator import CrowdSim
from aemcarl.sim.state import PADDING, CrowdState


class Policy(Protocol):
    """Maps observations to robot actions: velocities (holonomic) or (speed, turn) (unicycle)."""

    name: str

    def act_batch(self, sim: CrowdSim) -> np.ndarray:
        """(B, 2) actions for every env of `sim` (policies may use its lookahead)."""
        ...

    def act(self, observation: dict) -> np.ndarray:
        """(2,) action for one plain observation (robot full state, humans' observable states)."""
        ...


@runtime_checkable
class ExplainedPolicy(Policy, Protocol):
    """A policy that tells what its network looked at for the actions it just chose.

    After `act_batch`, `last_insight` maps names to per-env arrays (leading dim B): `human_weights`
    (B, N) when `record_attention` is on, `token_steps` (B, N + 1) for AEMCARL.
    """

    record_attention: bool
    last_insight: dict[str, np.ndarray]


def state_from_observation(observation: dict) -> CrowdState:
    """A one-env `CrowdState` holding what an observation shows (humans' goals unknown: their position).

    Obstacle segments (`obstacles` (M, 4), `obstacle_mask`) become walls, one per unmasked segment.
    """
    robot = np.asarray(observation["robot"], dtype=np.float64)[None]
    humans = np.asarray(observation["humans"], dtype=np.float64).reshape(1, -1, 5)
    mask = np.asarray(observation.get("human_mask", np.zeros(humans.shape[1])), dtype=bool).reshape(1, -1)
    if humans.shape[1] == 0:  # nobody in view: one masked slot, which no model attends to
        humans, mask = np.array([[[0.0, 0.0, 0.0, 0.0, PADDING["human_radius"]]]]), np.ones((1, 1), dtype=bool)
    vertices, following = walls_from_segments(observation.get("obstacles"), observation.get("obstacle_mask"))
    return CrowdState(
        robot_pos=robot[:, 0:2], robot_vel=robot[:, 2:4], robot_theta=robot[:, 8], robot_goal=robot[:, 5:7],
        robot_radius=robot[:, 4], robot_v_pref=robot[:, 7],
        human_pos=humans[..., 0:2], human_vel=humans[..., 2:4], human_goal=humans[..., 0:2].copy(),
        human_radius=humans[..., 4], human_v_pref=np.ones(humans.shape[:2]), human_mask=mask,
        time=np.zeros(1), obstacle_vertices=vertices, obstacle_next=following,
    )


def walls_from_segments(segments: np.ndarray | None, mask: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(1, 2M, 2) vertices and (1, 2M) next indices of M segments (x0, y0, x1, y1) as walls; masked rows dropped."""
    if segments is None:
        return np.zeros((1, 0, 2)), np.zeros((1, 0), dtype=np.int64)
    rows = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    if mask is not None:
        rows = rows[~np.asarray(mask, dtype=bool).reshape(-1)]
    if not np.isfinite(rows).all():
        raise ConfigError("obstacle segments must be finite numbers")
    vertices, following = pack([wall(*row) for row in rows], 2 * len(rows))
    return vertices[None], following[None]


WALL_RULES = 2
"""Version of `planned_values`' static-obstacle rules (1: a wall at its reward alone; 2: and never while a free
move exists). The benchmark replays the episodes a learned policy played among walls under another version."""


def planned_values(reward: np.ndarray, next_values: np.ndarray, gamma: float, time_step: float,
                   v_pref: np.ndarray, event: np.ndarray | None = None) -> np.ndarray:
    """(B, K) r(s, a) + gamma^(dt v_pref) V(s'_a): what every value planner maximises (torch or ONNX values).

    `event` (B, K) is what each candidate ends in (the lookahead's `outcome.event`). Two rules for static
    obstacles, both idle on an open plane, so every CrowdNav result stays as it was:
    - a candidate into a wall is valued at its reward alone: the episode ends there, and the network's value
      of a robot inside a wall is no evidence (without this rule the planners chose a wall over a free move,
      the next state past the wall looking clear);
    - a candidate into a wall is never chosen while a free one (hitting neither a wall nor a person) exists
      in its env: it is valued -inf. A network that values every free move below the wall's penalty would
      otherwise drive into the wall; between a wall and a person (no free move), CrowdNav's values decide.
    CrowdNav's rule, which adds V(s') to every candidate, a collision with a person included, is kept for
    people.
    """
    future = (gamma ** (time_step * np.asarray(v_pref)))[:, None] * next_values
    if event is None:
        return reward + future
    wall_hit = event == Event.COLLISION_OBSTACLE
    q = reward + np.where(wall_hit, 0.0, future)
    free = ~wall_hit & (event != Event.COLLISION)
    return np.where(wall_hit & free.any(axis=1, keepdims=True), -np.inf, q)


def velocity_to_action(velocity: np.ndarray, state: CrowdState, kinematics: str) -> np.ndarray:
    """Turn desired velocities (B, 2) into actions of the kinematics (unicycle: turn clipped to +-pi/4)."""
    if kinematics == "holonomic":
        return velocity
    speed = np.sqrt((velocity * velocity).sum(-1))
    turn = np.arctan2(velocity[:, 1], velocity[:, 0]) - state.robot_theta
    turn = (turn + np.pi) % (2 * np.pi) - np.pi
    return np.stack([speed, np.clip(turn, -np.pi / 4, np.pi / 4)], axis=1)
