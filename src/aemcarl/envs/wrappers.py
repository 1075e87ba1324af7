"""Wrappers for learners that map observations straight to actions (PPO, DQN, ...).

`RobotCentric` shows the shared robot-centric rows as one Box; `GoalFrameActions` makes the
actions live in that same frame (x toward the goal). Each has a vector twin for `BatchedCrowdEnv`
(Gymnasium's `SAME_STEP` autoreset: `info["final_obs"]` is transformed too).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import VectorActionWrapper, VectorEnv, VectorWrapper
from gymnasium.vector.utils import batch_space


def robot_centric_rows(observation: dict[str, Any], unicycle: bool, mask_column: bool = True) -> np.ndarray:
    """(..., N, 13 [+ 1]) float32 rows of (batched) observations: `aemcarl.models.transform.robot_centric`.

    Every row starts with the robot's own part (so an empty crowd still shows where the goal is); a
    padding row's human part is zero, and with `mask_column` a last column is 1 on padding rows.
    """
    import torch  # the transform is torch's; imported when a wrapper is used

    from aemcarl.models.rows import ROBOT_DIM
    from aemcarl.models.transform import robot_centric

    robot = torch.as_tensor(np.asarray(observation["robot"]), dtype=torch.float64)
    humans = torch.as_tensor(np.asarray(observation["humans"]), dtype=torch.float64)
    rows = robot_centric(robot, humans, unicycle).numpy()
    padding = np.asarray(observation["human_mask"], dtype=bool)
    rows[..., ROBOT_DIM:][padding] = 0.0
    if mask_column:
        rows = np.concatenate([rows, padding[..., None].astype(rows.dtype)], axis=-1)
    return rows.astype(np.float32)


def world_velocity(robot: np.ndarray, local: np.ndarray) -> np.ndarray:
    """(..., 2) world velocities of goal-frame ones (..., 2), robots (..., 9): the inverse rotation of the rows."""
    import torch

    from aemcarl.models.transform import from_robot_frame

    robot_t = torch.as_tensor(np.asarray(robot), dtype=torch.float64)
    local_t = torch.as_tensor(np.asarray(local), dtype=torch.float64)
    states = torch.cat([torch.zeros_like(local_t), local_t], dim=-1)[..., None, :]  # at the robot, moving
    return from_robot_frame(robot_t, states)[..., 0, 2:].numpy()


def _rows_space(slots: int, mask: bool) -> spaces.Box:
    from aemcarl.models.rows import JOINT_DIM

    return spaces.Box(-np.inf, np.inf, shape=(slots, JOINT_DIM + (1 if mask else 0)), dtype=np.float32)


class RobotCentric(gym.ObservationWrapper):
    """The observation as the value networks see it: (N, 13) robot-centric rows (see `robot_centric_rows`).

    Shape: (N, 13) or, with `mask=True`, (N, 14) float32; N the env's human slots.
    """

    def __init__(self, env: gym.Env, mask: bool = True) -> None:
        super().__init__(env)
        self.mask = mask
        self.observation_space = _rows_space(env.observation_space["humans"].shape[0], mask)

    def observation(self, observation: dict[str, Any]) -> np.ndarray:
        """(N, 13 [+ 1]) rows of one observation."""
        return robot_centric_rows(observation, self.env.unwrapped.cfg.kinematics == "unicycle", self.mask)


def _goal_frame_table(env: gym.Env | VectorEnv) -> np.ndarray:
    from aemcarl.errors import ConfigError
    from aemcarl.sim.actions import action_table

    base = env.unwrapped
    if base.action_type != "continuous" or base.cfg.kinematics != "holonomic":
        raise ConfigError("GoalFrameActions needs a holonomic env made with action_type='continuous', got "
                          f"{base.action_type!r} actions and {base.cfg.kinematics!r} kinematics")
    cfg = base.cfg
    return action_table("holonomic", cfg.robot_v_pref, cfg.speed_samples, cfg.rotation_samples)


class GoalFrameActions(gym.ActionWrapper):
    """Actions in the observation's frame (x toward the goal), turned into the world velocities the env takes.

    `RobotCentric` rotates every observation so the goal lies along +x, but a holonomic env's actions
    are world-frame velocities: a learner mapping observations to actions would have to recover a
    rotation it cannot see. Here action k of CrowdNav's 81 (speed, heading) pairs means that heading
    *relative to the goal direction* (`world_velocity` rotates it back). Needs
    `action_type="continuous"` and holonomic kinematics (unicycle actions are relative already).
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.table = _goal_frame_table(env)
        self.action_space = spaces.Discrete(len(self.table))

    def action(self, action: int) -> np.ndarray:
        """The world velocity (2,) of goal-frame action `action`."""
        return world_velocity(self.env.unwrapped.sim.state.robot_rows()[0], self.table[int(action)])


class RobotCentricVector(VectorWrapper):
    """`RobotCentric` for a vector env with `SAME_STEP` autoreset: observations and `final_obs` as rows."""

    def __init__(self, env: VectorEnv, mask: bool = True) -> None:
        super().__init__(env)
        self.mask = mask
        self.unicycle = env.unwrapped.cfg.kinematics == "unicycle"
        self.single_observation_space = _rows_space(env.single_observation_space["humans"].shape[0], mask)
        self.observation_space = batch_space(self.single_observation_space, env.num_envs)

    def _rows(self, observation: dict[str, Any]) -> np.ndarray:
        return robot_centric_rows(observation, self.unicycle, self.mask)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        """Rows (B, N, 13 [+ 1]) of the first observations."""
        observation, info = self.env.reset(seed=seed, options=options)
        return self._rows(observation), info

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Step; rows for the observations and for each ended env's `final_obs`."""
        observation, reward, terminated, truncated, info = self.env.step(actions)
        if "final_obs" in info:
            info = dict(info)
            final = np.empty(self.num_envs, dtype=object)  # one entry per env, as Gymnasium's own vector envs
            for b in np.flatnonzero(info["_final_obs"]):
                final[b] = self._rows(info["final_obs"][b])
            info["final_obs"] = final
        return self._rows(observation), reward, terminated, truncated, info


class GoalFrameActionsVector(VectorActionWrapper):
    """`GoalFrameActions` for a vector env: (B,) goal-frame action indices -> (B, 2) world velocities."""

    def __init__(self, env: VectorEnv) -> None:
        super().__init__(env)
        self.table = _goal_frame_table(env)
        self.single_action_space = spaces.Discrete(len(self.table))
        self.action_space = batch_space(self.single_action_space, env.num_envs)

    def actions(self, actions: np.ndarray) -> np.ndarray:
        """World velocities (B, 2) of the goal-frame indices (B,)."""
        robot = self.env.unwrapped.sim.state.robot_rows()
        return world_velocity(robot, self.table[np.asarray(actions, dtype=int)])
