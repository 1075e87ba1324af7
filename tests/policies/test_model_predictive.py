import numpy as np
import pytest
import torch

from aemcarl.models import HumanPredicting
from aemcarl.models.graph import ModelPredictiveRGL
from aemcarl.policies.model_predictive import ModelPredictivePolicy
from aemcarl.sim import CrowdSim, make_config
from aemcarl.sim.scenarios import Case


class Toy(HumanPredicting):
    """V = a hand-set function of the robot's row; the predictor keeps humans' velocities."""

    last_attention = None

    def predict(self, rows, mask, dt):
        return torch.cat([rows[..., 6:8] + rows[..., 8:10] * dt, rows[..., 8:10]], -1)

    def forward(self, rows, mask=None):
        robot = rows[:, 0]
        return -robot[:, 0] + 0.8 * robot[:, 5] ** 2 - 0.3 * robot[:, 4]  # -d_goal + 0.8 vy^2 - 0.3 vx


def toy_policy(depth):
    cfg = make_config("crowdnav", human_num=1)
    policy = ModelPredictivePolicy("toy", Toy(), cfg, depth=depth, width=2)
    policy.actions = np.array([[0.0, 1.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 0.0]])  # up (to goal), right, left, stop
    sim = CrowdSim(cfg)
    far_human = np.array([[9.0, 9.0, 9.0, -9.0, 0.3, 1.0]])
    sim.reset([Case(robot=np.array([0.0, -4.0, 0.0, 4.0, 0.3, 1.0]), humans=far_human)])
    return policy, sim


def reference_q(policy, state, depth):
    """RGL's V_planning written as plain loops over the four actions."""
    gamma = policy.gamma ** (policy.cfg.time_step * 1.0)

    def step(s, a):
        look = policy.predicted_lookahead(s)
        child = policy._children(s, look, np.array([[a]]))
        return float(look.reward[0, a]), child

    def value(s):
        rows, mask = policy.state_rows(s)
        return float(policy.model(rows, mask)[0])

    def q1(s):
        return np.array([r + gamma * value(c) for r, c in (step(s, a) for a in range(4))])

    def v_plan(s, d):
        if d == 1:
            return value(s)
        top = np.argsort(-q1(s), kind="stable")[:2]
        return max(value(s) / d + (d - 1) / d * (step(s, a)[0] + gamma * v_plan(step(s, a)[1], d - 1)) for a in top)

    if depth == 1:
        return q1(state)
    q = np.full(4, -np.inf)
    for a in np.argsort(-q1(state), kind="stable")[:2]:
        r, child = step(state, a)
        q[a] = r + gamma * v_plan(child, depth)
    return q


@pytest.mark.parametrize("depth", [1, 2, 3])
def test_tree_search_equals_the_hand_written_recursion(depth):
    policy, sim = toy_policy(depth)
    with torch.no_grad():
        expected = reference_q(policy, sim.state, depth)
        got = policy.q_values(sim.state)[0]
    np.testing.assert_allclose(got, expected, rtol=1e-6, atol=1e-6)
    assert np.isfinite(got).sum() == (4 if depth == 1 else 2)  # only the top-w root actions are expanded
    assert policy.act_indices(sim)[0] == int(np.argmax(expected))


def test_learned_predictor_loss_falls_on_a_short_run():
    torch.manual_seed(0)
    model = ModelPredictiveRGL()
    rows = torch.randn(64, 5, 13)
    targets = torch.cat([rows[..., 6:8] + 0.25 * rows[..., 8:10], rows[..., 8:10]], -1)  # constant velocity truth
    mask = torch.zeros(64, 5, dtype=torch.bool)
    optimizer = torch.optim.Adam(model.predictor.parameters(), lr=3e-3)
    losses = []
    for _ in range(150):
        loss = model.prediction_loss(rows, mask, targets, 0.25)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        losses.append(loss.item())
    assert losses[-1] < 0.2 * losses[0]


def test_the_linear_predictor_moves_a_human_exactly_v_dt():
    from aemcarl.sim.simulator import constant_velocity

    cfg = make_config("paper", human_num=1)
    sim = CrowdSim(cfg)
    human = np.array([[1.0, 2.0, 5.0, 2.0, 0.3, 1.0]])
    sim.reset([Case(robot=np.array([0.0, -4.0, 0.0, 4.0, 0.3, 1.0]), humans=human)])
    sim.state.human_vel[0, 0] = [0.6, -0.8]
    step = constant_velocity(sim.state, cfg.time_step)
    np.testing.assert_allclose(step.pos[0, 0], [1.0 + 0.6 * 0.2, 2.0 - 0.8 * 0.2])
    np.testing.assert_allclose(step.vel[0, 0], [0.6, -0.8])


def test_aemcarl_mp_plans_with_its_predictor_and_trains_it(tmp_path):
    import dataclasses

    from aemcarl.evaluate.runner import run_episodes
    from aemcarl.policies.registry import build_value_policy
    from aemcarl.train.config import ImitationConfig, RLConfig, TrainConfig
    from aemcarl.train.trainer import Trainer

    cfg = make_config("paper", human_num=3)
    policy = build_value_policy("aemcarl_mp", cfg)
    policy.model.eval()
    assert policy.lookahead_model == "learned" and policy.model.predicts_humans
    records, _ = run_episodes(policy, cfg, "test", range(2))
    assert all(r.gru_steps is not None for r in records)  # AEMCARL's GRU insight comes through
    config = TrainConfig(policy="aemcarl_mp", sim_preset="paper", sim_overrides={"human_num": 2},
                         il=ImitationConfig(episodes=16, epochs=2),
                         rl=RLConfig(episodes=8, train_batches=2, num_envs=4, val_interval=8, val_cases=2,
                                     checkpoint_interval=4, target_update=4))
    trainer = Trainer(dataclasses.replace(config), tmp_path / "run", show_progress=False)
    trainer.fit()
    assert trainer.memory.human_targets is not None and len(trainer.progress.rl_done) == 8
