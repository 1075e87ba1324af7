"""`CrowdSim`: B crowd-navigation episodes stepped together (B = 1 for a single env).

It owns the state, the human model and the reward; it knows nothing of Gymnasium, torch or
drawing. The env, the batched env, the evaluation loop and the lookahead planner all use it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from aemcarl.errors import ConfigError, unknown_name
from aemcarl.sim.actions import action_table
from aemcarl.sim.config import SimConfig
from aemcarl.sim.dynamics import Event, StepOutcome, evaluate_step, human_overlaps
from aemcarl.sim.humans import HumanStep, make_human_model
from aemcarl.sim.recordings import sample_replay_case
from aemcarl.sim.rewards import Reward, make_reward
from aemcarl.sim.scenarios import Case, case_seed, sample_case
from aemcarl.sim.state import CrowdState

LOOKAHEAD_MODELS = ("ground_truth", "constant_velocity")


class StepResult(NamedTuple):
    """What one step of all B envs produced."""

    reward: np.ndarray  # (B,)
    event: np.ndarray  # (B,) `Event` values
    d_min: np.ndarray  # (B,) smallest robot-human clearance during the step (m)
    human_overlaps: np.ndarray  # (B,) overlapping human pairs before the step


class Lookahead(NamedTuple):
    """One-step lookahead of K candidate actions in each of B envs."""

    outcome: StepOutcome  # fields (B, K)
    reward: np.ndarray  # (B, K)
    humans: HumanStep  # humans' next states (B, N, ...), shared by all K candidates


def sample_episode(cfg: SimConfig, phase: str, case: int, human_num: int | None = None) -> tuple[int, Case]:
    """Seed and initial state of case `case` of `phase` (test uses `cfg.scenario`, train/val `train_scenario`)."""
    seed = case_seed(phase, case)
    return seed, sample_seeded(cfg, seed, phase, human_num)


def sample_seeded(cfg: SimConfig, seed: int, phase: str = "test", human_num: int | None = None) -> Case:
    """Initial state drawn from `seed` with the scenario of `phase`."""
    scenario = cfg.scenario if phase == "test" else cfg.train_scenario
    if scenario == "replay":
        return sample_replay_case(seed, cfg)
    return sample_case(seed, cfg, scenario=scenario, human_num=human_num)


def constant_velocity(state: CrowdState, dt: float) -> HumanStep:
    """Humans' next states if they keep their current velocity for dt."""
    return HumanStep(state.human_pos + state.human_vel * dt, state.human_vel, state.human_mask)


def lookahead(
    state: CrowdState, actions: np.ndarray, cfg: SimConfig, reward_fn: Reward, humans: HumanStep | None = None
) -> Lookahead:
    """One-step lookahead of candidate actions (K, 2) or (B, K, 2) from `state`.

    The collision sweep and the reward use the humans' current velocities, as in CrowdNav's
    `onestep_lookahead`; `humans` are their next states (default: constant velocity).
    """
    if actions.ndim == 2:
        actions = np.broadcast_to(actions, (state.batch_size, *actions.shape))
    outcome = evaluate_step(state, actions, cfg)
    reward = reward_fn(state, outcome)
    return Lookahead(outcome, reward, humans if humans is not None else constant_velocity(state, cfg.time_step))


