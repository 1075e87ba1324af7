"""The discrete action space: stop plus speeds x headings, CrowdNav's ordering."""

from __future__ import annotations

import numpy as np


def action_speeds(v_pref: float = 1.0, speed_samples: int = 5) -> np.ndarray:
    """Exponentially spaced speeds (e^(i/S) - 1) / (e - 1) * v_pref, i = 1..S."""
    return np.array([(np.exp((i + 1) / speed_samples) - 1) / (np.e - 1) * v_pref for i in range(speed_samples)])


def action_rotations(kinematics: str = "holonomic", rotation_samples: int = 16) -> np.ndarray:
    """Absolute headings in [0, 2 pi) (holonomic) or relative turns in [-pi/4, pi/4] (unicycle)."""
    if kinematics == "holonomic":
        return np.linspace(0, 2 * np.pi, rotation_samples, endpoint=False)
    return np.linspace(-np.pi / 4, np.pi / 4, rotation_samples)


def action_table(
    kinematics: str = "holonomic", v_pref: float = 1.0, speed_samples: int = 5, rotation_samples: int = 16
) -> np.ndarray:
    """(1 + S * R, 2) actions: row 0 stops, row 1 + r * S + s is rotation r at speed s.

    Holonomic rows are velocities (vx, vy) in m/s; unicycle rows are (speed, turn) in m/s and rad.
    """
    speeds = action_speeds(v_pref, speed_samples)
    rotations = action_rotations(kinematics, rotation_samples)
    rot, speed = np.meshgrid(rotations, speeds, indexing="ij")
    rot, speed = rot.ravel(), speed.ravel()
    if kinematics == "holonomic":
        moves = np.stack([speed * np.cos(rot), speed * np.sin(rot)], axis=1)
    else:
        moves = np.stack([speed, rot], axis=1)
    return np.concatenate([np.zeros((1, 2)), moves])
