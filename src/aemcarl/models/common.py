"""Small building blocks shared by the value networks."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn


def mlp(input_dim: int, dims: Sequence[int], last_relu: bool = False) -> nn.Sequential:
    """Linear layers of `dims` with ReLU between them (and after the last one if `last_relu`)."""
    layers: list[nn.Module] = []
    sizes = [input_dim, *dims]
    for i in range(len(dims)):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i != len(dims) - 1 or last_relu:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


def masked_softmax(scores: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
    """Softmax over the last dim ignoring `mask` True entries (all-masked rows give zeros)."""
    if mask is None:
        return torch.softmax(scores, dim=-1)
    scores = scores.masked_fill(mask, float("-inf"))
    weights = torch.softmax(scores, dim=-1)
    return torch.nan_to_num(weights, nan=0.0)


def masked_mean(x: torch.Tensor, mask: torch.Tensor | None, dim: int) -> torch.Tensor:
    """Mean over `dim` of the rows whose `mask` is False."""
    if mask is None:
        return x.mean(dim)
    keep = (~mask).to(x.dtype).unsqueeze(-1)
    return (x * keep).sum(dim) / keep.sum(dim).clamp(min=1)
