"""A ROS 2 bridge over DDS that fails safe: odometry, goal and tracked people in, `geometry_msgs/Twist` out.

ROS 2 nodes talk DDS; this bridge joins them as a plain DDS participant (Cyclone DDS's Python
binding), so nothing ROS needs to be built or installed beside aemcarl. On a fixed period it takes
the latest `nav_msgs/Odometry`, `geometry_msgs/PoseStamped` goal and `people_msgs/People`, asks the
`Navigator` for a velocity and publishes it on `cmd_vel`.

The safety contract (what Nav2's controller server and velocity smoother do, and what a ROS 2
node owes a robot):

- **It never dies on input.** Every failure inside a control step (an invalid message, a
  Navigator error, an exception in the network) publishes a zero twist, logs one line naming what
  was wrong (at most one line per kind of fault every `log_interval` seconds, with a count of the
  lines held back) and the node runs on. One tracked person with a bad position is dropped, one
  with a bad velocity is planned around as standing (both counted); a bad robot state or goal is
  a stop. Shutdown (SIGINT, SIGTERM, the end of `--duration`) publishes zero last.
- **Stale means stop.** Odometry and people are judged by their `header.stamp` against this
  machine's clock (the ROS time of a node without sim time): older than `odom_max_age` /
  `people_max_age` is stale, as is a stamp more than `max_future` ahead (a clock jump, or clocks
  not synchronised); frozen odometry (the same stamp again and again) ages like any other. An
  unstamped message (stamp 0) is judged by arrival only. Either input not arriving for
  `stale_after` seconds is stale too. A tracker that sees nobody must still publish empty `People`.
- **Inputs as ROS defines them.** Orientation quaternions are normalised; a zero or non-finite one
  is a stop. Goal and people must be in the odometry's frame (`header.frame_id`; an empty frame id
  is taken to mean that frame); another frame is a stop naming both. The goal is reached when the
  robot's centre is within `goal_tolerance` of it (default: the robot's radius, the simulator's
  rule); then the command is zero until a new goal arrives.
- **Command limits.** The speed is clipped to `max_speed` and, when `max_accel` is set, the change
  of the commanded velocity per period to `max_accel * period`, as a velocity smoother would. A
  stop is not smoothed: it is zero at once, and the base brakes as it can.
- **Real time.** Ticks fall on a fixed grid of `1 / rate` seconds; a step that overruns its period
  skips the ticks it missed (never a burst to catch up), counts an overrun and logs it. Only the
  `Navigator.limit` nearest people within its radius reach the network, so a decision stays
  bounded in any crowd. Every `status_interval` seconds a status line is logged and published as
  JSON on `status_topic` (std_msgs/String): state, reason, decision and step time p50 / p99 over
  that interval, overruns, people dropped and repaired, commands sent and stops by kind.

Frames: the command is in the robot's body frame, as `cmd_vel` is (holonomic: linear.x /
linear.y; unicycle: linear.x and angular.z). Network: unless a Cyclone DDS config is given
(`dds_config`, or `CYCLONEDDS_URI` when `use_environment`), the bridge stays on the loopback
interface with multicast off and 127.0.0.1 as its only peer, so nothing it sends leaves the machine.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from aemcarl.deploy import ros2_msgs as msg
from aemcarl.deploy.contract import MAX_RADIUS, MAX_SPEED
from aemcarl.deploy.navigator import Navigator, RobotState
from aemcarl.errors import ConfigError

LOOPBACK_CONFIG = (
    '<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface name="lo"/></Interfaces>'
    "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
    '<MaxAutoParticipantIndex>32</MaxAutoParticipantIndex><Peers><Peer Address="127.0.0.1"/></Peers>'
    "</Discovery></Domain></CycloneDDS>"
)
"""Cyclone DDS on `lo` only: no multicast, unicast discovery to 127.0.0.1 (what tests and the default use)."""

@dataclass(frozen=True)
class BridgeConfig:
    """Topics (ROS 2 names), freshness rules, command limits, rates and the DDS domain of the bridge."""

    odom_topic: str = "/odom"
    goal_topic: str = "/goal_pose"
    """RViz's and Nav2's goal topic."""
    people_topic: str = "/people"
    cmd_topic: str = "/cmd_vel"
    status_topic: str = "/aemcarl/status"
    """std_msgs/String with one JSON object every `status_interval` seconds."""
    rate: float | None = None
    """Commands per second; None: 1 / the navigator's control period (the period it was trained for)."""
    stale_after: float = 0.5
    """Seconds without a new odometry or people message after which that input is lost (zero velocity)."""
    odom_max_age: float = 0.5
    """Largest age (s) of odometry by its header.stamp."""
    people_max_age: float = 0.5
    """Largest age (s) of the people by their header.stamp."""
    max_future: float = 0.1
    """How far (s) a stamp may lie ahead of this clock (small clock offsets) before it counts as a clock fault."""
    person_radius: float = 0.3
    """Radius (m) given to every tracked person (`people_msgs/Person` carries none)."""
    goal_tolerance: float | None = None
    """Distance (m) at which the goal counts as reached; None: the robot's radius."""
    robot_radius: float = 0.3
    v_pref: float = 1.0
    """The robot's preferred (top) speed the network plans with (m/s)."""
    max_speed: float | None = None
    """Largest commanded speed (m/s); None: v_pref."""
    max_accel: float | None = None
    """Largest change of the commanded velocity (m/s^2) between commands; None: off (the simulator's robot
    changes velocity at once, as the networks were trained)."""
    status_interval: float = 5.0
    log_interval: float = 2.0
    """Seconds between two log lines about the same kind of fault."""
    domain_id: int = 0
    """ROS_DOMAIN_ID of the ROS 2 system."""
    dds_config: str | None = None
    """A Cyclone DDS XML config (string or file:// URL); None: loopback only (`LOOPBACK_CONFIG`)."""

    def __post_init__(self) -> None:
        for name in ("stale_after", "odom_max_age", "people_max_age", "status_interval", "log_interval"):
            _check(name, getattr(self, name), 0, math.inf, "s")
        _check("max_future", self.max_future, 0, math.inf, "s", open_low=False)
        _check("person_radius", self.person_radius, 0, MAX_RADIUS, "m")
        _check("robot_radius", self.robot_radius, 0, MAX_RADIUS, "m")
        _check("v_pref", self.v_pref, 0, MAX_SPEED, "m/s")
        if self.max_speed is not None:
            _check("max_speed", self.max_speed, 0, MAX_SPEED, "m/s")
        if self.max_accel is not None:
            _check("max_accel", self.max_accel, 0, math.inf, "m/s^2")
        if self.goal_tolerance is not None:
            _check("goal_tolerance", self.goal_tolerance, 0, math.inf, "m")
        if self.rate is not None:
            _check("rate", self.rate, 0, math.inf, "commands per second")
        if not 0 <= self.domain_id <= 232:
            raise ConfigError(f"domain_id must be in [0, 232] (ROS_DOMAIN_ID), got {self.domain_id!r}")


