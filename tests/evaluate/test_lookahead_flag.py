"""`evaluate --lookahead`: any value policy planned the way a robot would run it, said in the result."""

import json

import pytest

from aemcarl.cli import main


def test_constant_velocity_lookahead_is_used_and_reported(capsys):
    argv = ["evaluate", "--policy", "sarl", "--cases", "4", "--workers", "2", "--no-progress", "--json"]
    assert main([*argv, "--lookahead", "constant_velocity"]) == 0
    cv = json.loads(capsys.readouterr().out)
    assert cv["protocol"]["lookahead"] == "constant_velocity"
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["protocol"]["lookahead"] == "ground_truth"


def test_learned_lookahead_of_a_predicting_policy(capsys):
    assert main(["evaluate", "--policy", "mp_rgl_onestep", "--cases", "2", "--workers", "1", "--no-progress",
                 "--json", "--lookahead", "learned"]) == 0
    assert json.loads(capsys.readouterr().out)["protocol"]["lookahead"] == "learned"


@pytest.mark.parametrize(("policy", "lookahead", "message"), [
    ("sarl", "learned", "has no learned human predictor"),
    ("sarl", "psychic", "unknown lookahead 'psychic'"),
    ("orca", "constant_velocity", "applies to learned value policies"),
    ("mp_rgl_onestep", "ground_truth", "can only be 'learned'"),
])
def test_bad_lookahead_is_a_one_line_error(policy, lookahead, message, capsys):
    assert main(["evaluate", "--policy", policy, "--cases", "2", "--lookahead", lookahead, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
