import math

import pytest
import torch
from torch import nn

from aemcarl.cli import main
from aemcarl.io import CheckpointMismatch, load_weights, save_weights
from aemcarl.models.aemcarl import HEM, AdaptiveHalting, AEMCARLValue, FixedSteps, GatedMLPCell, robot_token
from aemcarl.models.common import dropout
from aemcarl.policies.registry import build_value_policy
from aemcarl.sim import make_config


class ScriptedHalt(nn.Module):
    """Returns preset halting logits: call n gives column n for every token (dense mode)."""

    def __init__(self, probabilities):
        super().__init__()
        self.p = torch.tensor(probabilities)  # (tokens, steps)
        self.calls = 0

    def forward(self, h):
        p = self.p[:, self.calls]
        self.calls += 1
        return torch.logit(p)[:, None]


def test_halting_rule_on_hand_set_probabilities():
    torch.manual_seed(0)
    cell = GatedMLPCell()
    hem = HEM(cell, AdaptiveHalting(epsilon=0.05, max_steps=3)).train()
    probabilities = [[0.96, 0.5, 0.5],  # halts at 1 (0.96 >= 0.95)
                     [0.5, 0.45, 0.5],  # 0.95 at step 2 -> halts at 2
                     [0.1, 0.1, 0.1]]  # never reaches 0.95 -> 3 steps
    hem.halt = ScriptedHalt(probabilities)
    s = torch.randn(1, 3, 13)
    y = hem(s)
    assert hem.last_steps.tolist() == [[1, 2, 3]]
    # Eq. 6 by hand: y = (1 / N) sum_{n <= N} p_n h_n, h_n from the cell applied n times
    flat = s[0]
    h = torch.zeros(3, 50)
    states = []
    for _ in range(3):
        h = cell(flat, h)
        states.append(h)
    for token, steps in enumerate([1, 2, 3]):
        expected = sum(probabilities[token][n] * states[n][token] for n in range(steps)) / steps
        torch.testing.assert_close(y[0, token], expected, atol=1e-6, rtol=1e-5)


def test_sparse_inference_equals_dense_and_skips_halted_tokens():
    torch.manual_seed(1)
    hem = HEM(GatedMLPCell(), AdaptiveHalting())
    with torch.no_grad():
        hem.halt.weight.normal_(0, 2.0)  # a mix of step counts
    s = torch.randn(64, 6, 13)
    dense = hem.train()(s)
    dense_steps = hem.last_steps.clone()
    calls = []
    hook = hem.cell.register_forward_hook(lambda _m, inputs, _o: calls.append(inputs[0].shape[0]))
    sparse = hem.eval()(s)
    hook.remove()
    torch.testing.assert_close(dense, sparse)
    assert torch.equal(dense_steps, hem.last_steps)
    counts = torch.bincount(dense_steps.flatten(), minlength=4)
    assert (counts[1:] > 0).sum() >= 2  # really a mix
    # step n only computes the tokens that have not halted before it
    assert calls == [int((dense_steps >= n).sum()) for n in range(1, len(calls) + 1)]


def test_fixed_depth_variants_use_exactly_k_steps():
    for k in (1, 2, 3):
        model = AEMCARLValue(FixedSteps(k)).eval()
        rows = torch.randn(4, 5, 13)
        model(rows)
        assert torch.all(model.last_steps == k) and model.last_steps.shape == (4, 6)


def test_permuting_humans_does_not_change_the_value():
    torch.manual_seed(0)
    model = AEMCARLValue().eval()
    rows = torch.randn(3, 5, 13)
    rows[:, :, :6] = rows[:, :1, :6]
    perm = torch.tensor([4, 2, 0, 3, 1])
    torch.testing.assert_close(model(rows), model(rows[:, perm]), atol=1e-5, rtol=1e-5)


def test_eval_is_deterministic_and_padding_is_ignored():
    torch.manual_seed(0)
    model = AEMCARLValue().eval()
    rows = torch.randn(2, 3, 13)
    rows[:, :, :6] = rows[:, :1, :6]
    torch.testing.assert_close(model(rows), model(rows))  # no dropout noise at evaluation
    padded = torch.cat([rows, torch.zeros(2, 2, 13)], dim=1)
    mask = torch.tensor([[False, False, False, True, True]] * 2)
    torch.testing.assert_close(model(padded, mask), model(rows), atol=1e-5, rtol=1e-5)
    assert model.last_attention.shape == (2, 3)
    assert math.isclose(float(model.last_attention.sum(-1)[0]), 1.0, rel_tol=1e-5)


def test_split_gate_layers_equal_the_plain_gru_of_eq3():
    torch.manual_seed(0)
    cell = GatedMLPCell()
    s, h = torch.randn(7, 13), torch.randn(7, 50)

    def plain(s, h):
        hs = torch.cat([h, s], -1)
        z, r = torch.sigmoid(cell.update(hs)), torch.sigmoid(cell.reset(hs))
        return (1 - z) * h + z * torch.tanh(cell.candidate(torch.cat([r * h, s], -1)))

    torch.testing.assert_close(cell(s, h), plain(s, h))
    zero = torch.zeros(7, 50)
    torch.testing.assert_close(cell(s, zero, h_is_zero=True), plain(s, zero))


