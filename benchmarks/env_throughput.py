"""Env steps per second with the ORCA robot: single env and batched, plus reset time.

    python benchmarks/env_throughput.py [--json] [--seconds 3] [--gym]

CrowdNav, measured once on a 2-core machine of this project (dated figures, not same-run ratios):
6,700 steps/s at 5 humans, 1,560 at 10, 84 at 20, and ~200 ms per reset at 20 humans.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from aemcarl.policies import OrcaPolicy
from aemcarl.sim import CrowdSim, make_config, sample_episode
from aemcarl.sim.dynamics import is_terminal

CROWDNAV_STEPS_PER_S = {5: 6700, 10: 1560, 20: 84}


def steps_per_second(humans: int, batch: int, seconds: float) -> float:
    cfg = make_config("crowdnav", human_num=humans)
    sim = CrowdSim(cfg, batch_size=batch)
    policy = OrcaPolicy(cfg.time_step)
    case = 0
    sim.reset([sample_episode(cfg, "train", case + b)[1] for b in range(batch)])
    case += batch
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        result = sim.step(policy.act_batch(sim))
        steps += batch
        done = np.flatnonzero(is_terminal(result.event))
        if done.size:
            sim.reset([sample_episode(cfg, "train", case + i)[1] for i in range(done.size)], done)
            case += done.size
    return steps / (time.perf_counter() - start)


def _straight(robot: np.ndarray) -> np.ndarray:
    """(B, 2) velocities straight to the goal at v_pref from robot rows (B, 9)."""
    offset = robot[:, 5:7] - robot[:, 0:2]
    return offset / np.maximum(np.linalg.norm(offset, axis=1, keepdims=True), 1e-9) * robot[:, 7:8]


def gym_paths(humans: int, seconds: float, batch: int) -> dict:
    """Steps/s of the straight-to-goal robot through the core (CrowdSim, B = 1), gym.make and make_vec (B)."""
    import gymnasium as gym

    import aemcarl  # noqa: F401  (registers the env)

    cfg = make_config("crowdnav", human_num=humans)
    sim, seed = CrowdSim(cfg), 2000
    sim.reset([sample_episode(cfg, "train", 0)[1]])
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        result = sim.step(_straight(sim.state.robot_rows()))
        steps += 1
        if is_terminal(result.event[0]):
            seed += 1
            sim.reset([sample_episode(cfg, "train", seed - 2000)[1]])
    core = steps / (time.perf_counter() - start)
    env = gym.make("aemcarl/CrowdNav-v0", human_num=humans, action_type="continuous")
    obs, _ = env.reset(seed=2000)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        obs, _, terminated, truncated, _ = env.step(_straight(obs["robot"][None])[0])
        steps += 1
        if terminated or truncated:
            obs, _ = env.reset()
    single = steps / (time.perf_counter() - start)
    envs = gym.make_vec("aemcarl/CrowdNav-v0", num_envs=batch, vectorization_mode="vector_entry_point",
                        human_num=humans, action_type="continuous")
    obs, _ = envs.reset(seed=2000)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        obs, *_ = envs.step(_straight(obs["robot"]))
        steps += batch
    vector = steps / (time.perf_counter() - start)
    envs.close()
    return {"humans": humans, "core_steps_per_s": core, "gym_steps_per_s": single, "vector_steps_per_s": vector,
            "batch": batch, "core_over_gym": core / single, "vector_over_gym": vector / single}


def reset_ms(humans: int, count: int = 20) -> float:
    cfg = make_config("crowdnav", human_num=humans)
    start = time.perf_counter()
    for k in range(count):
        sample_episode(cfg, "test", k)
    return (time.perf_counter() - start) / count * 1000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--batch", type=int, default=64)
    parser.add_argument("--gym", action="store_true",
                        help="time the straight-to-goal robot through the core, gym.make and make_vec instead")
    args = parser.parse_args()
    if args.gym:
        rows = [gym_paths(humans, args.seconds, args.batch) for humans in (5, 10, 20)]
        if args.json:
            print(json.dumps({"rows": rows}))
            return
        print(f"| humans | core steps/s | gym.make steps/s | make_vec (B={args.batch}) steps/s | core / gym | "
              "vector / gym |\n|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {r['humans']} | {r['core_steps_per_s']:,.0f} | {r['gym_steps_per_s']:,.0f} | "
                  f"{r['vector_steps_per_s']:,.0f} | {r['core_over_gym']:.2f} | {r['vector_over_gym']:.1f} |")
        print("(targets: core / gym <= 1.5; vector / gym >= 3 at 20 humans; one run, same machine)")
        return
    rows = []
    for humans in (5, 10, 20):
        single = steps_per_second(humans, 1, args.seconds)
        batched = steps_per_second(humans, args.batch, args.seconds)
        base = CROWDNAV_STEPS_PER_S[humans]
        rows.append({"humans": humans, "single_steps_per_s": single, "batched_steps_per_s": batched,
                     "batch": args.batch, "crowdnav_steps_per_s": base,
                     "single_speedup": single / base, "batched_speedup": batched / base})
    result = {"rows": rows, "reset_ms_20_humans": reset_ms(20)}
    if args.json:
        print(json.dumps(result))
        return
    print(f"| humans | single env steps/s | batched (B={args.batch}) steps/s | CrowdNav | single x | batched x |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['humans']} | {r['single_steps_per_s']:,.0f} | {r['batched_steps_per_s']:,.0f} | "
              f"{r['crowdnav_steps_per_s']:,} | {r['single_speedup']:.1f} | {r['batched_speedup']:.1f} |")
    print(f"\nreset at 20 humans: {result['reset_ms_20_humans']:.1f} ms (CrowdNav ~200 ms)")


if __name__ == "__main__":
    main()
