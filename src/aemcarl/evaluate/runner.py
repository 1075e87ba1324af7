"""Run a policy on seeded cases with the episode driver and record every episode."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from aemcarl.evaluate.metrics import (
    NEAR,
    PERSONAL_SPACE,
    EpisodeRecord,
    discounted_return,
    longest_stall,
    robot_at_fault,
)
from aemcarl.policies.base import ExplainedPolicy, Policy
from aemcarl.sim.config import SimConfig
from aemcarl.sim.driver import DEFAULT_BATCH, EpisodeDriver
from aemcarl.sim.dynamics import OUTCOME_NAMES, Event
from aemcarl.sim.scenarios import case_seed
from aemcarl.sim.state import CrowdState

GAMMA = 0.9


class _Episode:
    """Per-env accumulator of the running episode."""

    def __init__(self, case: int, seed: int, robot_pos: np.ndarray, goal: np.ndarray) -> None:
        self.case, self.seed, self.goal = case, seed, goal.copy()
        self.rewards: list[float] = []
        self.d_min: list[float] = []
        self.positions = [robot_pos.copy()]
        self.velocities: list[np.ndarray] = []
        self.trajectory: list[dict] = []
        self.gru_steps = np.zeros(4, dtype=int)  # tokens per GRU step count, AEMCARL only
        self.saw_gru = False
        self.wall_clearance = np.inf


def _contact_state(state: CrowdState, actions: np.ndarray, cfg: SimConfig) -> tuple[np.ndarray, ...]:
    """Copies of what `robot_at_fault` needs from the state before a step, and the robot's velocity in it."""
    actions = np.asarray(actions, dtype=np.float64)
    if cfg.kinematics == "unicycle":
        heading = state.robot_theta + actions[:, 1]
        velocity = actions[:, :1] * np.stack([np.cos(heading), np.sin(heading)], axis=1)
    else:
        velocity = actions.copy()
    return (state.robot_pos.copy(), velocity, state.robot_radius.copy(), state.human_pos.copy(),
            state.human_vel.copy(), state.human_radius.copy(), state.human_mask.copy())


def _fault(before: tuple[np.ndarray, ...], b: int, dt: float, event: int) -> bool:
    """Whether env `b`'s step ended in a collision the robot caused (a static obstacle's always is)."""
    if event == Event.COLLISION_OBSTACLE:
        return True
    if event != Event.COLLISION:
        return False
    pos, vel, radius, h_pos, h_vel, h_radius, mask = before
    keep = ~mask[b]
    return robot_at_fault(pos[b], vel[b], float(radius[b]), h_pos[b][keep], h_vel[b][keep], h_radius[b][keep], dt)


def _record(ep: _Episode, event: int, time: float, dt: float, v_pref: float, gamma: float,
            at_fault: bool = False, walls: bool = False) -> EpisodeRecord:
    d_min = np.array(ep.d_min)
    positions = np.array(ep.positions)
    path = np.diff(positions, axis=0)
    to_goal = np.sqrt(((positions - ep.goal) ** 2).sum(-1))
    vel = np.array(ep.velocities)
    jerk = np.diff(vel, n=2, axis=0) / dt**2 if len(vel) > 2 else np.zeros((0, 2))
    return EpisodeRecord(
        gru_steps=ep.gru_steps.tolist() if ep.saw_gru else None,
        case=ep.case, seed=ep.seed, outcome=OUTCOME_NAMES[Event(event)], time=round(float(time), 10),
        steps=len(ep.rewards), discounted_return=discounted_return(ep.rewards, dt, v_pref, gamma),
        min_separation=float(d_min.min()) if len(d_min) else float("inf"),
        path_length=float(np.sqrt((path * path).sum(-1)).sum()),
        danger_steps=int((d_min < 0.2).sum()), intrusion_steps=int((d_min < PERSONAL_SPACE).sum()),
        jerk=float(np.sqrt((jerk * jerk).sum(-1)).mean()) if len(jerk) else 0.0,
        stall_time=round(longest_stall(to_goal, dt), 10), near_time=round(float((d_min < NEAR).sum()) * dt, 10),
        at_fault=at_fault,
        obstacle_collision=event == Event.COLLISION_OBSTACLE if walls else None,
        wall_clearance=round(float(ep.wall_clearance), 10) if walls else None,
    )


