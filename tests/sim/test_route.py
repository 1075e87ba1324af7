"""The route around static obstacles: exact where the goal is in sight, the geodesic around walls elsewhere."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from aemcarl.sim.config import make_config
from aemcarl.sim.obstacles import box, pack, point_segment_distance, wall
from aemcarl.sim.route import CELL, MARGIN, build_field, free_space, route, steering_goals
from aemcarl.sim.scenarios import case_seed
from aemcarl.sim.scenes import scene_case
from aemcarl.sim.simulator import CrowdSim

RADIUS = 0.3
# a wall across y = 0 from x = -4 to 3: the way from below to above goes round its right end
BLOCK = (wall(-4.0, 0.0, 3.0, 0.0),)
GOAL = np.array([0.0, 3.0])


def packed(polygons: tuple, batch: int = 1) -> tuple[np.ndarray, np.ndarray]:
    vertices, following = pack(polygons, sum(len(p) for p in polygons))
    return np.repeat(vertices[None], batch, 0), np.repeat(following[None], batch, 0)


def test_an_open_plane_and_a_goal_in_sight_give_the_goal_itself():
    positions = np.array([[[1.0, -2.0], [0.5, 2.0]]])
    goals = np.array([[0.0, 3.0]])
    open_plane = steering_goals(positions, goals, np.array([RADIUS]), np.zeros((1, 0, 2)),
                                np.zeros((1, 0), dtype=np.int64))
    assert np.array_equal(open_plane, np.broadcast_to(goals[:, None], positions.shape))
    vertices, following = packed(BLOCK)
    steered = steering_goals(positions, goals, np.array([RADIUS]), vertices, following)
    assert np.array_equal(steered[0, 1], goals[0])  # above the wall: in plain sight
    assert not np.array_equal(steered[0, 0], goals[0])  # below it: round the wall's end


def test_behind_a_wall_the_route_is_the_walk_round_its_end():
    field = build_field(free_space(BLOCK, RADIUS), GOAL)
    start = np.array([[0.0, -3.0]])
    distance, direction = route(field, start)
    corner = np.array([3.0 + RADIUS + MARGIN, 0.0])  # the wall's end, passed at the radius and the margin
    geodesic = np.linalg.norm(corner - start[0]) + np.linalg.norm(GOAL - corner)
    assert geodesic * 0.99 <= distance[0] <= geodesic * 1.03
    toward_corner = (corner - start[0]) / np.linalg.norm(corner - start[0])
    assert direction[0] @ toward_corner > np.cos(np.radians(10))


@settings(max_examples=40, deadline=None)
@given(x=st.floats(-3.5, 5.5), y=st.floats(-3.5, -0.5))
def test_the_route_is_never_shorter_than_the_straight_line_and_its_direction_descends(x, y):
    field = build_field(free_space(BLOCK, RADIUS), GOAL)
    point = np.array([[x, y]])
    distance, direction = route(field, point)
    assert distance[0] >= np.linalg.norm(GOAL - point[0]) - 0.05
    ahead, _ = route(field, point + 0.3 * direction)
    assert ahead[0] < distance[0]


@settings(max_examples=30, deadline=None)
@given(x=st.floats(-3.5, 2.5), gap=st.floats(0.0, MARGIN + 0.1))
def test_a_disc_hugging_the_wall_is_routed_round_it_not_through_it(x, gap):
    """Closer to the wall than the free nodes (within MARGIN and a cell of it), no node holds the field: the
    way is out to the nearest reachable ones, and the distance theirs plus the way out (never the straight line
    through the wall)."""
    field = build_field(free_space(BLOCK, RADIUS), GOAL)
    point = np.array([[x, -RADIUS - gap]])
    distance, direction = route(field, point)
    ends = np.array([[-4.0 - RADIUS - MARGIN, 0.0], [3.0 + RADIUS + MARGIN, 0.0]])
    walks = np.linalg.norm(ends - point[0], axis=-1) + np.linalg.norm(GOAL - ends, axis=-1)
    # the distance is the ring point's field value (within 3% of its walk) plus the ring's radius 2 * CELL; by
    # the triangle inequality the ring point's walk is at most the point's plus 2 * CELL
    assert walks.min() * 0.99 <= distance[0] <= (walks.min() + 2 * CELL) * 1.03 + 2 * CELL
    assert direction[0, 1] <= 0.5  # never up into the wall: along it, or out and along
    if abs(walks[0] - walks[1]) > 0.5:  # away from the middle, toward the nearer end
        assert np.sign(direction[0, 0]) == np.sign(ends[np.argmin(walks), 0])


def test_a_robot_following_its_route_gets_round_a_wall_that_blocks_the_straight_line():
    """Step the steering point at 1 m/s from below the wall: it reaches the goal, touching nothing."""
    vertices, following = packed(BLOCK)
    position = np.array([0.0, -3.0])
    for _ in range(200):
        target = steering_goals(position[None, None], GOAL[None], np.array([RADIUS]), vertices, following)[0, 0]
        offset = target - position
        step = min(0.1, np.linalg.norm(offset))
        position = position + step * offset / max(np.linalg.norm(offset), 1e-12)
        gap = point_segment_distance(position, BLOCK[0].reshape(1, 4))[0]
        assert gap > RADIUS - 0.02  # 0.1 m steps on a 0.1 m grid may cut a corner by a centimetre
        if np.linalg.norm(GOAL - position) < 0.05:
            break
    assert np.linalg.norm(GOAL - position) < 0.05


def test_people_cross_the_doorway_along_their_routes():
    """ORCA people head for the door, not for the wall between them and their goal: most cross in 20 s."""
    cfg = make_config("paper", scenario="doorway", human_num=10)
    cases = [scene_case(case_seed("test", c), cfg, "doorway", 10) for c in range(6)]
    sim = CrowdSim(cfg, batch_size=len(cases))
    sim.reset(cases)
    crossing = np.sign(sim.state.human_pos[..., 1]) != np.sign(sim.state.human_goal[..., 1])
    for _ in range(100):
        sim.step(np.zeros((len(cases), 2)))
    through = np.sign(sim.state.human_pos[..., 1]) == np.sign(sim.state.human_goal[..., 1])
    assert 0.3 < crossing.mean() < 0.7  # one in two crosses
    assert (through & crossing).sum() / crossing.sum() > 0.7


def test_people_each_get_their_own_route():
    vertices, following = packed((box(0.0, 0.0, 1.0, 1.0),), batch=1)
    positions = np.array([[[-2.0, 0.0], [0.0, -2.0]]])
    goals = np.array([[[2.0, 0.0], [0.0, 2.0]]])  # each behind the box from where it stands
    steered = steering_goals(positions, goals, np.array([[0.3, 0.3]]), vertices, following)
    sideways = steered - positions
    assert abs(sideways[0, 0, 1]) > 0.1 and abs(sideways[0, 1, 0]) > 0.1  # both step aside of the box


def test_the_progress_reward_pays_route_metres_and_is_off_by_default():
    import dataclasses

    from aemcarl.sim.rewards import ProgressReward, VanillaReward, make_reward
    from aemcarl.sim.simulator import lookahead
    from aemcarl.sim.state import CrowdState

    cfg = make_config("paper", human_num=1)
    assert isinstance(make_reward(cfg), VanillaReward)  # CrowdNav's reward, untouched
    shaped_cfg = dataclasses.replace(cfg, reward=dataclasses.replace(cfg.reward, progress=0.5))
    shaped = make_reward(shaped_cfg)
    assert isinstance(shaped, ProgressReward)
    case = scene_case(case_seed("test", 0), cfg, "corridor", 1)._replace(
        obstacles=BLOCK, robot=np.array([0.0, -3.0, 0.0, 3.0, RADIUS, 1.0]),
        humans=np.array([[-3.0, -6.0, -3.0, -7.0, 0.3, 1.0]]))
    state = CrowdState.from_cases([case])
    moves = np.array([[[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]]])  # toward the wall's end, away from it, straight up
    plain = lookahead(state, moves, cfg, make_reward(cfg)).reward
    extra = (lookahead(state, moves, shaped_cfg, shaped).reward - plain)[0] / (0.5 * cfg.time_step)
    # round the end at x = 3.4: east is progress although the straight distance grows; west is a loss
    assert extra[0] > 0.5 and extra[1] < -0.3 and extra[0] > extra[2]


def test_a_step_into_a_wall_gains_no_progress_and_is_valued_at_its_penalty_alone():
    """Past the wall the route distance is a shortcut through it: such a step must pay the collision
    penalty and nothing more, whatever the network thinks of the place behind the wall."""
    import dataclasses

    from aemcarl.policies.base import planned_values
    from aemcarl.sim.dynamics import Event
    from aemcarl.sim.rewards import make_reward
    from aemcarl.sim.simulator import lookahead
    from aemcarl.sim.state import CrowdState

    cfg = make_config("paper", human_num=1)
    shaped_cfg = dataclasses.replace(cfg, reward=dataclasses.replace(cfg.reward, progress=0.5))
    case = scene_case(case_seed("test", 0), cfg, "corridor", 1)._replace(
        obstacles=BLOCK, robot=np.array([0.0, -0.35, 0.0, 3.0, RADIUS, 1.0]),
        humans=np.array([[-3.0, -6.0, -3.0, -7.0, 0.3, 1.0]]))
    state = CrowdState.from_cases([case])
    moves = np.array([[[0.0, 1.0], [1.0, 0.0]]])  # into the wall (the goal straight behind it), along it
    look = lookahead(state, moves, shaped_cfg, make_reward(shaped_cfg))
    assert look.outcome.event[0, 0] == Event.COLLISION_OBSTACLE and look.wall_hit.tolist() == [[True, False]]
    assert look.reward[0, 0] == cfg.reward.collision_penalty
    values = np.array([[5.0, 0.5]])  # a network sure the far side of the wall is a fine place to be
    q = planned_values(look.reward, values, 0.9, cfg.time_step, state.robot_v_pref, look.outcome.event)
    assert q[0, 0] == -np.inf and np.isfinite(q[0, 1])  # the move along the wall is free: never the wall
    unruled = planned_values(look.reward, values, 0.9, cfg.time_step, state.robot_v_pref)
    assert np.array_equal(unruled[:, 1], q[:, 1]) and unruled[0, 0] > unruled[0, 1]  # the rule touches walls only
    trapped = np.array([[Event.COLLISION_OBSTACLE, Event.COLLISION]])  # were the other move into a person
    q = planned_values(look.reward, values, 0.9, cfg.time_step, state.robot_v_pref, trapped)
    assert q[0, 0] == cfg.reward.collision_penalty  # no free move: the wall is worth its penalty alone


def test_a_negative_progress_weight_is_refused():
    import pytest

    from aemcarl.errors import ConfigError
    from aemcarl.sim.config import RewardConfig

    with pytest.raises(ConfigError, match="reward.progress must be a finite number >= 0, got -1"):
        RewardConfig(progress=-1)
