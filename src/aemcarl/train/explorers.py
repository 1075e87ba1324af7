"""Where the explorers run: in the learner's process, in worker processes, or as Ray actors.

Every pool plays a round with an `Explorer` built from the run's config, so a run gives the same
episodes, and the same weights, whichever pool plays it: the learner hands each round its weights
and takes the rounds back in order. Rounds go to the explorers in turn (round r to explorer
r mod n); a worker process serves its rounds one after another.
"""

from __future__ import annotations

import multiprocessing
import traceback
from collections import deque
from multiprocessing.connection import Connection
from typing import Protocol

import numpy as np

from aemcarl.errors import ConfigError, DependencyNotInstalled
from aemcarl.train.config import TrainConfig
from aemcarl.train.explore import Explorer, Round

Items = list[tuple[int, int]]
Weights = dict[str, np.ndarray]

WORKER_START_SECONDS = 300.0
"""How long a worker process may take to import torch and build its model before the run gives up."""


class ExplorerPool(Protocol):
    """Plays rounds; `result(r)` returns round r once `submit(r, ...)` was called, in submission order."""

    kind: str
    workers: int

    def submit(self, index: int, items: Items, weights: Weights) -> None:
        """Start playing round `index` (returns at once for remote pools)."""

    def result(self, index: int) -> Round:
        """Round `index`, waiting for it if needed."""

    def close(self) -> None:
        """Stop the explorers."""


class InlinePool:
    """Plays each round in the learner's process when it is submitted (no second core)."""

    kind = "inline"
    workers = 0

    def __init__(self, config: TrainConfig) -> None:
        self.explorer = Explorer(config)
        self.done: dict[int, Round] = {}

    def submit(self, index: int, items: Items, weights: Weights) -> None:
        """Play round `index` now."""
        self.done[index] = self.explorer.play(index, items, weights)

    def result(self, index: int) -> Round:
        """The round played at submission."""
        return self.done.pop(index)

    def close(self) -> None:
        """Forget unclaimed rounds."""
        self.done.clear()


def _serve(conn: Connection, config: dict) -> None:
    """A worker process: build an explorer, then play the rounds sent to it until told to stop (None)."""
    try:
        explorer = Explorer(TrainConfig.from_dict(config))
        conn.send(("ready", None))
        while (request := conn.recv()) is not None:
            conn.send(("round", explorer.play(*request)))
    except (EOFError, KeyboardInterrupt, BrokenPipeError):
        return
    except BaseException:  # noqa: BLE001 - the learner re-raises it with the worker's traceback
        conn.send(("error", traceback.format_exc()))


class ProcessPool:
    """Explorers in worker processes (spawned: safe beside torch's and numba's threads)."""

    kind = "process"

    def __init__(self, config: TrainConfig, workers: int) -> None:
        context = multiprocessing.get_context("spawn")
        self.workers = workers
        self.links: list[tuple[multiprocessing.process.BaseProcess, Connection]] = []
        self.pending: deque[int] = deque()
        for k in range(workers):
            mine, theirs = context.Pipe()
            process = context.Process(target=_serve, args=(theirs, config.to_dict()), name=f"aemcarl-explorer-{k}",
                                      daemon=True)
            process.start()
            theirs.close()
            self.links.append((process, mine))
        for k in range(workers):
            self._receive(k, "ready", WORKER_START_SECONDS)

    def _receive(self, k: int, expected: str, timeout: float | None = None) -> object:
        process, conn = self.links[k]
        waited = 0.0
        while not conn.poll(1.0):
            waited += 1.0
            if not process.is_alive():
                raise RuntimeError(f"explorer process {k} died (exit code {process.exitcode})")
            if timeout is not None and waited >= timeout:
                raise RuntimeError(f"explorer process {k} did not start within {timeout:.0f} s")
        kind, payload = conn.recv()
        if kind == "error":
            raise RuntimeError(f"explorer process {k} failed:\n{payload}")
        if kind != expected:
            raise RuntimeError(f"explorer process {k} sent {kind!r}, expected {expected!r}")
        return payload

    def submit(self, index: int, items: Items, weights: Weights) -> None:
        """Queue round `index` on its worker."""
        process, conn = self.links[index % self.workers]
        try:
            conn.send((index, items, weights))
        except (BrokenPipeError, ConnectionResetError):
            process.join(timeout=5)
            raise RuntimeError(f"explorer process {index % self.workers} died (exit code {process.exitcode})") from None
        self.pending.append(index)

    def result(self, index: int) -> Round:
        """Wait for round `index` (the oldest in flight); a dead or failing worker raises RuntimeError."""
        if not self.pending or self.pending[0] != index:
            raise RuntimeError(f"round {index} asked for out of order (in flight: {list(self.pending)})")
        self.pending.popleft()
        played = self._receive(index % self.workers, "round")
        assert isinstance(played, Round)
        return played

    def close(self) -> None:
        """Ask the workers to stop; terminate any that do not within 10 s."""
        for _process, conn in self.links:
            try:
                conn.send(None)
            except (BrokenPipeError, OSError):
                pass
        for process, conn in self.links:
            process.join(timeout=10)
            if process.is_alive():
                process.terminate()
                process.join()
            conn.close()
        self.links.clear()


class RayPool:
    """Explorers as Ray actors (one CPU each); the learner stays in this process.

    Without an address a local Ray instance is started on 127.0.0.1 and shut down by `close`.
    """

    kind = "ray"

    def __init__(self, config: TrainConfig, workers: int, address: str | None = None) -> None:
        try:
            import ray
        except ImportError as exc:
            raise DependencyNotInstalled("--ray needs Ray: pip install 'aemcarl[ray]'") from exc
        self.ray = ray
        self.started_here = not ray.is_initialized()
        if self.started_here:
            if address:
                ray.init(address=address, log_to_driver=False)
            else:
                ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False,
                         _node_ip_address="127.0.0.1")
        remote = ray.remote(num_cpus=1)(Explorer)
        self.workers = workers
        self.actors = [remote.remote(config) for _ in range(workers)]
        self.futures: dict[int, object] = {}

    def submit(self, index: int, items: Items, weights: Weights) -> None:
        """Start round `index` on its actor."""
        self.futures[index] = self.actors[index % self.workers].play.remote(index, items, weights)

    def result(self, index: int) -> Round:
        """Wait for round `index`."""
        return self.ray.get(self.futures.pop(index))

    def close(self) -> None:
        """Kill the actors; shut Ray down if this pool started it."""
        for actor in self.actors:
            self.ray.kill(actor)
        self.actors.clear()
        if self.started_here:
            self.ray.shutdown()


def explorer_pool(config: TrainConfig, workers: int, ray: bool = False, ray_address: str | None = None) -> ExplorerPool:
    """`workers` explorers beside the learner: 0 plays in-process; with `ray` (or an address) as Ray actors."""
    if workers < 0:
        raise ConfigError(f"workers must be >= 0, got {workers!r}")
    if ray or ray_address:
        return RayPool(config, max(workers, 1), ray_address)
    if workers == 0:
        return InlinePool(config)
    return ProcessPool(config, workers)
