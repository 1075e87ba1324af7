import numpy as np
import torch

from aemcarl.models import ValueNetwork
from aemcarl.policies.registry import build_value_policy
from aemcarl.policies.value_planner import ValuePolicy
from aemcarl.sim import CrowdSim, make_config, sample_episode


class GoalDistanceValue(ValueNetwork):
    """V = -distance to goal: the planner must pick the action that gets closest."""

    def forward(self, rows, mask=None):
        return -rows[:, 0, 0]


def test_planner_picks_the_argmax_on_a_built_case():
    cfg = make_config("crowdnav", human_num=1)
    sim = CrowdSim(cfg)
    case = sample_episode(cfg, "test", 0)[1]
    case.humans[0, :4] = [6.0, 0.0, 6.0, 0.0]  # a human far to the side, out of the way
    sim.reset([case])
    policy = ValuePolicy("probe", GoalDistanceValue(), cfg)
    look = sim.lookahead(policy.actions)
    q = policy.q_values(sim.state, look)
    index = policy.act_indices(sim)[0]
    assert index == int(np.argmax(q[0]))
    # straight to the goal (heading pi/2 = rotation 4 of 16) at full speed
    assert index == 1 + 4 * 5 + 4
    # hand-computed value of that action: r = 0, next distance 8 - 0.25
    discount = 0.9 ** (0.25 * 1.0)
    assert abs(q[0, index] - discount * -(8 - 0.25)) < 1e-5


def test_every_learned_policy_scores_all_candidates_in_one_batch():
    cfg = make_config("crowdnav", human_num=4)
    sim = CrowdSim(cfg, batch_size=3)
    sim.reset([sample_episode(cfg, "test", k)[1] for k in range(3)])
    for name in ("cadrl", "lstm_rl", "sarl", "lm_sarl"):
        policy = build_value_policy(name, cfg)
        look = sim.lookahead(policy.actions)
        q = policy.q_values(sim.state, look)
        assert q.shape == (3, 81) and np.isfinite(q).all()


def test_permuting_humans_does_not_change_sarl_values():
    torch.manual_seed(0)
    cfg = make_config("crowdnav")
    policy = build_value_policy("sarl", cfg)
    rows = torch.randn(2, 5, 13)
    rows[:, :, :6] = rows[:, :1, :6]  # the robot part is the same in every row of a state
    mask = torch.zeros(2, 5, dtype=torch.bool)
    perm = torch.tensor([3, 0, 4, 1, 2])
    torch.testing.assert_close(policy.model(rows, mask), policy.model(rows[:, perm], mask[:, perm]))


def test_act_on_a_plain_observation():
    from aemcarl.envs import CrowdNavEnv

    env = CrowdNavEnv(action_type="continuous")
    obs, _ = env.reset(seed=1000)
    policy = build_value_policy("sarl", env.cfg)
    action = policy.act(obs)
    assert action.shape == (2,)
    env.step(action)


def test_candidates_valued_in_chunks_match_one_forward_and_keep_the_insight():
    """The chunked forward (whole envs at a time) values every candidate as one forward does, to float rounding."""
    cfg = make_config("paper", human_num=5)
    sim = CrowdSim(cfg, batch_size=5)
    sim.reset([sample_episode(cfg, "test", k)[1] for k in range(5)])
    policy = build_value_policy("aemcarl", cfg)
    policy.model.eval()  # no dropout: the two forwards see the same network
    policy.record_attention = True
    look = policy.look_ahead(sim)
    policy.forward_rows = None  # one forward over the 5 envs' 405 candidates
    whole = policy.candidate_values(look)
    chosen = policy.choose(sim.state, look)
    insight = policy.last_insight
    policy.forward_rows = 2 * 81 + 5  # two envs a forward: chunks of 2, 2 and 1 envs
    chunked = policy.candidate_values(look)
    np.testing.assert_allclose(chunked, whole, rtol=1e-5, atol=1e-6)
    assert (policy.choose(sim.state, look) == chosen).all()
    assert set(policy.last_insight) == {"token_steps", "human_weights"} == set(insight)
    np.testing.assert_array_equal(policy.last_insight["token_steps"], insight["token_steps"])
    np.testing.assert_allclose(policy.last_insight["human_weights"], insight["human_weights"], rtol=1e-5, atol=1e-6)