def _check(name: str, value: float, low: float, high: float, unit: str, open_low: bool = True) -> None:
    """A one-line ConfigError unless low < value <= high (low <= value with `open_low=False`)."""
    ok = math.isfinite(value) if high == math.inf else True
    ok = ok and (value > low if open_low else value >= low) and value <= high
    if not ok:
        span = f"{'(' if open_low else '['}{low:g}, {high:g}]" if high != math.inf else \
            f"{'> ' if open_low else '>= '}{low:g}"
        raise ConfigError(f"{name} must be {'in ' if high != math.inf else ''}{span} {unit}, got {value!r}")


def yaw(q: msg.Quaternion) -> float:
    """Heading (rad) of a planar orientation quaternion, normalised first; a zero or non-finite one is a ValueError."""
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if not math.isfinite(norm) or norm < 1e-9:
        raise ValueError(f"quaternion ({q.x:g}, {q.y:g}, {q.z:g}, {q.w:g}) is not a rotation: its norm is {norm:g}")
    x, y, z, w = q.x / norm, q.y / norm, q.z / norm, q.w / norm
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def robot_from_odometry(odom: msg.Odometry, goal: msg.PoseStamped, radius: float, v_pref: float) -> RobotState:
    """The Navigator's robot state: odometry pose, its body-frame twist turned into the odom frame."""
    heading = yaw(odom.pose.pose.orientation)
    body = odom.twist.twist.linear
    c, s = math.cos(heading), math.sin(heading)
    return RobotState(position=(odom.pose.pose.position.x, odom.pose.pose.position.y),
                      velocity=(c * body.x - s * body.y, s * body.x + c * body.y),
                      goal=(goal.pose.position.x, goal.pose.position.y), heading=heading, radius=radius, v_pref=v_pref)


