"""ORCA humans through RVO2 (the `pyrvo` wheel), behind a small solver adapter.

CrowdNav builds one RVO2 simulator per human per step. A human's new velocity only depends on
the current positions and velocities of everyone, so one simulator holding all humans (and the
robot, when visible) gives the same velocities; it is reused across steps, and each env of a
batch keeps its own so that coordinates (float32 inside RVO2) are never offset.
"""

from __future__ import annotations

import numpy as np

from aemcarl.errors import DependencyNotInstalled
from aemcarl.sim.config import SimConfig
from aemcarl.sim.humans.base import HumanStep, human_targets, integrate
from aemcarl.sim.obstacles import RvoObstacles, rvo_batch, rvo_obstacles
from aemcarl.sim.state import CrowdState

PYRVO_HINT = 'pip install --no-deps "pyrvo==0.4.3"'


def _import_pyrvo():
    try:
        import pyrvo
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise DependencyNotInstalled(f"ORCA needs the RVO2 bindings 'pyrvo': run `{PYRVO_HINT}`") from exc
    return pyrvo


class OrcaSolver:
    """One RVO2 simulator computing ORCA velocities for a set of disc agents.

    RVO2 parameters are CrowdNav's: neighbour distance 10 m, 10 neighbours, time horizons 5 s.
    Another backend (e.g. a compiled float32 ORCA) only has to provide `solve`.
    """

    def __init__(
        self, time_step: float, neighbor_dist: float = 10.0, max_neighbors: int = 10,
        time_horizon: float = 5.0, time_horizon_obst: float = 5.0,
    ) -> None:
        self._rvo = _import_pyrvo()
        self.time_step = time_step
        self.params = (neighbor_dist, max_neighbors, time_horizon, time_horizon_obst)
        self._sim = None
        self._radius: list[float] = []
        self._max_speed: list[float] = []
        self._obstacles: tuple[bytes, ...] = ()

    def solve(
        self, pos: np.ndarray, vel: np.ndarray, radius: np.ndarray, max_speed: np.ndarray, pref_vel: np.ndarray,
        obstacles: tuple[np.ndarray, ...] = (),
    ) -> np.ndarray:
        """(M, 2) new velocities of M agents with given positions, velocities, radii, speed caps and goals.

        `obstacles`: static polygons (`sim.obstacles`), added in order and processed as RVO2 requires.
        """
        count = len(pos)
        if count == 0:
            return np.zeros((0, 2))
        pos_l, vel_l, pref_l = pos.tolist(), vel.tolist(), pref_vel.tolist()
        radius_l, speed_l = radius.tolist(), max_speed.tolist()
        geometry = tuple(np.ascontiguousarray(p).tobytes() for p in obstacles)
        sim = self._sim
        if sim is None or sim.get_num_agents() != count or geometry != self._obstacles:
            sim = self._rvo.RVOSimulator(self.time_step, *self.params, 0.3, 1.0)
            for poly in obstacles:
                sim.add_obstacle([tuple(v) for v in np.asarray(poly).tolist()])
            if obstacles:
                sim.process_obstacles()
            for i in range(count):
                sim.add_agent(pos_l[i], *self.params, radius_l[i], speed_l[i], vel_l[i])
            self._sim, self._radius, self._max_speed, self._obstacles = sim, radius_l, speed_l, geometry
        else:
            for i in range(count):
                sim.set_agent_position(i, pos_l[i])
                sim.set_agent_velocity(i, vel_l[i])
            if radius_l != self._radius:
                for i in range(count):
                    sim.set_agent_radius(i, radius_l[i])
                self._radius = radius_l
            if speed_l != self._max_speed:
                for i in range(count):
                    sim.set_agent_max_speed(i, speed_l[i])
                self._max_speed = speed_l
        for i in range(count):
            sim.set_agent_pref_velocity(i, pref_l[i])
        sim.do_step()
        out = np.empty((count, 2))
        for i in range(count):
            v = sim.get_agent_velocity(i)
            out[i, 0] = v.x
            out[i, 1] = v.y
        return out


ORCA_BACKENDS = ("numba", "rvo2")


