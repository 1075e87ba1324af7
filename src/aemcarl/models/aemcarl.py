"""AEMCARL's value network (paper §IV): HEM (GRU steps) + APM (halting) + TFM (transformer) + value head.

Wang et al., "Adaptive Environment Modeling Based Reinforcement Learning for Collision Avoidance
in Complex Scenes", IROS 2022. Every sub-module is usable alone:

- `GatedMLPCell` (HEM, Eq. 3): a GRU cell whose three gates are two-layer MLPs on [h, s].
- `AdaptiveHalting` / `FixedSteps` (APM, Eq. 5-6): when each token stops; injected into `HEM`.
- `HEM`: up to `max_steps` serial GRU steps over all N + 1 tokens in parallel, weights independent of N.
- `AEMCARLValue`: HEM -> transformer encoder -> robot token -> MLP on [f_TF, robot state].

Deviations from the authors' code, on purpose: halting is decided per token, not once for the
whole batch (a token's environment, not its batch neighbours, should decide how much it needs);
no ReLU before the gate sigmoids (it forced every gate >= 0.5); dropout is off in `eval()`, which
the evaluation uses; the value head has the paper's (150, 100, 100, 1), not the code's (100, 50, 1).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from aemcarl.models.base import AttentionNetwork
from aemcarl.models.common import EncoderLayer, mlp
from aemcarl.models.rows import JOINT_DIM, ROBOT_DIM


def robot_token(rows: torch.Tensor) -> torch.Tensor:
    """(B, 1, 13) the robot's own row: its part, then itself as a 'human' at distance 0 (first token)."""
    robot = rows[:, :1, :ROBOT_DIM]
    vx, vy, radius = robot[..., 4:5], robot[..., 5:6], robot[..., 3:4]
    zero = torch.zeros_like(radius)
    extra = [zero] * (rows.shape[-1] - JOINT_DIM)  # columns beyond the 13 (an obstacle flag): 0 for the robot
    return torch.cat([robot, zero, zero, vx, vy, radius, zero, radius + radius, *extra], dim=-1)


