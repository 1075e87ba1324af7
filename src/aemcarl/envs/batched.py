"""`BatchedCrowdEnv`: B CrowdNav envs stepped together by one `CrowdSim`, same-step autoreset.

Env b of the batch plays exactly the episodes a single `CrowdNavEnv` would play with the same
seeds: both call the same simulator functions, one with B = 1.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Any

import numpy as np
from gymnasium import spaces

from aemcarl.envs.crowd_env import human_slots, observation_space, observations_of
from aemcarl.errors import ConfigError
from aemcarl.sim.config import SimConfig, make_config
from aemcarl.sim.dynamics import OUTCOME_NAMES, Event
from aemcarl.sim.simulator import CrowdSim, sample_seeded


class BatchedCrowdEnv:
    """B envs of one config; an env that ends restarts at once with the next seed of `seeds`.

    `step` returns observations, rewards, terminated, truncated (all leading dim B) and an info
    dict of arrays: `event` (names), `d_min`, `time` (episode time at the end of the step), `seed`
    (of the episode the step belonged to), and, for envs that ended, the episode's final
    observation under `final_observation`.
    """

    def __init__(
        self, num_envs: int, seeds: Iterable[int], preset: str = "crowdnav", config: SimConfig | None = None,
        phase: str = "train", action_type: str = "discrete", **overrides: Any,
    ) -> None:
        self.cfg = config if config is not None else make_config(preset, **overrides)
        self.num_envs = num_envs
        self.phase = phase
        self.action_type = action_type
        self.sim = CrowdSim(self.cfg, batch_size=num_envs)
        self.slots = human_slots(self.cfg)
        self.single_observation_space = observation_space(self.cfg)
        self.single_action_space = spaces.Discrete(len(self.sim.actions))
        self._seeds: Iterator[int] = iter(seeds)
        self.episode_seeds = np.full(num_envs, -1)
        self.active = np.ones(num_envs, dtype=bool)

    def _next_seed(self) -> int | None:
        return next(self._seeds, None)

    def _start(self, indices: list[int]) -> None:
        cases, targets = [], []
        for b in indices:
            seed = self._next_seed()
            if seed is None:  # seeds exhausted: the env idles (its steps are ignored)
                self.active[b] = False
                continue
            self.episode_seeds[b] = seed
            cases.append(sample_seeded(self.cfg, seed, self.phase))
            targets.append(b)
        if cases:
            self.sim.reset(cases, targets)

    def reset(self) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        """Start every env on the next seeds."""
        self.active[:] = True
        self._start(list(range(self.num_envs)))
        if not self.active.any():
            raise ConfigError("no seeds to play")
        return self.observations(), {"seed": self.episode_seeds.copy()}

    def observations(self) -> dict[str, np.ndarray]:
        """Stacked observations (robot (B, 9), humans (B, N, 5), human_mask (B, N))."""
        return observations_of(self.sim.state, self.slots)

    def step(self, actions: np.ndarray):
        """Step all envs with discrete indices (B,) or raw actions (B, 2)."""
        actions = np.asarray(actions)
        command = self.sim.actions[actions.astype(int)] if self.action_type == "discrete" else actions
        result = self.sim.step(command.reshape(self.num_envs, 2))
        event = result.event
        terminated = (event == Event.SUCCESS) | (event == Event.COLLISION)
        truncated = event == Event.TIMEOUT
        info: dict[str, Any] = {
            "event": np.array([OUTCOME_NAMES.get(Event(e), Event(e).name.lower()) for e in event]),
            "d_min": result.d_min,
            "time": self.sim.state.time.copy(),
            "seed": self.episode_seeds.copy(),
            "active": self.active.copy(),
        }
        done = np.flatnonzero((terminated | truncated) & self.active)
        if done.size:
            final = self.observations()
            info["final_observation"] = {k: v[done] for k, v in final.items()}
            info["final_index"] = done
            self._start(done.tolist())
        return self.observations(), result.reward, terminated, truncated, info
