"""The route around static obstacles: the geodesic distance to a goal and the way to start along it.

Between walls nobody can head straight for the goal: behind a door the straight line ends in a wall, a
person steered there by ORCA presses against it for the rest of the episode, and a value network that
reads "goal 3 m ahead" learns nothing about the 9 m walk around. Robot stacks split the job: a global
planner routes around the static map, a local planner handles the people. Here the route is a distance
field, for the robot and for every person alike (`sim.humans.base.human_targets`):

- nodes every `CELL` m over the obstacles' bounding box (padded by `PAD`), a node blocked where a robot
  disc there would come within `MARGIN` of an obstacle (the clearance rule of `sim.obstacles`): the
  field is the length of the shortest collision-free path, no cost for passing close (keeping clear of
  walls and people is the local planner's job, which sees both);
- every free node in plain sight of the goal at its straight distance, then Dijkstra from them over the
  32 neighbour moves of a 3-cell stencil (directions 9 degrees apart at worst), a move allowed only if
  every node it passes is free;
- a query point: where the straight line to the goal keeps `MARGIN` clear of every obstacle, the exact
  distance and direction to the goal; elsewhere the field, interpolated over the free corners of its cell,
  and its way down (`route`).

`steering_goals` turns that into a point a policy can aim at: at the route's distance from the robot, in
the route's direction. With no obstacle it is the goal itself, bit for bit, so every open-plane protocol is
untouched; with a clear line of sight, too.
"""

from __future__ import annotations

import heapq
from collections import OrderedDict
from collections.abc import Callable
from typing import NamedTuple, TypeVar

import numba
import numpy as np

from aemcarl.sim.kernels import _point_segment, segment_distance
from aemcarl.sim.obstacles import footprint, inside_polygons, unpack

T = TypeVar("T")

CELL = 0.1
"""Node spacing (m)."""
HEADINGS = 32
"""Directions a query compares to find the route's way down (then refined between them)."""
MARGIN = 0.1
"""Clearance (m) a node needs beyond the disc's radius: the grid and a step's length cut corners by less."""
PAD = 2.0
"""Margin (m) around the obstacles that the field covers; beyond it, the straight distance to its edge on top."""
CACHE_SIZE = 512
"""Fields kept (float32, ~80 kB each): one per obstacle set, radius and goal whose goal is out of sight."""

_MOVES = np.array([(dx, dy) for dx in range(-3, 4) for dy in range(-3, 4)
                   if (dx or dy) and np.gcd(abs(dx), abs(dy)) == 1], dtype=np.int64)


class FreeSpace(NamedTuple):
    """Where a disc of one radius may stand among one obstacle set: the nodes a route may use."""

    origin: np.ndarray  # (2,) world position of node [0, 0]
    free: np.ndarray  # (W, H) bool: where the disc keeps `MARGIN` off every obstacle
    radius: float
    segments: np.ndarray  # (M, 4) the obstacle edges


class RouteField(NamedTuple):
    """Geodesic distance to one goal through one free space, on its nodes."""

    space: FreeSpace
    distance: np.ndarray  # (W, H) metres to the goal along the route; inf where blocked or cut off
    goal: np.ndarray  # (2,)


@numba.njit(cache=True)
def _dijkstra(free: np.ndarray, seed: np.ndarray, moves: np.ndarray, cell: float) -> np.ndarray:
    """Path lengths over the `free` nodes (W, H) from the nodes `seed` (W, H) holds finite, each at its value."""
    width, height = free.shape
    dist = seed.copy()
    heap = [(dist[x, y], x, y) for x in range(width) for y in range(height) if np.isfinite(dist[x, y])]
    heapq.heapify(heap)
    while heap:
        d, x, y = heapq.heappop(heap)
        if d > dist[x, y]:
            continue
        for m in range(moves.shape[0]):
            dx, dy = moves[m, 0], moves[m, 1]
            nx, ny = x + dx, y + dy
            if nx < 0 or ny < 0 or nx >= width or ny >= height or not free[nx, ny]:
                continue
            steps = max(abs(dx), abs(dy))
            ok = True
            for s in range(1, steps):  # the nodes the move passes by
                fx, fy = x + dx * s / steps, y + dy * s / steps
                for ix in (int(np.floor(fx)), int(np.ceil(fx))):
                    for iy in (int(np.floor(fy)), int(np.ceil(fy))):
                        if not free[ix, iy]:
                            ok = False
            if not ok:
                continue
            nd = d + cell * np.sqrt(dx * dx + dy * dy)
            if nd < dist[nx, ny]:
                dist[nx, ny] = nd
                heapq.heappush(heap, (nd, nx, ny))
    return dist


