"""Play many episodes at once with the episode driver and hand each one over when it ends."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np
import torch

from aemcarl.models.rows import HUMAN_TARGET_DIM, ROBOT_DIM
from aemcarl.models.transform import robot_centric
from aemcarl.policies.value_planner import ValuePolicy
from aemcarl.sim.config import SimConfig
from aemcarl.sim.driver import EpisodeDriver
from aemcarl.sim.dynamics import OUTCOME_NAMES, Event
from aemcarl.sim.simulator import CrowdSim

Actor = Callable[[CrowdSim, np.ndarray], np.ndarray]
"""(sim, episode index per env) -> (B, 2) actions."""


@dataclass
class Episode:
    """One finished episode: the robot-centric state before each action, and the rewards."""

    index: int
    seed: int
    event: int
    time: float
    rewards: list[float] = field(default_factory=list)
    rows: list[torch.Tensor] = field(default_factory=list)
    masks: list[torch.Tensor] = field(default_factory=list)
    human_targets: list[torch.Tensor] = field(default_factory=list)
    """Per step, the humans' true next (px, py, vx, vy) in that step's robot frame (learned predictors)."""

    @property
    def outcome(self) -> str:
        """success, collision or timeout."""
        return OUTCOME_NAMES[Event(self.event)]


def explore(
    cfg: SimConfig, actor: Actor, featurizer: ValuePolicy, episodes: Iterable[tuple[int, int]], num_envs: int,
    phase: str = "train", human_num: int | None = None,
) -> Iterator[Episode]:
    """Yield episodes `(index, seed)` as they finish, `num_envs` played at once, with the rows they saw.

    The generator is lazy: while the caller works on a yielded episode (gradient steps), the
    other envs wait, so the policy that acts is never more than `num_envs` episodes stale. When the
    featurizer's network learns to predict humans (MP-RGL), each step also records their true next states.
    """
    targets_wanted = featurizer.model.predicts_humans
    driver = EpisodeDriver(cfg, episodes, num_envs, phase, human_num)
    running: list[Episode | None] = [None] * num_envs
    index = np.full(num_envs, -1)

    def begin(envs: list[int]) -> None:
        for b in envs:
            k, seed = driver.playing[b]
            running[b] = Episode(index=k, seed=seed, event=0, time=0.0)
            index[b] = k

    begin(driver.start())
    sim = driver.sim
    while driver.running:
        rows, mask = featurizer.state_rows(sim.state)
        if targets_wanted:
            robot_before = featurizer.as_tensor(sim.state.robot_rows())
        result, ended = driver.step(actor(sim, index))
        if targets_wanted:
            after = robot_centric(robot_before, featurizer.as_tensor(sim.state.human_rows()))
            targets = after[..., ROBOT_DIM : ROBOT_DIM + HUMAN_TARGET_DIM]
        for b, item in enumerate(driver.playing):
            if item is None:
                continue
            ep = running[b]
            ep.rewards.append(float(result.reward[b]))
            ep.rows.append(rows[b])
            ep.masks.append(mask[b])
            if targets_wanted:
                ep.human_targets.append(targets[b])
        for b in ended:
            running[b].event, running[b].time = int(result.event[b]), float(sim.state.time[b])
        for b in ended:
            yield running[b]
        if ended:
            begin(driver.restart(ended))
