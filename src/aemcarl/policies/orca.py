"""The ORCA robot (CrowdNav's `orca` policy) and the straight-line `linear` robot."""

from __future__ import annotations

import numpy as np

from aemcarl.policies.base import state_from_observation, velocity_to_action
from aemcarl.sim.humans.orca import OrcaSolver
from aemcarl.sim.simulator import CrowdSim
from aemcarl.sim.state import CrowdState


class OrcaPolicy:
    """The robot runs ORCA among the observed humans, assuming they are reciprocal.

    As in CrowdNav: the robot's radius and the humans' get +0.01 m + `safety_space`, the robot's
    speed cap is its v_pref, the humans' goals are unknown (preferred velocity zero, cap 1 m/s).
    With an invisible robot the reciprocity assumption is wrong, which is why ORCA collides often.
    """

    name = "orca"

    def __init__(self, time_step: float, safety_space: float = 0.0, kinematics: str = "holonomic") -> None:
        self.time_step = time_step
        self.safety_space = safety_space
        self.kinematics = kinematics
        self._solvers: list[OrcaSolver] = []

    def _solver(self, b: int) -> OrcaSolver:
        while len(self._solvers) <= b:
            self._solvers.append(OrcaSolver(self.time_step))
        return self._solvers[b]

    def velocities(self, state: CrowdState) -> np.ndarray:
        """(B, 2) ORCA velocities of the robot."""
        out = np.zeros((state.batch_size, 2))
        offset = state.robot_goal - state.robot_pos
        speed = np.sqrt((offset * offset).sum(-1))
        pref = np.where((speed > 1)[:, None], offset / np.maximum(speed, 1e-300)[:, None], offset)
        for b in range(state.batch_size):
            idx = np.flatnonzero(~state.human_mask[b])
            pos = np.vstack([state.robot_pos[b], state.human_pos[b, idx]])
            vel = np.vstack([state.robot_vel[b], state.human_vel[b, idx]])
            radius = np.concatenate([[state.robot_radius[b]], state.human_radius[b, idx]]) + 0.01 + self.safety_space
            max_speed = np.concatenate([[state.robot_v_pref[b]], np.ones(len(idx))])
            goal_vel = np.vstack([pref[b], np.zeros((len(idx), 2))])
            out[b] = self._solver(b).solve(pos, vel, radius, max_speed, goal_vel)[0]
        return out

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
