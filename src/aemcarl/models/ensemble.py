"""A seed ensemble: the mean value of several trainings of one network (`NAME@ensemble`).

A learned result is a distribution over training seeds; planning with the mean of the seeds' values
averages out what one seed got wrong by chance, at the price of one forward per seed. The members run
one after the other on the same rows: AEMCARL's adaptive halting computes each GRU step only for the
tokens still running, shapes that differ from member to member, so the members cannot be stacked into
one vectorised call without giving that up.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from aemcarl.models.base import ValueNetwork


class SeedEnsemble(ValueNetwork):
    """The mean of `members`' values; every member reads the same rows.

    Shape:
        rows (B, N, D), mask (B, N) -> values (B,)
    """

    def __init__(self, members: Sequence[ValueNetwork]) -> None:
        super().__init__()
        if len(members) < 2:
            raise ValueError(f"a seed ensemble needs at least 2 members, got {len(members)}")
        self.members = nn.ModuleList(members)

    def forward(self, rows: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:  # noqa: D102
        return torch.stack([member(rows, mask) for member in self.members]).mean(0)

    def insight(self, attention: bool = False) -> dict[str, torch.Tensor]:
        """The members' insight averaged key by key (GRU steps as a mean over the seeds, rounded)."""
        parts = [member.insight(attention) for member in self.members]
        keys = set.intersection(*(set(part) for part in parts)) if parts else set()
        out = {}
        for key in keys:
            stacked = torch.stack([part[key].to(torch.float32) for part in parts]).mean(0)
            out[key] = stacked.round().long() if parts[0][key].dtype == torch.long else stacked
        return out