class OrcaBackend:
    """ORCA velocities for B worlds of up to A agents each, by the compiled kernel or by RVO2 itself.

    `numba` (default) runs `orca_numba.orca_velocities` over every agent of every env in one call;
    `rvo2` drives the RVO2 library through `pyrvo`, one simulator per env. Both give the same bits.
    """

    def __init__(self, time_step: float, backend: str = "numba") -> None:
        if backend not in ORCA_BACKENDS:
            from aemcarl.errors import unknown_name

            raise unknown_name("ORCA backend", backend, ORCA_BACKENDS)
        self.time_step = time_step
        self.backend = backend
        self._solvers: list[OrcaSolver] = []

    def __call__(
        self, pos: np.ndarray, vel: np.ndarray, radius: np.ndarray, max_speed: np.ndarray, pref: np.ndarray,
        present: np.ndarray, solve: np.ndarray, obstacles: StaticWorlds | None = None,
    ) -> np.ndarray:
        """(B, A, 2) new velocities of the agents marked `solve`; absent agents do not exist.

        `obstacles`: each env's static obstacles (None: an open plane, as in every CrowdNav scenario).
        """
        batch = pos.shape[0]
        if self.backend == "numba":
            from aemcarl.sim.humans.orca_numba import orca_velocities

            if obstacles is None:  # an open plane (every CrowdNav scenario): no per-step table work
                tables, roots = _NO_TABLES, np.full(batch, -1, dtype=np.int64)
            else:
                tables, roots = obstacles.rvo()
            return orca_velocities(pos, vel, radius, max_speed, pref, present, solve, self.time_step, 10.0, 10, 5.0,
                                   tables, roots, 5.0)
        out = np.zeros(pos.shape)
        while len(self._solvers) < batch:
            self._solvers.append(OrcaSolver(self.time_step))
        for b in range(batch):
            idx = np.flatnonzero(present[b])
            polygons = obstacles.polygons[b] if obstacles is not None else ()
            new = self._solvers[b].solve(pos[b, idx], vel[b, idx], radius[b, idx], max_speed[b, idx], pref[b, idx],
                                         polygons)
            out[b, idx] = new
        return np.where(solve[..., None], out, 0.0)


_NO_TABLES = (np.zeros((0, 2), np.float32), np.zeros((0, 2), np.float32), np.zeros(0, np.int64),
              np.zeros(0, np.int64), np.zeros(0, np.bool_), np.zeros((0, 3), np.int64))
"""The flat RVO2 tables of worlds without obstacles."""


class StaticWorlds:
    """The static obstacles of B envs, with RVO2's preprocessing of each geometry done once.

    Tables are cached per geometry (a scene's walls are shared by all its cases), so a step costs a
    lookup, not a k-d tree build.
    """

    _tables: dict[bytes, RvoObstacles] = {}

    def __init__(self, polygons: list[tuple[np.ndarray, ...]]) -> None:
        self.polygons = polygons

    @classmethod
    def empty(cls, batch: int) -> StaticWorlds:
        """B envs without obstacles."""
        return cls([()] * batch)

    @classmethod
    def of(cls, state: CrowdState) -> StaticWorlds | None:
        """The obstacles of every env of `state` (None when no env has any)."""
        if state.obstacle_slots == 0 or (state.obstacle_next < 0).all():
            return None
        return cls([state.obstacles(b) for b in range(state.batch_size)])

    def rvo(self) -> tuple[tuple[np.ndarray, ...], np.ndarray]:
        """The flat float32 RVO2 tables of all envs and each env's tree root (`obstacles.rvo_batch`)."""
        tables = []
        for polygons in self.polygons:
            key = b"|".join(np.ascontiguousarray(p).tobytes() for p in polygons)
            if key not in self._tables:
                if len(self._tables) > 4096:  # many seeded geometries: keep the cache bounded
                    self._tables.clear()
                self._tables[key] = rvo_obstacles(polygons)
            tables.append(self._tables[key])
        *flat, roots = rvo_batch(tables)
        return tuple(flat), roots


class OrcaHumans:
    """Humans steering to their goals with ORCA; others' preferred velocities are unknown (zero)."""

    def __init__(self, cfg: SimConfig) -> None:
        self.cfg = cfg
        self.orca = OrcaBackend(cfg.time_step, cfg.orca_backend)

    def step(self, state: CrowdState) -> HumanStep:
        """One ORCA step for every env; the visible robot is one more agent moving at its velocity.

        Static obstacles are RVO2's: hard constraints of every human's linear program.
        """
        from aemcarl.sim.humans.orca_numba import human_world

        world = human_world(
            state.human_pos, state.human_vel, human_targets(state), state.human_radius, state.human_v_pref,
            state.human_mask, state.robot_pos, state.robot_vel, state.robot_radius, self.cfg.robot_visible,
        )
        velocities = self.orca(*world, obstacles=StaticWorlds.of(state))[:, : state.human_num]
        return integrate(state, velocities, self.cfg.time_step)
