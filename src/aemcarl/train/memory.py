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
        """Append T transitions: rows (T, N', D), mask (T, N'), values (T,), targets (T, N', 4).

        A state with more humans than the memory's slots (a replayed recording, a crowd range) widens
        every stored state with padding first.
        """
        rows, mask, values = rows.cpu(), mask.cpu(), values.cpu()
        count, humans = rows.shape[0], rows.shape[1]
        if humans > self.rows.shape[1]:
            self._widen(humans)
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

    def _widen(self, slots: int) -> None:
        """Give every state `slots` human slots (the new ones padding)."""
        extra = slots - self.rows.shape[1]
        self.rows = torch.cat([self.rows, self.rows.new_zeros(self.capacity, extra, self.rows.shape[2])], dim=1)
        self.mask = torch.cat([self.mask, self.mask.new_ones(self.capacity, extra)], dim=1)
        if self.human_targets is not None:
            self.human_targets = torch.cat([self.human_targets, self.human_targets.new_zeros(self.capacity, extra, 4)],
                                           dim=1)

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
        if state["rows"].shape[1] > self.rows.shape[1]:  # it had been widened before it was saved
            self._widen(state["rows"].shape[1])
        self.rows[:n], self.mask[:n], self.values[:n] = state["rows"], state["mask"], state["values"]
        if self.human_targets is not None:
            self.human_targets[:n] = state["human_targets"]
        self.size, self.cursor = n, state["cursor"]
