"""Scenes with static obstacles: a corridor, a doorway, pillars, a circle with obstacles, a cluttered room.

Every scene puts the robot where CrowdNav's circle crossing does, from (0, -4) to (0, 4), so its
8 m route keeps the preset's time limit (paper: 20 s, CrowdNav: 25 s) and its results compare with
the open circle's. Each case is drawn from its own stream, `default_rng([seed, SCENE_STREAM, k])`
(k the scene's index), apart from CrowdNav's: the same seed gives the same obstacles and crowd.

People walk along their routes around the obstacles (`sim.route`), and start and aim where a person
can stand: no closer than their radius plus the discomfort
distance (0.2 m) to any obstacle, and, as CrowdNav's rule asks, no two people (nor the robot's start
and goal) closer than their radii plus that distance, at the start or at the goal. A person whose
place is not found in `PLACEMENT_TRIES` draws means the crowd does not fit the scene: the case is a
`ScenarioError` naming the scene and how many were placed (use fewer people).

- `corridor`: two walls 4 m apart and 16 m long along the robot's route; a two-way flow, each person
  walking from somewhere behind the middle to the far half.
- `doorway`: an 8 x 10 m room split at y = 0 by a wall with a 1.5 m door; each person starts in one
  half and, one in two, heads for the other through the door, else somewhere in its own half (when
  everyone crosses, the two streams of ORCA people jam the door: most are still waiting after 20 s).
- `pillars`: six 0.5 m square pillars, two on the route, each jittered by up to 0.25 m; a square
  crossing (from one side of the 10 m square to the other).
- `circle_obstacles`: 2-4 rotated boxes of 0.4-1.2 m within 2.5 m of the centre; a circle crossing
  (start near the 4 m circle, goal opposite).
- `room`: a 10 x 10 m room with 4-7 rotated pieces of furniture of 0.5-1.5 m; anywhere to anywhere.
- `obstacle_mix`: each case in one of the five, drawn from its seed (the training mix).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from aemcarl.errors import ScenarioError
from aemcarl.sim.config import SimConfig
from aemcarl.sim.obstacles import box, clearance, footprint, polygon, wall
from aemcarl.sim.scenarios import Case

SCENE_STREAM = 0x7363656E  # "scen"
ROUTE_HALF = 4.0
"""The robot goes from (0, -ROUTE_HALF) to (0, ROUTE_HALF), as on CrowdNav's 4 m circle."""
PLACEMENT_TRIES = 5000
"""Draws per person before the crowd is declared not to fit."""

