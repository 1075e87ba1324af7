"""Wall hits a policy could have avoided: at each step into a wall, was any of the 81 moves free.

    python benchmarks/wall_hits.py --policy sarl_obstacles --scene doorway --humans 20 --cases 120 [--json]

Plays test cases 0..cases-1 one by one; at the step of every wall hit (`collision_obstacle`) it steps a copy
of the simulator before that step with each action of the action table: a hit is avoidable if some action
ended in neither a wall nor a person, trapped if every one collided. An avoidable hit is the planner's
choice, a trapped one a failure of the steps before. Prints one row per run (with its CPU seconds).
"""

from __future__ import annotations

import argparse
import copy
import time

import numpy as np
import torch

from aemcarl.policies.loading import load_policy
from aemcarl.sim.actions import action_table
from aemcarl.sim.config import make_config
from aemcarl.sim.driver import EpisodeDriver
from aemcarl.sim.dynamics import Event
from aemcarl.sim.scenarios import case_seed
from table import print_rows

FREE = (Event.NOTHING, Event.DANGER, Event.SUCCESS)


def wall_hits(policy_name: str, scene: str, humans: int, cases: int) -> dict:
    """One row: episodes, wall hits, and how many of them had a free move left at the hitting step."""
    cfg = make_config("paper", scenario=scene, train_scenario=scene, robot_visible=False, human_num=humans)
    policy, _ = load_policy(policy_name, cfg)
    actions = action_table(cfg.kinematics)
    start = time.process_time()
    hits, avoidable, free_moves = 0, 0, []
    for case in range(cases):
        driver = EpisodeDriver(cfg, [(case, case_seed("test", case))], batch_size=1)
        driver.start()
        while driver.running:
            before = copy.deepcopy(driver.sim)
            result, ended = driver.step(policy.act_batch(driver.sim))
            if not ended:
                continue
            if int(result.event[0]) == Event.COLLISION_OBSTACLE:
                events = [int(copy.deepcopy(before).step(a[None]).event[0]) for a in actions]
                free = int(np.isin(events, FREE).sum())
                hits += 1
                avoidable += free > 0
                free_moves.append(free)
            driver.close()
            break
    return {"policy": policy_name, "scene": scene, "humans": humans, "episodes": cases, "wall_hits": hits,
            "avoidable": avoidable, "trapped": hits - avoidable, "free_moves_at_hits": free_moves,
            "cpu_s": round(time.process_time() - start, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", nargs="+", default=["sarl_obstacles"])
    parser.add_argument("--scene", default="doorway")
    parser.add_argument("--humans", type=int, default=20)
    parser.add_argument("--cases", type=int, default=120)
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = parser.parse_args()
    if args.cases < 1 or args.humans < 1:
        parser.error(f"--cases and --humans must be >= 1, got {args.cases} and {args.humans}")
    torch.set_num_threads(1)
    rows = [wall_hits(name, args.scene, args.humans, args.cases) for name in args.policy]
    print_rows(rows, [("policy", "{policy}"), ("scene", "{scene}"), ("humans", "{humans}"),
                      ("episodes", "{episodes}"), ("wall hits", "{wall_hits}"),
                      ("avoidable (a free move left)", "{avoidable}"), ("trapped", "{trapped}"), ("cpu s", "{cpu_s}")],
               args.json)


if __name__ == "__main__":
    main()
