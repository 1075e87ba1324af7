"""p50 / p99 of `Navigator.act()` at 0 / 5 / 20 / 50 people, torch and onnxruntime, one thread.

    python benchmarks/navigator_latency.py [--policy aemcarl] [--people 0 5 20 50] [--decisions 300] [--json]

What a robot's control loop pays per decision: input checks, the 81-candidate lookahead and the
value network. Each row carries the network's FLOPs at that crowd, the machine's single-thread
matmul GFLOP/s measured in the same run and p50 / floor (see benchmarks/floor.py). Target for
AEMCARL: p99 <= 10 ms at 20 people. States: the robot among people placed uniformly within 5 m,
walking at up to 1 m/s, a fresh draw per decision (seeded).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from aemcarl.deploy import Navigator, RobotState
from aemcarl.deploy.navigator import human_rows, robot_row
from aemcarl.policies.base import state_from_observation
from aemcarl.sim.simulator import lookahead
from floor import floor_ms, flops, matmul_gflops
from table import print_rows


def scene(rng: np.random.Generator, people: int) -> tuple[RobotState, np.ndarray]:
    """The robot near the origin heading for a goal 8 m away, `people` around it."""
    robot = RobotState(position=tuple(rng.uniform(-1, 1, 2)), velocity=tuple(rng.uniform(-0.5, 0.5, 2)),
                       goal=(0.0, 8.0))
    angle, radius = rng.uniform(0, 2 * np.pi, people), 0.8 + rng.uniform(0, 4.2, people)
    speed, heading = rng.uniform(0, 1, people), rng.uniform(0, 2 * np.pi, people)
    humans = np.c_[radius * np.cos(angle), radius * np.sin(angle), speed * np.cos(heading), speed * np.sin(heading),
                   np.full(people, 0.3)]
    return robot, humans


def network_flops(nav: Navigator, policy_name: str, people: int) -> int:
    """FLOPs of the value network over the 81 candidates of one decision among `people`."""
    from aemcarl.deploy.navigator import load_value_policy

    policy, _, _ = load_value_policy(policy_name)
    robot, humans = scene(np.random.default_rng(0), people)
    state = state_from_observation({"robot": robot_row(robot), "humans": human_rows(humans)})
    look = lookahead(state, policy.actions, policy.cfg, policy.reward_fn)
    return flops(lambda: policy.candidate_values(look))


def measure(nav: Navigator, people: int, decisions: int) -> dict:
    rng = np.random.default_rng(people)
    scenes = [scene(rng, people) for _ in range(decisions + 20)]
    for robot, humans in scenes[:20]:
        nav.act(robot, humans)
    times = []
    for robot, humans in scenes[20:]:
        start = time.perf_counter()
        nav.act(robot, humans)
        times.append(time.perf_counter() - start)
    ms = np.array(times) * 1e3
    return {"p50_ms": float(np.percentile(ms, 50)), "p99_ms": float(np.percentile(ms, 99)),
            "max_ms": float(ms.max())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default="aemcarl")
    parser.add_argument("--people", type=int, nargs="+", default=[0, 5, 20, 50])
    parser.add_argument("--backends", nargs="+", default=["torch", "onnx"])
    parser.add_argument("--decisions", type=int, default=300)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(1)
    gflops = matmul_gflops()
    rows = []
    for backend in args.backends:
        start = time.perf_counter()
        nav = Navigator.from_checkpoint(args.policy, backend=backend)
        built = time.perf_counter() - start
        robot, humans = scene(np.random.default_rng(99), 5)
        start = time.perf_counter()
        nav.act(robot, humans)
        first = (time.perf_counter() - start) * 1e3
        for people in args.people:
            count = network_flops(nav, args.policy, people)
            row = {"policy": args.policy, "backend": backend, "people": people, **measure(nav, people, args.decisions),
                   "mflop": count / 1e6, "floor_ms": floor_ms(count, gflops), "matmul_gflops": gflops,
                   "construct_s": built, "first_act_ms": first}
            row["p50_over_floor"] = row["p50_ms"] / row["floor_ms"] if row["floor_ms"] > 0 else float("nan")
            rows.append(row)
    if not args.json:
        print(f"single-thread fp32 matmul: {gflops:.1f} GFLOP/s (this run)")
    print_rows(rows, [("policy", "{policy}"), ("backend", "{backend}"), ("people", "{people}"),
                      ("p50 ms", "{p50_ms:.2f}"), ("p99 ms", "{p99_ms:.2f}"), ("MFLOP", "{mflop:.0f}"),
                      ("floor ms", "{floor_ms:.2f}"), ("p50 / floor", "{p50_over_floor:.1f}"),
                      ("first act() ms", "{first_act_ms:.1f}")], args.json, align="---")


if __name__ == "__main__":
    main()
