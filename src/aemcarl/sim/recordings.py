"""Real pedestrian recordings (ETH/UCY `obsmat.txt`) and the seeded robot-crossing episodes cut from them.

Columns: frame, id, x, z, y, vx, vz, vy (m, m/s; z unused). Annotations are 0.4 s apart; the
frame stride between annotations is read off the file. Replayed pedestrians are interpolated
linearly to the simulation step and do not react to the robot.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from aemcarl.errors import ScenarioError
from aemcarl.sim.config import SimConfig
from aemcarl.sim.scenarios import Case

SHIPPED_RECORDINGS = ("eth_univ", "ucy_zara01")
ANNOTATION_INTERVAL = 0.4
"""Seconds between two annotations in the ETH/UCY files."""


@dataclass(frozen=True)
class Recording:
    """Tracks of one scene: per pedestrian, annotation times (s) and positions (m)."""

    name: str
    tracks: dict[int, tuple[np.ndarray, np.ndarray]]  # id -> (times (T,), positions (T, 2))
    duration: float
    area_low: np.ndarray  # (2,) lower corner of the walkable area (5th percentile of positions)
    area_high: np.ndarray  # (2,) upper corner (95th percentile)

    def positions_at(self, ids: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities and absence (True = not in the scene) of pedestrians `ids` at time t."""
        pos = np.zeros((len(ids), 2))
        vel = np.zeros((len(ids), 2))
        absent = np.ones(len(ids), dtype=bool)
        for k, pid in enumerate(ids):
            times, xy = self.tracks[int(pid)]
            if times[0] <= t <= times[-1] and len(times) > 1:
                j = int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2))
                w = (t - times[j]) / (times[j + 1] - times[j])
                pos[k] = xy[j] + w * (xy[j + 1] - xy[j])
                vel[k] = (xy[j + 1] - xy[j]) / (times[j + 1] - times[j])
                absent[k] = False
        return pos, vel, absent


def recording_path(name_or_path: str) -> Path:
    """Path of a shipped recording name or of a user file; a missing file is a ScenarioError."""
    if name_or_path in SHIPPED_RECORDINGS:
        return Path(str(resources.files("aemcarl") / "data" / "pedestrians" / name_or_path / "obsmat.txt"))
    path = Path(name_or_path)
    if path.is_dir():
        path = path / "obsmat.txt"
    if not path.is_file():
        raise ScenarioError(
            f"recording {name_or_path!r} not found: give a shipped name ({', '.join(SHIPPED_RECORDINGS)}) "
            "or the path of an ETH/UCY obsmat.txt"
        )
    return path


def parse_obsmat(path: Path) -> np.ndarray:
    """(rows, 8) numbers of an obsmat file; a malformed line is a ScenarioError naming it."""
    rows = []
    with open(path) as handle:
        for number, line in enumerate(handle, start=1):
            if not line.strip():
                continue
            fields = line.split()
            try:
                values = [float(v) for v in fields]
            except ValueError:
                raise ScenarioError(f"{path}:{number}: not a number in {line.strip()!r}") from None
            if len(values) != 8:
                raise ScenarioError(
                    f"{path}:{number}: expected 8 columns (frame id x z y vx vz vy), got {len(values)}"
                )
            if not np.all(np.isfinite(values)):
                raise ScenarioError(f"{path}:{number}: non-finite value in {line.strip()!r}")
            rows.append(values)
    if not rows:
        raise ScenarioError(f"{path}: no annotations in the file")
    return np.asarray(rows)


