"""The ceiling of a case set: how much success is achievable at all, computed once and cached.

For each test case of a non-reactive setting (invisible robot, or a replay) the clairvoyant planner
(`aemcarl.plan`) searches for the earliest collision-free arrival and replays it through the
simulator; a case counts as solvable only if that replay succeeds with the asked clearance. The
share of solvable cases is the ceiling, a lower bound of the best achievable success rate.

Cases are cached one JSON line each in `results/ceiling/<key>.jsonl` (`$AEMCARL_CEILING_CACHE`), the key a digest of the
simulator config, the phase, the margin and the grid, so a later run (or `evaluate --ceiling`) computes
only the cases it has not seen; an interrupted run keeps every finished case. The search's expansion
budget is not in the key: a case the search decided (a verified arrival, or none within the grid) is
decided for any budget, and a case a budget left undecided (`exhausted`) is searched again only by a run
with a larger budget (`aemcarl ceiling --max-expansions`), whose answer replaces it in the same file.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, wait
from dataclasses import dataclass
from pathlib import Path

from aemcarl.plan.clairvoyant import DEFAULT_EXPANSIONS, DEFAULT_GRID, CaseCeiling, ceiling_of, require_non_reactive
from aemcarl.sim.config import OBSTACLE_SCENES, SimConfig
from aemcarl.sim.route import ROUTE_VERSION


def default_cache() -> Path:
    """Where case ceilings are cached: `results/ceiling` beside the results, or `$AEMCARL_CEILING_CACHE`."""
    return Path(os.environ.get("AEMCARL_CEILING_CACHE", "results/ceiling"))
CHUNK = 10
SEARCH_VERSION = 2
"""Bumped when the search changes what it finds: old cache entries then no longer match (2: the expansion
budget left the key)."""


def cache_key(cfg: SimConfig, phase: str, margin: float, grid: float) -> str:
    """A digest naming the case set and the search: the same key means the same answers (budget apart).

    The reward is left out: the ceiling is the simulator's goal, collision and time rules, whatever a step
    pays, so a reward setting (or a reward field added later) keeps every cached case. Scenes with obstacles
    add the route rule's version (`sim.route.ROUTE_VERSION`): their people follow routes.
    """
    sim = {key: value for key, value in dataclasses.asdict(cfg).items() if key != "reward"}
    named = {"sim": sim, "phase": phase, "margin": margin, "grid": grid, "version": SEARCH_VERSION}
    if cfg.scenario in OBSTACLE_SCENES:  # the people walk routes there: a change of the route rule is new cases
        named["routes"] = ROUTE_VERSION
    blob = json.dumps(named, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _solve_chunk(cfg: SimConfig, phase: str, cases: list[int], margin: float, grid: float,
                 max_expansions: int) -> list[CaseCeiling]:
    from aemcarl.sim.simulator import sample_episode

    return [ceiling_of(cfg, c, sample_episode(cfg, phase, c)[1], margin, grid, max_expansions) for c in cases]


@dataclass(frozen=True)
class Ceiling:
    """The ceiling of `cases` cases of one setting at one margin."""

    margin: float
    cases: list[CaseCeiling]
    computed: int
    """Cases computed by this call (the rest came from the cache)."""
    seconds: float
    """Wall time of this call."""

    @property
    def rate(self) -> float:
        """Share of the cases with a verified clairvoyant arrival."""
        return sum(c.solvable for c in self.cases) / max(1, len(self.cases))

    @property
    def solvable(self) -> set[int]:
        """Case numbers with a verified arrival."""
        return {c.case for c in self.cases if c.solvable}

    @property
    def search_seconds(self) -> float:
        """One core's seconds over all the cases (cached ones as they were measured)."""
        return sum(c.seconds for c in self.cases)

    def summary(self) -> dict:
        """JSON-ready summary (per-case rows under `per_case`)."""
        arrivals = [c.arrival for c in self.cases if c.arrival is not None]
        return {"margin": self.margin, "cases": len(self.cases), "ceiling": self.rate,
                "solvable": len(arrivals), "exhausted": sum(c.exhausted for c in self.cases),
                "mean_arrival": sum(arrivals) / len(arrivals) if arrivals else None,
                "search_core_seconds": self.search_seconds, "computed": self.computed, "seconds": self.seconds}


