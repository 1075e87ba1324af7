"""A robot and its tracker on loopback DDS, for testing a bridge: streams in, the command stream recorded.

`LoopbackRobot` is a second DDS participant that publishes odometry, a goal and tracked people the
way a ROS 2 robot does, and records every command the bridge sends with its source timestamp (the
moment the bridge wrote it), so the command stream can be judged: how soon it went to zero, its
largest gap, its smallest spacing. `FAULTS` are the faults a robot integrator throws at a bridge,
each with what the bridge must do; `play` runs one and measures it. The fault-injection tests and
`benchmarks/bridge_latency.py` both run them, so the table on the robot page and CI measure the
same thing.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from aemcarl.deploy import ros2_msgs as msg
from aemcarl.deploy.ros2 import BridgeConfig, loopback_domain

START, GOAL, HEADING = (0.0, -4.0), (0.0, 4.0), math.pi / 2
"""The standard scene: the robot at (0, -4) facing its goal at (0, 4), as in the simulator."""
WALKERS = np.array([[1.5, 0.0, -0.8, 0.0], [-1.5, 1.5, 0.6, 0.0]])
"""Two people crossing the robot's path (px, py, vx, vy)."""


def odometry(x: float, y: float, heading: float, vx: float = 0.0, vy: float = 0.0, stamp: float | None = None,
             frame: str = "odom", quaternion: tuple[float, float, float, float] | None = None) -> msg.Odometry:
    """nav_msgs/Odometry: pose in `frame`, body-frame twist (vx forward), stamped `stamp` (None: unstamped)."""
    odom = msg.Odometry(header=msg.Header(frame_id=frame), child_frame_id="base_link")
    if stamp is not None:
        odom.header.stamp = msg.stamp(stamp)
    odom.pose.pose.position = msg.Point(x, y, 0.0)
    q = quaternion or (0.0, 0.0, math.sin(heading / 2), math.cos(heading / 2))
    odom.pose.pose.orientation = msg.Quaternion(*q)
    odom.twist.twist.linear = msg.Vector3(vx, vy, 0.0)
    return odom


def goal_pose(x: float, y: float, stamp: float | None = None, frame: str = "odom") -> msg.PoseStamped:
    """geometry_msgs/PoseStamped at (x, y) in `frame`."""
    goal = msg.PoseStamped(header=msg.Header(frame_id=frame))
    if stamp is not None:
        goal.header.stamp = msg.stamp(stamp)
    goal.pose.position = msg.Point(x, y, 0.0)
    return goal


def people(rows: np.ndarray, stamp: float | None = None, frame: str = "odom") -> msg.People:
    """people_msgs/People from (N, 4) px, py, vx, vy rows."""
    crowd = msg.People(header=msg.Header(frame_id=frame), people=[
        msg.Person(name=f"p{i}", position=msg.Point(float(r[0]), float(r[1]), 0.0),
                   velocity=msg.Point(float(r[2]), float(r[3]), 0.0)) for i, r in enumerate(rows)])
    if stamp is not None:
        crowd.header.stamp = msg.stamp(stamp)
    return crowd


SLACK = 0.05
"""Seconds of scheduling slack beyond a deadline (two processes sharing the cores of a loaded machine)."""

Inputs = tuple[msg.Odometry | None, msg.PoseStamped | None, msg.People | None]
"""What the robot publishes at one moment (None: nothing on that topic)."""


def standard_inputs(now: float) -> Inputs:
    """The standard scene, stamped `now`."""
    return odometry(*START, HEADING, stamp=now), goal_pose(*GOAL, stamp=now), people(WALKERS, stamp=now)


