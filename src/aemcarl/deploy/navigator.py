"""The robot-side API: tracked people in, a velocity command out, no simulator and no Gymnasium.

    nav = Navigator.from_checkpoint("aemcarl")              # or a run's best.pt, or an exported .onnx
    command = nav.act(RobotState(position=(0, -4), velocity=(0, 0), goal=(0, 4)),
                      humans=[[1.0, 0.0, -0.5, 0.0, 0.3]])  # px, py, vx, vy, radius per person

A decision is the planner every learned policy uses in simulation: the 81 candidate actions are
swept one control period ahead against the people (constant velocity, or the policy's own learned
predictor), each next state is scored by the value network, and the best r(s, a) + gamma V(s'_a)
wins. The only thing missing on a robot is the simulator's oracle of the people's next states
(`ground_truth` lookahead), so a Navigator refuses it.

Backends: `torch` (the checkpoint's network) or `onnx` (an exported network run by onnxruntime;
torch need not be installed). Both warm up at construction (numba kernels, first forward), so
the first control step costs what every other one does.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from aemcarl.deploy.contract import (
    HUMAN_FIELDS,
    HUMANS_CONTRACT,
    MAX_COORDINATE,
    MAX_RADIUS,
    MAX_SPEED,
    NO_LIMIT,
    ROBOT_CONTRACT,
    ROBOT_FIELDS,
    CrowdLimit,
)
from aemcarl.errors import ConfigError, unknown_name
from aemcarl.policies.base import planned_values, state_from_observation
from aemcarl.sim.actions import action_table
from aemcarl.sim.config import SimConfig
from aemcarl.sim.obstacles import nearest_points
from aemcarl.sim.rewards import Reward, make_reward
from aemcarl.sim.route import steered_rows
from aemcarl.sim.simulator import Lookahead, lookahead
from aemcarl.sim.state import CrowdState

LOOKAHEADS = ("constant_velocity", "learned")
"""What a robot can run: people keep their velocity, or the policy's learned predictor (MP-RGL)."""
BACKENDS = ("torch", "onnx")
ONNX_METADATA_KEY = "aemcarl"
"""The ONNX model's metadata entry holding the planner's settings and the checkpoint's provenance."""

@dataclass(frozen=True)
class Decision:
    """One control step's outcome from `Navigator.decide`: a command, or a stop with its reason.

    `command` is (2,) as `Navigator.act` returns it, zero when `stopped`. `dropped` people had a
    non-finite or implausible position or radius and were left out; `repaired` had a non-finite
    or implausible velocity and were planned around as standing still where they are.
    """

    command: np.ndarray
    stopped: bool = False
    reason: str = ""
    dropped: int = 0
    repaired: int = 0
    considered: int = 0
    """People that reached the network (after the crowd limit)."""
    seconds: float = 0.0
    """Wall time of the decision (validation, selection and planning)."""


@dataclass(frozen=True)
class RobotState:
    """What the robot knows of itself, in the frame the people are tracked in (m, m/s, rad).

    `velocity` is the current world-frame velocity (odometry), `heading` the yaw (unicycle robots
    turn from it; holonomic ones ignore it), `v_pref` the largest speed the planner may command.
    """

    position: tuple[float, float]
    velocity: tuple[float, float]
    goal: tuple[float, float]
    heading: float = 0.0
    radius: float = 0.3
    v_pref: float = 1.0

    def as_row(self) -> np.ndarray:
        """(9,) the full-state row: px, py, vx, vy, radius, gx, gy, v_pref, theta."""
        try:
            px, py = (float(v) for v in self.position)
            vx, vy = (float(v) for v in self.velocity)
            gx, gy = (float(v) for v in self.goal)
        except (TypeError, ValueError):
            raise ValueError(f"robot: position, velocity and goal must be pairs of numbers, got {self!r}") from None
        return np.array([px, py, vx, vy, self.radius, gx, gy, self.v_pref, self.heading], dtype=np.float64)


