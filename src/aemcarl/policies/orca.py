"""The ORCA robot (CrowdNav's `orca` policy) and the straight-line `linear` robot."""

from __future__ import annotations

import numpy as np

from aemcarl.policies.base import state_from_observation, velocity_to_action
from aemcarl.sim.humans.orca import OrcaBackend
from aemcarl.sim.simulator import CrowdSim
from aemcarl.sim.state import CrowdState


class OrcaPolicy:
    """The robot runs ORCA among the observed humans, assuming they are reciprocal.

    As in CrowdNav: the robot's radius and the humans' get +0.01 m + `safety_space`, the robot's
    speed cap is its v_pref, the humans' goals are unknown (preferred velocity zero, cap 1 m/s).
    With an invisible robot the reciprocity assumption is wrong, which is why ORCA collides often.
    """

    name = "orca"

    def __init__(
        self, time_step: float, safety_space: float = 0.0, kinematics: str = "holonomic", backend: str = "numba"
    ) -> None:
        self.time_step = time_step
        self.safety_space = safety_space
        self.kinematics = kinematics
        self.orca = OrcaBackend(time_step, backend)

    def velocities(self, state: CrowdState) -> np.ndarray:
        """(B, 2) ORCA velocities of the robot (agent 0 of each env's ORCA world)."""
        batch, n = state.batch_size, state.human_num
        offset = state.robot_goal - state.robot_pos
        speed = np.sqrt((offset * offset).sum(-1))
        pref = np.where((speed > 1)[:, None], offset / np.maximum(speed, 1e-300)[:, None], offset)
        pos = np.concatenate([state.robot_pos[:, None], state.human_pos], axis=1)
        vel = np.concatenate([state.robot_vel[:, None], state.human_vel], axis=1)
        radius = np.concatenate([state.robot_radius[:, None], state.human_radius], axis=1) + 0.01 + self.safety_space
        max_speed = np.concatenate([state.robot_v_pref[:, None], np.ones((batch, n))], axis=1)
        goal_vel = np.concatenate([pref[:, None], np.zeros((batch, n, 2))], axis=1)
        present = np.concatenate([np.ones((batch, 1), dtype=bool), ~state.human_mask], axis=1)
        solve = np.zeros_like(present)
        solve[:, 0] = True
        return self.orca(pos, vel, radius, max_speed, goal_vel, present, solve)[:, 0]

    def act_batch(self, sim: CrowdSim) -> np.ndarray:
        """ORCA actions for all envs of `sim`."""
        return velocity_to_action(self.velocities(sim.state), sim.state, self.kinematics)

    def act(self, observation: dict) -> np.ndarray:
        """ORCA action for one observation."""
        state = state_from_observation(observation)
        return velocity_to_action(self.velocities(state), state, self.kinematics)[0]


class LinearPolicy:
    """Straight to the goal at v_pref, blind to humans (CrowdNav's `linear`)."""

    name = "linear"

    def __init__(self, kinematics: str = "holonomic") -> None:
        self.kinematics = kinematics

    def velocities(self, state: CrowdState) -> np.ndarray:
        """(B, 2) velocities toward the goal."""
        offset = state.robot_goal - state.robot_pos
        theta = np.arctan2(offset[:, 1], offset[:, 0])
        return np.stack([np.cos(theta), np.sin(theta)], axis=1) * state.robot_v_pref[:, None]

    def act_batch(self, sim: CrowdSim) -> np.ndarray:
        """Linear actions for all envs of `sim`."""
        return velocity_to_action(self.velocities(sim.state), sim.state, self.kinematics)

    def act(self, observation: dict) -> np.ndarray:
        """Linear action for one observation."""
        state = state_from_observation(observation)
        return velocity_to_action(self.velocities(state), state, self.kinematics)[0]