class LoopbackRobot:
    """A DDS participant on loopback publishing a robot's inputs and recording the bridge's commands."""

    def __init__(self, config: BridgeConfig) -> None:
        from cyclonedds.core import Policy, Qos
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic
        from cyclonedds.util import duration

        self._domain = loopback_domain(config.domain_id)
        self.participant = dp = DomainParticipant(config.domain_id)
        self.writers = {key: DataWriter(dp, Topic(dp, msg.ros_topic(topic), kind))
                        for key, topic, kind in (("odom", config.odom_topic, msg.Odometry),
                                                 ("goal", config.goal_topic, msg.PoseStamped),
                                                 ("people", config.people_topic, msg.People))}
        keep = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(2000))
        self.command_topic = Topic(dp, msg.ros_topic(config.cmd_topic), msg.Twist)
        self._commands = DataReader(dp, self.command_topic, qos=keep)
        self._status = DataReader(dp, Topic(dp, msg.ros_topic(config.status_topic), msg.String), qos=keep)
        self.received: list[tuple[float, msg.Twist]] = []
        """Every command so far: (source timestamp s since the epoch, twist)."""
        self.statuses: list[dict] = []
        """Every status message of the bridge so far."""

    def publish(self, inputs: Inputs) -> None:
        """Write each given input once."""
        for key, sample in zip(("odom", "goal", "people"), inputs, strict=True):
            if sample is not None:
                self.writers[key].write(sample)

    def collect(self) -> list[tuple[float, msg.Twist]]:
        """Take the commands and status that arrived; returns every command so far."""
        for sample in self._commands.take(N=2000):
            self.received.append((sample.sample_info.source_timestamp * 1e-9, sample))
        self.statuses += [json.loads(sample.data) for sample in self._status.take(N=100)]
        return self.received

    @property
    def last_status(self) -> dict | None:
        """The bridge's latest status message (None before the first)."""
        return self.statuses[-1] if self.statuses else None

    def since(self, start: float) -> list[tuple[float, msg.Twist]]:
        """The commands written at or after `start` (s since the epoch)."""
        return [(t, twist) for t, twist in self.collect() if t >= start]

    def stream(self, make: Callable[[float, int], Inputs], seconds: float, hz: float = 20.0) -> float:
        """Publish `make(now, k)` at `hz` for `seconds`; returns when the first message went out."""
        first = time.time()
        k = 0
        while time.time() - first < seconds:
            self.publish(make(time.time(), k))
            k += 1
            time.sleep(max(0.0, first + k / hz - time.time()))
            self.collect()
        return first

    def drive(self, timeout: float = 30.0) -> bool:
        """Publish the standard scene until the bridge sends a non-zero command (True) or `timeout` passes."""
        start = time.time()
        while time.time() - start < timeout:
            self.stream(lambda now, _k: standard_inputs(now), 0.1)
            if any(moving(twist) for _, twist in self.since(start)):
                return True
        return False


def moving(twist: msg.Twist) -> bool:
    """Whether a command moves the robot."""
    return twist.linear.x != 0 or twist.linear.y != 0 or twist.angular.z != 0


@dataclass(frozen=True)
class Phase:
    """Seconds of one input stream and what the command stream must be while it plays."""

    make: Callable[[float, int], Inputs]
    seconds: float
    expect: str
    """`stop` (zero within the deadline, then zero throughout) or `drive` (the robot keeps being commanded)."""
    deadline: Callable[[BridgeConfig, float], float] = lambda _cfg, period: period
    """Seconds after the phase starts by which the first zero (stop) or moving (drive) command must be written."""
    hz: float = 20.0


@dataclass(frozen=True)
class Fault:
    """A fault a bridge must survive: its phases, what it does, and (optionally) a check of the status topic."""

    name: str
    what: str
    phases: tuple[Phase, ...]
    status_check: Callable[[dict, dict], str] | None = None
    """(status before, status after) -> '' or what is wrong."""


@dataclass
class FaultResult:
    """What the command stream did during a fault."""

    name: str
    what: str
    expects: list[str]
    reaction: list[float | None] = field(default_factory=list)
    """Per phase: seconds to the first zero (stop) or moving (drive) command; None: never."""
    allowed: list[float] = field(default_factory=list)
    violations: list[str] = field(default_factory=list)
    max_gap: float = 0.0
    min_gap: float = math.inf
    commands: int = 0

    @property
    def ok(self) -> bool:
        """Whether the bridge did what it must."""
        return not self.violations