def compute_ceiling(cfg: SimConfig, cases: Sequence[int], margin: float = 0.0, phase: str = "test",
                    workers: int = 1, grid: float = DEFAULT_GRID, max_expansions: int = DEFAULT_EXPANSIONS,
                    cache: Path | None = None, progress: Callable[[int, int], None] | None = None,
                    use_cache: bool = True, only_cached: bool = False) -> Ceiling | None:
    """The ceiling of `cases` of `phase`, from the cache where known; `progress(done, solvable)` per chunk.

    A cached case left undecided by a smaller budget than `max_expansions` is searched again.

    `cache` is the cache folder (default `default_cache()`); `use_cache=False` neither reads nor writes one;
    `only_cached=True` searches nothing and returns None unless the cache holds every case.
    """
    require_non_reactive(cfg)
    start = time.perf_counter()
    folder = Path(cache) if cache is not None else default_cache()
    path = folder / f"{cache_key(cfg, phase, margin, grid)}.jsonl" if use_cache else None
    known = _read(path) if path is not None else {}
    wanted = list(cases)
    missing = [c for c in wanted if c not in known or undecided(known[c], max_expansions)]
    if only_cached and missing:
        return None
    done_before = len(wanted) - len(missing)
    solved_before = sum(known[c].solvable for c in wanted if c in known)
    if progress is not None:
        progress(done_before, solved_before)
    chunks = [missing[i : i + CHUNK] for i in range(0, len(missing), CHUNK)]
    counts = [done_before, solved_before]

    def keep(rows: list[CaseCeiling]) -> None:
        for row in rows:
            known[row.case] = row
        if path is not None:
            _append(path, rows)
        counts[0] += len(rows)
        counts[1] += sum(r.solvable for r in rows)
        if progress is not None:
            progress(*counts)

    if workers <= 1 or len(chunks) <= 1:
        for chunk in chunks:
            keep(_solve_chunk(cfg, phase, chunk, margin, grid, max_expansions))
    else:
        from aemcarl.evaluate.parallel import worker_pool

        with worker_pool(min(workers, len(chunks))) as pool:
            pending = {pool.submit(_solve_chunk, cfg, phase, chunk, margin, grid, max_expansions)
                       for chunk in chunks}
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    keep(future.result())
    return Ceiling(margin, [known[c] for c in wanted], len(missing), time.perf_counter() - start)


def undecided(row: CaseCeiling, max_expansions: int) -> bool:
    """Whether a larger budget could still decide this cached case: its search ran out below `max_expansions`."""
    return row.exhausted and row.expansions < max_expansions


def _read(path: Path) -> dict[int, CaseCeiling]:
    """Cached cases of `path`, the last line of a case winning (a larger budget's); a torn last line is skipped."""
    known: dict[int, CaseCeiling] = {}
    if not path.is_file():
        return known
    fields = {f.name for f in dataclasses.fields(CaseCeiling)}
    for line in path.read_text().splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        if set(row) == fields:
            known[int(row["case"])] = CaseCeiling(**row)
    return known


def _append(path: Path, rows: list[CaseCeiling]) -> None:
    """Add whole lines to the cache (one write per chunk; a kill tears at most the last line)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as handle:
        handle.write("".join(json.dumps(r.to_dict()) + "\n" for r in rows))
        handle.flush()


def progress_bar(total: int, label: str) -> Callable[[int, int], None]:
    """A tqdm bar on stderr showing cases done, the ceiling so far and the ETA."""
    from tqdm import tqdm

    bar = tqdm(total=total, desc=label, unit="case", file=sys.stderr, mininterval=1.0, smoothing=0)  # bursty updates

    def update(done: int, solvable: int) -> None:
        bar.update(done - bar.n)
        bar.set_postfix(ceiling=f"{solvable / max(done, 1):.3f}")
        if done >= total:
            bar.close()

    return update


def cached_ceiling(cfg: SimConfig, cases: Sequence[int], margin: float = 0.0, phase: str = "test",
                   cache: Path | None = None) -> float | None:
    """The ceiling of `cases` if the cache holds every one of them (no search), else None."""
    from aemcarl.plan.clairvoyant import reactive_reason

    if reactive_reason(cfg):
        return None
    folder = Path(cache) if cache is not None else default_cache()
    known = _read(folder / f"{cache_key(cfg, phase, margin, DEFAULT_GRID)}.jsonl")
    wanted = list(cases)
    if not wanted or any(c not in known for c in wanted):
        return None
    return sum(known[c].solvable for c in wanted) / len(wanted)
