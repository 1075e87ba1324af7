"""Play many episodes at once with the episode driver and hand each one over when it ends.

`explore` is the loop; `Explorer` plays a whole round of RL episodes with the weights it is given, the
same object whether it runs in the learner's process, in a worker process or as a Ray actor
(`aemcarl.train.explorers`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np
import torch

from aemcarl.models.rows import HUMAN_TARGET_DIM, ROBOT_DIM
from aemcarl.models.transform import robot_centric
from aemcarl.policies.registry import build_value_policy, learned_spec, planning_config
from aemcarl.policies.value_planner import ValuePolicy
from aemcarl.sim.config import SimConfig, make_config
from aemcarl.sim.driver import EpisodeDriver
from aemcarl.sim.dynamics import OUTCOME_NAMES, Event
from aemcarl.sim.simulator import CrowdSim
from aemcarl.train.config import TrainConfig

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

    def played(self) -> PlayedEpisode:
        """The episode as stacked arrays, cheap to send to another process."""
        targets = _stack_padded(self.human_targets, 0.0).numpy() if self.human_targets else None
        return PlayedEpisode(self.index, self.seed, self.event, self.time, np.asarray(self.rewards, np.float32),
                             _stack_padded(self.rows, 0.0).numpy(), _stack_padded(self.masks, True).numpy(), targets)


@dataclass
class PlayedEpisode:
    """A finished episode as arrays: what an explorer hands to the learner.

    Shape: rows (T, N, D), masks (T, N) (True = padding), rewards (T,), human_targets (T, N, 4) or None.
    """

    index: int
    seed: int
    event: int
    time: float
    rewards: np.ndarray
    rows: np.ndarray
    masks: np.ndarray
    human_targets: np.ndarray | None = None

    @property
    def outcome(self) -> str:
        """success, collision or timeout."""
        return OUTCOME_NAMES[Event(self.event)]


def _stack_padded(steps: list[torch.Tensor], fill: float | bool) -> torch.Tensor:
    """Stack per-step (N_t, ...) tensors, padding to the largest N_t with `fill`.

    The batch's human slots grow when a larger crowd starts in another env (mixed crowd sizes), so one
    episode's early steps can have fewer (padding) slots than its late ones.
    """
    width = max(step.shape[0] for step in steps)
    if all(step.shape[0] == width for step in steps):
        return torch.stack(steps).cpu()
    out = torch.full((len(steps), width, *steps[0].shape[1:]), fill, dtype=steps[0].dtype)
    for t, step in enumerate(steps):
        out[t, : step.shape[0]] = step.cpu()
    return out


def training_sim_config(config: TrainConfig) -> SimConfig:
    """The simulator a run trains in: its preset and overrides, with the policy's own reward unless one is set."""
    overrides = dict(config.sim_overrides)
    reward = overrides.pop("reward", None)
    sim_cfg = make_config(config.sim_preset, reward=reward, **overrides)
    return planning_config(config.policy, sim_cfg) if reward is None else sim_cfg


def training_crowd(config: TrainConfig) -> int | None:
    """Humans per training episode: the simulator's crowd, or 1 for policies trained alone (CADRL)."""
    return None if learned_spec(config.policy).multiagent_training else 1


@dataclass
class Round:
    """The episodes of one exploration round, with what playing them cost."""

    index: int
    episodes: list[PlayedEpisode]
    seconds: float
    """Wall seconds of the whole round (simulation, lookahead and network)."""
    lookahead: float
    """Of which in the policy's decisions (lookahead and value network)."""
    cpu_seconds: float
    """CPU seconds the explorer's process spent on the round."""


class Explorer:
    """Plays rounds of RL episodes, epsilon-greedy, with the weights it is handed for each round.

    A round depends only on (config, round index, its episodes, the weights): its exploration noise is
    seeded by (seed, round), so it is the same wherever it is played.
    """

    def __init__(self, config: TrainConfig) -> None:
        torch.set_num_threads(1)
        self.config = config
        self.sim_cfg = training_sim_config(config)
        self.human_num = training_crowd(config)
        self.policy = build_value_policy(config.policy, self.sim_cfg, config.device, config.gamma,
                                         reward=self.sim_cfg.reward)
        self.policy.model.eval()  # decisions without dropout noise; only the learner trains

    def play(self, index: int, items: list[tuple[int, int]], weights: dict[str, np.ndarray]) -> Round:
        """Play the episodes `items` = [(episode index, seed), ...] of round `index` with `weights`."""
        wall, cpu = time.perf_counter(), time.process_time()
        self.policy.model.load_state_dict({key: torch.from_numpy(value) for key, value in weights.items()})
        self.policy.rng = np.random.default_rng((self.config.seed, index))
        torch.manual_seed(self.config.seed * 1_000_003 + index)
        rl, lookahead = self.config.rl, 0.0

        def act(sim: CrowdSim, episode: np.ndarray) -> np.ndarray:
            nonlocal lookahead
            start = time.perf_counter()
            self.policy.epsilon = np.array([rl.epsilon_at(int(k)) for k in episode])
            actions = self.policy.act_batch(sim)
            lookahead += time.perf_counter() - start
            return actions

        episodes = [ep.played() for ep in explore(self.sim_cfg, act, self.policy, items, rl.num_envs, "train",
                                                   self.human_num)]
        return Round(index, episodes, time.perf_counter() - wall, lookahead, time.process_time() - cpu)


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
