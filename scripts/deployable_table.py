"""The deployable table: AEMCARL with the simulator's oracle against the lookaheads a robot can run.

Usage: python scripts/deployable_table.py [RESULTS] [--suite deployable|deployable_robust|deployable_all] [--docs]
  RESULTS: the folder of `aemcarl benchmark --suite SUITE --out RESULTS` (default results/SUITE).
  Prints success per policy and crowd size (500 seeded test cases each), and exact McNemar tests on the
  per-case successes of the pairs that matter (every policy plays the same cases, so the test is paired);
  --docs rewrites the suite's section between its markers: of docs/guide/robot.md, or for
  deployable_all of docs/results.md (whose regeneration by `aemcarl benchmark --results-page` keeps it).
"""

from __future__ import annotations

import sys
from pathlib import Path

from aemcarl.benchmark.compare import case_successes, paired_success_difference
from aemcarl.io import rewrite_section

REPO = Path(__file__).resolve().parents[1]
LOOKAHEAD = {"aemcarl": "ground truth (oracle)", "aemcarl_cv": "constant velocity",
             "aemcarl_linear": "constant velocity", "aemcarl_mp": "learned", "rgl_linear": "constant velocity",
             "mp_rgl_onestep": "learned", "mp_rgl_multistep": "learned",
             "aemcarl_robust": "ground truth (oracle)", "aemcarl_robust_cv": "constant velocity"}
ORACLE_PLANNERS = ("cadrl", "lstm_rl", "sarl", "lm_sarl", "g_gcnrl", "sodarl")
LOOKAHEAD.update({f"{name}_cv": "constant velocity" for name in ORACLE_PLANNERS})
LOOKAHEAD.update({name: "ground truth (oracle)" for name in ORACLE_PLANNERS})
SUITES = {
    "deployable": (
        ("aemcarl", "aemcarl_cv", "aemcarl_linear", "aemcarl_mp", "rgl_linear", "mp_rgl_multistep"),
        (("aemcarl", "aemcarl_cv"), ("aemcarl", "aemcarl_linear"), ("aemcarl", "aemcarl_mp"),
         ("aemcarl_cv", "rgl_linear"), ("aemcarl_cv", "mp_rgl_multistep"), ("aemcarl_linear", "rgl_linear"),
         ("aemcarl_linear", "mp_rgl_multistep"), ("aemcarl_mp", "rgl_linear"), ("aemcarl_mp", "mp_rgl_multistep")),
    ),
    "deployable_robust": (
        ("aemcarl_robust", "aemcarl_robust_cv", "rgl_linear", "mp_rgl_onestep", "mp_rgl_multistep"),
        (("aemcarl_robust", "aemcarl_robust_cv"), ("aemcarl_robust_cv", "rgl_linear"),
         ("aemcarl_robust_cv", "mp_rgl_onestep"), ("aemcarl_robust_cv", "mp_rgl_multistep")),
    ),
    "deployable_all": (
        tuple(name for oracle in ORACLE_PLANNERS for name in (oracle, f"{oracle}_cv")),
        tuple((oracle, f"{oracle}_cv") for oracle in ORACLE_PLANNERS),
    ),
}
"""suite -> (policies in table order, the pairs tested)."""
ALPHA = 0.05
RESULTS_INTRO = """## Deployable: the oracle's lookahead against constant velocity

The tables above plan as the papers do, with the simulator's true next states of the people (the
oracle), which a robot does not have. Here every learned policy that plans with the oracle plays the
same 500 invisible-robot cases planning with constant velocity instead (`aemcarl benchmark --suite
deployable_all --out results/deployable_all --workers 2`, then `python scripts/deployable_table.py
results/deployable_all --suite deployable_all --docs`); the p-values are exact McNemar tests on the
per-case successes. The "-Linear" and MP-RGL rows above already plan with what a robot can run.
AEMCARL's rows are the `deployable` suite's, in the [robot guide](guide/robot.md), with its deployable variants.

"""


def markers(suite: str) -> tuple[str, str]:
    """The robot page's markers around `suite`'s table."""
    script = "python scripts/deployable_table.py" + ("" if suite == "deployable" else f" --suite {suite}")
    name = suite.replace("_", " ")
    return f"<!-- {name} table: {script} --docs -->", f"<!-- end {name} table -->"


def table(folder: Path, suite: str = "deployable") -> str:
    """Success rates, then the paired tests, as Markdown."""
    policies, pairs = SUITES[suite]
    data = case_successes(folder)
    crowds = sorted({humans for _, humans in data})
    lines = ["| policy | lookahead | " + " | ".join(f"{h} humans" for h in crowds) + " |",
             "|---|---|" + "---|" * len(crowds)]
    for policy in policies:
        cells = [data.get((policy, h), {}) for h in crowds]
        lines.append(f"| {policy} | {LOOKAHEAD[policy]} | "
                     + " | ".join(f"{sum(c.values()) / len(c):.3f} (n={len(c)})" if c else "-" for c in cells) + " |")
    lines += ["", "| A vs B | " + " | ".join(f"{h} humans: A - B (p)" for h in crowds) + " |",
              "|---|" + "---|" * len(crowds)]
    for a, b in pairs:
        cells = []
        for h in crowds:
            paired = paired_success_difference(data.get((a, h), {}), data.get((b, h), {}))
            if paired is None:
                cells.append("-")
                continue
            diff, p = paired
            cells.append(f"{diff:+.3f} ({p:.3g}{', significant' if p < ALPHA else ''})")
        lines.append(f"| {a} vs {b} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    """Print the table, or put it between the markers of the robot page (--docs)."""
    argv = sys.argv[1:]
    suite = "deployable"
    if "--suite" in argv:
        at = argv.index("--suite")
        suite = argv[at + 1] if at + 1 < len(argv) else ""
        del argv[at : at + 2]
        if suite not in SUITES:
            sys.exit(f"--suite {suite!r}: expected one of {', '.join(SUITES)}")
    args = [a for a in argv if not a.startswith("--")]
    body = table(Path(args[0]) if args else REPO / "results" / suite, suite)
    if "--docs" in argv:
        if suite == "deployable_all":
            rewrite_section(REPO / "docs" / "results.md", *markers(suite), RESULTS_INTRO + body)
        else:
            rewrite_section(REPO / "docs" / "guide" / "robot.md", *markers(suite), body)
    else:
        print(body)


if __name__ == "__main__":
    main()
