"""Train Stable-Baselines3's PPO on aemcarl's batched crowd env, then evaluate it on the seeded test cases.

    pip install 'aemcarl[sb3]'
    python examples/sb3_ppo.py --humans 0-1 --steps 500000 --out runs/ppo.zip

PPO sees the planner's robot-centric rows (`RobotCentricVector`, flattened) and picks one of
CrowdNav's 81 (speed, heading) actions *relative to the goal direction* (`GoalFrameActionsVector`:
the observation is rotated so the goal is along +x, so the actions must be too). Training runs on
`BatchedCrowdEnv` (one simulator steps all envs) through a small adapter to SB3's `VecEnv` API.
The env's reward is CrowdNav's (+1 at the goal only), which PPO from scratch rarely finds 8 m
away, so training adds the progress made toward the goal each step, d(s) - d(s'), also on the
step that ends in a collision (a crash forfeits the progress still to make). Evaluation uses the
env's own reward and outcomes on CrowdNav's test cases, through the single env and the same
wrappers.

`--humans` is a crowd size or a range A-B (each episode draws its crowd in [A, B]). Measured figures
are in the README's Gymnasium section; `tests/examples/test_sb3.py` runs the learning test
(slow-marked) and a CI smoke test on a few thousand steps.
"""

from __future__ import annotations

import argparse
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnv

import aemcarl  # noqa: F401  (registers aemcarl/CrowdNav-v0)
from aemcarl.envs.batched import BatchedCrowdEnv
from aemcarl.envs.wrappers import GoalFrameActions, GoalFrameActionsVector, RobotCentric, RobotCentricVector


class SB3CrowdVecEnv(VecEnv):
    """A Gymnasium vector env (rows observations, `SAME_STEP` autoreset) behind SB3's `VecEnv` API.

    Adds the progress reward d(s) - d(s') (d: distance to goal, column 0 of the rows) when `progress`.
    """

    def __init__(self, env: gym.vector.VectorEnv, progress: bool = True) -> None:
        self.env, self.progress = env, progress
        rows = env.single_observation_space
        flat = gym.spaces.Box(-np.inf, np.inf, shape=(int(np.prod(rows.shape)),), dtype=np.float32)
        super().__init__(env.num_envs, flat, env.single_action_space)
        self._actions: np.ndarray | None = None
        self._distance = np.zeros(env.num_envs)

    def reset(self) -> np.ndarray:  # noqa: D102
        observation, _ = self.env.reset(seed=self._seeds[0] if self._seeds else None)
        self._seeds = []
        self._distance = observation[:, 0, 0].astype(np.float64)
        return observation.reshape(self.num_envs, -1)

    def step_async(self, actions: np.ndarray) -> None:  # noqa: D102
        self._actions = actions

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:  # noqa: D102
        observation, reward, terminated, truncated, info = self.env.step(self._actions)
        done = terminated | truncated
        reached = observation[:, 0, 0].astype(np.float64)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for b in np.flatnonzero(done):
            final = info["final_obs"][b]
            reached[b] = final[0, 0]
            infos[b] = {"terminal_observation": final.reshape(-1), "TimeLimit.truncated": bool(truncated[b]),
                        "event": info["final_info"]["event"][b]}
        shaped = reward + (self._distance - reached if self.progress else 0.0)
        self._distance = observation[:, 0, 0].astype(np.float64)
        return observation.reshape(self.num_envs, -1), shaped.astype(np.float32), done, infos

    def close(self) -> None:  # noqa: D102
        self.env.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list:  # noqa: D102
        return [getattr(self.env, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:  # noqa: D102
        setattr(self.env, attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any) -> list:  # noqa: D102
        return [getattr(self.env, method_name)(*args, **kwargs)] * len(self._indices(indices))

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:  # noqa: D102
        return [False] * len(self._indices(indices))

    def _indices(self, indices: Any) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        return [indices] if isinstance(indices, int) else list(indices)


def crowd(humans: int | str) -> dict[str, int]:
    """Env keywords of a crowd size N or a range "A-B"."""
    low, _, high = str(humans).partition("-")
    return {"human_num": int(high), "human_num_min": int(low)} if high else {"human_num": int(low)}


def make_vec_env(humans: int | str, num_envs: int = 8, progress: bool = True) -> SB3CrowdVecEnv:
    """The training envs: `num_envs` CrowdNav train episodes at a time, rows in, goal-frame actions out."""
    env = BatchedCrowdEnv(num_envs, action_type="continuous", **crowd(humans))
    return SB3CrowdVecEnv(RobotCentricVector(GoalFrameActionsVector(env)), progress)


def make_env(humans: int | str) -> gym.Env:
    """One env with the same observations and actions (for evaluation on seeded test cases)."""
    env = gym.make("aemcarl/CrowdNav-v0", action_type="continuous", **crowd(humans))
    return gym.wrappers.FlattenObservation(RobotCentric(GoalFrameActions(env)))


def evaluate(model: Any, humans: int | str, cases: int) -> dict[str, float]:
    """Outcome rates of the greedy policy on test cases 0..cases-1 (the env's own reward and outcomes)."""
    env = make_env(humans)
    counts = {"success": 0, "collision": 0, "timeout": 0}
    for case in range(cases):
        observation, _ = env.reset(options={"phase": "test", "case": case})
        done = False
        while not done:
            action, _ = model.predict(observation, deterministic=True)
            observation, _, terminated, truncated, info = env.step(int(action))
            done = terminated or truncated
        counts[info["event"]] += 1
    return {event: n / cases for event, n in counts.items()}


def train(humans: int | str, steps: int, seed: int = 0, num_envs: int = 8) -> Any:
    """PPO (SB3 defaults but for the rollout size) on the batched env with the progress reward."""
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    envs = make_vec_env(humans, num_envs)
    envs.seed(seed)
    model = PPO("MlpPolicy", envs, n_steps=128, batch_size=256, learning_rate=3e-4, gamma=0.99, ent_coef=0.01,
                seed=seed, verbose=0)
    return model.learn(total_timesteps=steps)


def main() -> None:
    """Train, optionally save, and print the test outcome rates."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--humans", default="0-1", help="crowd size N or range A-B (default 0-1)")
    parser.add_argument("--steps", type=int, default=300_000)
    parser.add_argument("--cases", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, help="save the model (.zip)")
    args = parser.parse_args()
    model = train(args.humans, args.steps, args.seed)
    if args.out:
        model.save(args.out)
    rates = evaluate(model, args.humans, args.cases)
    print(f"PPO, {args.steps} steps, humans {args.humans}, seed {args.seed}, {args.cases} test cases: "
          + ", ".join(f"{k} {v:.3f}" for k, v in rates.items()))


if __name__ == "__main__":
    main()
