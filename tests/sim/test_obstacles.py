"""Static obstacles: RVO2's ORCA with obstacles bit for bit, humans never inside, robot wall collisions everywhere."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aemcarl.envs import BatchedCrowdEnv, CrowdNavEnv
from aemcarl.errors import ConfigError, ScenarioError
from aemcarl.sim import make_config
from aemcarl.sim.dynamics import Event
from aemcarl.sim.humans.orca import OrcaBackend, StaticWorlds
from aemcarl.sim.kernels import segment_distance
from aemcarl.sim.obstacles import box, clearance, pack, polygon, rvo_obstacles, segments, unpack, wall
from aemcarl.sim.scenarios import Case
from aemcarl.sim.scenes import SCENES
from aemcarl.sim.simulator import CrowdSim, sample_episode

RVO_SCENES = {
    "corridor": (wall(-2, -8, -2, 8), wall(2, 8, 2, -8)),
    "doorway": (wall(-4, 0, -0.75, 0), wall(0.75, 0, 4, 0), wall(-4, -5, 4, -5), wall(4, -5, 4, 5),
                wall(4, 5, -4, 5), wall(-4, 5, -4, -5)),
    "pillars": tuple(box(x, y, 0.5, 0.5) for x in (-2, 0, 2) for y in (-1.5, 1.5)),
    "non_convex": (np.array([[1, 1], [3, 1], [2, 2.5], [3, 4], [1, 4]], float), wall(-3, -3, 3, -3.5)),
}


@pytest.mark.parametrize("scene", list(RVO_SCENES))
def test_compiled_orca_with_obstacles_equals_rvo2(scene):
    """Random crowds among each scene's obstacles: the numba kernel's velocities are RVO2's, bit for bit."""
    rng = np.random.default_rng(1)
    worlds = StaticWorlds([RVO_SCENES[scene]] * 8)
    for _ in range(6):
        pos = rng.uniform(-4.5, 4.5, (8, 12, 2))
        vel = rng.uniform(-1, 1, (8, 12, 2))
        radius, speed = np.full((8, 12), 0.31), rng.uniform(0.5, 1.5, (8, 12))
        pref = rng.uniform(-1, 1, (8, 12, 2))
        present = rng.random((8, 12)) < 0.9
        args = (pos, vel, radius, speed, pref, present, present.copy())
        compiled = OrcaBackend(0.25, "numba")(*args, obstacles=worlds)
        library = OrcaBackend(0.25, "rvo2")(*args, obstacles=worlds)
        np.testing.assert_array_equal(compiled, library)
        assert not np.array_equal(compiled, OrcaBackend(0.25, "numba")(*args)), "the obstacles changed nothing"


@pytest.mark.parametrize("scene", ["corridor", "doorway", "pillars"])
def test_scene_episodes_identical_across_orca_backends(scene):
    """Whole episodes of ORCA humans in a scene: the same positions after every step with either backend."""
    final = {}
    for backend in ("numba", "rvo2"):
        cfg = make_config("paper", scenario=scene, human_num=10, orca_backend=backend)
        sim = CrowdSim(cfg, batch_size=3)
        sim.reset([sample_episode(cfg, "test", k)[1] for k in range(3)])
        for _ in range(40):
            sim.step(np.zeros((3, 2)))
        final[backend] = sim.state.human_pos.copy()
    np.testing.assert_array_equal(final["numba"], final["rvo2"])


@pytest.mark.parametrize("human_policy", ["orca", "social_force", "linear"])
@pytest.mark.parametrize("scene", list(SCENES))
def test_no_human_ends_a_step_inside_an_obstacle(scene, human_policy):
    cfg = make_config("paper", scenario=scene, human_num=10, human_policy=human_policy)
    sim = CrowdSim(cfg, batch_size=4)
    sim.reset([sample_episode(cfg, "test", k)[1] for k in range(4)])
    for _ in range(50):
        sim.step(np.zeros((4, 2)))
        s = sim.state
        for b in range(4):
            gap = clearance(s.human_pos[b], s.human_radius[b], s.obstacles(b))[~s.human_mask[b]]
            assert gap.min() >= -1e-9, (scene, human_policy, b, gap.min())


def _wall_case() -> Case:
    return Case(robot=np.array([0.0, -4.0, 0.0, 4.0, 0.3, 1.0]), humans=np.zeros((0, 6)),
                obstacles=(wall(-1.0, -3.0, 1.0, -3.0),))


def test_robot_driving_into_a_wall_collides_in_the_simulator_and_its_lookahead():
    cfg = make_config("paper")
    sim = CrowdSim(cfg)
    sim.reset([_wall_case()])
    ahead = np.array([[0.0, 1.0]])
    events = []
    for _ in range(10):
        look = sim.lookahead(np.array([[0.0, 1.0], [1.0, 0.0]]))
        result = sim.step(ahead)
        events.append(int(result.event[0]))
        if result.event[0] != Event.NOTHING:
            break
    assert events[-1] == Event.COLLISION_OBSTACLE and len(events) == 4  # 0.7 m to cover at 0.2 m a step
    assert look.outcome.event[0, 0] == Event.COLLISION_OBSTACLE and look.outcome.event[0, 1] == Event.NOTHING
    assert look.reward[0, 0] == cfg.reward.collision_penalty
    assert result.wall_clearance[0] < 0


