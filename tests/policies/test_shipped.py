"""The shipped checkpoints load by name, carry complete manifests and drive the robot."""

import json

import pytest

from aemcarl.evaluate import run_episodes
from aemcarl.policies.loading import load_policy, shipped_checkpoint, shipped_seeds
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


def _weights(path) -> dict:
    import torch

    blob = torch.load(path, map_location="cpu", weights_only=True)
    return blob["state_dict"]


def _same_weights(a: dict, b: dict) -> bool:
    import torch

    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a if isinstance(a[k], torch.Tensor))


def _kept_score(manifest: dict) -> tuple[float, float]:
    """The validation the training kept its weights by: (success, discounted return), the order it compares."""
    kept = next(v for v in manifest["validations"] if v["episode"] == manifest["best_episode"])
    return kept["success_rate"], kept["discounted_return"]


DEFAULTS_WITH_SEEDS = [name for name in SHIPPED if shipped_seeds(name)]


@pytest.mark.parametrize("name", DEFAULTS_WITH_SEEDS)
def test_a_default_chosen_among_seeds_is_the_seed_with_the_best_validation(name):
    """A default that is one of its shipped seeds must be the one its validation ranks first (the docs' rule)."""
    default = _weights(shipped_checkpoint(name))
    seeds = {seed: shipped_checkpoint(f"{name}@{seed}") for seed in shipped_seeds(name)}
    chosen = [seed for seed, path in seeds.items() if _same_weights(default, _weights(path))]
    if not chosen:
        pytest.skip(f"{name}'s default is a run of its own, not one of its seeds")
    manifests = {seed: json.loads(path.with_suffix(".json").read_text()) for seed, path in seeds.items()}
    sets = {m["train"]["rl"].get("validation") for m in manifests.values()}
    assert len(sets) == 1, f"{name}'s seeds were kept by different validation sets {sets}"
    best = max(manifests, key=lambda seed: _kept_score(manifests[seed]))
    assert chosen == [best], f"{name}'s default is seed {chosen}, its best validation is seed {best}"
