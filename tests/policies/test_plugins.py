"""A user's own policy class, evaluated from the CLI and benchmarked in a suite by `module:Class`."""

import json
import sys
import textwrap

import pytest

from aemcarl.cli import main
from aemcarl.errors import ConfigError
from aemcarl.policies.loading import load_policy
from aemcarl.sim import make_config

STRAIGHT = textwrap.dedent('''
    import numpy as np


    class Straight:
        """Walk to the goal at the preferred speed, ignoring everyone."""

        name = "straight"

        def __init__(self, cfg, checkpoint=None):
            self.cfg, self.checkpoint = cfg, checkpoint

        def act_batch(self, sim):
            s = sim.state
            offset = s.robot_goal - s.robot_pos
            distance = np.maximum(np.linalg.norm(offset, axis=1, keepdims=True), 1e-9)
            return offset / distance * s.robot_v_pref[:, None]

        def act(self, observation):
            robot = np.asarray(observation["robot"])
            offset = robot[5:7] - robot[0:2]
            return offset / max(np.linalg.norm(offset), 1e-9) * robot[7]


    class NotAPolicy:
        def __init__(self, cfg):
            pass
''')


@pytest.fixture
def plugin(tmp_path, monkeypatch):
    (tmp_path / "my_policies.py").write_text(STRAIGHT)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", f"{tmp_path}:{':'.join(sys.path)}")  # for spawned workers
    yield "my_policies:Straight"
    sys.modules.pop("my_policies", None)


def test_a_user_policy_is_evaluated_from_the_cli(plugin, capsys):
    assert main(["evaluate", "--policy", plugin, "--cases", "10", "--workers", "1", "--no-progress", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["policy"] == plugin and len(result["episodes"]) == 10
    linear = main(["evaluate", "--policy", "linear", "--cases", "10", "--workers", "1", "--no-progress", "--json"])
    assert linear == 0 and json.loads(capsys.readouterr().out)["success_rate"] == result["success_rate"]


def test_a_user_policy_is_benchmarked_in_a_suite_with_its_checkpoint(plugin, tmp_path, capsys):
    suite = tmp_path / "mine.toml"
    suite.write_text(f'name = "mine"\npreset = "paper"\ncases = 8\npolicies = ["orca", "{plugin}"]\n')
    assert main(["benchmark", "--suite", str(suite), "--out", str(tmp_path / "res"), "--no-render",
                 "--no-progress"]) == 0
    rows = [json.loads(line) for line in (tmp_path / "res" / "episodes.jsonl").read_text().splitlines()]
    assert {r["policy"] for r in rows} == {"orca", plugin} and len(rows) == 16
    policy, _ = load_policy(plugin, make_config("paper"), checkpoint="runs/mine/best.pt")
    assert policy.checkpoint == "runs/mine/best.pt"  # the factory receives the user's checkpoint


def test_bad_plugin_names_are_one_line_errors(plugin):
    cfg = make_config("paper")
    with pytest.raises(ConfigError, match="cannot import module 'no_such_module'"):
        load_policy("no_such_module:X", cfg)
    with pytest.raises(ConfigError, match="has no 'Curved'"):
        load_policy("my_policies:Curved", cfg)
    with pytest.raises(ConfigError, match="does not implement the Policy protocol: no act_batch"):
        load_policy("my_policies:NotAPolicy", cfg)
