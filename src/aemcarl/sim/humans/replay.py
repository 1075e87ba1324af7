"""Replayed real pedestrians: positions read off a recording, deaf to the robot."""

from __future__ import annotations

import numpy as np

from aemcarl.errors import ConfigError
from aemcarl.sim.config import SimConfig
from aemcarl.sim.humans.base import HumanStep
from aemcarl.sim.recordings import load_recording
from aemcarl.sim.scenarios import Case
from aemcarl.sim.state import CrowdState


class ReplayHumans:
    """Pedestrians of `cfg.recording`, entering and leaving the scene as recorded."""

    def __init__(self, cfg: SimConfig) -> None:
        if cfg.recording is None:
            raise ConfigError("the replay human model needs cfg.recording")
        self.cfg = cfg
        self.recording = load_recording(cfg.recording)
        self._episodes: dict[int, tuple[float, np.ndarray]] = {}

    def reset(self, index: int, case: Case) -> None:
        """Remember which recorded pedestrians and start time env `index` replays."""
        ids = case.human_ids if case.human_ids is not None else np.zeros(0, dtype=int)
        self._episodes[index] = (case.start_time, ids)

    def state_at(self, index: int, t: float, slots: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities and padding mask of env `index`'s humans at episode time t."""
        start, ids = self._episodes[index]
        pos, vel, absent = np.zeros((slots, 2)), np.zeros((slots, 2)), np.ones(slots, dtype=bool)
        n = len(ids)
        pos[:n], vel[:n], absent[:n] = self.recording.positions_at(ids, start + t)
        return pos, vel, absent

    def step(self, state: CrowdState) -> HumanStep:
        """The recording one time step later."""
        pos, vel, mask = np.zeros_like(state.human_pos), np.zeros_like(state.human_vel), state.human_mask.copy()
        for b in range(state.batch_size):
            if b not in self._episodes:  # an env never started (fewer episodes than envs): it idles unchanged
                pos[b], vel[b] = state.human_pos[b], state.human_vel[b]
                continue
            t = float(state.time[b]) + self.cfg.time_step
            pos[b], vel[b], mask[b] = self.state_at(b, t, state.human_num)
        return HumanStep(pos, vel, mask)
