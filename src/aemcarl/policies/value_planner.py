"""The one value-based planner: argmax_a r(s, a) + gamma^(dt v_pref) V(s'_a), all candidates at once.

Every learned policy (CADRL, LSTM-RL, SARL, LM-SARL, AEMCARL, the RGL family, G-GCNRL, SODARL) is
a value network plus a `ValuePolicy`: the simulator's lookahead gives each of the 81 candidate
actions' reward (the planner's own reward) and the robot's and humans' next states, `features`
turns them into rows, and one network forward scores every candidate of every env.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import torch

from aemcarl.errors import ConfigError, unknown_name
from aemcarl.models.base import ValueNetwork
from aemcarl.models.rows import DISTANCE_COLUMN
from aemcarl.models.transform import local_maps, robot_centric, world_frame
from aemcarl.policies.base import planned_values, state_from_observation
from aemcarl.sim.actions import action_table
from aemcarl.sim.config import SimConfig
from aemcarl.sim.obstacles import nearest_points
from aemcarl.sim.rewards import make_reward
from aemcarl.sim.route import steered_rows
from aemcarl.sim.simulator import LOOKAHEAD_MODELS, CrowdSim, Lookahead, lookahead
from aemcarl.sim.state import CrowdState

FRAMES = ("robot", "world")
FORWARD_ROWS = 4 * 81
"""Candidate rows per value forward: 4 envs' 81 candidates (`ValuePolicy.forward_rows`)."""


@dataclass(frozen=True)
class FeatureSpec:
    """What rows a value network reads."""

    local_map: bool = False
    """Append each human's 4 x 4 x 3 local map (LM-SARL)."""
    sort_by_distance: bool = False
    """Order humans farthest first, padding last (LSTM-RL)."""
    frame: str = "robot"
    """"robot": the shared robot-centric rows; "world": untransformed states (RGL's own input)."""
    obstacle_tokens: int = 0
    """Static obstacles as this many extra tokens: the closest points of the nearest edges, each a row like a
    standing person of radius 0, and one more column on every row, 1 for an obstacle token, 0 for a person
    (0: the network sees no obstacles; every pre-obstacle policy)."""
    route: bool = False
    """Aim the rows' frame along the route around the static obstacles (`sim.route.steering_goals`): the goal
    columns become the point at the route's distance in the route's direction. Bit-identical rows where the
    goal is in plain sight and on an open plane."""

    def __post_init__(self) -> None:
        if self.local_map and self.sort_by_distance:
            raise ConfigError("local maps and distance sorting together are not supported")
        if self.frame not in FRAMES:
            raise unknown_name("row frame", self.frame, FRAMES)
        if self.frame == "world" and (self.local_map or self.sort_by_distance):
            raise ConfigError("world-frame rows support neither local maps nor distance sorting")
        if self.obstacle_tokens and (self.frame == "world" or self.local_map or self.sort_by_distance):
            raise ConfigError("obstacle tokens need plain robot-centric rows")
        if self.route and self.frame == "world":
            raise ConfigError("route-steered rows need the robot-centric frame")


