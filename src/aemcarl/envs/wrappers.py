"""Observation wrappers for learners that want flat arrays: the shared robot-centric rows as one Box."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class RobotCentric(gym.ObservationWrapper):
    """The observation as the value networks see it: (N, 13) robot-centric rows.

    Every row starts with the robot's own part (so an empty crowd still shows where the goal is);
    a padding row's human part is zero.

    The rows are `aemcarl.models.transform.robot_centric` of the robot and the humans (the one
    transform every policy and trainer uses); with `mask=True` a 14th column is 1 on padding rows.
    Shape: (N, 13) or (N, 14) float32, N the env's human slots.
    """

    def __init__(self, env: gym.Env, mask: bool = True) -> None:
        from aemcarl.models.rows import JOINT_DIM  # torch is imported with the transform, only when wrapped

        super().__init__(env)
        self.mask = mask
        n = env.observation_space["humans"].shape[0]
        width = JOINT_DIM + (1 if mask else 0)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(n, width), dtype=np.float32)

    def observation(self, observation: dict[str, Any]) -> np.ndarray:
        """(N, 13 [+ 1]) rows of one observation."""
        import torch

        from aemcarl.models.rows import ROBOT_DIM
        from aemcarl.models.transform import robot_centric

        robot = torch.as_tensor(observation["robot"], dtype=torch.float64)
        humans = torch.as_tensor(observation["humans"], dtype=torch.float64)
        unicycle = self.env.unwrapped.cfg.kinematics == "unicycle"
        rows = robot_centric(robot, humans, unicycle).numpy()
        padding = np.asarray(observation["human_mask"], dtype=bool)
        rows[padding, ROBOT_DIM:] = 0.0
        if self.mask:
            rows = np.concatenate([rows, padding[:, None].astype(rows.dtype)], axis=1)
        return rows.astype(np.float32)