@numba.njit(cache=True)
def _in_sight(points: np.ndarray, goals: np.ndarray, radius: np.ndarray, segs: np.ndarray) -> np.ndarray:
    """(P,) whether each disc reaches its goal in a straight line clear of every segment (M, 4).

    Discs: `radius` (P,) at points (P, 2), goals (P, 2).
    """
    out = np.ones(points.shape[0], dtype=np.bool_)
    for p in range(points.shape[0]):
        for s in range(segs.shape[0]):
            if segment_distance(points[p, 0], points[p, 1], goals[p, 0], goals[p, 1],
                                segs[s, 0], segs[s, 1], segs[s, 2], segs[s, 3]) < radius[p]:
                out[p] = False
                break
    return out


@numba.njit(cache=True)
def _nearest_edge(points: np.ndarray, segs: np.ndarray) -> np.ndarray:
    """(P,) distance from each point (P, 2) to the nearest segment (M, 4)."""
    out = np.full(points.shape[0], np.inf)
    for p in range(points.shape[0]):
        for s in range(segs.shape[0]):
            out[p] = min(out[p], _point_segment(points[p, 0], points[p, 1], segs[s, 0], segs[s, 1],
                                                segs[s, 2], segs[s, 3]))
    return out


def free_space(polygons: tuple[np.ndarray, ...], radius: float) -> FreeSpace:
    """The nodes a disc of `radius` may stand on among `polygons` (their box padded by `PAD`).

    Free: `clearance` (the obstacles' own rule, inside a polygon negative) of at least `MARGIN`.
    """
    shape = footprint(list(polygons))
    points = np.concatenate(polygons)
    lo, hi = points.min(0) - PAD, points.max(0) + PAD
    size = np.ceil((hi - lo) / CELL).astype(int) + 1
    nodes = (lo + np.stack(np.meshgrid(np.arange(size[0]), np.arange(size[1]), indexing="ij"), -1) * CELL)
    gap = _nearest_edge(nodes.reshape(-1, 2), shape.segments).reshape(size[0], size[1]) - radius
    return FreeSpace(lo, (gap >= MARGIN) & ~inside_polygons(nodes, shape), float(radius), shape.segments)


def build_field(space: FreeSpace, goal: np.ndarray) -> RouteField:
    """The route field to `goal` through `space`.

    Every free node in plain sight of the goal starts at its straight distance (exact there, and a goal off
    the grid is reached straight from its edge); Dijkstra carries the rest round the obstacles.
    """
    width, height = space.free.shape
    nodes = (space.origin + np.stack(np.meshgrid(np.arange(width), np.arange(height), indexing="ij"), -1)
             * CELL).reshape(-1, 2)
    seed = np.full(width * height, np.inf)
    candidates = np.flatnonzero(space.free)
    goals = np.broadcast_to(goal, (len(candidates), 2))
    seen = _in_sight(nodes[candidates], np.ascontiguousarray(goals),
                     np.full(len(candidates), space.radius + MARGIN), space.segments)
    seed[candidates[seen]] = np.linalg.norm(nodes[candidates[seen]] - goal, axis=-1)
    if not seen.any():  # a goal walled in: its nearest node roots the field
        nearest = np.argmin(np.linalg.norm(nodes - goal, axis=-1))
        seed[nearest] = float(np.linalg.norm(nodes[nearest] - goal))
    distance = _dijkstra(space.free, seed.reshape(width, height), _MOVES, CELL)
    return RouteField(space, distance.astype(np.float32), np.asarray(goal, dtype=np.float64))


