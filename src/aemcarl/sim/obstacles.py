"""Static obstacles: polygons and walls, as a case holds them and as every consumer reads them.

An obstacle is a polygon of V >= 2 vertices (x, y) in metres. V = 2 is a wall: a line segment,
solid from both sides. V >= 3 is a closed polygon whose vertices run counter-clockwise (RVO2's
convention: its inside is to the left of each edge); `polygon` turns a clockwise one around.

In a `CrowdState` the obstacles of each env are packed into padded vertex arrays:
`obstacle_vertices` (B, V, 2) and `obstacle_next` (B, V), the index of the vertex that ends the
edge starting at each vertex (-1 = padding). A wall's two vertices point at each other, so its
segment appears twice (A->B, B->A); distances do not care. With no obstacles V = 0 and every loop
over them is empty: the CrowdNav protocol runs the arithmetic it always ran.

`rvo_obstacles` preprocesses one env's polygons as RVO2's `addObstacle` + `processObstacles` do
(in float32, the same operations): the edge list, convexity, and the obstacle k-d tree whose
splits add vertices. The compiled ORCA (`humans.orca_numba`) queries that tree exactly as
RVO2's `KdTree::queryObstacleTreeRecursive` does.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numba
import numpy as np

from aemcarl.errors import ConfigError
from aemcarl.sim.kernels import closest_on_segment

RVO_EPSILON = np.float32(1e-5)


def polygon(vertices: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
    """(V, 2) float64 vertices of one obstacle, counter-clockwise; a clear error for anything else."""
    array = np.asarray(vertices, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != 2 or len(array) < 2:
        raise ConfigError(f"an obstacle is a list of >= 2 (x, y) vertices, got shape {array.shape}")
    if not np.isfinite(array).all():
        raise ConfigError("obstacle vertices must be finite numbers")
    if len(array) >= 3 and signed_area(array) < 0:
        array = array[::-1].copy()
    if len(array) == 2 and np.array_equal(array[0], array[1]):
        raise ConfigError(f"a wall needs two distinct end points, got {array.tolist()}")
    return array


def signed_area(vertices: np.ndarray) -> float:
    """Shoelace area of a closed polygon: > 0 when its vertices run counter-clockwise."""
    x, y = vertices[:, 0], vertices[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def box(cx: float, cy: float, width: float, height: float) -> np.ndarray:
    """An axis-aligned rectangle centred at (cx, cy), counter-clockwise."""
    w, h = width / 2, height / 2
    return np.array([[cx - w, cy - h], [cx + w, cy - h], [cx + w, cy + h], [cx - w, cy + h]])


def wall(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    """A wall: the segment from (x0, y0) to (x1, y1)."""
    return np.array([[x0, y0], [x1, y1]], dtype=np.float64)


def vertex_count(polygons: Sequence[np.ndarray]) -> int:
    """Vertices of a set of obstacles (the slots they take in a state)."""
    return sum(len(p) for p in polygons)


def pack(polygons: Sequence[np.ndarray], slots: int) -> tuple[np.ndarray, np.ndarray]:
    """One env's obstacles as (slots, 2) vertices and (slots,) next-vertex indices, -1 where padding."""
    vertices = np.zeros((slots, 2))
    following = np.full(slots, -1, dtype=np.int64)
    start = 0
    for poly in polygons:
        n = len(poly)
        vertices[start:start + n] = poly
        following[start:start + n] = start + (np.arange(n) + 1) % n
        start += n
    return vertices, following


def unpack(vertices: np.ndarray, following: np.ndarray) -> tuple[np.ndarray, ...]:
    """The polygons of one env back from its packed (V, 2) vertices and (V,) next indices."""
    polygons, seen = [], np.zeros(len(following), dtype=bool)
    for start in range(len(following)):
        if following[start] < 0 or seen[start]:
            continue
        ring, v = [], start
        while not seen[v]:
            seen[v] = True
            ring.append(vertices[v])
            v = int(following[v])
        polygons.append(np.array(ring))
    return tuple(polygons)


