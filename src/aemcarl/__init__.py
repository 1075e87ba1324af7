"""aemcarl: crowd-aware robot navigation, a CrowdNav-exact Gymnasium simulator, AEMCARL and its baselines."""

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"

ENV_ID = "aemcarl/CrowdNav-v0"
if ENV_ID not in registry:
    register(id=ENV_ID, entry_point="aemcarl.envs.crowd_env:CrowdNavEnv",
             vector_entry_point="aemcarl.envs.batched:BatchedCrowdEnv")
