"""The crowd state: plain numpy arrays with a leading batch dimension B (B = 1 for one env)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from aemcarl.sim.obstacles import pack, unpack, vertex_count
from aemcarl.sim.scenarios import Case

ROBOT_FIELDS = ("px", "py", "vx", "vy", "radius", "gx", "gy", "v_pref", "theta")
"""Robot full state, as in the observation's `robot` row."""
HUMAN_FIELDS = ("px", "py", "vx", "vy", "radius")
"""Human observable state, as in the observation's `humans` rows."""
PADDING = {"human_pos": 0.0, "human_vel": 0.0, "human_goal": 0.0, "human_radius": 0.3, "human_v_pref": 0.0,
           "human_mask": True}
"""What an empty human slot holds: masked, at rest at the origin, with a harmless radius (no model moves it)."""


def stack_robot_rows(pos: np.ndarray, vel: np.ndarray, radius: np.ndarray, goal: np.ndarray, v_pref: np.ndarray,
                     theta: np.ndarray) -> np.ndarray:
    """Robot full states (..., 9) in `ROBOT_FIELDS` order; every argument broadcasts to the leading dims of `pos`."""
    rows = np.empty((*pos.shape[:-1], len(ROBOT_FIELDS)))
    rows[..., 0:2], rows[..., 2:4], rows[..., 4] = pos, vel, radius
    rows[..., 5:7], rows[..., 7], rows[..., 8] = goal, v_pref, theta
    return rows


