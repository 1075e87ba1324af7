"""The deployable tables (`aemcarl report deployable`): the oracle's lookahead against what a robot can run.

From the folder of `aemcarl benchmark --suite SUITE --out RESULTS` (SUITE: deployable, deployable_robust or
deployable_all, read from the folder's suite.json): success per policy and crowd size (500 seeded test cases
each), and exact McNemar tests on the per-case successes of the pairs that matter (every policy plays the same
cases, so the test is paired). `deployable` and `deployable_robust` sit in docs/guide/robot.md, `deployable_all`
in docs/results.md.
"""

from __future__ import annotations

from pathlib import Path

from aemcarl.benchmark.compare import case_successes, paired_success_difference
from aemcarl.benchmark.execute import played_suite
from aemcarl.errors import ConfigError
from aemcarl.io import rewrite_section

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
deployable_all --out results/deployable_all --workers 2`, then `aemcarl report deployable --results
results/deployable_all`); the p-values are exact McNemar tests on the
per-case successes. The "-Linear" and MP-RGL rows above already plan with what a robot can run.
AEMCARL's rows are the `deployable` suite's, in the [robot guide](guide/robot.md), with its deployable variants.

"""


def markers(suite: str) -> tuple[str, str]:
    """The markers around `suite`'s table."""
    name = suite.replace("_", " ")
    return f"<!-- {name} table: aemcarl report deployable --results results/{suite} -->", f"<!-- end {name} table -->"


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


def suite_of(folder: Path) -> str:
    """The deployable suite a results folder played (its suite.json); a one-line error for any other folder."""
    name = played_suite(folder).get("name")
    if name not in SUITES:
        raise ConfigError(f"report deployable: {str(folder)!r} is not a results folder of `aemcarl benchmark --suite "
                          f"{' | '.join(SUITES)}` (its suite: {name!r})")
    return name


def default_page(suite: str) -> Path:
    """Where `suite`'s table lives in the docs."""
    return Path("docs/results.md") if suite == "deployable_all" else Path("docs/guide/robot.md")


def write_deployable_table(page: Path, folder: Path) -> Path:
    """Rewrite the table of the suite `folder` played between its markers in `page`."""
    suite = suite_of(folder)
    body = table(folder, suite)
    rewrite_section(page, *markers(suite), (RESULTS_INTRO + body) if suite == "deployable_all" else body)
    return page
