"""`BatchedCrowdEnv`: a `gymnasium.vector.VectorEnv` of B CrowdNav envs stepped by one `CrowdSim`.

Env b of the batch plays exactly the episodes a single `CrowdNavEnv` would play with the same
seeds: both call the same simulator functions, one with B = 1. Autoreset is Gymnasium's
`SAME_STEP` mode: an env whose episode ends starts the next one in the same step; the ended
episode's observation and info are under `info["final_obs"]` / `info["final_info"]` (masks
`_final_obs`, `_final_info`).

    envs = gym.make_vec("aemcarl/CrowdNav-v0", num_envs=64, vectorization_mode="vector_entry_point", human_num=10)
    obs, info = envs.reset(seed=2000)   # episodes of seeds 2000, 2001, ... in the order envs need them
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from itertools import count
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from aemcarl.envs.crowd_env import (
    action_space,
    env_config,
    human_slots,
    observation_space,
    observations_of,
    segment_slots,
)
from aemcarl.errors import ConfigError, unknown_name
from aemcarl.sim.config import SimConfig
from aemcarl.sim.driver import EpisodeDriver
from aemcarl.sim.dynamics import event_name, terminated_truncated
from aemcarl.sim.scenarios import PHASE_OFFSETS, case_seed

RESET_OPTIONS = ("phase", "case")
PREFETCH_FROM_HUMANS = 15
PREFETCH_FROM_ENVS = 8
"""By default cases are drawn ahead by a helper process from this crowd size and batch on: there CrowdNav's
rejection sampling costs more than the batched step it would stall (measured: ~0.6 ms per case at 20 humans,
~13 us per env-step at B = 64)."""


class BatchedCrowdEnv(VectorEnv):
    """B envs of one config playing a stream of episode seeds, each env taking the next seed it needs.

    Args:
        num_envs: envs stepped together.
        seeds: the episode seeds to play, in order (default: CrowdNav's train counter from 2000 on, or what
            `reset(seed=...)` / `reset(options={"phase": ..., "case": ...})` starts). When a finite stream
            runs out, envs idle (`info["active"]` False) and their steps are ignored.
        preset, config, phase, action_type, overrides: as for `CrowdNavEnv`.
        prefetch: draw upcoming cases in a helper process (the same cases; default: from 15 humans and
            8 envs on, see `PREFETCH_FROM_HUMANS`).

    Info keys (each with its `_key` mask): `event` (names), `d_min`, `time` (episode time at the end of
    the step), `seed` (of the episode the step belonged to), `active`, and for ended envs `final_obs`,
    `final_info`.

    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(
        self, num_envs: int, seeds: Iterable[int] | None = None, preset: str = "crowdnav",
        config: SimConfig | None = None, phase: str = "train", action_type: str = "discrete",
        prefetch: bool | None = None, **overrides: Any,
    ) -> None:
        if not isinstance(num_envs, int) or num_envs < 1:
            raise ConfigError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        self.cfg = env_config(preset, config, overrides)
        self.prefetch = (self.cfg.human_num >= PREFETCH_FROM_HUMANS and num_envs >= PREFETCH_FROM_ENVS
                         if prefetch is None else bool(prefetch))
        self.num_envs = num_envs
        self.phase = phase
        self.action_type = action_type
        self.single_observation_space = observation_space(self.cfg)
        self.single_action_space = action_space(self.cfg, action_type)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.slots = human_slots(self.cfg)
        self.segment_rows = segment_slots(self.cfg)
        self._redraw = True
        self._seeds: Iterator[int] = iter(seeds) if seeds is not None else count(PHASE_OFFSETS[phase])
        self._driver: EpisodeDriver | None = None
        self._restart(self._seeds)
        self.episode_seeds = np.full(num_envs, -1)
        self.active = np.zeros(num_envs, dtype=bool)

    def _restart(self, seeds: Iterator[int]) -> None:
        if self._driver is not None:
            self._driver.close()
        self._driver = EpisodeDriver(self.cfg, ((seed, seed) for seed in seeds), self.num_envs, self.phase,
                                     prefetch=self.num_envs if self.prefetch else 0, redraw=self._redraw)
        self.sim = self._driver.sim

    def _start(self, envs: list[int]) -> None:
        """Start the next seeds in `envs`; an env left without one idles."""
        started = self._driver.start(envs)
        self.active[envs] = False
        self.active[started] = True
        self.episode_seeds[started] = [self._driver.playing[b][1] for b in started]

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start every env on the next seeds of the stream.

        `seed=s` restarts the stream at s, s + 1, ...; `options={"phase": p, "case": k}` at case k of phase p.
        Seeds of a stream never fail for a crowd that fits (a slow one moves to a derived seed with a
        `RedrawWarning`, `aemcarl.sim.simulator.redrawable_case`); case k of a phase is CrowdNav's, unchanged.
        """
        options = dict(options or {})
        for key in options:
            if key not in RESET_OPTIONS:
                raise unknown_name("reset option", key, RESET_OPTIONS)
        if "phase" in options:
            case_seed(options["phase"], 0)  # a known phase, or the one-line error
            self.phase = options["phase"]
        self._redraw = "case" not in options
        if "case" in options:
            seed = case_seed(self.phase, int(options["case"]))
        if seed is not None:
            self._seeds = count(int(seed))
            self._restart(self._seeds)
        elif "phase" in options:
            self._seeds = count(PHASE_OFFSETS[self.phase])
            self._restart(self._seeds)
        self._start(list(range(self.num_envs)))
        if not self.active.any():
            raise ConfigError("no seeds to play")
        return self.observations(), {"seed": self.episode_seeds.copy(), "_seed": self.active.copy()}

    def observations(self) -> dict[str, np.ndarray]:
        """Stacked observations (robot (B, 9), humans (B, N, 5), human_mask (B, N))."""
        return observations_of(self.sim.state, self.slots, self.segment_rows)

    def step(self, actions: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict]:
        """Step all envs with discrete indices (B,) or raw actions (B, 2)."""
        actions = np.asarray(actions)
        command = self.sim.actions[actions.astype(int)] if self.action_type == "discrete" else actions
        result, ended = self._driver.step(command.reshape(self.num_envs, 2))
        terminated, truncated = terminated_truncated(result.event)
        every = np.ones(self.num_envs, dtype=bool)
        info: dict[str, Any] = {
            "event": np.array([event_name(e) for e in result.event]), "_event": every,
            "d_min": result.d_min, "_d_min": every,
            "time": self.sim.state.time.copy(), "_time": every,
            "seed": self.episode_seeds.copy(), "_seed": every,
            "active": self.active.copy(), "_active": every,
        }
        if ended:
            final = self.observations()
            for b in ended:
                last = {"event": info["event"][b], "seed": int(info["seed"][b])}
                info = self._add_info(info, {"final_obs": {k: v[b] for k, v in final.items()}, "final_info": last}, b)
            self._start(ended)
        return self.observations(), result.reward, terminated, truncated, info

    def close_extras(self, **kwargs: Any) -> None:
        """Stop the case-drawing helper process, if any."""
        self._driver.close()
