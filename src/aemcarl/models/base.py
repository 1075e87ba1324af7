"""What every value network declares: the forward contract and its optional capabilities.

Planners and trainers ask a network what it can do through these methods, never by probing
attribute names: `insight()` (what it looked at in its last forward, for drawing and metrics) and
`predicts_humans` (it carries a human-motion predictor trained beside the value, as MP-RGL does).
"""

from __future__ import annotations

from typing import ClassVar

import torch
from torch import nn


class ValueNetwork(nn.Module):
    """`forward(rows, mask) -> values`.

    Shape:
        rows (B, N, D) float32, mask (B, N) bool (True = padding) -> values (B,).
    """

    predicts_humans: ClassVar[bool] = False
    """True for networks with `predict(rows, mask, dt)` and `prediction_loss(...)` (`HumanPredicting`)."""

    def insight(self, attention: bool = False) -> dict[str, torch.Tensor]:
        """Per-sample tensors of the last forward, leading dim B.

        Keys: `human_weights` (B, N), the weight given to each human (only when `attention` is asked
        for), and `token_steps` (B, N + 1), AEMCARL's GRU steps per token. Networks without either
        return {}.
        """
        return {}


class AttentionNetwork(ValueNetwork):
    """A value network that weighs the humans; `last_attention` (B, N) holds the weights of its last call."""

    last_attention: torch.Tensor | None

    def insight(self, attention: bool = False) -> dict[str, torch.Tensor]:
        """`human_weights` (B, N) when `attention` is asked for (it may cost a little to compute)."""
        weights = self.last_attention if attention else None
        return {"human_weights": weights} if weights is not None else {}


class HumanPredicting(AttentionNetwork):
    """An attention value network that also predicts each human's next state (robot frame) from the same rows."""

    predicts_humans: ClassVar[bool] = True

    def predict(self, rows: torch.Tensor, mask: torch.Tensor, time_step: float) -> torch.Tensor:
        """Humans' next (px, py, vx, vy) in the robot frame.

        Shape:
            rows (B, N, D), mask (B, N) -> (B, N, 4).
        """
        raise NotImplementedError

    def prediction_loss(self, rows: torch.Tensor, mask: torch.Tensor, targets: torch.Tensor,
                        time_step: float) -> torch.Tensor:
        """Mean squared error of `predict` against the true next states (B, N, 4) of the present humans."""
        raise NotImplementedError
