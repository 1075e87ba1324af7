"""NAME@ensemble: planning with the mean value of a policy's shipped seeds."""

import numpy as np
import pytest
import torch

from aemcarl.benchmark.execute import weights_fingerprint
from aemcarl.benchmark.suite import suite_from_dict
from aemcarl.errors import ConfigError
from aemcarl.models.ensemble import SeedEnsemble
from aemcarl.policies.loading import base_policy, checkpoint_files, load_policy, shipped_seeds
from aemcarl.sim import make_config
from aemcarl.sim.simulator import CrowdSim, sample_episode

CFG = make_config("paper", human_num=5)


def _sim(cases: range = range(3)) -> CrowdSim:
    sim = CrowdSim(CFG, batch_size=len(cases))
    sim.reset([sample_episode(CFG, "test", case)[1] for case in cases])
    return sim


def test_the_ensemble_values_are_the_mean_of_its_seeds():
    ensemble, manifest = load_policy("aemcarl@ensemble", CFG)
    seeds = [load_policy(f"aemcarl@{seed}", CFG)[0] for seed in shipped_seeds("aemcarl")]
    assert isinstance(ensemble.model, SeedEnsemble) and len(ensemble.model.members) == len(seeds) >= 2
    assert manifest["ensemble_of"] == [f"aemcarl@{seed}" for seed in shipped_seeds("aemcarl")]
    rows = torch.randn(7, 6, 13)
    mask = torch.zeros(7, 6, dtype=torch.bool)
    mask[:, 4:] = True
    with torch.no_grad():
        expected = torch.stack([policy.model(rows, mask) for policy in seeds]).mean(0)
        torch.testing.assert_close(ensemble.model(rows, mask), expected, rtol=0, atol=1e-6)
    assert not torch.equal(expected, seeds[0].model(rows, mask).detach())  # the seeds do disagree


def test_an_ensemble_of_one_network_twice_plans_as_that_network():
    single, _ = load_policy("sarl_paper@0", CFG)
    twice, _ = load_policy("sarl_paper@0", CFG)
    twice.model = SeedEnsemble([single.model, single.model]).eval()
    sim = _sim()
    np.testing.assert_array_equal(twice.act_batch(sim), single.act_batch(sim))


def test_the_ensemble_plays_and_is_fingerprinted_by_every_seed():
    policy, _ = load_policy("sarl_paper@ensemble", CFG)
    assert policy.name == "sarl_paper@ensemble" and policy.act_batch(_sim()).shape == (3, 2)
    assert len(checkpoint_files("sarl_paper@ensemble")) == len(shipped_seeds("sarl_paper"))
    prints = {weights_fingerprint(name) for name in ("sarl_paper@ensemble", "sarl_paper@0", "sarl_paper@1")}
    assert len(prints) == 3 and weights_fingerprint("sarl_paper@ensemble") == weights_fingerprint("sarl_paper@ensemble")
    assert base_policy("sarl_paper@ensemble") == base_policy("sarl_paper@2") == "sarl_paper"
    suite_from_dict({"name": "e", "preset": "paper", "cases": 2, "policies": ["sarl_paper@ensemble"], "humans": [5]})


@pytest.mark.parametrize(("name", "message"), [("cadrl@ensemble", "at least 2 shipped seeds of 'cadrl'"),
                                                ("orca@ensemble", "only learned policies"),
                                                ("aemcarl@ensembl", "or NAME@ensemble")])
def test_an_ensemble_without_seeds_is_refused_in_one_line(name, message):
    with pytest.raises(ConfigError, match=message):
        load_policy(name, CFG)


def test_an_ensemble_takes_no_checkpoint():
    with pytest.raises(ConfigError, match="drop --checkpoint"):
        load_policy("aemcarl@ensemble", CFG, checkpoint="x.pt")


def test_a_seed_ensemble_needs_two_members():
    with pytest.raises(ValueError, match="at least 2 members"):
        SeedEnsemble([load_policy("sarl_paper@0", CFG)[0].model])
