"""A ROS 2 bridge over DDS: odometry, goal and tracked people in, `geometry_msgs/Twist` on cmd_vel out.

ROS 2 nodes talk DDS; this bridge joins them as a plain DDS participant (Cyclone DDS's Python
binding), so nothing ROS needs to be built or installed beside aemcarl. Every control period it
takes the latest `nav_msgs/Odometry`, `geometry_msgs/PoseStamped` goal and `people_msgs/People`,
asks the `Navigator` for a velocity and publishes it. It publishes zero velocity when odometry or
people are older than `stale_after` seconds (a tracker that sees nobody must still publish empty
`People` messages), before the first goal, and once the goal is reached.

Frames: the goal and the people must be in the odometry's frame (`odom`); the command is in the
robot's body frame, as `cmd_vel` is (holonomic: linear.x / linear.y; unicycle: linear.x and
angular.z). Network: unless a Cyclone DDS config is given (`dds_config`, or `CYCLONEDDS_URI`
when `use_environment`), the bridge stays on the loopback interface with multicast off and
127.0.0.1 as its only peer, so nothing it sends leaves the machine.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from aemcarl.deploy import ros2_msgs as msg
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
    """Topics (ROS 2 names), rates and the DDS domain of the bridge."""

    odom_topic: str = "/odom"
    goal_topic: str = "/goal_pose"
    """RViz's and Nav2's goal topic."""
    people_topic: str = "/people"
    cmd_topic: str = "/cmd_vel"
    rate: float | None = None
    """Commands per second; None: 1 / the navigator's control period (the period it was trained for)."""
    stale_after: float = 0.5
    """Seconds after which odometry or people count as lost (zero velocity)."""
    person_radius: float = 0.3
    """Radius (m) given to every tracked person (`people_msgs/Person` carries none)."""
    goal_tolerance: float | None = None
    """Distance (m) at which the goal counts as reached; None: the robot's radius."""
    robot_radius: float = 0.3
    v_pref: float = 1.0
    domain_id: int = 0
    """ROS_DOMAIN_ID of the ROS 2 system."""
    dds_config: str | None = None
    """A Cyclone DDS XML config (string or file:// URL); None: loopback only (`LOOPBACK_CONFIG`)."""

    def __post_init__(self) -> None:
        for name in ("stale_after", "person_radius", "robot_radius", "v_pref"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if self.rate is not None and not self.rate > 0:
            raise ConfigError(f"rate must be > 0 commands per second, got {self.rate!r}")
        if not 0 <= self.domain_id <= 232:
            raise ConfigError(f"domain_id must be in [0, 232] (ROS_DOMAIN_ID), got {self.domain_id!r}")


def yaw(q: msg.Quaternion) -> float:
    """Heading (rad) of a planar orientation quaternion."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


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


def loopback_domain(domain_id: int, config: str | None = None) -> object:
    """Create DDS domain `domain_id` with `config` (default: loopback only); keep the result alive."""
    from cyclonedds.domain import Domain

    return Domain(domain_id, config or LOOPBACK_CONFIG)


class Ros2Bridge:
    """The DDS participant that drives a robot with a Navigator (see the module docstring)."""

    def __init__(self, navigator: Navigator, config: BridgeConfig = BridgeConfig(),  # noqa: B008
                 clock: Callable[[], float] = time.monotonic) -> None:
        from cyclonedds.core import Policy, Qos
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic
        from cyclonedds.util import duration

        self.navigator, self.config, self.clock = navigator, config, clock
        self.period = 1.0 / config.rate if config.rate else navigator.control_period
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
        self.latest: dict[str, object] = {}
        self.received: dict[str, float] = {}
        self.status = "waiting"
        """Why the last command was what it was: driving, waiting (no goal yet), stale, goal reached."""

    def poll(self) -> None:
        """Keep the newest sample of each input and when it arrived."""
        now = self.clock()
        for key, reader in self._readers.items():
            samples = reader.take(N=16)
            if samples:
                self.latest[key], self.received[key] = samples[-1], now

    def command(self) -> msg.Twist:
        """The Twist for the current inputs (zero when they are missing, stale or the goal is reached)."""
        now, cfg = self.clock(), self.config
        if "goal" not in self.latest or "odom" not in self.latest:
            self.status = "waiting"
            return msg.Twist()
        if any(now - self.received.get(key, -math.inf) > cfg.stale_after for key in ("odom", "people")):
            self.status = "stale"
            return msg.Twist()
        robot = robot_from_odometry(self.latest["odom"], self.latest["goal"], cfg.robot_radius, cfg.v_pref)
        tolerance = cfg.goal_tolerance if cfg.goal_tolerance is not None else cfg.robot_radius
        if math.dist(robot.position, robot.goal) < tolerance:
            self.status = "goal reached"
            return msg.Twist()
        self.status = "driving"
        command = self.navigator.act(robot, people_rows(self.latest["people"], cfg.person_radius))
        return twist_command(command, robot, self.navigator.kinematics)

    def step(self) -> msg.Twist:
        """Poll, decide and publish once; returns what was published."""
        self.poll()
        twist = self.command()
        self.writer.write(twist)
        return twist

    def stop(self) -> None:
        """Publish zero velocity: the robot stands still when the bridge goes away."""
        self.status = "stopped"
        self.writer.write(msg.Twist())

    def spin(self, seconds: float | None = None, on_step: Callable[[msg.Twist], None] | None = None) -> int:
        """Publish at the bridge's rate for `seconds` (None: until interrupted); returns the commands sent."""
        start = next_tick = time.monotonic()
        sent = 0
        while seconds is None or time.monotonic() - start < seconds:
            twist = self.step()
            sent += 1
            if on_step is not None:
                on_step(twist)
            next_tick += self.period
            time.sleep(max(0.0, next_tick - time.monotonic()))
        return sent


def dds_config_from_environment(use_environment: bool) -> str | None:
    """`CYCLONEDDS_URI` when the user opts in to their own DDS network setup, else None (loopback)."""
    if not use_environment:
        return None
    uri = os.environ.get("CYCLONEDDS_URI")
    if not uri:
        raise ConfigError("--dds-from-environment needs CYCLONEDDS_URI set to a Cyclone DDS config")
    return uri
