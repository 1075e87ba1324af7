"""Fault injection over loopback DDS: a bridge process, and a second participant playing a faulty robot and tracker.

Each fault of `aemcarl.deploy.loopback.FAULTS` is one test id. The command stream must go to zero
within one period (plus scheduling slack) where the bridge must stop, keep driving where a fault is
handled per item, never leave a gap of more than two periods, never send two commands in one
period, and the bridge must be alive at the end.
"""

import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from aemcarl.deploy import ros2_msgs as msg
from aemcarl.deploy.loopback import FAULTS, GOAL, LoopbackRobot, goal_pose, odometry, people, play
from aemcarl.deploy.ros2 import BridgeConfig

DOMAIN = 43
RATE = 10.0
CONFIG = BridgeConfig(domain_id=DOMAIN, rate=RATE, stale_after=0.4, status_interval=0.5)


class BridgeProcess:
    """`aemcarl ros2` in its own process, its output collected line by line."""

    def __init__(self, *flags: str) -> None:
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        env.pop("CYCLONEDDS_URI", None)
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "aemcarl.cli", "ros2", "--checkpoint", "sarl", "--domain-id", str(DOMAIN),
             "--rate", str(RATE), "--stale-after", "0.4", "--status-interval", "0.5", "--duration", "900", *flags],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    def alive(self) -> bool:
        return self.proc.poll() is None

    def wait_for(self, text: str, timeout: float = 120.0) -> None:
        deadline = time.monotonic() + timeout
        while not any(text in line for line in self.lines):
            assert self.alive(), "\n".join(self.lines)
            assert time.monotonic() < deadline, f"no {text!r} from the bridge:\n" + "\n".join(self.lines)
            time.sleep(0.05)

    def close(self) -> int:
        self.proc.terminate()
        code = self.proc.wait(timeout=30)
        self._reader.join(timeout=5)
        return code


@pytest.fixture(scope="module")
def bridge():
    process = BridgeProcess()
    try:
        process.wait_for("aemcarl ros2:")
        yield process
    finally:
        process.close()


@pytest.fixture(scope="module")
def robot(bridge):
    return LoopbackRobot(CONFIG)


@pytest.mark.parametrize("fault", FAULTS, ids=[f.name for f in FAULTS])
def test_fault(bridge, robot, fault):
    result = play(robot, fault, CONFIG, 1 / RATE, alive=bridge.alive)
    assert result.ok, f"{fault.name}: {'; '.join(result.violations)}\n" + "\n".join(bridge.lines[-15:])


def test_closed_loop_the_simulated_robot_reaches_its_goal_over_dds(bridge, robot, case=0):
    """The project's simulator steps from the bridge's commands; odometry and people go out as a robot's would."""
    from aemcarl.envs import CrowdNavEnv

    env = CrowdNavEnv(preset="crowdnav", action_type="continuous", human_num=5)
    obs, _ = env.reset(options={"phase": "test", "case": case})
    info = {"event": "none"}
    for _ in range(int(env.cfg.time_limit / env.cfg.time_step) + 1):
        px, py, vx, vy, _r, gx, gy, _v, theta = obs["robot"]
        c, s = np.cos(theta), np.sin(theta)
        humans = obs["humans"][obs["human_mask"] == 0]
        sent = time.time()
        robot.publish((odometry(px, py, theta, vx=c * vx + s * vy, vy=-s * vx + c * vy, stamp=sent),
                       goal_pose(gx, gy, stamp=sent), people(humans[:, :4], stamp=sent)))
        deadline = sent + 5 / RATE
        while not (answer := robot.since(sent + 0.002)) and time.time() < deadline:
            time.sleep(0.002)
        assert answer, "no command within five periods"
        twist = answer[0][1]
        command = [c * twist.linear.x - s * twist.linear.y, s * twist.linear.x + c * twist.linear.y]
        obs, _reward, terminated, truncated, info = env.step(command)
        if terminated or truncated:
            break
    assert info["event"] == "success", info["event"]
    assert bridge.alive()