def play(robot: LoopbackRobot, fault: Fault, config: BridgeConfig, period: float,
         alive: Callable[[], bool] = lambda: True) -> FaultResult:
    """Drive the standard scene, then play `fault`'s phases and judge the command stream against them."""
    result = FaultResult(fault.name, fault.what, [p.expect for p in fault.phases])
    if not robot.drive():
        result.violations.append("the bridge never drove in the standard scene before the fault")
        return result
    before = dict(robot.last_status or {})
    start = time.time()
    spans = []
    for phase in fault.phases:
        first = robot.stream(phase.make, phase.seconds, phase.hz)
        spans.append((phase, first, time.time()))
    time.sleep(2 * period)
    stream = robot.since(start)
    for phase, first, end in spans:
        allowed = phase.deadline(config, period) + SLACK
        inside = [(t, twist) for t, twist in stream if first <= t <= end]
        wanted = (lambda tw: not moving(tw)) if phase.expect == "stop" else moving
        hit = next((t for t, twist in inside if wanted(twist)), None)
        result.reaction.append(None if hit is None else hit - first)
        result.allowed.append(allowed)
        if hit is None or hit - first > allowed:
            when = "never" if hit is None else f"after {hit - first:.3f} s"
            result.violations.append(f"{phase.expect}: first {'zero' if phase.expect == 'stop' else 'moving'} "
                                     f"command {when}, allowed {allowed:.3f} s")
        elif phase.expect == "stop" and any(moving(tw) for t, tw in inside if t > hit):
            result.violations.append("stop: a moving command after the first zero while the fault lasted")
        elif phase.expect == "drive":
            after = [moving(tw) for t, tw in inside if t >= hit]
            if np.mean(after) < 0.8:
                result.violations.append(f"drive: only {np.mean(after):.0%} of the commands moved the robot")
    times = np.array([t for t, _ in stream])
    gaps = np.diff(times)
    result.commands = len(times)
    if len(gaps):
        result.max_gap, result.min_gap = float(gaps.max()), float(gaps.min())
        if result.max_gap > 2 * period:
            result.violations.append(f"a gap of {result.max_gap:.3f} s between commands (> 2 periods)")
        if result.min_gap < 0.25 * period:  # a late tick may land near the next one; a burst lands far closer
            result.violations.append(f"two commands {result.min_gap:.3f} s apart (a burst: > 1 per period)")
        span = times[-1] - times[0]
        if len(times) > span / period + 2:
            result.violations.append(f"{len(times)} commands in {span:.2f} s: more than one per period")
    if fault.status_check is not None:
        robot.collect()
        problem = fault.status_check(before, dict(robot.last_status or {}))
        if problem:
            result.violations.append(problem)
    if not alive():
        result.violations.append("the bridge died")
    return result


def _odom_only(**changes: object) -> Callable[[float, int], Inputs]:
    """The standard scene with the odometry built from `changes` (odometry() keywords)."""
    def make(now: float, _k: int) -> Inputs:
        odom = odometry(*changes.get("xy", START), changes.get("heading", HEADING), vx=changes.get("vx", 0.0),
                        stamp=changes.get("stamp", lambda t: t)(now), quaternion=changes.get("quaternion"),
                        frame=changes.get("frame", "odom"))
        return odom, goal_pose(*GOAL, stamp=now), people(WALKERS, stamp=now)
    return make


def _scene(odom_stamp: Callable[[float], float | None] = lambda t: t,
           people_stamp: Callable[[float], float | None] = lambda t: t,
           goal: tuple[float, float] = GOAL, goal_frame: str = "odom", walkers: np.ndarray = WALKERS,
           robot: tuple[float, float] = START) -> Callable[[float, int], Inputs]:
    def make(now: float, _k: int) -> Inputs:
        return (odometry(*robot, HEADING, stamp=odom_stamp(now)), goal_pose(*goal, stamp=now, frame=goal_frame),
                people(walkers, stamp=people_stamp(now)))
    return make


def _frozen() -> Callable[[float, int], Inputs]:
    held: list[float] = []

    def make(now: float, _k: int) -> Inputs:
        held.append(held[0] if held else now)
        return odometry(*START, HEADING, stamp=held[0]), goal_pose(*GOAL, stamp=now), people(WALKERS, stamp=now)
    return make


def _silent(_now: float, _k: int) -> Inputs:
    return None, None, None


def _counted(key: str) -> Callable[[dict, dict], str]:
    def check(before: dict, after: dict) -> str:
        if after.get(key, 0) <= before.get(key, 0):
            return f"the status topic's {key} did not grow ({before.get(key)} -> {after.get(key)})"
        return ""
    return check


