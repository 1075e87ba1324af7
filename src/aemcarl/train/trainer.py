"""Imitation learning from ORCA, then value-based RL: CrowdNav's recipe as one readable loop.

Where this keeps or changes CrowdNav's semantics:
- Kept: IL targets are the discounted returns of ORCA demonstrations (safety space 0.15); RL
  targets r + gamma^(dt v_pref) V_target(s') are computed once, with the target network, when an
  episode is stored (a terminal step's target is its reward); timeouts are not stored; the IL
  transitions stay in the memory when RL starts; the episode seeds continue CrowdNav's train
  counter (IL cases 0..2999, RL from 3000).
- Changed: RL episodes are played in rounds of `sync_interval` episodes, `num_envs` at once on the
  batched simulator, by explorers that run beside the learner (a worker process by default, so both
  cores work); the learner stores a round's episodes in order, each followed by its `train_batches`
  gradient steps, while the next round is played with weights one round older (`staleness`), so the
  acting policy is 1 to 2 rounds stale (CrowdNav: 1 episode). The checkpoint kept is the best on
  validation (success rate, then discounted return), where CrowdNav keeps the last.
"""

from __future__ import annotations

import copy
import csv
import dataclasses
import json
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from aemcarl import __version__
from aemcarl.errors import ConfigError
from aemcarl.evaluate.metrics import summarize
from aemcarl.evaluate.runner import run_episodes
from aemcarl.io import atomic_write, git_commit, load_weights, machine, save_json, save_torch, save_weights
from aemcarl.policies.orca import OrcaPolicy
from aemcarl.policies.registry import build_value_policy, learned_spec
from aemcarl.policies.value_planner import ValuePolicy
from aemcarl.sim.config import SimConfig
from aemcarl.sim.driver import DEFAULT_BATCH
from aemcarl.sim.scenarios import PHASE_OFFSETS
from aemcarl.sim.simulator import CrowdSim, sample_seeded
from aemcarl.sim.state import CrowdState
from aemcarl.train.config import VALIDATION_SETS, TrainConfig
from aemcarl.train.explore import PlayedEpisode, Round, explore, training_crowd, training_sim_config
from aemcarl.train.explorers import explorer_pool, pool_kind
from aemcarl.train.memory import MemoryJournal, ReplayMemory
from aemcarl.train.status import LOG_FIELDS


@dataclass
class Timers:
    """Seconds spent per part of training (exploration ones as the explorers measured them)."""

    simulation: float = 0.0
    """Exploration rounds, wall seconds summed over the explorers (lookahead included) and the demonstrations."""
    lookahead: float = 0.0
    """Of which in the policy's decisions (lookahead and candidate values)."""
    gradient: float = 0.0
    validation: float = 0.0
    imitation_fit: float = 0.0
    waiting: float = 0.0
    """Learner idle, waiting for a round from the explorers."""
    learner_cpu: float = 0.0
    """CPU seconds of the learner's process."""
    explorer_cpu: float = 0.0
    """CPU seconds of the explorers' processes (0 when they play in the learner's)."""

    def as_dict(self) -> dict:
        """Seconds by part."""
        return dict(self.__dict__)


@dataclass
class Progress:
    """Where a run stands; saved in every checkpoint."""

    phase: str = "il"  # il -> rl -> done
    il_epochs: int = 0
    """Imitation epochs done: a run killed during imitation resumes at the next epoch (its demonstrations are
    in the checkpoint's replay memory)."""
    rl_done: list[int] = field(default_factory=list)
    best: tuple[float, float] = (-1.0, -float("inf"))
    best_episode: int = -1
    seconds: float = 0.0
    timers: dict = field(default_factory=dict)
    validations: list[dict] = field(default_factory=list)
    window: list[str] = field(default_factory=list)
    """Outcomes of the last 100 RL episodes (the logged success rate)."""
    losses: list[float] = field(default_factory=list)
    """Losses since the last log row."""
    log_bytes: int = 0
    """Length of log.csv when this checkpoint was written: a resumed run cuts what a killed one logged after it."""
    gradient_steps: int = 0
    """RL gradient steps taken (the x axis of a learning curve: validations record it)."""


