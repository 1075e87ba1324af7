"""Evaluation on several processes: the seeded cases split in chunks, each chunk played by `run_episodes`.

Every episode is independent and `run_episodes` gives the same record for a case whatever batch or
chunk it is played in, so the records equal a single process's, bit for bit (tested); only the wall
clock changes. Workers use spawn and one torch thread each.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path

from aemcarl.evaluate.metrics import EpisodeRecord
from aemcarl.evaluate.runner import run_episodes
from aemcarl.sim.config import SimConfig
from aemcarl.sim.driver import DEFAULT_BATCH

CHUNK = 10
"""Cases per task: small enough for a smooth progress bar, large enough to keep batches full."""


def _exit_with(parent: int) -> None:
    """Exit this process at once when `parent` is gone (it is then handed to another parent)."""
    while os.getppid() == parent:
        time.sleep(0.5)
    os._exit(1)


def exit_with_parent(parent: int) -> None:
    """A worker pool's initializer: the worker exits when the process that made the pool dies.

    A pool's workers otherwise outlive a killed parent: they finish their task (minutes of CPU for
    nobody), then wait forever on a task queue that they themselves hold open.
    """
    threading.Thread(target=_exit_with, args=(parent,), daemon=True, name="exit-with-parent").start()


def worker_pool(workers: int) -> ProcessPoolExecutor:
    """`workers` spawned processes (safe beside torch's and numba's threads) that exit with their parent."""
    return ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=exit_with_parent,
                               initargs=(os.getpid(),))


def _play(policy: str, checkpoint: str | None, safety_space: float, cfg: SimConfig, phase: str,
          cases: list[int], batch: int, lookahead: str | None) -> list[EpisodeRecord]:
    import torch

    from aemcarl.policies.loading import load_policy

    torch.set_num_threads(1)
    learned, _ = load_policy(policy, cfg, checkpoint, safety_space, lookahead=lookahead)
    return run_episodes(learned, cfg, phase, cases, batch_size=batch)[0]


def run_episodes_parallel(
    policy: str, cfg: SimConfig, phase: str, cases: Sequence[int], workers: int, checkpoint: str | Path | None = None,
    safety_space: float = 0.0, batch_size: int = DEFAULT_BATCH, progress: Callable[[int], None] | None = None,
    lookahead: str | None = None,
) -> list[EpisodeRecord]:
    """Records of `cases` in case order, played by `workers` processes; `progress(n)` after each chunk of n."""
    cases = list(cases)
    chunks = [cases[i : i + CHUNK] for i in range(0, len(cases), CHUNK)]
    path = str(checkpoint) if checkpoint is not None else None
    results: dict[int, list[EpisodeRecord]] = {}
    with worker_pool(workers) as pool:
        pending = {pool.submit(_play, policy, path, safety_space, cfg, phase, chunk, batch_size, lookahead): i
                   for i, chunk in enumerate(chunks)}
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                index = pending.pop(future)
                results[index] = future.result()
                if progress is not None:
                    progress(len(results[index]))
    return [record for i in range(len(chunks)) for record in results[i]]
