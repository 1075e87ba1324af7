"""The ROS 2 bridge, end to end over DDS on loopback: a second participant plays the robot and its tracker."""

import math
import os
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from aemcarl.deploy import Navigator, RobotState
from aemcarl.deploy import ros2_msgs as msg
from aemcarl.deploy.ros2 import (
    LOOPBACK_CONFIG,
    BridgeConfig,
    loopback_domain,
    people_rows,
    robot_from_odometry,
    twist_command,
    yaw,
)
from aemcarl.errors import ConfigError

DOMAIN = 42  # away from a ROS 2 system's default 0


def odometry(x: float, y: float, heading: float, body_vx: float = 0.0) -> msg.Odometry:
    odom = msg.Odometry(header=msg.Header(frame_id="odom"), child_frame_id="base_link")
    odom.pose.pose.position = msg.Point(x, y, 0.0)
    odom.pose.pose.orientation = msg.Quaternion(0.0, 0.0, math.sin(heading / 2), math.cos(heading / 2))
    odom.twist.twist.linear = msg.Vector3(body_vx, 0.0, 0.0)
    return odom


def goal_pose(x: float, y: float) -> msg.PoseStamped:
    goal = msg.PoseStamped(header=msg.Header(frame_id="odom"))
    goal.pose.position = msg.Point(x, y, 0.0)
    return goal


PEOPLE = msg.People(header=msg.Header(frame_id="odom"), people=[
    msg.Person(name="a", position=msg.Point(0.3, -1.0, 0.0), velocity=msg.Point(0.0, -0.8, 0.0)),
    msg.Person(name="b", position=msg.Point(-1.0, 0.5, 0.0), velocity=msg.Point(0.6, 0.0, 0.0)),
])


def test_the_default_dds_config_is_loopback_only():
    root = ET.fromstring(LOOPBACK_CONFIG)
    assert [i.get("name") for i in root.iter("NetworkInterface")] == ["lo"]
    assert root.find(".//AllowMulticast").text == "false"
    assert [p.get("Address") for p in root.iter("Peer")] == ["127.0.0.1"]


def test_odometry_becomes_the_navigators_robot_state():
    odom = odometry(1.0, 2.0, math.pi / 2, body_vx=0.5)
    assert yaw(odom.pose.pose.orientation) == pytest.approx(math.pi / 2)
    robot = robot_from_odometry(odom, goal_pose(1.0, 6.0), radius=0.3, v_pref=1.0)
    assert robot.position == (1.0, 2.0) and robot.goal == (1.0, 6.0)
    np.testing.assert_allclose(robot.velocity, (0.0, 0.5), atol=1e-12)  # body +x is world +y when facing +y
    rows = people_rows(PEOPLE, 0.25)
    np.testing.assert_array_equal(rows[:, 4], [0.25, 0.25])
    assert people_rows(msg.People(), 0.3).shape == (0, 5)


def test_a_world_velocity_is_commanded_in_the_body_frame():
    robot = RobotState(position=(0, 0), velocity=(0, 0), goal=(0, 4), heading=math.pi / 2)
    twist = twist_command(np.array([0.0, 1.0]), robot, "holonomic")  # world +y = straight ahead
    assert twist.linear.x == pytest.approx(1.0) and twist.linear.y == pytest.approx(0.0, abs=1e-12)
    twist = twist_command(np.array([0.7, -0.3]), robot, "unicycle")
    assert (twist.linear.x, twist.angular.z) == (0.7, -0.3)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"rate": 0.0}, "rate must be > 0"), ({"stale_after": -1.0}, "stale_after must be > 0"),
    ({"domain_id": 300}, "domain_id must be in"),
])
def test_bad_bridge_config(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        BridgeConfig(**kwargs)


def test_the_bridge_answers_as_the_navigator_and_stops_when_inputs_go_stale():
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    env.pop("CYCLONEDDS_URI", None)
    bridge = subprocess.Popen(
        [sys.executable, "-m", "aemcarl.cli", "ros2", "--checkpoint", "sarl", "--domain-id", str(DOMAIN),
         "--rate", "20", "--stale-after", "0.4", "--duration", "60"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
    )
    try:
        banner = bridge.stdout.readline()
        assert "aemcarl ros2:" in banner and "loopback only" in banner, banner
        domain = loopback_domain(DOMAIN)  # noqa: F841  (this process's side, on loopback too)
        dp = DomainParticipant(DOMAIN)
        writers = {name: DataWriter(dp, Topic(dp, msg.ros_topic(name), kind))
                   for name, kind in (("odom", msg.Odometry), ("goal_pose", msg.PoseStamped),
                                      ("people", msg.People))}
        commands = DataReader(dp, Topic(dp, msg.ros_topic("cmd_vel"), msg.Twist),
                              qos=Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(500)))
        odom, goal = odometry(0.0, -4.0, 0.3), goal_pose(0.0, 4.0)
        expected = Navigator.from_checkpoint("sarl").act(
            robot_from_odometry(odom, goal, 0.3, 1.0), people_rows(PEOPLE, 0.3))
        expected_twist = twist_command(expected, robot_from_odometry(odom, goal, 0.3, 1.0), "holonomic")

        driving, deadline = [], time.monotonic() + 60
        while len(driving) < 10 and time.monotonic() < deadline:
            for name, sample in (("odom", odom), ("goal_pose", goal), ("people", PEOPLE)):
                writers[name].write(sample)
            time.sleep(0.05)
            driving += [t for t in commands.take(N=50) if t.linear.x != 0 or t.linear.y != 0]
        assert len(driving) >= 10, "no commands from the bridge"
        for twist in driving:
            assert twist.linear.x == pytest.approx(expected_twist.linear.x, abs=1e-12)
            assert twist.linear.y == pytest.approx(expected_twist.linear.y, abs=1e-12)

        time.sleep(1.0)  # inputs stop: after 0.4 s the bridge must stand the robot still
        commands.take(N=200)
        time.sleep(0.5)
        after = commands.take(N=200)
        assert len(after) >= 5 and all(t.linear.x == t.linear.y == t.angular.z == 0 for t in after)

        for _ in range(20):  # driving again, then stopped: its last word is zero velocity
            for name, sample in (("odom", odom), ("goal_pose", goal), ("people", PEOPLE)):
                writers[name].write(sample)
            time.sleep(0.05)
        bridge.terminate()
        assert bridge.wait(timeout=30) == 0
        assert "stopped" in bridge.stdout.read()
        final = commands.take(N=200)
        assert any(t.linear.x != 0 for t in final) and final[-1].linear.x == final[-1].linear.y == 0
    finally:
        bridge.terminate()
        bridge.wait(timeout=30)