def test_wall_collision_through_the_gymnasium_envs():
    env = CrowdNavEnv(preset="paper", scenario="corridor", train_scenario="corridor", human_num=0,
                      action_type="continuous")
    env.reset(seed=3)
    for _ in range(30):
        _, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0]))
        if terminated or truncated:
            break
    assert terminated and info["event"] == "collision_obstacle" and reward == -0.25
    envs = BatchedCrowdEnv(2, preset="paper", scenario="corridor", train_scenario="corridor", human_num=0,
                           action_type="continuous")
    envs.reset(seed=3)
    for _ in range(30):
        _, _, terminated, _, info = envs.step(np.array([[1.0, 0.0], [-1.0, 0.0]]))
        if terminated.all():
            break
    assert terminated.all() and list(info["event"]) == ["collision_obstacle"] * 2


def test_scenes_are_seeded_and_keep_people_off_obstacles():
    for scene in SCENES:
        cfg = make_config("paper", scenario=scene, human_num=10)
        a, b = sample_episode(cfg, "test", 5)[1], sample_episode(cfg, "test", 5)[1]
        np.testing.assert_array_equal(a.humans, b.humans)
        assert len(a.obstacles) == len(b.obstacles) and all(np.array_equal(p, q) for p, q in
                                                            zip(a.obstacles, b.obstacles, strict=True))
        ends = np.concatenate([a.humans[:, 0:2], a.humans[:, 2:4], a.robot[None, 0:2], a.robot[None, 2:4]])
        assert (clearance(ends, 0.3, a.obstacles) >= 0).all(), scene


def test_a_crowd_that_does_not_fit_a_scene_is_a_clear_error():
    with pytest.raises(ScenarioError, match="scene corridor: could not place 300 people"):
        sample_episode(make_config("paper", scenario="corridor", human_num=300), "test", 0)


def test_open_plane_cases_have_no_obstacle_slots():
    sim = CrowdSim(make_config("paper"))
    sim.reset([sample_episode(sim.cfg, "test", 0)[1]])
    assert sim.state.obstacle_slots == 0
    assert np.isinf(sim.step(np.zeros((1, 2))).wall_clearance).all()


def test_polygons_pack_unpack_and_turn_counter_clockwise():
    clockwise = polygon([[0, 0], [0, 1], [1, 1], [1, 0]])
    assert clockwise.tolist() == [[1, 0], [1, 1], [0, 1], [0, 0]]
    shapes = (clockwise, wall(0, 0, 2, 0))
    vertices, following = pack(shapes, 8)
    assert all(np.array_equal(p, q) for p, q in zip(unpack(vertices, following), shapes, strict=True))
    assert len(segments(vertices, following)) == 5  # four edges and the wall once
    with pytest.raises(ConfigError, match="two distinct end points"):
        polygon([[1, 1], [1, 1]])


def test_rvo2_obstacle_tree_splits_like_the_library():
    """A crossing of two walls makes RVO2 split one: the same vertex count as the library reports."""
    import pyrvo

    shapes = (wall(-2, 0, 2, 0), wall(0, -2, 0, 2), box(3, 3, 1, 1))
    sim = pyrvo.RVOSimulator(0.25, 10.0, 10, 5.0, 5.0, 0.3, 1.0)
    for shape in shapes:
        sim.add_obstacle([tuple(v) for v in shape.tolist()])
    sim.process_obstacles()
    tables = rvo_obstacles(shapes)
    assert len(tables.point) == sim.get_num_obstacle_vertices() > 8
    for i in range(len(tables.point)):
        v = sim.get_obstacle_vertex(i)
        assert (v.x, v.y) == tuple(tables.point[i].tolist())
        assert sim.get_next_obstacle_vertex(i) == tables.next[i]


coordinate = st.floats(-5, 5, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(st.lists(coordinate, min_size=8, max_size=8))
def test_segment_distance_is_symmetric_and_below_end_point_distances(c):
    p0, p1, a, b = np.array(c).reshape(4, 2)
    d = segment_distance(*p0, *p1, *a, *b)
    assert d == pytest.approx(segment_distance(*a, *b, *p0, *p1), abs=1e-9)
    ends = min(np.hypot(*(p - q)) for p in (p0, p1) for q in (a, b))
    assert 0 <= d <= ends + 1e-9


def test_the_clairvoyant_search_and_search_cv_plan_around_walls():
    from aemcarl.plan.clairvoyant import ceiling_of
    from aemcarl.policies.search import SearchPolicy

    wall_ahead = Case(robot=np.array([0.0, -4.0, 0.0, 4.0, 0.3, 1.0]), humans=np.zeros((0, 6)),
                      obstacles=(wall(-1.5, 0.0, 1.5, 0.0),))
    cfg = make_config("paper")
    result = ceiling_of(cfg, 0, wall_ahead)
    assert result.solvable and result.arrival > 8.0  # around the wall: longer than the straight 8 m
    sim = CrowdSim(cfg)
    sim.reset([wall_ahead])
    policy = SearchPolicy(cfg)
    for _ in range(120):
        event = sim.step(policy.act_batch(sim)).event[0]
        if event != Event.NOTHING:
            break
    assert event == Event.SUCCESS


def test_episode_records_report_wall_hits_apart():
    from aemcarl.evaluate import run_episodes
    from aemcarl.evaluate.metrics import summarize
    from aemcarl.policies import LinearPolicy

    cfg = make_config("paper", scenario="pillars", human_num=0)  # a pillar sits on the straight route
    records, _ = run_episodes(LinearPolicy(), cfg, "test", range(6))
    assert all(r.wall_clearance is not None for r in records)
    hits = [r for r in records if r.obstacle_collision]
    assert hits and all(r.outcome == "collision" and r.at_fault for r in hits)
    summary = summarize(records)
    assert summary["collision_obstacle_rate"] == len(hits) / 6 <= summary["collision_rate"]