@functools.lru_cache(maxsize=8)
def load_recording(name_or_path: str) -> Recording:
    """Load and index a recording (cached per name or path)."""
    path = recording_path(name_or_path)
    data = parse_obsmat(path)
    frames, ids, xy = data[:, 0], data[:, 1].astype(int), data[:, [2, 4]]
    strides = []
    for pid in np.unique(ids):
        diffs = np.diff(np.sort(frames[ids == pid]))
        strides.extend(diffs[diffs > 0].tolist())
    if not strides:
        raise ScenarioError(f"{path}: no pedestrian has two annotations; nothing to replay")
    values, counts = np.unique(strides, return_counts=True)
    stride = values[np.argmax(counts)]
    t = (frames - frames.min()) / stride * ANNOTATION_INTERVAL
    tracks = {}
    for pid in np.unique(ids):
        sel = np.flatnonzero(ids == pid)
        order = sel[np.argsort(t[sel])]
        tracks[int(pid)] = (t[order], xy[order])
    low, high = np.percentile(xy, 5, axis=0), np.percentile(xy, 95, axis=0)
    name = name_or_path if name_or_path in SHIPPED_RECORDINGS else path.stem
    return Recording(name, tracks, float(t.max()), low, high)


START_TRIES = 100
"""Start times drawn for a replay episode before its robot start counts as always crowded."""


def _clear_of_pedestrians(rec: Recording, point: np.ndarray, t: float, clearance: float) -> bool:
    """Whether no pedestrian present at time `t` is within `clearance` of `point`."""
    for times, xy in rec.tracks.values():
        if len(times) > 1 and times[0] <= t <= times[-1]:
            x, y = np.interp(t, times, xy[:, 0]), np.interp(t, times, xy[:, 1])
            if np.hypot(x - point[0], y - point[1]) < clearance:
                return False
    return True


def sample_replay_case(seed: int, cfg: SimConfig) -> Case:
    """A seeded crossing of the recorded scene: start and goal 8-12 m apart, on opposite sides of it.

    The robot's start and goal lie inside the walkable area (5th-95th percentile box of all
    recorded positions) on a random line through it; the episode starts at a random time at which
    nobody stands within robot + human radius + discomfort distance of the robot's start (redrawn
    otherwise), and its humans are every pedestrian present at some moment of the episode window.
    """
    rec = load_recording(cfg.recording)  # type: ignore[arg-type]
    rng = np.random.RandomState(seed)
    center = (rec.area_low + rec.area_high) / 2
    for _ in range(10000):
        length = rng.uniform(8.0, 12.0)
        angle = rng.uniform(0, 2 * np.pi)
        shift = (rng.random_sample(2) - 0.5) * (rec.area_high - rec.area_low) * 0.3
        half = 0.5 * length * np.array([np.cos(angle), np.sin(angle)])
        start, goal = center + shift - half, center + shift + half
        inside = np.all((start >= rec.area_low) & (start <= rec.area_high)) and np.all(
            (goal >= rec.area_low) & (goal <= rec.area_high)
        )
        if inside:
            break
    else:
        raise ScenarioError(f"recording {rec.name!r}: its walkable area is too small for an 8-12 m crossing")
    window = cfg.time_limit
    clearance = cfg.robot_radius + cfg.human_radius + cfg.reward.discomfort_dist
    for _ in range(START_TRIES):  # the first draw almost always; redrawn while someone stands on the start
        start_time = float(rng.uniform(0, max(rec.duration - window, 0.0)))
        if _clear_of_pedestrians(rec, start, start_time, clearance):
            break
    else:
        raise ScenarioError(f"recording {rec.name!r}: the robot's start {start.round(2).tolist()} is crowded at "
                            f"every start time drawn (seed {seed})")
    ids = np.array(
        [pid for pid, (times, _) in rec.tracks.items()
         if len(times) > 1 and times[0] <= start_time + window and times[-1] >= start_time],
        dtype=int,
    )
    robot = np.array([start[0], start[1], goal[0], goal[1], cfg.robot_radius, cfg.robot_v_pref])
    humans = np.zeros((len(ids), 6))
    for k, pid in enumerate(ids):
        _, xy = rec.tracks[int(pid)]
        humans[k] = [*xy[0], *xy[-1], cfg.human_radius, cfg.human_v_pref]
    return Case(robot=robot, humans=humans, start_time=start_time, human_ids=ids)
