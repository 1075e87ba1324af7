"""Time and peak memory of the simulator and of one AEMCARL decision as the crowd grows; a soak loop.

    python benchmarks/scale.py [--json] [--humans 0,1,20,50,100,200] [--soak 3000]

Scenes are built directly (no rejection sampling: CrowdNav's 4 m circle cannot hold 50 people):
N humans on a square grid of 1.5 m pitch crossing to the mirrored side, the robot crossing the
middle. Each crowd size runs in a fresh process, so "peak RSS" is what that work alone needs above
an idle process that imported the same modules. Per-step cost of ORCA and of the collision sweep is
linear in neighbours (ORCA keeps at most 10), so the simulator should grow ~linearly; AEMCARL's
transformer attends every token to every token, so its decision grows quadratically by design.
The soak plays many short episodes with resets through the Gymnasium env and reports the RSS
after a warm-up and at the end.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys

CHILD = r'''
import json, resource, sys, time
import numpy as np
import torch
torch.set_num_threads(1)
from aemcarl.policies.loading import load_policy
from aemcarl.sim import Case, CrowdSim, make_config

n, mode = int(sys.argv[1]), sys.argv[2]
side = max(1, int(np.ceil(np.sqrt(n))))
grid = [(-0.75 * (side - 1) + 1.5 * (i % side), -0.75 * (side - 1) + 1.5 * (i // side)) for i in range(n)]
humans = np.array([[x + 2.0, y, -x - 2.0, -y, 0.3, 1.0] for x, y in grid]).reshape(n, 6)
reach = 1.5 * side + 4
case = Case(robot=np.array([0.0, -reach, 0.0, reach, 0.3, 1.0]), humans=humans)
cfg = make_config("paper", human_num=n, time_limit=1000.0)
sim = CrowdSim(cfg)
sim.reset([case])
policy, _ = load_policy("aemcarl", cfg)
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
if mode == "idle":
    print(json.dumps({"rss_kb": before})); sys.exit()
sim.step(np.zeros((1, 2))); policy.act_batch(sim)  # warm-up: compile and first forward
reps = 30
start = time.perf_counter()
for _ in range(reps):
    sim.human_step(); sim._human_step = None
step_ms = (time.perf_counter() - start) / reps * 1000
start = time.perf_counter()
for _ in range(reps):
    policy.act_batch(sim)
decision_ms = (time.perf_counter() - start) / reps * 1000
print(json.dumps({"humans": n, "human_step_ms": step_ms, "decision_ms": decision_ms,
                  "rss_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
'''


def measure(humans: int, mode: str = "run") -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, str(humans), mode], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def soak(episodes: int) -> dict:
    """RSS (kB) after 10% of `episodes` short episodes and after all of them (Gymnasium env, random actions)."""
    import gymnasium as gym
    import numpy as np

    import aemcarl  # noqa: F401  (registers the env)

    env = gym.make("aemcarl/CrowdNav-v0", preset="paper", human_num=5, time_limit=4.0)
    rng = np.random.default_rng(0)
    marks = {}
    for k in range(episodes):
        env.reset(seed=k)
        done = False
        while not done:
            _, _, terminated, truncated, _ = env.step(int(rng.integers(81)))
            done = terminated or truncated
        if k + 1 == max(1, episodes // 10):
            marks["after_warmup_kb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    marks["at_end_kb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    marks["episodes"] = episodes
    return marks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--humans", default="0,1,20,50,100,200")
    parser.add_argument("--soak", type=int, default=3000, help="episodes of the soak loop (0: none)")
    args = parser.parse_args()
    idle = measure(0, "idle")["rss_kb"]
    rows = []
    for n in (int(h) for h in args.humans.split(",")):
        row = measure(n)
        row["extra_rss_mb"] = (row.pop("rss_kb") - idle) / 1024
        rows.append(row)
    growth = {}
    big = [r for r in rows if r["humans"] >= 20]
    if len(big) >= 2:
        a, b = big[0], big[-1]
        for key in ("human_step_ms", "decision_ms"):
            growth[key] = math.log(b[key] / a[key]) / math.log(b["humans"] / a["humans"])
    result = {"rows": rows, "growth_exponent": growth, "soak": soak(args.soak) if args.soak else None}
    if args.json:
        print(json.dumps(result))
        return
    print("| humans | human step (ms) | AEMCARL decision (ms) | peak RSS above idle (MB) |\n|---|---|---|---|")
    for r in rows:
        print(f"| {r['humans']} | {r['human_step_ms']:.3f} | {r['decision_ms']:.2f} | {r['extra_rss_mb']:.1f} |")
    for key, exponent in growth.items():
        print(f"{key}: time ~ N^{exponent:.2f} between {big[0]['humans']} and {big[-1]['humans']} humans")
    if result["soak"]:
        s = result["soak"]
        print(f"soak: {s['episodes']} episodes, peak RSS {s['after_warmup_kb'] / 1024:.1f} MB after the first 10%, "
              f"{s['at_end_kb'] / 1024:.1f} MB at the end")


if __name__ == "__main__":
    main()
