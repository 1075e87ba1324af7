"""Property-based tests (Hypothesis) of the simulator, the transform, the planner and the models."""

import numpy as np
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from aemcarl.envs import BatchedCrowdEnv, CrowdNavEnv
from aemcarl.models.aemcarl import AEMCARLValue
from aemcarl.models.angular import AngularGridValue
from aemcarl.models.crowdnav import CADRL, SARL
from aemcarl.models.graph import GCNValue, RGLValue
from aemcarl.models.transform import from_robot_frame, robot_centric
from aemcarl.sim import Case, CrowdSim, CrowdState, make_config
from aemcarl.sim.dynamics import Event, evaluate_step, is_terminal

coordinate = st.floats(-12, 12, allow_nan=False)
speed = st.floats(0.05, 2.0)


@st.composite
def worlds(draw, max_humans=50):
    """A config and a hand-built case: any crowd size, radii, speeds, dt, positions and kinematics."""
    n = draw(st.integers(0, max_humans))
    cfg = make_config(
        "crowdnav", human_num=n, time_step=draw(st.floats(0.05, 0.5)),
        kinematics=draw(st.sampled_from(["holonomic", "unicycle"])),
        human_policy=draw(st.sampled_from(["orca", "social_force", "linear"])),
        robot_visible=draw(st.booleans()), robot_radius=draw(st.floats(0.1, 0.6)),
    )
    rows = [[draw(coordinate), draw(coordinate), draw(coordinate), draw(coordinate), draw(st.floats(0.1, 0.6)),
             draw(speed)] for _ in range(n)]
    robot = np.array([draw(coordinate), draw(coordinate), draw(coordinate), draw(coordinate), cfg.robot_radius,
                      draw(speed)])
    return cfg, Case(robot=robot, humans=np.array(rows).reshape(n, 6))


@settings(max_examples=150)
@given(worlds(), st.integers(0, 2**31 - 1))
def test_any_world_steps_without_nan_crash_or_negative_time(world, seed):
    cfg, case = world
    sim = CrowdSim(cfg)
    sim.reset([case])
    rng = np.random.default_rng(seed)
    last = 0.0
    for _ in range(6):
        action = sim.actions[rng.integers(len(sim.actions))][None]
        result = sim.step(action)
        s = sim.state
        for array in (s.robot_pos, s.robot_vel, s.robot_theta, s.human_pos, s.human_vel, result.reward):
            assert np.all(np.isfinite(array))
        assert np.isfinite(result.d_min[0]) or (result.d_min[0] == np.inf and len(case.humans) == 0)
        assert s.time[0] > last >= 0
        last = s.time[0]
        assert Event(int(result.event[0])) in Event
        if is_terminal(result.event[0]):
            break


@given(st.lists(st.floats(-5, 5), min_size=8, max_size=8), st.floats(0.1, 0.5), st.floats(0.05, 1.0))
def test_swept_collision_agrees_with_fine_sampling(values, radius, dt):
    rx, ry, hx, hy, hvx, hvy, vx, vy = values
    state = CrowdState.from_cases([Case(robot=np.array([rx, ry, 0.0, 9.0, radius, 1.0]),
                                        humans=np.array([[hx, hy, 0.0, 0.0, radius, 1.0]]))])
    state.human_vel[:] = [[[hvx, hvy]]]
    cfg = make_config("crowdnav", time_step=dt, time_limit=100.0)
    outcome = evaluate_step(state, np.array([[[vx, vy]]]), cfg)
    t = np.linspace(0.0, dt, 4001)
    rel = np.stack([hx - rx + (hvx - vx) * t, hy - ry + (hvy - vy) * t], -1)
    sampled = np.sqrt((rel * rel).sum(-1)).min() - 2 * radius
    step = np.hypot(hvx - vx, hvy - vy) * dt / 4000
    assert outcome.d_min[0, 0] <= sampled + 1e-9  # the sweep finds the true minimum ...
    assert sampled - outcome.d_min[0, 0] <= step + 1e-9  # ... which the samples approach
    assert bool(outcome.collision[0, 0]) == (outcome.d_min[0, 0] < 0)


