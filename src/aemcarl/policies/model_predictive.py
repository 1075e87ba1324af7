"""Model-predictive planning with a learned human predictor (MP-RGL, Chen et al., IROS 2020).

The humans' next states come from the network's own predictor instead of the simulator, so
the same planner runs on a real robot. Depth 1 is MP-RGL-Onestep: argmax_a r(s, a) + gamma V(s'_a).
Depth d > 1 is MP-RGL-Multistep: score all actions one step ahead, expand the `width` best, and
back up RGL's d-step value

    V^1(s) = V(s),  V^d(s) = max_{a in top-w(s)} V(s) / d + (d - 1) / d (r(s, a) + gamma V^(d-1)(s'_a)),

choosing argmax over the root's top-w of r(s, a) + gamma V^d(s'_a). Every level is one batched
lookahead (the shared one-step core) and one network forward over all its candidates.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from aemcarl.errors import ConfigError
from aemcarl.models.transform import from_robot_frame
from aemcarl.policies.base import planned_values
from aemcarl.policies.value_planner import ValuePolicy
from aemcarl.sim.humans.base import HumanStep
from aemcarl.sim.simulator import CrowdSim, Lookahead, lookahead
from aemcarl.sim.state import CrowdState


class ModelPredictivePolicy(ValuePolicy):
    """A `ValuePolicy` whose model has a `predictor`; plans `depth` steps deep, `width` wide."""

    def __init__(self, *args: Any, depth: int = 1, width: int = 2, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if depth < 1 or width < 1:
            raise ConfigError(f"planning depth and width must be >= 1, got {depth!r} and {width!r}")
        if not self.model.predicts_humans:
            raise ConfigError(f"{self.name}: model-predictive planning needs a network that predicts humans")
        self.depth, self.width = depth, width
        self.lookahead_model = "learned"

    def use_lookahead(self, lookahead_model: str) -> None:
        """Only `learned`: the tree search expands the predictor's states (its children are not simulated)."""
        if lookahead_model != "learned":
            raise ConfigError(f"policy {self.name!r} plans with its learned predictor: its lookahead can only be "
                              f"'learned', not {lookahead_model!r}")

    # ---------------------------------------------------------------- prediction
    @torch.no_grad()
    def predict_humans(self, state: CrowdState) -> HumanStep:
        """The humans' next states (world frame) by the learned predictor."""
        rows, mask = self.state_rows(state)
        local = self.model.predict(rows, mask, self.cfg.time_step)
        world = from_robot_frame(self.as_tensor(state.robot_rows()), local).cpu().numpy().astype(np.float64)
        world = np.where(state.human_mask[..., None], np.concatenate([state.human_pos, state.human_vel], -1), world)
        return HumanStep(world[..., 0:2], world[..., 2:4], state.human_mask.copy())

    def predicted_lookahead(self, state: CrowdState) -> Lookahead:
        """Every candidate's outcome and reward, with the predicted humans (no simulator behind `state`)."""
        return lookahead(state, self.actions, self.cfg, self.reward_fn, self.predict_humans(state))

    def observed_lookahead(self, state: CrowdState) -> Lookahead:
        """A plain observation's lookahead: the learned predictor's humans."""
        return self.predicted_lookahead(state)

    def look_ahead(self, sim: CrowdSim) -> Lookahead:
        """The simulator's lookahead with the predicted humans instead of its own (they are not queried)."""
        return sim.lookahead(self.actions, reward=self.cfg.reward, humans=self.predict_humans(sim.state))

    # ------------------------------------------------------------------ search
    @torch.no_grad()
    def _level(self, state: CrowdState, look: Lookahead | None = None
               ) -> tuple[Lookahead, np.ndarray, np.ndarray]:
        """Lookahead, one-step Q (B, K) and V(s'_a) (B, K) of every candidate."""
        look = look if look is not None else self.predicted_lookahead(state)
        values = self.candidate_values(look)
        return look, self._backed(state, look, values), values

    def _backed(self, state: CrowdState, look: Lookahead, values: np.ndarray,
                top: np.ndarray | None = None) -> np.ndarray:
        """r(s, a) + discounted `values` of the candidates (all, or each env's `top` (B, w)), by `planned_values`."""
        if top is None:
            return planned_values(look.reward, values, self.gamma, self.cfg.time_step, state.robot_v_pref,
                                  look.outcome.event)
        rows = np.arange(len(top))[:, None]
        return planned_values(look.reward[rows, top], values, self.gamma, self.cfg.time_step, state.robot_v_pref,
                              look.outcome.event[rows, top])

    def _children(self, state: CrowdState, look: Lookahead, top: np.ndarray) -> CrowdState:
        """(B * w) states after each env's top actions, with the predicted humans."""
        env = np.repeat(np.arange(state.batch_size), top.shape[1])
        return look.next_state(state, env, top.reshape(-1), self.cfg.time_step)

    def _top(self, q: np.ndarray) -> np.ndarray:
        return np.argsort(-q, axis=1, kind="stable")[:, : min(self.width, q.shape[1])]

    def planned_value(self, state: CrowdState, value: np.ndarray, depth: int) -> np.ndarray:
        """V^depth of each env of `state`, whose V(s) is `value` (B,)."""
        if depth == 1:
            return value
        look, q, values = self._level(state)
        top = self._top(q)
        rows = np.arange(len(q))[:, None]
        child_value = self.planned_value(self._children(state, look, top), values[rows, top].reshape(-1), depth - 1)
        backed = self._backed(state, look, child_value.reshape(top.shape), top)
        return (value[:, None] / depth + (depth - 1) / depth * backed).max(axis=1)

    def q_values(self, state: CrowdState, look: Lookahead | None = None) -> np.ndarray:
        """(B, K) one-step Q, or for depth > 1 the tree's Q on the top-w actions and -inf elsewhere.

        `look` must be the predicted lookahead of `state` (default: computed here).
        """
        look, q, values = self._level(state, look)
        if self.depth == 1:
            return q
        top = self._top(q)
        rows = np.arange(len(q))[:, None]
        child = self._children(state, look, top)
        child_value = self.planned_value(child, values[rows, top].reshape(-1), self.depth).reshape(top.shape)
        planned = np.full_like(q, -np.inf)
        planned[rows, top] = self._backed(state, look, child_value, top)
        return planned

    # ------------------------------------------------------------------ acting
    def act_indices(self, sim: CrowdSim) -> np.ndarray:
        """(B,) action indices, planned with the predictor (the simulator's humans are not queried)."""
        return self.choose(sim.state, self.look_ahead(sim))

