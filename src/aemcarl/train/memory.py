"""Replay memory of (robot-centric state rows, value target), a ring buffer of tensors.

A run's memory is also journaled (`MemoryJournal`): every push is appended to one file, and a checkpoint
records the file's length instead of the memory itself. A checkpoint is then a few MB instead of the
memory's ~100 MB (so the trainer keeps one every few hundred episodes), the journal only grows (a copy of
the run folder to another machine sends what was added), and a resumed run rebuilds the memory by
replaying the journal's pushes up to that length: the same tensors, bit for bit.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch

from aemcarl.errors import ConfigError


class Batch(NamedTuple):
    """A minibatch of states and value targets (and next human states, for learned predictors)."""

    rows: torch.Tensor  # (B, N, D)
    mask: torch.Tensor  # (B, N) True = padding
    values: torch.Tensor  # (B,)
    human_targets: torch.Tensor | None = None  # (B, N, 4)


HEADER = np.dtype([("magic", "<u4"), ("count", "<u4"), ("humans", "<u4"), ("dim", "<u4"), ("targets", "<u4")])
MAGIC = 0x4A4D4541  # "AEMJ"


class MemoryJournal:
    """Every push to a replay memory, appended to one file (a header, then the push's float32 / bool bytes)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._handle = open(self.path, "ab")

    def append(self, rows: torch.Tensor, mask: torch.Tensor, values: torch.Tensor,
               human_targets: torch.Tensor | None) -> None:
        """One push: rows (T, N, D) float32, mask (T, N) bool, values (T,), targets (T, N, 4) or None."""
        count, humans, dim = rows.shape
        header = np.array([(MAGIC, count, humans, dim, human_targets is not None)], dtype=HEADER)
        parts = [header, rows.numpy(), mask.numpy(), values.numpy()]
        if human_targets is not None:
            parts.append(human_targets.numpy())
        self._handle.write(b"".join(np.ascontiguousarray(part).tobytes() for part in parts))

    def sync(self) -> int:
        """Flush to disk; the journal's length in bytes (what a checkpoint records)."""
        self._handle.flush()
        os.fsync(self._handle.fileno())
        return self._handle.tell()

    def truncate(self, length: int) -> None:
        """Forget what was appended after `length` bytes (a killed run's pushes after its checkpoint)."""
        size = self.path.stat().st_size
        if size < length:
            raise ConfigError(f"replay journal {str(self.path)!r} holds {size} bytes, its checkpoint recorded "
                              f"{length}: the run folder is incomplete (copy memory.journal with checkpoint.pt)")
        self._handle.close()
        os.truncate(self.path, length)
        self._handle = open(self.path, "ab")

    def pushes(self, length: int) -> Iterator[tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor | None]]:
        """The pushes in the journal's first `length` bytes, in order (read one at a time)."""
        with open(self.path, "rb") as handle:
            while handle.tell() < length:
                at = handle.tell()
                header = np.frombuffer(handle.read(HEADER.itemsize), dtype=HEADER)
                if len(header) != 1 or header[0]["magic"] != MAGIC:
                    raise ConfigError(f"replay journal {str(self.path)!r}: no record at byte {at} (a damaged file)")
                count, humans, dim, targets = (int(header[0][key]) for key in ("count", "humans", "dim", "targets"))
                shapes = [((count, humans, dim), np.float32), ((count, humans), np.bool_), ((count,), np.float32)]
                if targets:
                    shapes.append(((count, humans, 4), np.float32))
                arrays = []
                for shape, dtype in shapes:
                    size = int(np.prod(shape)) * np.dtype(dtype).itemsize
                    arrays.append(torch.from_numpy(np.frombuffer(handle.read(size), dtype=dtype).reshape(shape).copy()))
                yield arrays[0], arrays[1], arrays[2], arrays[3] if targets else None

    def close(self) -> None:
        """Close the file (pushes after this fail)."""
        self._handle.close()


class ReplayMemory:
    """Fixed capacity; the oldest transitions are overwritten first (CrowdNav's ReplayMemory).

    With a `journal`, every push is also appended to it and `state_dict` is the journal's length.
    """

    def __init__(self, capacity: int, humans: int, dim: int, with_human_targets: bool = False,
                 journal: MemoryJournal | None = None) -> None:
        self.journal = journal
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
        rows, mask, values = rows.cpu().float(), mask.cpu().bool(), values.cpu().float()
        if self.human_targets is None:
            human_targets = None  # a memory without the humans' next states does not keep them
        elif human_targets is not None:
            human_targets = human_targets.cpu().float()
        if self.journal is not None:
            self.journal.append(rows, mask, values, human_targets)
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
            self.human_targets[index, :humans] = human_targets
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
        """Everything needed to resume: the journal's length, or (without a journal) the stored tensors."""
        if self.journal is not None:
            return {"journal_bytes": self.journal.sync(), "cursor": self.cursor, "size": self.size}
        n = self.size
        state = {"rows": self.rows[:n].clone(), "mask": self.mask[:n].clone(), "values": self.values[:n].clone(),
                 "cursor": self.cursor, "size": n}
        if self.human_targets is not None:
            state["human_targets"] = self.human_targets[:n].clone()
        return state

    def load_state_dict(self, state: dict) -> None:
        """Restore `state_dict` (a journaled one by replaying the journal's pushes into this empty memory)."""
        if "journal_bytes" in state:
            if self.journal is None:
                raise ConfigError("this checkpoint's replay memory is in a journal: open the memory with it")
            self.journal.truncate(state["journal_bytes"])
            journal, self.journal = self.journal, None  # replayed pushes are in the journal already
            for rows, mask, values, targets in journal.pushes(state["journal_bytes"]):
                self.push(rows, mask, values, targets)
            self.journal = journal
            if (self.cursor, self.size) != (state["cursor"], state["size"]):
                raise ConfigError(f"replay journal {str(journal.path)!r} rebuilds {self.size} transitions at "
                                  f"{self.cursor}, its checkpoint recorded {state['size']} at {state['cursor']}")
            return
        n = state["size"]
        if state["rows"].shape[1] > self.rows.shape[1]:  # it had been widened before it was saved
            self._widen(state["rows"].shape[1])
        self.rows[:n], self.mask[:n], self.values[:n] = state["rows"], state["mask"], state["values"]
        if self.human_targets is not None:
            self.human_targets[:n] = state["human_targets"]
        self.size, self.cursor = n, state["cursor"]
