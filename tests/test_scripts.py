"""The analysis scripts of scripts/ compute what they claim from their inputs."""

import importlib.util
import json
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _script(name: str):
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_replay_failures_classifies_every_collision():
    failures = _script("replay_failures")
    speeds = failures.speed_percentiles("ucy_zara01")
    assert 0 < speeds["p10"] < speeds["p50"] < speeds["p90"] and 0 <= speeds["above_1_m_s"] <= 1
    row = failures.collisions("linear", "ucy_zara01", 6)  # walking straight: some crossings end in a collision
    kinds = row["collisions"]
    assert row["cases"] == 6 and row["collision_rate"] > 0
    assert kinds["entered_within_1s"] + kinds["present_1s_before"] == round(row["collision_rate"] * 6)
    assert 0 <= kinds["faster_than_robot"] <= round(row["collision_rate"] * 6)
    json.dumps(row)  # --json writes the rows as they are
