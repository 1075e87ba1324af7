"""Play a suite's episodes on local worker processes or Ray tasks; the per-episode records are the checkpoint.

Every cell's cases are cut into tasks of `chunk` cases, each played by `run_episodes` with `batch`
envs at once. The driver is the only writer of `episodes.jsonl`: local workers stream each episode
to it as soon as it ends (a kill loses only the episodes still running), Ray tasks hand theirs back
when they finish. A rerun reads the file and plays only the (cell, case) pairs it lacks, and
replays those that another version of a policy's shipped weights played, or that it played among
walls under other wall rules (each record carries the fingerprint of what played it). The same
tasks run the same functions on either backend, so the records, and the summaries, are identical.
"""

from __future__ import annotations

import hashlib
import json
import math
import multiprocessing as mp
import os
import queue as queue_module
import sys
import time
import warnings
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Future, wait
from dataclasses import dataclass
from multiprocessing.managers import SyncManager
from pathlib import Path

from tqdm import tqdm

from aemcarl.benchmark.suite import Cell, PolicyEntry, Suite
from aemcarl.cluster import import_ray, start_ray
from aemcarl.errors import ConfigError
from aemcarl.evaluate.metrics import EpisodeRecord
from aemcarl.evaluate.parallel import exit_with_parent, worker_pool
from aemcarl.policies.base import WALL_RULES
from aemcarl.sim.config import OBSTACLE_SCENES

EPISODES_FILE = "episodes.jsonl"
SUITE_FILE = "suite.json"


@dataclass(frozen=True)
class Task:
    """Some cases of one cell."""

    cell: Cell
    preset: str
    phase: str
    cases: tuple[int, ...]
    batch: int
    weights: str | None = None


def weights_fingerprint(policy: str | PolicyEntry) -> str | None:
    """First 12 hex digits of the SHA-256 of the weights a policy plays with (None for scripted policies).

    A name means its shipped weights (`NAME@ensemble`: every seed's, in order); a suite entry its `checkpoint`
    when it gives one.
    """
    from aemcarl.policies.loading import checkpoint_files
    from aemcarl.policies.registry import SCRIPTED

    entry = policy if isinstance(policy, PolicyEntry) else PolicyEntry(policy, policy)
    if entry.policy in SCRIPTED:
        return None
    paths = [Path(entry.checkpoint)] if entry.checkpoint else checkpoint_files(entry.policy)  # an ensemble: each seed
    if not paths or not all(path.is_file() for path in paths):
        return None
    return hashlib.sha256(b"".join(path.read_bytes() for path in paths)).hexdigest()[:12]


def cell_fingerprint(weights: str | None, scenario: str) -> str | None:
    """What plays a cell's episodes: the weights and, in a scene with walls, the planners' wall rules.

    A change of `WALL_RULES` replays a learned policy's episodes among walls and nothing else (the rules
    are idle on an open plane); scripted policies (None) keep theirs.
    """
    if weights is None or scenario not in OBSTACLE_SCENES:
        return weights
    return f"{weights}+walls{WALL_RULES}"


def under_older_wall_rules(row: dict) -> bool:
    """Whether a learned policy's episode record among walls was played under other wall rules than today's."""
    weights = row.get("weights")
    return weights is not None and weights != cell_fingerprint(weights.split("+")[0], row["scenario"])


def episode_row(cell: Cell, record: EpisodeRecord, weights: str | None = None) -> dict:
    """One line of episodes.jsonl: the cell and the weights that played it, then the episode's record."""
    return {"cell": cell.key, "policy": cell.policy, "scenario": cell.scenario, "recording": cell.recording,
            "humans": cell.humans, "visible": cell.visible, "human_policy": cell.human_policy, "weights": weights,
            **record.to_dict()}


def record_of(row: dict) -> EpisodeRecord:
    """The `EpisodeRecord` of an episodes.jsonl line."""
    fields = {k: row[k] for k in EpisodeRecord.__dataclass_fields__ if k in row}
    if fields.get("min_separation") is None:
        fields["min_separation"] = math.inf
    return EpisodeRecord(**fields)


def run_task(task: Task, sink: queue_module.Queue | None = None) -> list[dict]:
    """Play one task in this process; each finished episode also goes to `sink` right away."""
    import torch

    from aemcarl.evaluate.runner import run_episodes
    from aemcarl.policies.loading import load_policy

    torch.set_num_threads(1)
    cfg = task.cell.sim_config(task.preset)
    entry = task.cell.entry
    policy, _ = load_policy(entry.policy, cfg, entry.checkpoint, lookahead=entry.lookahead)
    rows: list[dict] = []

    def finished(record: EpisodeRecord) -> None:
        row = episode_row(task.cell, record, task.weights)
        rows.append(row)
        if sink is not None:
            sink.put(row)

    run_episodes(policy, cfg, task.phase, task.cases, batch_size=task.batch, progress=finished)
    return rows