def run_episodes(
    policy: Policy, cfg: SimConfig, phase: str, cases: Sequence[int], batch_size: int = DEFAULT_BATCH,
    gamma: float = GAMMA, keep_trajectories: bool = False, progress: Callable[[EpisodeRecord], None] | None = None,
    human_num: int | None = None,
) -> tuple[list[EpisodeRecord], dict[int, list[dict]]]:
    """Play `cases` of `phase` with `policy`, `batch_size` at a time; records in case order.

    The result does not depend on `batch_size`: each env runs the same functions as a single env.
    Once no case is left to start, the batch shrinks to the episodes still running (when the human
    model keeps no per-env state), so the last long episodes do not drag finished envs along.
    """
    cases = list(cases)
    explained = isinstance(policy, ExplainedPolicy)
    if keep_trajectories and explained:
        policy.record_attention = True
    driver = EpisodeDriver(cfg, ((c, case_seed(phase, c)) for c in cases), max(1, min(batch_size, len(cases))),
                           phase, human_num)
    running: list[_Episode | None] = [None] * driver.sim.batch_size
    records: dict[int, EpisodeRecord] = {}
    trajectories: dict[int, list[dict]] = {}

    def begin(envs: list[int]) -> None:
        for b in envs:
            case, seed = driver.playing[b]
            running[b] = _Episode(case, seed, driver.sim.state.robot_pos[b], driver.sim.state.robot_goal[b])
            if keep_trajectories:
                running[b].trajectory.append(driver.sim.state.snapshot(b))

    begin(driver.start())
    while driver.running:
        sim = driver.sim
        actions = policy.act_batch(sim)
        insight = policy.last_insight if explained else {}
        for b, item in enumerate(driver.playing):
            if item is None:
                continue
            ep = running[b]
            if "token_steps" in insight:
                present = np.concatenate([[True], ~sim.state.human_mask[b]])
                ep.gru_steps += np.bincount(insight["token_steps"][b][present], minlength=4)[:4]
                ep.saw_gru = True
            if keep_trajectories and insight:  # what the network saw when it chose this step's action
                ep.trajectory[-1].update({k: np.asarray(v[b]) for k, v in insight.items()})
        before = _contact_state(sim.state, actions, cfg)  # what a collision of this step is judged on
        result, ended = driver.step(actions)
        for b, item in enumerate(driver.playing):
            if item is None:
                continue
            ep = running[b]
            ep.rewards.append(float(result.reward[b]))
            ep.d_min.append(float(result.d_min[b]))
            ep.wall_clearance = min(ep.wall_clearance, float(result.wall_clearance[b]))
            ep.positions.append(sim.state.robot_pos[b].copy())
            ep.velocities.append(sim.state.robot_vel[b].copy())
            if keep_trajectories:
                ep.trajectory.append(sim.state.snapshot(b))
        for b in ended:
            ep = running[b]
            rec = _record(ep, int(result.event[b]), sim.state.time[b], cfg.time_step,
                          float(sim.state.robot_v_pref[b]), gamma, _fault(before, b, cfg.time_step, result.event[b]),
                          walls=bool((sim.state.obstacle_next[b] >= 0).any()))
            records[ep.case] = rec
            if keep_trajectories:
                trajectories[ep.case] = ep.trajectory
            if progress is not None:
                progress(rec)
            running[b] = None
        if ended:
            begin(driver.restart(ended))
        kept = driver.drop_idle()
        if kept is not None:
            running = [running[b] for b in kept]
    return [records[c] for c in cases], trajectories