def people_rows(people: msg.People, radius: float) -> np.ndarray:
    """(N, 5) px, py, vx, vy, radius of every tracked person."""
    return np.array([[p.position.x, p.position.y, p.velocity.x, p.velocity.y, radius] for p in people.people],
                    dtype=np.float64).reshape(-1, 5)


def twist_command(command: np.ndarray, robot: RobotState, kinematics: str) -> msg.Twist:
    """The navigator's command as a body-frame Twist (holonomic: rotate the world velocity by -heading)."""
    if kinematics == "unicycle":
        return msg.Twist(linear=msg.Vector3(x=float(command[0])), angular=msg.Vector3(z=float(command[1])))
    c, s = math.cos(robot.heading), math.sin(robot.heading)
    vx, vy = float(command[0]), float(command[1])
    return msg.Twist(linear=msg.Vector3(x=c * vx + s * vy, y=-s * vx + c * vy))


def limit_twist(twist: msg.Twist, previous: msg.Twist, max_speed: float, max_step: float | None) -> msg.Twist:
    """`twist` with its linear speed clipped to `max_speed` and its change from `previous` to `max_step` m/s."""
    v = np.array([twist.linear.x, twist.linear.y])
    speed = float(np.hypot(*v))
    if speed > max_speed:
        v *= max_speed / speed
    if max_step is not None:
        before = np.array([previous.linear.x, previous.linear.y])
        change = v - before
        size = float(np.hypot(*change))
        if size > max_step:
            v = before + change * (max_step / size)
    return msg.Twist(linear=msg.Vector3(x=float(v[0]), y=float(v[1])), angular=msg.Vector3(z=twist.angular.z))


@dataclass(frozen=True)
class Tick:
    """What one control step published and why."""

    twist: msg.Twist
    state: str
    """driving, waiting (no goal or odometry yet), goal reached, or stop (a fault: see `reason`)."""
    reason: str = ""
    decision_seconds: float = 0.0
    dropped: int = 0
    repaired: int = 0


INPUTS = ("odom", "goal", "people")


