"""Time of one RL gradient step (batch 100, Adam) and of one batched exploration forward, one thread.

    python benchmarks/train_step.py --policy aemcarl sarl --humans 5 [--compile] [--json]

The two dominate a training's wall clock (see a run manifest's `timers`): the gradient steps
(`train_batches` per episode) and the value network over every candidate of `num_envs` envs.
Beside each time: the operation's FLOPs (torch's FlopCounterMode; a gradient step counts forward and
backward), the machine's single-thread fp32 matmul rate measured in the same run, and time / floor
(benchmarks/floor.py). Targets: AEMCARL step <= 4x, forward <= 3x; SARL <= 2x at each.
`--compile` also times the step with the loss under `torch.compile` (Inductor), eager and compiled calls
alternating so that a change of machine speed hits both alike, and prints the compile's seconds.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch
from torch import nn

from aemcarl.policies.registry import build_value_policy
from aemcarl.sim import CrowdSim, make_config, sample_episode
from floor import floor_ms, flops, matmul_gflops


def _median_ms(fn, repeats: int) -> float:
    for _ in range(5):
        fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times) * 1000)


def _paired_ms(first, second, repeats: int) -> tuple[float, float]:
    """Median ms of two functions called in alternation (robust to a drift of the machine's speed)."""
    times: tuple[list[float], list[float]] = ([], [])
    for i in range(repeats + 5):
        for fn, out in ((first, times[0]), (second, times[1])):
            start = time.perf_counter()
            fn()
            if i >= 5:
                out.append(time.perf_counter() - start)
    return float(np.median(times[0]) * 1000), float(np.median(times[1]) * 1000)


def measure(policy_name: str, humans: int, batch: int, candidates: int, repeats: int,
            compiled: bool = False) -> dict:
    """Median ms of a gradient step on `batch` states and of an eval forward on `candidates` states."""
    cfg = make_config("paper", human_num=humans)
    policy = build_value_policy(policy_name, cfg)
    model = policy.model
    count = max(batch, candidates)
    sim = CrowdSim(cfg, batch_size=count)
    sim.reset([sample_episode(cfg, "train", case)[1] for case in range(count)])
    all_rows, all_mask = policy.state_rows(sim.state)  # the policy's own features of real start states
    rows, mask = all_rows[:batch], all_mask[:batch]
    values = torch.randn(batch, generator=torch.Generator().manual_seed(0))
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)

    def loss_of(rows: torch.Tensor, mask: torch.Tensor, values: torch.Tensor) -> torch.Tensor:
        return nn.functional.mse_loss(model(rows, mask), values)

    def step(loss_fn=loss_of) -> None:
        loss = loss_fn(rows, mask, values)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()

    model.train()
    step_ms = _median_ms(step, repeats)
    step_flops = flops(step)
    extra = {}
    if compiled:
        fast = torch.compile(loss_of, dynamic=False)
        start = time.perf_counter()
        step(fast)
        extra["compile_s"] = time.perf_counter() - start
        eager_ms, compiled_ms = _paired_ms(step, lambda: step(fast), repeats)
        extra.update(eager_paired_ms=eager_ms, compiled_step_ms=compiled_ms, compiled_speedup=eager_ms / compiled_ms)
    many, many_mask = all_rows[:candidates], all_mask[:candidates]
    model.eval()
    with torch.no_grad():
        forward_ms = _median_ms(lambda: model(many, many_mask), repeats)
        forward_flops = flops(lambda: model(many, many_mask))
    return {"policy": policy_name, "humans": humans, "batch": batch, "step_ms": step_ms,
            "step_mflop": step_flops / 1e6, "candidates": candidates, "forward_ms": forward_ms,
            "forward_mflop": forward_flops / 1e6, **extra}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", nargs="+", default=["aemcarl", "sarl"])
    parser.add_argument("--humans", type=int, default=5)
    parser.add_argument("--batch", type=int, default=100)
    parser.add_argument("--candidates", type=int, default=16 * 81, help="num_envs x 81 actions")
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--compile", action="store_true", help="also time the step under torch.compile")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(1)
    gflops = matmul_gflops()
    rows = [measure(p, args.humans, args.batch, args.candidates, args.repeats, args.compile) for p in args.policy]
    for r in rows:
        r["matmul_gflops"] = gflops
        r["step_over_floor"] = r["step_ms"] / floor_ms(r["step_mflop"] * 1e6, gflops)
        r["forward_over_floor"] = r["forward_ms"] / floor_ms(r["forward_mflop"] * 1e6, gflops)
    if args.json:
        print(json.dumps(rows))
        return
    print(f"single-thread fp32 matmul: {gflops:.1f} GFLOP/s (this run)")
    print(f"| policy | humans | step ms (batch {args.batch}) | step MFLOP | step / floor | "
          f"forward ms ({args.candidates} states) | forward MFLOP | forward / floor |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['policy']} | {r['humans']} | {r['step_ms']:.2f} | {r['step_mflop']:.0f} | "
              f"{r['step_over_floor']:.1f} | {r['forward_ms']:.2f} | {r['forward_mflop']:.0f} | "
              f"{r['forward_over_floor']:.1f} |")
    if args.compile:
        print("\n| policy | eager step ms | compiled step ms | speedup | compiled / floor | compile s |")
        print("|---|---|---|---|---|---|")
        for r in rows:
            floor = floor_ms(r["step_mflop"] * 1e6, gflops)
            print(f"| {r['policy']} | {r['eager_paired_ms']:.2f} | {r['compiled_step_ms']:.2f} | "
                  f"{r['compiled_speedup']:.2f}x | {r['compiled_step_ms'] / floor:.1f} | {r['compile_s']:.0f} |")


if __name__ == "__main__":
    main()