class CrowdSim:
    """B episodes of one configuration, reset individually and stepped together."""

    def __init__(self, cfg: SimConfig, batch_size: int = 1) -> None:
        if batch_size < 1:
            raise ConfigError(f"batch_size must be >= 1, got {batch_size!r}")
        self.cfg = cfg
        self.batch_size = batch_size
        uses_replay = "replay" in (cfg.scenario, cfg.train_scenario)
        self.human_model = make_human_model("replay" if uses_replay else cfg.human_policy, cfg)
        self.reward_fn = make_reward(cfg)
        self.actions = action_table(cfg.kinematics, cfg.robot_v_pref, cfg.speed_samples, cfg.rotation_samples)
        self.state: CrowdState | None = None
        self.cases: list[Case | None] = [None] * batch_size
        self._human_step: HumanStep | None = None

    # ----------------------------------------------------------------- resets
    def reset(self, cases: list[Case], indices: list[int] | np.ndarray | None = None) -> None:
        """Start the episodes `cases` in envs `indices` (default: all envs, in order)."""
        indices = list(range(self.batch_size)) if indices is None else [int(i) for i in indices]
        if len(indices) != len(cases):
            raise ConfigError(f"{len(cases)} cases for {len(indices)} envs")
        needed = max(len(c.humans) for c in cases)
        if self.state is None:
            fresh = CrowdState.from_cases([cases[0]] * self.batch_size, human_slots=needed)
            self.state = fresh
        elif needed > self.state.human_num:
            self._grow_slots(needed)
        new = CrowdState.from_cases(cases, human_slots=self.state.human_num)
        self.state.assign(np.asarray(indices), new)
        for index, case in zip(indices, cases, strict=True):
            self.cases[index] = case
            if hasattr(self.human_model, "reset"):
                self.human_model.reset(index, case)
                pos, vel, mask = self.human_model.state_at(index, 0.0, self.state.human_num)
                self.state.human_pos[index], self.state.human_vel[index] = pos, vel
                self.state.human_mask[index] = mask
        self._human_step = None

    def _grow_slots(self, slots: int) -> None:
        s = self.state
        extra = slots - s.human_num
        pad = {"human_pos": 0.0, "human_vel": 0.0, "human_goal": 0.0, "human_radius": 0.3,
               "human_v_pref": 1.0, "human_mask": True}
        for name, value in pad.items():
            array = getattr(s, name)
            shape = (array.shape[0], extra, *array.shape[2:])
            setattr(s, name, np.concatenate([array, np.full(shape, value, dtype=array.dtype)], axis=1))

    # -------------------------------------------------------------- stepping
    def human_step(self) -> HumanStep:
        """Humans' next states from the current state (computed once, shared by lookahead and step)."""
        if self._human_step is None:
            self._human_step = self.human_model.step(self.state)
        return self._human_step

    def lookahead(self, actions: np.ndarray, human_model: str = "ground_truth") -> Lookahead:
        """Outcome and reward of candidate actions (K, 2) or (B, K, 2) in every env, without stepping.

        `ground_truth` propagates the humans with the simulator's own model (CrowdNav's query_env);
        `constant_velocity` assumes they keep their current velocity.
        """
        if human_model not in LOOKAHEAD_MODELS:
            raise unknown_name("lookahead human model", human_model, LOOKAHEAD_MODELS)
        humans = self.human_step() if human_model == "ground_truth" else None
        return lookahead(self.state, actions, self.cfg, self.reward_fn, humans)

    def step(self, actions: np.ndarray) -> StepResult:
        """Execute one action (B, 2) per env: velocities (holonomic) or (speed, turn) (unicycle)."""
        s = self.state
        outcome = evaluate_step(s, actions[:, None, :], self.cfg)
        reward = self.reward_fn(s, outcome)[:, 0]
        overlaps = human_overlaps(s)
        humans = self.human_step()
        motion = outcome.motion
        # Copies: the motion may alias the caller's action array, and resets write into the state in place.
        s.robot_pos, s.robot_vel = motion.pos[:, 0].copy(), np.array(motion.vel[:, 0])
        s.robot_theta = np.array(motion.theta[:, 0])
        s.human_pos, s.human_vel, s.human_mask = humans.pos.copy(), humans.vel.copy(), humans.mask.copy()
        s.time = s.time + self.cfg.time_step
        self._human_step = None
        return StepResult(reward, outcome.event[:, 0], outcome.d_min[:, 0], overlaps)

    def discrete_actions(self, indices: np.ndarray) -> np.ndarray:
        """(B, 2) actions of discrete action indices (B,)."""
        return self.actions[np.asarray(indices)]


def is_terminal(event: np.ndarray) -> np.ndarray:
    """Whether events end the episode (success, collision, timeout)."""
    return np.asarray(event) >= Event.SUCCESS
