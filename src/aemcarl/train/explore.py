"""Play many episodes at once on the batched simulator and hand each one over when it ends."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np
import torch

from aemcarl.policies.transform import ROBOT_DIM, robot_centric
from aemcarl.policies.value_planner import ValuePolicy
from aemcarl.sim.config import SimConfig
from aemcarl.sim.dynamics import Event
from aemcarl.sim.simulator import CrowdSim, sample_seeded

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
        return {Event.SUCCESS: "success", Event.COLLISION: "collision", Event.TIMEOUT: "timeout"}[Event(self.event)]


def explore(
    cfg: SimConfig, actor: Actor, featurizer: ValuePolicy, episodes: Iterable[tuple[int, int]], num_envs: int,
    phase: str = "train", human_num: int | None = None, record: bool = True,
) -> Iterator[Episode]:
    """Yield episodes `(index, seed)` as they finish, `num_envs` played at once.

    The generator is lazy: while the caller works on a yielded episode (gradient steps), the
    other envs wait, so the policy that acts is never more than `num_envs` episodes stale. When the
    featurizer's model learns to predict humans (MP-RGL), each step also records their true next states.
    """
    targets_wanted = record and hasattr(featurizer.model, "prediction_loss")
    queue = iter(episodes)
    sim = CrowdSim(cfg, batch_size=num_envs)
    running: list[Episode | None] = [None] * num_envs
    index = np.full(num_envs, -1)

    def start(slots: list[int]) -> None:
        cases, targets = [], []
        for b in slots:
            item = next(queue, None)
            running[b] = None
            if item is None:
                continue
            k, seed = item
            cases.append(sample_seeded(cfg, seed, phase, human_num))
            targets.append(b)
            running[b] = Episode(index=k, seed=seed, event=0, time=0.0)
            index[b] = k
        if cases:
            sim.reset(cases, targets)

    start(list(range(num_envs)))
    while any(ep is not None for ep in running):
        if record:
            rows, mask = featurizer.state_rows(sim.state)
            robot_before = featurizer.as_tensor(sim.state.robot_rows())
        result = sim.step(actor(sim, index))
        if targets_wanted:
            after = robot_centric(robot_before, featurizer.as_tensor(sim.state.human_rows()))
            targets = after[..., ROBOT_DIM : ROBOT_DIM + 4]
        ended = []
        for b, ep in enumerate(running):
            if ep is None:
                continue
            ep.rewards.append(float(result.reward[b]))
            if record:
                ep.rows.append(rows[b])
                ep.masks.append(mask[b])
            if targets_wanted:
                ep.human_targets.append(targets[b])
            if result.event[b] >= Event.SUCCESS:
                ep.event, ep.time = int(result.event[b]), float(sim.state.time[b])
                ended.append(b)
        for b in ended:
            yield running[b]
        if ended:
            start(ended)
