"""Who closed the gap: the at-fault rule on constructed encounters, and in evaluation records."""

import numpy as np
import pytest

from aemcarl.evaluate.metrics import robot_at_fault, summarize
from aemcarl.evaluate.runner import run_episodes
from aemcarl.policies import LinearPolicy
from aemcarl.sim import make_config

DT = 0.25


def fault(robot_pos, robot_vel, human_pos, human_vel) -> bool:
    return robot_at_fault(np.array(robot_pos, float), np.array(robot_vel, float), 0.3,
                          np.array([human_pos], float), np.array([human_vel], float), np.array([0.3]), DT)


@pytest.mark.parametrize(("encounter", "robot_pos", "robot_vel", "human_pos", "human_vel", "at_fault"), [
    ("head-on, the robot faster", (0, 0), (0, 1.0), (0, 0.8), (0, -0.5), True),
    ("head-on, the person faster", (0, 0), (0, 0.3), (0, 0.8), (0, -1.2), False),
    ("head-on at equal speeds (a tie is the robot's)", (0, 0), (0, 1.0), (0, 1.0), (0, -1.0), True),
    ("overtaken by a faster walker from behind", (0, 0), (0, 0.5), (0, -0.7), (0, 1.5), False),
    ("robot standing, walked into", (0, 0), (0, 0), (0.7, 0), (-1.0, 0), False),
    ("robot standing inside a person's path, already overlapping", (0, 0), (0, 0), (0.5, 0), (0, 0), False),
    ("side swipe: a person crossing into the robot's flank", (0, 0), (0, 0.5), (0.8, 0.1), (-1.0, 0), False),
    ("side swipe: the robot drifting into a person walking beside it", (0, 0), (0.8, 0.5), (0.7, 0.0), (0, 0.5),
     True),
    ("robot driving into a standing person", (0, 0), (1.0, 0), (0.8, 0), (0, 0), True),
])
def test_constructed_encounters(encounter, robot_pos, robot_vel, human_pos, human_vel, at_fault):
    assert fault(robot_pos, robot_vel, human_pos, human_vel) is at_fault, encounter


def test_no_contact_is_no_fault():
    assert not fault((0, 0), (0, 1.0), (3, 3), (0, 0))


def test_evaluation_records_classify_every_collision():
    cfg = make_config("crowdnav", human_num=10)
    records, _ = run_episodes(LinearPolicy(), cfg, "test", range(30))
    collisions = [r for r in records if r.outcome == "collision"]
    assert collisions, "the linear robot collides in these cases"
    assert all(r.at_fault is False for r in records if r.outcome != "collision")
    summary = summarize(records)
    assert 0 < summary["collision_at_fault"] <= summary["collision_rate"]
    assert summary["collision_at_fault"] == sum(r.at_fault for r in records) / len(records)
