"""A crowd of several human models at once: people who see the robot and people who ignore it.

Real crowds mix behaviours. In `MixedHumans` human k follows kind `MIX[k % 3]`:

- `orca_reactive`: ORCA with the robot as one more agent (it sees the robot and yields);
- `orca_blind`: ORCA without the robot (it avoids the other people and walks through the robot's
  space as if it were not there: the non-reactive pedestrian a robot must give way to);
- `social_force`: Helbing's social force with the robot as one more pedestrian.

Each kind's step reads the same current state, so every human moves by its own rule given where
everyone is now (all humans are updated at once, as in every model here). The kind follows the
slot, and a case's humans get their slots in the random order the scenario draws them, so which
person is which kind is as random as their starts. The config's `robot_visible` does not apply:
the mix fixes who sees the robot. With `randomize_attributes` radius and speed vary per person too.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from aemcarl.sim.config import SimConfig
from aemcarl.sim.humans.base import HumanStep
from aemcarl.sim.humans.orca import OrcaHumans
from aemcarl.sim.humans.social_force import SocialForceHumans
from aemcarl.sim.state import CrowdState

MIX = ("orca_reactive", "orca_blind", "social_force")
"""Kinds of a mixed crowd; human k is `MIX[k % len(MIX)]`."""


def human_kinds(slots: int) -> np.ndarray:
    """(slots,) index into `MIX` of each human slot."""
    return np.arange(slots) % len(MIX)


class MixedHumans:
    """One third of the crowd ORCA seeing the robot, one third ORCA ignoring it, one third social force."""

    def __init__(self, cfg: SimConfig) -> None:
        self.cfg = cfg
        self.models = (OrcaHumans(dataclasses.replace(cfg, robot_visible=True)),
                       OrcaHumans(dataclasses.replace(cfg, robot_visible=False)),
                       SocialForceHumans(dataclasses.replace(cfg, robot_visible=True)))

    def step(self, state: CrowdState) -> HumanStep:
        """Every kind's step from the current state; each human takes its own kind's."""
        kinds = human_kinds(state.human_num)
        pos, vel = state.human_pos.copy(), state.human_vel.copy()
        for kind, model in enumerate(self.models):
            if not (kinds == kind).any():
                continue
            moved = model.step(state)
            pos[:, kinds == kind], vel[:, kinds == kind] = moved.pos[:, kinds == kind], moved.vel[:, kinds == kind]
        return HumanStep(pos, vel, state.human_mask)