def test_encoder_equals_torchs_transformer_encoder_and_its_robot_query_shortcut():
    """Same weights (same state-dict keys) and outputs as nn.TransformerEncoder, with and without padding."""
    torch.manual_seed(0)
    model = AEMCARLValue().eval()
    reference = nn.TransformerEncoder(nn.TransformerEncoderLayer(50, 2, 150, 0.1, batch_first=True), 3,
                                      enable_nested_tensor=False).eval()
    reference.load_state_dict(model.tfm.state_dict())  # strict: the keys are torch's
    rows = torch.randn(5, 4, 13)
    mask = torch.tensor([[False] * 4, [False, False, True, True], [False] * 4, [False, True, True, True], [False] * 4])
    with torch.no_grad():
        for padding in (None, torch.cat([torch.zeros(5, 1, dtype=torch.bool), mask], 1)):
            y = model.hem(torch.cat([torch.zeros(5, 1, 13), rows], 1))
            full = reference(y, src_key_padding_mask=padding)
            ours = model.tfm(y, padding)
            torch.testing.assert_close(ours[padding is None or ~padding], full[padding is None or ~padding],
                                       atol=1e-5, rtol=1e-5)
            torch.testing.assert_close(model._robot_feature(y, padding), full[:, 0], atol=1e-5, rtol=1e-5)



@pytest.mark.parametrize("halting", [AdaptiveHalting(), FixedSteps(1), FixedSteps(2), FixedSteps(3)],
                         ids=["adaptive", "1-step", "2-step", "3-step"])
def test_the_exported_forms_equal_the_torch_forms(halting):
    """What ONNX gets (HEM's gates apart, the encoder per head on 2-D rows) computes what torch does."""
    torch.manual_seed(2)
    model = AEMCARLValue(halting).eval()
    with torch.no_grad():
        model.hem.halt.weight.normal_(0, 2.0)  # a mix of step counts
        tokens = torch.randn(16, 6, 13)
        y = model.hem(tokens)
        torch.testing.assert_close(model.hem._exported(tokens), y, atol=1e-6, rtol=1e-5)
        padding = torch.zeros(16, 6, dtype=torch.bool)
        padding[::2, 3:] = True
        for layer in model.tfm.layers:
            for mask in (None, padding):
                full = layer(y, mask)
                keep = slice(None) if mask is None else ~mask
                torch.testing.assert_close(layer._exported(y, mask, False)[keep], full[keep], atol=1e-5, rtol=1e-5)
                torch.testing.assert_close(layer._exported(y, mask, True), full[:, :1], atol=1e-5, rtol=1e-5)

def test_cheap_dropout_drops_p_of_the_elements_and_keeps_the_mean():
    torch.manual_seed(0)
    x = torch.ones(200, 1000)
    out = dropout(x, 0.1, training=True)
    dropped = float((out == 0).float().mean())
    assert abs(dropped - 0.1) < 0.003  # 200k draws: 5 standard deviations
    assert abs(float(out.mean()) - 1.0) < 0.005
    assert torch.equal(dropout(x, 0.1, training=False), x) and torch.equal(dropout(x, 0.0, training=True), x)
    torch.manual_seed(1)
    again = dropout(x, 0.1, training=True)
    torch.manual_seed(0)
    assert torch.equal(dropout(x, 0.1, training=True), out) and not torch.equal(again, out)  # seeded


def test_a_checkpoint_of_another_model_is_refused(tmp_path, capsys):
    """Same shapes are not enough: an adaptive AEMCARL checkpoint is not a fixed-depth one, nor SARL's."""
    cfg = make_config("paper")
    adaptive = build_value_policy("aemcarl", cfg)
    save_weights(adaptive.model, tmp_path / "aemcarl.pt", {"policy": "aemcarl"})
    fixed = build_value_policy("aemcarl_gru2", cfg)
    with pytest.raises(CheckpointMismatch, match="holds a 'aemcarl' model, not 'aemcarl_gru2'"):
        load_weights(fixed.model, tmp_path / "aemcarl.pt", "aemcarl_gru2")
    sarl = build_value_policy("sarl", cfg)
    save_weights(sarl.model, tmp_path / "sarl.pt", {"policy": "sarl"})
    code = main(["evaluate", "--policy", "aemcarl", "--preset", "paper", "--checkpoint", str(tmp_path / "sarl.pt"),
                 "--cases", "1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "'sarl'" in err[0] and "'aemcarl'" in err[0]


def test_the_compiled_value_is_one_graph_and_an_all_false_mask_changes_nothing():
    """A full crowd (mask all False) is what training at a fixed crowd size sees: traced whole, no graph break."""
    torch.manual_seed(0)
    model = AEMCARLValue().train()  # training: the dense halting, the form the trainer compiles
    rows = torch.randn(4, 5, 13)
    rows[:, :, :6] = rows[:, :1, :6]
    full = torch.zeros(4, 5, dtype=torch.bool)
    explained = torch._dynamo.explain(model)(rows, full)
    assert explained.graph_break_count == 0 and explained.graph_count == 1
    model.eval()  # what the traced graph does with the padding eager skips: exactly nothing
    y = model.hem(torch.cat([robot_token(rows), rows], dim=1))
    no_padding = torch.zeros(4, 6, dtype=torch.bool)
    assert torch.equal(model._robot_feature(y, no_padding), model._robot_feature(y, None))