def _crowd(n: int) -> np.ndarray:
    """`n` people standing in rows beyond the goal, from 6 m to ~20 m ahead: a concourse, no one in the way."""
    columns = 30
    i = np.arange(n)
    return np.c_[-14.5 + (i % columns), 6.0 + 1.0 * (i // columns), np.zeros(n), np.zeros(n)]


NAN = float("nan")
_STOP = "stop"
_DRIVE = "drive"
FAULTS: tuple[Fault, ...] = (
    Fault("nan_odom_position", "NaN in the odometry's position", (Phase(_odom_only(xy=(NAN, -4.0)), 0.8, _STOP),)),
    Fault("nan_odom_velocity", "NaN in the odometry's twist", (Phase(_odom_only(vx=NAN), 0.8, _STOP),)),
    Fault("nan_orientation", "NaN in the odometry's quaternion",
          (Phase(_odom_only(quaternion=(0.0, 0.0, NAN, 1.0)), 0.8, _STOP),)),
    Fault("zero_quaternion", "an all-zero orientation quaternion",
          (Phase(_odom_only(quaternion=(0.0, 0.0, 0.0, 0.0)), 0.8, _STOP),)),
    Fault("unnormalised_quaternion", "a quaternion of norm 0.5 (drives on, heading as normalised)",
          (Phase(_odom_only(quaternion=(0.0, 0.0, 0.5 * math.sin(HEADING / 2), 0.5 * math.cos(HEADING / 2))),
                 0.8, _DRIVE),)),
    Fault("nan_goal", "NaN in the goal", (Phase(_scene(goal=(NAN, 4.0)), 0.8, _STOP),)),
    Fault("goal_in_another_frame", "the goal in frame 'map', odometry in 'odom'",
          (Phase(_scene(goal_frame="map"), 0.8, _STOP),)),
    Fault("nan_person", "NaN in one person's position (dropped, counted; drives on)",
          (Phase(_scene(walkers=np.r_[WALKERS, [[NAN, 1.0, 0.0, 0.0]]]), 0.8, _DRIVE),),
          _counted("people_dropped")),
    Fault("person_at_50_mps", "a tracked person at 50 m/s (planned as standing, counted; drives on)",
          (Phase(_scene(walkers=np.r_[WALKERS, [[3.0, 3.0, 50.0, 0.0]]]), 0.8, _DRIVE),),
          _counted("people_repaired")),
    Fault("robot_at_50_mps", "odometry reporting 50 m/s", (Phase(_odom_only(vx=50.0), 0.8, _STOP),)),
    Fault("odom_stamped_30s_ago", "odometry stamped 30 s in the past, still arriving",
          (Phase(_scene(odom_stamp=lambda t: t - 30.0), 0.8, _STOP),)),
    Fault("people_stamped_30s_ago", "people stamped 30 s in the past, still arriving",
          (Phase(_scene(people_stamp=lambda t: t - 30.0), 0.8, _STOP),)),
    Fault("odom_stamped_3s_ahead", "odometry stamped 3 s in the future (a clock jump)",
          (Phase(_scene(odom_stamp=lambda t: t + 3.0), 0.8, _STOP),)),
    Fault("frozen_odometry", "odometry arriving with the same stamp again and again",
          (Phase(_frozen(), 1.2, _STOP, lambda cfg, period: cfg.odom_max_age + period),)),
    Fault("crowd_of_300", "300 tracked people (the nearest reach the network)",
          (Phase(_scene(walkers=_crowd(300)), 1.5, _DRIVE),)),
    Fault("burst_100hz", "every input at 100 Hz", (Phase(_scene(), 1.0, _DRIVE, hz=100.0),)),
    Fault("topics_stop_and_restart", "every input stops for 1 s, then comes back",
          (Phase(_silent, 1.0, _STOP, lambda cfg, period: min(cfg.stale_after, cfg.odom_max_age) + period),
           Phase(_scene(), 0.8, _DRIVE))),
    Fault("goal_reached_then_new_goal", "the robot arrives at its goal, then a new goal is sent",
          (Phase(_scene(robot=GOAL), 0.8, _STOP), Phase(_scene(robot=GOAL, goal=START), 0.8, _DRIVE))),
)
"""Every fault of the fault-injection suite, by name."""
