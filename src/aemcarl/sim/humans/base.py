"""The human-model contract and its registry."""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple, Protocol

import numpy as np

from aemcarl.errors import ConfigError, unknown_name
from aemcarl.sim.config import SimConfig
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


def integrate(state: CrowdState, velocities: np.ndarray, dt: float) -> HumanStep:
    """P' = p + v dt for velocity-based models; padded humans stay where they are."""
    velocities = np.where(state.human_mask[..., None], 0.0, velocities)
    return HumanStep(state.human_pos + velocities * dt, velocities, state.human_mask)


def goal_direction(state: CrowdState) -> np.ndarray:
    """Humans' preferred velocity as CrowdNav's ORCA sets it: goal offset, unit length once beyond 1 m."""
    offset = state.human_goal - state.human_pos
    speed = np.sqrt(offset[..., 0] * offset[..., 0] + offset[..., 1] * offset[..., 1])
    return np.where((speed > 1)[..., None], offset / np.maximum(speed, 1e-300)[..., None], offset)


HUMAN_MODELS: dict[str, Callable[[SimConfig], HumanModel]] = {}


def register(name: str) -> Callable:
    """Class decorator adding a model factory to the registry (duplicate names are an error)."""

    def wrap(factory: Callable) -> Callable:
        if name in HUMAN_MODELS:
            raise ConfigError(f"human model {name!r} is already registered")
        HUMAN_MODELS[name] = factory
        return factory

    return wrap


def make_human_model(name: str, cfg: SimConfig) -> HumanModel:
    """Build the human model `name` for `cfg`."""
    # Imported here so the registry fills itself on first use.
    from aemcarl.sim.humans import linear, orca, replay, social_force  # noqa: F401

    if name not in HUMAN_MODELS:
        raise unknown_name("human model", name, HUMAN_MODELS)
    return HUMAN_MODELS[name](cfg)
