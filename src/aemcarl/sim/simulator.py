"""`CrowdSim`: B crowd-navigation episodes stepped together (B = 1 for a single env).

It owns the state, the human model and the reward; it knows nothing of Gymnasium, torch or
drawing. The env, the batched env, the episode driver and the lookahead planner all use it.
"""

from __future__ import annotations

import dataclasses
import warnings
from typing import NamedTuple

import numpy as np

from aemcarl.errors import ConfigError, ScenarioError, unknown_name
from aemcarl.sim.actions import action_table
from aemcarl.sim.config import RewardConfig, SimConfig
from aemcarl.sim.dynamics import Event, RobotMotion, StepOutcome, evaluate_step, human_overlaps
from aemcarl.sim.humans import HumanStep, TrackedHumanModel, make_human_model
from aemcarl.sim.obstacles import vertex_count
from aemcarl.sim.recordings import sample_replay_case
from aemcarl.sim.rewards import Reward, make_reward
from aemcarl.sim.scenarios import Case, case_seed, sample_case
from aemcarl.sim.state import CrowdState, stack_robot_rows

LOOKAHEAD_MODELS = ("ground_truth", "constant_velocity")


class StepResult(NamedTuple):
    """What one step of all B envs produced."""

    reward: np.ndarray  # (B,)
    event: np.ndarray  # (B,) `Event` values
    d_min: np.ndarray  # (B,) smallest robot-human clearance during the step (m)
    human_overlaps: np.ndarray  # (B,) overlapping human pairs before the step
    wall_clearance: np.ndarray | None = None  # (B,) smallest robot-obstacle gap during the step (inf: none)


class Lookahead(NamedTuple):
    """Everything a planner needs about K candidate actions in each of B envs, computed once.

    `reward` is the reward the planner asked for (its own, e.g. AEMCARL's adaptive one), `robot`
    the robot's full state after each candidate, `human_rows` the humans' next observable states
    (shared by all K candidates).
    """

    outcome: StepOutcome  # fields (B, K)
    reward: np.ndarray  # (B, K)
    humans: HumanStep  # humans' next states (B, N, ...), shared by all K candidates
    robot: np.ndarray  # (B, K, 9) robot full states after each candidate, `ROBOT_FIELDS` order
    human_rows: np.ndarray  # (B, N, 5) humans' next observable states, `HUMAN_FIELDS` order
    obstacle_vertices: np.ndarray | None = None  # (B, V, 2) the static obstacles (`CrowdState`'s), unchanged
    obstacle_next: np.ndarray | None = None  # (B, V)

    @property
    def wall_hit(self) -> np.ndarray:
        """(B, K) whether each candidate runs into a static obstacle (its episode ends: `planned_values`)."""
        return self.outcome.event == Event.COLLISION_OBSTACLE

    def next_state(self, state: CrowdState, env: np.ndarray, candidate: np.ndarray, time_step: float) -> CrowdState:
        """(M,) states after candidate `candidate[m]` in env `env[m]` of `state`, the humans as looked ahead."""
        motion = self.outcome.motion
        child = state.select(env)
        child.robot_pos, child.robot_vel = motion.pos[env, candidate].copy(), motion.vel[env, candidate].copy()
        child.robot_theta = np.array(motion.theta[env, candidate])
        child.human_pos, child.human_vel = self.humans.pos[env].copy(), self.humans.vel[env].copy()
        child.human_mask = self.humans.mask[env].copy()
        child.time = state.time[env] + time_step
        return child


def sample_episode(cfg: SimConfig, phase: str, case: int, human_num: int | None = None) -> tuple[int, Case]:
    """Seed and initial state of case `case` of `phase` (test uses `cfg.scenario`, train/val `train_scenario`)."""
    seed = case_seed(phase, case)
    return seed, sample_seeded(cfg, seed, phase, human_num)


def sample_seeded(cfg: SimConfig, seed: int, phase: str = "test", human_num: int | None = None,
                  redraw: bool = False) -> Case:
    """Initial state drawn from `seed` with the scenario of `phase`.

    `redraw` (Gymnasium seeds): a seed whose crowd takes more than `REDRAW_AFTER_DRAWS` draws to place
    is replaced by its derived seeds in turn (`redrawn_seed`), with a warning; the case is then a
    pure function of the seed still. Case seeds of the protocol (evaluation, training) never redraw.
    """
    if redraw:
        return redrawable_case(cfg, seed, phase, human_num)[0]
    scenario = cfg.scenario if phase == "test" else cfg.train_scenario
    if scenario == "replay":
        return sample_replay_case(seed, cfg)
    return sample_case(seed, cfg, scenario=scenario, human_num=human_num)


