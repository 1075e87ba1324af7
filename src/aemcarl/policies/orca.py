"""The ORCA robot (CrowdNav's `orca` policy) and the straight-line `linear` robot."""

from __future__ import annotations

import numpy as np

from aemcarl.policies.base import state_from_observation, velocity_to_action
from aemcarl.sim.humans.orca import OrcaBackend, StaticWorlds
from aemcarl.sim.humans.orca_numba import robot_world
from aemcarl.sim.route import steering_goals
from aemcarl.sim.simulator import CrowdSim
from aemcarl.sim.state import CrowdState


class OrcaPolicy:
    """The robot runs ORCA among the observed humans, assuming they are reciprocal.

    As in CrowdNav: the robot's radius and the humans' get +0.01 m + `safety_space`, the robot's
    speed cap is its v_pref, the humans' goals are unknown (preferred velocity zero, cap 1 m/s).
    With an invisible robot the reciprocity assumption is wrong, which is why ORCA collides often.
    Among static obstacles it heads along the route around them (`sim.route.steering_goals`: a global
    planner's path, as a robot stack runs ORCA) and RVO2's obstacle lines keep it off the walls; on an
    open plane, straight for the goal as in CrowdNav.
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
        """(B, 2) ORCA velocities of the robot (agent 0 of each env's ORCA world), static obstacles avoided."""
        goal = state.robot_goal
        if state.obstacle_slots:
            goal = steering_goals(state.robot_pos[:, None], goal, state.robot_radius, state.obstacle_vertices,
                                  state.obstacle_next)[:, 0]
        world = robot_world(
            state.robot_pos, state.robot_vel, goal, state.robot_radius, state.robot_v_pref,
            state.human_pos, state.human_vel, state.human_radius, state.human_mask, self.safety_space,
        )
        return self.orca(*world, obstacles=StaticWorlds.of(state))[:, 0]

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
