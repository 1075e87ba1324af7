"""A Gymnasium seed never fails for a crowd that fits; the protocol's case seeds never move."""

import numpy as np
import pytest

from aemcarl.envs import BatchedCrowdEnv, CrowdNavEnv
from aemcarl.errors import ScenarioError
from aemcarl.sim import make_config
from aemcarl.sim.simulator import RedrawWarning, redrawable_case, redrawn_seed, sample_episode, sample_seeded


def test_a_slow_seed_moves_to_its_derived_seed_with_a_warning():
    env = CrowdNavEnv(preset="paper", human_num=20)
    with pytest.warns(RedrawWarning, match="seed 213"):
        obs, info = env.reset(seed=213)  # CrowdNav's rule needs > 1e9 draws for this one
    assert info["seed"] == 213 and info["redrawn_seed"] == redrawn_seed(213, 1)
    again = sample_seeded(env.cfg, info["redrawn_seed"], "train")
    np.testing.assert_array_equal(env.sim.state.human_pos[0], again.humans[:, 0:2])
    _, info = env.reset(seed=214)
    assert "redrawn_seed" not in info


def test_case_seeds_are_crowdnavs_exactly():
    env = CrowdNavEnv(preset="paper", human_num=20)
    env.reset(options={"phase": "test", "case": 7})
    expected = sample_episode(env.cfg, "test", 7)[1]
    np.testing.assert_array_equal(env.sim.state.human_pos[0], expected.humans[:, 0:2])


def test_batched_env_streams_through_a_slow_seed():
    envs = BatchedCrowdEnv(2, preset="paper", human_num=20)
    with pytest.warns(RedrawWarning):
        _, info = envs.reset(seed=212)
    assert info["seed"].tolist() == [212, 213]


def test_a_crowd_that_never_fits_still_fails_in_one_line():
    cfg = make_config("paper", scenario="corridor", human_num=300)
    with pytest.raises(ScenarioError, match="derived seeds tried"):
        redrawable_case(cfg, 5, "test")
