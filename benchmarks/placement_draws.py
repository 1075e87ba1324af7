"""How many uniform draws CrowdNav's rejection rule takes to place each seeded case's humans.

    python benchmarks/placement_draws.py [--json] [--train 13000]

Covers the cases CrowdNav's protocol uses (val 0-99, test 0-499, train 0..--train - 1) at 5, 10,
15 and 20 humans, circle and square crossing, under the default bound (`SimConfig.placement_draws`);
prints the largest count per setting, the case that needs it, and the cases the rule cannot place
within the bound (CrowdNav would draw on for hours there: train case 4415 at 20 humans was still
drawing after 15 minutes, over 10 billion draws).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from aemcarl.errors import ScenarioError
from aemcarl.sim import make_config, scenarios
from aemcarl.sim.scenarios import PHASE_OFFSETS


def draws_of(seed: int, cfg, scenario: str) -> int:
    """Draws consumed by the placement of `seed` (counted through the compiled kernel's return values)."""
    used = 0
    original = scenarios.place_humans

    def counting(*args):
        nonlocal used
        consumed = original(*args)
        used += consumed
        return consumed

    scenarios.place_humans = counting
    try:
        scenarios.sample_case(seed, cfg, scenario=scenario)
    finally:
        scenarios.place_humans = original
    return used


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--train", type=int, default=13000, help="train cases checked (default 13000)")
    args = parser.parse_args()
    rows = []
    for scenario in ("circle_crossing", "square_crossing"):
        for humans in (5, 10, 15, 20):
            cfg = make_config("crowdnav", human_num=humans)
            start = time.perf_counter()
            worst, worst_case, unplaceable = 0, None, []
            for phase, count in (("val", 100), ("test", 500), ("train", args.train)):
                for k in range(count):
                    try:
                        used = draws_of(PHASE_OFFSETS[phase] + k, cfg, scenario)
                    except ScenarioError:
                        unplaceable.append(f"{phase} {k}")
                        continue
                    if used > worst:
                        worst, worst_case = used, f"{phase} {k}"
            rows.append({"scenario": scenario, "humans": humans, "max_draws": worst, "case": worst_case,
                         "unplaceable": unplaceable, "seconds": time.perf_counter() - start})
            if not args.json:
                print(f"{scenario} {humans}: {worst:,} draws ({worst_case}); beyond the bound: {unplaceable}",
                      file=sys.stderr, flush=True)
    if args.json:
        print(json.dumps(rows))
        return
    print("| scenario | humans | most draws | case | beyond the bound | seconds |\n|---|---|---|---|---|---|")
    for r in rows:
        beyond = ", ".join(r["unplaceable"]) or "none"
        print(f"| {r['scenario']} | {r['humans']} | {r['max_draws']:,} | {r['case']} | {beyond} | {r['seconds']:.0f} |")
    print(f"\nplacement_draws default: {make_config('crowdnav').placement_draws:,} "
          f"({make_config('crowdnav').placement_draws / max(r['max_draws'] for r in rows):.1f}x the largest)")


if __name__ == "__main__":
    main()