def robot_row(robot: RobotState | Sequence[float] | np.ndarray) -> np.ndarray:
    """(9,) the robot's validated full-state row; a one-line ValueError names a bad field.

    A heading outside [-pi, pi] is wrapped into it: odometry that integrates yaw past a full turn means the same pose.
    """
    if isinstance(robot, RobotState):
        row = robot.as_row()
    elif isinstance(robot, Mapping | str | bytes) or robot is None:
        raise ValueError(f"robot: expected {ROBOT_CONTRACT}, got a {type(robot).__name__}")
    else:
        try:
            row = np.asarray(robot, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"robot: expected {ROBOT_CONTRACT}, got {_short(robot)}") from None
    if row.shape != (len(ROBOT_FIELDS),):
        raise ValueError(f"robot: expected {ROBOT_CONTRACT}, got shape {row.shape}")
    for i, name in enumerate(ROBOT_FIELDS):
        if not np.isfinite(row[i]):
            raise ValueError(f"robot.{name} is {row[i]}: every field must be finite")
    _check_plausible("robot", row[None, [0, 1]], row[None, [2, 3]], row[None, 4], positive=True)
    if not 0 < row[7] <= MAX_SPEED:
        raise ValueError(f"robot.v_pref is {row[7]}: must be in (0, {MAX_SPEED}] m/s")
    if np.abs(row[5:7]).max() > MAX_COORDINATE:
        raise ValueError(f"robot goal {row[5:7].tolist()}: coordinates must be within +-{MAX_COORDINATE:g} m")
    if not -math.pi <= row[8] <= math.pi:  # wrapped only when out of range: in range it stays bit for bit
        row[8] = (row[8] + math.pi) % (2 * math.pi) - math.pi
    return row


def _short(value: object) -> str:
    """A one-line, bounded description of a bad input for an error message."""
    text = " ".join(repr(value).split())
    return f"{type(value).__name__} {text[:60]}{'...' if len(text) > 60 else ''}"