def features(
    robot: torch.Tensor, humans: torch.Tensor, mask: torch.Tensor, spec: FeatureSpec, unicycle: bool = False,
    obstacles: tuple[torch.Tensor, torch.Tensor] | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Rows (..., N [+ T], D) and mask for robot full states (..., 9) and humans (..., N, 5).

    `obstacles`: the obstacle points (..., T, 2) and where there is none (..., T), for `spec.obstacle_tokens`;
    they go through the same robot-centric transform as the people, after them.
    """
    if spec.frame == "world":
        return world_frame(robot, humans), mask
    if spec.obstacle_tokens:
        points, missing = obstacles
        still = torch.zeros((*points.shape[:-1], 3), dtype=points.dtype, device=points.device)  # v = 0, r = 0
        humans = torch.cat([humans, torch.cat([points, still], dim=-1)], dim=-2)
        kind = torch.cat([torch.zeros(mask.shape, dtype=points.dtype, device=points.device),
                          torch.ones(missing.shape, dtype=points.dtype, device=points.device)], dim=-1)
        mask = torch.cat([mask, missing], dim=-1)
        return torch.cat([robot_centric(robot, humans, unicycle), kind[..., None]], dim=-1), mask
    rows = robot_centric(robot, humans, unicycle)
    if spec.local_map:
        maps = local_maps(humans, mask)
        rows = torch.cat([rows, maps.expand(*rows.shape[:-1], maps.shape[-1])], dim=-1)
    if spec.sort_by_distance:
        key = rows[..., DISTANCE_COLUMN].masked_fill(mask, float("-inf"))
        order = torch.argsort(key, dim=-1, descending=True)
        rows = torch.gather(rows, -2, order[..., None].expand_as(rows))
        mask = torch.gather(mask, -1, order)
    return rows, mask


class ValuePolicy:
    """A value network planning by one-step lookahead over the discrete actions.

    Args:
        name: policy name (e.g. "sarl").
        model: value network `(rows, mask) -> values`.
        cfg: simulator config (action space, dt, kinematics, reward).
        spec: the rows the network reads.
        lookahead_model: `ground_truth` (query the simulator's human model, CrowdNav's default) or
            `constant_velocity` (the "-Linear" variants; also what `act(observation)` uses, since
            a plain observation carries no human model).
        gamma: discount per second at v_pref (CrowdNav 0.9).

    """

    def __init__(
        self, name: str, model: ValueNetwork, cfg: SimConfig, spec: FeatureSpec = FeatureSpec(),  # noqa: B008
        lookahead_model: str = "ground_truth", gamma: float = 0.9, device: str = "cpu",
    ) -> None:
        if lookahead_model not in LOOKAHEAD_MODELS:
            raise unknown_name("lookahead human model", lookahead_model, LOOKAHEAD_MODELS)
        self.name = name
        self.model = model
        self.cfg = cfg
        self.spec = spec
        self.lookahead_model = lookahead_model
        self.gamma = gamma
        self.device = torch.device(device)
        self.unicycle = cfg.kinematics == "unicycle"
        self.reward_fn = make_reward(cfg)
        self.actions = action_table(cfg.kinematics, cfg.robot_v_pref, cfg.speed_samples, cfg.rotation_samples)
        self.epsilon = 0.0
        self.rng = np.random.default_rng(0)
        self.last_insight: dict[str, np.ndarray] = {}
        self.record_attention = False
        """Keep the network's attention over humans for the chosen actions (costs a little; for drawing)."""
        self.forward_rows: int | None = FORWARD_ROWS
        """Candidate rows per value forward, whole envs at a time (None: all in one forward). A forward over many
        envs' candidates (the explorers' 16, the benchmark's 32) costs more per row than one over 4 (its tensors
        leave the cache: `benchmarks/seed_batching.py`), so larger batches are valued 4 envs at a time; a batch
        of at most 4 envs (evaluation's default) is one forward, as before."""
        self._insight: dict[str, torch.Tensor] = {}

    # ------------------------------------------------------------------ rows
    def as_tensor(self, array: np.ndarray) -> torch.Tensor:
        """float32 tensor on the policy's device."""
        return torch.as_tensor(np.ascontiguousarray(array), dtype=torch.float32, device=self.device)

    def _obstacle_tokens(self, robot_pos: np.ndarray, vertices: np.ndarray | None,
                         following: np.ndarray | None) -> tuple[torch.Tensor, torch.Tensor] | None:
        """The obstacle points (B, Q, T, 2) nearest each robot position (B, Q, 2), if the network reads them."""
        if not self.spec.obstacle_tokens:
            return None
        batch = robot_pos.shape[0]
        if vertices is None:
            vertices, following = np.zeros((batch, 0, 2)), np.zeros((batch, 0), dtype=np.int64)
        points, missing = nearest_points(robot_pos, vertices, following, self.spec.obstacle_tokens)
        return self.as_tensor(points), torch.as_tensor(missing, device=self.device)

    def steered(self, robot: np.ndarray, vertices: np.ndarray | None, following: np.ndarray | None) -> np.ndarray:
        """Robot full states (B, Q, 9) with their goal columns on the route (`FeatureSpec.route`), else as given."""
        if not self.spec.route or vertices is None:
            return robot
        return steered_rows(robot, vertices, following)

    def state_rows(self, state: CrowdState) -> tuple[torch.Tensor, torch.Tensor]:
        """Rows (B, N, D) and mask (B, N) of the current states (what the replay memory stores)."""
        mask = torch.as_tensor(state.human_mask, device=self.device)
        tokens = self._obstacle_tokens(state.robot_pos[:, None], state.obstacle_vertices, state.obstacle_next)
        if tokens is not None:
            tokens = (tokens[0][:, 0], tokens[1][:, 0])
        robot = self.steered(state.robot_rows()[:, None], state.obstacle_vertices, state.obstacle_next)[:, 0]
        return features(self.as_tensor(robot), self.as_tensor(state.human_rows()), mask, self.spec,
                        self.unicycle, tokens)

    def next_rows(self, look: Lookahead) -> tuple[torch.Tensor, torch.Tensor]:
        """Rows (B, K, N, D) and mask (B, K, N) of every candidate's next state."""
        batch, k = look.robot.shape[:2]
        humans = self.as_tensor(look.human_rows)
        mask = torch.as_tensor(look.humans.mask, device=self.device)
        plain = replace(self.spec, local_map=False)  # the maps are appended below, once per env
        robot = self.steered(look.robot, look.obstacle_vertices, look.obstacle_next)
        rows, mask_k = features(
            self.as_tensor(robot), humans[:, None].expand(batch, k, *humans.shape[1:]),
            mask[:, None].expand(batch, k, mask.shape[-1]), plain, self.unicycle,
            self._obstacle_tokens(look.robot[..., 0:2], look.obstacle_vertices, look.obstacle_next),
        )
        if self.spec.local_map:  # the maps depend on the humans only: once per env, shared by all candidates
            maps = local_maps(humans, mask)
            rows = torch.cat([rows, maps[:, None].expand(batch, k, *maps.shape[1:])], dim=-1)
        return rows, mask_k

    def use_lookahead(self, lookahead_model: str) -> None:
        """Plan with `lookahead_model` from now on; `learned` needs a network that predicts humans (MP-RGL)."""
        if lookahead_model == "learned":
            raise ConfigError(f"policy {self.name!r} has no learned human predictor: use ground_truth or "
                              "constant_velocity (learned: mp_rgl_onestep, mp_rgl_multistep)")
        if lookahead_model not in LOOKAHEAD_MODELS:
            raise unknown_name("lookahead", lookahead_model, (*LOOKAHEAD_MODELS, "learned"))
        self.lookahead_model = lookahead_model

    # ---------------------------------------------------------------- planning
    def look_ahead(self, sim: CrowdSim) -> Lookahead:
        """The lookahead this policy plans with: its human model and its own reward (AEMCARL: adaptive)."""
        return sim.lookahead(self.actions, self.lookahead_model, reward=self.cfg.reward)

    @torch.no_grad()
    def candidate_values(self, look: Lookahead) -> np.ndarray:
        """(B, K) V(s'_a) of every candidate's next state, `forward_rows` rows (whole envs) a forward."""
        rows, mask = self.next_rows(look)
        batch, k = rows.shape[:2]
        rows, mask = rows.reshape(batch * k, *rows.shape[2:]), mask.reshape(batch * k, -1)
        step = len(rows) if self.forward_rows is None else k * max(1, self.forward_rows // k)
        values, insights = [], []
        for start in range(0, len(rows), step):
            values.append(self.model(rows[start : start + step], mask[start : start + step]))
            insights.append(self.model.insight(self.record_attention))
        self._insight = {key: torch.cat([part[key] for part in insights]) for key in insights[0]}
        return torch.cat(values).reshape(batch, k).cpu().numpy()

    def q_values(self, state: CrowdState, look: Lookahead) -> np.ndarray:
        """(B, K) r(s, a) + gamma^(dt v_pref) V(s'_a), r being the lookahead's reward (`look_ahead`: the policy's)."""
        return planned_values(look.reward, self.candidate_values(look), self.gamma, self.cfg.time_step,
                              state.robot_v_pref, look.outcome.event)

    def choose(self, state: CrowdState, look: Lookahead) -> np.ndarray:
        """(B,) greedy action indices, or uniform ones with probability `epsilon` (scalar or (B,))."""
        q = self.q_values(state, look)
        best = q.argmax(axis=1)
        if np.any(self.epsilon > 0):  # a scalar, or one rate per env
            explore = self.rng.random(len(best)) < self.epsilon
            best = np.where(explore, self.rng.integers(0, len(self.actions), len(best)), best)
        self._remember_insight(best, q.shape[1])
        return best

    def _remember_insight(self, chosen: np.ndarray, candidates: int) -> None:
        """Keep what the network saw for the chosen candidates: attention over humans, GRU steps per token."""
        flat = torch.as_tensor(np.arange(len(chosen)) * candidates + chosen)
        rows = len(chosen) * candidates  # a deeper forward (tree search) came last: its insight is not the root's
        self.last_insight = {key: value[flat].cpu().numpy() for key, value in self._insight.items()
                             if value.shape[0] == rows}
        if self.spec.obstacle_tokens:  # per person, as the contract says: the obstacle tokens come last
            tokens = self.spec.obstacle_tokens
            self.last_insight = {key: value[:, :-tokens] for key, value in self.last_insight.items()}

    def act_indices(self, sim: CrowdSim) -> np.ndarray:
        """(B,) action indices for every env of `sim`, using its lookahead."""
        return self.choose(sim.state, self.look_ahead(sim))

    def act_batch(self, sim: CrowdSim) -> np.ndarray:
        """(B, 2) actions for every env of `sim`."""
        return self.actions[self.act_indices(sim)]

    def observed_lookahead(self, state: CrowdState) -> Lookahead:
        """The lookahead of a state with no simulator behind it: constant-velocity humans (MP-RGL: its predictor)."""
        return lookahead(state, self.actions, self.cfg, self.reward_fn)

    def act(self, observation: dict) -> np.ndarray:
        """(2,) action for a plain observation (`observed_lookahead`: no simulator behind it)."""
        state = state_from_observation(observation)
        return self.actions[self.choose(state, self.observed_lookahead(state))[0]]