class CorruptRecordWarning(UserWarning):
    """A line of episodes.jsonl that is not a whole episode record (it is skipped and replayed)."""


def whole_records(path: Path) -> tuple[list[dict], list[str], int]:
    """The whole episode records of an episodes.jsonl, each (cell, case) once (the first), with their lines.

    A line that is not one (half-written by a killed run, or not a record) is skipped with a
    `CorruptRecordWarning`. Returns the rows, their lines, and how many lines the file has; it never writes.
    """
    lines = path.read_text(errors="replace").splitlines(keepends=True)
    rows, kept, seen = [], [], set()
    for number, line in enumerate(lines, 1):
        problem = None
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            problem = "not JSON (a half-written line of a killed run?)"
        else:
            if not isinstance(row, dict) or not isinstance(row.get("cell"), str) or not isinstance(
                    row.get("case"), int) or "outcome" not in row:
                problem = "not an episode record"
            elif not line.endswith("\n"):
                problem = "no line end (a half-written line of a killed run?)"
        if problem is not None:
            warnings.warn(f"{path}:{number}: {problem}; skipped, its episode will be played again",
                          CorruptRecordWarning, stacklevel=4)
            continue
        if (row["cell"], row["case"]) not in seen:
            seen.add((row["cell"], row["case"]))
            rows.append(row)
            kept.append(line)
    return rows, kept, len(lines)


def episode_rows(folder: Path) -> list[dict]:
    """A results folder's episode records, read only (safe beside a benchmark still appending to it)."""
    file = Path(folder) / EPISODES_FILE
    if not file.is_file():
        raise ConfigError(f"{str(folder)!r} holds no benchmark results (no {EPISODES_FILE})")
    return whole_records(file)[0]


def played_suite(folder: Path) -> dict:
    """The suite a results folder was played with, as the benchmark stored it ({} for a folder without one)."""
    file = Path(folder) / SUITE_FILE
    return json.loads(file.read_text()) if file.is_file() else {}


class EpisodeLog:
    """Append-only JSON Lines of finished episodes, keyed by (cell, case)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.rows: dict[tuple[str, int], dict] = {}
        if path.exists():
            self._read()
        self._handle = open(path, "a")

    def _read(self) -> None:
        rows, lines, total = whole_records(self.path)
        self.rows = {(row["cell"], row["case"]): row for row in rows}
        if len(lines) != total:  # drop the broken or repeated lines, atomically
            tmp = self.path.with_suffix(".tmp")
            tmp.write_text("".join(lines))
            os.replace(tmp, self.path)

    def __contains__(self, key: tuple[str, int]) -> bool:
        return key in self.rows

    def drop_stale(self, weights: dict[str, str | None]) -> int:
        """Forget (and delete from the file) episodes `weights[policy]` would not play so now.

        Other weights, or in a scene with walls other wall rules (`cell_fingerprint`).
        """
        stale = [key for key, row in self.rows.items()
                 if row["policy"] in weights
                 and row.get("weights") != cell_fingerprint(weights[row["policy"]], row["scenario"])]
        if not stale:
            return 0
        for key in stale:
            del self.rows[key]
        self._handle.close()
        tmp = self.path.with_suffix(".tmp")
        tmp.write_text("".join(json.dumps(row) + "\n" for row in self.rows.values()))
        os.replace(tmp, self.path)
        self._handle = open(self.path, "a")
        return len(stale)

    def add(self, row: dict) -> bool:
        """Write `row` unless its (cell, case) is already there; True if written."""
        key = (row["cell"], row["case"])
        if key in self.rows:
            return False
        self.rows[key] = row
        self._handle.write(json.dumps(row) + "\n")
        self._handle.flush()
        return True

    def close(self) -> None:
        """Flush to disk."""
        self._handle.flush()
        os.fsync(self._handle.fileno())
        self._handle.close()

    def records(self, cell: Cell) -> list[EpisodeRecord]:
        """The cell's records in case order."""
        rows = [row for (key, _), row in self.rows.items() if key == cell.key]
        return [record_of(row) for row in sorted(rows, key=lambda r: r["case"])]


