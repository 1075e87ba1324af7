"""aemcarl: crowd-aware robot navigation, a CrowdNav-exact Gymnasium simulator, AEMCARL and its baselines."""

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"

ENV_ID = "aemcarl/CrowdNav-v0"
if ENV_ID not in registry:
    register(id=ENV_ID, entry_point="aemcarl.envs.crowd_env:CrowdNavEnv",
             vector_entry_point="aemcarl.envs.batched:BatchedCrowdEnv")

FACADE = {"Navigator": "aemcarl.deploy", "RobotState": "aemcarl.deploy"}
"""Top-level names of the robot-side API, imported on first use (so `import aemcarl` stays light)."""


def __getattr__(name: str) -> object:
    """`aemcarl.Navigator` and `aemcarl.RobotState`, from the package that defines them."""
    if name in FACADE:
        import importlib

        return getattr(importlib.import_module(FACADE[name]), name)
    raise AttributeError(f"module 'aemcarl' has no attribute {name!r}")
