import json
import subprocess
import sys

import pytest

from aemcarl.cli import main


def run(*args):
    return subprocess.run([sys.executable, "-m", "aemcarl.cli", *args], capture_output=True, text=True, timeout=120)


def test_cases_json_layout():
    out = run("cases", "--phase", "test", "--count", "3", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["fields"] == ["px", "py", "gx", "gy", "radius", "v_pref"]
    assert [c["case"] for c in data["test"]] == [0, 1, 2] and data["test"][0]["seed"] == 1000
    assert len(data["test"][0]["robot"]) == 6 and len(data["test"][0]["humans"]) == 5
    val = json.loads(run("cases", "--phase", "val", "--count", "1", "--json").stdout)
    assert "val" in val


def test_evaluate_json_keys():
    out = run("evaluate", "--policy", "orca", "--phase", "test", "--cases", "20", "--humans", "5", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    for key in ("success_rate", "collision_rate", "timeout_rate", "nav_time", "episodes"):
        assert key in data
    assert set(data["episodes"][0]) >= {"case", "outcome", "time"}
    assert len(data["episodes"]) == 20


def test_simulate_renders(tmp_path):
    gif = tmp_path / "ep.gif"
    out = run("simulate", "--scenario", "circle_crossing", "--humans", "3", "--policy", "orca", "--render", str(gif))
    assert out.returncode == 0, out.stderr
    assert gif.stat().st_size > 0


@pytest.mark.parametrize("args,message", [
    (("simulate", "--scenario", "spiral"), "unknown scenario 'spiral'"),
    (("simulate", "--humans", "-2"), "--humans: must be an integer >= 0, got '-2'"),
    (("evaluate", "--policy", "sral"), "unknown policy 'sral'"),
    (("simulate", "--scenario", "replay", "--recording", "/no/such/file"), "recording '/no/such/file' not found"),
    (("evaluate", "--cases", "501"), "out of range for phase 'test'"),
    (("simulate", "--preset", "fast"), "unknown preset 'fast'"),
])
def test_user_errors_are_one_line(args, message):
    out = run(*args)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0]


def test_train_tiny_run_and_resume_errors(tmp_path):
    out = tmp_path / "cadrl"
    args = ("train", "--policy", "cadrl", "--out", str(out), "--il-episodes", "20", "--il-epochs", "2",
            "--episodes", "8", "--num-envs", "4", "--train-batches", "2", "--val-interval", "4", "--val-cases", "4",
            "--test-cases", "4", "--no-progress")
    first = run(*args)
    assert first.returncode == 0, first.stderr
    assert "test (4 cases)" in first.stdout and (out / "best.pt").exists() and (out / "best.json").exists()
    again = run(*args)
    assert again.returncode == 2 and "already holds a 'cadrl' run: pass --resume" in again.stderr
    other = run("train", "--policy", "cadrl", "--out", str(out), "--resume", "--episodes", "9", "--no-progress")
    assert other.returncode == 2 and "was started with" in other.stderr
    evaluate = run("evaluate", "--policy", "cadrl", "--checkpoint", str(out / "best.pt"), "--cases", "3")
    assert evaluate.returncode == 0, evaluate.stderr
    wrong = run("evaluate", "--policy", "sarl", "--checkpoint", str(out / "best.pt"), "--cases", "3")
    assert wrong.returncode == 2 and "holds a 'cadrl' model, not 'sarl'" in wrong.stderr


@pytest.mark.parametrize("args,message", [
    (("train", "--policy", "sral"), "unknown learned policy 'sral'"),
    (("train", "--policy", "sarl", "--gru-steps", "2"), "--gru-steps '2': expected 1, 2, 3 or adaptive"),
    (("train", "--policy", "aemcarl", "--gru-steps", "4"), "--gru-steps '4'"),
    (("train", "--policy", "sarl", "--optimizer", "rmsprop"), "unknown optimizer 'rmsprop'"),
    (("evaluate", "--policy", "sarl", "--checkpoint", "/no/such.pt", "--cases", "2"), "not found"),
])
def test_train_and_checkpoint_user_errors(args, message, tmp_path):
    out = run(*args, "--out", str(tmp_path / "x")) if args[0] == "train" else run(*args)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], out.stderr