class BridgeCore:
    """Every rule of the bridge's safety contract, on plain messages and clock readings (no DDS).

    `receive` the newest message of an input as it arrives; `tick` decides one command. `now` is a
    monotonic clock (arrival times), `wall` the clock stamps are compared with (seconds since the epoch).
    """

    def __init__(self, navigator: Navigator, config: BridgeConfig, period: float) -> None:
        self.navigator, self.config, self.period = navigator, config, period
        self.latest: dict[str, object] = {}
        self.arrived: dict[str, float] = {}
        self.frozen: dict[str, bool] = {}
        """Whether an input's newest message repeats the stamp of the one before it."""
        self.last_twist = msg.Twist()

    def receive(self, key: str, sample: object, arrived: float) -> None:
        """Keep `sample` as the newest message of input `key` (odom, goal or people)."""
        if key not in INPUTS:
            raise ValueError(f"unknown input {key!r}: expected one of {', '.join(INPUTS)}")
        before = self.latest.get(key)
        self.frozen[key] = before is not None and msg.stamp_seconds(before.header) is not None and \
            msg.stamp_seconds(before.header) == msg.stamp_seconds(sample.header)
        self.latest[key], self.arrived[key] = sample, arrived

    def tick(self, now: float, wall: float) -> Tick:
        """The command for the inputs held now: a stop with its reason on any fault, never an exception."""
        try:
            tick = self._decide(now, wall)
        except Exception as exc:  # noqa: BLE001 - a robot's bridge stops on any failure instead of dying
            tick = Tick(msg.Twist(), "stop", f"error: {type(exc).__name__}: {' '.join(str(exc).split())}")
        if tick.state != "driving":
            tick = Tick(msg.Twist(), tick.state, tick.reason, tick.decision_seconds, tick.dropped, tick.repaired)
        self.last_twist = tick.twist
        return tick

    def _decide(self, now: float, wall: float) -> Tick:
        cfg = self.config
        if "odom" not in self.latest or "goal" not in self.latest:
            missing = " and ".join(k for k in ("odom", "goal") if k not in self.latest)
            return Tick(msg.Twist(), "waiting", f"no {missing} yet")
        for key, max_age in (("odom", cfg.odom_max_age), ("people", cfg.people_max_age)):
            fault = self._freshness(key, max_age, now, wall)
            if fault:
                return Tick(msg.Twist(), "stop", fault)
        odom, goal, people = self.latest["odom"], self.latest["goal"], self.latest["people"]
        frame = odom.header.frame_id
        for key, sample in (("goal", goal), ("people", people)):
            if frame and sample.header.frame_id and sample.header.frame_id != frame:
                return Tick(msg.Twist(), "stop", f"frame: {key} in {sample.header.frame_id!r}, odometry in "
                                                 f"{frame!r}: publish them in one frame")
        try:
            robot = robot_from_odometry(odom, goal, cfg.robot_radius, cfg.v_pref)
        except ValueError as exc:
            return Tick(msg.Twist(), "stop", f"orientation: odometry {exc}")
        tolerance = cfg.goal_tolerance if cfg.goal_tolerance is not None else cfg.robot_radius
        distance = math.dist(robot.position, robot.goal)
        if distance < tolerance:  # NaN compares False: a NaN pose or goal goes on to the Navigator's refusal
            return Tick(msg.Twist(), "goal reached", f"{distance:.2f} m from the goal (tolerance {tolerance:g} m)")
        decision = self.navigator.decide(robot, people_rows(people, cfg.person_radius))
        if decision.stopped:
            return Tick(msg.Twist(), "stop", f"input: {decision.reason}", decision.seconds, decision.dropped,
                        decision.repaired)
        twist = twist_command(decision.command, robot, self.navigator.kinematics)
        max_step = None if cfg.max_accel is None else cfg.max_accel * self.period
        twist = limit_twist(twist, self.last_twist, cfg.max_speed or cfg.v_pref, max_step)
        return Tick(twist, "driving", "", decision.seconds, decision.dropped, decision.repaired)

    def _freshness(self, key: str, max_age: float, now: float, wall: float) -> str:
        """Why input `key` is not fresh, or '' when it is."""
        if key not in self.latest:
            return f"stale: no {key} message yet"
        silent = now - self.arrived[key]
        if silent > self.config.stale_after:
            return f"stale: no {key} message for {silent:.2f} s (stale after {self.config.stale_after:g} s)"
        stamped = msg.stamp_seconds(self.latest[key].header)
        if stamped is None:
            return ""
        age = wall - stamped
        if age > max_age:
            frozen = ", the same stamp repeated" if self.frozen.get(key) else ""
            return f"stale: {key} stamped {age:.2f} s ago (max age {max_age:g} s{frozen})"
        if -age > self.config.max_future:
            return (f"future: {key} stamped {-age:.2f} s ahead of this clock (max {self.config.max_future:g} s): "
                    "a clock jump, or clocks not synchronised")
        return ""


class ThrottledLog:
    """At most one line per kind every `interval` seconds; the next line says how many were held back."""

    def __init__(self, interval: float, clock: Callable[[], float], write: Callable[[str], None]) -> None:
        self.interval, self.clock, self.write = interval, clock, write
        self._last: dict[str, float] = {}
        self._held: Counter[str] = Counter()

    def line(self, kind: str, text: str) -> None:
        """Write `text` unless a line of `kind` was written less than `interval` seconds ago."""
        now = self.clock()
        if kind in self._last and now - self._last[kind] < self.interval:
            self._held[kind] += 1
            return
        held = self._held.pop(kind, 0)
        self._last[kind] = now
        self.write(text + (f" ({held} more like it held back)" if held else ""))


_DOMAINS: dict[int, object] = {}


