"""The mixed crowd: ORCA seeing the robot, ORCA ignoring it and social force, in one crowd."""

import dataclasses

import numpy as np

from aemcarl.sim import CrowdSim, SimConfig, sample_episode
from aemcarl.sim.humans import make_human_model
from aemcarl.sim.humans.mixed import MIX, human_kinds
from aemcarl.sim.scenarios import Case

CFG = SimConfig(human_policy="mixed", time_step=0.25, time_limit=30.0)


def toward_a_standing_robot() -> Case:
    """Three people on separate lines through the origin, where the robot stands, each passing it alone."""
    humans = np.array([[-3.0, 0.0, 6.0, 0.0, 0.3, 1.0],     # slot 0: orca_reactive, at the robot at t ~ 3 s
                       [0.0, 8.0, 0.0, -6.0, 0.3, 1.0],     # slot 1: orca_blind, at t ~ 8 s
                       [9.0, 9.05, -9.0, -8.95, 0.3, 1.0]])  # slot 2: social_force, at t ~ 13 s
    return Case(robot=np.array([0.0, 0.0, 0.0, 9.0, 0.3, 1.0]), humans=humans)


def closest_to_robot(cfg: SimConfig, steps: int = 80) -> np.ndarray:
    sim = CrowdSim(cfg)
    sim.reset([toward_a_standing_robot()])
    closest = np.full(3, np.inf)
    for _ in range(steps):
        sim.step(np.zeros((1, 2)))
        closest = np.minimum(closest, np.linalg.norm(sim.state.human_pos[0] - sim.state.robot_pos[0], axis=1))
    return closest


def test_kinds_cycle_over_the_slots():
    assert MIX == ("orca_reactive", "orca_blind", "social_force")
    assert human_kinds(7).tolist() == [0, 1, 2, 0, 1, 2, 0]


def test_those_who_see_the_robot_go_around_it_the_blind_one_walks_through():
    closest = closest_to_robot(CFG)
    contact = 0.6  # robot radius + human radius
    assert closest[0] > contact - 0.05  # reactive ORCA keeps (almost) clear
    assert closest[1] < 0.1  # blind ORCA walks straight over the robot's spot
    assert closest[2] > 0.4  # social force swerves (soft repulsion: it may brush the robot)
    # the robot_visible flag does not change a mixed crowd: the mix fixes who sees the robot
    np.testing.assert_array_equal(closest_to_robot(dataclasses.replace(CFG, robot_visible=True)), closest)


def test_each_person_moves_by_its_own_kinds_rule():
    cfg = SimConfig(human_policy="mixed", human_num=9, robot_visible=False)
    sim = CrowdSim(cfg)
    sim.reset([sample_episode(cfg, "test", 4)[1]])
    for _ in range(5):
        sim.step(np.array([[0.0, 1.0]]))
    state = sim.state
    mixed = make_human_model("mixed", cfg).step(state)
    pure = [make_human_model("orca", dataclasses.replace(cfg, robot_visible=True)).step(state),
            make_human_model("orca", cfg).step(state),
            make_human_model("social_force", dataclasses.replace(cfg, robot_visible=True)).step(state)]
    for k, kind in enumerate(human_kinds(9)):
        np.testing.assert_array_equal(mixed.pos[0, k], pure[kind].pos[0, k])
        np.testing.assert_array_equal(mixed.vel[0, k], pure[kind].vel[0, k])


def _play(cfg: SimConfig, cases: list[int], batch: int) -> np.ndarray:
    out = []
    for start in range(0, len(cases), batch):
        sim = CrowdSim(cfg, batch_size=len(cases[start : start + batch]))
        sim.reset([sample_episode(cfg, "test", c)[1] for c in cases[start : start + batch]])
        for _ in range(15):
            sim.step(np.tile([[0.3, 0.6]], (sim.batch_size, 1)))
        out.append(sim.state.human_pos.copy())
    return np.concatenate(out)


def test_seeded_and_batched_equals_single():
    cfg = SimConfig(human_policy="mixed", human_num=6)
    batched = _play(cfg, [0, 1, 2, 3], batch=4)
    np.testing.assert_array_equal(batched, _play(cfg, [0, 1, 2, 3], batch=1))
    np.testing.assert_array_equal(batched, _play(cfg, [0, 1, 2, 3], batch=4))
