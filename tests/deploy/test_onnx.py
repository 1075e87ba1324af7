"""ONNX export: every one-step value network, exact against torch, runnable without torch."""

import subprocess
import sys

import numpy as np
import pytest

from aemcarl.cli import main
from aemcarl.deploy import Navigator, RobotState
from aemcarl.deploy.export import onnx_bytes, parity
from aemcarl.deploy.navigator import load_value_policy, onnx_metadata, provenance
from aemcarl.errors import ConfigError
from aemcarl.policies.loading import shipped_checkpoint
from aemcarl.policies.registry import LEARNED

ONE_STEP = [name for name in LEARNED if shipped_checkpoint(name).is_file() and LEARNED[name].planning_depth is None]


@pytest.fixture(scope="module")
def aemcarl_onnx():
    policy, manifest, _ = load_value_policy("aemcarl")
    return policy, onnx_bytes(policy, provenance("aemcarl", "constant_velocity", "onnx", manifest))


def test_aemcarl_with_adaptive_halting_matches_torch_on_1000_states(aemcarl_onnx):
    policy, model = aemcarl_onnx
    check = parity(policy, model, states=1000, crowds=(5, 10, 20))
    assert check["states"] == 1000
    assert check["same_action"] == 1000
    assert check["max_value_difference"] <= 1e-4



def test_padding_slots_change_no_exported_value(aemcarl_onnx):
    """The graph's masked people (padding of a batched crowd) count for nothing: as if they were absent."""
    from aemcarl.deploy.navigator import OnnxPlanner

    _, model = aemcarl_onnx
    planner = OnnxPlanner(model)
    rng = np.random.default_rng(3)
    robot = np.tile(np.array([0.0, -4.0, 0.3, 0.4, 0.3, 0.0, 4.0, 1.0, 0.0]), (81, 1))
    robot[:, :4] += rng.uniform(-0.3, 0.3, (81, 4))
    humans = np.c_[rng.uniform(-3, 3, (9, 2)), rng.uniform(-1, 1, (9, 2)), np.full(9, 0.3)]
    mask = np.zeros(9, dtype=bool)
    mask[[2, 5, 8]] = True
    padded = planner.values(robot, humans, mask)
    kept = planner.values(robot, humans[~mask], np.zeros(6, dtype=bool))
    np.testing.assert_allclose(padded, kept, atol=1e-5)

@pytest.mark.parametrize("name", [n for n in ONE_STEP if n != "aemcarl"])
def test_every_value_network_exports_exactly(name):
    policy, manifest, _ = load_value_policy(name)
    check = parity(policy, onnx_bytes(policy, provenance(name, "constant_velocity", "onnx", manifest)), states=24)
    assert check["same_action"] == check["states"] == 24
    assert check["max_value_difference"] <= 1e-4


def test_the_onnx_navigator_decides_as_the_torch_one(aemcarl_onnx, tmp_path):
    policy, model = aemcarl_onnx
    path = tmp_path / "aemcarl.onnx"
    path.write_bytes(model)
    meta = onnx_metadata(path.read_bytes())
    assert meta["provenance"]["policy"] == "aemcarl" and meta["sim"]["time_step"] == policy.cfg.time_step
    onnx_nav, torch_nav = Navigator.from_checkpoint(path), Navigator.from_checkpoint("aemcarl")
    robot = RobotState(position=(0.0, -4.0), velocity=(0.0, 0.0), goal=(0.0, 4.0))
    rng = np.random.default_rng(0)
    for people in (0, 1, 7, 30):
        humans = np.c_[rng.uniform(-4, 4, (people, 2)), rng.uniform(-1, 1, (people, 2)), np.full(people, 0.3)]
        np.testing.assert_array_equal(onnx_nav.act(robot, humans), torch_nav.act(robot, humans))


def test_a_learned_predictor_exports_in_the_same_graph_and_decides_as_torch(tmp_path):
    """mp_rgl_onestep's predictor moves the observed people inside the graph (lookahead `learned`)."""
    policy, manifest, _ = load_value_policy("mp_rgl_onestep")
    model = onnx_bytes(policy, provenance("mp_rgl_onestep", "learned", "onnx", manifest))
    check = parity(policy, model, states=200, crowds=(5, 20))
    assert check["same_action"] == check["states"] == 200 and check["max_value_difference"] <= 1e-4
    path = tmp_path / "mp.onnx"
    path.write_bytes(model)
    assert onnx_metadata(model)["lookahead"] == "learned"
    onnx_nav = Navigator.from_checkpoint(path, lookahead="learned")
    torch_nav = Navigator.from_checkpoint("mp_rgl_onestep", lookahead="learned")
    same_by_backend = Navigator.from_checkpoint("mp_rgl_onestep", lookahead="learned", backend="onnx")
    robot = RobotState(position=(0.5, -3.0), velocity=(0.2, 0.5), goal=(0.0, 4.0))
    rng = np.random.default_rng(1)
    for people in (0, 1, 6, 25):
        humans = np.c_[rng.uniform(-4, 4, (people, 2)), rng.uniform(-1, 1, (people, 2)), np.full(people, 0.3)]
        expected = torch_nav.act(robot, humans)
        np.testing.assert_array_equal(onnx_nav.act(robot, humans), expected)
        np.testing.assert_array_equal(same_by_backend.act(robot, humans), expected)
    with pytest.raises(ConfigError, match="plans with lookahead 'learned'"):
        Navigator.from_checkpoint(path)


def test_aemcarl_mp_exports_its_predictor_with_adaptive_halting_exactly():
    policy, manifest, _ = load_value_policy("aemcarl_mp")
    check = parity(policy, onnx_bytes(policy, provenance("aemcarl_mp", "learned", "onnx", manifest)), states=120,
                   crowds=(5, 20))
    assert check["same_action"] == check["states"] == 120 and check["max_value_difference"] <= 1e-4


def test_the_onnx_navigator_runs_without_torch(aemcarl_onnx, tmp_path):
    path = tmp_path / "aemcarl.onnx"
    path.write_bytes(aemcarl_onnx[1])
    code = (
        "import sys; sys.modules['torch'] = None\n"  # any `import torch` now raises ImportError
        "from aemcarl.deploy import Navigator, RobotState\n"
        f"nav = Navigator.from_checkpoint({str(path)!r})\n"
        "print(nav.act(RobotState(position=(0, -4), velocity=(0, 0), goal=(0, 4)), [[0.0, 0.0, 0.0, -1.0, 0.3]]))\n"
        "print('torch' in sys.modules and sys.modules['torch'] is not None)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "False"


def test_cli_export_writes_and_checks(tmp_path, capsys):
    out = tmp_path / "sarl.onnx"
    assert main(["export", "--policy", "sarl", "--out", str(out), "--check-states", "10"]) == 0
    assert out.is_file() and "same action in 10/10" in capsys.readouterr().out


@pytest.mark.parametrize(("argv", "message"), [
    (["export", "--policy", "sarl", "--out", "model.pt"], "--out must end in .onnx"),
    (["export", "--policy", "mp_rgl_multistep", "--out", "m.onnx"], "searches 2 steps deep with its predictor"),
    (["export", "--policy", "nope", "--out", "m.onnx"], "unknown learned policy"),
])
def test_cli_export_bad_input(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
