"""The reproduction page (`aemcarl report reproduction`): the AEMCARL paper's claims answered with seeds.

Each claim is quoted in one line, the paper's number beside ours (seed means, every seed, paired tests on
the same seeded cases), with a verdict: reproduced, not reproduced, or not testable here (and why).
The measurements come from a results folder of `aemcarl benchmark` (the `reproduction` suite: every seed
of AEMCARL, of SARL by the same command, of the ablations, and the paper's baselines, 500 test cases at
5-20 humans) and from training runs' learning curves.

Statistics: a method is its seeds (`NAME@SEED`, or one bare `NAME`); its success at a crowd size is the
mean over seeds, with their standard deviation; two methods are compared by the paired bootstrap over the
cases of the difference of their seed means (10,000 resamples: a case's outcome is shared by every seed's
row, so cases, not seed-case pairs, are resampled).
"""

from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aemcarl.benchmark.compare import case_successes, method_of, paired_bootstrap

ALPHA = 0.05
RESAMPLES = 10_000
SEEDS_WANTED = 3
CROWDS = (5, 10, 15, 20)

PAPER_TABLE_II = {  # the paper's Table II: 5 humans, invisible robot, 500 random cases (success, collision, time)
    "orca": (0.43, 0.57, 10.93), "lm_sarl_linear": (0.90, 0.09, 11.15), "rgl_linear": (0.91, 0.01, 10.37),
    "mp_rgl_onestep": (0.92, 0.02, 10.44), "mp_rgl_multistep": (0.97, 0.01, 10.95), "aemcarl": (1.00, 0.00, 11.09),
}
"""As printed in the paper (reported numbers, not measurements of this package)."""


@dataclass(frozen=True)
class Claim:
    """One claim of the paper: who must beat whom, or reach what, where."""

    quote: str
    method: str
    against: tuple[str, ...] = ()
    target: float | None = None
    crowds: tuple[int, ...] = CROWDS


CLAIMS = (
    Claim("AEMCARL keeps its success in dense crowds: about 0.74 at 20 humans (the paper's success figure), far "
          "above every baseline", "aemcarl", ("sarl_paper", "rgl_linear", "lm_sarl_linear", "mp_rgl_multistep"),
          target=0.74, crowds=(20,)),
    Claim("The adaptive perception mechanism outperforms any fixed number of GRU steps", "aemcarl",
          ("aemcarl_gru1", "aemcarl_gru2", "aemcarl_gru3")),
    Claim("The adaptive (collision-probability) reward has the highest success against the vanilla reward",
          "aemcarl", ("aemcarl_vanilla",)),
)


def method_cases(folder: Path) -> dict[str, dict[int, list[dict[int, bool]]]]:
    """The success of each case, per seed, per crowd size, per method (NAME@SEED grouped under NAME)."""
    out: dict[str, dict[int, list[dict[int, bool]]]] = defaultdict(lambda: defaultdict(list))
    for (policy, humans), cases in sorted(case_successes(folder).items()):
        out[method_of(policy)][humans].append(cases)
    return out


def seed_rates(seeds: list[dict[int, bool] | float]) -> list[float]:
    """Each seed's success rate (a seed is its per-case successes, or only its recorded rate)."""
    return [s if isinstance(s, float) else sum(s.values()) / len(s) for s in seeds if isinstance(s, float) or s]


def recorded_rates(checkpoints: Path | None = None) -> dict[str, dict[int, list[float]]]:
    """Each shipped seed's recorded test success per crowd size and method (manifests' `test_metrics_by_humans`).

    What the page shows before the reproduction suite has been played: rates without per-case records,
    so no paired test.
    """
    from importlib import resources

    root = Path(checkpoints) if checkpoints else Path(str(resources.files("aemcarl") / "checkpoints"))
    out: dict[str, dict[int, list[float]]] = defaultdict(lambda: defaultdict(list))
    wanted = {"aemcarl", "sarl_paper", "aemcarl_gru1", "aemcarl_gru2", "aemcarl_gru3", "aemcarl_vanilla",
              *PAPER_TABLE_II}
    for name in sorted(wanted):
        seeds = sorted((root / name / "seeds").glob(f"{name}@*.json")) or [root / name / f"{name}.json"]
        for manifest in seeds:
            if not manifest.is_file():
                continue
            recorded = json.loads(manifest.read_text()).get("test_metrics_by_humans") or {}
            for humans, metrics in recorded.items():
                out[name][int(humans)].append(float(metrics["success_rate"]))
    return out


