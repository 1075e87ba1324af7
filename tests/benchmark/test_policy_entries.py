"""A suite's policies as tables: a user's checkpoint, a lookahead, a crowd and kinematics per policy."""

import json
import shutil

import pytest

from aemcarl.benchmark.execute import weights_fingerprint
from aemcarl.benchmark.suite import PolicyEntry, load_suite, suite_from_dict
from aemcarl.cli import main
from aemcarl.errors import ConfigError
from aemcarl.evaluate.runner import run_episodes
from aemcarl.policies.loading import load_policy, shipped_checkpoint
from aemcarl.sim import make_config


@pytest.fixture()
def user_checkpoint(tmp_path):
    """A copy of the shipped SARL and its manifest, as a user's run would leave them."""
    path = tmp_path / "mine" / "best.pt"
    path.parent.mkdir()
    shutil.copy(shipped_checkpoint("sarl"), path)
    shutil.copy(shipped_checkpoint("sarl").with_suffix(".json"), path.with_suffix(".json"))
    return path


def test_entries_set_checkpoint_lookahead_crowd_and_kinematics(user_checkpoint):
    suite = suite_from_dict({"name": "t", "preset": "paper", "cases": 2, "humans": [5], "policies": [
        "sarl",
        {"name": "sarl_cv", "policy": "sarl", "lookahead": "constant_velocity"},
        {"name": "mine", "policy": "sarl", "checkpoint": str(user_checkpoint)},
        {"name": "orca_sf", "policy": "orca", "human_policy": "social_force", "kinematics": "unicycle"},
    ]})
    assert suite.policy_names() == ("sarl", "sarl_cv", "mine", "orca_sf")
    cells = {cell.policy: cell for cell in suite.cells()}
    cfg = cells["orca_sf"].sim_config("paper")
    assert (cfg.human_policy, cfg.kinematics) == ("social_force", "unicycle")
    assert cells["sarl"].sim_config("paper").human_policy == "orca"
    assert weights_fingerprint(suite.entry("mine")) == weights_fingerprint("sarl")  # same bytes, same print
    assert suite.to_dict()["policies"][0] == "sarl" and suite.to_dict()["policies"][1]["lookahead"] == (
        "constant_velocity")


@pytest.mark.parametrize(("policy", "message"), [
    ({"policy": "sarl", "colour": "red"}, "unknown policy key 'colour'"),
    ({"name": "x"}, "a policy table needs policy"),
    ({"policy": "sarl", "lookahead": "oracle"}, "unknown lookahead 'oracle'"),
    ({"policy": "sarl", "checkpoint": "no/such.pt"}, "no checkpoint at 'no/such.pt'"),
    ({"policy": "orca", "human_policy": "zombies"}, "zombies"),
    ({"policy": "orca", "kinematics": "legs"}, "unknown kinematics 'legs'"),
    ({"policy": "sarl"}, "policy name 'sarl' appears twice"),
    (3, "a policy must be a name or a table"),
])
def test_bad_entries_are_one_line_errors(policy, message):
    with pytest.raises(ConfigError, match=message) as caught:
        suite_from_dict({"name": "t", "cases": 2, "policies": ["sarl", policy]})
    assert "\n" not in str(caught.value)


def test_a_suite_benchmarks_a_user_checkpoint_and_a_deployable_lookahead(user_checkpoint, tmp_path, capsys):
    suite = tmp_path / "mine.toml"
    suite.write_text(
        'name = "mine"\npreset = "paper"\ncases = 4\nhumans = [5]\nvisible = [false]\npolicies = [\n'
        f'  {{name = "mine", policy = "sarl", checkpoint = "{user_checkpoint}"}},\n'
        '  {name = "sarl_cv", policy = "sarl", lookahead = "constant_velocity"},\n]\n')
    assert main(["benchmark", "--suite", str(suite), "--out", str(tmp_path / "res"), "--no-render",
                 "--no-progress"]) == 0
    rows = [json.loads(line) for line in (tmp_path / "res" / "episodes.jsonl").read_text().splitlines()]
    assert {r["policy"] for r in rows} == {"mine", "sarl_cv"} and len(rows) == 8
    summary = json.loads((tmp_path / "res" / "summary.json").read_text())
    assert summary["policies"]["mine"]["checkpoint"] == str(user_checkpoint)
    assert summary["policies"]["sarl_cv"]["lookahead"] == "constant_velocity"
    cfg = make_config("paper")
    policy, _ = load_policy("sarl", cfg, lookahead="constant_velocity")
    expected, _ = run_episodes(policy, cfg, "test", range(4))
    played = sorted((r for r in rows if r["policy"] == "sarl_cv"), key=lambda r: r["case"])
    assert [r["outcome"] for r in played] == [r.outcome for r in expected]
    assert [r["time"] for r in played] == [r.time for r in expected]


def test_a_bare_name_round_trips():
    assert PolicyEntry.from_value("sarl", "here").to_value() == "sarl"
    assert load_suite("quick").policy_names() == ("orca", "sarl", "aemcarl")


def test_a_human_policy_axis_multiplies_the_crowd_cells_and_keys_them():
    suite = suite_from_dict({"name": "t", "cases": 2, "policies": ["orca"], "humans": [5, 10],
                             "scenarios": ["circle_crossing", "replay"], "recordings": ["eth_univ"],
                             "human_policies": ["orca", "social_force"]})
    cells = suite.cells()
    assert len(cells) == 2 * 2 + 1  # replay keeps its recorded pedestrians
    assert {c.key for c in cells if c.humans == 5} == {"orca|circle_crossing|5|invisible|orca",
                                                        "orca|circle_crossing|5|invisible|social_force"}
    sf = next(c for c in cells if c.human_policy == "social_force")
    assert sf.sim_config("paper").human_policy == "social_force"
    assert suite_from_dict({"name": "t", "cases": 2, "policies": ["orca"]}).cells()[0].key == (
        "orca|circle_crossing|5|invisible")  # without the axis, keys are as before
    with pytest.raises(ConfigError, match="zombies"):
        suite_from_dict({"name": "t", "cases": 2, "policies": ["orca"], "human_policies": ["zombies"]})
