"""Decision time of `search_cv` against its control period: p50 / p99 per crowd size, one core.

    python benchmarks/search_latency.py [--humans 5 10 15 20] [--episodes 5] [--json]

Every decision of `--episodes` test episodes (paper preset, cases 100 onwards: not the cases its
buffers were chosen on) is timed as the robot would pay it: prediction, the space-time search under
each buffer it tries, the action. The target is p99 within the 0.2 s control period at 20 humans;
the column `p99 / period` says by how much. The search's cost is the sweep of the nearby people for
81 actions per expanded node, bounded by `SearchConfig.max_expansions`.
"""

from __future__ import annotations

import argparse

import numpy as np

from aemcarl.evaluate.runner import run_episodes
from aemcarl.policies.search import SearchPolicy
from aemcarl.sim import make_config
from table import print_rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--humans", type=int, nargs="+", default=[5, 10, 15, 20])
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows = []
    for n in args.humans:
        cfg = make_config("paper", human_num=n)
        policy = SearchPolicy(cfg)
        run_episodes(policy, cfg, "test", range(100, 101), batch_size=1)  # compile the kernels first
        policy.decision_seconds.clear()
        records, _ = run_episodes(policy, cfg, "test", range(100, 100 + args.episodes), batch_size=1)
        ms = np.array(policy.decision_seconds) * 1e3
        rows.append({"humans": n, "decisions": len(ms), "p50_ms": float(np.percentile(ms, 50)),
                     "p99_ms": float(np.percentile(ms, 99)), "max_ms": float(ms.max()),
                     "period_ms": cfg.time_step * 1e3, "p99_over_period": float(np.percentile(ms, 99)) / (
                         cfg.time_step * 1e3), "successes": sum(r.outcome == "success" for r in records),
                     "episodes": args.episodes})
    print_rows(rows, [
        ("humans", "{humans}"), ("decisions", "{decisions}"), ("p50 ms", "{p50_ms:.1f}"), ("p99 ms", "{p99_ms:.1f}"),
        ("max ms", "{max_ms:.1f}"), ("period ms", "{period_ms:.0f}"), ("p99 / period", "{p99_over_period:.2f}"),
        ("episodes reaching the goal", "{successes} of {episodes}")], args.json)


if __name__ == "__main__":
    main()
