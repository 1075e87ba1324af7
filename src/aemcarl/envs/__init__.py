"""Gymnasium envs over the simulator, the batched env and rendering."""

from aemcarl.envs.batched import BatchedCrowdEnv
from aemcarl.envs.crowd_env import CrowdNavEnv

__all__ = ["BatchedCrowdEnv", "CrowdNavEnv"]