REDRAW_AFTER_DRAWS = 10_000_000
"""Placement draws (~0.3 s here) after which a Gymnasium seed moves to its derived seed."""
REDRAW_STREAM = 0x72647277  # "rdrw"
REDRAWS = 8


class RedrawWarning(UserWarning):
    """A Gymnasium seed's crowd did not place quickly; the episode comes from a derived seed."""


def redrawn_seed(seed: int, attempt: int) -> int:
    """The `attempt`-th seed derived from `seed` (attempt 0 is `seed` itself)."""
    if attempt == 0:
        return seed
    return int(np.random.SeedSequence([seed, REDRAW_STREAM, attempt]).generate_state(1, np.uint32)[0])


def redrawable_case(cfg: SimConfig, seed: int, phase: str = "train", human_num: int | None = None) -> tuple[Case, int]:
    """The case of `seed`, or of its first derived seed that places within `REDRAW_AFTER_DRAWS`; and that seed.

    A config whose crowd does not fit at all still fails, after `REDRAWS` tries, with the one-line error.
    """
    quick = dataclasses.replace(cfg, placement_draws=min(cfg.placement_draws, REDRAW_AFTER_DRAWS))
    for attempt in range(REDRAWS):
        used = redrawn_seed(seed, attempt)
        try:
            case = sample_seeded(quick, used, phase, human_num)
        except ScenarioError as exc:
            if attempt == REDRAWS - 1:
                raise ScenarioError(f"{exc} (seed {seed} and {REDRAWS - 1} derived seeds tried)") from None
            continue
        if attempt:
            warnings.warn(f"seed {seed}: its crowd did not place within {REDRAW_AFTER_DRAWS:,} draws; the episode "
                          f"is drawn from derived seed {used} (aemcarl.sim.simulator.redrawn_seed({seed}, {attempt}))",
                          RedrawWarning, stacklevel=3)
        return case, used
    raise AssertionError("unreachable")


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
    humans = humans if humans is not None else constant_velocity(state, cfg.time_step)
    motion = outcome.motion
    robot = stack_robot_rows(motion.pos, motion.vel, state.robot_radius[:, None], state.robot_goal[:, None, :],
                             state.robot_v_pref[:, None], motion.theta)
    human_rows = np.concatenate([humans.pos, humans.vel, state.human_radius[..., None]], axis=-1)
    return Lookahead(outcome, reward_fn(state, outcome), humans, robot, human_rows, state.obstacle_vertices,
                     state.obstacle_next)


