"""Learning curves from run folders and manifests: seeds of one method share a band, the CLI draws them."""

import json

import pytest

from aemcarl.benchmark.curves import budget_decision, curve_trend, load_curve, summarize_curves
from aemcarl.cli import main
from aemcarl.errors import ConfigError


def _run(tmp_path, name, seed, successes, teacher="orca"):
    folder = tmp_path / name
    folder.mkdir()
    validations = [{"episode": 100 * i, "gradient_steps": 1000 * i, "success_rate": sum(s) / len(s),
                    "parts": {"5h": {"success_rate": s[0]}, "20h": {"success_rate": s[1]}}}
                   for i, s in enumerate(successes)]
    (folder / "curve.json").write_text(json.dumps({"policy": "aemcarl", "seed": seed, "schedule": "aemcarl_paper",
                                                   "teacher": teacher, "train_batches": 10,
                                                   "validations": validations}))
    return folder


def test_seeds_of_one_method_share_a_band(tmp_path):
    runs = [_run(tmp_path, f"s{seed}", seed, [(0.5, 0.1), (0.8 + 0.1 * seed, 0.3)]) for seed in (0, 1)]
    runs.append(_run(tmp_path, "c0", 0, [(0.4, 0.0), (0.6, 0.2)], teacher="ceiling"))
    rows = {(r["method"], r["part"]): r for r in summarize_curves(runs)}
    band = rows[("aemcarl (aemcarl_paper)", "5h")]
    assert band["seeds"] == [0, 1] and band["gradient_steps"] == [0, 1000]
    assert band["mean"][-1] == pytest.approx(0.85) and (band["min"][-1], band["max"][-1]) == (0.8, 0.9)
    assert rows[("aemcarl (aemcarl_paper, ceiling-taught)", "20h")]["mean"] == [0.0, 0.2]


def test_the_cli_draws_a_png_and_refuses_a_run_without_validations(tmp_path, capsys):
    runs = [str(_run(tmp_path, "s0", 0, [(0.5, 0.1), (0.9, 0.4)]))]
    assert main(["plot-curves", *runs, "--out", str(tmp_path / "c.png")]) == 0
    assert (tmp_path / "c.png").stat().st_size > 1000 and "| aemcarl (aemcarl_paper) | 20h | 0 | 1000 |" in \
        capsys.readouterr().out
    (tmp_path / "empty").mkdir()
    assert main(["plot-curves", str(tmp_path / "empty"), "--out", str(tmp_path / "d.png")]) == 2
    with pytest.raises(ConfigError, match="no curve.json"):
        load_curve(tmp_path / "nothing")


def test_a_shipped_manifest_is_a_curve():
    from aemcarl.policies.loading import shipped_checkpoint

    curve = load_curve(shipped_checkpoint("aemcarl@0").with_suffix(".json"))
    assert curve["policy"] == "aemcarl" and curve["seed"] == 0 and curve["validations"]


def _row(successes, seeds=(0,), steps=10_000, planned=None, cases=50):
    return {"method": "aemcarl (aemcarl_paper)", "part": "20h", "seeds": list(seeds),
            "gradient_steps": [steps * i for i in range(len(successes))], "mean": list(successes),
            "planned_steps": planned, "val_cases": cases}


def test_a_curve_still_rising_at_its_end_asks_for_a_longer_budget():
    rising = curve_trend(_row([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7], planned=1_000_000))
    assert rising.verdict == "rising" and rising.slope == pytest.approx(1.0) and rising.at_default == 0.4
    assert rising.half_from == 30_000 and rising.steps == 60_000
    assert (rising.best, rising.best_steps) == (0.7, 60_000)
    decision = budget_decision([rising])
    assert "still rising at 60,000" in decision and "of its 1,000,000" in decision and "goes on" in decision


def test_a_plateau_within_validation_noise_is_flat_and_names_the_smaller_budget():
    flat = curve_trend(_row([0.2, 0.5, 0.62, 0.6, 0.63, 0.59, 0.61]))
    assert flat.verdict == "flat" and abs(flat.slope) < flat.margin
    assert (flat.best, flat.best_steps) == (0.63, 40_000)  # the peak of a plateau is where its budget stops paying
    assert budget_decision([flat]).startswith("flat or falling over the last half at 60,000") and \
        "30,000 steps buy" in budget_decision([flat])
    # three seeds narrow the noise: the same small rise is then told apart from zero only if it is real
    assert curve_trend(_row([0.5, 0.6, 0.6, 0.6, 0.6], seeds=(0, 1, 2))).margin < \
        curve_trend(_row([0.5, 0.6, 0.6, 0.6, 0.6])).margin
    assert curve_trend(_row([0.9, 0.8, 0.6, 0.4, 0.2])).verdict == "falling"


def test_too_few_validations_give_no_verdict():
    short = curve_trend(_row([0.2, 0.5, 0.6]))
    assert short.verdict == "too few validations" and short.slope is None
    assert budget_decision([short]).startswith("too few validations")
