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
from aemcarl.sim.humans.base import HumanStep, integrate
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

    def solve(
        self, pos: np.ndarray, vel: np.ndarray, radius: np.ndarray, max_speed: np.ndarray, pref_vel: np.ndarray
    ) -> np.ndarray:
        """(M, 2) new velocities of M agents with given positions, velocities, radii, speed caps and goals."""
        count = len(pos)
        if count == 0:
            return np.zeros((0, 2))
        pos_l, vel_l, pref_l = pos.tolist(), vel.tolist(), pref_vel.tolist()
        radius_l, speed_l = radius.tolist(), max_speed.tolist()
        sim = self._sim
        if sim is None or sim.get_num_agents() != count:
            sim = self._rvo.RVOSimulator(self.time_step, *self.params, 0.3, 1.0)
            for i in range(count):
                sim.add_agent(pos_l[i], *self.params, radius_l[i], speed_l[i], vel_l[i])
            self._sim, self._radius, self._max_speed = sim, radius_l, speed_l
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
        present: np.ndarray, solve: np.ndarray,
    ) -> np.ndarray:
        """(B, A, 2) new velocities of the agents marked `solve`; absent agents do not exist."""
        if self.backend == "numba":
            from aemcarl.sim.humans.orca_numba import orca_velocities

            return orca_velocities(pos, vel, radius, max_speed, pref, present, solve, self.time_step, 10.0, 10, 5.0)
        out = np.zeros(pos.shape)
        while len(self._solvers) < pos.shape[0]:
            self._solvers.append(OrcaSolver(self.time_step))
        for b in range(pos.shape[0]):
            idx = np.flatnonzero(present[b])
            new = self._solvers[b].solve(pos[b, idx], vel[b, idx], radius[b, idx], max_speed[b, idx], pref[b, idx])
            out[b, idx] = new
        return np.where(solve[..., None], out, 0.0)


class OrcaHumans:
    """Humans steering to their goals with ORCA; others' preferred velocities are unknown (zero)."""

    def __init__(self, cfg: SimConfig) -> None:
        self.cfg = cfg
        self.orca = OrcaBackend(cfg.time_step, cfg.orca_backend)

    def step(self, state: CrowdState) -> HumanStep:
        """One ORCA step for every env; the visible robot is one more agent moving at its velocity."""
        from aemcarl.sim.humans.orca_numba import human_world

        world = human_world(
            state.human_pos, state.human_vel, state.human_goal, state.human_radius, state.human_v_pref,
            state.human_mask, state.robot_pos, state.robot_vel, state.robot_radius, self.cfg.robot_visible,
        )
        velocities = self.orca(*world)[:, : state.human_num]
        return integrate(state, velocities, self.cfg.time_step)
