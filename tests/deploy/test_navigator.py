"""The robot-side Navigator: any crowd from 0 to 100 people, the same choice as the policy, one-line input errors."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aemcarl.deploy import Navigator, RobotState
from aemcarl.errors import ConfigError
from aemcarl.policies.loading import load_policy
from aemcarl.sim import make_config

ROBOT = RobotState(position=(0.0, -4.0), velocity=(0.0, 0.5), goal=(0.0, 4.0))


def crowd(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.c_[rng.uniform(-4, 4, (n, 2)), rng.uniform(-1, 1, (n, 2)), rng.uniform(0.2, 0.5, n)]


@pytest.fixture(scope="module")
def aemcarl_nav():
    return Navigator.from_checkpoint("aemcarl")


@pytest.fixture(scope="module")
def sarl_nav():
    return Navigator.from_checkpoint("sarl")


@pytest.mark.parametrize("people", [0, 1, 5, 100])
def test_any_crowd_size_gives_a_bounded_velocity(aemcarl_nav, sarl_nav, people):
    for nav in (aemcarl_nav, sarl_nav):
        command = nav.act(ROBOT, crowd(people))
        assert command.shape == (2,) and np.all(np.isfinite(command))
        assert np.hypot(*command) <= ROBOT.v_pref + 1e-9


def test_nobody_in_view_heads_for_the_goal(aemcarl_nav):
    command = aemcarl_nav.act(ROBOT, [])
    assert command[1] > 0.5  # the goal is straight ahead (+y)


def test_the_choice_is_the_policys_on_the_same_observation(aemcarl_nav):
    policy, _ = load_policy("aemcarl", aemcarl_nav.cfg)
    for seed in range(5):
        humans = crowd(6, seed)
        expected = policy.act({"robot": ROBOT.as_row(), "humans": humans})
        np.testing.assert_array_equal(aemcarl_nav.act(ROBOT, humans), expected)


@pytest.mark.parametrize("name", ["sarl_paper@1", "sarl_paper@ensemble"])
def test_a_shipped_seed_and_the_seeds_ensemble_drive_as_their_policies_do(name):
    """`NAME@SEED` and `NAME@ensemble` are Navigator names as they are everywhere else: the same choices."""
    nav = Navigator.from_checkpoint(name)
    policy, _ = load_policy(name, nav.cfg)
    for seed in range(3):
        humans = crowd(6, seed)
        np.testing.assert_array_equal(nav.act(ROBOT, humans), policy.act({"robot": ROBOT.as_row(), "humans": humans}))
    with pytest.raises(ConfigError, match="no shipped checkpoint of seed 7"):
        Navigator.from_checkpoint("sarl_paper@7")


def test_the_order_of_the_people_does_not_matter(aemcarl_nav):
    humans = crowd(12, seed=3)
    order = np.random.default_rng(1).permutation(12)
    np.testing.assert_allclose(aemcarl_nav.act(ROBOT, humans[order]), aemcarl_nav.act(ROBOT, humans))


def test_a_row_of_nine_numbers_is_a_robot_state(sarl_nav):
    humans = crowd(4)
    np.testing.assert_array_equal(sarl_nav.act(ROBOT.as_row().tolist(), humans), sarl_nav.act(ROBOT, humans))


def test_unicycle_commands_speed_and_turn_rate():
    nav = Navigator.from_checkpoint("sarl", kinematics="unicycle")
    v, omega = nav.act(dataclasses.replace(ROBOT, heading=np.pi / 2), crowd(3))
    assert 0 <= v <= 1 and abs(omega) <= np.pi / 4 / nav.control_period + 1e-9


def test_learned_lookahead_uses_the_policys_predictor():
    nav = Navigator.from_checkpoint("mp_rgl_onestep", lookahead="learned")
    assert nav.provenance["lookahead"] == "learned"
    assert np.all(np.isfinite(nav.act(ROBOT, crowd(5))))


@pytest.mark.parametrize(("robot", "humans", "message"), [
    (ROBOT, [[0, 0, 0, 0, float("nan")]], "humans[0].radius is nan"),
    (ROBOT, [[0, 0, 0, 0, 0.3], [1, 1, 0, 0, -0.2]], "humans[1].radius is -0.2"),
    (ROBOT, [[0, 0, 0, 0]], "expected an (N, 5) array"),
    (ROBOT, [[0, 0, 0, 0, 30.0]], "humans[0].radius is 30.0: must be in [0, 3.0] m"),
    (ROBOT, [[0, 0, 1200.0, 0, 0.3]], "humans[0] speed is 1.2e+03 m/s"),
    (ROBOT, [[0, float("inf"), 0, 0, 0.3]], "humans[0].py is inf"),
    ([0, 0, 0, 0, 0.3, 1, 1, 1], [], "9 numbers"),
    ([0, 0, 0, 0, 0.3, 1, 1, 1, float("nan")], [], "robot.theta is nan"),
    (dataclasses.replace(ROBOT, radius=-0.3), [], "robot.radius is -0.3"),
    (dataclasses.replace(ROBOT, v_pref=0.0), [], "robot.v_pref is 0.0"),
    (dataclasses.replace(ROBOT, goal=(0.0, 4.0e6)), [], "robot goal"),
])
def test_bad_inputs_give_one_line_value_errors(sarl_nav, robot, humans, message):
    with pytest.raises(ValueError) as caught:
        sarl_nav.act(robot, humans)
    assert message in str(caught.value) and "\n" not in str(caught.value)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"lookahead": "ground_truth"}, "a robot has none"),
    ({"backend": "tensorrt"}, "unknown backend"),
    ({"lookahead": "learned"}, "has no learned human predictor"),
])
def test_bad_construction_is_a_config_error(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        Navigator.from_checkpoint("sarl", **kwargs)


def test_a_checkpoint_file_and_a_missing_one(tmp_path):
    from aemcarl.policies.loading import shipped_checkpoint

    nav = Navigator.from_checkpoint(shipped_checkpoint("sarl"))
    assert nav.provenance["policy"] == "sarl" and nav.provenance["commit"]
    with pytest.raises(ConfigError, match="no checkpoint"):
        Navigator.from_checkpoint(tmp_path / "missing.pt")


def test_the_cli_config_is_what_the_network_was_trained_for(aemcarl_nav):
    assert aemcarl_nav.control_period == make_config("paper").time_step


def test_decide_stops_with_a_reason_where_act_raises(sarl_nav):
    decision = sarl_nav.decide(dataclasses.replace(ROBOT, goal=(float("nan"), 4.0)), crowd(3))
    assert decision.stopped and decision.reason == "robot.gx is nan: every field must be finite"
    np.testing.assert_array_equal(decision.command, [0.0, 0.0])
    fine = sarl_nav.decide(ROBOT, crowd(3))
    assert not fine.stopped and fine.seconds > 0
    np.testing.assert_array_equal(fine.command, sarl_nav.act(ROBOT, crowd(3)))


@pytest.mark.parametrize(("robot", "humans", "message"), [
    ({"px": 0.0, "py": -4.0}, [], "robot: expected a RobotState or 9 numbers"),
    ("0 -4 0 0", [], "robot: expected a RobotState or 9 numbers"),
    (ROBOT, {"px": [1.0]}, "humans: expected an (N, 5) array of numbers"),
    (ROBOT, [[1, 2, 3, 4, 5], [1, 2]], "humans: expected an (N, 5) array of numbers"),
    (ROBOT, [["a", 0, 0, 0, 0.3]], "humans: expected an (N, 5) array of numbers"),
    (RobotState(position={"x": 0}, velocity=(0, 0), goal=(0, 4)), [], "robot: position, velocity and goal"),
])
def test_inputs_outside_the_contract_are_one_line_value_errors(sarl_nav, robot, humans, message):
    with pytest.raises(ValueError) as caught:
        sarl_nav.act(robot, humans)
    assert message in str(caught.value) and "\n" not in str(caught.value)
    decision = sarl_nav.decide(robot, humans)
    assert decision.stopped and message in decision.reason


def test_bad_people_are_dropped_or_kept_standing():
    from aemcarl.deploy.navigator import usable_people

    rows, dropped, repaired = usable_people([[0, 0, 0, 0, 0.3], [np.nan, 0, 0, 0, 0.3], [1, 1, np.inf, 0, 0.3],
                                             [2, 2, 0, 0, 9.0], [3, 3, 40.0, 0, 0.3]])
    assert (dropped, repaired) == (2, 2)
    np.testing.assert_array_equal(rows[:, :2], [[0, 0], [1, 1], [3, 3]])
    np.testing.assert_array_equal(rows[1:, 2:4], 0.0)


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 40), st.integers(1, 10), st.floats(0.5, 12.0), st.integers(0, 1000))
def test_the_crowd_limit_keeps_the_nearest_within_the_radius(n, k, radius, seed):
    from aemcarl.deploy.contract import CrowdLimit

    humans = crowd(n, seed) * np.array([3, 3, 1, 1, 1])
    kept = CrowdLimit(k, radius).select(np.array([0.0, 0.0]), humans)
    distance = np.hypot(humans[:, 0], humans[:, 1])
    within = np.sort(distance[distance <= radius])
    np.testing.assert_allclose(np.hypot(kept[:, 0], kept[:, 1]), within[:k])


def test_a_limited_navigator_decides_on_the_nearest_people():
    from aemcarl.deploy.contract import CrowdLimit

    humans = crowd(60, seed=4) * np.array([3, 3, 1, 1, 1])
    limited = Navigator.from_checkpoint("sarl", limit=CrowdLimit(8, 6.0))
    full = Navigator.from_checkpoint("sarl")
    nearest = CrowdLimit(8, 6.0).select(np.array(ROBOT.position), humans)
    np.testing.assert_array_equal(limited.act(ROBOT, humans), full.act(ROBOT, nearest))
    assert limited.decide(ROBOT, humans).considered == len(nearest) <= 8