def test_a_bad_fault_is_logged_in_one_line_rate_limited(bridge, robot):
    start = len(bridge.lines)
    robot.stream(lambda now, _k: (odometry(float("nan"), -4.0, 0.0, stamp=now), goal_pose(*GOAL, stamp=now),
                                  people(np.zeros((0, 4)), stamp=now)), 1.5)
    lines = [line for line in bridge.lines[start:] if line.startswith("stop: input: robot.px is nan")]
    assert 1 <= len(lines) <= 2, bridge.lines[start:]  # 15 stopping ticks, one line per log interval (2 s)
    assert bridge.alive()


def test_the_status_topic_reports_decisions_and_overruns(robot):
    from aemcarl.deploy.loopback import standard_inputs

    robot.drive()
    robot.stream(lambda now, _k: standard_inputs(now), 1.2)  # inputs keep coming: two whole status windows of driving
    status = robot.collect() and robot.last_status
    assert status is not None and status["state"] == "driving"
    assert 0 < status["decision_ms_p50"] <= status["decision_ms_p99"] < 1e3 / RATE
    assert status["overruns"] >= 0 and status["commands"] > 0 and status["window_steps"] > 0
    assert status["period_ms"] == pytest.approx(1e3 / RATE)


def test_shutdown_publishes_zero_last(bridge, robot):
    robot.drive()
    robot.stream(lambda now, _k: (odometry(0.0, -4.0, np.pi / 2, stamp=now), goal_pose(*GOAL, stamp=now),
                                  people(np.zeros((0, 4)), stamp=now)), 0.3)
    assert bridge.close() == 0
    time.sleep(0.3)
    commands = robot.collect()
    assert commands and any(twist.linear.y != 0 or twist.linear.x != 0 for _, twist in commands[-10:])
    last = commands[-1][1]
    assert (last.linear.x, last.linear.y, last.angular.z) == (0.0, 0.0, 0.0)
    assert any(line.startswith("stopped") for line in bridge.lines)


@pytest.mark.parametrize(("flags", "message"), [
    (("--person-radius", "5"), "person_radius must be in (0, 3]"),
    (("--v-pref", "50"), "v_pref must be in (0, 10]"),
    (("--max-future", "-1"), "--max-future"),
])
def test_flags_the_navigator_would_refuse_are_refused_at_start(flags, message):
    run = subprocess.run([sys.executable, "-m", "aemcarl.cli", "ros2", "--checkpoint", "sarl", *flags],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2 and message in run.stderr, run.stderr
    assert len(run.stderr.strip().splitlines()) <= 2 and "Traceback" not in run.stderr


def test_msg_stamps_round_trip():
    assert msg.stamp_seconds(msg.Header()) is None
    header = msg.Header(stamp=msg.stamp(1765000000.25))
    assert msg.stamp_seconds(header) == pytest.approx(1765000000.25, abs=1e-6)


def test_an_overloaded_loop_skips_ticks_counts_overruns_and_never_bursts():
    """300 people, no crowd limit, at 50 Hz: each step overruns; the loop skips ticks instead of catching up."""
    from aemcarl.deploy import Navigator
    from aemcarl.deploy.loopback import HEADING, START, WALKERS
    from aemcarl.deploy.ros2 import Ros2Bridge

    config = BridgeConfig(domain_id=DOMAIN + 2, rate=50.0, status_interval=0.5)
    lines: list[str] = []
    bridge = Ros2Bridge(Navigator.from_checkpoint("sarl"), config, write=lines.append)
    robot = LoopbackRobot(config)
    crowd = np.tile(WALKERS, (150, 1)) + np.repeat(np.arange(150), 2)[:, None] * np.array([0.05, 0.0, 0.0, 0.0])
    spinner = threading.Thread(target=bridge.spin, args=(2.0,))
    spinner.start()
    robot.stream(lambda now, _k: (odometry(*START, HEADING, stamp=now), goal_pose(*GOAL, stamp=now),
                                  people(crowd, stamp=now)), 2.2)
    spinner.join()
    times = np.array([t for t, _ in robot.collect()])
    assert bridge.overruns >= 3 and any(line.startswith("overrun: a step took") for line in lines)
    assert np.diff(times).min() >= 0.25 * bridge.period  # no catch-up burst after an overrun
    assert len(times) <= 2.0 / bridge.period + 1
