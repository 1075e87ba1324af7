"""The shipped checkpoints load by name, carry complete manifests and drive the robot."""

import json

import pytest

from aemcarl.evaluate import run_episodes
from aemcarl.policies.loading import load_policy, shipped_checkpoint
from aemcarl.policies.registry import LEARNED
from aemcarl.sim import make_config

SHIPPED = [name for name in LEARNED if shipped_checkpoint(name).is_file()]


def test_the_core_checkpoints_ship():
    assert {"cadrl", "lstm_rl", "sarl", "lm_sarl", "rgl_linear", "mp_rgl_multistep", "aemcarl"} <= set(SHIPPED)


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_checkpoint_loads_and_runs(name):
    path = shipped_checkpoint(name)
    manifest = json.loads(path.with_suffix(".json").read_text())
    for key in ("policy", "command", "commit", "train_seconds", "machine", "test_metrics"):
        assert key in manifest, key
    assert manifest["policy"] == name and manifest["test_metrics"]["cases"] == 500
    cfg = make_config(manifest["train"]["sim_preset"])
    policy, _ = load_policy(name, cfg)
    assert not policy.model.training
    records, _ = run_episodes(policy, cfg, "test", [0, 1], batch_size=2)
    assert [r.case for r in records] == [0, 1]
    assert all(r.outcome in ("success", "collision", "timeout") for r in records)
