"""Train Stable-Baselines3's PPO on aemcarl's crowd-navigation env, then evaluate it on the seeded test cases.

    pip install 'aemcarl[sb3]'
    python examples/sb3_ppo.py --humans 1 --steps 60000 --out runs/ppo.zip

Measured (one run each, seed 0, 100 or 50 test cases, 1 human): 60,000 steps (31 s) reach 0.66 success,
150,000 steps 0.52: not yet the >= 0.90 a learning test should demand (issue 15 keeps it open).

Observations are the planner's robot-centric rows (`RobotCentric`, flattened); actions CrowdNav's 81
discrete ones. The env's reward is CrowdNav's (+1 at the goal only), which PPO from scratch rarely
finds 8 m away, so training adds a potential-based progress term (Ng et al., 1999: it leaves the
optimal policy unchanged): gamma * phi(s') - phi(s) with phi = -distance to goal. Evaluation uses the
env's own reward and CrowdNav's test cases.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import aemcarl  # noqa: F401  (registers aemcarl/CrowdNav-v0)
from aemcarl.envs.wrappers import RobotCentric


class ProgressReward(gym.Wrapper):
    """Adds gamma * phi(s') - phi(s), phi(s) = -(distance to goal) x `scale`, to the env's reward."""

    def __init__(self, env: gym.Env, gamma: float = 0.99, scale: float = 1.0) -> None:
        super().__init__(env)
        self.gamma, self.scale = gamma, scale

    def _phi(self) -> float:
        robot = self.env.unwrapped.sim.state.robot_rows()[0]
        return -float(np.hypot(robot[5] - robot[0], robot[6] - robot[1])) * self.scale

    def reset(self, **kwargs):  # noqa: ANN003, D102
        observation, info = self.env.reset(**kwargs)
        self._last = self._phi()
        return observation, info

    def step(self, action):  # noqa: ANN001, D102
        observation, reward, terminated, truncated, info = self.env.step(action)
        now = 0.0 if terminated else self._phi()
        shaped = reward + self.gamma * now - self._last
        self._last = now
        return observation, shaped, terminated, truncated, info


def make_env(humans: int, shaped: bool) -> gym.Env:
    """The env PPO sees: flattened robot-centric rows, with the progress reward when `shaped`."""
    env = gym.wrappers.FlattenObservation(RobotCentric(gym.make("aemcarl/CrowdNav-v0", human_num=humans)))
    return ProgressReward(env) if shaped else env


def evaluate(model: object, humans: int, cases: int) -> float:
    """Success rate of the greedy policy on test cases 0..cases-1 (the env's own reward and outcomes)."""
    env = make_env(humans, shaped=False)
    successes = 0
    for case in range(cases):
        observation, _ = env.reset(options={"phase": "test", "case": case})
        done = False
        while not done:
            action, _ = model.predict(observation, deterministic=True)
            observation, _, terminated, truncated, info = env.step(int(action))
            done = terminated or truncated
        successes += info["event"] == "success"
    return successes / cases


def train(humans: int, steps: int, seed: int = 0) -> object:
    """PPO on 8 envs (SB3's DummyVecEnv) with the progress reward."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    torch.set_num_threads(1)
    envs = make_vec_env(lambda: make_env(humans, shaped=True), n_envs=8, seed=seed)
    model = PPO("MlpPolicy", envs, n_steps=128, batch_size=256, learning_rate=3e-4, gamma=0.99, ent_coef=0.01,
                seed=seed, verbose=0)
    return model.learn(total_timesteps=steps)


def main() -> None:
    """Train, optionally save, and print the test success rate."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--humans", type=int, default=1)
    parser.add_argument("--steps", type=int, default=60_000)
    parser.add_argument("--cases", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, help="save the model (.zip)")
    args = parser.parse_args()
    model = train(args.humans, args.steps, args.seed)
    if args.out:
        model.save(args.out)
    print(f"PPO, {args.steps} steps, {args.humans} human(s): success {evaluate(model, args.humans, args.cases):.3f} "
          f"on {args.cases} test cases")


if __name__ == "__main__":
    main()
