import torch

from aemcarl.models.common import masked_mean, masked_softmax
from aemcarl.models.crowdnav import CADRL, LSTMRL, SARL


def naive_sarl(model, state, mask):
    """SARL as CrowdNav writes it: attention on [e_i, mean e], pooled pair features."""
    robot = state[:, 0, :6]
    e = model.embed(state)
    crowd = masked_mean(e, mask, 1)[:, None].expand_as(e)
    weights = masked_softmax(model.attention(torch.cat([e, crowd], -1)).squeeze(-1), mask)
    pooled = (weights[..., None] * model.pair(e)).sum(1)
    return model.value(torch.cat([robot, pooled], -1)).squeeze(-1)


def test_sarl_factored_forward_equals_the_naive_one():
    torch.manual_seed(0)
    model = SARL()
    state = torch.randn(6, 5, 13)
    mask = torch.zeros(6, 5, dtype=torch.bool)
    mask[1, 2:] = True
    torch.testing.assert_close(model(state, mask), naive_sarl(model, state, mask), atol=1e-6, rtol=1e-5)


def test_padding_does_not_change_values():
    torch.manual_seed(0)
    state = torch.randn(4, 3, 13)
    state[:, :, :6] = state[:, :1, :6]
    padded = torch.cat([state, torch.zeros(4, 2, 13)], dim=1)
    mask = torch.zeros(4, 5, dtype=torch.bool)
    mask[:, 3:] = True
    for model in (SARL(), CADRL(), LSTMRL()):
        torch.testing.assert_close(model(padded, mask), model(state), atol=1e-6, rtol=1e-5)


def test_cadrl_is_the_minimum_over_pairs():
    torch.manual_seed(0)
    model = CADRL()
    state = torch.randn(2, 4, 13)
    pair = model.value(state).squeeze(-1)
    torch.testing.assert_close(model(state), pair.min(-1).values)