@dataclass
class CrowdState:
    """Positions (m), velocities (m/s), headings (rad) of B episodes with up to N humans each.

    `human_mask` is True where a human slot is padding (fewer humans, or a replayed pedestrian
    outside the scene); padded humans never collide and are invisible to everyone.
    """

    robot_pos: np.ndarray  # (B, 2)
    robot_vel: np.ndarray  # (B, 2)
    robot_theta: np.ndarray  # (B,)
    robot_goal: np.ndarray  # (B, 2)
    robot_radius: np.ndarray  # (B,)
    robot_v_pref: np.ndarray  # (B,)
    human_pos: np.ndarray  # (B, N, 2)
    human_vel: np.ndarray  # (B, N, 2)
    human_goal: np.ndarray  # (B, N, 2)
    human_radius: np.ndarray  # (B, N)
    human_v_pref: np.ndarray  # (B, N)
    human_mask: np.ndarray  # (B, N) bool, True = padding
    time: np.ndarray  # (B,) global time (s), accumulated step by step as CrowdNav does
    obstacle_vertices: np.ndarray = None  # (B, V, 2) static obstacles' vertices (`sim.obstacles`); V = 0: none
    obstacle_next: np.ndarray = None  # (B, V) int64: the vertex ending each vertex's edge, -1 = padding

    def __post_init__(self) -> None:
        if self.obstacle_vertices is None:  # an open plane (every CrowdNav scenario)
            self.obstacle_vertices = np.zeros((self.robot_pos.shape[0], 0, 2))
            self.obstacle_next = np.zeros((self.robot_pos.shape[0], 0), dtype=np.int64)

    @property
    def batch_size(self) -> int:
        """Number of episodes B."""
        return self.robot_pos.shape[0]

    @property
    def human_num(self) -> int:
        """Number of human slots N (padding included)."""
        return self.human_pos.shape[1]

    @property
    def obstacle_slots(self) -> int:
        """Number of obstacle vertex slots V (padding included; 0 on an open plane)."""
        return self.obstacle_next.shape[1]

    def obstacles(self, b: int) -> tuple[np.ndarray, ...]:
        """The obstacles of env `b` as polygons (V_i, 2)."""
        return unpack(self.obstacle_vertices[b], self.obstacle_next[b])

    @classmethod
    def from_cases(cls, cases: list[Case], human_slots: int | None = None,
                   obstacle_slots: int | None = None) -> CrowdState:
        """Stack initial cases, padding to `human_slots` humans and `obstacle_slots` obstacle vertices.

        Defaults: the largest case's crowd (at least one slot) and the most obstacle vertices any case has.
        An empty crowd still gets one (masked) slot, so every consumer sees a (B, N >= 1) layout.
        """
        slots = max(1, *(len(c.humans) for c in cases)) if human_slots is None else max(1, human_slots)
        batch = len(cases)
        humans = np.zeros((batch, slots, 6))
        humans[..., 4], humans[..., 5] = PADDING["human_radius"], PADDING["human_v_pref"]
        mask = np.ones((batch, slots), dtype=bool)
        for b, case in enumerate(cases):
            n = len(case.humans)
            humans[b, :n] = case.humans
            mask[b, :n] = False
        robots = np.stack([c.robot for c in cases])
        needed = max(vertex_count(c.obstacles) for c in cases)
        vertex_slots = needed if obstacle_slots is None else max(needed, obstacle_slots)
        vertices = np.zeros((batch, vertex_slots, 2))
        following = np.full((batch, vertex_slots), -1, dtype=np.int64)
        for b, case in enumerate(cases):
            vertices[b], following[b] = pack(case.obstacles, vertex_slots)
        return cls(
            robot_pos=robots[:, 0:2].copy(),
            robot_vel=np.zeros((batch, 2)),
            robot_theta=np.full(batch, np.pi / 2),
            robot_goal=robots[:, 2:4].copy(),
            robot_radius=robots[:, 4].copy(),
            robot_v_pref=robots[:, 5].copy(),
            human_pos=humans[..., 0:2].copy(),
            human_vel=np.zeros((batch, slots, 2)),
            human_goal=humans[..., 2:4].copy(),
            human_radius=humans[..., 4].copy(),
            human_v_pref=humans[..., 5].copy(),
            human_mask=mask,
            time=np.zeros(batch),
            obstacle_vertices=vertices,
            obstacle_next=following,
        )

    def with_slots(self, slots: int) -> CrowdState:
        """A copy with `slots` (>= `human_num`) human slots, the new ones empty (`PADDING`)."""
        extra = slots - self.human_num
        grown = {}
        for name, value in PADDING.items():
            array = getattr(self, name)
            pad = np.full((array.shape[0], extra, *array.shape[2:]), value, dtype=array.dtype)
            grown[name] = np.concatenate([array, pad], axis=1)
        return dataclasses.replace(self, **grown)

    def with_obstacle_slots(self, slots: int) -> CrowdState:
        """A copy with `slots` (>= `obstacle_slots`) obstacle vertex slots, the new ones padding."""
        extra = slots - self.obstacle_slots
        batch = self.batch_size
        return dataclasses.replace(
            self, obstacle_vertices=np.concatenate([self.obstacle_vertices, np.zeros((batch, extra, 2))], axis=1),
            obstacle_next=np.concatenate([self.obstacle_next, np.full((batch, extra), -1, dtype=np.int64)], axis=1))

    def select(self, index: np.ndarray | slice | int) -> CrowdState:
        """The sub-batch at `index` (a copy for fancy indices, a view for slices)."""
        if isinstance(index, int):
            index = slice(index, index + 1)
        return CrowdState(**{f.name: getattr(self, f.name)[index] for f in dataclasses.fields(self)})

    def assign(self, index: np.ndarray | slice | int, other: CrowdState) -> None:
        """Write `other` into the rows `index` (used to reset some envs of a batch)."""
        if isinstance(index, int):
            index = slice(index, index + 1)
        for f in dataclasses.fields(self):
            getattr(self, f.name)[index] = getattr(other, f.name)

    def copy(self) -> CrowdState:
        """Deep copy of every array."""
        return CrowdState(**{f.name: getattr(self, f.name).copy() for f in dataclasses.fields(self)})

    def snapshot(self, b: int) -> dict:
        """Copy of env `b` for a trajectory (rendering): robot row, human rows, padding mask, time, obstacles."""
        rows = self.select(b)
        snap = {"robot": rows.robot_rows()[0], "humans": rows.human_rows()[0],
                "human_mask": self.human_mask[b].copy(), "time": float(self.time[b])}
        if self.obstacle_slots and (self.obstacle_next[b] >= 0).any():
            snap["obstacles"] = self.obstacles(b)
        return snap

    def robot_rows(self) -> np.ndarray:
        """(B, 9) robot full states in `ROBOT_FIELDS` order."""
        return stack_robot_rows(self.robot_pos, self.robot_vel, self.robot_radius, self.robot_goal,
                                self.robot_v_pref, self.robot_theta)

    def human_rows(self) -> np.ndarray:
        """(B, N, 5) human observable states in `HUMAN_FIELDS` order."""
        return np.concatenate([self.human_pos, self.human_vel, self.human_radius[..., None]], axis=2)