def field_distance(field: RouteField, points: np.ndarray) -> np.ndarray:
    """(P,) the field at points (P, 2): bilinear over the cell's reachable corners; inf with none.

    A point beyond the grid: the straight way to the edge node in its sight that gives the shortest total.
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    origin, grid = field.space.origin, field.distance
    value = _grid_values(grid, float(origin[0]), float(origin[1]), points)
    far = np.isnan(value)
    if far.any():  # beyond the grid (no obstacle there): straight to the best node of its edge
        width, height = grid.shape
        edge = np.zeros((width, height), dtype=bool)
        edge[[0, -1], :] = edge[:, [0, -1]] = True
        edge &= np.isfinite(grid)
        index = np.argwhere(edge)
        nodes = origin + index * CELL
        through = np.linalg.norm(points[far, None] - nodes, axis=-1) + grid[edge].astype(np.float64)
        for row, point in enumerate(points[far]):  # only edge nodes the point sees
            seen = _in_sight(np.ascontiguousarray(np.broadcast_to(point, nodes.shape)), nodes,
                             np.full(len(nodes), field.space.radius + MARGIN), field.space.segments)
            through[row, ~seen] = np.inf
        value[far] = through.min(-1) if len(index) else np.inf
    return value


@numba.njit(cache=True)
def _grid_value(grid: np.ndarray, ox: float, oy: float, x: float, y: float) -> float:
    """`field_distance` at one point inside the grid (nan outside it)."""
    width, height = grid.shape
    rx, ry = (x - ox) / CELL, (y - oy) / CELL
    if rx < 0 or ry < 0 or rx > width - 1 or ry > height - 1:
        return np.nan
    ix, iy = min(int(np.floor(rx)), width - 2), min(int(np.floor(ry)), height - 2)
    fx, fy = min(max(rx - ix, 0.0), 1.0), min(max(ry - iy, 0.0), 1.0)
    total, value = 0.0, 0.0
    for cx, cy, weight in ((ix, iy, (1 - fx) * (1 - fy)), (ix + 1, iy, fx * (1 - fy)),
                           (ix, iy + 1, (1 - fx) * fy), (ix + 1, iy + 1, fx * fy)):
        corner = np.float64(grid[cx, cy])
        if np.isfinite(corner):
            total += weight + 1e-9
            value += corner * (weight + 1e-9)
    return value / total if total > 0 else np.inf


@numba.njit(cache=True)
def _grid_values(grid: np.ndarray, ox: float, oy: float, points: np.ndarray) -> np.ndarray:
    """(P,) `_grid_value` at each point (P, 2)."""
    out = np.empty(points.shape[0])
    for p in range(points.shape[0]):
        out[p] = _grid_value(grid, ox, oy, points[p, 0], points[p, 1])
    return out


@numba.njit(cache=True)
def _heading(centre: float, around: np.ndarray) -> tuple[bool, float, float]:
    """Whether the field leads anywhere from a point, the angle of its way down, and the point's distance.

    `centre`: the field at the point; `around` (HEADINGS,): at the ring `2 * CELL` away. The lowest of the
    ring, refined by a parabola through it and its neighbours (a tie goes to the first). A point the field
    does not reach (a disc closer to a wall than `MARGIN`, where no node is free) but whose ring does:
    the way is out to the ring's lowest point, and the distance that point's plus the ring's radius (the
    straight line to the goal from there would run through the wall).
    """
    count = around.shape[0]
    best = 0
    for k in range(count):
        if around[k] < around[best]:
            best = k
    low, mid, high = around[best - 1], around[best], around[(best + 1) % count]
    shift = 0.0
    curvature = low - 2 * mid + high
    if np.isfinite(curvature) and curvature > 0:
        shift = min(max(0.5 * (low - high) / curvature, -0.5), 0.5)
    distance = centre if np.isfinite(centre) else mid + 2 * CELL
    return np.isfinite(mid), (best + shift) * (2 * np.pi / count), distance


@numba.njit(cache=True)
def _descend(grid: np.ndarray, ox: float, oy: float, points: np.ndarray, ring: np.ndarray) -> np.ndarray:
    """(P, 4) distance, direction x, y, and 1 where found (0: off every route, nan: beyond the grid)."""
    out = np.zeros((points.shape[0], 4))
    around = np.empty(ring.shape[0])
    for p in range(points.shape[0]):
        x, y = points[p, 0], points[p, 1]
        centre = _grid_value(grid, ox, oy, x, y)
        for k in range(ring.shape[0]):
            around[k] = _grid_value(grid, ox, oy, x + ring[k, 0], y + ring[k, 1])
        if np.isnan(centre) or np.isnan(around).any():
            out[p, 3] = np.nan
            continue
        found, angle, distance = _heading(centre, around)
        if found:
            out[p, 0], out[p, 1], out[p, 2], out[p, 3] = distance, np.cos(angle), np.sin(angle), 1.0
    return out


def route(field: RouteField, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distances (P,) to the goal along the route from points (P, 2) and unit directions (P, 2) to start along it.

    The direction of steepest descent among `HEADINGS` ones `2 * CELL` away, refined by a parabola through
    the best and its neighbours (a tie, as straight behind a pillar, goes to the first: one side, never into
    it); from a point by a wall that no free node reaches, out to the ring's lowest point; off every route
    (no reachable node within the ring), the straight distance and direction. Compiled for points
    well inside the grid; the rest through `field_distance`'s edge rule.
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    offset = field.goal - points
    straight = np.linalg.norm(offset, axis=-1)
    toward = offset / np.maximum(straight, 1e-12)[:, None]
    angles = np.arange(HEADINGS) * (2 * np.pi / HEADINGS)
    ring = 2 * CELL * np.stack([np.cos(angles), np.sin(angles)], -1)
    found = _descend(field.distance, float(field.space.origin[0]), float(field.space.origin[1]), points, ring)
    distance = np.where(found[:, 3] == 1, found[:, 0], straight)
    direction = np.where((found[:, 3] == 1)[:, None], found[:, 1:3], toward)
    beyond = np.isnan(found[:, 3])
    for p in np.flatnonzero(beyond):  # near or past the grid's edge: the same rule on `field_distance`
        centre = field_distance(field, points[p][None])[0]
        found, angle, along = _heading(centre, field_distance(field, points[p] + ring))
        if found:
            distance[p], direction[p] = along, (np.cos(angle), np.sin(angle))
    return distance, direction


ROUTE_VERSION = 2
"""The route rule's version, in the ceiling cache's keys of scenes with obstacles (their people walk routes).
2: a disc closer to a wall than the free nodes is routed out to them (1 sent it straight at the goal)."""

_SPACES: OrderedDict[bytes, FreeSpace] = OrderedDict()
_FIELDS: OrderedDict[bytes, RouteField] = OrderedDict()
_SEGMENTS: OrderedDict[bytes, np.ndarray] = OrderedDict()


def _remember(cache: OrderedDict, key: bytes, limit: int, make: Callable[[], T]) -> T:
    """`cache[key]`, made by `make()` the first time; the least recently used entry goes beyond `limit`."""
    value = cache.get(key)
    if value is None:
        value = cache[key] = make()
        if len(cache) > limit:
            cache.popitem(last=False)
    else:
        cache.move_to_end(key)
    return value


def _space_key(vertices: np.ndarray, following: np.ndarray, radius: float) -> bytes:
    return b"".join([np.ascontiguousarray(vertices, dtype=np.float64).tobytes(),
                     np.ascontiguousarray(following, dtype=np.int64).tobytes(), np.float64(radius).tobytes()])


def _routes(positions: np.ndarray, goals: np.ndarray, radius: np.ndarray, vertices: np.ndarray,
            following: np.ndarray, skip: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Route distance (B, Q), direction (B, Q, 2) and `seen` (B, Q): the goal in plain sight (or skipped).

    Where `seen`, the straight distance and direction; elsewhere the field's, one `route` call per field.
    """
    offset = goals - positions
    distance = np.linalg.norm(offset, axis=-1)
    direction = offset / np.maximum(distance, 1e-12)[..., None]
    seen = np.ones(positions.shape[:2], dtype=bool)
    for b in range(positions.shape[0]):
        if not (following[b] >= 0).any():
            continue
        seen[b] = _in_sight(np.ascontiguousarray(positions[b], dtype=np.float64), np.ascontiguousarray(goals[b]),
                            np.ascontiguousarray(radius[b] + MARGIN, dtype=np.float64),
                            _segments(vertices[b], following[b]))
        if skip is not None:
            seen[b] |= skip[b]
        queries: dict[bytes, list[int]] = {}  # by field: the robot's candidates share one, people have one each
        for q in np.flatnonzero(~seen[b]):
            goal = np.asarray(goals[b, q], np.float64)
            queries.setdefault(np.float64(radius[b, q]).tobytes() + goal.tobytes(), []).append(q)
        for same in queries.values():
            field = _field(vertices[b], following[b], float(radius[b, same[0]]),
                           np.asarray(goals[b, same[0]], np.float64))
            distance[b, same], direction[b, same] = route(field, positions[b, same])
    return distance, direction, seen


