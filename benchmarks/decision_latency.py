"""Median time of one `act()` decision (81-candidate lookahead included), one thread.

    python benchmarks/decision_latency.py --policy sarl --humans 5 [--json] [--checkpoint PATH]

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default="sarl")
    parser.add_argument("--humans", type=int, default=5)
    parser.add_argument("--preset", default="crowdnav")
    parser.add_argument("--checkpoint", default=None, help="weights (default: shipped, else untrained)")
    parser.add_argument("--decisions", type=int, default=300)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = make_config(args.preset, human_num=args.humans)
    try:
        policy, _ = load_policy(args.policy, cfg, args.checkpoint)
    except Exception:  # timing does not need trained weights
        policy = build_value_policy(args.policy, cfg)
        policy.model.eval()
    gflops = matmul_gflops()
    sim = CrowdSim(cfg)
    times, case = [], 0
    sim.reset([sample_episode(cfg, "test", case)[1]])
    for _ in range(20):  # warm-up (numba, torch allocator)
        policy.act_batch(sim)
    while len(times) < args.decisions:
        start = time.perf_counter()
        action = policy.act_batch(sim)
        times.append(time.perf_counter() - start)
        result = sim.step(action)
        if result.event[0] >= 2:
            case += 1
            sim.reset([sample_episode(cfg, "test", case)[1]])
    ms = np.array(times) * 1000
    count = 0
    if isinstance(policy, ValuePolicy):
        sim.reset([sample_episode(cfg, "test", 0)[1]])
        look = policy.look_ahead(sim)
        count = flops(lambda: policy.candidate_values(look))
    out = {"mflop": count / 1e6, "matmul_gflops": gflops,
           "median_over_floor": float(np.median(ms)) / floor_ms(count, gflops) if count else None,
           "policy": args.policy, "humans": args.humans, "median_ms": float(np.median(ms)),
           "p90_ms": float(np.percentile(ms, 90)), "decisions": len(ms), "threads": torch.get_num_threads(),
           "lookahead": policy.lookahead_model if isinstance(policy, ValuePolicy) else None}
    if args.json:
        print(json.dumps(out))
    else:
        ratio = f"{out['median_over_floor']:.1f}" if out["median_over_floor"] else "-"
        print(f"single-thread fp32 matmul: {gflops:.1f} GFLOP/s (this run)\n"
              f"| policy | humans | median ms | p90 ms | MFLOP | median / floor |\n|---|---|---|---|---|---|\n"
              f"| {args.policy} | {args.humans} | {out['median_ms']:.2f} | {out['p90_ms']:.2f} | "
              f"{out['mflop']:.0f} | {ratio} |")


if __name__ == "__main__":
    main()
