"""The ROS 2 bridge on loopback DDS: step latency, command period and overruns at 0 / 20 / 300 people; faults.

    python benchmarks/bridge_latency.py [--checkpoint aemcarl] [--people 0 20 300] [--seconds 12] [--faults] [--json]

`aemcarl ros2` runs as its own process at its default rate (1 / the network's control period) and
default crowd limit; this process plays the robot and its tracker over loopback DDS, publishing
odometry, goal and people at 20 Hz, the people walking across the scene (a fresh decision each
tick). Per crowd size it reports the bridge's own step time (inputs read to command written) and
decision time, p50 and the largest 1-second-window p99, from its status topic; the command period
p50 / p99 from the commands' source timestamps; the DDS transport time (written to received, by a listener); and
the overruns. Targets: no overruns at 20 people, the 300-people step within the period.

`--faults` also plays every fault of the fault-injection suite (`aemcarl.deploy.loopback.FAULTS`)
against the same bridge and prints each with the measured time to the zero (or moving) command:
the table of the robot page.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time

import numpy as np
from cyclonedds.core import Listener
from cyclonedds.sub import DataReader

from aemcarl.deploy.loopback import FAULTS, GOAL, HEADING, START, LoopbackRobot, goal_pose, odometry, people, play
from aemcarl.deploy.ros2 import BridgeConfig

DOMAIN = 44


def walkers(n: int, t: float) -> np.ndarray:
    """`n` people crossing the robot's path left and right in lanes from 1 m to ~20 m ahead (px, py, vx, vy)."""
    i = np.arange(n)
    lane = -3.0 + 0.7 * (i % 30) + 1.0 * (i // 30)
    speed = np.where(i % 2 == 0, 1.0, -1.0) * (0.5 + 0.5 * ((i * 7) % 10) / 10)
    x = ((i * 1.37 + speed * t) % 16.0) - 8.0
    return np.c_[x, lane, speed, np.zeros(n)]


def start_bridge(checkpoint: str) -> tuple[subprocess.Popen, list[str]]:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    env.pop("CYCLONEDDS_URI", None)
    proc = subprocess.Popen([sys.executable, "-m", "aemcarl.cli", "ros2", "--checkpoint", checkpoint,
                             "--domain-id", str(DOMAIN), "--status-interval", "1"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    lines: list[str] = []
    threading.Thread(target=lambda: lines.extend(line.rstrip() for line in proc.stdout), daemon=True).start()
    deadline = time.monotonic() + 180
    while not any("aemcarl ros2:" in line for line in lines):
        if proc.poll() is not None or time.monotonic() > deadline:
            raise SystemExit("the bridge did not start:\n" + "\n".join(lines))
        time.sleep(0.1)
    return proc, lines


def measure(robot: LoopbackRobot, n: int, seconds: float, period: float) -> dict:
    robot.drive()
    seen = len(robot.statuses)
    begin = time.time()
    warm = begin + 2.0
    arrivals: list[float] = []

    def make(now: float, _k: int):
        return (odometry(*START, HEADING, stamp=now), goal_pose(*GOAL, stamp=now),
                people(walkers(n, now - begin), stamp=now))

    def arrived(reader: DataReader) -> None:  # DDS calls this on its own thread as each command lands
        now = time.time()
        arrivals.extend(now - s.sample_info.source_timestamp * 1e-9 for s in reader.take(N=100))

    listener = DataReader(robot.participant, robot.command_topic, listener=Listener(on_data_available=arrived))
    first = time.time()
    k = 0
    while time.time() - first < seconds:
        robot.publish(make(time.time(), k))
        k += 1
        robot.collect()
        time.sleep(max(0.0, first + k / 20.0 - time.time()))
    del listener
    stream = [t for t, _ in robot.since(warm)]
    statuses = robot.statuses[seen:]
    periods = np.diff(stream) * 1e3
    windows = [s for s in statuses if s.get("window_steps")][2:]
    overruns = (statuses[-1]["overruns"] - statuses[0]["overruns"]) if statuses else None
    return {
        "people": n, "period_ms": period * 1e3,
        "step_ms_p50": float(np.median([s["step_ms_p50"] for s in windows])) if windows else None,
        "step_ms_p99": float(max(s["step_ms_p99"] for s in windows)) if windows else None,
        "decision_ms_p50": float(np.median([s["decision_ms_p50"] for s in windows])) if windows else None,
        "decision_ms_p99": float(max(s["decision_ms_p99"] for s in windows)) if windows else None,
        "command_period_ms_p50": float(np.percentile(periods, 50)), "command_period_ms_p99": float(
            np.percentile(periods, 99)),
        "transport_ms_p50": float(np.percentile(np.array(arrivals) * 1e3, 50)) if arrivals else None,
        "transport_ms_p99": float(np.percentile(np.array(arrivals) * 1e3, 99)) if arrivals else None,
        "overruns": overruns, "commands": len(stream),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", default="aemcarl")
    parser.add_argument("--people", type=int, nargs="+", default=[0, 20, 300])
    parser.add_argument("--seconds", type=float, default=12.0)
    parser.add_argument("--faults", action="store_true", help="also play the fault-injection suite")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    proc, lines = start_bridge(args.checkpoint)
    config = BridgeConfig(domain_id=DOMAIN, status_interval=1.0)
    try:
        robot = LoopbackRobot(config)
        robot.drive()
        time.sleep(1.5)
        robot.collect()
        period = robot.last_status["period_ms"] / 1e3
        rows = [measure(robot, n, args.seconds, period) for n in args.people]
        faults = [play(robot, fault, config, period, alive=lambda: proc.poll() is None) for fault in FAULTS] \
            if args.faults else []
    finally:
        proc.terminate()
        proc.wait(timeout=30)
    banner = next(line for line in lines if "aemcarl ros2:" in line)
    if args.json:
        print(json.dumps({"bridge": banner, "rows": rows, "faults": [
            {"fault": f.name, "what": f.what, "expects": f.expects, "reaction_s": f.reaction, "allowed_s": f.allowed,
             "max_gap_s": f.max_gap, "ok": f.ok, "violations": f.violations} for f in faults]}, indent=1))
        return
    print(banner)
    print("| people | step p50 / p99 ms | decision p50 / p99 ms | period ms | command period p50 / p99 ms | "
          "transport p50 / p99 ms | overruns |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['people']} | {r['step_ms_p50']:.1f} / {r['step_ms_p99']:.1f} | {r['decision_ms_p50']:.1f} / "
              f"{r['decision_ms_p99']:.1f} | {r['period_ms']:.0f} | {r['command_period_ms_p50']:.1f} / "
              f"{r['command_period_ms_p99']:.1f} | {r['transport_ms_p50']:.2f} / {r['transport_ms_p99']:.2f} | "
              f"{r['overruns']} |")
    if faults:
        print()
        print("| fault | the bridge | time to the zero / moving command | allowed | ok |")
        print("|---|---|---:|---:|---|")
        for f in faults:
            does = " then ".join("stops" if e == "stop" else "drives on" for e in f.expects)
            times = " then ".join("never" if t is None else f"{t:.2f} s" for t in f.reaction)
            allowed = " then ".join(f"{a:.2f} s" for a in f.allowed)
            verdict = "yes" if f.ok else "; ".join(f.violations)
            print(f"| `{f.name}`: {f.what} | {does} | {times} | {allowed} | {verdict} |")


if __name__ == "__main__":
    main()
