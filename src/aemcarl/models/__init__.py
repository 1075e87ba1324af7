"""Value networks: pure `nn.Module`s, tensors in and tensors out (no simulator, no numba)."""

from aemcarl.models.base import AttentionNetwork, HumanPredicting, ValueNetwork

__all__ = ["AttentionNetwork", "HumanPredicting", "ValueNetwork"]
