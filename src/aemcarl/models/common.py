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


_INT64 = torch.iinfo(torch.int64)


def dropout(x: torch.Tensor, p: float, training: bool) -> torch.Tensor:
    """Inverted dropout whose mask costs a third of `nn.functional.dropout`'s on a CPU.

    torch draws one random float per element (~4 ns each here, more than the layer's matmul); this
    draws 64 random bits per four elements and drops an element when its 16 bits fall below
    round(p * 65536), i.e. with probability p to within 1 / 131072.
    """
    if not training or p == 0.0:
        return x
    count = x.numel()
    bits = torch.randint(_INT64.min, _INT64.max, ((count + 3) // 4,), dtype=torch.int64, device=x.device)
    keep = bits.view(torch.int16)[:count].view(x.shape) >= -32768 + round(p * 65536)
    return x * keep * (1.0 / (1.0 - p))


class EncoderLayer(nn.TransformerEncoderLayer):
    """torch's post-norm `TransformerEncoderLayer` (ReLU, batch first), with a leaner training path.

    Inference on every token runs torch's own layer (its fused kernel under `no_grad`). Training,
    export (ONNX: measured ~15% faster in onnxruntime than torch's decomposed layer, which transposes
    to sequence-first and back) and `query_only` (the output of the first token only: what a value
    read off the robot token needs from the last layer) run the same computation in fewer operations,
    with dropout masks from `dropout` above. Same parameters and state-dict keys; the same outputs in
    `eval()` to float rounding.

    Shape:
        x (B, T, E), padding (B, T) True = padding -> (B, T, E), or (B, 1, E) with `query_only`
    """

    def __init__(self, width: int, heads: int, feedforward: int, p: float = 0.1) -> None:
        super().__init__(width, heads, feedforward, p, batch_first=True)
        self.heads, self.p = heads, p

    def forward(self, x: torch.Tensor, padding: torch.Tensor | None = None, query_only: bool = False) -> torch.Tensor:
        """Self-attention then feed-forward, each added and normalised."""
        if torch.compiler.is_exporting():
            return self._exported(x, padding, query_only)
        if not query_only and not (self.training and torch.is_grad_enabled()):
            return super().forward(x, src_key_padding_mask=padding)
        batch, tokens, width = x.shape
        heads, p, training = self.heads, self.p, self.training
        attention = self.self_attn
        per_head = width // heads
        if query_only:
            q = nn.functional.linear(x[:, :1], attention.in_proj_weight[:width], attention.in_proj_bias[:width])
            kv = nn.functional.linear(x, attention.in_proj_weight[width:], attention.in_proj_bias[width:])
            k, v = kv.split(width, dim=-1)
            residual = x[:, :1]
        else:
            q, k, v = nn.functional.linear(x, attention.in_proj_weight, attention.in_proj_bias).split(width, dim=-1)
            residual = x
        queries = q.shape[1]
        q = q.reshape(batch, queries, heads, per_head).transpose(1, 2) * per_head**-0.5
        k = k.reshape(batch, tokens, heads, per_head).transpose(1, 2)
        v = v.reshape(batch, tokens, heads, per_head).transpose(1, 2)
        scores = q @ k.transpose(-1, -2)  # (B, heads, queries, T)
        if padding is not None:
            scores = scores.masked_fill(padding[:, None, None, :], float("-inf"))
        weights = dropout(torch.softmax(scores, dim=-1), p, training)
        attended = (weights @ v).transpose(1, 2).reshape(batch, queries, width)
        attended = nn.functional.linear(attended, attention.out_proj.weight, attention.out_proj.bias)
        x = self.norm1(residual + dropout(attended, p, training))
        hidden = dropout(torch.relu(self.linear1(x)), p, training)
        return self.norm2(x + dropout(self.linear2(hidden), p, training))

    def _exported(self, x: torch.Tensor, padding: torch.Tensor | None, query_only: bool) -> torch.Tensor:
        """The inference computation in the operations onnxruntime runs fastest (measured, ~10% of a decision).

        Products on (B * T, E) rows (one fused Gemm with its bias, where a 3-D linear exports as
        MatMul + Add), each head's query, key and value as its own product (no split copies and no
        head transposes), the padding as an additive -inf bias, the output projection accumulated
        per head. Dropout is off (export is inference). A token whose keys are all padding gets NaN,
        as in torch's layer.
        """
        batch, tokens, width = x.shape
        attention, heads = self.self_attn, self.heads
        per_head = width // heads
        rows = x.reshape(batch * tokens, width)
        queries = x[:, 0] if query_only else rows
        count = 1 if query_only else tokens
        bias = None
        if padding is not None:
            bias = torch.zeros(padding.shape, dtype=x.dtype).masked_fill(padding, float("-inf"))[:, None, :]
        weight, in_bias = attention.in_proj_weight, attention.in_proj_bias
        scale = per_head**-0.5
        attended = attention.out_proj.bias
        for head in range(heads):
            q_rows = slice(head * per_head, (head + 1) * per_head)
            k_rows = slice(width + head * per_head, width + (head + 1) * per_head)
            v_rows = slice(2 * width + head * per_head, 2 * width + (head + 1) * per_head)
            q = nn.functional.linear(queries, weight[q_rows] * scale, in_bias[q_rows] * scale)
            k = nn.functional.linear(rows, weight[k_rows], in_bias[k_rows]).reshape(batch, tokens, per_head)
            v = nn.functional.linear(rows, weight[v_rows], in_bias[v_rows]).reshape(batch, tokens, per_head)
            scores = q.reshape(batch, count, per_head) @ k.transpose(-1, -2)  # (B, count, T)
            if bias is not None:
                scores = scores + bias
            head_out = (torch.softmax(scores, dim=-1) @ v).reshape(batch * count, per_head)
            attended = torch.addmm(attended, head_out, attention.out_proj.weight[:, q_rows].T)
        y = self.norm1(queries + attended)
        y = self.norm2(y + self.linear2(torch.relu(self.linear1(y))))
        return y.reshape(batch, count, width)
