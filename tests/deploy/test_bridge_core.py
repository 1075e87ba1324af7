"""The bridge's safety rules on plain messages and clock readings (no DDS): what `BridgeCore.tick` decides."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aemcarl.deploy import Navigator
from aemcarl.deploy import ros2_msgs as msg
from aemcarl.deploy.loopback import GOAL, HEADING, START, WALKERS, goal_pose, odometry, people
from aemcarl.deploy.ros2 import BridgeConfig, BridgeCore, ThrottledLog, limit_twist, yaw
from aemcarl.errors import ConfigError

WALL = 1.765e9  # seconds since the epoch of the "now" of these tests


@pytest.fixture(scope="module")
def navigator():
    return Navigator.from_checkpoint("sarl")


def core_with(navigator, inputs=None, **config) -> BridgeCore:
    core = BridgeCore(navigator, BridgeConfig(**config), period=0.25)
    odom, goal, crowd = inputs or (odometry(*START, HEADING, stamp=WALL), goal_pose(*GOAL, stamp=WALL),
                                   people(WALKERS, stamp=WALL))
    for key, sample in (("odom", odom), ("goal", goal), ("people", crowd)):
        if sample is not None:
            core.receive(key, sample, arrived=10.0)
    return core


def test_fresh_inputs_drive_as_the_navigator_decides(navigator):
    tick = core_with(navigator).tick(now=10.1, wall=WALL + 0.1)
    assert tick.state == "driving" and tick.reason == ""
    assert math.hypot(tick.twist.linear.x, tick.twist.linear.y) > 0


def test_before_a_goal_it_waits(navigator):
    core = core_with(navigator, (odometry(*START, HEADING, stamp=WALL), None, None))
    tick = core.tick(now=10.1, wall=WALL)
    assert (tick.state, tick.reason) == ("waiting", "no goal yet") and tick.twist == msg.Twist()


@pytest.mark.parametrize(("now", "wall", "reason"), [
    (10.6, WALL, "stale: no odom message for 0.60 s"),        # nothing arrived for 0.6 s
    (10.1, WALL + 0.7, "stale: odom stamped 0.70 s ago"),       # arriving, but stamped 0.7 s ago
    (10.1, WALL - 3.0, "future: odom stamped 3.00 s ahead"),    # this clock jumped back 3 s
])
def test_stale_and_future_inputs_stop(navigator, now, wall, reason):
    tick = core_with(navigator).tick(now=now, wall=wall)
    assert tick.state == "stop" and tick.reason.startswith(reason) and tick.twist == msg.Twist()


def test_unstamped_messages_are_judged_by_arrival_only(navigator):
    core = core_with(navigator, (odometry(*START, HEADING), goal_pose(*GOAL), people(WALKERS)))
    assert core.tick(now=10.1, wall=WALL + 1e6).state == "driving"
    assert core.tick(now=10.6, wall=WALL).reason.startswith("stale: no odom")


def test_frozen_odometry_says_so(navigator):
    core = core_with(navigator)
    core.receive("odom", odometry(*START, HEADING, stamp=WALL), arrived=10.5)  # the same stamp again
    tick = core.tick(now=10.55, wall=WALL + 0.6)
    assert tick.state == "stop" and "the same stamp repeated" in tick.reason


def test_a_quaternion_is_normalised_and_a_zero_one_stops(navigator):
    q = msg.Quaternion(0.0, 0.0, 0.5 * math.sin(0.4), 0.5 * math.cos(0.4))
    assert yaw(q) == pytest.approx(0.8)
    scaled = odometry(*START, HEADING, stamp=WALL, quaternion=(0, 0, 0.3 * math.sin(HEADING / 2),
                                                                0.3 * math.cos(HEADING / 2)))
    normal = core_with(navigator).tick(now=10.1, wall=WALL)
    odd = core_with(navigator, (scaled, goal_pose(*GOAL, stamp=WALL), people(WALKERS, stamp=WALL)))
    np.testing.assert_allclose([odd.tick(10.1, WALL).twist.linear.x, odd.tick(10.1, WALL).twist.linear.y],
                               [normal.twist.linear.x, normal.twist.linear.y], atol=1e-9)
    for bad in ((0.0, 0.0, 0.0, 0.0), (0.0, 0.0, math.inf, 1.0)):
        zero = odometry(*START, HEADING, stamp=WALL, quaternion=bad)
        tick = core_with(navigator, (zero, goal_pose(*GOAL, stamp=WALL), people(WALKERS, stamp=WALL))).tick(10.1, WALL)
        assert tick.state == "stop" and tick.reason.startswith("orientation: odometry quaternion")


def test_frames_must_agree_and_empty_means_the_odometry_frame(navigator):
    inputs = (odometry(*START, HEADING, stamp=WALL), goal_pose(*GOAL, stamp=WALL, frame="map"),
              people(WALKERS, stamp=WALL))
    tick = core_with(navigator, inputs).tick(10.1, WALL)
    assert tick.state == "stop" and "goal in 'map', odometry in 'odom'" in tick.reason
    inputs = (odometry(*START, HEADING, stamp=WALL), goal_pose(*GOAL, stamp=WALL, frame=""),
              people(WALKERS, stamp=WALL, frame=""))
    assert core_with(navigator, inputs).tick(10.1, WALL).state == "driving"


def test_the_goal_reached_rule_is_the_tolerance(navigator):
    near = (odometry(0.0, 3.8, HEADING, stamp=WALL), goal_pose(*GOAL, stamp=WALL), people(WALKERS, stamp=WALL))
    assert core_with(navigator, near).tick(10.1, WALL).state == "goal reached"  # 0.2 m < the robot's 0.3 m
    assert core_with(navigator, near, goal_tolerance=0.1).tick(10.1, WALL).state == "driving"


def test_speed_and_acceleration_limits(navigator):
    tick = core_with(navigator, max_speed=0.4).tick(10.1, WALL)
    assert math.hypot(tick.twist.linear.x, tick.twist.linear.y) == pytest.approx(0.4)
    core = core_with(navigator, max_accel=0.8)  # 0.8 m/s^2 over a 0.25 s period: 0.2 m/s per command
    speeds = []
    for k in range(6):
        twist = core.tick(10.0 + 0.05 * k, WALL).twist
        speeds.append(math.hypot(twist.linear.x, twist.linear.y))
    assert speeds[:4] == pytest.approx([0.2, 0.4, 0.6, 0.8])
    core.receive("odom", odometry(float("nan"), -4.0, HEADING, stamp=WALL), arrived=10.3)
    assert core.tick(10.31, WALL).twist == msg.Twist()  # a stop is zero at once, never smoothed


@settings(max_examples=50, deadline=None)
@given(st.floats(-2, 2), st.floats(-2, 2), st.floats(-2, 2), st.floats(-2, 2), st.floats(0.1, 2), st.floats(0.05, 1))
def test_limited_twists_respect_both_limits(vx, vy, px, py, max_speed, max_step):
    before = msg.Twist(linear=msg.Vector3(px, py, 0.0))
    out = limit_twist(msg.Twist(linear=msg.Vector3(vx, vy, 0.0)), before, max_speed, max_step)
    assert math.hypot(out.linear.x - px, out.linear.y - py) <= max_step + 1e-9
    if math.hypot(px, py) <= max_speed:  # from within the speed limit, a command stays within it
        assert math.hypot(out.linear.x, out.linear.y) <= max_speed + 1e-9


def test_bad_people_are_dropped_or_repaired_and_the_robot_drives_on(navigator):
    crowd = people(np.r_[WALKERS, [[np.nan, 1.0, 0.0, 0.0], [2.0, 2.0, 50.0, 0.0]]], stamp=WALL)
    tick = core_with(navigator, (odometry(*START, HEADING, stamp=WALL), goal_pose(*GOAL, stamp=WALL), crowd)).tick(
        10.1, WALL)
    assert tick.state == "driving" and (tick.dropped, tick.repaired) == (1, 1)


def test_an_exception_anywhere_in_a_step_is_a_stop_not_a_crash(navigator):
    core = core_with(navigator)
    core.latest["people"] = "not a People message"
    tick = core.tick(10.1, WALL)
    assert tick.state == "stop" and tick.reason.startswith("error: AttributeError") and tick.twist == msg.Twist()


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"person_radius": 5.0}, "person_radius must be in (0, 3]"), ({"v_pref": 12.0}, "v_pref must be in (0, 10]"),
    ({"odom_max_age": 0.0}, "odom_max_age must be > 0"), ({"max_future": -0.1}, "max_future must be >= 0"),
    ({"max_accel": math.nan}, "max_accel must be > 0"), ({"rate": 0.0}, "rate must be > 0"),
])
def test_limits_are_checked_as_the_navigator_checks_them(kwargs, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace("]", r"\]")):
        BridgeConfig(**kwargs)


def test_the_log_holds_back_repeats():
    clock, lines = [0.0], []
    log = ThrottledLog(2.0, lambda: clock[0], lines.append)
    for t in np.arange(0, 5, 0.25):
        clock[0] = float(t)
        log.line("stale", "stop: stale")
    log.line("frame", "stop: frame")
    assert lines == ["stop: stale", "stop: stale (7 more like it held back)", "stop: stale (7 more like it held back)",
                     "stop: frame"]
