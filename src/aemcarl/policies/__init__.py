"""Robot policies: `act(observation)` and batched `act_batch(sim)`."""

from __future__ import annotations

from aemcarl.errors import unknown_name
from aemcarl.policies.base import Policy, state_from_observation
from aemcarl.policies.orca import LinearPolicy, OrcaPolicy
from aemcarl.sim.config import SimConfig

POLICY_NAMES = ("orca", "linear")


def make_policy(name: str, cfg: SimConfig, safety_space: float = 0.0) -> Policy:
    """Build the robot policy `name` for the simulator config `cfg`."""
    if name == "orca":
        return OrcaPolicy(cfg.time_step, safety_space=safety_space, kinematics=cfg.kinematics,
                          backend=cfg.orca_backend)
    if name == "linear":
        return LinearPolicy(cfg.kinematics)
    raise unknown_name("policy", name, POLICY_NAMES)


__all__ = ["POLICY_NAMES", "LinearPolicy", "OrcaPolicy", "Policy", "make_policy", "state_from_observation"]