def steering_goals(positions: np.ndarray, goals: np.ndarray, radius: np.ndarray, vertices: np.ndarray,
                   following: np.ndarray, skip: np.ndarray | None = None) -> np.ndarray:
    """(B, Q, 2) points to aim at from positions (B, Q, 2): the route's distance away, along the route.

    `goals` (B, 2) for one goal per env (the robot and its candidates) or (B, Q, 2) one per query (the
    people); `radius` (B,) or (B, Q); packed obstacles `vertices` (B, V, 2) / `following` (B, V); `skip`
    (B, Q) queries to leave alone (padding). An env with no obstacle, and a query with a clear line to its
    goal, gets the goal itself, bit for bit.
    """
    goals = np.broadcast_to(goals[:, None] if goals.ndim == 2 else goals, positions.shape)
    radius = np.broadcast_to(radius[:, None] if np.ndim(radius) == 1 else radius, positions.shape[:2])
    distance, direction, seen = _routes(positions, goals, radius, vertices, following, skip)
    return np.where(seen[..., None], goals, positions + distance[..., None] * direction)


def steered_rows(robot: np.ndarray, vertices: np.ndarray, following: np.ndarray) -> np.ndarray:
    """Robot full states (B, Q, 9) (`ROBOT_FIELDS`: goal in columns 5-6) with the goal columns on the route.

    Each env's Q states share the env's goal and radius (its first row's); the same array where no env has
    obstacles.
    """
    if vertices.shape[1] == 0:
        return robot
    out = robot.copy()
    out[..., 5:7] = steering_goals(robot[..., 0:2], robot[:, 0, 5:7], robot[:, 0, 4], vertices, following)
    return out


