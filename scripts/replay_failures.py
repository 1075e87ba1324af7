"""Why robots collide with recorded pedestrians: who hit the robot, how fast, and whether it had just appeared.

Usage: python scripts/replay_failures.py [--policy P ...] [--recording R ...] [--cases N] [--json FILE]
  Plays the first N (default 200) test crossings of each recording (paper preset, as the robust targets
  table does) with each policy and, for every collision, finds the pedestrian nearest the robot at impact
  and classifies it: in the scene 1 s before the impact or not (entered the recorded area within the last
  second), and faster than the robot's preferred speed or not. Also prints each recording's pedestrian
  speed percentiles (the training crowds walk at 1 m/s, or 0.5-1.5 m/s with randomised attributes).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from aemcarl.evaluate.runner import run_episodes
from aemcarl.policies.loading import load_policy
from aemcarl.sim.config import make_config
from aemcarl.sim.recordings import SHIPPED_RECORDINGS, load_recording

LOOK_BACK_S = 1.0


def speed_percentiles(recording: str) -> dict[str, float]:
    """Pedestrian speed (m/s) between annotations: 10th, 50th, 90th percentiles and the share above 1 m/s."""
    rec = load_recording(recording)
    speeds = np.concatenate([np.hypot(*np.diff(xy, axis=0).T) / np.diff(times)
                             for times, xy in rec.tracks.values() if len(times) > 1])
    p10, p50, p90 = np.percentile(speeds, [10, 50, 90])
    return {"p10": float(p10), "p50": float(p50), "p90": float(p90), "above_1_m_s": float((speeds > 1.0).mean())}


def collisions(policy_name: str, recording: str, cases: int) -> dict:
    """Outcomes of `cases` test crossings and the kind of each collision."""
    cfg = make_config("paper", scenario="replay", train_scenario="replay", recording=recording)
    policy, _ = load_policy(policy_name, cfg)
    records, trajectories = run_episodes(policy, cfg, "test", range(cases), keep_trajectories=True)
    back_steps = int(round(LOOK_BACK_S / cfg.time_step))
    kinds = {"entered_within_1s": 0, "present_1s_before": 0, "faster_than_robot": 0}
    speeds = []
    for record in records:
        if record.outcome != "collision":
            continue
        steps = trajectories[record.case]
        last, before = steps[-1], steps[max(0, len(steps) - 1 - back_steps)]
        gaps = np.hypot(*(last["humans"][:, :2] - last["robot"][:2]).T) - last["humans"][:, 4] - last["robot"][4]
        gaps[last["human_mask"]] = np.inf
        hit = int(np.argmin(gaps))
        kinds["present_1s_before" if not before["human_mask"][hit] else "entered_within_1s"] += 1
        speed = float(np.hypot(*last["humans"][hit, 2:4]))
        speeds.append(speed)
        kinds["faster_than_robot"] += int(speed > last["robot"][7])
    n = len(records)
    return {"policy": policy_name, "recording": recording, "cases": n,
            "success_rate": sum(r.outcome == "success" for r in records) / n,
            "collision_rate": sum(r.outcome == "collision" for r in records) / n, "collisions": kinds,
            "hit_speed_median": float(np.median(speeds)) if speeds else None}


def main() -> None:
    """Print one row per policy and recording (and write them as JSON with --json)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", nargs="+", default=["aemcarl_robust", "orca"])
    parser.add_argument("--recording", nargs="+", default=list(SHIPPED_RECORDINGS))
    parser.add_argument("--cases", type=int, default=200)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    torch.set_num_threads(1)
    rows = []
    print("| recording | pedestrian speed p10 / p50 / p90 (m/s) | share above 1 m/s |\n|---|---|---|")
    for recording in args.recording:
        s = speed_percentiles(recording)
        print(f"| {recording} | {s['p10']:.2f} / {s['p50']:.2f} / {s['p90']:.2f} | {s['above_1_m_s']:.2f} |")
    print("\n| policy | recording | success | collision | of which: entered < 1 s before | "
          "faster than the robot | hit speed, median (m/s) |\n|---|---|---|---|---|---|---|")
    for recording in args.recording:
        for name in args.policy:
            row = collisions(name, recording, args.cases)
            rows.append(row)
            kinds = row["collisions"]
            total = kinds["entered_within_1s"] + kinds["present_1s_before"]
            hit = "-" if row["hit_speed_median"] is None else f"{row['hit_speed_median']:.2f}"
            print(f"| {name} | {recording} | {row['success_rate']:.3f} | {row['collision_rate']:.3f} | "
                  f"{kinds['entered_within_1s']} of {total} | {kinds['faster_than_robot']} of {total} | {hit} |",
                  flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
