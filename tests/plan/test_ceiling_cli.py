"""`aemcarl ceiling`, `evaluate --ceiling` and `simulate --beside-ceiling` from the command line."""

import json

import pytest

from aemcarl.cli import main


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("AEMCARL_CEILING_CACHE", str(tmp_path / "cache"))  # not the project's results/


def test_ceiling_json_per_margin(capsys, tmp_path):
    assert main(["ceiling", "--preset", "paper", "--humans", "5", "--cases", "3", "--margin", "0", "0.2",
                 "--workers", "1", "--json", "--no-progress", "--cache", str(tmp_path / "c")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [r["margin"] for r in out["results"]] == [0.0, 0.2]
    assert all(len(r["per_case"]) == 3 and r["ceiling"] == 1.0 for r in out["results"])


@pytest.mark.parametrize(("argv", "message"), [
    (["ceiling", "--preset", "paper", "--visible", "--cases", "2"], "the robot is visible"),
    (["evaluate", "--policy", "orca", "--visible", "--cases", "2", "--ceiling"], "--ceiling needs a non-reactive"),
    (["simulate", "--policy", "orca", "--visible", "--beside-ceiling"], "the robot is visible"),
])
def test_reactive_settings_are_refused(argv, message, capsys):
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_a_negative_margin_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["ceiling", "--preset", "paper", "--margin", "-0.1"])
    assert exit_.value.code == 2 and "--margin" in capsys.readouterr().err


def test_evaluate_with_the_ceiling(capsys):
    assert main(["evaluate", "--policy", "linear", "--preset", "paper", "--humans", "10", "--cases", "6",
                 "--workers", "1", "--ceiling", "--json", "--no-progress"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["ceiling"] == 1.0 and result["failures"] == result["solvable_failures"] > 0
    assert result["success_over_ceiling"] == result["success_rate"]
    assert "collision_at_fault" in result


def test_simulate_beside_the_clairvoyant_plan(tmp_path, capsys):
    assert main(["simulate", "--policy", "linear", "--preset", "paper", "--humans", "5", "--case", "1",
                 "--beside-ceiling", "--render", str(tmp_path / "both.png")]) == 0
    assert "clairvoyant plan: success" in capsys.readouterr().out and (tmp_path / "both.png").stat().st_size > 1000


def test_the_teacher_section_pairs_two_results_folders(tmp_path):
    from aemcarl.benchmark.ceiling_page import teacher_section

    for name, policy in (("a", "orca"), ("b", "linear")):  # two "teachers": the same labels, other policies
        (tmp_path / f"{name}.toml").write_text(
            f'name = "t"\npreset = "paper"\ncases = 4\npolicies = [{{name = "x", policy = "{policy}"}}]\n'
            'scenarios = ["circle_crossing"]\nhumans = [5]\nvisible = [false]\n')
        assert main(["benchmark", "--suite", str(tmp_path / f"{name}.toml"), "--out", str(tmp_path / name),
                     "--no-render", "--no-progress"]) == 0
    text = teacher_section(tmp_path / "a", tmp_path / "b", [])
    row = next(line for line in text.splitlines() if line.startswith("| x | 5 |"))
    assert len(row.split("|")) == 9 and "## The clairvoyant planner as a teacher" in text


def test_the_cache_key_names_the_cases_and_the_search_not_the_reward(monkeypatch):
    """A step's pay never changes the ceiling: a reward setting keeps every cached case, the crowd does not;
    a new route rule changes the cases of the scenes with obstacles only."""
    import dataclasses

    from aemcarl.evaluate.ceiling import cache_key
    from aemcarl.sim.config import make_config

    cfg = make_config("paper", human_num=5)
    shaped = dataclasses.replace(cfg, reward=dataclasses.replace(cfg.reward, kind="adaptive", progress=0.1))
    assert cache_key(shaped, "test", 0.0, 0.05) == cache_key(cfg, "test", 0.0, 0.05)
    assert cache_key(make_config("paper", human_num=10), "test", 0.0, 0.05) != cache_key(cfg, "test", 0.0, 0.05)
    assert cache_key(cfg, "test", 0.1, 0.05) != cache_key(cfg, "test", 0.0, 0.05)
    import aemcarl.evaluate.ceiling as ceiling

    door = make_config("paper", scenario="doorway", human_num=5)
    before = cache_key(door, "test", 0.0, 0.05), cache_key(cfg, "test", 0.0, 0.05)
    monkeypatch.setattr(ceiling, "ROUTE_VERSION", ceiling.ROUTE_VERSION + 1)
    assert cache_key(door, "test", 0.0, 0.05) != before[0]
    assert cache_key(cfg, "test", 0.0, 0.05) == before[1]


def test_a_larger_budget_searches_again_only_what_a_smaller_one_left_undecided(capsys, tmp_path):
    """Budget 50 decides no 20-human case; 200,000 searches them again into the same file; a budget
    between them then reads the decided cases and searches nothing."""
    def run(budget: int) -> dict:
        assert main(["ceiling", "--preset", "paper", "--humans", "20", "--cases", "2", "--workers", "1",
                     "--max-expansions", str(budget), "--json", "--no-progress", "--cache", str(tmp_path / "c")]) == 0
        return json.loads(capsys.readouterr().out)["results"][0]

    small = run(50)
    assert small["exhausted"] == 2 and small["ceiling"] == 0.0 and small["computed"] == 2
    large = run(200_000)
    assert large["computed"] == 2 and large["exhausted"] == 0 and large["ceiling"] == 1.0
    assert run(1000)["computed"] == 0
    assert len(next((tmp_path / "c").glob("*.jsonl")).read_text().splitlines()) == 4  # one file, budget apart
    with pytest.raises(SystemExit) as exit_:
        main(["ceiling", "--max-expansions", "0"])
    assert exit_.value.code == 2 and "--max-expansions" in capsys.readouterr().err
