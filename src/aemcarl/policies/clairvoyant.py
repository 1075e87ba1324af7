"""`ceiling`: the clairvoyant planner as a policy, for drawing its plans and for demonstrations.

In a non-reactive setting (invisible robot, replay) the people's future is fixed by the case, so the
earliest collision-free arrival (`aemcarl.plan`) can be played step by step like any policy: the
plan is computed when an env starts a new case and replayed from then on. A case without a plan
(none exists, or the search gave up) is played standing still. It needs the simulator's cases, so
it acts only through `act_batch`; an observation alone holds no future.
"""

from __future__ import annotations

import numpy as np

from aemcarl.errors import ConfigError
from aemcarl.plan.clairvoyant import DEFAULT_GRID, require_non_reactive, roll_out, solve
from aemcarl.sim.config import SimConfig
from aemcarl.sim.scenarios import Case
from aemcarl.sim.simulator import CrowdSim


class ClairvoyantPolicy:
    """Plays the clairvoyant plan of each env's case (`ceiling`); `margin` is its required clearance (m)."""

    name = "ceiling"

    def __init__(self, cfg: SimConfig, margin: float = 0.0, grid: float = DEFAULT_GRID) -> None:
        require_non_reactive(cfg)
        self.cfg, self.margin, self.grid = cfg, margin, grid
        self._plans: dict[int, tuple[Case, np.ndarray | None]] = {}
        self.solved = self.unsolved = 0
        """Cases planned so far with and without an arrival."""

    def _plan(self, case: Case) -> np.ndarray | None:
        plan = solve(roll_out(self.cfg, case), self.cfg, self.margin, self.grid)
        self.solved += plan.solved
        self.unsolved += not plan.solved
        return plan.actions

    def act_batch(self, sim: CrowdSim, envs: np.ndarray | None = None) -> np.ndarray:
        """(B, 2) the next action of each env's plan (zero where a case has none or it is played out).

        `envs` (B,) bool: plan only these (the others get zeros), e.g. half of a mixed teacher's episodes.
        """
        actions = np.zeros((sim.batch_size, 2))
        for b in range(sim.batch_size):
            case = sim.cases[b]
            if case is None or (envs is not None and not envs[b]):
                continue
            known = self._plans.get(b)
            if known is None or known[0] is not case:
                known = self._plans[b] = (case, self._plan(case))
            step = int(round(float(sim.state.time[b]) / self.cfg.time_step))
            plan = known[1]
            if plan is not None and step < len(plan):
                actions[b] = plan[step]
        return actions

    def act(self, observation: dict) -> np.ndarray:
        """Not available: an observation holds no future."""
        raise ConfigError("the clairvoyant policy plans from the simulator's case (act_batch), not an observation: "
                          "a robot has no oracle of the people's future")
