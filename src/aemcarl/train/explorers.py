"""Where the explorers run: in the learner's process, in worker processes, or as Ray actors.

Every pool plays a round with an `Explorer` built from the run's config, so a run gives the same
episodes, and the same weights, whichever pool plays it: the learner hands each round its weights
and takes the rounds back in order. Rounds go to the explorers in turn (round r to explorer
r mod n); a worker process serves its rounds one after another.
"""

from __future__ import annotations

import multiprocessing
import os
import queue
import traceback
from collections import deque
from typing import Protocol

import numpy as np

from aemcarl.cluster import import_ray, start_ray
from aemcarl.errors import ConfigError
from aemcarl.evaluate.parallel import exit_with_parent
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


def _serve(requests: multiprocessing.Queue, results: multiprocessing.Queue, config: dict) -> None:
    """A worker process: build an explorer, then play the rounds sent to it until told to stop (None).

    It also exits when the learner is gone (killed: see `exit_with_parent`), mid-round too.
    """
    exit_with_parent(os.getppid())
    results.cancel_join_thread()  # exiting never waits to flush a round nobody will read (a killed learner's)
    try:
        explorer = Explorer(TrainConfig.from_dict(config))
        results.put(("ready", None))
        for request in iter(requests.get, None):
            results.put(("round", explorer.play(*request)))
    except KeyboardInterrupt:
        return
    except BaseException:  # noqa: BLE001 - the learner re-raises it with the worker's traceback
        results.put(("error", traceback.format_exc()))


class ProcessPool:
    """Explorers in worker processes (spawned: safe beside torch's and numba's threads).

    Requests and rounds travel on queues, whose feeder threads write in the background: neither side
    ever blocks on a write while the other is blocked on one (a round is far larger than a pipe's buffer).
    """

    kind = "process"

    def __init__(self, config: TrainConfig, workers: int) -> None:
        context = multiprocessing.get_context("spawn")
        self.workers = workers
        self.links: list[tuple[multiprocessing.process.BaseProcess, multiprocessing.Queue, multiprocessing.Queue]] = []
        self.pending: deque[int] = deque()
        for k in range(workers):
            requests, results = context.Queue(), context.Queue()
            process = context.Process(target=_serve, args=(requests, results, config.to_dict()),
                                      name=f"aemcarl-explorer-{k}", daemon=True)
            process.start()
            self.links.append((process, requests, results))
        for k in range(workers):
            self._receive(k, "ready", WORKER_START_SECONDS)

    def _receive(self, k: int, expected: str, timeout: float | None = None) -> object:
        process, _, results = self.links[k]
        waited = 0.0
        while True:
            try:
                kind, payload = results.get(timeout=1.0)
                break
            except queue.Empty:
                waited += 1.0
                if not process.is_alive():
                    raise RuntimeError(f"explorer process {k} died (exit code {process.exitcode})") from None
                if timeout is not None and waited >= timeout:
                    raise RuntimeError(f"explorer process {k} did not start within {timeout:.0f} s") from None
        if kind == "error":
            raise RuntimeError(f"explorer process {k} failed:\n{payload}")
        if kind != expected:
            raise RuntimeError(f"explorer process {k} sent {kind!r}, expected {expected!r}")
        return payload

    def submit(self, index: int, items: Items, weights: Weights) -> None:
        """Queue round `index` on its worker."""
        process, requests, _ = self.links[index % self.workers]
        if not process.is_alive():
            raise RuntimeError(f"explorer process {index % self.workers} died (exit code {process.exitcode})")
        requests.put((index, items, weights))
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
        for process, requests, _ in self.links:
            if process.is_alive():
                requests.put(None)
        for process, requests, results in self.links:
            process.join(timeout=10)
            if process.is_alive():
                process.terminate()
                process.join()
            for q in (requests, results):
                q.close()
                q.cancel_join_thread()  # unread rounds of a stopped run must not hold the learner's exit
        self.links.clear()


class RayPool:
    """Explorers as Ray actors (one CPU each); the learner stays in this process.

    Without an address a local Ray instance is started on 127.0.0.1 and shut down by `close`.
    """

    kind = "ray"

    def __init__(self, config: TrainConfig, workers: int, address: str | None = None) -> None:
        self.ray = ray = import_ray()
        self.started_here = start_ray(workers, address)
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
    kind = pool_kind(workers, ray, ray_address)
    if kind == "ray":
        return RayPool(config, max(workers, 1), ray_address)
    if kind == "inline":
        return InlinePool(config)
    return ProcessPool(config, workers)


def pool_kind(workers: int, ray: bool = False, ray_address: str | None = None) -> str:
    """`ray`, `inline` (no worker: the learner's process) or `process`: where `explorer_pool` puts the explorers."""
    if workers < 0:
        raise ConfigError(f"workers must be >= 0, got {workers!r}")
    if ray or ray_address:
        return "ray"
    return "inline" if workers == 0 else "process"
