"""`BatchedCrowdEnv`: B CrowdNav envs stepped together by one `CrowdSim`, same-step autoreset.

Env b of the batch plays exactly the episodes a single `CrowdNavEnv` would play with the same
seeds: both call the same simulator functions, one with B = 1.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
from gymnasium import spaces

from aemcarl.envs.crowd_env import human_slots, observation_space, observations_of
from aemcarl.errors import ConfigError
from aemcarl.sim.config import SimConfig, make_config
from aemcarl.sim.driver import EpisodeDriver
from aemcarl.sim.dynamics import event_name, terminated_truncated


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
        self._driver = EpisodeDriver(self.cfg, ((seed, seed) for seed in seeds), num_envs, phase)
        self.sim = self._driver.sim
        self.slots = human_slots(self.cfg)
        self.single_observation_space = observation_space(self.cfg)
        self.single_action_space = spaces.Discrete(len(self.sim.actions))
        self.episode_seeds = np.full(num_envs, -1)
        self.active = np.ones(num_envs, dtype=bool)

    def _start(self, envs: list[int]) -> None:
        """Start the next seeds in `envs`; an env left without one idles (its steps are ignored)."""
        started = self._driver.start(envs)
        self.active[envs] = False
        self.active[started] = True
        self.episode_seeds[started] = [self._driver.playing[b][1] for b in started]

    def reset(self) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        """Start every env on the next seeds."""
        self._start(list(range(self.num_envs)))
        if not self.active.any():
            raise ConfigError("no seeds to play")
        return self.observations(), {"seed": self.episode_seeds.copy()}

    def observations(self) -> dict[str, np.ndarray]:
        """Stacked observations (robot (B, 9), humans (B, N, 5), human_mask (B, N))."""
        return observations_of(self.sim.state, self.slots)

    def step(self, actions: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict]:
        """Step all envs with discrete indices (B,) or raw actions (B, 2)."""
        actions = np.asarray(actions)
        command = self.sim.actions[actions.astype(int)] if self.action_type == "discrete" else actions
        result, ended = self._driver.step(command.reshape(self.num_envs, 2))
        terminated, truncated = terminated_truncated(result.event)
        info: dict[str, Any] = {
            "event": np.array([event_name(e) for e in result.event]),
            "d_min": result.d_min,
            "time": self.sim.state.time.copy(),
            "seed": self.episode_seeds.copy(),
            "active": self.active.copy(),
        }
        if ended:
            done = np.array(ended)
            final = self.observations()
            info["final_observation"] = {k: v[done] for k, v in final.items()}
            info["final_index"] = done
            self._start(ended)
        return self.observations(), result.reward, terminated, truncated, info
