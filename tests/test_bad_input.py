"""Every bad input the command line can get is answered with one line on stderr and exit code 2.

The table below is the project's list of user mistakes: unknown names (with did-you-mean), counts out
of range, non-finite numbers, render files it cannot write (checked before the episode runs),
missing / truncated / foreign / NaN-weight checkpoints, malformed recordings and suites. A new flag
or suite key gets its rows here.
"""

import shutil

import pytest
import torch

from aemcarl.cli import main
from aemcarl.policies.loading import shipped_checkpoint


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("bad")
    sarl = shipped_checkpoint("sarl")
    (root / "junk.pt").write_bytes(b"\x00not a checkpoint\xff" * 50)
    (root / "truncated.pt").write_bytes(sarl.read_bytes()[:2000])
    torch.save({"weights": [1, 2, 3]}, root / "foreign.pt")
    blob = torch.load(sarl, weights_only=True)
    first = next(iter(blob["state_dict"]))
    blob["state_dict"][first] = torch.full_like(blob["state_dict"][first], float("nan"))
    torch.save(blob, root / "nan.pt")
    shutil.copy(sarl, root / "sarl_weights.pt")
    (root / "letters.txt").write_text("1 2 abc 0 4 0 0 0\n")
    (root / "empty.txt").write_text("")
    suites = {
        "typo": 'name = "typo"\npolicies = ["orca"]\nvisble = [true]\n',
        "render_typo": 'name = "r"\npolicies = ["orca"]\n[render]\ncase = [0]\n',
        "bad_type": 'name = "t"\npolicies = ["orca"]\nhumans = "five"\n',
        "bad_policy": 'name = "p"\npolicies = ["sarll"]\n',
        "bad_scenario": 'name = "s"\npolicies = ["orca"]\nscenarios = ["circle"]\n',
        "bad_preset": 'name = "pr"\npolicies = ["orca"]\npreset = "papr"\n',
        "no_cases": 'name = "c"\npolicies = ["orca"]\ncases = 0\n',
        "too_many_cases": 'name = "c"\npolicies = ["orca"]\ncases = 501\n',
        "replay_alone": 'name = "r"\npolicies = ["orca"]\nscenarios = ["replay"]\n',
        "not_toml": 'name = "x\npolicies = [\n',
        "negative_humans": 'name = "h"\npolicies = ["orca"]\nhumans = [-3]\n',
    }
    for name, text in suites.items():
        (root / f"{name}.toml").write_text(text)
    (root / "a_run").mkdir()
    (root / "a_run" / "config.json").write_text('{"train": {"policy": "sarl"}}')
    return root


def F(name):  # a file of the fixture, filled in by the test
    return f"{{files}}/{name}"