def discounted_returns(rewards: list[float], discount: float) -> torch.Tensor:
    """sum_{t >= i} discount^(t - i) r_t for each step i (IL targets)."""
    out, running = [], 0.0
    for r in reversed(rewards):
        running = r + discount * running
        out.append(running)
    return torch.tensor(out[::-1], dtype=torch.float32)


class RunDir:
    """A run folder: config.json, log.csv, TensorBoard events, checkpoint.pt, best.pt (+ manifest), weights/."""

    def __init__(self, path: Path, config: TrainConfig, resume: bool) -> None:
        self.path = Path(path)
        self.config_path = self.path / "config.json"
        self.checkpoint = self.path / "checkpoint.pt"
        self.journal = self.path / "memory.journal"
        """Every push to the replay memory (`MemoryJournal`): a checkpoint records its length, not the memory."""
        self.history = self.path / "checkpoints"
        """Every RL checkpoint the run wrote (`rl_episode_NNNNNN.pt`, 0: the end of imitation), a few MB each."""
        self.best = self.path / "best.pt"
        self.log = self.path / "log.csv"
        self.curve = self.path / "curve.json"
        """Every validation so far (with its gradient steps), rewritten at each: `aemcarl plot-curves` reads it."""
        self.weights = self.path / "weights"
        """The network at every validation point (`episode_NNNNNN.pt` + manifest, weights only: ~0.1-0.6 MB),
        so any point of a learning curve can be tested again (`aemcarl evaluate --checkpoint`)."""
        if self.config_path.exists():
            saved = json.loads(self.config_path.read_text())["train"]
            if not resume:
                raise ConfigError(
                    f"run dir {str(self.path)!r} already holds a {saved.get('policy')!r} run: "
                    "pass --resume to continue it, or choose another --out"
                )
            # through the config type: a JSON list is a tuple again, a field added since the run began has its default
            mine, theirs = config.to_dict(), type(config).from_dict(saved).to_dict()
            for key in mine:
                if mine[key] != theirs.get(key):
                    raise ConfigError(
                        f"--resume: run dir {str(self.path)!r} was started with {key}={theirs.get(key)!r}, "
                        f"this command asks for {key}={mine[key]!r}"
                    )
        elif resume:
            raise ConfigError(f"--resume: no run to resume in {str(self.path)!r} (no config.json)")
        self.path.mkdir(parents=True, exist_ok=True)
        for stale in self.path.glob(".*.tmp"):  # half-written files of a run killed mid-write
            stale.unlink()

    def cut_log(self, size: int) -> None:
        """Drop what a killed run logged after its last checkpoint (log.csv back to `size` bytes).

        A run killed before its first checkpoint starts its log over: the file goes, so the next row writes
        the header again.
        """
        if size == 0:
            self.log.unlink(missing_ok=True)
        elif self.log.exists() and self.log.stat().st_size > size:
            with open(self.log, "r+b") as handle:
                handle.truncate(size)

    def write_config(self, config: TrainConfig, sim_cfg: SimConfig, command: str) -> None:
        """Write the resolved configs, command, commit and machine."""
        save_json({"train": config.to_dict(), "sim": dataclasses.asdict(sim_cfg), "command": command,
                   "commit": git_commit(), "version": __version__, "machine": machine()}, self.config_path)


