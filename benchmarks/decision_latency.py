"""Median time of one `act()` decision (81-candidate lookahead included), one thread.

    python benchmarks/decision_latency.py --policy sarl --humans 5 [--json] [--checkpoint PATH]
    python benchmarks/decision_latency.py --policy aemcarl aemcarl@ensemble --humans 20 --preset paper

With several policies, each decides on the same states in turn (the first one drives the episodes), so
their times are paired and `vs first` is a ratio measured in one run.

CrowdNav's SARL `predict()`, measured once on a 2-core machine of this project (a dated figure, not a
same-run ratio): 57 ms at 5 humans, 270 ms at 20. Beside the time: the decision network's FLOPs
(FlopCounterMode over the candidates' forward), the single-thread fp32 matmul rate measured in the
same run and median / floor (benchmarks/floor.py). Targets: AEMCARL <= 3x at 20 humans, <= 4x at 5;
SARL <= 2x.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch

from aemcarl.policies.loading import load_policy
from aemcarl.policies.registry import build_value_policy
from aemcarl.policies.value_planner import ValuePolicy
from aemcarl.sim import CrowdSim, make_config, sample_episode
from floor import floor_ms, flops, matmul_gflops


def _load(name: str, cfg, checkpoint: str | None):
    try:
        policy, _ = load_policy(name, cfg, checkpoint)
    except Exception:  # timing does not need trained weights
        policy = build_value_policy(name, cfg)
        policy.model.eval()
    return policy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy", nargs="+", default=["sarl"], help="one or more policies, timed in turn")
    parser.add_argument("--humans", type=int, default=5)
    parser.add_argument("--preset", default="crowdnav")
    parser.add_argument("--checkpoint", default=None, help="weights of the first policy (default: shipped)")
    parser.add_argument("--decisions", type=int, default=300)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = make_config(args.preset, human_num=args.humans)
    policies = [_load(name, cfg, args.checkpoint if i == 0 else None) for i, name in enumerate(args.policy)]
    gflops = matmul_gflops()
    sim = CrowdSim(cfg)
    times: list[list[float]] = [[] for _ in policies]
    case = 0
    sim.reset([sample_episode(cfg, "test", case)[1]])
    for _ in range(20):  # warm-up (numba, torch allocator)
        for policy in policies:
            policy.act_batch(sim)
    while len(times[0]) < args.decisions:
        for policy, out in zip(policies, times, strict=True):
            start = time.perf_counter()
            chosen = policy.act_batch(sim)
            out.append(time.perf_counter() - start)
            if out is times[0]:
                action = chosen
        result = sim.step(action)
        if result.event[0] >= 2:
            case += 1
            sim.reset([sample_episode(cfg, "test", case)[1]])
    rows = []
    for name, policy, taken in zip(args.policy, policies, times, strict=True):
        ms = np.array(taken) * 1000
        count = 0
        if isinstance(policy, ValuePolicy):
            sim.reset([sample_episode(cfg, "test", 0)[1]])
            look = policy.look_ahead(sim)
            count = flops(lambda policy=policy, look=look: policy.candidate_values(look))
        rows.append({"mflop": count / 1e6, "matmul_gflops": gflops,
                     "median_over_floor": float(np.median(ms)) / floor_ms(count, gflops) if count else None,
                     "policy": name, "humans": args.humans, "median_ms": float(np.median(ms)),
                     "p90_ms": float(np.percentile(ms, 90)), "decisions": len(ms), "threads": torch.get_num_threads(),
                     "lookahead": policy.lookahead_model if isinstance(policy, ValuePolicy) else None,
                     "vs_first": float(np.median(ms) / np.median(np.array(times[0]) * 1000))})
    if args.json:
        print(json.dumps(rows[0] if len(rows) == 1 else rows))
        return
    print(f"single-thread fp32 matmul: {gflops:.1f} GFLOP/s (this run)\n"
          "| policy | humans | median ms | p90 ms | MFLOP | median / floor | vs first |\n|---|---|---|---|---|---|---|")
    for out in rows:
        ratio = f"{out['median_over_floor']:.1f}" if out["median_over_floor"] else "-"
        print(f"| {out['policy']} | {out['humans']} | {out['median_ms']:.2f} | {out['p90_ms']:.2f} | "
              f"{out['mflop']:.0f} | {ratio} | {out['vs_first']:.2f} |")


if __name__ == "__main__":
    main()
