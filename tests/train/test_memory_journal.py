"""The replay memory's journal: a checkpoint records its length, and replaying it rebuilds the memory bit for bit."""

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from aemcarl.errors import ConfigError
from aemcarl.train.memory import MemoryJournal, ReplayMemory

pushes = st.lists(st.tuples(st.integers(1, 7), st.integers(1, 5)), min_size=1, max_size=12)  # (transitions, humans)


def _fill(memory: ReplayMemory, shapes: list[tuple[int, int]], seed: int) -> None:
    generator = torch.Generator().manual_seed(seed)
    for count, humans in shapes:
        rows = torch.randn(count, humans, 3, generator=generator, dtype=torch.float64)  # cast to float32 on push
        mask = torch.rand(count, humans, generator=generator) < 0.3
        targets = torch.randn(count, humans, 4, generator=generator) if memory.human_targets is not None else None
        memory.push(rows, mask, torch.randn(count, generator=generator), targets)


def _tensors(memory: ReplayMemory) -> list[torch.Tensor]:
    kept = [memory.rows, memory.mask, memory.values]
    return kept + ([memory.human_targets] if memory.human_targets is not None else [])


@settings(max_examples=40, deadline=None)
@given(before=pushes, after=pushes, targets=st.booleans())
def test_replaying_the_journal_to_a_checkpoint_rebuilds_that_memory(tmp_path_factory, before, after, targets):
    """Whatever was pushed after the checkpoint (a killed run's last pushes) is cut; widening replays too."""
    path = tmp_path_factory.mktemp("journal") / "memory.journal"
    memory = ReplayMemory(10, 2, 3, with_human_targets=targets, journal=MemoryJournal(path))
    _fill(memory, before, seed=1)
    state = memory.state_dict()
    saved = [t.clone() for t in _tensors(memory)]
    _fill(memory, after, seed=2)  # then the process dies
    memory.journal.close()
    rebuilt = ReplayMemory(10, 2, 3, with_human_targets=targets, journal=MemoryJournal(path))
    rebuilt.load_state_dict(state)
    assert len(rebuilt) == state["size"] and rebuilt.cursor == state["cursor"]
    assert all(torch.equal(a, b) for a, b in zip(_tensors(rebuilt), saved, strict=True))
    assert path.stat().st_size == state["journal_bytes"]
    plain = ReplayMemory(10, 2, 3, with_human_targets=targets)  # the same pushes without a journal
    _fill(plain, before, seed=1)
    assert all(torch.equal(a, b) for a, b in zip(_tensors(plain), saved, strict=True))


def test_a_journal_shorter_than_its_checkpoint_says_so(tmp_path):
    path = tmp_path / "memory.journal"
    memory = ReplayMemory(10, 2, 3, journal=MemoryJournal(path))
    _fill(memory, [(4, 2)], seed=0)
    state = memory.state_dict()
    memory.journal.close()
    path.write_bytes(path.read_bytes()[:10])
    with pytest.raises(ConfigError, match="holds 10 bytes, its checkpoint recorded .*copy memory.journal"):
        ReplayMemory(10, 2, 3, journal=MemoryJournal(path)).load_state_dict(state)
    with pytest.raises(ConfigError, match="open the memory with it"):
        ReplayMemory(10, 2, 3).load_state_dict(state)


def test_a_damaged_journal_is_refused_naming_the_byte(tmp_path):
    path = tmp_path / "memory.journal"
    memory = ReplayMemory(10, 2, 3, journal=MemoryJournal(path))
    _fill(memory, [(2, 2), (3, 1)], seed=0)
    state = memory.state_dict()
    memory.journal.close()
    data = bytearray(path.read_bytes())
    data[0] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(ConfigError, match="no record at byte 0"):
        ReplayMemory(10, 2, 3, journal=MemoryJournal(path)).load_state_dict(state)