CASES = [
    # command and arguments, a fragment the one-line message must contain
    (["bogus"], "invalid choice: 'bogus'"),
    (["evaluate", "--polcy", "sarl"], "did you mean --policy?"),
    (["evaluate", "--policy", "sarll"], "did you mean 'sarl'?"),
    (["evaluate", "--preset", "papr"], "did you mean 'paper'?"),
    (["evaluate", "--scenario", "circle"], "unknown scenario 'circle'"),
    (["evaluate", "--kinematics", "diff"], "unknown kinematics 'diff'"),
    (["evaluate", "--human-policy", "sfm"], "unknown human model 'sfm'"),
    (["evaluate", "--phase", "testing"], "did you mean 'test'?"),
    (["evaluate", "--humans", "-1"], "--humans: must be an integer >= 0"),
    (["evaluate", "--humans", "five"], "--humans: expected an integer"),
    (["evaluate", "--cases", "0"], "--cases: must be an integer >= 1"),
    (["evaluate", "--cases", "-5"], "--cases: must be an integer >= 1"),
    (["evaluate", "--cases", "501"], "out of range for phase 'test'"),
    (["evaluate", "--phase", "val", "--cases", "101"], "out of range for phase 'val'"),
    (["evaluate", "--batch", "0"], "--batch: must be an integer >= 1"),
    (["evaluate", "--batch", "-1"], "--batch: must be an integer >= 1"),
    (["evaluate", "--safety-space", "nan"], "--safety-space: must be a finite number"),
    (["evaluate", "--safety-space", "-0.1"], "--safety-space: must be a number >= 0"),
    (["evaluate", "--scenario", "circle_crossing", "--recording", "eth_univ"], "--recording needs --scenario replay"),
    (["evaluate", "--scenario", "replay", "--recording", "eth_unv"], "recording 'eth_unv' not found"),
    (["evaluate", "--scenario", "replay", "--recording", F("letters.txt")], "not a number"),
    (["evaluate", "--scenario", "replay", "--recording", F("empty.txt")], "no annotations"),
    (["evaluate", "--scenario", "replay"], "needs a recording"),
    (["evaluate", "--record"], "--record needs a learned policy"),
    (["evaluate", "--policy", "sarl", "--record", "--scenario", "replay", "--recording", "eth_univ"],
     "got --scenario replay: write this one with --out"),
    (["evaluate", "--policy", "sarl", "--record", "--human-policy", "social_force", "--visible"],
     "got --human-policy social_force, --visible"),
    (["evaluate", "--policy", "aemcarl", "--record", "--lookahead", "constant_velocity"],
     "got --lookahead constant_velocity"),
    (["evaluate", "--policy", "sarl", "--checkpoint", F("missing.pt")], "not found"),
    (["evaluate", "--policy", "sarl", "--checkpoint", F("junk.pt")], "not a readable aemcarl checkpoint"),
    (["evaluate", "--policy", "sarl", "--checkpoint", F("truncated.pt")], "not a readable aemcarl checkpoint"),
    (["evaluate", "--policy", "sarl", "--checkpoint", F("foreign.pt")], "not an aemcarl checkpoint (no state_dict)"),
    (["evaluate", "--policy", "sarl", "--checkpoint", F("nan.pt")], "non-finite weights"),
    (["evaluate", "--policy", "aemcarl", "--checkpoint", F("sarl_weights.pt")], "holds a 'sarl' model, not 'aemcarl'"),
    (["evaluate", "--policy", "lm_sarl", "--checkpoint", F("sarl_weights.pt")], "holds a 'sarl' model"),
    (["evaluate", "--checkpoint", F("sarl_weights.pt")], "no manifest beside it (sarl_weights.json) naming its policy"),
    (["evaluate", "--policy", "orca", "--checkpoint", F("sarl_weights.pt")], "'orca' is a scripted policy"),
    (["simulate", "--policy", "linear", "--checkpoint", F("sarl_weights.pt")], "'linear' is a scripted policy"),
    (["evaluate", "--workers", "0"], "--workers: must be an integer >= 1"),
    (["evaluate", "--out", "result.txt"], "--out 'result.txt': must end in .json or .csv"),
    (["evaluate", "--out", F("")], "is a folder"),
    (["simulate", "--render", "out.avi"], "must end in .png, .gif or .mp4"),
    (["simulate", "--render", "out"], "must end in .png, .gif or .mp4"),
    (["simulate", "--case", "-1"], "--case: must be an integer >= 0"),
    (["simulate", "--case", "500"], "out of range for phase 'test'"),
    (["simulate", "--policy", "orcaa"], "did you mean 'orca'?"),
    (["cases", "--count", "-1"], "--count: must be an integer >= 0"),
    (["cases", "--start", "-2"], "--start: must be an integer >= 0"),
    (["cases", "--start", "499", "--count", "5"], "out of range for phase 'test'"),
    (["cases", "--phase", "tran"], "did you mean 'train'?"),
    (["train", "--policy", "sarll"], "did you mean 'sarl'?"),
    (["train"], "train: --policy is required (or --status RUN"),
    (["train", "--policy", "aemcarl", "--gru-steps", "4"], "--gru-steps '4'"),
    (["train", "--policy", "sarl", "--gru-steps", "2"], "with --policy aemcarl"),
    (["train", "--policy", "aemcarl", "--reward", "gentle"], "unknown reward 'gentle'"),
    (["train", "--policy", "sarl", "--preset", "papr"], "did you mean 'paper'?"),
    (["train", "--policy", "sarl", "--optimizer", "adamw"], "did you mean 'adam'?"),
    (["train", "--policy", "sarl", "--device", "tpu"], "unknown device 'tpu'"),
    (["train", "--policy", "sarl", "--lr", "0"], "--lr: must be a number > 0"),
    (["train", "--policy", "sarl", "--lr", "nan"], "--lr: must be a finite number"),
    (["train", "--policy", "sarl", "--lr", "inf"], "--lr: must be a finite number"),
    (["train", "--policy", "sarl", "--epsilon-start", "2"], "--epsilon-start: must be a number in [0, 1]"),
    (["train", "--policy", "sarl", "--humans", "9-3"], "--humans: must be a range A-B with 0 <= A <= B"),
    (["train", "--policy", "sarl", "--validation", "all"], "unknown validation set 'all'"),
    (["export", "--policy", "sarl", "--out", "m.onnx", "--check-states", "0"],
     "--check-states: must be an integer >= 1"),
    (["ros2", "--checkpoint", "sarl", "--rate", "-1"], "--rate: must be a number > 0"),
    (["train", "--policy", "aemcarl", "--beta", "-1"], "--beta: must be a number >= 0"),
    (["train", "--policy", "aemcarl", "--sigma-xy", "0"], "--sigma-xy: must be a number > 0"),
    (["train", "--policy", "aemcarl", "--dt-agent", "nan"], "--dt-agent: must be a finite number"),
    (["train", "--policy", "sarl", "--num-envs", "0"], "--num-envs: must be an integer >= 1"),
    (["train", "--policy", "sarl", "--episodes", "-1"], "--episodes: must be an integer >= 0"),
    (["train", "--policy", "sarl", "--val-cases", "0"], "--val-cases: must be an integer >= 1"),
    (["train", "--policy", "sarl", "--val-cases", "101", "--out", F("fresh")], "out of range for phase 'val'"),
    (["train", "--policy", "sarl", "--val-interval", "0"], "--val-interval: must be an integer >= 1"),
    (["train", "--policy", "sarl", "--train-batches", "-3"], "--train-batches: must be an integer >= 0"),
    (["train", "--policy", "sarl", "--humans", "-2"], "--humans: must be an integer >= 0"),
    (["train", "--policy", "sarl", "--seed", "-1"], "--seed: must be an integer >= 0"),
    (["train", "--policy", "sarl", "--resume", "--out", F("nothing_here")], "no run to resume"),
    (["train", "--policy", "sarl", "--scenario", "spiral"], "unknown scenario 'spiral'"),
    (["train", "--policy", "sarl", "--human-policy", "sfm"], "unknown human model 'sfm'"),
    (["train", "--policy", "sarl", "--scenario", "replay", "--recording", F("letters.txt")], "not a number"),
    (["train", "--policy", "sarl", "--out", F("a_run")], "pass --resume to continue it"),
    (["benchmark", "--suite", "papr"], "suite 'papr' not found"),
    (["benchmark", "--suite", F("missing.toml")], "not found"),
    (["benchmark", "--suite", F("typo.toml")], "suite 'typo': unknown key 'visble'"),
    (["benchmark", "--suite", F("typo.toml")], "did you mean 'visible'?"),
    (["benchmark", "--suite", F("render_typo.toml")], "unknown key in [render] 'case'"),
    (["benchmark", "--suite", F("bad_type.toml")], "humans must be an integer"),
    (["benchmark", "--suite", F("bad_policy.toml")], "did you mean 'sarl'?"),
    (["benchmark", "--suite", F("bad_scenario.toml")], "unknown scenario 'circle'"),
    (["benchmark", "--suite", F("bad_preset.toml")], "did you mean 'paper'?"),
    (["benchmark", "--suite", F("no_cases.toml")], "cases must be >= 1"),
    (["benchmark", "--suite", F("too_many_cases.toml")], "out of range"),
    (["benchmark", "--suite", F("replay_alone.toml")], "needs recordings"),
    (["benchmark", "--suite", F("not_toml.toml")], "not valid TOML"),
    (["benchmark", "--suite", F("negative_humans.toml")], "humans must be >= 0"),
    (["benchmark", "--workers", "0"], "--workers: must be an integer >= 1"),
    (["benchmark", "--chunk", "0"], "--chunk: must be an integer >= 1"),
    (["benchmark", "--batch", "-4"], "--batch: must be an integer >= 1"),
    (["compare", F("nowhere_a"), F("nowhere_b")], "is not a benchmark results folder"),
    (["report", "checkpoints", "--out", F("missing.md")], "no such page"),
    (["report", "deployable", "--results", F("a_run")], "is not a results folder of `aemcarl benchmark"),
    (["compare", "a", "b", "--alpha", "0"], "--alpha: must be a number in (0, 1)"),
    (["compare", "a", "b", "--alpha", "nan"], "--alpha: must be a finite number"),
]


@pytest.mark.parametrize(("argv", "fragment"), CASES, ids=[" ".join(a) for a, _ in CASES])
def test_bad_input_is_one_line_and_exit_code_2(argv, fragment, files, capsys):
    argv = [a.replace("{files}", str(files)) for a in argv]
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own checks
        code = exc.code
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert "Traceback" not in err
    assert len(err.splitlines()) == 1, err
    assert err.startswith("aemcarl") and "error:" in err, err
    assert fragment in err, err


def test_the_table_covers_every_subcommand():
    assert {argv[0] for argv, _ in CASES} >= {"cases", "simulate", "evaluate", "train", "benchmark", "compare"}