def plan_tasks(suite: Suite, log: EpisodeLog, chunk: int, batch: int) -> list[Task]:
    """Tasks covering every (cell, case) not yet in `log`, costliest cells first (better packing)."""
    if chunk < 1 or batch < 1:
        raise ConfigError(f"--chunk and --batch must be >= 1, got {chunk!r} and {batch!r}")
    weights = {entry.name: weights_fingerprint(entry) for entry in suite.policy_entries()}
    tasks = []
    for cell in suite.cells():
        todo = [case for case in suite.case_numbers() if (cell.key, case) not in log]
        for i in range(0, len(todo), chunk):
            tasks.append(Task(cell, suite.preset, suite.phase, tuple(todo[i : i + chunk]), batch,
                              cell_fingerprint(weights[cell.policy], cell.scenario)))
    return sorted(tasks, key=lambda t: -(t.cell.humans or 20) * len(t.cases))


def _run_local(tasks: list[Task], workers: int, on_row: Callable[[dict], None]) -> None:
    if workers == 1:
        for task in tasks:
            for row in run_task(task):
                on_row(row)
        return
    manager = SyncManager(ctx=mp.get_context("spawn"))  # the workers' queue of episode rows
    manager.start(exit_with_parent, (os.getpid(),))
    with manager, worker_pool(workers) as pool:
        sink = manager.Queue()
        pending: set[Future] = {pool.submit(run_task, task, sink) for task in tasks}
        try:
            while pending:
                done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                _drain(sink, on_row)
                for future in done:
                    future.result()  # a worker's error stops the benchmark
            _drain(sink, on_row)
        except BaseException:
            for future in pending:
                future.cancel()
            raise


def _drain(sink: queue_module.Queue, on_row: Callable[[dict], None]) -> None:
    while True:
        try:
            on_row(sink.get_nowait())
        except queue_module.Empty:
            return


def _run_ray(tasks: list[Task], workers: int, address: str | None, on_row: Callable[[dict], None]) -> None:
    ray = import_ray()
    started_here = start_ray(workers, address)
    try:
        remote = ray.remote(num_cpus=1)(run_task)
        pending = [remote.remote(task) for task in tasks]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for row in ray.get(done[0]):
                on_row(row)
    finally:
        if started_here:
            ray.shutdown()


def play(suite: Suite, out: Path, workers: int = 1, use_ray: bool = False, ray_address: str | None = None,
         chunk: int = 100, batch: int = 32, show_progress: bool = True) -> tuple[EpisodeLog, float]:
    """Play every missing episode of `suite` into `out/episodes.jsonl`; the log and the seconds it took."""
    if workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers!r}")
    out.mkdir(parents=True, exist_ok=True)
    log = EpisodeLog(out / EPISODES_FILE)
    stale = log.drop_stale({entry.name: weights_fingerprint(entry) for entry in suite.policy_entries()})
    if stale and show_progress:
        print(f"{stale} episodes were played by other weights than the shipped ones, or under other wall rules: "
              "replaying them", file=sys.stderr)
    tasks = plan_tasks(suite, log, chunk, batch)
    total = sum(len(t.cases) for t in tasks)
    bar = _bar(total, suite.name, show_progress)
    outcomes: list[str] = []

    def on_row(row: dict) -> None:
        if log.add(row) and bar is not None:
            outcomes.append(row["outcome"])
            bar.update(1)
            if len(outcomes) % 20 == 0:
                recent = outcomes[-200:]
                bar.set_postfix(success=f"{recent.count('success') / len(recent):.2f}", cell=row["cell"])

    started = time.perf_counter()
    try:
        if not tasks:
            pass
        elif use_ray or ray_address:
            _run_ray(tasks, workers, ray_address, on_row)
        else:
            _run_local(tasks, workers, on_row)
    finally:
        log.close()
        if bar is not None:
            bar.close()
    return log, time.perf_counter() - started


def _bar(total: int, name: str, show: bool) -> tqdm | None:
    if not show or total == 0:
        return None
    # episodes arrive a chunk at a time: the average rate since the start gives an honest ETA, a moving one does not
    return tqdm(total=total, desc=f"benchmark {name}", unit="ep", file=sys.stderr, mininterval=1.0, smoothing=0)


def load_log(path: Path) -> EpisodeLog:
    """Read a finished results folder's episodes (read-only use)."""
    file = path / EPISODES_FILE
    if not file.is_file():
        raise ConfigError(f"{str(path)!r} holds no benchmark results (no {EPISODES_FILE})")
    log = EpisodeLog(file)
    log.close()
    return log


def cells_in(log: EpisodeLog) -> Iterable[str]:
    """Cell keys present in a log, in first-seen order."""
    return dict.fromkeys(key for key, _ in log.rows).keys()
