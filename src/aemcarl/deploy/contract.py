"""The robot-side input contract, light enough for a command line to import: limits and the crowd bound.

Tracked people and the robot's state come from a metre-based tracker and odometry; the limits below
catch centimetres, millimetres and sign errors with a one-line error instead of a silent plan.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aemcarl.errors import ConfigError

MAX_RADIUS = 3.0
"""Largest plausible radius (m): a larger one is almost surely centimetres or millimetres."""
MAX_SPEED = 10.0
"""Largest plausible speed (m/s)."""
MAX_COORDINATE = 1.0e4
"""Largest plausible coordinate (m) of an odometry or tracking frame."""
HUMAN_FIELDS = ("px", "py", "vx", "vy", "radius")
ROBOT_FIELDS = ("px", "py", "vx", "vy", "radius", "gx", "gy", "v_pref", "theta")
ROBOT_CONTRACT = f"a RobotState or 9 numbers ({', '.join(ROBOT_FIELDS)})"
HUMANS_CONTRACT = f"an (N, 5) array of numbers ({', '.join(HUMAN_FIELDS)} per person)"


@dataclass(frozen=True)
class CrowdLimit:
    """Which tracked people reach the network: the `max_people` nearest within `view_radius` metres.

    A decision costs time linear in the people it scores (AEMCARL: ~1 ms per person on one core),
    so a robot in a station concourse needs a bound to keep its control period. People are ranked
    by centre distance from the robot; None leaves that bound off.
    """

    max_people: int | None = None
    view_radius: float | None = None

    def __post_init__(self) -> None:
        if self.max_people is not None and not (isinstance(self.max_people, int) and self.max_people >= 1):
            raise ConfigError(f"max_people must be an integer >= 1 or None, got {self.max_people!r}")
        if self.view_radius is not None and not (math.isfinite(self.view_radius) and self.view_radius > 0):
            raise ConfigError(f"view_radius must be > 0 m or None, got {self.view_radius!r}")

    def select(self, position: np.ndarray, humans: np.ndarray) -> np.ndarray:
        """(M, 5) the people within `view_radius` of `position` (2,), the `max_people` nearest, nearest first."""
        if self.max_people is None and self.view_radius is None:
            return humans
        distance = np.hypot(humans[:, 0] - position[0], humans[:, 1] - position[1])
        order = np.argsort(distance, kind="stable")
        if self.view_radius is not None:
            order = order[distance[order] <= self.view_radius]
        return humans[order[: self.max_people]]


NO_LIMIT = CrowdLimit()
"""Every person given reaches the network (the Navigator's default)."""
DEFAULT_MAX_PEOPLE = 30
"""People that reach the network in `aemcarl ros2` by default: the densest crowd the shipped models train on
(measured here: AEMCARL decides on 30 people in ~35 ms on one core, on 300 in ~400 ms, twice its 0.2 s period)."""
DEFAULT_VIEW_RADIUS = 10.0
"""Metres around the robot within which tracked people reach the network in `aemcarl ros2` by default."""


def load_obstacles(path: str | Path) -> np.ndarray:
    """(M, 4) static obstacle segments x0, y0, x1, y1 (m) from a JSON or YAML file; a one-line error otherwise.

    JSON: a list of segments, or `{"segments": [...]}`. YAML: the same, as a flow list or one `- [x0, y0,
    x1, y1]` line per segment (optionally under `segments:`; `#` comments). Coordinates are in the frame
    of the odometry and the people.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(f"--obstacles {str(path)!r}: cannot read it ({exc.strerror})") from None
    if path.suffix.lower() not in (".json", ".yaml", ".yml"):
        raise ConfigError(f"--obstacles {str(path)!r}: expected a .json, .yaml or .yml file of segments")
    data: object
    try:
        data = json.loads(text)
    except json.JSONDecodeError:
        if path.suffix.lower() == ".json":
            raise ConfigError(f"--obstacles {str(path)!r}: not valid JSON") from None
        data = _yaml_segments(text, path)
    if isinstance(data, dict):
        data = data.get("segments")
    try:
        array = np.asarray(data, dtype=np.float64).reshape(-1, 4) if data else np.zeros((0, 4))
    except (TypeError, ValueError):
        raise ConfigError(f"--obstacles {str(path)!r}: expected a list of [x0, y0, x1, y1] segments") from None
    if not np.isfinite(array).all():
        raise ConfigError(f"--obstacles {str(path)!r}: segments must be finite numbers")
    if np.all(array[:, :2] == array[:, 2:], axis=1).any():
        raise ConfigError(f"--obstacles {str(path)!r}: a segment's two end points are the same")
    return array


def _yaml_segments(text: str, path: Path) -> list:
    """The segments of the small YAML this accepts: `- [x0, y0, x1, y1]` lines, optionally under `segments:`."""
    rows = []
    for number, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line or line == "segments:":
            continue
        if line.startswith("segments:"):
            line = line[len("segments:"):].strip()
        if line.startswith("- "):
            line = line[2:].strip()
        try:
            value = json.loads(line)
        except json.JSONDecodeError:
            raise ConfigError(f"--obstacles {str(path)!r} line {number}: expected - [x0, y0, x1, y1], "
                              f"got {raw.strip()!r}") from None
        rows.extend(value if value and isinstance(value[0], list) else [value])
    return rows
