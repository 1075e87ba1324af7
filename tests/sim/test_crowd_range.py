"""A crowd size drawn per episode (`--humans A-B`): seeded, in range, on padded batches, CrowdNav's cases intact."""

import json

import numpy as np
import pytest

from aemcarl.cli import main
from aemcarl.errors import ConfigError
from aemcarl.evaluate.runner import run_episodes
from aemcarl.policies import OrcaPolicy
from aemcarl.sim import make_config, sample_episode
from aemcarl.sim.scenarios import episode_crowd


def test_crowd_sizes_are_seeded_and_cover_the_range():
    cfg = make_config("paper", human_num=20, human_num_min=5)
    sizes = [episode_crowd(cfg, seed) for seed in range(1000, 1400)]
    assert sizes == [episode_crowd(cfg, seed) for seed in range(1000, 1400)]
    assert min(sizes) == 5 and max(sizes) == 20 and len(set(sizes)) == 16
    for case in range(5):
        seed, drawn = sample_episode(cfg, "test", case)
        assert len(drawn.humans) == episode_crowd(cfg, seed)


def test_a_drawn_size_gives_crowdnavs_case_of_that_size():
    cfg = make_config("paper", human_num=20, human_num_min=5)
    for case in range(5):
        seed, drawn = sample_episode(cfg, "test", case)
        fixed = sample_episode(make_config("paper", human_num=len(drawn.humans)), "test", case)[1]
        np.testing.assert_array_equal(drawn.humans, fixed.humans)


def test_mixed_sizes_play_on_one_padded_batch_as_alone():
    cfg = make_config("paper", human_num=8, human_num_min=1)
    together, _ = run_episodes(OrcaPolicy(cfg.time_step), cfg, "test", range(6), batch_size=6)
    for record in together:
        alone, _ = run_episodes(OrcaPolicy(cfg.time_step), cfg, "test", [record.case], batch_size=1)
        assert alone[0] == record


@pytest.mark.parametrize("bad", [{"human_num_min": 6}, {"human_num_min": -1}])
def test_bad_ranges_are_config_errors(bad):
    with pytest.raises(ConfigError, match="human_num_min must be an integer in"):
        make_config("paper", human_num=5, **bad)


def test_cli_takes_a_range_and_records_under_it(capsys):
    assert main(["evaluate", "--policy", "orca", "--humans", "2-4", "--cases", "4", "--workers", "1",
                 "--no-progress", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["protocol"]["human_num"] == 4 and result["protocol"]["human_num_min"] == 2
    for bad in ("4-2", "a-b", "1-x"):
        with pytest.raises(SystemExit) as exited:
            main(["evaluate", "--policy", "orca", "--humans", bad, "--cases", "2"])
        assert exited.value.code == 2
        err = capsys.readouterr().err
        assert "--humans" in err and err.count("\n") == 1
