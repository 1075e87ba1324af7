"""Step rewards as plugins: a reward maps a (batched) step outcome to a (B, K) array.

`vanilla` is CrowdNav's reward; `adaptive` (`aemcarl.sim.adaptive_reward`) the AEMCARL paper's
collision-probability reward. A reward of your own plugs in through `register_reward`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from aemcarl.registry import Registry
from aemcarl.sim.config import RewardConfig, SimConfig
from aemcarl.sim.dynamics import Event, StepOutcome
from aemcarl.sim.state import CrowdState


class Reward(Protocol):
    """r(s, a) for every candidate action of every env."""

    def __call__(self, state: CrowdState, outcome: StepOutcome) -> np.ndarray:
        """(B, K) rewards of `outcome` from `state`."""
        ...


class VanillaReward:
    """CrowdNav: +1 goal, -0.25 collision, (d_min - 0.2) * 0.5 * dt in danger, 0 on timeout or else.

    A collision with a static obstacle is penalised as one with a person.
    """

    def __init__(self, cfg: SimConfig) -> None:
        self.reward: RewardConfig = cfg.reward
        self.time_step = cfg.time_step
        self._by_event = np.zeros(len(Event))
        self._by_event[Event.SUCCESS] = cfg.reward.success_reward
        self._by_event[Event.COLLISION] = cfg.reward.collision_penalty
        self._by_event[Event.COLLISION_OBSTACLE] = cfg.reward.collision_penalty
        self._danger = int(Event.DANGER)  # a plain int: an Enum member lookup per step costs microseconds

    def __call__(self, state: CrowdState, outcome: StepOutcome) -> np.ndarray:
        """Rewards by event; the discomfort penalty is scaled by dt so that it does not depend on the rate."""
        r = self.reward
        danger = (outcome.d_min - r.discomfort_dist) * r.discomfort_penalty_factor * self.time_step
        by_event = self._by_event[outcome.event]
        return np.where(outcome.event == self._danger, danger, by_event)


REWARDS: Registry[Reward] = Registry("reward", {
    "vanilla": "aemcarl.sim.rewards:VanillaReward",
    "adaptive": "aemcarl.sim.adaptive_reward:AdaptiveReward",
})
"""Reward factories `SimConfig -> Reward` by name; `RewardConfig.kind` must be one of them."""


def register_reward(name: str, factory: Callable[[SimConfig], Reward]) -> None:
    """Add a reward plugin under `name` (a taken name is an error)."""
    REWARDS.register(name, factory)


class ProgressReward:
    """A reward plus `progress` per metre gained toward the goal along the route (`RewardConfig.progress`).

    Gain: the route distance (`sim.route.route_distances`) before the step minus after it, for every
    candidate; a step away from the goal costs as much as the same step toward it earns. A step into a
    static obstacle gains nothing: its end lies in or past the obstacle, where the route distance is a
    shortcut through it (it paid such a step that shortcut, which can outweigh the collision penalty).
    """

    def __init__(self, base: Reward, weight: float) -> None:
        self.base, self.weight = base, weight

    def __call__(self, state: CrowdState, outcome: StepOutcome) -> np.ndarray:
        """(B, K) the base reward plus the weighted route gain of each candidate."""
        from aemcarl.sim.route import route_distances

        args = (state.robot_goal, state.robot_radius, state.obstacle_vertices, state.obstacle_next)
        before = route_distances(state.robot_pos[:, None], *args)
        after = route_distances(outcome.motion.pos, *args)
        gain = np.where(outcome.event == Event.COLLISION_OBSTACLE, 0.0, before - after)
        return self.base(state, outcome) + self.weight * gain


def make_reward(cfg: SimConfig) -> Reward:
    """The reward named by `cfg.reward.kind`, with the route-progress term when `cfg.reward.progress` > 0."""
    reward = REWARDS.factory(cfg.reward.kind)(cfg)
    return ProgressReward(reward, cfg.reward.progress) if cfg.reward.progress > 0 else reward