class GatedMLPCell(nn.Module):
    """h' = (1 - z) h + z q with z, r = sigmoid(MLP([h, s])), q = tanh(MLP([r * h, s])) (paper Eq. 3).

    The first layer of each gate is split as W [h, s] = W_h h + W_s s: `input_part(s)` computes the
    W_s s of all three gates once, and HEM reuses it over its GRU steps (same s every step); with
    h = 0 (the first step) the W_h h products are skipped. Same parameters as the plain form.

    Shape:
        s (T, D_in), h (T, H), s_part (T, 3 * dims[0]) -> (T, H)
    """

    def __init__(self, input_dim: int = JOINT_DIM, dims: Sequence[int] = (100, 50)) -> None:
        super().__init__()
        self.hidden_dim = dims[-1]
        self.update = mlp(self.hidden_dim + input_dim, dims)
        self.reset = mlp(self.hidden_dim + input_dim, dims)
        self.candidate = mlp(self.hidden_dim + input_dim, dims)

    def input_part(self, s: torch.Tensor) -> torch.Tensor:
        """W_s s + b of the first layers of the update, reset and candidate gates, side by side."""
        first = [gate[0] for gate in (self.update, self.reset, self.candidate)]
        weight = torch.cat([layer.weight[:, self.hidden_dim:] for layer in first])
        return nn.functional.linear(s, weight, torch.cat([layer.bias for layer in first]))

    def forward(self, s: torch.Tensor, h: torch.Tensor, s_part: torch.Tensor | None = None,
                h_is_zero: bool = False) -> torch.Tensor:
        """One GRU step; pass `s_part = input_part(s)` when it is reused, `h_is_zero` when h = 0."""
        if s_part is None:
            s_part = self.input_part(s)
        width = self.update[0].out_features
        hidden = self.hidden_dim
        if h_is_zero:  # first GRU step: z and r see only s, and r * h = 0
            pre_zr, pre_q = s_part[:, : 2 * width], s_part[:, 2 * width :]
        else:
            w_zr = torch.cat([self.update[0].weight[:, :hidden], self.reset[0].weight[:, :hidden]])
            pre_zr = torch.addmm(s_part[:, : 2 * width], h, w_zr.T)
        z = torch.sigmoid(self.update[1:](pre_zr[:, :width]))
        r = torch.sigmoid(self.reset[1:](pre_zr[:, width:]))
        if not h_is_zero:
            pre_q = torch.addmm(s_part[:, 2 * width :], r * h, self.candidate[0].weight[:, :hidden].T)
        q = torch.tanh(self.candidate[1:](pre_q))
        return (1 - z) * h + z * q

    def gate_inputs(self, s: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """W_s s + b of the update, reset and candidate gates, one product each (see `step_by_gate`)."""
        hidden = self.hidden_dim
        return tuple(nn.functional.linear(s, gate[0].weight[:, hidden:], gate[0].bias)  # type: ignore[return-value]
                     for gate in (self.update, self.reset, self.candidate))

    def step_by_gate(self, parts: Sequence[torch.Tensor], h: torch.Tensor | None) -> torch.Tensor:
        """The step `forward` computes, one product per gate, `h = None` for the first step (h = 0).

        The form export takes: in onnxruntime a column slice of a product is a copy, so the gates'
        products are kept apart, and h + z (q - h) is one operation fewer than (1 - z) h + z q.
        """
        hidden = self.hidden_dim
        s_z, s_r, s_q = parts
        if h is None:
            return torch.sigmoid(self.update[1:](s_z)) * torch.tanh(self.candidate[1:](s_q))
        z = torch.sigmoid(self.update[1:](torch.addmm(s_z, h, self.update[0].weight[:, :hidden].T)))
        r = torch.sigmoid(self.reset[1:](torch.addmm(s_r, h, self.reset[0].weight[:, :hidden].T)))
        q = torch.tanh(self.candidate[1:](torch.addmm(s_q, r * h, self.candidate[0].weight[:, :hidden].T)))
        return h + z * (q - h)


class AdaptiveHalting:
    """The paper's rule (Eq. 6): stop at N(t) = min{n : sum_{k<=n} p_k >= 1 - eps}, at most `max_steps`.

    Unlike Graves' ACT there is no remainder and no ponder cost: y = (1 / N(t)) sum_{n<=N(t)} p_n h_n.
    """

    def __init__(self, epsilon: float = 0.05, max_steps: int = 3) -> None:
        self.epsilon, self.max_steps = epsilon, max_steps

    def halted(self, cumulative: torch.Tensor, step: int) -> torch.Tensor:
        """Which tokens stop after `step` (1-based) given their summed halting probabilities."""
        if step >= self.max_steps:
            return torch.ones_like(cumulative, dtype=torch.bool)
        return cumulative >= 1 - self.epsilon


class FixedSteps:
    """Exactly `steps` GRU steps for every token (the paper's 1/2/3-GRU ablations), same output rule."""

    def __init__(self, steps: int) -> None:
        self.max_steps = steps

    def halted(self, cumulative: torch.Tensor, step: int) -> torch.Tensor:
        """All tokens stop at `steps`."""
        return torch.full_like(cumulative, step >= self.max_steps, dtype=torch.bool)


class HEM(nn.Module):
    """Hierarchical environment model with adaptive perception: serial GRU steps, halting per token.

    Training runs every step for every token and masks what a halted token would not have
    computed; `eval()` runs each step only on the tokens still going. Both give the same output.
    Export (`torch.export`, ONNX) takes the dense form too: it has no data-dependent shapes.

    Shape:
        tokens (B, T, D_in) -> y (B, T, H); `last_steps` (B, T) holds the GRU steps each token used.
    """

    def __init__(self, cell: GatedMLPCell, halting: AdaptiveHalting | FixedSteps) -> None:
        super().__init__()
        self.cell = cell
        self.halt = nn.Linear(cell.hidden_dim, 1)
        self.halting = halting
        self.last_steps: torch.Tensor | None = None

    def forward(self, tokens: torch.Tensor) -> torch.Tensor:  # noqa: D102
        if torch.compiler.is_exporting():
            return self._exported(tokens)
        shape = tokens.shape[:-1]
        s = tokens.reshape(-1, tokens.shape[-1])
        count = s.shape[0]
        h = s.new_zeros(count, self.cell.hidden_dim)
        weighted = torch.zeros_like(h)
        cumulative = s.new_zeros(count)
        steps = torch.zeros(count, dtype=torch.long, device=s.device)
        running = torch.ones(count, dtype=torch.bool, device=s.device)
        s_part = self.cell.input_part(s)  # the same s at every step
        dense = self.training or torch.compiler.is_exporting()
        for step in range(1, self.halting.max_steps + 1):
            if dense:  # compute all, keep the running tokens' results
                h_new = self.cell(s, h, s_part, h_is_zero=step == 1)
                p = torch.sigmoid(self.halt(h_new)).squeeze(-1)
                live = running.to(h_new.dtype)  # 1 for running tokens, 0 for halted ones: exact masks
                h = torch.where(running[:, None], h_new, h)
                p = p * live
                weighted = weighted + p[:, None] * h_new
                cumulative = cumulative + p
                active = running
            elif step == 1 or bool(running.all()):  # everyone still runs: no gathering needed
                active = running
                h = self.cell(s, h, s_part, h_is_zero=step == 1)
                p = torch.sigmoid(self.halt(h)).squeeze(-1)
                weighted = weighted + p[:, None] * h
                cumulative = cumulative + p
            else:  # sparse: only the tokens still running are computed
                active = running
                index = torch.nonzero(running).squeeze(-1)
                h_new = self.cell(s[index], h[index], s_part[index])
                p = torch.sigmoid(self.halt(h_new)).squeeze(-1)
                h = h.index_copy(0, index, h_new)
                weighted = weighted.index_add(0, index, p[:, None] * h_new)
                cumulative = cumulative.index_add(0, index, p)
            steps = steps + active.long()
            running = running & ~self.halting.halted(cumulative, step)
            if not dense and not bool(running.any()):
                break
        self.last_steps = steps.reshape(shape).detach()
        return (weighted / steps[:, None].to(weighted.dtype)).reshape(*shape, -1)

    def _exported(self, tokens: torch.Tensor) -> torch.Tensor:
        """The dense form in the fewest graph operations: what onnxruntime runs on a robot.

        Every step for every token, halted tokens masked, as in training; but only the halting
        probabilities are masked: a halted token's later states are computed and never counted
        (its p is 0 from then on, and the states are bounded), so its state need not be held.
        The last step, whose state nothing reads, is computed only for the tokens still running
        (a quarter to a half of them halt after two steps: 3.5% of a 20-person decision, paired).
        The cell's gates apart (`GatedMLPCell.step_by_gate`). Same output as `forward`.
        """
        shape = tokens.shape[:-1]
        s = tokens.reshape(-1, tokens.shape[-1])
        parts = self.cell.gate_inputs(s)
        last = self.halting.max_steps
        h = self.cell.step_by_gate(parts, None)
        cumulative = torch.sigmoid(self.halt(h)).squeeze(-1)
        weighted, steps = cumulative[:, None] * h, torch.ones_like(cumulative)
        running = ~self.halting.halted(cumulative, 1)
        for step in range(2, last):
            h_new = self.cell.step_by_gate(parts, h)
            live = running.to(h_new.dtype)
            p = torch.sigmoid(self.halt(h_new)).squeeze(-1) * live
            weighted = weighted + p[:, None] * h_new
            cumulative, steps, h = cumulative + p, steps + live, h_new
            running = running & ~self.halting.halted(cumulative, step)
        if last > 1:
            index = torch.nonzero(running).squeeze(-1)
            h_new = self.cell.step_by_gate([part[index] for part in parts], h[index])
            p = torch.sigmoid(self.halt(h_new))
            weighted = weighted.index_add(0, index, p * h_new)
            steps = steps.index_add(0, index, torch.ones_like(p[:, 0]))
        return (weighted / steps[:, None]).reshape(*shape, -1)


class Encoder(nn.Module):
    """A stack of `EncoderLayer`s (the keys of torch's `TransformerEncoder`: `layers.0.self_attn...`).

    Shape:
        x (B, T, E), padding (B, T) True = padding -> (B, T, E); (B, 1, E) with `query_only` (last layer
        for the first token only)
    """

    def __init__(self, layers: Sequence[EncoderLayer]) -> None:
        super().__init__()
        self.layers = nn.ModuleList(layers)

    def forward(self, x: torch.Tensor, padding: torch.Tensor | None = None, query_only: bool = False) -> torch.Tensor:
        """Every layer in turn."""
        *first, last = self.layers
        for layer in first:
            x = layer(x, padding)
        return last(x, padding, query_only=query_only)


class AEMCARLValue(AttentionNetwork):
    """AEMCARL value network: V(s) from robot-centric rows, robot token first.

    Args:
        halting: `AdaptiveHalting()` (default) or `FixedSteps(k)` for the ablations.
        gru_dims: HEM gate MLP sizes; the last is the token feature size (paper: 100, 50).
        layers, heads, feedforward: transformer encoder (authors' reading of (150, 150, 150), 2 heads).
        value_dims: value head on [f_TF, robot state] (paper: 150, 100, 100, 1).
        input_dim: row width (13; 14 with the obstacle-token flag).

    Shape:
        rows (B, N, 13), mask (B, N) True = padding -> (B,). After a call, `last_steps` (B, N + 1)
        and `last_attention` (B, N) (the robot token's attention over the humans, first layer).

    """

    def __init__(
        self, halting: AdaptiveHalting | FixedSteps | None = None, gru_dims: Sequence[int] = (100, 50),
        layers: int = 3, heads: int = 2, feedforward: int = 150, dropout: float = 0.1,
        value_dims: Sequence[int] = (150, 100, 100, 1), input_dim: int = JOINT_DIM,
    ) -> None:
        super().__init__()
        self.hem = HEM(GatedMLPCell(input_dim, gru_dims), halting or AdaptiveHalting())
        width = gru_dims[-1]
        self.tfm = Encoder([EncoderLayer(width, heads, feedforward, dropout) for _ in range(layers)])
        self.value = mlp(width + ROBOT_DIM, value_dims)
        self._last_tokens: tuple[torch.Tensor, torch.Tensor | None] | None = None

    @property
    def last_steps(self) -> torch.Tensor | None:
        """(B, N + 1) GRU steps per token of the last call, robot token first."""
        return self.hem.last_steps

    def insight(self, attention: bool = False) -> dict[str, torch.Tensor]:
        """`token_steps` (B, N + 1) always; `human_weights` (B, N) when `attention` is asked for."""
        out = super().insight(attention)
        if self.last_steps is not None:
            out["token_steps"] = self.last_steps
        return out

    def forward(self, rows: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:  # noqa: D102
        tokens = torch.cat([robot_token(rows), rows], dim=1)
        y = self.hem(tokens)
        padding = None
        # eager skips an all-False mask (a masked_fill less per layer); a traced graph keeps it: `mask.any()`
        # would read a tensor's value and split the compiled graph in two, forward and backward
        if mask is not None and (torch.compiler.is_exporting() or torch.compiler.is_compiling() or bool(mask.any())):
            padding = torch.cat([torch.zeros_like(mask[:, :1]), mask], dim=1)
        self._last_tokens = (y.detach(), padding)
        return self.value(torch.cat([self._robot_feature(y, padding), rows[:, 0, :ROBOT_DIM]], dim=-1)).squeeze(-1)

    def _robot_feature(self, y: torch.Tensor, padding: torch.Tensor | None) -> torch.Tensor:
        """(B, width) the encoder's output at the robot token.

        The last layer is computed for the robot token's query only (the value reads nothing else):
        same result, a third less encoder work.
        """
        return self.tfm(y, padding, query_only=True)[:, 0]

    @property
    @torch.no_grad()
    def last_attention(self) -> torch.Tensor | None:
        """(B, N) the robot token's attention over the humans in the first encoder layer of the last call.

        Renormalised over the humans, for drawing; computed only when asked for.
        """
        if self._last_tokens is None:
            return None
        y, padding = self._last_tokens
        first = self.tfm.layers[0]
        _, weights = first.self_attn(y[:, :1], y, y, key_padding_mask=padding, need_weights=True)
        humans = weights[:, 0, 1:]
        return humans / humans.sum(-1, keepdim=True).clamp(min=1e-12)  # shares among the humans