def segments(vertices: np.ndarray, following: np.ndarray) -> np.ndarray:
    """(M, 4) segments x0, y0, x1, y1 of one env's packed obstacles (each wall once)."""
    rows = []
    for v in range(len(following)):
        n = int(following[v])
        if n < 0 or (following[n] == v and n < v):  # a wall's reverse edge
            continue
        rows.append([*vertices[v], *vertices[n]])
    return np.array(rows, dtype=np.float64).reshape(-1, 4)


def point_segment_distance(points: np.ndarray, segs: np.ndarray) -> np.ndarray:
    """(..., M) distances from points (..., 2) to segments (M, 4)."""
    a, b = segs[:, 0:2], segs[:, 2:4]
    ab = b - a
    length_sq = np.maximum((ab * ab).sum(-1), 1e-18)
    rel = points[..., None, :] - a
    t = np.clip((rel * ab).sum(-1) / length_sq, 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.linalg.norm(points[..., None, :] - closest, axis=-1)


class Footprint(NamedTuple):
    """A set of obstacles as arrays, for many distance and inside queries (a scene's placement)."""

    segments: np.ndarray  # (M, 4) every edge, each wall once
    edges: np.ndarray  # (E, 4) the edges of the closed polygons
    owner: np.ndarray  # (E, P) one-hot: which closed polygon each edge bounds


def footprint(polygons: Sequence[np.ndarray]) -> Footprint:
    """The arrays of `polygons` that `clearance` and `inside_polygons` read."""
    segs = [segments(*pack([p], len(p))) for p in polygons]
    closed = [p for p in polygons if len(p) >= 3]
    edges = [np.concatenate([p, np.roll(p, -1, axis=0)], axis=1) for p in closed]
    owner = np.zeros((sum(len(p) for p in closed), len(closed)))
    start = 0
    for k, p in enumerate(closed):
        owner[start:start + len(p), k] = 1.0
        start += len(p)
    return Footprint(np.concatenate(segs) if segs else np.zeros((0, 4)),
                     np.concatenate(edges) if edges else np.zeros((0, 4)), owner)


def _as_footprint(obstacles: Sequence[np.ndarray] | Footprint) -> Footprint:
    return obstacles if isinstance(obstacles, Footprint) else footprint(obstacles)


def inside_polygons(points: np.ndarray, obstacles: Sequence[np.ndarray] | Footprint) -> np.ndarray:
    """(...,) whether points (..., 2) lie inside any closed polygon (walls have no inside): crossing numbers."""
    shape = _as_footprint(obstacles)
    if len(shape.edges) == 0:
        return np.zeros(points.shape[:-1], dtype=bool)
    x, y = points[..., 0, None], points[..., 1, None]
    x0, y0, x1, y1 = shape.edges.T
    straddles = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    crossings = (straddles & (x < x_at)).astype(np.float64) @ shape.owner  # (..., P)
    return (crossings % 2 == 1).any(-1)


def clearance(points: np.ndarray, radius: np.ndarray | float,
              obstacles: Sequence[np.ndarray] | Footprint) -> np.ndarray:
    """(...,) free space between discs at points (..., 2) and the nearest obstacle (< 0: overlapping)."""
    shape = _as_footprint(obstacles)
    if len(shape.segments) == 0:
        return np.full(points.shape[:-1], np.inf)
    gap = point_segment_distance(points, shape.segments).min(-1) - radius
    return np.where(inside_polygons(points, shape), -np.abs(gap) - 2 * np.asarray(radius), gap)


# ---------------------------------------------------------------- RVO2's preprocessing
class RvoObstacles(NamedTuple):
    """One env's obstacles as RVO2 holds them after `processObstacles` (float32, split edges appended).

    Vertex i starts the edge i -> next[i]; `tree` rows are (vertex, left child, right child) with -1
    for none, row 0 the root (absent when there are no obstacles).
    """

    point: np.ndarray  # (V, 2) float32
    direction: np.ndarray  # (V, 2) float32, unit direction of the edge from vertex i
    next: np.ndarray  # (V,) int64
    previous: np.ndarray  # (V,) int64
    convex: np.ndarray  # (V,) bool
    tree: np.ndarray  # (T, 3) int64


def _left_of(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.float32:
    """RVO2's leftOf(a, b, c) = det(a - c, b - a), in float32."""
    u, v = a - c, b - a
    return u[0] * v[1] - u[1] * v[0]


def _det(u: np.ndarray, v: np.ndarray) -> np.float32:
    return u[0] * v[1] - u[1] * v[0]


def _normalize(v: np.ndarray) -> np.ndarray:
    length = np.sqrt(v[0] * v[0] + v[1] * v[1])
    inv = np.float32(1.0) / length
    return np.array([v[0] * inv, v[1] * inv], dtype=np.float32)


def rvo_obstacles(polygons: Sequence[np.ndarray]) -> RvoObstacles:
    """`RVOSimulator::addObstacle` for each polygon in order, then `KdTree::buildObstacleTree`."""
    point: list[np.ndarray] = []
    direction: list[np.ndarray] = []
    following: list[int] = []
    previous: list[int] = []
    convex: list[bool] = []
    for poly in polygons:
        verts = [np.asarray(v, dtype=np.float32) for v in poly]
        first, n = len(point), len(verts)
        for i in range(n):
            point.append(verts[i])
            previous.append(first + (i - 1) % n)
            following.append(first + (i + 1) % n)
            direction.append(_normalize(verts[(i + 1) % n] - verts[i]))
            convex.append(True if n == 2 else bool(_left_of(verts[(i - 1) % n], verts[i], verts[(i + 1) % n]) >= 0))
    tree: list[list[int]] = []

    def build(items: list[int]) -> int:
        """buildObstacleTreeRecursive: the split minimising (max, min) of the sides; splits crossing edges."""
        if not items:
            return -1
        best, min_left, min_right = 0, len(items), len(items)
        for i, oi in enumerate(items):
            left = right = 0
            a, b = point[oi], point[following[oi]]
            for j, oj in enumerate(items):
                if i == j:
                    continue
                j1, j2 = _left_of(a, b, point[oj]), _left_of(a, b, point[following[oj]])
                if j1 >= -RVO_EPSILON and j2 >= -RVO_EPSILON:
                    left += 1
                elif j1 <= RVO_EPSILON and j2 <= RVO_EPSILON:
                    right += 1
                else:
                    left += 1
                    right += 1
                if (max(left, right), min(left, right)) >= (max(min_left, min_right), min(min_left, min_right)):
                    break
            if (max(left, right), min(left, right)) < (max(min_left, min_right), min(min_left, min_right)):
                min_left, min_right, best = left, right, i
        oi = items[best]
        a, b = point[oi], point[following[oi]]
        lefts, rights = [], []
        for j, oj in enumerate(items):
            if j == best:
                continue
            j2_index = following[oj]
            j1, j2 = _left_of(a, b, point[oj]), _left_of(a, b, point[j2_index])
            if j1 >= -RVO_EPSILON and j2 >= -RVO_EPSILON:
                lefts.append(oj)
            elif j1 <= RVO_EPSILON and j2 <= RVO_EPSILON:
                rights.append(oj)
            else:  # split edge oj where the line of edge oi crosses it
                t = _det(b - a, point[oj] - a) / _det(b - a, point[oj] - point[j2_index])
                split = point[oj] + t * (point[j2_index] - point[oj])
                new = len(point)
                point.append(split.astype(np.float32))
                direction.append(direction[oj])
                following.append(j2_index)
                previous.append(oj)
                convex.append(True)
                following[oj] = new
                previous[j2_index] = new
                if j1 > 0:
                    lefts.append(oj)
                    rights.append(new)
                else:
                    rights.append(oj)
                    lefts.append(new)
        row = len(tree)
        tree.append([oi, -1, -1])
        tree[row][1] = build(lefts)
        tree[row][2] = build(rights)
        return row

    build(list(range(len(point))))
    count = len(point)
    return RvoObstacles(
        np.array(point, dtype=np.float32).reshape(count, 2), np.array(direction, dtype=np.float32).reshape(count, 2),
        np.array(following, dtype=np.int64), np.array(previous, dtype=np.int64), np.array(convex, dtype=np.bool_),
        np.array(tree, dtype=np.int64).reshape(-1, 3))


def rvo_batch(tables: Sequence[RvoObstacles]) -> tuple[np.ndarray, ...]:
    """B envs' tables as one flat set: point, direction, next, previous, convex, tree, and each env's root row.

    Indices are offset into the flat arrays; an env without obstacles has root -1.
    """
    offsets_v = np.cumsum([0, *(len(t.point) for t in tables)])
    offsets_t = np.cumsum([0, *(len(t.tree) for t in tables)])
    point = np.concatenate([t.point for t in tables]) if tables else np.zeros((0, 2), np.float32)
    direction = np.concatenate([t.direction for t in tables]) if tables else np.zeros((0, 2), np.float32)
    following = np.concatenate([t.next + o for t, o in zip(tables, offsets_v, strict=False)]) if tables else \
        np.zeros(0, np.int64)
    previous = np.concatenate([t.previous + o for t, o in zip(tables, offsets_v, strict=False)]) if tables else \
        np.zeros(0, np.int64)
    convex = np.concatenate([t.convex for t in tables]) if tables else np.zeros(0, np.bool_)
    trees = []
    for t, ov, ot in zip(tables, offsets_v, offsets_t, strict=False):
        tree = t.tree.copy()
        tree[:, 0] += ov
        tree[:, 1:] = np.where(tree[:, 1:] >= 0, tree[:, 1:] + ot, -1)
        trees.append(tree)
    tree = np.concatenate(trees) if trees else np.zeros((0, 3), np.int64)
    roots = np.array([ot if len(t.tree) else -1 for t, ot in zip(tables, offsets_t, strict=False)], dtype=np.int64)
    return (point.reshape(-1, 2).astype(np.float32), direction.reshape(-1, 2).astype(np.float32), following,
            previous, convex, tree.reshape(-1, 3), roots)


# ---------------------------------------------------------------- what a network sees of them
OBSTACLE_TOKENS = 8
"""Obstacle points an obstacle-aware network reads: the nearest points of the nearest edges."""


@numba.njit(cache=True)
def _nearest_points(query, vertices, following, count):
    """Closest points (B, Q, count, 2) of the `count` nearest edges to each query, and where there is none.

    Each wall counts once; ties keep the edges' order.
    """
    batch, queries = query.shape[0], query.shape[1]
    points = np.zeros((batch, queries, count, 2))
    missing = np.ones((batch, queries, count), dtype=np.bool_)
    dist = np.empty(count)
    for b in range(batch):
        for q in range(queries):
            px, py = query[b, q, 0], query[b, q, 1]
            found = 0
            for v in range(following.shape[1]):
                n = following[b, v]
                if n < 0 or (following[b, n] == v and n < v):
                    continue
                cx, cy = closest_on_segment(px, py, vertices[b, v, 0], vertices[b, v, 1], vertices[b, n, 0],
                                            vertices[b, n, 1])
                d = np.sqrt((cx - px) ** 2 + (cy - py) ** 2)
                if found < count:
                    found += 1
                elif d >= dist[count - 1]:
                    continue
                i = found - 1
                while i > 0 and d < dist[i - 1]:  # insertion by distance, ties kept in edge order
                    dist[i] = dist[i - 1]
                    points[b, q, i] = points[b, q, i - 1]
                    i -= 1
                dist[i] = d
                points[b, q, i, 0], points[b, q, i, 1] = cx, cy
            missing[b, q, :found] = False
    return points, missing


def nearest_points(query: np.ndarray, vertices: np.ndarray, following: np.ndarray,
                   count: int = OBSTACLE_TOKENS) -> tuple[np.ndarray, np.ndarray]:
    """The closest points of the `count` nearest obstacle edges to each robot position, nearest first.

    Shape:
        query (B, Q, 2), vertices (B, V, 2), following (B, V) -> points (B, Q, count, 2), missing (B, Q, count).
    """
    return _nearest_points(np.ascontiguousarray(query, dtype=np.float64), vertices, following, count)
