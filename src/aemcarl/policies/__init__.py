"""Robot policies: `act(observation)` and batched `act_batch(sim)`; `load_policy` builds any by name."""

from aemcarl.policies.base import Policy, state_from_observation
from aemcarl.policies.orca import LinearPolicy, OrcaPolicy

__all__ = ["LinearPolicy", "OrcaPolicy", "Policy", "state_from_observation"]
