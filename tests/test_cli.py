import json
import subprocess
import sys

import pytest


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
    (("simulate", "--humans", "-2"), "human_num must be an integer >= 0, got -2"),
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