class Trainer:
    """Owns the model, target network, memory and optimizer of one run."""

    def __init__(self, config: TrainConfig, run_dir: Path, resume: bool = False, command: str = "",
                 show_progress: bool = True, workers: int = 0, ray: bool = False,
                 ray_address: str | None = None) -> None:
        """Set up (or reopen, with `resume`) the run in `run_dir`.

        `workers` explorer processes play the RL rounds beside the learner (0: in this process; with `ray`
        or `ray_address`, Ray actors). The run is the same for any of them. Worker processes are
        spawned, so a script that asks for them must start training under `if __name__ == "__main__":`
        (the `aemcarl train` command asks for one by default).
        """
        torch.set_num_threads(1)
        self.config = config
        self.command = command
        self.show_progress = show_progress
        self.workers, self.ray, self.ray_address = workers, ray, ray_address
        self.explorer_kind = pool_kind(workers, ray, ray_address)  # a negative count fails here, at once
        self.run = RunDir(run_dir, config, resume)
        self.sim_cfg = training_sim_config(config)
        self.spec = learned_spec(config.policy)
        self.train_humans = training_crowd(config)
        torch.manual_seed(config.seed)
        self.policy: ValuePolicy = build_value_policy(config.policy, self.sim_cfg, config.device, config.gamma,
                                                      reward=self.sim_cfg.reward)
        self.policy.rng = np.random.default_rng(config.seed)
        self.model: nn.Module = self.policy.model
        if config.init_from is not None and not resume:
            load_weights(self.model, self._init_path(config), config.policy, self.spec.open_plane_twin)
        self.target = copy.deepcopy(self.model)
        dim = self.policy.state_rows(self._probe_state())[0].shape[-1]
        humans = self.sim_cfg.human_num if self.train_humans is None else self.train_humans
        self.predicts = self.model.predicts_humans  # MP-RGL: its predictor trains alongside
        self.memory = ReplayMemory(config.rl.capacity, max(humans, 1), dim, with_human_targets=self.predicts,
                                   journal=MemoryJournal(self.run.journal))
        self.optimizer = self._optimizer(config.optim.name, config.optim.learning_rate)
        self.compiled = config.compile == "on" or (config.compile == "auto" and self.spec.compile_pays)
        # the loss (forward and, through AOTAutograd, backward) compiled once per shape; eager otherwise
        self._compiled_loss = torch.compile(self._loss, dynamic=False) if self.compiled else None
        self.generator = torch.Generator().manual_seed(config.seed)
        self.progress = Progress()
        self.timers = Timers()
        self.versions: dict[int, dict[str, np.ndarray]] = {}
        """Weights after each recent round (-1: before RL), kept while a round still to play acts with them."""
        self._base_seconds = 0.0
        self._started: float | None = None
        self._cpu_mark: float | None = None
        self._writer = None
        self._il_optimizer_state: dict | None = None
        """The imitation phase's SGD state, from a checkpoint written during imitation."""
        self.discount = config.gamma ** (self.sim_cfg.time_step * self.sim_cfg.robot_v_pref)
        if resume and self.run.checkpoint.exists():
            self._load_checkpoint()
            self.run.cut_log(self.progress.log_bytes)
        else:
            self.run.cut_log(0)  # a run killed before its first checkpoint starts over
            self.memory.journal.truncate(0)
            self.run.write_config(config, self.sim_cfg, command)
        started = json.loads(self.run.config_path.read_text())
        self.commit, self.command = started["commit"], started["command"]  # what the run started from

    def _probe_state(self) -> CrowdState:
        sim = CrowdSim(self.sim_cfg)
        sim.reset([sample_seeded(self.sim_cfg, 0, "val", self.train_humans)])
        return sim.state

    def _optimizer(self, name: str, lr: float) -> torch.optim.Optimizer:
        if name == "adam":  # the fused kernel is ~15% faster per step here, same update
            optim = self.config.optim
            return torch.optim.Adam(self.model.parameters(), lr=lr, betas=optim.betas, eps=optim.eps, fused=True)
        return torch.optim.SGD(self.model.parameters(), lr=lr, momentum=self.config.optim.momentum)

    # ------------------------------------------------------------ checkpoints
    def _elapsed(self) -> float:
        """Training seconds so far, earlier sessions of a resumed run included."""
        started = self._started
        return self._base_seconds + (time.perf_counter() - started if started is not None else 0.0)

    def _account_cpu(self) -> None:
        """Add the learner's CPU seconds since the last call to its timer."""
        now = time.process_time()
        if self._cpu_mark is not None:
            self.timers.learner_cpu += now - self._cpu_mark
        self._cpu_mark = now

    def cpu_utilisation(self) -> float:
        """Cores kept busy on average: CPU seconds of all the run's processes / wall seconds."""
        self._account_cpu()
        seconds = self._elapsed()
        return (self.timers.learner_cpu + self.timers.explorer_cpu) / seconds if seconds > 0 else 0.0

    def _save_checkpoint(self) -> None:
        self._account_cpu()
        self.progress.seconds = self._elapsed()
        self.progress.timers = self.timers.as_dict()
        self.progress.log_bytes = self.run.log.stat().st_size if self.run.log.exists() else 0
        save_torch({
            "model": self.model.state_dict(), "target": self.target.state_dict(),
            "optimizer": self.optimizer.state_dict(), "memory": self.memory.state_dict(),
            "progress": self.progress.__dict__, "torch_rng": torch.get_rng_state(),
            "generator": self.generator.get_state(), "policy_rng": self.policy.rng.bit_generator.state,
            "versions": self.versions,
        }, self.run.checkpoint)
        if self.memory.journal is not None and self.progress.phase != "il":  # a few MB: each RL one is kept
            kept = self.run.history / f"rl_episode_{len(self.progress.rl_done):06d}.pt"  # (imitation's: the latest)
            atomic_write(kept, lambda tmp: shutil.copyfile(self.run.checkpoint, tmp))

    def _load_checkpoint(self) -> None:
        blob = torch.load(self.run.checkpoint, map_location="cpu", weights_only=False)
        self.model.load_state_dict(blob["model"])
        self.target.load_state_dict(blob["target"])
        if blob["progress"]["phase"] == "il":  # written between imitation epochs: the optimizer is their SGD
            self._il_optimizer_state = blob["optimizer"]
        else:
            self.optimizer.load_state_dict(blob["optimizer"])
        if "journal_bytes" not in blob["memory"]:  # a run begun before the journal: its memory is in here
            self.memory.journal.close()
            self.memory.journal = None
            if self.run.journal.stat().st_size == 0:
                self.run.journal.unlink()
        self.memory.load_state_dict(blob["memory"])
        self.progress = Progress(**blob["progress"])
        self.timers = Timers(**self.progress.timers) if self.progress.timers else Timers()
        torch.set_rng_state(blob["torch_rng"])
        self.generator.set_state(blob["generator"])
        self.policy.rng.bit_generator.state = blob["policy_rng"]
        self.versions = blob.get("versions", {})

    # --------------------------------------------------------------- learning
    def _loss(self, rows: torch.Tensor, mask: torch.Tensor, values: torch.Tensor,
              human_targets: torch.Tensor | None) -> torch.Tensor:
        """Value MSE, plus the predictor's MSE on the humans' next states for model-predictive policies."""
        loss = nn.functional.mse_loss(self.model(rows, mask), values)
        if human_targets is not None:
            loss = loss + self.model.prediction_loss(rows, mask, human_targets, self.sim_cfg.time_step)
        return loss

    def _gradient_step(self, batch_size: int) -> float:
        device = self.policy.device
        batch = self.memory.sample(batch_size, self.generator)
        rows, mask, values = (t.to(device) for t in batch[:3])
        targets = batch.human_targets.to(device) if batch.human_targets is not None else None
        loss = (self._compiled_loss or self._loss)(rows, mask, values, targets)
        self.optimizer.zero_grad()
        loss.backward()
        self.optimizer.step()
        self.progress.gradient_steps += 1
        return loss.item()

    def _store(self, episode: PlayedEpisode, imitation: bool) -> None:
        if episode.outcome == "timeout":  # CrowdNav stores successes and collisions only
            return
        device = self.policy.device
        # copies (torch.tensor): arrays from a Ray actor are read-only
        rows, masks = torch.tensor(episode.rows, device=device), torch.tensor(episode.masks, device=device)
        if imitation:
            values = discounted_returns(episode.rewards.tolist(), self.discount)
        else:
            rewards = torch.tensor(episode.rewards, device=device)
            with torch.no_grad():
                next_values = self.target(rows[1:], masks[1:]) if len(rows) > 1 else torch.zeros(0)
            values = rewards.clone()
            values[:-1] += self.discount * next_values
        targets = torch.tensor(episode.human_targets) if self.predicts else None
        self.memory.push(rows, masks, values, targets)

    def validate(self, cases: int | None = None) -> dict:
        """Greedy episodes on the validation set, played as `evaluate` plays them.

        Returns the outcome rates and mean discounted return over all of the set's episodes, and for a set
        of several parts the same per part (`parts`). `cases` overrides the size of every part.
        """
        start = time.perf_counter()
        self.model.eval()
        self.policy.epsilon = 0.0
        keys = ("success_rate", "collision_rate", "timeout_rate", "discounted_return")
        every, parts = [], {}
        for part in VALIDATION_SETS[self.config.rl.validation]:
            count = cases if cases is not None else part.cases if part.cases is not None else self.config.rl.val_cases
            humans = part.human_num if part.human_num is not None else (
                self.config.rl.val_humans if self.config.rl.val_humans is not None else self.train_humans)
            # a part of one crowd size plays under that size's config, as `evaluate --humans N` does (the time
            # limit of a widened circle follows the crowd, not the training run's largest one)
            fixed = {"human_num": humans, "human_num_min": None} if part.human_num is not None else {}
            cfg = dataclasses.replace(self.sim_cfg, **fixed, **dict(part.sim_overrides))
            records, _ = run_episodes(self.policy, cfg, "val", range(count), DEFAULT_BATCH, self.config.gamma,
                                      human_num=humans)
            every += records
            summary = summarize(records)
            parts[part.label] = {key: float(summary[key]) for key in keys}
        summary = summarize(every)
        self.model.train()
        self.timers.validation += time.perf_counter() - start
        metrics = {key: float(summary[key]) for key in keys}
        if len(parts) > 1:
            metrics["parts"] = parts
        return metrics

    # ------------------------------------------------------------------- phases
    @staticmethod
    def _init_path(config: TrainConfig) -> Path:
        """The weights `init_from` names: a `.pt` file, or the shipped checkpoint of a policy name."""
        from aemcarl.policies.loading import shipped_checkpoint

        path = Path(config.init_from)
        if path.suffix != ".pt":
            path = shipped_checkpoint(config.init_from)
        if not path.is_file():
            raise ConfigError(f"init_from {config.init_from!r}: no such checkpoint (a .pt file or a shipped name)")
        return path

    def imitation(self) -> None:
        """Demonstrations by ORCA, then `il.epochs` passes of MSE on their discounted returns.

        A checkpoint follows every epoch but the last (which the end of imitation writes), so a killed run
        loses at most one epoch (~35 s for AEMCARL's 1,000 steps here) and resumes to the same run.
        """
        il = self.config.il
        if self.progress.il_epochs == 0:  # a resumed imitation has its demonstrations in the replay memory
            orca = OrcaPolicy(self.sim_cfg.time_step, safety_space=il.safety_space,
                              kinematics=self.sim_cfg.kinematics, backend=self.sim_cfg.orca_backend)
            if il.teacher == "orca":
                demonstrate = lambda sim, _index: orca.act_batch(sim)  # noqa: E731
            else:
                from aemcarl.policies.clairvoyant import ClairvoyantPolicy

                planner = ClairvoyantPolicy(self.sim_cfg, margin=il.safety_space)
                if il.teacher == "ceiling":
                    demonstrate = lambda sim, _index: planner.act_batch(sim)  # noqa: E731
                else:  # ceiling_orca: even demonstrations planned, odd ones ORCA's

                    def demonstrate(sim: CrowdSim, index: np.ndarray) -> np.ndarray:
                        planned = index % 2 == 0
                        return np.where(planned[:, None], planner.act_batch(sim, planned), orca.act_batch(sim))
            items = [(k, PHASE_OFFSETS["train"] + k) for k in range(il.episodes)]
            start = time.perf_counter()
            for ep in explore(self.sim_cfg, demonstrate, self.policy, items,
                              self.config.rl.num_envs * 4, "train", self.train_humans):
                self._store(ep.played(), imitation=True)
            self.timers.simulation += time.perf_counter() - start
        start = time.perf_counter()
        optimizer = torch.optim.SGD(self.model.parameters(), lr=il.learning_rate, momentum=0.9)
        if self._il_optimizer_state is not None:
            optimizer.load_state_dict(self._il_optimizer_state)
        self.optimizer, rl_optimizer = optimizer, self.optimizer
        n, batch = len(self.memory), self.config.rl.batch_size
        for epoch in range(self.progress.il_epochs, il.epochs if n else 0):  # --il-episodes 0: nothing to fit
            order = torch.randperm(n, generator=self.generator)
            losses = []
            for i in range(0, n, batch):
                idx = order[i : i + batch]
                rows, mask, values = (t[idx].to(self.policy.device) for t in
                                      (self.memory.rows, self.memory.mask, self.memory.values))
                targets = self.memory.human_targets[idx].to(self.policy.device) if self.predicts else None
                loss = (self._compiled_loss or self._loss)(rows, mask, values, targets)
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
                losses.append(loss.item())
            self._log({"phase": "il", "epoch": epoch, "loss": float(np.mean(losses)) if losses else float("nan")})
            self.progress.il_epochs = epoch + 1
            if epoch + 1 < il.epochs:
                self.timers.imitation_fit += time.perf_counter() - start
                self._save_checkpoint()
                start = time.perf_counter()
        self.optimizer = rl_optimizer
        self.timers.imitation_fit += time.perf_counter() - start
        self.target.load_state_dict(self.model.state_dict())
        self.versions = {-1: self._snapshot()}
        self.progress.phase = "rl"
        self._save_checkpoint()

    def rounds(self) -> list[list[tuple[int, int]]]:
        """The RL episodes `(index, seed)` of every round, in order.

        Rounds are `sync_interval` episodes, cut also at every checkpoint, so a checkpoint always falls
        between rounds and a run resumed from it plays exactly what the uninterrupted run plays.
        """
        rl = self.config.rl
        offset = PHASE_OFFSETS["train"] + self.config.il.episodes
        cuts = sorted({*range(0, rl.episodes, rl.sync_interval), *range(0, rl.episodes, rl.checkpoint_interval),
                       rl.episodes})
        return [[(k, offset + k) for k in range(a, b)] for a, b in zip(cuts, cuts[1:], strict=False)]

    def _snapshot(self) -> dict[str, np.ndarray]:
        """The model's weights as arrays (what explorers are sent)."""
        return {key: value.detach().cpu().numpy().copy() for key, value in self.model.state_dict().items()}

    def _acting_version(self, index: int) -> int:
        """The weights round `index` is played with: those learned up to round index - 1 - staleness."""
        return max(index - 1 - self.config.rl.staleness, -1)

    def reinforcement(self) -> None:
        """Rounds played by the explorers, learned in order: `train_batches` gradient steps per episode."""
        plan = self.rounds()
        done = set(self.progress.rl_done)
        learned = sum(1 for items in plan if items[-1][0] in done)
        if not self.versions:  # a run started from an older checkpoint format
            self.versions = {-1: self._snapshot()}
        if not self.progress.validations:
            self._validation_point(0)
        bar = self._bar(self.config.rl.episodes, len(self.progress.rl_done))
        pool = explorer_pool(self.config, self.workers, self.ray, self.ray_address)
        try:
            in_flight: list[int] = []
            upcoming = learned
            while learned < len(plan):
                while (upcoming < len(plan) and len(in_flight) <= self.config.rl.staleness
                       and self._acting_version(upcoming) in self.versions):
                    pool.submit(upcoming, plan[upcoming], self.versions[self._acting_version(upcoming)])
                    in_flight.append(upcoming)
                    upcoming += 1
                start = time.perf_counter()
                played = pool.result(in_flight.pop(0))
                self.timers.waiting += time.perf_counter() - start
                self._learn_round(played, bar)
                learned += 1
                self.versions[played.index] = self._snapshot()
                oldest_needed = self._acting_version(learned)
                self.versions = {v: w for v, w in self.versions.items() if v >= oldest_needed}
                count = len(self.progress.rl_done)
                if count % self.config.rl.checkpoint_interval == 0 and count < self.config.rl.episodes:
                    self._save_checkpoint()
        finally:
            pool.close()
            if bar is not None:
                bar.close()
        self._validation_point(len(self.progress.rl_done))
        self.progress.phase = "done"
        self._save_checkpoint()

    def _learn_round(self, played: Round, bar: tqdm | None) -> None:
        """Store a round's episodes in order, each followed by its gradient steps; log, validate, update the target."""
        rl = self.config.rl
        self.timers.simulation += played.seconds
        self.timers.lookahead += played.lookahead
        if self.explorer_kind != "inline":  # in-process rounds are already in the learner's CPU time
            self.timers.explorer_cpu += played.cpu_seconds
        window, losses, done = self.progress.window, self.progress.losses, self.progress.rl_done
        for ep in played.episodes:
            self._store(ep, imitation=False)
            start = time.perf_counter()
            if len(self.memory) >= rl.batch_size:
                losses.extend(self._gradient_step(rl.batch_size) for _ in range(rl.train_batches))
            self.timers.gradient += time.perf_counter() - start
            done.append(ep.index)
            window[:] = (window + [ep.outcome])[-100:]
            count = len(done)
            if count % rl.target_update == 0:
                self.target.load_state_dict(self.model.state_dict())
            if count % 50 == 0:
                self._log({"phase": "rl", "episode": count, "epsilon": rl.epsilon_at(ep.index),
                           "success_rate": window.count("success") / len(window),
                           "collision_rate": window.count("collision") / len(window),
                           "loss": float(np.mean(losses)) if losses else float("nan")})
                losses.clear()
            if count % rl.val_interval == 0 and count < rl.episodes:
                self._validation_point(count)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(success=f"{window.count('success') / len(window):.2f}",
                                eps=f"{rl.epsilon_at(ep.index):.2f}")
        done.sort()

    def _validation_point(self, episode: int) -> None:
        metrics = self.validate()
        metrics["episode"] = episode
        metrics["gradient_steps"] = self.progress.gradient_steps
        self.progress.validations.append(metrics)
        self._log({"phase": "val", **metrics})
        save_json({"policy": self.config.policy, "seed": self.config.seed, "schedule": self.config.schedule,
                   "teacher": self.config.il.teacher,
                   "validation": self.config.rl.validation, "train_batches": self.config.rl.train_batches,
                   "episodes": self.config.rl.episodes, "val_cases": self.config.rl.val_cases,
                   "validations": self.progress.validations}, self.run.curve)
        save_weights(self.model, self.run.weights / f"episode_{episode:06d}.pt", self.manifest())
        score = (metrics["success_rate"], metrics["discounted_return"])
        if score > tuple(self.progress.best):
            self.progress.best, self.progress.best_episode = score, episode
            save_weights(self.model, self.run.best, self.manifest())

    # ---------------------------------------------------------------- output
    def manifest(self, test_metrics: dict | None = None) -> dict:
        """What a shipped checkpoint says about itself."""
        return {
            "policy": self.config.policy, "command": self.command, "commit": self.commit, "version": __version__,
            "train_seconds": self._elapsed(), "machine": machine(), "train": self.config.to_dict(),
            "sim": dataclasses.asdict(self.sim_cfg), "lookahead": self.spec.lookahead,
            "best_episode": self.progress.best_episode, "validations": self.progress.validations,
            "timers": self.timers.as_dict(), "cpu_utilisation": round(self.cpu_utilisation(), 3),
            "explorers": {"kind": self.explorer_kind, "workers": self.workers}, "compiled": self.compiled,
            "test_metrics": test_metrics or {},
        }

    def _bar(self, total: int, initial: int) -> tqdm | None:
        if not self.show_progress:
            return None
        return tqdm(total=total, initial=initial, desc=f"{self.config.policy} RL", unit="ep", file=sys.stderr,
                    mininterval=2.0)

    def _log(self, row: dict) -> None:
        row = {"time": round(self._elapsed(), 2), **row}
        new = not self.run.log.exists()
        with open(self.run.log, "a", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=LOG_FIELDS, extrasaction="ignore")
            if new:
                writer.writeheader()
            writer.writerow(row)
        if self._writer is not None:
            step = int(row.get("episode", row.get("epoch", 0)))
            for key, value in row.items():
                if isinstance(value, float) and key != "time":
                    self._writer.add_scalar(f"{row['phase']}/{key}", value, step)

    def fit(self) -> dict:
        """Run (or finish) the whole schedule; returns the progress summary."""
        self._base_seconds = self.progress.seconds
        self._started = time.perf_counter()
        self._cpu_mark = time.process_time()
        from torch.utils.tensorboard import SummaryWriter

        self._writer = SummaryWriter(str(self.run.path / "tb"))
        if self.progress.phase == "il":
            self.imitation()
        if self.progress.phase == "rl":
            self.reinforcement()
        self._save_checkpoint()
        if self.progress.best_episode >= 0:  # refresh the manifest's totals
            best = torch.load(self.run.best, map_location="cpu", weights_only=True)
            model = copy.deepcopy(self.model)
            model.load_state_dict(best["state_dict"])
            save_weights(model, self.run.best, self.manifest())
        if self._writer is not None:
            self._writer.close()
        return {"seconds": self.progress.seconds, "timers": self.timers.as_dict(),
                "cpu_utilisation": self.cpu_utilisation(),
                "best_episode": self.progress.best_episode, "validations": self.progress.validations}