def loopback_domain(domain_id: int, config: str | None = None) -> object:
    """DDS domain `domain_id` with `config` (default: loopback only), created once per process and kept alive.

    Cyclone DDS configures a domain once per process: a second participant of this process on the same
    domain (a test's robot beside an in-process bridge) shares the first one's configuration.
    """
    from cyclonedds.domain import Domain

    if domain_id not in _DOMAINS:
        _DOMAINS[domain_id] = Domain(domain_id, config or LOOPBACK_CONFIG)
    return _DOMAINS[domain_id]


class Ros2Bridge:
    """The DDS participant that drives a robot with a Navigator (see the module docstring)."""

    def __init__(self, navigator: Navigator, config: BridgeConfig = BridgeConfig(),  # noqa: B008
                 clock: Callable[[], float] = time.monotonic, wall: Callable[[], float] = time.time,
                 write: Callable[[str], None] = lambda line: print(line, flush=True)) -> None:
        from cyclonedds.core import Policy, Qos
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic
        from cyclonedds.util import duration

        self.navigator, self.config, self.clock, self.wall, self.write = navigator, config, clock, wall, write
        self.period = 1.0 / config.rate if config.rate else navigator.control_period
        self.core = BridgeCore(navigator, config, self.period)
        self.log = ThrottledLog(config.log_interval, clock, write)
        self._domain = loopback_domain(config.domain_id, config.dds_config)
        self.participant = DomainParticipant(config.domain_id)
        # Best-effort readers match reliable and best-effort publishers alike (ROS 2 sensor QoS or default QoS);
        # the command is reliable, keep-last 10, as ROS 2's default publisher is.
        inputs = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1))
        output = Qos(Policy.Reliability.Reliable(duration(milliseconds=100)), Policy.History.KeepLast(10))
        self._readers = {
            key: DataReader(self.participant, Topic(self.participant, msg.ros_topic(topic), kind), qos=inputs)
            for key, topic, kind in (("odom", config.odom_topic, msg.Odometry),
                                     ("goal", config.goal_topic, msg.PoseStamped),
                                     ("people", config.people_topic, msg.People))
        }
        self.writer = DataWriter(self.participant, Topic(self.participant, msg.ros_topic(config.cmd_topic), msg.Twist),
                                 qos=output)
        self.status_writer = DataWriter(
            self.participant, Topic(self.participant, msg.ros_topic(config.status_topic), msg.String), qos=output)
        self.state = "waiting"
        """Why the last command was what it was: driving, waiting, goal reached, stop, stopped (shut down)."""
        self.reason = ""
        self.commands = self.overruns = self.dropped = self.repaired = 0
        self.stops: Counter[str] = Counter()
        """Stopping ticks by kind of fault (stale, future, frame, orientation, input, error)."""
        self.decisions: list[float] = []
        """Seconds of the Navigator's decisions since the last status report."""
        self.steps: list[float] = []
        """Seconds from reading the inputs to the command written, per step since the last status report."""

    def poll(self) -> None:
        """Hand the newest sample of each input, and when it arrived, to the core."""
        now = self.clock()
        for key, reader in self._readers.items():
            samples = reader.take(N=256)
            if samples:
                self.core.receive(key, samples[-1], now)

    def step(self) -> Tick:
        """Poll, decide and publish once; returns what was published (zero on any failure)."""
        began = time.perf_counter()
        try:
            self.poll()
            tick = self.core.tick(self.clock(), self.wall())
        except Exception as exc:  # noqa: BLE001 - reading DDS failed: stop, say why, run on
            tick = Tick(msg.Twist(), "stop", f"error: {type(exc).__name__}: {' '.join(str(exc).split())}")
        self.writer.write(tick.twist)
        self.steps.append(time.perf_counter() - began)
        self.commands += 1
        self._account(tick)
        return tick

    def _account(self, tick: Tick) -> None:
        if tick.decision_seconds:
            self.decisions.append(tick.decision_seconds)
        self.dropped += tick.dropped
        self.repaired += tick.repaired
        if tick.dropped or tick.repaired:
            self.log.line("people", f"people: {tick.dropped} dropped (bad position or radius), {tick.repaired} "
                                    "planned as standing (bad velocity) this step")
        if tick.state == "stop":
            kind = tick.reason.split(":", 1)[0]
            self.stops[kind] += 1
            self.log.line(kind, f"stop: {tick.reason}")
        elif tick.state != self.state:  # a flapping input logs one line per state per log interval, not per tick
            self.log.line(f"state {tick.state}", f"state: {tick.state}{f' ({tick.reason})' if tick.reason else ''}")
        self.state, self.reason = tick.state, tick.reason

    def status(self) -> dict:
        """The bridge's health: timings (ms) since the last report, counts since the start.

        Decision and step (inputs read to command written) time p50 / p99, overruns, people dropped
        and repaired, commands and stops by kind.
        """

        def percentiles(seconds: list[float]) -> tuple[float, float]:
            if not seconds:
                return 0.0, 0.0
            p50, p99 = np.percentile(np.array(seconds) * 1e3, [50, 99])
            return round(float(p50), 3), round(float(p99), 3)

        (d50, d99), (s50, s99) = percentiles(self.decisions), percentiles(self.steps)
        return {"state": self.state, "reason": self.reason, "period_ms": round(self.period * 1e3, 3),
                "decision_ms_p50": d50, "decision_ms_p99": d99, "step_ms_p50": s50, "step_ms_p99": s99,
                "window_steps": len(self.steps), "overruns": self.overruns, "commands": self.commands,
                "people_dropped": self.dropped, "people_repaired": self.repaired, "stops": dict(self.stops)}

    def report(self) -> dict:
        """Log the status line and publish it on the status topic; the timing window starts again."""
        status = self.status()
        self.decisions, self.steps = [], []
        why = f" ({status['reason']})" if status["reason"] else ""
        self.write(f"status: {status['state']}{why} | decisions "
                   f"p50 {status['decision_ms_p50']:.1f} ms, p99 {status['decision_ms_p99']:.1f} ms (period "
                   f"{status['period_ms']:.0f} ms) | {status['overruns']} overruns | {status['people_dropped']} people "
                   f"dropped, {status['people_repaired']} repaired | {status['commands']} commands")
        try:
            self.status_writer.write(msg.String(data=json.dumps(status)))
        except Exception as exc:  # noqa: BLE001 - the status is best effort; the commands are what matter
            self.log.line("status", f"status topic: {type(exc).__name__}: {exc}")
        return status

    def stop(self) -> None:
        """Publish zero velocity: the robot stands still when the bridge goes away."""
        self.state = "stopped"
        self.writer.write(msg.Twist())
        self.writer.wait_for_acks(int(0.5e9))  # the last word must reach a reliable subscriber before we exit

    def spin(self, seconds: float | None = None, on_step: Callable[[Tick], None] | None = None) -> int:
        """Publish on a fixed grid of periods for `seconds` (None: until interrupted); returns the commands sent.

        A step that ends past its tick skips the ticks it missed: one command per period at most.
        """
        start = next_tick = self.clock()
        next_status = start + self.config.status_interval
        sent = 0
        while seconds is None or self.clock() - start < seconds:
            began = self.clock()
            tick = self.step()
            sent += 1
            if on_step is not None:
                on_step(tick)
            next_tick += self.period
            now = self.clock()
            if now > next_tick:
                missed = math.floor((now - next_tick) / self.period) + 1
                next_tick += missed * self.period
                self.overruns += 1
                self.log.line("overrun", f"overrun: a step took {(now - began) * 1e3:.0f} ms against a period of "
                                         f"{self.period * 1e3:.0f} ms; {missed} tick(s) skipped")
            if now >= next_status:
                self.report()
                next_status = now + self.config.status_interval
            time.sleep(max(0.0, next_tick - self.clock()))
        return sent


def dds_config_from_environment(use_environment: bool) -> str | None:
    """`CYCLONEDDS_URI` when the user opts in to their own DDS network setup, else None (loopback)."""
    if not use_environment:
        return None
    uri = os.environ.get("CYCLONEDDS_URI")
    if not uri:
        raise ConfigError("--dds-from-environment needs CYCLONEDDS_URI set to a Cyclone DDS config")
    return uri