@pytest.mark.slow
def test_the_first_compile_is_announced_once(tmp_path):
    """Slow (it compiles every kernel from scratch): `pytest -m slow tests/test_cli.py`."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    command = [sys.executable, "-m", "aemcarl.cli", "evaluate", "--policy", "orca", "--cases", "1", "--workers", "1",
               "--no-progress"]
    cold = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
    warm = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
    assert "first run: compiling" in cold.stderr and "first run" not in warm.stderr


def test_evaluate_seeds_plays_each_shipped_seed_and_reports_mean_and_spread(tmp_path, capsys):
    from aemcarl.policies.loading import shipped_seeds

    seeds = shipped_seeds("aemcarl")
    assert seeds, "aemcarl ships its training seeds (checkpoints/aemcarl/seeds)"
    out = tmp_path / "seeds.json"
    assert main(["evaluate", "--policy", "aemcarl", "--preset", "paper", "--seeds", "all", "--cases", "3",
                 "--humans", "3", "--workers", "1", "--no-progress", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "| success_rate |" in printed and all(f"seed {s}" in printed for s in seeds)
    result = json.loads(out.read_text())
    assert sorted(result["seeds"]) == sorted(str(s) for s in seeds)
    rates = [result["seeds"][str(s)]["success_rate"] for s in seeds]
    assert abs(result["mean"]["success_rate"] - sum(rates) / len(rates)) < 1e-12
    for s in seeds:  # each seed's result is what evaluating NAME@SEED alone gives
        assert main(["evaluate", "--policy", f"aemcarl@{s}", "--preset", "paper", "--cases", "3", "--humans", "3",
                     "--workers", "1", "--no-progress", "--json"]) == 0
        assert json.loads(capsys.readouterr().out)["success_rate"] == result["seeds"][str(s)]["success_rate"]


@pytest.mark.parametrize(("argv", "message"), [
    (["--policy", "aemcarl@0", "--seeds", "all"], "drop the @SEED"),
    (["--policy", "sarl", "--seeds", "all"], "'sarl' ships no seeds"),
    (["--policy", "aemcarl", "--seeds", "97"], "'aemcarl' has no seed 97"),
    (["--policy", "aemcarl@97"], "no shipped checkpoint of seed 97"),
])
def test_evaluate_seeds_bad_input_is_one_line(argv, message, capsys):
    assert main(["evaluate", *argv, "--cases", "1", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_a_checkpoint_alone_plays_the_policy_its_manifest_names(capsys):
    from aemcarl.policies.loading import shipped_checkpoint

    weights = shipped_checkpoint("sarl")
    assert main(["evaluate", "--checkpoint", str(weights), "--cases", "2", "--no-progress", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["policy"] == "sarl"  # not ORCA with the weights ignored


def test_a_seed_ensemble_records_into_its_own_weightless_manifest(tmp_path, monkeypatch, capsys):
    import shutil

    from aemcarl.policies import loading

    seeds = loading.shipped_checkpoint("sarl_paper@0").parent
    shutil.copytree(seeds, tmp_path / "sarl_paper" / "seeds")
    monkeypatch.setattr(loading, "shipped_root", lambda: tmp_path)
    argv = ["evaluate", "--policy", "sarl_paper@ensemble", "--preset", "paper", "--humans", "5", "--cases", "3",
            "--record", "--workers", "1", "--no-progress", "--json"]
    assert main(argv) == 0
    played = json.loads(capsys.readouterr().out)
    record = json.loads((tmp_path / "sarl_paper" / "ensemble" / "sarl_paper@ensemble.json").read_text())
    assert record["policy"] == "sarl_paper@ensemble"
    assert record["ensemble_of"] == ["sarl_paper@0", "sarl_paper@1", "sarl_paper@2"]
    assert record["test_metrics_by_humans"]["5"]["success_rate"] == played["success_rate"]
    assert record["test_metrics_by_humans"]["5"]["outcomes"]["case"] == "0,1,2"  # paired with each seed's record
    assert sorted(p.name for p in (tmp_path / "sarl_paper" / "seeds").glob("*.json")) == [
        f"sarl_paper@{seed}.json" for seed in range(3)]  # no seed's manifest touched, none added