Spawn = Callable[[np.random.Generator], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Scene:
    """A scene: how its obstacles and one person's start and goal are drawn."""

    name: str
    obstacles: Callable[[np.random.Generator], tuple[np.ndarray, ...]]
    spawn: Spawn


def _corridor_obstacles(_rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    return (wall(-2.0, -8.0, -2.0, 8.0), wall(2.0, -8.0, 2.0, 8.0))


def _corridor_spawn(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    heading = 1.0 if rng.random() < 0.5 else -1.0
    start = np.array([rng.uniform(-1.5, 1.5), heading * -rng.uniform(0.0, 7.5)])
    goal = np.array([rng.uniform(-1.5, 1.5), heading * rng.uniform(3.0, 7.5)])
    return start, goal


def _doorway_obstacles(_rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    return (wall(-4.0, -5.0, 4.0, -5.0), wall(4.0, -5.0, 4.0, 5.0), wall(4.0, 5.0, -4.0, 5.0),
            wall(-4.0, 5.0, -4.0, -5.0), wall(-4.0, 0.0, -0.75, 0.0), wall(0.75, 0.0, 4.0, 0.0))


def _doorway_spawn(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    side = 1.0 if rng.random() < 0.5 else -1.0
    start = np.array([rng.uniform(-3.6, 3.6), side * rng.uniform(0.6, 4.6)])
    crosses = rng.random() < 0.5
    goal = np.array([rng.uniform(-3.6, 3.6), (-side if crosses else side) * rng.uniform(0.6, 4.6)])
    return start, goal


PILLARS = ((-2.0, -1.5), (2.0, -1.5), (-2.0, 1.5), (2.0, 1.5), (0.0, 0.0), (0.0, 2.0))


def _pillars_obstacles(rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    return tuple(box(x + rng.uniform(-0.25, 0.25), y + rng.uniform(-0.25, 0.25), 0.5, 0.5) for x, y in PILLARS)


def _pillars_spawn(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    side = 1.0 if rng.random() < 0.5 else -1.0
    start = np.array([side * rng.uniform(0.0, 5.0), rng.uniform(-5.0, 5.0)])
    goal = np.array([-side * rng.uniform(0.0, 5.0), rng.uniform(-5.0, 5.0)])
    return start, goal


def _rotated_box(rng: np.random.Generator, centre: np.ndarray, low: float, high: float) -> np.ndarray:
    width, height, angle = rng.uniform(low, high), rng.uniform(low, high), rng.uniform(0, np.pi)
    corners = box(0.0, 0.0, width, height)
    turn = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    return polygon(corners @ turn.T + centre)


def _circle_obstacles(rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    out: list[np.ndarray] = []
    for _ in range(int(rng.integers(2, 5))):
        for _try in range(100):
            angle, distance = rng.uniform(0, 2 * np.pi), 2.5 * np.sqrt(rng.random())
            candidate = _rotated_box(rng, distance * np.array([np.cos(angle), np.sin(angle)]), 0.4, 1.2)
            if _fits(candidate, out, gap=0.8):
                out.append(candidate)
                break
    return tuple(out)


def _circle_spawn(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    angle = rng.uniform(0, 2 * np.pi)
    start = 4.0 * np.array([np.cos(angle), np.sin(angle)]) + rng.uniform(-0.5, 0.5, 2)
    return start, -start


def _room_obstacles(rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    walls = (wall(-5.0, -5.0, 5.0, -5.0), wall(5.0, -5.0, 5.0, 5.0), wall(5.0, 5.0, -5.0, 5.0),
             wall(-5.0, 5.0, -5.0, -5.0))
    furniture: list[np.ndarray] = []
    for _ in range(int(rng.integers(4, 8))):
        for _try in range(100):
            centre = rng.uniform(-4.0, 4.0, 2)
            candidate = _rotated_box(rng, centre, 0.5, 1.5)
            if _fits(candidate, furniture, gap=0.8) and (np.abs(candidate) < 4.6).all():
                furniture.append(candidate)
                break
    return walls + tuple(furniture)


def _room_spawn(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    return rng.uniform(-4.6, 4.6, 2), rng.uniform(-4.6, 4.6, 2)


def _fits(candidate: np.ndarray, placed: list[np.ndarray], gap: float) -> bool:
    """Whether a new obstacle leaves the robot's start and goal 1 m free and keeps `gap` from the others.

    Obstacles are compared by their circumscribed circles: conservative, so a gap is never smaller.
    """
    ends = np.array([[0.0, -ROUTE_HALF], [0.0, ROUTE_HALF]])
    if (clearance(ends, 1.0, (candidate,)) < 0).any():
        return False
    centre = candidate.mean(0)
    reach = np.hypot(*(candidate - centre).T).max()
    for other in placed:
        middle = other.mean(0)
        if np.hypot(*(centre - middle)) < reach + np.hypot(*(other - middle).T).max() + gap:
            return False
    return True


SCENES: dict[str, Scene] = {
    "corridor": Scene("corridor", _corridor_obstacles, _corridor_spawn),
    "doorway": Scene("doorway", _doorway_obstacles, _doorway_spawn),
    "pillars": Scene("pillars", _pillars_obstacles, _pillars_spawn),
    "circle_obstacles": Scene("circle_obstacles", _circle_obstacles, _circle_spawn),
    "room": Scene("room", _room_obstacles, _room_spawn),
}
"""Scenes with static obstacles, by scenario name."""


MIX_STREAM = 0x6D697873  # "mixs"


def mixed_scene(seed: int) -> str:
    """The scene case `seed` of `obstacle_mix` is played in: uniform over `SCENES`, from its own stream."""
    return list(SCENES)[int(np.random.default_rng([seed, MIX_STREAM]).integers(len(SCENES)))]


def scene_case(seed: int, cfg: SimConfig, scenario: str, human_num: int) -> Case:
    """The case of `scenario` with `seed`: its obstacles, the robot's route, `human_num` people placed.

    `obstacle_mix` plays each seed in one of the five scenes (`mixed_scene`), the case that scene draws.
    """
    if scenario == "obstacle_mix":
        scenario = mixed_scene(seed)
    scene = SCENES[scenario]
    rng = np.random.default_rng([seed, SCENE_STREAM, list(SCENES).index(scenario)])
    obstacles = scene.obstacles(rng)
    shape = footprint(obstacles)  # the arrays, once: placement asks thousands of times
    robot = np.array([0.0, -ROUTE_HALF, 0.0, ROUTE_HALF, cfg.robot_radius, cfg.robot_v_pref])
    disc = cfg.reward.discomfort_dist
    taken = [np.array([0.0, -ROUTE_HALF, 0.0, ROUTE_HALF, cfg.robot_radius, cfg.robot_v_pref])]
    people = np.zeros((human_num, 6))
    for h in range(human_num):
        if cfg.randomize_attributes:
            v_pref, radius = rng.uniform(0.5, 1.5), rng.uniform(0.3, 0.5)
        else:
            v_pref, radius = cfg.human_v_pref, cfg.human_radius
        for _ in range(PLACEMENT_TRIES):
            start, goal = scene.spawn(rng)
            ends = np.stack([start, goal])
            if (clearance(ends, radius + disc, shape) < 0).any():
                continue
            if _apart(start, goal, radius, taken, disc):
                people[h] = [*start, *goal, radius, v_pref]
                taken.append(people[h])
                break
        else:
            raise ScenarioError(f"scene {scenario}: could not place {human_num} people (seed {seed}, {h} placed) "
                                f"within {PLACEMENT_TRIES} draws each; use fewer people")
    return Case(robot=robot, humans=people, obstacles=obstacles)


def _apart(start: np.ndarray, goal: np.ndarray, radius: float, taken: list[np.ndarray], disc: float) -> bool:
    """CrowdNav's rule: clear of every placed start (robot's included) at the start, of every goal at the goal."""
    rows = np.array(taken)
    limit = radius + rows[:, 4] + disc
    return bool((np.hypot(*(rows[:, 0:2] - start).T) >= limit).all()
                and (np.hypot(*(rows[:, 2:4] - goal).T) >= limit).all())
