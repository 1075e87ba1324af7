"""The robot-side input contract, light enough for a command line to import: limits and the crowd bound.

Tracked people and the robot's state come from a metre-based tracker and odometry; the limits below
catch centimetres, millimetres and sign errors with a one-line error instead of a silent plan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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