def _select(outcome: StepOutcome, chosen: np.ndarray) -> StepOutcome:
    """The (B, 1) outcome of candidate `chosen[b]` in each env b."""
    rows = np.arange(len(chosen))[:, None]
    k = chosen[:, None]
    motion = outcome.motion
    wall = outcome.wall_clearance[rows, k] if outcome.wall_clearance is not None else None
    return StepOutcome(outcome.event[rows, k], outcome.d_min[rows, k], outcome.collision[rows, k],
                       outcome.reached_goal[rows, k],
                       RobotMotion(motion.pos[rows, k], motion.vel[rows, k], motion.theta[rows, k]), wall)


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
        self._rewards: dict[RewardConfig, Reward] = {cfg.reward: self.reward_fn}
        self.actions = action_table(cfg.kinematics, cfg.robot_v_pref, cfg.speed_samples, cfg.rotation_samples)
        self._state: CrowdState | None = None
        self.cases: list[Case | None] = [None] * batch_size
        self._human_step: HumanStep | None = None
        self._looked: tuple[np.ndarray, Lookahead, bool] | None = None

    @property
    def state(self) -> CrowdState | None:
        """The current state of all B envs (None before the first reset)."""
        return self._state

    @state.setter
    def state(self, state: CrowdState) -> None:
        """Replace the state; what was computed from the old one (human step, lookahead) is dropped."""
        self._state = state
        self._human_step = None
        self._looked = None

    @property
    def tracks_envs(self) -> bool:
        """Whether the human model keeps per-env state (replay): envs cannot then be dropped mid-run."""
        return isinstance(self.human_model, TrackedHumanModel)

    # ----------------------------------------------------------------- resets
    def reset(self, cases: list[Case], indices: list[int] | np.ndarray | None = None) -> None:
        """Start the episodes `cases` in envs `indices` (default: all envs, in order)."""
        indices = list(range(self.batch_size)) if indices is None else [int(i) for i in indices]
        if len(indices) != len(cases):
            raise ConfigError(f"{len(cases)} cases for {len(indices)} envs")
        needed = max(len(c.humans) for c in cases)
        vertices = max(vertex_count(c.obstacles) for c in cases)
        if self.state is None:
            self.state = CrowdState.from_cases([cases[0]] * self.batch_size, human_slots=needed,
                                               obstacle_slots=vertices)
        if needed > self.state.human_num:
            self.state = self.state.with_slots(needed)
        if vertices > self.state.obstacle_slots:
            self.state = self.state.with_obstacle_slots(vertices)
        new = CrowdState.from_cases(cases, human_slots=self.state.human_num, obstacle_slots=self.state.obstacle_slots)
        self.state.assign(np.asarray(indices), new)
        tracked = self.tracks_envs
        for index, case in zip(indices, cases, strict=True):
            self.cases[index] = case
            if tracked:
                self.human_model.reset(index, case)
                pos, vel, mask = self.human_model.state_at(index, 0.0, self.state.human_num)
                self.state.human_pos[index], self.state.human_vel[index] = pos, vel
                self.state.human_mask[index] = mask
        self._human_step = None
        self._looked = None

    def subset(self, keep: np.ndarray) -> CrowdSim:
        """A simulator of the envs `keep` only (same states and cases); not for `tracks_envs` models."""
        if self.tracks_envs:
            raise ConfigError("envs of a replay simulator cannot be dropped mid-run")
        smaller = CrowdSim(self.cfg, batch_size=len(keep))
        smaller.state = self.state.select(keep)
        smaller.cases = [self.cases[b] for b in keep]
        return smaller

    # -------------------------------------------------------------- stepping
    def human_step(self) -> HumanStep:
        """Humans' next states from the current state (computed once, shared by lookahead and step)."""
        if self._human_step is None:
            self._human_step = self.human_model.step(self.state)
        return self._human_step

    def reward_for(self, reward: RewardConfig | None = None) -> Reward:
        """The reward function of `reward` under this simulator's dynamics (default: its own reward)."""
        if reward is None:
            return self.reward_fn
        if reward not in self._rewards:
            self._rewards[reward] = make_reward(dataclasses.replace(self.cfg, reward=reward))
        return self._rewards[reward]

    def lookahead(self, actions: np.ndarray, human_model: str = "ground_truth", reward: RewardConfig | None = None,
                  humans: HumanStep | None = None) -> Lookahead:
        """Outcome and reward of candidate actions (K, 2) or (B, K, 2) in every env, without stepping.

        `ground_truth` propagates the humans with the simulator's own model (CrowdNav's query_env);
        `constant_velocity` assumes they keep their current velocity; `humans` overrides both
        (a planner's own prediction). `reward` is the planner's reward (default: the simulator's).
        The next `step` reuses the outcome of the candidate each env then takes.
        """
        if human_model not in LOOKAHEAD_MODELS:
            raise unknown_name("lookahead human model", human_model, LOOKAHEAD_MODELS)
        if humans is None and human_model == "ground_truth":
            humans = self.human_step()
        reward_fn = self.reward_for(reward)
        look = lookahead(self.state, actions, self.cfg, reward_fn, humans)
        candidates = np.broadcast_to(actions, (self.batch_size, *actions.shape[-2:]))
        self._looked = (candidates, look, reward_fn is self.reward_fn)
        return look

    def _looked_outcome(self, actions: np.ndarray) -> tuple[StepOutcome, np.ndarray | None] | None:
        """The (B, 1) outcome of `actions` in the last lookahead (and its reward if the simulator's), if all match."""
        if self._looked is None:
            return None
        candidates, look, own_reward = self._looked
        same = (candidates == actions[:, None, :]).all(-1)  # (B, K)
        if not same.any(1).all():
            return None
        chosen = same.argmax(1)
        reward = look.reward[np.arange(len(chosen)), chosen] if own_reward else None
        return _select(look.outcome, chosen), reward

    def step(self, actions: np.ndarray) -> StepResult:
        """Execute one action (B, 2) per env: velocities (holonomic) or (speed, turn) (unicycle)."""
        s = self.state
        actions = np.asarray(actions, dtype=np.float64)
        looked = self._looked_outcome(actions)
        if looked is None:
            outcome, reward = evaluate_step(s, actions[:, None, :], self.cfg), None
        else:
            outcome, reward = looked
        if reward is None:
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
        self._looked = None
        wall = outcome.wall_clearance[:, 0] if outcome.wall_clearance is not None else np.full(len(reward), np.inf)
        return StepResult(reward, outcome.event[:, 0], outcome.d_min[:, 0], overlaps, wall)

    def discrete_actions(self, indices: np.ndarray) -> np.ndarray:
        """(B, 2) actions of discrete action indices (B,)."""
        return self.actions[np.asarray(indices)]
