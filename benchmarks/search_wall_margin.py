"""search_cv's wall margin among walls: success and the smallest wall gap, on the same seeded test cases.

    python benchmarks/search_wall_margin.py --cases 20 [--margins 0 0.05 0.1] [--json]

Each (scene, crowd) of the obstacle scenes the targets name, played by `search_cv` with every wall margin
(`SearchConfig.wall_margin`: the clearance each planned step keeps from the static obstacles); the
simulator's rule is 0 (no touch). Prints success, collision, wall hits, the mean over episodes of the
smallest robot-wall gap, and the CPU seconds of each row.
"""

from __future__ import annotations

import argparse
import time

import torch

from aemcarl.evaluate.metrics import summarize
from aemcarl.evaluate.runner import run_episodes
from aemcarl.policies.search import SearchConfig, SearchPolicy
from aemcarl.sim.config import make_config
from table import print_rows

SETTINGS = (("doorway", 10), ("pillars", 10), ("corridor", 20))


def measure(scene: str, humans: int, margin: float, cases: int) -> dict:
    """One row: `search_cv` with `margin` on test cases 0..cases-1 of the scene."""
    cfg = make_config("paper", scenario=scene, train_scenario=scene, robot_visible=False, human_num=humans)
    start = time.process_time()
    records, _ = run_episodes(SearchPolicy(cfg, SearchConfig(wall_margin=margin)), cfg, "test", range(cases))
    summary = summarize(records)
    return {"scene": scene, "humans": humans, "wall_margin": margin, "cases": cases,
            "success": summary["success_rate"], "collision": summary["collision_rate"],
            "wall_hits": summary.get("collision_obstacle_rate", 0.0), "wall_gap": summary.get("wall_clearance"),
            "cpu_s": round(time.process_time() - start, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=20)
    parser.add_argument("--margins", type=float, nargs="+", default=[0.0, 0.05, 0.1])
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = parser.parse_args()
    if args.cases < 1 or any(m < 0 for m in args.margins):
        parser.error(f"--cases must be >= 1 and --margins >= 0 m, got {args.cases} and {args.margins}")
    torch.set_num_threads(1)
    rows = [measure(scene, humans, margin, args.cases) for scene, humans in SETTINGS for margin in args.margins]
    print_rows(rows, [("scene", "{scene}"), ("humans", "{humans}"), ("wall margin (m)", "{wall_margin:.2f}"),
                      ("success", "{success:.2f}"), ("collision", "{collision:.2f}"), ("wall hits", "{wall_hits:.2f}"),
                      ("smallest wall gap (m)", "{wall_gap:.3f}"), ("cpu s", "{cpu_s}")], args.json)


if __name__ == "__main__":
    main()
