"""Run a policy on seeded cases with the batched simulator and record every episode."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from aemcarl.evaluate.metrics import PERSONAL_SPACE, EpisodeRecord
from aemcarl.policies.base import Policy
from aemcarl.sim.config import SimConfig
from aemcarl.sim.dynamics import OUTCOME_NAMES, Event
from aemcarl.sim.scenarios import case_seed
from aemcarl.sim.simulator import CrowdSim, sample_seeded

GAMMA = 0.9
EVAL_BATCH = 4
"""Episodes played together by default. One decision already scores 81 candidates in one forward;
more envs per batch only spill the activations out of the CPU caches (measured here: batch 4 is
~35% faster than 32 for SARL and AEMCARL at 20 humans)."""


class _Episode:
    """Per-env accumulator of the running episode."""

    def __init__(self, case: int, seed: int, robot_pos: np.ndarray) -> None:
        self.case, self.seed = case, seed
        self.rewards: list[float] = []
        self.d_min: list[float] = []
        self.positions = [robot_pos.copy()]
        self.velocities: list[np.ndarray] = []
        self.trajectory: list[dict] = []
        self.gru_steps = np.zeros(4, dtype=int)  # tokens per GRU step count, AEMCARL only
        self.saw_gru = False


def _record(ep: _Episode, event: int, time: float, dt: float, v_pref: float, gamma: float) -> EpisodeRecord:
    rewards = np.array(ep.rewards)
    d_min = np.array(ep.d_min)
    discount = gamma ** (np.arange(len(rewards)) * dt * v_pref)
    path = np.diff(np.array(ep.positions), axis=0)
    vel = np.array(ep.velocities)
    jerk = np.diff(vel, n=2, axis=0) / dt**2 if len(vel) > 2 else np.zeros((0, 2))
    return EpisodeRecord(
        gru_steps=ep.gru_steps.tolist() if ep.saw_gru else None,
        case=ep.case, seed=ep.seed, outcome=OUTCOME_NAMES[Event(event)], time=round(float(time), 10),
        steps=len(rewards), discounted_return=float((discount * rewards).sum()),
        min_separation=float(d_min.min()) if len(d_min) else float("inf"),
        path_length=float(np.sqrt((path * path).sum(-1)).sum()),
        danger_steps=int((d_min < 0.2).sum()), intrusion_steps=int((d_min < PERSONAL_SPACE).sum()),
        jerk=float(np.sqrt((jerk * jerk).sum(-1)).mean()) if len(jerk) else 0.0,
    )


def run_episodes(
    policy: Policy, cfg: SimConfig, phase: str, cases: Sequence[int], batch_size: int = EVAL_BATCH,
    gamma: float = GAMMA, keep_trajectories: bool = False, progress: Callable[[EpisodeRecord], None] | None = None,
) -> tuple[list[EpisodeRecord], dict[int, list[dict]]]:
    """Play `cases` of `phase` with `policy`, `batch_size` at a time; records in case order.

    The result does not depend on `batch_size`: each env runs the same functions as a single env.
    Once no case is left to start, the batch shrinks to the episodes still running (when the human
    model keeps no per-env state), so the last long episodes do not drag finished envs along.
    """
    cases = list(cases)
    if keep_trajectories and hasattr(policy, "record_attention"):
        policy.record_attention = True
    batch = max(1, min(batch_size, len(cases)))
    sim = CrowdSim(cfg, batch_size=batch)
    queue = iter(cases)
    running: list[_Episode | None] = [None] * batch
    records: dict[int, EpisodeRecord] = {}
    trajectories: dict[int, list[dict]] = {}

    def start(indices: list[int]) -> None:
        starts, targets = [], []
        for b in indices:
            case = next(queue, None)
            if case is None:
                running[b] = None
                continue
            seed = case_seed(phase, case)
            starts.append(sample_seeded(cfg, seed, phase))
            targets.append((b, case, seed))
        if starts:
            sim.reset(starts, [t[0] for t in targets])
            for b, case, seed in targets:
                running[b] = _Episode(case, seed, sim.state.robot_pos[b])
                if keep_trajectories:
                    running[b].trajectory.append(sim.state.snapshot(b))

    start(list(range(batch)))
    while any(ep is not None for ep in running):
        actions = policy.act_batch(sim)
        insight = getattr(policy, "last_insight", {})
        for b, ep in enumerate(running):
            if ep is None:
                continue
            if "token_steps" in insight:
                present = np.concatenate([[True], ~sim.state.human_mask[b]])
                ep.gru_steps += np.bincount(insight["token_steps"][b][present], minlength=4)[:4]
                ep.saw_gru = True
            if keep_trajectories and insight:  # what the network saw when it chose this step's action
                ep.trajectory[-1].update({k: np.asarray(v[b]) for k, v in insight.items()})
        result = sim.step(actions)
        finished = []
        for b, ep in enumerate(running):
            if ep is None:
                continue
            ep.rewards.append(float(result.reward[b]))
            ep.d_min.append(float(result.d_min[b]))
            ep.positions.append(sim.state.robot_pos[b].copy())
            ep.velocities.append(sim.state.robot_vel[b].copy())
            if keep_trajectories:
                ep.trajectory.append(sim.state.snapshot(b))
            if result.event[b] >= Event.SUCCESS:
                rec = _record(ep, int(result.event[b]), sim.state.time[b], cfg.time_step,
                              float(sim.state.robot_v_pref[b]), gamma)
                records[ep.case] = rec
                if keep_trajectories:
                    trajectories[ep.case] = ep.trajectory
                if progress is not None:
                    progress(rec)
                finished.append(b)
        if finished:
            start(finished)
        idle = sum(ep is None for ep in running)
        stateless = not hasattr(sim.human_model, "reset")  # replayed humans keep per-env tracks
        if stateless and 0 < idle < len(running) and 2 * idle >= len(running):
            sim, running = _shrink(sim, running)
    return [records[c] for c in cases], trajectories


def _shrink(sim: CrowdSim, running: list[_Episode | None]) -> tuple[CrowdSim, list[_Episode | None]]:
    """A smaller simulator holding only the envs whose episodes still run (same states, same cases)."""
    keep = np.array([b for b, ep in enumerate(running) if ep is not None])
    smaller = CrowdSim(sim.cfg, batch_size=len(keep))
    smaller.state = sim.state.select(keep)
    smaller.cases = [sim.cases[b] for b in keep]
    return smaller, [running[b] for b in keep]
