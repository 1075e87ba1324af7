"""The SB3 example runs end to end on a few thousand steps (its learning figures are in its docstring)."""

import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "examples"))

import sb3_ppo  # noqa: E402


def test_ppo_trains_and_evaluates_on_the_env():
    model = sb3_ppo.train(humans=1, steps=2048)
    rate = sb3_ppo.evaluate(model, humans=1, cases=3)
    assert 0.0 <= rate <= 1.0