@given(st.integers(1, 12), st.integers(0, 2**31 - 1))
def test_robot_centric_transform_round_trips(n, seed):
    g = torch.Generator().manual_seed(seed)
    robot = torch.rand(3, 9, generator=g, dtype=torch.float64) * 10 - 5
    humans = torch.rand(3, n, 5, generator=g, dtype=torch.float64) * 10 - 5
    rows = robot_centric(robot, humans)
    back = from_robot_frame(robot, rows[..., 6:10])
    torch.testing.assert_close(back, humans[..., :4], rtol=1e-9, atol=1e-9)
    torch.testing.assert_close(rows[..., 0], torch.hypot(robot[:, 5] - robot[:, 0], robot[:, 6] - robot[:, 1])[:, None]
                               .expand(3, n))


@given(st.integers(1, 20), st.integers(0, 499), st.sampled_from(["ground_truth", "constant_velocity"]))
def test_lookahead_of_each_candidate_equals_stepping_a_copy(n, case, model):
    cfg = make_config("paper", human_num=n, reward={"kind": "adaptive"})
    sim = CrowdSim(cfg)
    from aemcarl.sim import sample_episode

    sim.reset([sample_episode(cfg, "test", case)[1]])
    for _ in range(3):
        sim.step(np.array([[0.0, 0.8]]))
    look = sim.lookahead(sim.actions, model)
    saved = sim.state.copy()
    for k in range(0, len(sim.actions), 10):
        probe = CrowdSim(cfg)
        probe.state = saved.copy()
        result = probe.step(sim.actions[[k]])
        np.testing.assert_array_equal(result.reward, look.reward[:, k])
        np.testing.assert_array_equal(result.event, look.outcome.event[:, k])
        np.testing.assert_array_equal(probe.state.robot_rows(), look.robot[:, k])
        if model == "ground_truth":
            np.testing.assert_array_equal(probe.state.human_rows(), look.human_rows)


@given(st.lists(st.integers(0, 3000), min_size=1, max_size=6), st.integers(1, 12),
       st.sampled_from(["holonomic", "unicycle"]), st.integers(0, 2**31 - 1))
def test_batched_equals_single_for_random_seeds(seeds, n, kinematics, action_seed):
    batched = BatchedCrowdEnv(len(seeds), seeds, preset="paper", human_num=n, kinematics=kinematics)
    obs, _ = batched.reset()
    singles = [CrowdNavEnv(preset="paper", human_num=n, kinematics=kinematics) for _ in seeds]
    single_obs = [env.reset(seed=s)[0] for env, s in zip(singles, seeds, strict=True)]
    rng = np.random.default_rng(action_seed)
    alive = np.ones(len(seeds), dtype=bool)
    for _ in range(12):
        actions = rng.integers(0, 81, len(seeds))
        for b in range(len(singles)):
            if not alive[b]:
                continue
            for key in obs:
                np.testing.assert_array_equal(obs[key][b], single_obs[b][key])
        obs, reward, terminated, truncated, _ = batched.step(actions)
        for b, env in enumerate(singles):
            if not alive[b]:
                continue
            single_obs[b], r, term, trunc, _ = env.step(int(actions[b]))
            assert r == reward[b] and term == terminated[b] and trunc == truncated[b]
            alive[b] = not (term or trunc)  # afterwards env b of the batch plays the next seed


MODELS = {"cadrl": CADRL, "sarl": SARL, "rgl": RGLValue, "gcn": GCNValue, "sodarl": AngularGridValue,
          "aemcarl": AEMCARLValue}


@given(st.sampled_from(sorted(MODELS)), st.integers(1, 8), st.integers(0, 3), st.integers(0, 2**31 - 1))
def test_models_ignore_the_order_and_padding_of_humans(name, n, pad, seed):
    torch.manual_seed(seed % 1000)
    model = MODELS[name]().eval()
    g = torch.Generator().manual_seed(seed)
    rows = torch.randn(2, n, 13, generator=g)
    rows[..., :6] = rows[:, :1, :6]  # one robot per state
    mask = torch.zeros(2, n, dtype=torch.bool)
    order = torch.randperm(n, generator=g)
    junk = torch.randn(2, pad, 13, generator=g) * 50  # padded rows hold anything
    junk[..., :6] = rows[:, :1, :6]
    padded = torch.cat([rows[:, order], junk], dim=1)
    padded_mask = torch.cat([mask, torch.ones(2, pad, dtype=torch.bool)], dim=1)
    with torch.no_grad():
        torch.testing.assert_close(model(padded, padded_mask), model(rows, mask), rtol=1e-4, atol=1e-5)
