"""The one batched episode driver: seeded cases scheduled over a `CrowdSim` with auto-reset.

The vector env, evaluation, training exploration and validation all play their episodes through
it. Items are `(key, seed)` pairs; env b plays the next item as soon as its episode ends, so every
env plays exactly the episodes a single env would play with the same seeds, whatever the batch.

    driver = EpisodeDriver(cfg, [(k, case_seed("test", k)) for k in range(500)], batch_size=4)
    driver.start()
    while driver.running:
        result, ended = driver.step(policy.act_batch(driver.sim))
        ...                           # read the final states of the `ended` envs here
        driver.restart(ended)
"""

from __future__ import annotations

from collections import deque
from collections.abc import Hashable, Iterable, Iterator, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from itertools import islice

import numpy as np

from aemcarl.sim.config import SimConfig
from aemcarl.sim.dynamics import is_terminal
from aemcarl.sim.scenarios import Case
from aemcarl.sim.simulator import CrowdSim, StepResult, sample_seeded

DEFAULT_BATCH = 4
"""Episodes played together by default when evaluating. One decision already scores 81 candidates in
one forward; more envs per batch only spill the activations out of the CPU caches (measured here:
batch 4 is ~35% faster than 32 for SARL and AEMCARL at 20 humans)."""

Item = tuple[Hashable, int]
"""What an env plays: a key of the caller's (case number, episode index) and the episode's seed."""


class EpisodeDriver:
    """Plays `items` in order on `batch_size` envs, restarting each finished env with the next item.

    Args:
        cfg: the simulator config of every episode.
        items: `(key, seed)` pairs, consumed lazily (an endless iterator is fine).
        batch_size: envs stepped together.
        phase: the scenario phase the seeds are drawn for (`test` uses `cfg.scenario`, others `train_scenario`).
        human_num: crowd size of the cases (default `cfg.human_num`).
        prefetch: cases drawn ahead by a helper process (0: none, drawn inline when an env needs one).
            A case is a pure function of its seed, so the episodes are the same either way; with it,
            CrowdNav's rejection sampling of a crowded case runs on the other core instead of
            stalling the whole batch (worth it from ~15 humans; the helper takes ~1 s to start).
        redraw: Gymnasium seeds (`sample_seeded(redraw=True)`): a seed whose crowd places slowly moves to a
            derived seed. Off for the protocol's case seeds.

    """

    def __init__(self, cfg: SimConfig, items: Iterable[Item], batch_size: int, phase: str = "test",
                 human_num: int | None = None, prefetch: int = 0, redraw: bool = False) -> None:
        self.cfg, self.phase, self.human_num, self.redraw = cfg, phase, human_num, redraw
        self.sim = CrowdSim(cfg, batch_size=batch_size)
        self._pool: ThreadPoolExecutor | None = None
        self._items: Iterator[tuple[Item, Case | None]] = (
            self._drawn_ahead(iter(items), prefetch) if prefetch > 0 else ((item, None) for item in items)
        )
        self.playing: list[Item | None] = [None] * batch_size
        """The item each env plays, None for an idle env (no item left)."""

    @property
    def running(self) -> bool:
        """Whether any env still plays an episode."""
        return any(item is not None for item in self.playing)

    def start(self, envs: Sequence[int] | None = None) -> list[int]:
        """Start the next items in `envs` (default: all); envs left without one go idle. Returns the envs started."""
        envs = range(self.sim.batch_size) if envs is None else envs
        cases, started = [], []
        for b in envs:
            item, case = next(self._items, (None, None))
            self.playing[b] = item
            if item is None:
                continue
            cases.append(case if case is not None else
                         sample_seeded(self.cfg, item[1], self.phase, self.human_num, self.redraw))
            started.append(int(b))
        if cases:
            self.sim.reset(cases, started)
        return started

    def _drawn_ahead(self, items: Iterator[Item], ahead: int) -> Iterator[tuple[Item, Case]]:
        """`(item, case)` pairs; about `ahead` cases are being drawn by a helper process, in chunks."""
        chunk = max(1, ahead // 4)
        self._pool = ThreadPoolExecutor(2, thread_name_prefix="aemcarl-cases")
        queue: deque[tuple[list[Item], Future]] = deque()

        def submit() -> None:
            batch = list(islice(items, chunk))
            if batch:
                seeds = [seed for _, seed in batch]
                queue.append((batch, self._pool.submit(_draw_cases, self.cfg, seeds, self.phase, self.human_num,
                                                       self.redraw)))

        for _ in range(4):
            submit()
        while queue:
            batch, future = queue.popleft()
            submit()
            yield from zip(batch, future.result(), strict=True)

    def close(self) -> None:
        """Stop drawing ahead (the helper process exits); the driver plays no further items."""
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None
        self._items = iter(())

    def restart(self, envs: Sequence[int]) -> list[int]:
        """Start the next items in envs whose episode ended (same as `start`)."""
        return self.start(envs)

    def step(self, actions: np.ndarray) -> tuple[StepResult, list[int]]:
        """Step every env with actions (B, 2); returns the result and the playing envs whose episode ended.

        The ended envs keep their final state until `restart`.
        """
        result = self.sim.step(actions)
        ended = [b for b in np.flatnonzero(is_terminal(result.event)).tolist() if self.playing[b] is not None]
        return result, ended

    def drop_idle(self) -> np.ndarray | None:
        """Shrink to the envs still playing once at least half are idle; returns the kept env indices, or None.

        Only when the human model keeps no per-env state; every env's trajectory stays the same
        (each runs the same functions), and the last long episodes no longer drag finished envs along.
        """
        idle = sum(item is None for item in self.playing)
        if self.sim.tracks_envs or not 0 < idle < len(self.playing) or 2 * idle < len(self.playing):
            return None
        keep = np.array([b for b, item in enumerate(self.playing) if item is not None])
        self.sim = self.sim.subset(keep)
        self.playing = [self.playing[b] for b in keep]
        return keep


def _draw_cases(cfg: SimConfig, seeds: list[int], phase: str, human_num: int | None, redraw: bool) -> list[Case]:
    """The cases of `seeds` (in the prefetching helper process)."""
    return [sample_seeded(cfg, seed, phase, human_num, redraw) for seed in seeds]
