"""search_cv (receding-horizon search on constant-velocity predictions) and ceiling (the clairvoyant plan, played)."""

import numpy as np
import pytest

from aemcarl.errors import ConfigError
from aemcarl.evaluate.runner import run_episodes
from aemcarl.policies.loading import load_policy
from aemcarl.policies.search import SearchConfig, SearchPolicy, predicted_future, widest_berth
from aemcarl.sim import make_config
from aemcarl.sim.dynamics import evaluate_step
from aemcarl.sim.simulator import CrowdSim, sample_episode

PAPER = make_config("paper", human_num=5)


def test_search_cv_reaches_the_goal_and_picks_protocol_actions():
    policy, _ = load_policy("search_cv", PAPER)
    records, _ = run_episodes(policy, PAPER, "test", range(4), batch_size=2)
    assert [r.outcome for r in records] == ["success"] * 4
    sim = CrowdSim(PAPER)
    sim.reset([sample_episode(PAPER, "test", 0)[1]])
    action = policy.act_batch(sim)[0]
    assert any(np.array_equal(action, a) for a in sim.actions)
    observation = {"robot": sim.state.robot_rows()[0], "humans": sim.state.human_rows()[0]}
    np.testing.assert_array_equal(policy.act(observation), action)  # the same decision from an observation


def test_the_prediction_is_constant_velocity_from_what_is_observed():
    sim = CrowdSim(PAPER)
    sim.reset([sample_episode(PAPER, "test", 1)[1]])
    for _ in range(3):
        sim.step(np.zeros((1, 2)))
    future = predicted_future(sim.state, 0, PAPER, 6)
    np.testing.assert_allclose(future.pos[5], sim.state.human_pos[0] + 5 * PAPER.time_step * sim.state.human_vel[0])
    np.testing.assert_array_equal(future.vel[3], sim.state.human_vel[0])
    assert future.time[0] == sim.state.time[0]


def test_a_wider_buffer_is_tried_first():
    policy = SearchPolicy(PAPER, SearchConfig(margins=((0.3, 0.1), (0.1, 0.0))))
    assert [m[0] for m in policy._margins] == [0.3, 0.1]
    assert policy._margins[0][-1] == pytest.approx(0.3 + 0.1 * policy.steps * PAPER.time_step)


def test_the_clairvoyant_policy_plays_its_verified_plans():
    policy, _ = load_policy("ceiling", PAPER)
    records, _ = run_episodes(policy, PAPER, "test", range(6), batch_size=3)
    assert all(r.outcome == "success" for r in records) and policy.solved == 6
    with pytest.raises(ConfigError, match="not an observation"):
        policy.act({"robot": np.zeros(9), "humans": np.zeros((0, 5))})
    with pytest.raises(ConfigError, match="the robot is visible"):
        load_policy("ceiling", make_config("paper", robot_visible=True))


def test_the_ceiling_teaches(tmp_path):
    from aemcarl.train.config import ImitationConfig, RLConfig, TrainConfig
    from aemcarl.train.trainer import Trainer

    config = TrainConfig(policy="sarl", sim_preset="paper", il=ImitationConfig(episodes=8, epochs=1, teacher="ceiling"),
                         rl=RLConfig(episodes=0, val_cases=2))
    trainer = Trainer(config, tmp_path, show_progress=False, workers=0)
    trainer.fit()
    assert len(trainer.memory) > 0 and trainer.config.il.teacher == "ceiling"
    with pytest.raises(ConfigError, match="unknown imitation teacher"):
        ImitationConfig(teacher="oracle")


def test_the_mixed_teacher_plans_even_demonstrations_and_leaves_odd_ones_to_orca(tmp_path):
    from aemcarl.policies import OrcaPolicy
    from aemcarl.policies.clairvoyant import ClairvoyantPolicy
    from aemcarl.sim import CrowdSim, sample_episode
    from aemcarl.train.config import ImitationConfig, RLConfig, TrainConfig
    from aemcarl.train.trainer import Trainer

    cfg = make_config("paper")
    sim = CrowdSim(cfg, batch_size=4)
    sim.reset([sample_episode(cfg, "train", k)[1] for k in range(4)])
    planner, planned = ClairvoyantPolicy(cfg, margin=0.15), np.array([True, False, True, False])
    actions = planner.act_batch(sim, planned)
    assert (actions[~planned] == 0).all() and planner.solved + planner.unsolved == 2
    assert np.abs(actions[planned]).sum() > 0 and OrcaPolicy(cfg.time_step).act_batch(sim).shape == (4, 2)
    config = TrainConfig(policy="sarl", sim_preset="paper", rl=RLConfig(episodes=0, val_cases=2),
                         il=ImitationConfig(episodes=8, epochs=1, teacher="ceiling_orca"))
    trainer = Trainer(config, tmp_path, show_progress=False, workers=0)
    trainer.fit()
    assert len(trainer.memory) > 0


def test_search_cv_runs_on_a_robot_through_the_navigator():
    from aemcarl.deploy import Navigator, RobotState

    nav = Navigator.from_checkpoint("search_cv")
    assert nav.provenance["policy"] == "search_cv" and nav.control_period == PAPER.time_step
    command = nav.act(RobotState(position=(0.0, -4.0), velocity=(0.0, 0.0), goal=(0.0, 4.0)), [[3.0, 0.0, 0, 0, 0.3]])
    assert command[1] > 0.5  # nobody in the way: toward the goal
    with pytest.raises(ConfigError, match="no network"):
        Navigator.from_checkpoint("search_cv", backend="onnx")


def test_with_nothing_safe_the_widest_berth_keeps_off_the_walls():
    """A person closing in from below, the door's wall just above: the largest clearance to the person lies
    through the wall, which the last resort must not take (a wall never moves)."""
    cfg = make_config("paper", scenario="doorway", train_scenario="doorway", human_num=1)
    sim = CrowdSim(cfg)
    sim.reset([sample_episode(cfg, "test", 0)[1]])
    sim.state.robot_pos[0] = [3.0, -0.32]  # 0.02 m below the wall at y = 0, away from the door
    sim.state.human_pos[0, 0], sim.state.human_vel[0, 0] = [3.0, -0.95], [0.0, 1.0]
    one = evaluate_step(sim.state.select(np.array([0])), sim.actions[None], cfg)
    assert one.wall_clearance[0][np.argmax(one.d_min[0])] < 0  # people alone would say: into the wall
    chosen = widest_berth(one)
    assert one.wall_clearance[0][chosen] >= 0
    assert one.d_min[0][chosen] == one.d_min[0][one.wall_clearance[0] >= 0].max()
