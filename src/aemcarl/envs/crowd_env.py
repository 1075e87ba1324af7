"""`aemcarl/CrowdNav-v0`: the CrowdNav crowd-navigation task as a Gymnasium env."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from aemcarl.errors import ConfigError, unknown_name
from aemcarl.sim.actions import action_table
from aemcarl.sim.config import OBSTACLE_SCENES, SimConfig, make_config
from aemcarl.sim.dynamics import event_name, terminated_truncated
from aemcarl.sim.obstacles import segments
from aemcarl.sim.scenarios import PHASE_OFFSETS, case_seed
from aemcarl.sim.simulator import CrowdSim, redrawable_case, sample_seeded
from aemcarl.sim.state import CrowdState

ACTION_TYPES = ("discrete", "continuous")
REPLAY_HUMAN_SLOTS = 128
OBSTACLE_SEGMENTS = 48
"""Obstacle segment rows of an observation in a scene with obstacles (the shipped scenes use at most 32)."""
OBSERVATION_BOUND = 1e3
"""Observation values (m, m/s, rad) stay within +-1 km; scenes are tens of metres."""


def env_config(preset: str, config: SimConfig | None, overrides: dict[str, Any]) -> SimConfig:
    """The config of an env: `config`, or `preset` with `overrides`; `scenario=` sets every phase's scenario.

    CrowdNav draws train/val episodes from `train_scenario`; an env made with `scenario="square_crossing"`
    means square crossings on every reset, so `train_scenario` follows unless it is given too.
    """
    if config is not None:
        return config
    if "scenario" in overrides and "train_scenario" not in overrides:
        overrides = {**overrides, "train_scenario": overrides["scenario"]}
    return make_config(preset, **overrides)


def human_slots(cfg: SimConfig) -> int:
    """Fixed number of human rows in an observation for `cfg` (mixed: 5; replay: 128; at least 1)."""
    if "replay" in (cfg.scenario, cfg.train_scenario):
        return REPLAY_HUMAN_SLOTS
    if "mixed" in (cfg.scenario, cfg.train_scenario):
        return max(cfg.human_num, 5)
    return max(cfg.human_num, 1)  # gymnasium spaces need one row; with no humans it is padding


def segment_slots(cfg: SimConfig) -> int:
    """Obstacle segment rows of an observation: `OBSTACLE_SEGMENTS` in a scene with obstacles, else none."""
    return OBSTACLE_SEGMENTS if {cfg.scenario, cfg.train_scenario} & set(OBSTACLE_SCENES) else 0


def observation_space(cfg: SimConfig) -> spaces.Dict:
    """Robot full state (9), humans' observable states (N, 5) and their padding mask (N).

    In a scene with obstacles also its segments (M, 4) and their padding mask (M).
    """
    n = human_slots(cfg)
    keys = {
        "robot": spaces.Box(-OBSERVATION_BOUND, OBSERVATION_BOUND, shape=(9,), dtype=np.float64),
        "humans": spaces.Box(-OBSERVATION_BOUND, OBSERVATION_BOUND, shape=(n, 5), dtype=np.float64),
        "human_mask": spaces.MultiBinary(n),
    }
    m = segment_slots(cfg)
    if m:
        keys["obstacles"] = spaces.Box(-OBSERVATION_BOUND, OBSERVATION_BOUND, shape=(m, 4), dtype=np.float64)
        keys["obstacle_mask"] = spaces.MultiBinary(m)
    return spaces.Dict(keys)


def action_space(cfg: SimConfig, action_type: str) -> spaces.Space:
    """`Discrete(81)` (CrowdNav's actions) or a `Box(2)`: velocity (holonomic) or (speed, turn) (unicycle)."""
    if action_type not in ACTION_TYPES:
        raise unknown_name("action type", action_type, ACTION_TYPES)
    if action_type == "discrete":
        return spaces.Discrete(len(action_table(cfg.kinematics, cfg.robot_v_pref, cfg.speed_samples,
                                                cfg.rotation_samples)))
    if cfg.kinematics == "holonomic":
        v = cfg.robot_v_pref
        return spaces.Box(-v, v, shape=(2,), dtype=np.float64)
    return spaces.Box(np.array([0.0, -np.pi / 4]), np.array([cfg.robot_v_pref, np.pi / 4]), dtype=np.float64)


def observations_of(state: CrowdState, slots: int, segment_rows: int = 0) -> dict[str, np.ndarray]:
    """Observations of all B envs, humans padded (or truncated) to `slots` rows, padding rows zero.

    With `segment_rows`, also every env's obstacle segments (x0, y0, x1, y1), padded to that many rows.
    """
    batch = state.batch_size
    humans = np.zeros((batch, slots, 5))
    mask = np.ones((batch, slots), dtype=np.int8)
    n = min(slots, state.human_num)
    humans[:, :n] = state.human_rows()[:, :n]
    mask[:, :n] = state.human_mask[:, :n]
    humans[mask.astype(bool)] = 0.0
    out = {"robot": state.robot_rows(), "humans": humans, "human_mask": mask}
    if segment_rows:
        walls = np.zeros((batch, segment_rows, 4))
        absent = np.ones((batch, segment_rows), dtype=np.int8)
        for b in range(batch):
            rows = segments(state.obstacle_vertices[b], state.obstacle_next[b])
            if len(rows) > segment_rows:
                raise ConfigError(f"a case has {len(rows)} obstacle segments; observations hold {segment_rows}")
            walls[b, :len(rows)], absent[b, :len(rows)] = rows, 0
        out["obstacles"], out["obstacle_mask"] = walls, absent
    return out


def human_full_states(state: CrowdState, b: int) -> np.ndarray:
    """(N, 8) px, py, vx, vy, radius, gx, gy, v_pref of env `b`'s present humans."""
    keep = ~state.human_mask[b]
    return np.concatenate([state.human_pos[b], state.human_vel[b], state.human_radius[b][:, None],
                           state.human_goal[b], state.human_v_pref[b][:, None]], axis=1)[keep]


class CrowdNavEnv(gym.Env):
    """A robot crossing a crowd to its goal (Chen et al., "Crowd-Robot Interaction", ICRA 2019).

    ## Description
    The robot starts at (0, -4) facing its goal at (0, 4); N humans walk between points of a circle
    (or square) with ORCA, social force, linear motion, or as replayed real pedestrians. By default
    the robot is invisible to them. Episode k of a phase is CrowdNav's episode k, bit for bit.

    ## Action Space
    `Discrete(81)`: stop, then for each of 16 headings 5 speeds (0.129 ... 1 m/s, exponential);
    index 1 + 5 r + s. Holonomic headings are absolute; unicycle headings are turns in [-pi/4, pi/4].
    With `action_type="continuous"`: `Box(2)`, a velocity (vx, vy) (holonomic) or (speed, turn).

    ## Observation Space
    | key | shape | meaning |
    |---|---|---|
    | robot | (9,) | px, py (m), vx, vy (m/s), radius (m), gx, gy (m), v_pref (m/s), theta (rad) |
    | humans | (N, 5) | per human px, py, vx, vy, radius; zero rows where padded |
    | human_mask | (N,) | 1 where the row is padding (no human there) |
    | obstacles | (M, 4) | scenes with obstacles only: per segment x0, y0, x1, y1 (m); zero rows where padded |
    | obstacle_mask | (M,) | scenes with obstacles only: 1 where the row is padding |

    ## Rewards
    The simulator's reward plugin (`cfg.reward.kind`); vanilla: +1 goal, -0.25 collision,
    (d_min - 0.2) * 0.5 * dt within the discomfort distance, else 0.

    ## Starting State
    `reset(seed=s)` plays the episode drawn from seed s (CrowdNav's seeding: val case k is seed k,
    test case k seed 1000 + k, training from 2000). `reset(options={"phase": "test", "case": k})`
    does the same by case number. Unseeded resets continue with the next seed.

    ## Episode End
    terminated on success (robot within its radius of the goal) or collision (swept disc overlap with a
    person, or with a static obstacle: `info["event"] == "collision_obstacle"`);
    truncated on timeout (global time >= time_limit - 1; a circle widened for more than 20 humans
    stretches the limit with it, `SimConfig.episode_time_limit`). With `outcome_order="timeout_first"`
    (crowdnav preset) a collision on the timeout step reads as timeout, as in CrowdNav.

    ## Arguments
    `preset` ("crowdnav" or "paper"), `config` (a full `SimConfig`, overrides `preset`),
    `action_type` ("discrete"/"continuous"), `render_mode` (None or "rgb_array"),
    `record_trajectory` (keep every state in `env.trajectory` for `aemcarl.envs.render.save_render`;
    default: only when rendering, it costs a copy per step), and any `SimConfig` field as a keyword
    (e.g. `human_num=10`, `robot_visible=True`).

    ## Version History
    - v0: initial release.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self, preset: str = "crowdnav", config: SimConfig | None = None, action_type: str = "discrete",
        render_mode: str | None = None, record_trajectory: bool = False, **overrides: Any,
    ) -> None:
        self.cfg = env_config(preset, config, overrides)
        self.action_space = action_space(self.cfg, action_type)
        self.metadata = {**self.metadata, "render_fps": max(1, round(1 / self.cfg.time_step))}  # real time
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise unknown_name("render mode", render_mode, self.metadata["render_modes"])
        self.action_type = action_type
        self.render_mode = render_mode
        self.sim = CrowdSim(self.cfg, batch_size=1)
        self.slots = human_slots(self.cfg)
        self.segment_rows = segment_slots(self.cfg)
        self.observation_space = observation_space(self.cfg)
        self.phase = "train"
        self.seed_value: int | None = None
        self._next_seed = PHASE_OFFSETS["train"]
        self.trajectory: list[dict[str, np.ndarray]] = []
        self.record_trajectory = render_mode is not None or bool(record_trajectory)  # rendering draws from it
        self._canvas = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):  # noqa: D102
        super().reset(seed=seed)
        options = dict(options or {})
        phase = options.pop("phase", "test" if "case" in options else "train")
        case = options.pop("case", None)
        if options:
            raise unknown_name("reset option", next(iter(options)), ("phase", "case"))
        if case is not None:
            episode_seed = case_seed(phase, int(case))
        elif seed is not None:
            episode_seed = int(seed)
        else:
            episode_seed = self._next_seed
        self._next_seed = episode_seed + 1
        self.phase, self.seed_value = phase, episode_seed
        info = {"seed": episode_seed, "phase": phase, "time": 0.0}
        if case is not None:  # the protocol's case: CrowdNav's seed, exactly
            self.sim.reset([sample_seeded(self.cfg, episode_seed, phase)])
        else:  # a Gymnasium seed never fails for a crowd that fits: a slow one moves to a derived seed
            drawn, used = redrawable_case(self.cfg, episode_seed, phase)
            self.sim.reset([drawn])
            if used != episode_seed:
                info["redrawn_seed"] = used
        self.trajectory = [self.sim.state.snapshot(0)] if self.record_trajectory else []
        return self._observation(), info

    def step(self, action: Any):  # noqa: D102
        if self.sim.state is None:
            raise ConfigError("call reset() before step()")
        if self.action_type == "discrete":
            if not self.action_space.contains(action):
                raise ConfigError(f"action {action!r} is outside Discrete({self.action_space.n})")
            command = self.sim.actions[int(action)][None]
        else:
            command = np.asarray(action, dtype=np.float64).reshape(1, 2)
        result = self.sim.step(command)
        if self.record_trajectory:
            self.trajectory.append(self.sim.state.snapshot(0))
        info = {
            "event": event_name(result.event[0]),
            "d_min": float(result.d_min[0]),
            "time": float(self.sim.state.time[0]),
            "human_overlaps": int(result.human_overlaps[0]),
            "humans": human_full_states(self.sim.state, 0),
        }
        terminated, truncated = terminated_truncated(result.event[0])
        return self._observation(), float(result.reward[0]), bool(terminated), bool(truncated), info

    def render(self):  # noqa: D102
        if self.render_mode != "rgb_array":
            return None
        from aemcarl.envs.render import new_canvas, render_frame

        if self._canvas is None:  # one figure for the env's life: a new one per frame costs ~10x the drawing
            self._canvas = new_canvas()
        return render_frame(self.trajectory, self.cfg, len(self.trajectory) - 1, self._canvas)

    def close(self) -> None:  # noqa: D102
        if self._canvas is not None:
            import matplotlib.pyplot as plt

            plt.close(self._canvas[0])
            self._canvas = None
        super().close()

    def _observation(self) -> dict[str, np.ndarray]:
        observed = observations_of(self.sim.state, self.slots, self.segment_rows)
        return {key: value[0] for key, value in observed.items()}