def seed_mean_difference(a: list[dict[int, bool]], b: list[dict[int, bool]]) -> tuple[float, float] | None:
    """Mean over seeds of A minus B on the cases all seeds share, and its paired bootstrap p (cases resampled).

    None without per-case records (recorded rates only) or without shared cases.
    """
    if any(isinstance(s, float) for s in a + b):
        return None
    common = sorted(set.intersection(*(set(s) for s in a + b))) if a and b else []
    if len(common) < 2:
        return None
    mean_a = np.array([[np.mean([s[c] for s in a])] for c in common])
    mean_b = np.array([[np.mean([s[c] for s in b])] for c in common])
    p = paired_bootstrap(mean_b, mean_a, lambda rows: float(rows[:, 0].mean()), resamples=RESAMPLES)
    return float((mean_a - mean_b).mean()), p


def _rate_cell(seeds: list) -> str:
    rates = seed_rates(seeds)
    if not rates:
        return "-"
    spread = f" +- {np.std(rates, ddof=1):.3f}" if len(rates) > 1 else ""
    each = f" ({' / '.join(f'{r:.3f}' for r in rates)})" if len(rates) > 1 else ""
    return f"{np.mean(rates):.3f}{spread}{each}"


@dataclass(frozen=True)
class Gap:
    """Why one comparison at one crowd size is not settled: `what` is missing for `subject`."""

    what: str
    subject: str
    humans: int


def _gap_lines(gaps: list[Gap], method: str) -> list[str]:
    """One line per kind of gap: its subjects and crowd sizes merged (a claim over 4 sizes, not 4 lines)."""
    sizes: dict[tuple[str, str], list[int]] = defaultdict(list)
    for gap in dict.fromkeys(gaps):
        sizes[(gap.what, gap.subject)].append(gap.humans)
    subjects: dict[tuple[str, tuple[int, ...]], list[str]] = defaultdict(list)
    for (what, subject), humans in sizes.items():
        subjects[(what, tuple(humans))].append(subject)
    lines = []
    for (what, humans), names in subjects.items():
        where = f"at {', '.join(map(str, humans))} humans"
        who = ", ".join(names)
        if what == "unpaired":
            lines.append(f"no per-case records (the reproduction suite's) for a paired test of {method} against "
                         f"{who} {where}")
        elif what == "unmeasured":
            lines.append(f"{who} not measured {where}")
        else:  # what: "n of 3 seeds"
            lines.append(f"{who} {'has' if len(names) == 1 else 'have'} {what} {where}")
    return lines


@dataclass(frozen=True)
class Finding:
    """One measured cell of a claim: a row (the method against a target, or A - B) at one crowd size."""

    row: str
    humans: int
    cell: str


def verdict(claim: Claim, data: dict[str, dict[int, list[dict[int, bool]]]]) -> tuple[str, list[Finding], list[str]]:
    """(verdict, the measured cells, why the rest is unsettled) of a claim on the measured methods."""
    mine = data.get(claim.method, {})
    findings, holds, fails, untested = [], True, False, []
    for humans in claim.crowds:
        seeds = mine.get(humans, [])
        if len(seeds) < SEEDS_WANTED:
            untested.append(Gap(f"{len(seeds)} of {SEEDS_WANTED} seeds", claim.method, humans))
            continue
        mean = float(np.mean(seed_rates(seeds)))
        if claim.target is not None:
            findings.append(Finding(f"{claim.method} (paper: {claim.target:.2f})", humans, _rate_cell(seeds)))
            holds &= mean >= claim.target
            fails |= mean < claim.target
        for other in claim.against:
            theirs = data.get(other, {}).get(humans, [])
            if not theirs:
                untested.append(Gap("unmeasured", other, humans))
                continue
            if len(theirs) < SEEDS_WANTED:
                untested.append(Gap(f"{len(theirs)} of {SEEDS_WANTED} seeds", other, humans))
            paired = seed_mean_difference(seeds, theirs)
            row = f"{claim.method} - {other}"
            if paired is None:
                gap = mean - float(np.mean(seed_rates(theirs)))
                findings.append(Finding(row, humans, f"{gap:+.3f} (unpaired, {len(theirs)} seed"
                                        f"{'s' if len(theirs) > 1 else ''})"))
                untested.append(Gap("unpaired", other, humans))
                continue
            diff, p = paired
            shown = f"p = {p:.3g}" if p > 0 else f"p < {1 / RESAMPLES:g}"  # no resample reversed the sign
            findings.append(Finding(row, humans, f"{diff:+.3f} ({shown})"))
            holds &= diff > 0 and p < ALPHA
            fails |= diff < 0 and p < ALPHA
    gaps = _gap_lines(untested, claim.method)
    if fails:  # a target missed or a significant loss settles it, whatever is still unmeasured
        return "not reproduced", findings, gaps
    if gaps:
        return "not testable here yet", findings, gaps
    return ("reproduced" if holds else "not shown (within the noise)"), findings, []


def _findings_table(claim: Claim, findings: list[Finding]) -> list[str]:
    """The measured cells as a table: a row per comparison, a column per crowd size of the claim."""
    if not findings:
        return []
    cells = {(f.row, f.humans): f.cell for f in findings}
    rows = list(dict.fromkeys(f.row for f in findings))
    return (["| | " + " | ".join(f"{h} humans" for h in claim.crowds) + " |",
             "|---|" + "---|" * len(claim.crowds)]
            + [f"| {row} | " + " | ".join(cells.get((row, h), "-") for h in claim.crowds) + " |" for row in rows]
            + [""])


