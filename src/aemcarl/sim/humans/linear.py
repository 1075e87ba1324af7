"""Linear humans: straight to the goal at v_pref, stopping on it (CrowdNav's `linear` overshoots)."""

from __future__ import annotations

import numpy as np

from aemcarl.sim.config import SimConfig
from aemcarl.sim.humans.base import HumanStep, human_targets, integrate
from aemcarl.sim.humans.walls import slide_along_walls
from aemcarl.sim.state import CrowdState


class LinearHumans:
    """Non-reactive humans walking a straight line; they ignore the robot and each other."""

    def __init__(self, cfg: SimConfig) -> None:
        self.cfg = cfg

    def step(self, state: CrowdState) -> HumanStep:
        """Speed min(v_pref, remaining distance / dt) toward the goal (along its route among obstacles).

        Along a wall still in the way (`walls`).
        """
        dt = self.cfg.time_step
        offset = human_targets(state) - state.human_pos
        dist = np.sqrt((offset * offset).sum(-1))
        speed = np.minimum(state.human_v_pref, dist / dt)
        direction = offset / np.maximum(dist, 1e-12)[..., None]
        return integrate(state, slide_along_walls(state, direction * speed[..., None], dt), dt)
