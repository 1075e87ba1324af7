"""The human-model contract and its registry."""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from aemcarl.registry import Registry
from aemcarl.sim.config import SimConfig
from aemcarl.sim.route import steering_goals
from aemcarl.sim.scenarios import Case
from aemcarl.sim.state import CrowdState


class HumanStep(NamedTuple):
    """The humans one step later; shapes as in `CrowdState`."""

    pos: np.ndarray  # (B, N, 2)
    vel: np.ndarray  # (B, N, 2)
    mask: np.ndarray  # (B, N) True = padding


class HumanModel(Protocol):
    """Moves every human of B envs by one step. Must not depend on the robot's pending action."""

    def step(self, state: CrowdState) -> HumanStep:
        """Humans' next positions and velocities, from the current state only."""
        ...


@runtime_checkable
class TrackedHumanModel(HumanModel, Protocol):
    """A human model that keeps per-env state (replayed tracks): each env is started with its case.

    Envs of a simulator using one cannot be dropped or reordered mid-run.
    """

    def reset(self, index: int, case: Case) -> None:
        """Start env `index` on `case`."""
        ...

    def state_at(self, index: int, t: float, slots: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions (slots, 2), velocities (slots, 2) and padding mask (slots,) of env `index` at time t."""
        ...


def integrate(state: CrowdState, velocities: np.ndarray, dt: float) -> HumanStep:
    """P' = p + v dt for velocity-based models; padded humans stay where they are."""
    velocities = np.where(state.human_mask[..., None], 0.0, velocities)
    return HumanStep(state.human_pos + velocities * dt, velocities, state.human_mask)


def human_targets(state: CrowdState) -> np.ndarray:
    """(B, N, 2) where each person heads now: the goal, or among static obstacles the point along the route.

    The route (`sim.route.steering_goals`, the robot's own rule) is what a person walking to a door does
    instead of pressing into the wall beside it; with the goal in plain sight, and on every open plane,
    the goal itself.
    """
    if not state.obstacle_slots:
        return state.human_goal
    return steering_goals(state.human_pos, state.human_goal, state.human_radius, state.obstacle_vertices,
                          state.obstacle_next, skip=state.human_mask)


def goal_direction(state: CrowdState) -> np.ndarray:
    """Humans' preferred velocity as CrowdNav's ORCA sets it: target offset, unit length once beyond 1 m."""
    offset = human_targets(state) - state.human_pos
    speed = np.sqrt(offset[..., 0] * offset[..., 0] + offset[..., 1] * offset[..., 1])
    return np.where((speed > 1)[..., None], offset / np.maximum(speed, 1e-300)[..., None], offset)


HUMAN_MODELS: Registry[HumanModel] = Registry("human model", {
    "orca": "aemcarl.sim.humans.orca:OrcaHumans",
    "social_force": "aemcarl.sim.humans.social_force:SocialForceHumans",
    "linear": "aemcarl.sim.humans.linear:LinearHumans",
    "mixed": "aemcarl.sim.humans.mixed:MixedHumans",
    "replay": "aemcarl.sim.humans.replay:ReplayHumans",
})
"""Human models by name; `replay` is chosen by the replay scenario, the others by `SimConfig.human_policy`."""


def register(name: str) -> Callable[[Callable[[SimConfig], HumanModel]], Callable[[SimConfig], HumanModel]]:
    """Class decorator adding a human model factory `SimConfig -> HumanModel` (a taken name is an error)."""

    def wrap(factory: Callable[[SimConfig], HumanModel]) -> Callable[[SimConfig], HumanModel]:
        return HUMAN_MODELS.register(name, factory)

    return wrap


def make_human_model(name: str, cfg: SimConfig) -> HumanModel:
    """Build the human model `name` for `cfg`."""
    return HUMAN_MODELS.factory(name)(cfg)
