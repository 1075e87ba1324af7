"""The RVO robot: reciprocal velocity obstacles by sampling (van den Berg, Lin, Manocha, ICRA 2008).

Each candidate velocity v' is scored by penalty(v') = w / tc(v') + ||v_pref - v'||, where tc is
the smallest time to collision with any human if the robot moves at v' and every human keeps its
velocity while taking half of the avoidance, i.e. the relative velocity is 2 v' - v_robot - v_human
(the RVO); the candidate of least penalty is taken. Candidates form a fixed polar grid
(speeds up to v_pref x headings, plus standing still), so decisions are deterministic; a coarse
grid (e.g. 8 x 32) makes two RVO-like agents dance from side to side into each other.

Like ORCA, RVO assumes the others take half of the avoidance: against humans who do not react
(an invisible robot) that assumption is wrong, and it collides about as often as ORCA.
"""

from __future__ import annotations

import numpy as np

from aemcarl.errors import ConfigError
from aemcarl.policies.base import state_from_observation, velocity_to_action
from aemcarl.sim.simulator import CrowdSim
from aemcarl.sim.state import CrowdState


def time_to_collision(rel_pos: np.ndarray, rel_vel: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """First t >= 0 with |rel_pos - t rel_vel| <= radius (inf if never; 0 if already overlapping).

    rel_pos: the other agent's position minus ours (..., 2); rel_vel: our velocity minus its (..., 2).
    """
    b = (rel_pos * rel_vel).sum(-1)
    a = (rel_vel * rel_vel).sum(-1)
    c = (rel_pos * rel_pos).sum(-1) - radius * radius
    disc = b * b - a * c
    hit = (b > 0) & (disc >= 0) & (a > 1e-12)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(hit, (b - np.sqrt(np.maximum(disc, 0.0))) / np.where(a > 1e-12, a, 1.0), np.inf)
    return np.where(c <= 0, 0.0, t)


class RVOPolicy:
    """RVO by sampled velocities; see the module docstring.

    Args:
        time_step: control period (s); the preferred speed is capped so as not to overshoot the goal.
        aggressiveness: w, the weight of 1 / tc against the deviation from the preferred velocity.
        safety_space: extra clearance (m) added to the summed radii.
        speeds, headings: the candidate grid.

    """

    name = "rvo"

    def __init__(self, time_step: float, aggressiveness: float = 1.0, safety_space: float = 0.0,
                 kinematics: str = "holonomic", speeds: int = 16, headings: int = 64) -> None:
        if aggressiveness <= 0 or speeds < 1 or headings < 1:
            raise ConfigError(f"RVO needs aggressiveness > 0 and a non-empty grid, got {aggressiveness!r}, "
                              f"{speeds!r} speeds, {headings!r} headings")
        self.time_step, self.aggressiveness, self.safety_space = time_step, aggressiveness, safety_space
        self.kinematics = kinematics
        fraction = np.arange(1, speeds + 1) / speeds
        angle = np.arange(headings) * 2 * np.pi / headings
        unit = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
        self.grid = np.concatenate([np.zeros((1, 2)), (fraction[:, None, None] * unit).reshape(-1, 2)])
        """(K, 2) candidate velocities as fractions of v_pref."""

    def velocities(self, state: CrowdState) -> np.ndarray:
        """(B, 2) chosen velocities."""
        to_goal = state.robot_goal - state.robot_pos
        distance = np.sqrt((to_goal * to_goal).sum(-1, keepdims=True))
        speed = np.minimum(state.robot_v_pref[:, None], distance / self.time_step)
        preferred = to_goal / np.maximum(distance, 1e-9) * speed  # (B, 2)
        candidates = self.grid[None] * state.robot_v_pref[:, None, None]  # (B, K, 2)
        rel_pos = (state.human_pos - state.robot_pos[:, None])[:, None]  # (B, 1, N, 2)
        rel_vel = (2 * candidates - state.robot_vel[:, None])[:, :, None] - state.human_vel[:, None]  # (B, K, N, 2)
        radius = (state.robot_radius[:, None] + state.human_radius + self.safety_space)[:, None]  # (B, 1, N)
        tc = time_to_collision(rel_pos, rel_vel, radius)
        tc = np.where(state.human_mask[:, None], np.inf, tc).min(-1, initial=np.inf)  # (B, K)
        with np.errstate(divide="ignore"):
            penalty = self.aggressiveness / tc + np.sqrt(((candidates - preferred[:, None]) ** 2).sum(-1))
        return candidates[np.arange(len(candidates)), penalty.argmin(-1)]

    def act_batch(self, sim: CrowdSim) -> np.ndarray:
        """RVO actions for all envs of `sim`."""
        return velocity_to_action(self.velocities(sim.state), sim.state, self.kinematics)

    def act(self, observation: dict) -> np.ndarray:
        """RVO action for one observation."""
        state = state_from_observation(observation)
        return velocity_to_action(self.velocities(state), state, self.kinematics)[0]
