"""The CrowdNav value networks: CADRL, LSTM-RL, SARL and LM-SARL, with CrowdNav's sizes.

Every network maps robot-centric joint states `(B, N, 13 [+ 48 map])` and a padding mask
`(B, N)` (True = no human) to values `(B,)`. See `aemcarl.models.transform`.

References: Chen et al., "Decentralized non-communicating multiagent collision avoidance with
deep reinforcement learning" (CADRL, ICRA 2017); Everett et al., "Motion planning among dynamic,
decision-making agents with deep RL" (LSTM-RL, IROS 2018); Chen et al., "Crowd-robot interaction:
crowd-aware robot navigation with attention-based deep RL" (SARL, LM-SARL, ICRA 2019).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from aemcarl.models.base import AttentionNetwork, ValueNetwork
from aemcarl.models.common import masked_mean, masked_softmax, mlp
from aemcarl.models.rows import JOINT_DIM, ROBOT_DIM


class CADRL(ValueNetwork):
    """Pairwise value V(robot, one human); with a crowd, the minimum over humans (CrowdNav's CADRL).

    Args:
        dims: hidden sizes of the MLP, last one the value (CrowdNav: 150, 100, 100, 1).

    Shape:
        state (B, N, 13), mask (B, N) -> (B,)

    """

    def __init__(self, dims: Sequence[int] = (150, 100, 100, 1), input_dim: int = JOINT_DIM) -> None:
        super().__init__()
        self.value = mlp(input_dim, dims)

    def forward(self, state: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:  # noqa: D102
        pair_values = self.value(state).squeeze(-1)
        if mask is not None:
            pair_values = pair_values.masked_fill(mask, float("inf"))
        value = pair_values.min(dim=-1).values
        return torch.where(torch.isinf(value), self.value(state[:, 0]).squeeze(-1), value)


class LSTMRL(ValueNetwork):
    """An LSTM reads the humans farthest first; its last hidden state and the robot feed an MLP.

    Shape:
        state (B, N, 13) ordered by descending distance (the policy sorts), mask (B, N) -> (B,)
    """

    def __init__(self, hidden_dim: int = 50, dims: Sequence[int] = (150, 100, 100, 1), input_dim: int = JOINT_DIM):
        super().__init__()
        self.lstm = nn.LSTM(input_dim, hidden_dim, batch_first=True)
        self.value = mlp(ROBOT_DIM + hidden_dim, dims)

    def forward(self, state: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:  # noqa: D102
        robot = state[:, 0, :ROBOT_DIM]
        if torch.compiler.is_exporting() and mask is not None:  # no packing: the output after the last real human
            out, _ = self.lstm(state)
            last = (~mask).sum(-1).clamp(min=1) - 1
            return self.value(torch.cat([robot, out[torch.arange(len(out)), last]], dim=-1)).squeeze(-1)
        if mask is None or not bool(mask.any()):
            _, (h, _) = self.lstm(state)
        else:  # padded humans are put last by the policy's sort; pack them out
            lengths = (~mask).sum(-1).clamp(min=1).cpu()
            packed = nn.utils.rnn.pack_padded_sequence(state, lengths, batch_first=True, enforce_sorted=False)
            _, (h, _) = self.lstm(packed)
        return self.value(torch.cat([robot, h[-1]], dim=-1)).squeeze(-1)


class SARL(AttentionNetwork):
    """Socially attentive RL: pairwise embeddings pooled by attention (with the crowd's mean as context).

    LM-SARL is the same network fed rows that carry each human's local map (`input_dim` 13 + 48).

    Shape:
        state (B, N, D), mask (B, N) -> (B,); `last_attention` keeps the weights (B, N) of the last call.
    """

    def __init__(
        self, input_dim: int = JOINT_DIM, embed_dims: Sequence[int] = (150, 100), pair_dims: Sequence[int] = (100, 50),
        attention_dims: Sequence[int] = (100, 100, 1), value_dims: Sequence[int] = (150, 100, 100, 1),
    ) -> None:
        super().__init__()
        self.embed = mlp(input_dim, embed_dims, last_relu=True)
        self.pair = mlp(embed_dims[-1], pair_dims)
        self.attention = mlp(embed_dims[-1] * 2, attention_dims)
        self.value = mlp(pair_dims[-1] + ROBOT_DIM, value_dims)
        self.last_attention: torch.Tensor | None = None

    def insight(self, attention: bool = False) -> dict[str, torch.Tensor]:
        """`human_weights` (B, N): the attention weights of the last call."""
        return {"human_weights": self.last_attention} if attention and self.last_attention is not None else {}

    def forward(self, state: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:  # noqa: D102
        robot = state[:, 0, :ROBOT_DIM]
        embedding = self.embed(state)  # (B, N, E)
        crowd = masked_mean(embedding, mask, dim=1)  # (B, E)
        # attention([e_i, crowd]): the crowd half of the first layer is computed once per state, not per human
        first = self.attention[0]
        split = embedding.shape[-1]
        hidden = embedding @ first.weight[:, :split].T + (crowd @ first.weight[:, split:].T + first.bias)[:, None]
        scores = self.attention[1:](hidden).squeeze(-1)
        weights = masked_softmax(scores, mask)
        self.last_attention = weights.detach()
        # the pair MLP ends linear, so pooling before its last layer is the same sum, for fewer products
        pair_hidden = self.pair[:-1](embedding)
        pooled_hidden = (weights[..., None] * pair_hidden).sum(dim=1)
        last = self.pair[-1]
        pooled = pooled_hidden @ last.weight.T + weights.sum(dim=1, keepdim=True) * last.bias
        return self.value(torch.cat([robot, pooled], dim=-1)).squeeze(-1)