def reproduction_page(results: Path | None, runs: list[Path], figure: Path | None, command: str) -> str:
    """The Markdown page, from a results folder, or (None) from the shipped checkpoints' recorded rates."""
    from aemcarl.benchmark.report import label

    if results is None:
        data = recorded_rates()
        source = ("the shipped checkpoints' recorded test metrics (`test_metrics_by_humans`: `aemcarl evaluate "
                  "--cases 500 --record` per crowd size; rates only, so no paired test: `aemcarl benchmark --suite "
                  "reproduction` then `--results results/reproduction` gives them)")
    else:
        data = method_cases(results)
        suite = json.loads((results / "suite.json").read_text()) if (results / "suite.json").is_file() else {}
        source = f"`{results}` ({suite.get('description', 'a results folder')})"
    lines = ["# The paper's claims, answered with seeds", "",
             f"Written by `{command}` from {source} and "
             "the learning curves of the training runs it was given. Paper preset (0.2 s steps, 20 s limit, "
             "collision first), invisible robot, ORCA humans, the same 500 seeded test cases for every policy. "
             "Every checkpoint here was trained at the default budget (30,000 gradient steps; the paper's is "
             "about 1,000,000) unless its learning curve below says otherwise.",
             "", "## Table II: five humans", "",
             "| method | paper: success / collision / time (s) | measured success (mean +- std over seeds, each) |",
             "|---|---|---|"]
    for name, (success, collision, seconds) in PAPER_TABLE_II.items():
        lines.append(f"| {label(name)} | {success:.2f} / {collision:.2f} / {seconds:.2f} | "
                     f"{_rate_cell(data.get(name, {}).get(5, []))} |")
    lines += ["", "## Success against crowd size", "",
              "| method | seeds | " + " | ".join(f"{h} humans" for h in CROWDS) + " |",
              "|---|---:|" + "---|" * len(CROWDS)]
    for method, crowds in data.items():
        seeds = max(len(v) for v in crowds.values())
        lines.append(f"| {label(method)} | {seeds} | " + " | ".join(_rate_cell(crowds.get(h, [])) for h in CROWDS)
                     + " |")
    lines += ["", "## The claims", "",
              "Each claim's table: the method's success (seed mean +- std, each seed) beside the paper's figure, or "
              "A - B, the difference of the two methods' seed means, with the paired bootstrap p over the cases "
              f"they share (unpaired where only recorded rates exist). A claim of superiority holds where every "
              f"difference is positive at p < {ALPHA}; it is not reproduced where a target is missed or a "
              "difference is negative at that level.", ""]
    for claim in CLAIMS:
        result, findings, gaps = verdict(claim, data)
        lines += [f"**\"{claim.quote}.\"** Verdict: **{result}**.", ""] + _findings_table(claim, findings)
        lines += [f"- {'also' if result == 'not reproduced' else 'why'}: {why}" for why in gaps] + [""] * bool(gaps)
    if runs:
        from aemcarl.benchmark.curves import budget_decision, curve_trend, plot_curves, summarize_curves

        lines += ["## Learning curves", "", "Validation success (50 cases per crowd size) against gradient steps "
                  "(`aemcarl plot-curves`); the shipped default budget is 30,000 steps, the paper's about 1,000,000. "
                  "The trend is the least-squares slope of success over the last half of a run's validations "
                  "(seed mean), in success per 100,000 steps, +- two standard errors of validation noise alone: "
                  "rising or falling where the interval excludes zero, else flat.", "",
                  "| method | part | seeds | gradient steps | success at 30,000 | best (at steps) | at the end | "
                  "slope, last half | trend |", "|---|---|---|---:|---:|---:|---:|---|---|"]
        trends: dict[str, list] = {}
        for r in summarize_curves(runs):
            if not r["gradient_steps"]:
                continue
            t = curve_trend(r)
            trends.setdefault(t.method, []).append(t)
            default = "-" if t.at_default is None else f"{t.at_default:.3f}"
            best = f"{t.best:.3f} ({t.best_steps:,})"
            lines.append(f"| {r['method']} | {r['part']} | {','.join(map(str, r['seeds']))} | {t.steps:,} | "
                         f"{default} | {best} | {t.final:.3f} | {t.slope_text} | {t.verdict} |")
        lines += ["", "The decision each curve leads to (dense crowds: 15 and 20 humans):", ""]
        lines += [f"- **{method}**: {budget_decision(group)}." for method, group in trends.items()]
        if figure is not None:
            plot_curves(runs, figure)
            lines += ["", f"![learning curves](figures/{figure.name})"]
    return "\n".join(lines) + "\n"