def _human_array(humans: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
    """The people as a float array of any shape; anything that is not numbers is the contract's ValueError."""
    if isinstance(humans, Mapping | str | bytes) or humans is None:
        raise ValueError(f"humans: expected {HUMANS_CONTRACT}, got a {type(humans).__name__}")
    try:
        return np.asarray(humans, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"humans: expected {HUMANS_CONTRACT}, got {_short(humans)}") from None


def human_rows(humans: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
    """(N, 5) validated tracked people (px, py, vx, vy, radius), N >= 0; a one-line ValueError names a bad one."""
    rows = _shaped_humans(humans)
    bad = np.argwhere(~np.isfinite(rows))
    if len(bad):
        i, j = bad[0]
        raise ValueError(f"humans[{i}].{HUMAN_FIELDS[j]} is {rows[i, j]}: every field must be finite")
    _check_plausible("humans", rows[:, 0:2], rows[:, 2:4], rows[:, 4], positive=False)
    return rows


def _shaped_humans(humans: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
    rows = _human_array(humans)
    if rows.size == 0:
        return np.zeros((0, 5))
    if rows.ndim != 2 or rows.shape[1] != len(HUMAN_FIELDS):
        raise ValueError(f"humans: expected {HUMANS_CONTRACT}, got shape {rows.shape}")
    return rows


def usable_people(humans: Sequence[Sequence[float]] | np.ndarray) -> tuple[np.ndarray, int, int]:
    """The tracked people a control loop can plan with, and how many were dropped and repaired.

    Per person, as a tracker's glitch deserves: a non-finite or implausible position or radius
    (outside +-MAX_COORDINATE m, [0, MAX_RADIUS] m) drops that person; a non-finite or implausible
    velocity (above MAX_SPEED) keeps them, standing still where they are, so the robot still avoids
    the place. Input that is not an (N, 5) array of numbers at all is the contract's ValueError.

    Returns:
        (rows (M, 5), dropped, repaired).

    """
    rows = _shaped_humans(humans).copy()
    with np.errstate(invalid="ignore"):
        place_ok = (np.isfinite(rows[:, [0, 1, 4]]).all(axis=1) & (np.abs(rows[:, :2]).max(axis=1) <= MAX_COORDINATE)
                    & (rows[:, 4] >= 0) & (rows[:, 4] <= MAX_RADIUS))
        speed = np.hypot(rows[:, 2], rows[:, 3])
        velocity_ok = np.isfinite(speed) & (speed <= MAX_SPEED)
    repair = place_ok & ~velocity_ok
    rows[repair, 2:4] = 0.0
    return rows[place_ok], int((~place_ok).sum()), int(repair.sum())


def obstacle_segments(segments: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
    """(M, 4) float64 segments x0, y0, x1, y1; a one-line ValueError for anything else."""
    try:
        array = np.asarray(segments, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"obstacles must be (M, 4) numbers x0, y0, x1, y1, got {_short(segments)}") from None
    if array.size == 0:
        return np.zeros((0, 4))
    if array.ndim != 2 or array.shape[1] != 4:
        raise ValueError(f"obstacles must be (M, 4) segments x0, y0, x1, y1, got shape {array.shape}")
    if not np.isfinite(array).all():
        raise ValueError("obstacle segments must be finite numbers")
    return array


def _check_plausible(what: str, pos: np.ndarray, vel: np.ndarray, radius: np.ndarray, positive: bool) -> None:
    """Radii, speeds and coordinates a metre-based tracker can produce (catches cm / mm and sign errors)."""
    low_ok = radius > 0 if positive else radius >= 0
    for i in np.flatnonzero(~low_ok | (radius > MAX_RADIUS)):
        where = what if what == "robot" else f"{what}[{i}]"
        bound = "(0" if positive else "[0"
        raise ValueError(f"{where}.radius is {radius[i]}: must be in {bound}, {MAX_RADIUS}] m")
    speed = np.hypot(vel[:, 0], vel[:, 1])
    for i in np.flatnonzero(speed > MAX_SPEED):
        where = what if what == "robot" else f"{what}[{i}]"
        raise ValueError(f"{where} speed is {speed[i]:.3g} m/s: must be <= {MAX_SPEED} m/s (velocities in m/s)")
    for i in np.flatnonzero(np.abs(pos).max(axis=1) > MAX_COORDINATE):
        where = what if what == "robot" else f"{what}[{i}]"
        raise ValueError(f"{where} position {pos[i].tolist()}: coordinates must be within +-{MAX_COORDINATE:g} m")


class Navigator:
    """A learned policy as a robot runs it: `act(robot, humans)` -> velocity command.

    Build one with `from_checkpoint`. `act` returns (vx, vy) in the tracking frame for a holonomic
    robot and (v, omega) for a unicycle (omega = the chosen turn / control period: the simulator
    turns first, then drives, within one period).
    """

    def __init__(self, planner: _Planner, cfg: SimConfig, provenance: dict) -> None:
        self._planner = planner
        self.limit = NO_LIMIT
        """Which people reach the network (default: all of them; `from_checkpoint(limit=...)` sets it)."""
        self.cfg = cfg
        self.kinematics = cfg.kinematics
        self.control_period = cfg.time_step
        """Seconds between decisions the network was trained for (publish at 1 / control_period)."""
        self.provenance = provenance
        """The checkpoint's policy name, lookahead, backend, commit and command that trained it."""
        self.obstacles = np.zeros((0, 4))
        """Static obstacle segments (M, 4) x0, y0, x1, y1 (m, tracking frame) every decision avoids, unless
        a call passes its own (`set_obstacles`, or `obstacles=` of `act` / `decide`)."""
        self.actions = action_table(cfg.kinematics, cfg.robot_v_pref, cfg.speed_samples, cfg.rotation_samples)
        self._reward = make_reward(cfg)
        self._warm_up()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_checkpoint(
        cls, name_or_path: str | Path, lookahead: str = "constant_velocity", backend: str = "torch",
        kinematics: str | None = None, limit: CrowdLimit = NO_LIMIT,
    ) -> Navigator:
        """A Navigator for a shipped policy name, a trained `.pt`, or an exported `.onnx` (backend onnx).

        `kinematics` overrides the checkpoint's (holonomic / unicycle); `lookahead` is
        `constant_velocity` or, for policies with a human predictor (MP-RGL), `learned`;
        `limit` bounds the people a decision scores (default: everyone given).
        """
        navigator = cls._build(name_or_path, lookahead, backend, kinematics)
        navigator.limit = limit
        return navigator

    @classmethod
    def _build(cls, name_or_path: str | Path, lookahead: str, backend: str, kinematics: str | None) -> Navigator:
        if str(name_or_path) == "search_cv":
            return cls._search(lookahead, backend, kinematics)
        if backend not in BACKENDS:
            raise unknown_name("backend", backend, BACKENDS)
        if lookahead not in LOOKAHEADS:
            hint = " (the simulator's oracle: a robot has none)" if lookahead == "ground_truth" else ""
            raise unknown_name(f"navigator lookahead{hint}", lookahead, LOOKAHEADS)
        path = Path(name_or_path)
        if path.suffix == ".onnx":
            return cls._from_onnx(path, lookahead, kinematics)
        policy, manifest, cfg = load_value_policy(str(name_or_path), kinematics)
        predicts = policy.lookahead_model == "learned"
        if lookahead == "learned" and not predicts:
            raise ConfigError(f"policy {policy.name!r} has no learned human predictor: use lookahead "
                              "'constant_velocity' (learned: aemcarl_mp, mp_rgl_onestep, mp_rgl_multistep)")
        if lookahead == "constant_velocity" and predicts:
            raise ConfigError(f"policy {policy.name!r} plans with its learned predictor: use lookahead 'learned'")
        about = provenance(policy.name, lookahead, backend, manifest)
        if backend == "torch":
            return cls(_TorchPlanner(policy), cfg, about)
        from aemcarl.deploy.export import onnx_bytes

        return cls(OnnxPlanner(onnx_bytes(policy, about)), cfg, about)

    @classmethod
    def _search(cls, lookahead: str, backend: str, kinematics: str | None) -> Navigator:
        """`search_cv` on a robot: the space-time search on constant-velocity predictions, no network."""
        from aemcarl.policies.search import SearchPolicy
        from aemcarl.sim.config import make_config

        if backend != "torch":
            raise ConfigError(f"search_cv has no network to run on {backend!r}: it is compiled search (numba) alone")
        if lookahead != "constant_velocity":
            raise ConfigError(f"search_cv predicts the people at constant velocity, not {lookahead!r}")
        cfg = make_config("paper", **({"kinematics": kinematics} if kinematics else {}))
        about = {"policy": "search_cv", "lookahead": "constant_velocity", "backend": "numba", "commit": None,
                 "command": None, "version": None}
        return cls(_SearchPlanner(SearchPolicy(cfg)), cfg, about)

    @classmethod
    def _from_onnx(cls, path: Path, lookahead: str, kinematics: str | None) -> Navigator:
        if not path.is_file():
            raise ConfigError(f"no ONNX model at {str(path)!r}: export one with `aemcarl export`")
        planner = OnnxPlanner(path.read_bytes())
        if lookahead != planner.lookahead_model:
            raise ConfigError(f"{path} plans with lookahead {planner.lookahead_model!r} (fixed at export), "
                              f"not {lookahead!r}")
        meta = planner.metadata
        if kinematics is not None and kinematics != meta["sim"]["kinematics"]:
            raise ConfigError(f"{path}: exported for {meta['sim']['kinematics']} kinematics (the network's rows "
                              "depend on them): export again with --kinematics")
        return cls(planner, SimConfig.from_dict(meta["sim"]), {**meta["provenance"], "backend": "onnx"})

    def _warm_up(self) -> None:
        """Compile the lookahead kernels and run the first forwards now, not on the first control step."""
        robot = RobotState(position=(0.0, -4.0), velocity=(0.0, 0.0), goal=(0.0, 4.0))
        for crowd in (0, 1, 5):
            self.act(robot, [[0.5 * i, 1.0, 0.0, -0.5, 0.3] for i in range(crowd)])

    # ------------------------------------------------------------------ control
    def set_obstacles(self, segments: Sequence[Sequence[float]] | np.ndarray) -> None:
        """Static obstacles for every later decision: (M, 4) segments x0, y0, x1, y1 (a map's walls)."""
        self.obstacles = obstacle_segments(segments)

    def act(self, robot: RobotState | Sequence[float] | np.ndarray,
            humans: Sequence[Sequence[float]] | np.ndarray = (),
            obstacles: Sequence[Sequence[float]] | np.ndarray | None = None) -> np.ndarray:
        """(2,) the command: (vx, vy) m/s for a holonomic robot, (v m/s, omega rad/s) for a unicycle.

        `robot`: a RobotState, or 9 numbers (px, py, vx, vy, radius, gx, gy, v_pref, theta).
        `humans`: (N, 5) tracked people (px, py, vx, vy, radius), any N >= 0, in any order.
        `obstacles`: (M, 4) static segments x0, y0, x1, y1 (default: `self.obstacles`). Every policy's
        lookahead keeps the robot off them (a candidate into a wall is a collision); obstacle-aware
        networks (`aemcarl_obstacles`, `sarl_obstacles`) also see them, the others cannot.
        """
        row = robot_row(robot)
        walls = self.obstacles if obstacles is None else obstacle_segments(obstacles)
        return self._command(row, self.limit.select(row[:2], human_rows(humans)), walls)

    def decide(self, robot: RobotState | Sequence[float] | np.ndarray,
               humans: Sequence[Sequence[float]] | np.ndarray = (),
               obstacles: Sequence[Sequence[float]] | np.ndarray | None = None) -> Decision:
        """`act` for a control loop: never raises; a zero command and the reason where `act` would raise.

        A robot state that is not valid (non-finite, implausible) is a stop, as is input outside the
        contract or a failure in the network; a bad tracked person is dropped or repaired alone (see
        `usable_people`). `KeyboardInterrupt` and `SystemExit` still propagate.
        """
        start = time.perf_counter()
        dropped = repaired = considered = 0
        try:
            row = robot_row(robot)
            people, dropped, repaired = usable_people(humans)
            people = self.limit.select(row[:2], people)
            considered = len(people)
            walls = self.obstacles if obstacles is None else obstacle_segments(obstacles)
            command = self._command(row, people, walls)
        except Exception as exc:  # noqa: BLE001 - a control loop stops on any failure instead of dying
            reason = str(exc) if isinstance(exc, ValueError) else f"{type(exc).__name__}: {exc}"
            return Decision(np.zeros(2), True, " ".join(reason.split()), dropped, repaired, considered,
                            time.perf_counter() - start)
        return Decision(command, False, "", dropped, repaired, considered, time.perf_counter() - start)

    def _command(self, row: np.ndarray, humans: np.ndarray, obstacles: np.ndarray) -> np.ndarray:
        observed = {"robot": row, "humans": humans}
        if len(obstacles):
            observed["obstacles"] = obstacles
        state = state_from_observation(observed)
        index = self._planner.choose(state, self.actions, self.cfg, self._reward)
        action = np.array(self.actions[index], dtype=np.float64)
        if self.kinematics == "unicycle":
            action[1] /= self.cfg.time_step
        return action

    def __repr__(self) -> str:
        p = self.provenance
        limit = "" if self.limit == NO_LIMIT else f", limit={self.limit}"
        return (f"Navigator({p.get('policy')!r}, lookahead={p.get('lookahead')!r}, backend={p.get('backend')!r}, "
                f"kinematics={self.kinematics!r}, control_period={self.control_period}{limit})")


class _Planner(Protocol):
    """Picks an action index for one state (torch policy or ONNX network)."""

    def choose(self, state: CrowdState, actions: np.ndarray, cfg: SimConfig, reward: Reward) -> int: ...


class _TorchPlanner:
    def __init__(self, policy: Any) -> None:
        self.policy = policy

    def choose(self, state: CrowdState, actions: np.ndarray, cfg: SimConfig, reward: Reward) -> int:
        """The torch policy's own choice, as its `act` makes it (constant velocity, or its learned predictor)."""
        return int(self.policy.choose(state, self.policy.observed_lookahead(state))[0])


class _SearchPlanner:
    def __init__(self, policy: Any) -> None:
        self.policy = policy

    def choose(self, state: CrowdState, actions: np.ndarray, cfg: SimConfig, reward: Reward) -> int:
        """The index of the search's first action in the action table."""
        action = self.policy.act_batch_state(state)[0]
        return int(np.flatnonzero((actions == action).all(axis=1))[0])


class OnnxPlanner:
    """An exported value network (see `aemcarl.deploy.export`) in onnxruntime, one thread."""

    def __init__(self, model: bytes) -> None:
        self.session = _session(model, threads=1)  # a robot's control loop shares its cores with perception
        self.metadata = _metadata(self.session)
        """The planner settings the model carries (`sim`, `gamma`, `provenance`)."""
        self.gamma = self.metadata["gamma"]
        self.lookahead_model: str = self.metadata.get("lookahead", "constant_velocity")
        """`learned`: the graph holds the policy's predictor and reads the people as observed now."""

    def values(self, robot: np.ndarray, humans: np.ndarray, mask: np.ndarray,
               observer: np.ndarray | None = None, obstacles: np.ndarray | None = None,
               obstacle_mask: np.ndarray | None = None) -> np.ndarray:
        """(K,) V(s'_a) of K candidate robot states (K, 9) among the people's next rows (N, 5).

        For a graph with a predictor: `humans` are the people now and `observer` (9,) the robot now.
        For an obstacle-aware graph: each candidate's nearest obstacle points (K, T, 2) and where none (K, T).
        """
        feed = {"robot": robot.astype(np.float32), "humans": humans.astype(np.float32), "mask": mask}
        if self.metadata.get("obstacle_tokens", 0):
            feed["obstacles"], feed["obstacle_mask"] = obstacles.astype(np.float32), obstacle_mask
        if self.lookahead_model == "learned":
            if observer is None:
                raise ValueError("this model predicts the people itself: pass the robot's state now as observer")
            feed["observer"] = observer.astype(np.float32)
        return self.session.run(None, feed)[0]

    def candidate_values(self, state: CrowdState, look: Lookahead, b: int = 0) -> np.ndarray:
        """(K,) values of env `b`'s candidates in `look` (the lookahead of `state`)."""
        tokens = self.metadata.get("obstacle_tokens", 0)
        extra = {}
        robot = look.robot[b]
        if tokens:  # the nearest obstacle points of every candidate, as the torch policy computes them
            vertices, following = state.obstacle_vertices[b : b + 1], state.obstacle_next[b : b + 1]
            points, missing = nearest_points(look.robot[b : b + 1, :, 0:2], vertices, following, tokens)
            extra = {"obstacles": points[0], "obstacle_mask": missing[0]}
            if self.metadata.get("route", False):  # the goal columns on the route, as the torch policy's
                robot = steered_rows(robot[None], vertices, following)[0]
        if self.lookahead_model == "learned":
            return self.values(robot, state.human_rows()[b], state.human_mask[b], state.robot_rows()[b],
                               **extra)
        return self.values(robot, look.human_rows[b], look.humans.mask[b], **extra)

    def choose(self, state: CrowdState, actions: np.ndarray, cfg: SimConfig, reward: Reward) -> int:
        """The best candidate by r(s, a) + gamma V(s'_a), V from onnxruntime."""
        look = lookahead(state, actions, cfg, reward)  # the robot's candidates and reward; people: see values
        values = self.candidate_values(state, look)
        q = planned_values(look.reward, values[None].astype(np.float64), self.gamma, cfg.time_step,
                           state.robot_v_pref, look.outcome.event)
        return int(q[0].argmax())


def load_value_policy(name_or_path: str, kinematics: str | None = None,
                      expect: str | None = None) -> tuple[Any, dict, SimConfig]:
    """The value policy of a shipped name or a `.pt` file, in the simulation config it was trained in.

    `expect`: the policy name the `.pt` file's manifest must give (a mismatch raises ConfigError).
    """
    from aemcarl.io import read_manifest
    from aemcarl.policies.loading import base_policy, checkpoint_files, ensemble_base, load_policy
    from aemcarl.policies.registry import LEARNED

    path = Path(name_or_path)
    if path.suffix == ".pt" or path.is_file():
        if not path.is_file():
            raise ConfigError(f"no checkpoint at {name_or_path!r}")
        manifest = read_manifest(path)
        name = manifest.get("policy")
        if name not in LEARNED:
            raise ConfigError(f"{name_or_path}: its manifest names no learned policy (policy: {name!r})")
        if expect is not None and name != expect:
            raise ConfigError(f"{name_or_path} holds a {name!r} network, not {expect!r}")
    else:  # NAME, NAME@SEED (a shipped training seed) or NAME@ensemble (every shipped seed's mean value)
        if base_policy(name_or_path) not in LEARNED:
            raise unknown_name("learned policy", name_or_path, LEARNED)
        name, files = name_or_path, checkpoint_files(name_or_path)
        path = None if ensemble_base(name) else files[0]
        manifest = read_manifest(files[0]) if files and files[0].is_file() else {}  # an ensemble's: its first seed's
    sim = manifest.get("sim")
    cfg = SimConfig.from_dict(sim) if sim else SimConfig()
    if kinematics is not None:
        cfg = dataclasses.replace(cfg, kinematics=kinematics)
    policy, manifest = load_policy(name, cfg, checkpoint=path)
    return policy, manifest, cfg


def provenance(name: str, lookahead_model: str, backend: str, manifest: dict) -> dict:
    """What a Navigator or an exported model says about itself: policy, lookahead, backend, training run."""
    return {"policy": name, "lookahead": lookahead_model, "backend": backend,
            **{key: manifest.get(key) for key in ("commit", "command", "version")}}


def _session(model: bytes, threads: int | None = None) -> Any:
    """An onnxruntime CPU session of `model` (`threads` intra- and inter-op threads, else its default)."""
    try:
        import onnxruntime
    except ImportError:
        raise ConfigError("the onnx backend needs onnxruntime: pip install 'aemcarl[deploy]'") from None
    options = onnxruntime.SessionOptions()
    if threads is not None:
        options.intra_op_num_threads = options.inter_op_num_threads = threads
    # SkipLayerNormalization, onnxruntime's fusion of residual add and layer norm, is tuned for
    # transformer widths in the hundreds: at AEMCARL's 50 it took 4x the add and the norm apart.
    return onnxruntime.InferenceSession(model, options, providers=["CPUExecutionProvider"],
                                        disabled_optimizers=["SkipLayerNormFusion"])


def _metadata(session: Any) -> dict:
    meta = session.get_modelmeta().custom_metadata_map
    if ONNX_METADATA_KEY not in meta:
        raise ConfigError("this ONNX model was not exported by `aemcarl export` (no aemcarl metadata)")
    return json.loads(meta[ONNX_METADATA_KEY])


def onnx_metadata(model: bytes) -> dict:
    """The planner settings an exported model carries (its `aemcarl` metadata entry)."""
    return _metadata(_session(model))
