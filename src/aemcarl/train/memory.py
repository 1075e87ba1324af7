"""Replay memory of (robot-centric state rows, value target), a ring buffer of tensors."""

from __future__ import annotations

from typing import NamedTuple

import torch

from aemcarl.errors import ConfigError


class Batch(NamedTuple):
    """A minibatch of states and value targets (and next human states, for learned predictors)."""

    rows: torch.Tensor  # (B, N, D)
    mask: torch.Tensor  # (B, N) True = padding
    values: torch.Tensor  # (B,)
    human_targets: torch.Tensor | None = None  # (B, N, 4)


class ReplayMemory:
    """Fixed capacity; the oldest transitions are overwritten first (CrowdNav's ReplayMemory)."""

    def __init__(self, capacity: int, humans: int, dim: int, with_human_targets: bool = False) -> None:
        self.capacity = capacity
        self.rows = torch.zeros(capacity, humans, dim)
        self.mask = torch.ones(capacity, humans, dtype=torch.bool)
        self.values = torch.zeros(capacity)
        self.human_targets = torch.zeros(capacity, humans, 4) if with_human_targets else None
        self.size = 0
        self.cursor = 0

    def __len__(self) -> int:
        return self.size

    def push(self, rows: torch.Tensor, mask: torch.Tensor, values: torch.Tensor,
             human_targets: torch.Tensor | None = None) -> None:
        """Append T transitions: rows (T, N', D) with N' <= N, mask (T, N'), values (T,), targets (T, N', 4)."""
        rows, mask, values = rows.cpu(), mask.cpu(), values.cpu()
        count, humans = rows.shape[0], rows.shape[1]
        if humans > self.rows.shape[1]:
            raise ConfigError(f"the replay memory holds {self.rows.shape[1]} humans per state, got a state with "
                              f"{humans}: train with a crowd no larger than the one the memory was built for")
        index = (self.cursor + torch.arange(count)) % self.capacity
        self.rows[index] = 0
        self.rows[index, :humans] = rows
        self.mask[index] = True
        self.mask[index, :humans] = mask
        self.values[index] = values
        if self.human_targets is not None:
            if human_targets is None:
                raise ConfigError("this replay memory stores the humans' next states: push them with the rows")
            self.human_targets[index] = 0
            self.human_targets[index, :humans] = human_targets.cpu()
        self.cursor = int((self.cursor + count) % self.capacity)
        self.size = min(self.size + count, self.capacity)

    def sample(self, batch_size: int, generator: torch.Generator | None = None) -> Batch:
        """A uniform minibatch, drawn with replacement (an index can appear twice in one batch)."""
        index = torch.randint(0, self.size, (batch_size,), generator=generator)
        targets = self.human_targets[index] if self.human_targets is not None else None
        return Batch(self.rows[index], self.mask[index], self.values[index], targets)

    def state_dict(self) -> dict:
        """Everything needed to resume."""
        n = self.size
        state = {"rows": self.rows[:n].clone(), "mask": self.mask[:n].clone(), "values": self.values[:n].clone(),
                 "cursor": self.cursor, "size": n}
        if self.human_targets is not None:
            state["human_targets"] = self.human_targets[:n].clone()
        return state

    def load_state_dict(self, state: dict) -> None:
        """Restore `state_dict`."""
        n = state["size"]
        self.rows[:n], self.mask[:n], self.values[:n] = state["rows"], state["mask"], state["values"]
        if self.human_targets is not None:
            self.human_targets[:n] = state["human_targets"]
        self.size, self.cursor = n, state["cursor"]