def route_distances(positions: np.ndarray, goals: np.ndarray, radius: np.ndarray, vertices: np.ndarray,
                    following: np.ndarray) -> np.ndarray:
    """(B, Q) distances to the goal (B, 2) along the route from positions (B, Q, 2); straight where in sight.

    `radius` (B,) and the packed obstacles as for `steering_goals`: the steering goals' distance.
    """
    goals = np.broadcast_to(goals[:, None], positions.shape)
    radius = np.broadcast_to(np.asarray(radius)[:, None], positions.shape[:2])
    return _routes(positions, goals, radius, vertices, following, None)[0]


def _segments(vertices: np.ndarray, following: np.ndarray) -> np.ndarray:
    """The (M, 4) edges of one env's packed obstacles, from a cache (asked every step)."""
    key = _space_key(vertices, following, 0.0)
    return _remember(_SEGMENTS, key, 64, lambda: footprint(list(unpack(vertices, following))).segments)


def _field(vertices: np.ndarray, following: np.ndarray, radius: float, goal: np.ndarray) -> RouteField:
    """The route field of one env's obstacles, one radius and one goal, from the caches."""
    key = _space_key(vertices, following, radius)
    space = _remember(_SPACES, key, 32, lambda: free_space(unpack(vertices, following), radius))
    return _remember(_FIELDS, key + goal.tobytes(), CACHE_SIZE, lambda: build_field(space, goal))


__all__ = ["ROUTE_VERSION", "FreeSpace", "RouteField", "build_field", "field_distance", "free_space", "route",
           "route_distances", "steered_rows", "steering_goals"]
