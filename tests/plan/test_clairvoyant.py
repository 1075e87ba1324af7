"""The clairvoyant planner: every success it reports replays as one, and what no plan can do it does not claim."""

import dataclasses

import numpy as np
import pytest

from aemcarl.errors import ConfigError
from aemcarl.evaluate.ceiling import compute_ceiling
from aemcarl.plan import ceiling_of, roll_out, solve, verify
from aemcarl.sim import make_config
from aemcarl.sim.dynamics import event_name
from aemcarl.sim.scenarios import Case
from aemcarl.sim.simulator import CrowdSim, sample_episode

PAPER = make_config("paper", human_num=10)


@pytest.mark.parametrize(("setting", "cases"), [
    ({"human_num": 10}, range(6)),
    ({"human_num": 20, "kinematics": "unicycle"}, range(2)),
    ({"scenario": "replay", "train_scenario": "replay", "recording": "eth_univ"}, range(3)),
])
def test_every_reported_success_replays_as_a_success(setting, cases):
    cfg = dataclasses.replace(PAPER, **setting)
    solved = 0
    for c in cases:
        _, case = sample_episode(cfg, "test", c)
        plan = solve(roll_out(cfg, case), cfg, margin=0.0)
        if not plan.solved:
            continue
        replay = verify(cfg, case, plan.actions)  # a fresh simulator, the ordinary step
        assert replay.event == "success" and replay.steps == len(plan.actions) and replay.min_clearance >= 0
        result = ceiling_of(cfg, c, case)
        assert result.solvable and result.steps == len(plan.actions)
        solved += 1
    assert solved >= len(cases) - 1  # the search does find arrivals


def test_a_margin_holds_at_every_step_of_the_replay():
    _, case = sample_episode(PAPER, "test", 3)
    for margin in (0.1, 0.2):
        result = ceiling_of(PAPER, 3, case, margin=margin)
        assert result.solvable and result.min_clearance >= margin


def test_a_person_parked_on_the_goal_makes_the_case_unsolvable():
    cfg = dataclasses.replace(PAPER, time_limit=10.0)  # the whole space-time of 9 s is searched, not given up on
    parked = Case(robot=np.array([0.0, -4.0, 0.0, 4.0, 0.3, 1.0]), humans=np.array([[0.0, 4.0, 0.0, 4.0, 0.3, 1.0]]))
    result = ceiling_of(cfg, 0, parked, grid=0.1)
    assert not result.solvable and not result.exhausted
    free = Case(robot=parked.robot, humans=np.array([[3.0, 0.0, 3.0, 0.0, 0.3, 1.0]]))
    assert ceiling_of(cfg, 0, free, grid=0.1).solvable  # the same robot, the person out of the way


def test_a_reactive_setting_is_refused_with_the_reason():
    with pytest.raises(ConfigError, match="the robot is visible"):
        roll_out(dataclasses.replace(PAPER, robot_visible=True), sample_episode(PAPER, "test", 0)[1])
    with pytest.raises(ConfigError, match="mixed crowd"):
        compute_ceiling(dataclasses.replace(PAPER, human_policy="mixed"), range(2), use_cache=False)


def test_the_cache_answers_without_searching_again(tmp_path):
    first = compute_ceiling(PAPER, range(3), cache=tmp_path)
    again = compute_ceiling(PAPER, range(4), cache=tmp_path)
    assert first.computed == 3 and again.computed == 1
    assert [c.to_dict() for c in again.cases[:3]] == [c.to_dict() for c in first.cases]
    (next(tmp_path.iterdir())).open("a").write('{"case": 9, "torn')  # a kill mid-line loses that line only
    assert compute_ceiling(PAPER, range(4), cache=tmp_path).computed == 0


# ---------------------------------------------------------------- the protocol's fine print (docs/protocol.md)
def test_the_swept_check_moves_people_with_the_previous_steps_velocity():
    """People start at rest, so step 0 sweeps them standing, wherever ORCA sends them next."""
    sim = CrowdSim(PAPER)
    sim.reset([sample_episode(PAPER, "test", 0)[1]])
    assert not sim.state.human_vel.any()
    moving = sim.human_step().vel
    assert np.abs(moving).max() > 0.1  # ORCA does move them during step 0
    future = roll_out(PAPER, sample_episode(PAPER, "test", 0)[1])
    np.testing.assert_array_equal(future.vel[0], 0.0)  # ...but step 0's collision test sees them at rest
    np.testing.assert_array_equal(future.vel[1], moving[0])  # and step 1's with the velocity of step 0


def test_float_time_gives_one_extra_step():
    """0.2 s added 95 times is 18.999999999999964 < 19: the paper preset times out on step 97, not 96."""
    cfg = make_config("paper", human_num=1)
    sim = CrowdSim(cfg)
    sim.reset([sample_episode(cfg, "test", 0)[1]])
    events = [event_name(sim.step(np.zeros((1, 2))).event[0]) for _ in range(97)]
    assert events.index("timeout") == 96 and "timeout" not in events[:96]
    assert 19 * cfg.time_step / cfg.time_step == 19 and sum([cfg.time_step] * 95) < cfg.episode_time_limit - 1


def test_zero_margin_plans_pass_within_millimetres():
    cfg = make_config("paper", human_num=20)
    clearances = [ceiling_of(cfg, c, sample_episode(cfg, "test", c)[1]).min_clearance for c in range(4)]
    assert all(0 <= d for d in clearances) and min(clearances) < 0.01


def _wall_clearances(cfg, future, actions) -> list[float]:
    """Each planned step's swept clearance to the walls (holonomic: the action is the velocity)."""
    from aemcarl.sim.kernels import obstacle_clearance

    points = future.robot_pos + np.cumsum(np.vstack([[0.0, 0.0], actions * cfg.time_step]), axis=0)
    return [obstacle_clearance(*a, *b, future.robot_radius, future.obstacle_vertices, future.obstacle_next)
            for a, b in zip(points[:-1], points[1:], strict=True)]


def test_a_wall_margin_keeps_every_step_that_far_from_the_walls():
    """Round the door's frame from off to its side: the earliest arrival under the protocol's rule (0) grazes
    the frame; a wall margin of 0.1 m keeps every step 0.1 m off it, and a robot that starts nearer the wall
    than that still gets a plan."""
    cfg = make_config("paper", scenario="doorway", train_scenario="doorway", human_num=1)
    future = dataclasses.replace(roll_out(cfg, sample_episode(cfg, "test", 0)[1]), robot_pos=np.array([2.5, -1.5]))
    grazing = _wall_clearances(cfg, future, solve(future, cfg).actions)
    kept = _wall_clearances(cfg, future, solve(future, cfg, wall_margin=0.1).actions)
    assert min(grazing) < 0.05 and min(kept) >= 0.1
    near = dataclasses.replace(future, robot_pos=np.array([3.0, -0.32]))  # 0.02 m below the door's wall
    plan = solve(near, cfg, wall_margin=0.1, horizon=10)
    chain = plan.actions if plan.solved else plan.partial
    assert chain is not None and len(chain) and min(_wall_clearances(cfg, near, chain)) >= 0.02 - 1e-9
    with pytest.raises(ConfigError, match="wall_margin"):
        solve(future, cfg, wall_margin=-0.1)
