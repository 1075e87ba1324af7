"""The reproduction page (`aemcarl report reproduction`): the AEMCARL paper's claims answered with seeds.

Each claim is quoted in one line, the paper's number beside ours (seed means, every seed, paired tests on
the same seeded cases), with a verdict: reproduced, not reproduced, or not testable here (and why).
The measurements come from a results folder of `aemcarl benchmark` (the `reproduction` suite: every seed
of AEMCARL, of SARL by the same command, of the ablations, and the paper's baselines, 500 test cases at
5-20 humans), or without one from the shipped checkpoints' recorded test metrics (paired where they kept
their per-case outcomes), and from training runs' learning curves.

Statistics: a method is its seeds (`NAME@SEED`, or one bare `NAME`); its success (or frequency in danger) at
a crowd size is the mean over seeds, with their standard deviation; two methods are compared by the paired
bootstrap over the cases of the difference of their seed means (10,000 resamples: a case's outcome is shared
by every seed's row, so cases, not seed-case pairs, are resampled). The frequency in danger of a seed is
pooled over its cases (steps closer than 0.2 m to a human over all steps), as the paper defines it.
"""

from __future__ import annotations

import functools
import json
import re
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from aemcarl.benchmark.compare import episode_rows, method_of, paired_bootstrap
from aemcarl.benchmark.execute import played_suite
from aemcarl.errors import ConfigError

ALPHA = 0.05
RESAMPLES = 10_000
SEEDS_WANTED = 3
CROWDS = (5, 10, 15, 20)

PAPER_TABLE_II = {  # the paper's Table II: 5 humans, invisible robot, 500 random cases (success, collision, time)
    "orca": (0.43, 0.57, 10.93), "lm_sarl_linear": (0.90, 0.09, 11.15), "rgl_linear": (0.91, 0.01, 10.37),
    "mp_rgl_onestep": (0.92, 0.02, 10.44), "mp_rgl_multistep": (0.97, 0.01, 10.95), "aemcarl": (1.00, 0.00, 11.09),
}
"""As printed in the paper (reported numbers, not measurements of this package)."""


METRICS = {"success_rate": ("success", True), "danger_frequency": ("frequency in danger", False)}
"""The metrics a claim may be about: (what the page calls it, whether higher is better)."""
BASELINES = ("sarl_paper", "lstm_rl_paper", "rgl_linear", "lm_sarl_linear", "mp_rgl_onestep", "mp_rgl_multistep")
"""The baselines of the paper's success and danger figures, SARL and LSTM-RL trained by AEMCARL's own command."""
ABLATIONS = ("aemcarl_gru1", "aemcarl_gru2", "aemcarl_gru3", "aemcarl_vanilla")
FULL_BUDGET = ("aemcarl_full", "sarl_full")
"""AEMCARL and SARL trained at the paper's budget (`--schedule aemcarl_paper`), shipped as they finish."""
BUDGET_PAIRS = (("aemcarl_full", "sarl_full"), ("aemcarl_full", "aemcarl"), ("sarl_full", "sarl_paper"))
"""What the paper's budget is measured against: each other (the same budget), and each method's default budget."""


@dataclass(frozen=True)
class Claim:
    """One claim of the paper: who must beat whom on which metric, or reach what, where."""

    quote: str
    method: str
    against: tuple[str, ...] = ()
    target: float | None = None
    crowds: tuple[int, ...] = CROWDS
    metric: str = "success_rate"


CLAIMS = (
    Claim("AEMCARL keeps its success in dense crowds: about 0.74 at 20 humans (the paper's success figure), far "
          "above every baseline", "aemcarl", BASELINES, target=0.74, crowds=(20,)),
    Claim("AEMCARL achieves the lowest frequency in danger", "aemcarl", BASELINES, metric="danger_frequency"),
    Claim("The adaptive perception mechanism outperforms any fixed number of GRU steps", "aemcarl",
          ("aemcarl_gru1", "aemcarl_gru2", "aemcarl_gru3")),
    Claim("The adaptive (collision-probability) reward has the highest success against the vanilla reward",
          "aemcarl", ("aemcarl_vanilla",)),
)

CaseRecord = tuple[bool, int, int]
"""One test case of one seed: (success, steps in danger, steps)."""


@dataclass(frozen=True)
class SeedResult:
    """One seed of a method at one crowd size: its rates, and its per-case records where a results folder has them."""

    rates: dict[str, float]
    cases: dict[int, CaseRecord] | None = None
    gru_usage: dict[str, float] = field(default_factory=dict)
    """Share of tokens halted after 1 / 2 / 3 GRU steps ("1", "2", "3"), for AEMCARL's variants."""
    outcome_rates: dict[str, float] = field(default_factory=dict)
    """What Table II prints beside success: `collision_rate`, and `nav_time` (s, the mean over successes)."""

    @classmethod
    def from_cases(cls, cases: dict[int, CaseRecord], gru_usage: dict[str, float] | None = None,
                   outcome_rates: dict[str, float] | None = None) -> SeedResult:
        """A seed from its per-case records (its rates computed from them)."""
        records = np.array(list(cases.values()), dtype=float).reshape(-1, 3)
        return cls({metric: _metric(records[:, None, :], metric) for metric in METRICS}, dict(cases),
                   dict(gru_usage or {}), dict(outcome_rates or {}))

    @classmethod
    def from_recorded(cls, metrics: dict) -> SeedResult:
        """A seed from a manifest's recorded evaluation: paired where it kept its per-case `outcomes`."""
        usage = metrics.get("gru_usage") or {}
        table = {key: float(metrics[key]) for key in OUTCOME_RATES if metrics.get(key) is not None}
        outcomes = metrics.get("outcomes")
        if outcomes:
            from aemcarl.evaluate.metrics import read_case_outcomes

            return cls.from_cases(read_case_outcomes(outcomes), usage, table)
        return cls({m: float(metrics[m]) for m in METRICS if m in metrics}, gru_usage=dict(usage),
                   outcome_rates=table)


OUTCOME_RATES = ("collision_rate", "nav_time")


def outcome_rates(outcomes: list[str], times: list[float | None]) -> dict[str, float]:
    """`collision_rate` of episodes' outcomes and `nav_time`, the mean time of the successes (where recorded)."""
    rates = {"collision_rate": sum(o == "collision" for o in outcomes) / len(outcomes)} if outcomes else {}
    succeeded = [t for o, t in zip(outcomes, times, strict=True) if o == "success" and t is not None]
    return rates | ({"nav_time": float(np.mean(succeeded))} if succeeded else {})


def _metric(records: np.ndarray, metric: str) -> float:
    """The seed mean of `metric` over per-case records.

    Shape: records (cases, seeds, 3), a case's (success, steps in danger, steps) for each seed.
    """
    if metric == "success_rate":
        return float(records[:, :, 0].mean())
    steps = records[:, :, 2].sum(0)
    danger = np.divide(records[:, :, 1].sum(0), steps, out=np.zeros_like(steps), where=steps > 0)
    return float(danger.mean())  # pooled over each seed's steps, then the mean over seeds


def method_cases(folder: Path) -> dict[str, dict[int, list[SeedResult]]]:
    """Every seed's per-case records, per crowd size, per method (NAME@SEED grouped under NAME)."""
    cells: dict[tuple[str, int], dict[int, CaseRecord]] = defaultdict(dict)
    ends: dict[tuple[str, int], dict[int, tuple[str, float | None]]] = defaultdict(dict)
    for row in episode_rows(Path(folder)):
        cells[(row["policy"], row["humans"])][row["case"]] = (row["outcome"] == "success",
                                                             int(row["danger_steps"]), int(row["steps"]))
        ends[(row["policy"], row["humans"])][row["case"]] = (row["outcome"], row.get("time"))
    out: dict[str, dict[int, list[SeedResult]]] = defaultdict(lambda: defaultdict(list))
    for (policy, humans), cases in sorted(cells.items()):
        outcomes, times = zip(*ends[(policy, humans)].values(), strict=True)
        out[method_of(policy)][humans].append(SeedResult.from_cases(cases,
                                                                    outcome_rates=outcome_rates(outcomes, times)))
    return out


def seed_rates(seeds: list[SeedResult], metric: str = "success_rate") -> list[float]:
    """Each seed's rate of `metric`."""
    return [s.rates[metric] for s in seeds if metric in s.rates]


def recorded_rates(checkpoints: Path | None = None) -> dict[str, dict[int, list[SeedResult]]]:
    """Each shipped seed's recorded test metrics per crowd size and method (manifests' `test_metrics_by_humans`).

    What the page shows before the reproduction suite has been played: paired tests where the recorded
    evaluations kept their per-case outcomes (`evaluate --record` does), rates alone where they did not.
    """
    out: dict[str, dict[int, list[SeedResult]]] = defaultdict(lambda: defaultdict(list))
    for name, humans, metrics in _recordings(checkpoints):
        if not off_protocol(metrics.get("protocol"), humans):
            out[name][humans].append(SeedResult.from_recorded(metrics))
    return out


def _recordings(checkpoints: Path | None = None) -> list[tuple[str, int, dict]]:
    """(method, crowd size, recorded metrics) of every shipped seed of the page's methods, crowd sizes in order."""
    from aemcarl.policies.loading import shipped_root

    root = Path(checkpoints) if checkpoints else shipped_root()
    out = []
    for name in sorted({"aemcarl", *BASELINES, *ABLATIONS, *PAPER_TABLE_II, *FULL_BUDGET}):
        seeds = sorted((root / name / "seeds").glob(f"{name}@*.json")) or [root / name / f"{name}.json"]
        for manifest in (m for m in seeds if m.is_file()):
            recorded = json.loads(manifest.read_text()).get("test_metrics_by_humans") or {}
            out += [(name, int(humans), metrics) for humans, metrics in recorded.items() if humans.isdigit()]
    return sorted(out, key=lambda row: (row[0], row[1]))


PROTOCOL = ("time_step", "time_limit", "outcome_order", "scenario", "human_num", "human_policy", "robot_visible",
            "kinematics")
"""What a recording's `protocol` must share with the reproduction suite's cell to stand beside the others."""


@functools.cache
def suite_protocol(humans: int) -> dict:
    """The reproduction suite's simulator settings at `humans` (the paper preset), under `PROTOCOL`'s names."""
    from aemcarl.benchmark.suite import load_suite

    suite = load_suite("reproduction")
    cfg = next(cell for cell in suite.cells() if cell.humans == humans).sim_config(suite.preset)
    return {"time_step": cfg.time_step, "time_limit": cfg.episode_time_limit, "outcome_order": cfg.outcome_order,
            "scenario": cfg.scenario, "human_num": cfg.human_num, "human_policy": cfg.human_policy,
            "robot_visible": cfg.robot_visible, "kinematics": cfg.kinematics}


def off_protocol(protocol: dict | None, humans: int) -> list[str]:
    """How a recording's protocol differs from the suite's (`time_step 0.25 instead of 0.2`); [] where it does not.

    A recording without one (older than the field) is taken as made under the page's protocol; a crowd size
    the suite does not play is off it.
    """
    if humans not in CROWDS:
        return [f"{humans} humans, not one of {', '.join(map(str, CROWDS))}"]
    expected = suite_protocol(humans)
    return [f"{key} {protocol[key]} instead of {expected[key]}"
            for key in PROTOCOL if protocol and key in protocol and protocol[key] != expected[key]]


def off_protocol_notes(checkpoints: Path | None = None) -> list[str]:
    """One line per method with recordings the page leaves out for another protocol: where, and what differs."""
    sizes: dict[tuple[str, tuple[str, ...]], list[int]] = defaultdict(list)
    for name, humans, metrics in _recordings(checkpoints):
        if humans in CROWDS and (differs := off_protocol(metrics.get("protocol"), humans)):
            sizes[(name, tuple(differs))].append(humans)
    return [f"{name} at {', '.join(map(str, dict.fromkeys(humans)))} humans ({', '.join(differs)})"
            for (name, differs), humans in sizes.items()]


PLANNERS = ("orca",)
"""The model-free methods of the paper's tables: nothing is shipped for them, so the page plays them itself."""


@functools.cache
def planner_rates(cases: int | None = None) -> dict[str, dict[int, list[SeedResult]]]:
    """`PLANNERS` played on the reproduction suite's cells (its preset, crowd sizes and seeded test cases).

    Seconds for 500 cases at 5-20 humans (ORCA is deterministic: one "seed"), with per-case records, so the
    page shows and draws them beside the learned methods without a results folder. `cases` overrides the
    suite's count (tests). Cached for the process: the cases are seeded, so a second call plays the same.
    """
    from aemcarl.benchmark.suite import load_suite
    from aemcarl.evaluate.runner import run_episodes
    from aemcarl.policies.loading import load_policy

    suite = load_suite("reproduction")
    numbers = suite.case_numbers()[:cases] if cases is not None else suite.case_numbers()
    out: dict[str, dict[int, list[SeedResult]]] = defaultdict(lambda: defaultdict(list))
    for cell in suite.cells():
        if cell.policy not in PLANNERS or cell.humans is None:
            continue
        cfg = cell.sim_config(suite.preset)
        policy, _ = load_policy(cell.policy, cfg)
        records, _ = run_episodes(policy, cfg, suite.phase, numbers)
        out[cell.policy][cell.humans].append(SeedResult.from_cases(
            {r.case: (r.outcome == "success", r.danger_steps, r.steps) for r in records},
            outcome_rates=outcome_rates([r.outcome for r in records], [r.time for r in records])))
    return out


def seed_mean_difference(a: list, b: list, metric: str = "success_rate") -> tuple[float, float] | None:
    """Mean over seeds of A's `metric` minus B's on the cases all seeds share, and its paired bootstrap p.

    A seed is a `SeedResult` or its {case: success} alone (success only). None without per-case records
    (recorded rates only) or without shared cases.
    """
    paired = _paired_records(a, b)
    if paired is None:
        return None
    mine, theirs = paired

    def statistic(rows: np.ndarray) -> float:
        return _metric(rows, metric)

    p = paired_bootstrap(theirs, mine, statistic, resamples=RESAMPLES)
    return statistic(mine) - statistic(theirs), p


def seed_difference(a: list, b: list, metric: str = "success_rate") -> float | None:
    """`seed_mean_difference` without its p (no bootstrap): A's mean over seeds minus B's on their shared cases."""
    paired = _paired_records(a, b)
    return None if paired is None else _metric(paired[0], metric) - _metric(paired[1], metric)


def _paired_records(a: list, b: list) -> tuple[np.ndarray, np.ndarray] | None:
    """A's and B's per-case records on the cases every seed shares, or None where a seed has none.

    Shape: each (cases, seeds of A or B, 3), a case's (success, steps in danger, steps).
    """
    cases = [_case_records(s) for s in a + b]
    if not a or not b or any(c is None for c in cases):
        return None
    common = sorted(set.intersection(*(set(c) for c in cases)))
    if len(common) < 2:
        return None
    records = np.array([[c[case] for c in cases] for case in common], dtype=float)
    return records[:, : len(a)], records[:, len(a):]


def _case_records(seed) -> dict[int, CaseRecord] | None:
    if isinstance(seed, SeedResult):
        return seed.cases
    return {case: (ok, 0, 1) for case, ok in seed.items()}  # successes alone


def _rate_cell(seeds: list[SeedResult], metric: str = "success_rate") -> str:
    rates = seed_rates(seeds, metric)
    if not rates:
        return "-"
    spread = f" +- {np.std(rates, ddof=1):.3f}" if len(rates) > 1 else ""
    each = f" ({' / '.join(f'{r:.3f}' for r in rates)})" if len(rates) > 1 else ""
    return f"{np.mean(rates):.3f}{spread}{each}"


def _table_two_cell(seeds: list[SeedResult]) -> str:
    """Success / collision / time (s) of the seed means, as Table II prints them ("-" where not recorded)."""
    def mean(values: list[float], digits: int) -> str:
        return f"{np.mean(values):.{digits}f}" if values and len(values) == len(seeds) else "-"

    collisions = [s.outcome_rates["collision_rate"] for s in seeds if "collision_rate" in s.outcome_rates]
    times = [s.outcome_rates["nav_time"] for s in seeds if "nav_time" in s.outcome_rates]
    return "-" if not seeds else f"{mean(seed_rates(seeds), 3)} / {mean(collisions, 3)} / {mean(times, 2)}"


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
            lines.append(f"no per-case outcomes (the reproduction suite's, or a recording's) for a paired test of "
                         f"{method} against {who} {where}")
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


def verdict(claim: Claim, data: dict[str, dict[int, list[SeedResult]]]
            ) -> tuple[str, list[Finding], list[str], str]:
    """(verdict, the measured cells, why the rest is unsettled, where it went against the claim and where for it).

    The last is one line, empty where nothing is measured with its seeds: against it, for it, within the noise
    (a mixed result is named, not just "not reproduced" or "not shown").
    """
    higher_is_better = METRICS[claim.metric][1]
    mine = data.get(claim.method, {})
    findings, holds, fails, untested = [], True, False, []
    settled: dict[str, list[tuple[str, int]]] = {"against it": [], "for it": [], "within the noise": []}
    for humans in claim.crowds:
        seeds = mine.get(humans, [])
        if len(seeds) < SEEDS_WANTED:
            untested.append(Gap(f"{len(seeds)} of {SEEDS_WANTED} seeds", claim.method, humans))
            continue
        mean = float(np.mean(seed_rates(seeds, claim.metric)))
        if claim.target is not None:
            findings.append(Finding(f"{claim.method} (paper: {claim.target:.2f})", humans,
                                    _rate_cell(seeds, claim.metric)))
            reached = mean >= claim.target if higher_is_better else mean <= claim.target
            holds &= reached
            fails |= not reached
            settled["for it" if reached else "against it"].append((f"the paper's {claim.target:.2f}", humans))
        for other in claim.against:
            theirs = data.get(other, {}).get(humans, [])
            if not theirs:
                untested.append(Gap("unmeasured", other, humans))
                continue
            settles = len(theirs) >= SEEDS_WANTED  # one seed's luck is no verdict, either way
            if not settles:
                untested.append(Gap(f"{len(theirs)} of {SEEDS_WANTED} seeds", other, humans))
            paired = seed_mean_difference(seeds, theirs, claim.metric)
            row = f"{claim.method} - {other}"
            if paired is None:
                gap = mean - float(np.mean(seed_rates(theirs, claim.metric)))
                findings.append(Finding(row, humans, f"{gap:+.3f} (unpaired, {len(theirs)} seed"
                                        f"{'s' if len(theirs) > 1 else ''})"))
                untested.append(Gap("unpaired", other, humans))
                continue
            diff, p = paired
            findings.append(Finding(row, humans, paired_cell(diff, p)))
            better = diff > 0 if higher_is_better else diff < 0
            worse = diff < 0 if higher_is_better else diff > 0
            holds &= better and p < ALPHA
            fails |= settles and worse and p < ALPHA
            if settles:  # (subject, crowd size) settled either way, or measured with its seeds and undecided
                decided = p < ALPHA and (better or worse)
                side = ("for it" if better else "against it") if decided else "within the noise"
                settled[side].append((other, humans))
    gaps = _gap_lines(untested, claim.method)
    split = "; ".join(f"{side}: {_merged(cells)}" for side, cells in settled.items() if cells)
    if fails:  # a target missed or a significant loss settles it, whatever is still unmeasured
        return "not reproduced", findings, gaps, split
    if gaps:
        return "not testable here yet", findings, gaps, split
    return ("reproduced" if holds else "not shown (within the noise)"), findings, [], split


def _merged(cells: list[tuple[str, int]]) -> str:
    """`sarl at 5, 10 humans, rgl at 20 humans`: each subject once, with its crowd sizes."""
    sizes: dict[str, list[int]] = defaultdict(list)
    for subject, humans in cells:
        sizes[subject].append(humans)
    return ", ".join(f"{subject} at {', '.join(map(str, humans))} humans" for subject, humans in sizes.items())


ENSEMBLED = ("aemcarl", "sarl_paper")
"""The methods whose seed ensembles (`NAME@ensemble`) the page sets side by side."""


def ensemble_results(checkpoints: Path | None = None) -> dict[str, dict[int, SeedResult]]:
    """Each `NAME@ensemble` recording of `ENSEMBLED` per crowd size (`evaluate --policy NAME@ensemble --record`)."""
    from aemcarl.policies.loading import ensemble_record

    out: dict[str, dict[int, SeedResult]] = {}
    for name in ENSEMBLED:
        record = ensemble_record(f"{name}@ensemble", root=checkpoints)
        if record.is_file():
            recorded = json.loads(record.read_text()).get("test_metrics_by_humans") or {}
            out[name] = {int(h): SeedResult.from_recorded(m) for h, m in recorded.items() if h.isdigit()}
    return out


def _ensemble_section(data: dict[str, dict[int, list[SeedResult]]], checkpoints: Path | None = None) -> list[str]:
    """AEMCARL's seed ensemble against SARL's, and each against the mean of its own seeds, paired by case."""
    from aemcarl.benchmark.report import label

    ensembles = ensemble_results(checkpoints)
    if len(ensembles) < len(ENSEMBLED):
        return []
    first, second = ENSEMBLED
    lines = ["## Beyond the paper: seed ensembles", "",
             "`NAME@ensemble` plans with the mean value of a method's three shipped seeds (one decision, every "
             "seed's network on the same candidates; `aemcarl evaluate --policy NAME@ensemble --preset paper "
             "--humans N --cases 500 --record`). Success on the same 500 test cases, paired (A - B, bootstrap p); "
             "the seeds' mean is the claims' three-seed figure.", "",
             f"| humans | {label(first)} ensemble | {label(second)} ensemble | {first} - {second} ensembles | "
             f"{first} ensemble - its seeds' mean | {second} ensemble - its seeds' mean |", "|---|---|---|---|---|---|"]
    for humans in CROWDS:
        cells = [ensembles[name].get(humans) for name in ENSEMBLED]
        if any(cell is None for cell in cells):
            continue
        versus = seed_mean_difference([cells[0]], [cells[1]])
        own = [seed_mean_difference([cell], data.get(name, {}).get(humans, []))
               for name, cell in zip(ENSEMBLED, cells, strict=True)]
        lines.append(f"| {humans} | " + " | ".join(f"{cell.rates['success_rate']:.3f}" for cell in cells) + " | "
                     + " | ".join("-" if d is None else paired_cell(*d) for d in (versus, *own)) + " |")
    if len(lines) == 6:
        return []
    claim = CLAIMS[0]  # the dense-crowd figure, asked of the ensemble
    humans = claim.crowds[-1]
    dense, rival = ensembles[first].get(humans), ensembles[second].get(humans)
    if dense is not None and rival is not None and claim.target is not None:
        rate = dense.rates["success_rate"]
        versus = seed_mean_difference([dense], [rival])
        lines += ["", f"Claim 1 asked of the ensembles: at {humans} humans the {label(first)} ensemble's {rate:.3f} "
                  f"is {'above' if rate >= claim.target else 'below'} the paper's {claim.target:.2f}, and "
                  f"{first} - {second} ensembles is " + ("unpaired" if versus is None else paired_cell(*versus))
                  + " (one ensemble of each, so no verdict by the claims' rule of three seeds)."]
    return lines + [""]


def paired_cell(diff: float, p: float) -> str:
    """A - B with its paired bootstrap p: `+0.120 (p = 0.0312)`, or `p < 0.0001` where no resample reversed it."""
    return f"{diff:+.3f} ({f'p = {p:.3g}' if p > 0 else f'p < {1 / RESAMPLES:g}'})"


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


def _crowd_tables(data: dict[str, dict[int, list[SeedResult]]]) -> list[str]:
    """Success and frequency in danger of every measured method at each crowd size."""
    from aemcarl.benchmark.report import label

    lines = []
    for metric, (name, higher) in METRICS.items():
        lines += [f"{name.capitalize()} ({'higher' if higher else 'lower'} is better):", "",
                  "| method | seeds | " + " | ".join(f"{h} humans" for h in CROWDS) + " |",
                  "|---|---:|" + "---|" * len(CROWDS)]
        for method, crowds in data.items():
            seeds = max(len(v) for v in crowds.values())
            lines.append(f"| {label(method)} | {seeds} | "
                         + " | ".join(_rate_cell(crowds.get(h, []), metric) for h in CROWDS) + " |")
        lines.append("")
    return lines


def _ablation_table(data: dict[str, dict[int, list[SeedResult]]],
                    usage: dict[str, dict[int, list[SeedResult]]]) -> list[str]:
    """AEMCARL against its ablations: success, danger and the GRU steps its tokens took, per crowd size."""
    from aemcarl.benchmark.report import label

    lines = ["| variant | humans | seeds | success | frequency in danger | GRU steps 1 / 2 / 3 (share of tokens) |",
             "|---|---:|---:|---|---|---|"]
    for method in ("aemcarl", *ABLATIONS):
        for humans in CROWDS:
            seeds = data.get(method, {}).get(humans, [])
            if not seeds:
                continue
            shares = [s.gru_usage for s in usage.get(method, {}).get(humans, []) if s.gru_usage]
            steps = " / ".join(f"{np.mean([u.get(k, 0.0) for u in shares]):.2f}" for k in "123") if shares else "-"
            lines.append(f"| {label(method)} | {humans} | {len(seeds)} | {_rate_cell(seeds)} | "
                         f"{_rate_cell(seeds, 'danger_frequency')} | {steps} |")
    return lines + [""] + _one_step_note(usage)


def _one_step_note(usage: dict[str, dict[int, list[SeedResult]]]) -> list[str]:
    """Why the adaptive models' tokens never stop after one step, where every recording says so."""
    from aemcarl.models.aemcarl import AdaptiveHalting

    shares = [s.gru_usage.get("1", 0.0) for method in ADAPTIVE for seeds in usage.get(method, {}).values()
              for s in seeds if s.gru_usage]
    if not shares or max(shares) > 0:
        return []
    threshold = 1 - AdaptiveHalting().epsilon
    return [f"No token of an adaptive model ({', '.join(ADAPTIVE)}) halts after one GRU step in any of their "
            f"{len(shares)} recordings: halting there needs the first halting probability alone to reach 1 - eps "
            f"= {threshold:.2f}, and the paper's rule has no ponder cost that would pay for stopping early, so "
            "the halting unit only chooses between two and three steps.", ""]


def budget_table(data: dict[str, dict[int, list[SeedResult]]]) -> list[str]:
    """The paper's budget against SARL at the same budget and against the default budget: paired, per crowd size.

    A row per pair of `BUDGET_PAIRS` with both methods measured; a cell is A - B (seed means) with its paired
    bootstrap p, for success and for the frequency in danger.
    """
    lines = []
    for metric, (name, _) in METRICS.items():
        rows = []
        for a, b in BUDGET_PAIRS:
            cells = []
            for humans in CROWDS:
                mine, theirs = data.get(a, {}).get(humans, []), data.get(b, {}).get(humans, [])
                paired = seed_mean_difference(mine, theirs, metric) if mine and theirs else None
                if paired is None:
                    cells.append("-")
                    continue
                cells.append(paired_cell(*paired))
            if any(cell != "-" for cell in cells):
                rows.append(f"| {a} - {b} | " + " | ".join(cells) + " |")
        if rows:
            lines += [f"| {name}: A - B | " + " | ".join(f"{h} humans" for h in CROWDS) + " |",
                      "|---|" + "---|" * len(CROWDS), *rows, ""]
    return lines


DENSE = (15, 20)
"""The crowd sizes the budget is chosen on: where the methods differ and the paper's claims are made."""


def chosen_budget(data: dict[str, dict[int, list[SeedResult]]]) -> str | None:
    """The budget the test cases justify, as a sentence; None until each full-budget run and its default are measured.

    The paper's budget is chosen where it beats the default budget's seeds at every dense crowd size for every
    method (paired, p < ALPHA), the default where it loses everywhere alike, and neither is chosen otherwise.
    """
    verdicts, cells = [], []
    for full, default in ((a, b) for a, b in BUDGET_PAIRS if a in FULL_BUDGET and b not in FULL_BUDGET):
        for humans in DENSE:
            mine, theirs = data.get(full, {}).get(humans, []), data.get(default, {}).get(humans, [])
            paired = seed_mean_difference(mine, theirs) if mine and theirs else None
            if paired is None:
                return None
            diff, p = paired
            verdicts.append("longer" if diff > 0 and p < ALPHA else "shorter" if diff < 0 and p < ALPHA else "tie")
            cells.append(f"{full} - {default} {diff:+.3f} at {humans}")
    measured, dense = "; ".join(cells), " and ".join(map(str, DENSE))
    if set(verdicts) == {"shorter"}:
        return (f"**The budget chosen: the default (30,000 gradient steps).** At {dense} humans "
                f"the paper's budget is below the default budget's seeds for both methods ({measured} humans; each p < "
                f"{ALPHA}, paired), so the three-seed comparison of AEMCARL and SARL is `aemcarl@0-2` against "
                "`sarl_paper@0-2` (the claims above) and the ablations' seeds are trained at the default budget too")
    if set(verdicts) == {"longer"}:
        return (f"**The budget chosen: the paper's.** At {dense} humans it beats the default "
                f"budget's seeds for both methods ({measured} humans; each p < {ALPHA}, paired): three seeds of each "
                "at `--schedule aemcarl_paper` are what the claims need")
    return (f"**No budget is chosen by these runs**: the paper's budget against the default one is mixed or within "
            f"the noise at {dense} humans ({measured} humans)")


def plot_crowds(data: dict[str, dict[int, list[SeedResult]]], methods: tuple[str, ...], path: Path) -> Path:
    """Success and frequency in danger against crowd size, a line per method (seed mean, +- std as bars)."""
    import matplotlib.pyplot as plt

    from aemcarl.benchmark.report import label, line_style
    from aemcarl.envs.render import save_figure  # importing it selects the headless Agg backend

    methods = tuple(m for m in methods if m in data)
    fig, axes = plt.subplots(1, len(METRICS), figsize=(13, 4.4), dpi=100, squeeze=False)
    try:
        for ax, (metric, (name, _)) in zip(axes[0], METRICS.items(), strict=True):
            for method in methods:
                crowds = [h for h in CROWDS if seed_rates(data[method].get(h, []), metric)]
                rates = [seed_rates(data[method][h], metric) for h in crowds]
                spread = [np.std(r, ddof=1) if len(r) > 1 else 0.0 for r in rates]
                ax.errorbar(crowds, [np.mean(r) for r in rates], yerr=spread, capsize=3, label=label(method),
                            **line_style(method, methods))
            ax.set_xlabel("number of humans")
            ax.set_ylabel(name)
            ax.set_xticks(CROWDS)
            ax.grid(alpha=0.3)
            if metric == "success_rate":
                ax.set_ylim(-0.02, 1.02)
        axes[0][-1].legend(fontsize=8, loc="center left", bbox_to_anchor=(1.02, 0.5))  # outside the data
        save_figure(fig, path)
    finally:
        plt.close(fig)
    return path


ADAPTIVE = ("aemcarl", "aemcarl_vanilla")
"""The variants that halt adaptively (the fixed-depth ablations take the same steps for every token)."""


def _gru_usage_rows(usage: dict[str, dict[int, list[SeedResult]]]) -> list[dict]:
    """AEMCARL's and the vanilla reward's seed-mean GRU usage per crowd size, as `plot_gru_usage` reads them."""
    rows = []
    for method in ADAPTIVE:
        for humans, seeds in sorted(usage.get(method, {}).items()):
            shares = [s.gru_usage for s in seeds if s.gru_usage]
            if shares:
                rows.append({"policy": method, "humans": humans, "visible": False,
                             "gru_usage": {k: float(np.mean([u.get(k, 0.0) for u in shares])) for k in "123"}})
    return rows


REWARD_STUDY = ("The success at 20 humans is basically proportional to the adaptive reward's look-ahead times "
                "(dt_agent, dt_obstacle) and its scale beta (models trained 2,000 episodes)")
"""The paper's reward-parameter study (its evaluation figure, panel a), which needs one training per value."""
REWARD_PARAMETERS = ("dt_agent", "dt_obstacle", "beta", "sigma_xy", "sigma_theta")
"""The adaptive reward's parameters the study varies (`aemcarl train --dt-agent ...`), the first three claimed
proportional to success, the sigmas not monotonous."""
PROPORTIONAL = REWARD_PARAMETERS[:3]
STUDY_HUMANS = 20


def _study_runs(path: Path) -> list[Path]:
    """The training run in `path`, or each seed's run (seedN/) of a `--out` folder."""
    if (path / "config.json").is_file():
        return [path]
    seeds = sorted(run for run in path.glob("seed*") if (run / "config.json").is_file())
    if not seeds:
        raise ConfigError(f"--study {str(path)!r}: no training run there (no config.json, nor seedN/config.json)")
    return seeds


def study_points(paths: list[Path]) -> tuple[dict[tuple[str, float], dict[int, SeedResult]], list[str]]:
    """Each (parameter, value) of a reward study with its seeds' recorded evaluation at 20 humans, and what is missing.

    A point is its seeds' results by training seed (in seed order), so two values compare seed by seed too.

    A run changes one parameter of the adaptive reward from its default, or none: a run at the defaults is a
    point of every parameter (at its default value). Its evaluation is `aemcarl evaluate --checkpoint
    RUN/best.pt --preset paper --humans 20 --cases 100 --record`, kept in RUN/best.json.
    """
    from aemcarl.sim.config import RewardConfig

    defaults = RewardConfig()
    points: dict[tuple[str, float], dict[int, SeedResult]] = defaultdict(dict)
    missing = []
    for run in (r for path in paths for r in _study_runs(Path(path))):
        train = json.loads((run / "config.json").read_text())["train"]
        reward = train.get("sim_overrides", {}).get("reward", {})
        changed = [k for k in REWARD_PARAMETERS if k in reward and reward[k] != getattr(defaults, k)]
        if train["policy"] != "aemcarl" or reward.get("kind", "adaptive") != "adaptive" or len(changed) > 1:
            raise ConfigError(f"--study {str(run)!r}: a study run is AEMCARL with its adaptive reward and at most one "
                              f"of {', '.join(REWARD_PARAMETERS)} changed, got policy {train['policy']!r}, "
                              f"reward {reward}")
        manifest = run / "best.json"
        recorded = (json.loads(manifest.read_text()).get("test_metrics_by_humans") or {}).get(str(STUDY_HUMANS)) \
            if manifest.is_file() else None
        if recorded is None:
            missing.append(f"{run} has no evaluation at {STUDY_HUMANS} humans (`aemcarl evaluate --checkpoint "
                           f"{run}/best.pt --preset paper --humans {STUDY_HUMANS} --cases 100 --record`)")
            continue
        seed, result = int(train["seed"]), SeedResult.from_recorded(recorded)
        keys = [(k, float(reward.get(k, getattr(defaults, k)))) for k in changed or REWARD_PARAMETERS]
        if seed in points[keys[0]]:
            raise ConfigError(f"--study {str(run)!r}: seed {seed} of this point is given twice")
        for key in keys:
            points[key][seed] = result
    return {point: dict(sorted(seeds.items())) for point, seeds in points.items()}, missing


def study_verdict(points: dict[tuple[str, float], dict[int, SeedResult]],
                  missing: list[str]) -> tuple[str, list[str]]:
    """The claim's verdict: success at the largest value of each proportional parameter against its smallest.

    A difference counts (for the claim or against it) where it is significant over the cases (paired bootstrap,
    p < `ALPHA`) and every seed trained at both values differs the same way: the bootstrap resamples cases, not
    trainings, and one seed of a 2,000-episode training can swing success at 20 humans by 0.3.
    """
    evidence, gaps, holds, fails = [], list(missing), True, False
    for parameter in PROPORTIONAL:
        values = sorted(v for p, v in points if p == parameter)
        if len(values) < 2:
            gaps.append(f"{parameter} has {len(values)} value{'s' if len(values) != 1 else ''} trained (2 or more)")
            continue
        low_seeds, high_seeds = points[(parameter, values[0])], points[(parameter, values[-1])]
        low, high = list(low_seeds.values()), list(high_seeds.values())
        settles = min(len(low), len(high)) >= SEEDS_WANTED
        if not settles:
            gaps.append(f"{parameter} {values[0]:g} and {values[-1]:g} have {len(low)} and {len(high)} of "
                        f"{SEEDS_WANTED} seeds")
        paired = seed_mean_difference(high, low)
        if paired is None:
            gaps.append(f"{parameter}: no shared per-case outcomes at {values[0]:g} and {values[-1]:g}")
            continue
        diff, p = paired
        # the bootstrap resamples cases, not trainings: the same seed at both values shows the trainings' spread
        each = {s: seed_difference([high_seeds[s]], [low_seeds[s]]) for s in sorted(high_seeds.keys() & low_seeds)}
        evidence.append(f"{parameter} {values[-1]:g} - {values[0]:g}: {diff:+.3f} (paired, p = {p:.3g}); seed by "
                        "seed " + ", ".join(f"{s}: " + ("-" if d is None else f"{d:+.3f}") for s, d in each.items()))
        agree = all(d is not None and d * diff > 0 for d in each.values())
        holds &= diff > 0 and p < ALPHA and agree
        fails |= settles and diff < 0 and p < ALPHA and agree
    if fails:
        return "not reproduced", evidence + [f"also: {g}" for g in gaps]
    if gaps:
        return "not testable here yet", evidence + [f"why: {g}" for g in gaps]
    return ("reproduced" if holds else "not shown (within the noise)"), evidence


def _study_section(paths: list[Path]) -> list[str]:
    """The reward-parameter claim with its table: success at 20 humans per parameter value, seeds pooled."""
    claim = f"**\"{REWARD_STUDY}.\"** Verdict: "
    if not paths:
        return [claim + "**not testable here yet**.", "",
                "- why: no models trained over the reward's parameters (`--study RUN...`). The study is one AEMCARL "
                "training of 2,000 episodes per value and seed (AEMCARL's seeds' command at 2,000 episodes: `aemcarl "
                "train --policy aemcarl --preset paper --seeds S --out runs/reward_study/NAME --il-epochs 10 "
                "--episodes 2000 --train-batches 10 --val-interval 1000 --validation crowds --val-cases 50 "
                "--test-cases 0 --dt-agent T`, likewise `--dt-obstacle`, `--beta`, `--sigma-xy`, `--sigma-theta`; "
                "a run at the defaults is every parameter's default point), each evaluated on 100 "
                f"test cases at {STUDY_HUMANS} humans (`aemcarl evaluate --checkpoint RUN/best.pt --preset paper "
                f"--humans {STUDY_HUMANS} --cases 100 --record`)."]
    points, missing = study_points(paths)
    result, evidence = study_verdict(points, missing)
    lines = [claim + f"**{result}**.", "", f"| parameter | value | seeds | success at {STUDY_HUMANS} humans |",
             "|---|---:|---:|---|"]
    order = sorted(points, key=lambda point: (REWARD_PARAMETERS.index(point[0]), point[1]))
    lines += [f"| {parameter} | {value:g} | {len(points[(parameter, value)])} | "
              f"{_rate_cell(list(points[(parameter, value)].values()))} |" for parameter, value in order]
    trained = [f"`{command}`" for command in study_commands(paths)]
    return (lines + ["", "A value's difference counts where it is significant over the 100 paired cases (p < "
                         f"{ALPHA}) and each seed trained at both values differs the same way (the bootstrap resamples "
                         "cases, not trainings).", "",
                         f"Trained by {' and '.join(trained)}, each run with its seed, its folder and at most one "
                         "parameter's flag (`--dt-agent`, `--dt-obstacle`, `--beta`, `--sigma-xy`, `--sigma-theta`); "
                         "evaluated by `aemcarl evaluate --checkpoint RUN/best.pt --preset paper --humans "
                         f"{STUDY_HUMANS} --cases 100 --record`.", ""] + [f"- {e}" for e in evidence])


STUDY_FLAGS = re.compile(r" --(?:seeds|seed|out|dt-agent|dt-obstacle|beta|sigma-xy|sigma-theta) \S+| --resume")
"""What a study run's command may vary: its seed, its folder, the one parameter studied, and resuming."""


def study_commands(paths: list[Path]) -> list[str]:
    """The commands that trained a study's runs (config.json), without what each run varies (`STUDY_FLAGS`)."""
    commands = (json.loads((run / "config.json").read_text()).get("command", "")
                for path in paths for run in _study_runs(Path(path)))
    return list(dict.fromkeys(STUDY_FLAGS.sub("", command) for command in commands))


CURVE_METHODS = ("aemcarl", "sarl_paper", *FULL_BUDGET)
"""The shipped methods whose seeds' learning curves the page always draws (more with `--runs`)."""


def shipped_curves(checkpoints: Path | None = None) -> list[Path]:
    """The manifests of every shipped seed of `CURVE_METHODS`: their validations are their learning curves."""
    from aemcarl.policies.loading import shipped_root

    root = Path(checkpoints) if checkpoints else shipped_root()
    return [m for name in CURVE_METHODS for m in sorted((root / name / "seeds").glob(f"{name}@*.json"))]


def reproduction_page(results: Path | None, runs: list[Path], figures: Path | None, command: str,
                      study: list[Path] = (), planner_cases: int | None = None) -> str:
    """The Markdown page, from a results folder, or (None) from the shipped checkpoints' recorded rates.

    With `figures` (a folder), the page's pictures are drawn there: success and danger against crowd size,
    the GRU usage, and the learning curves of the shipped seeds and of `runs` (training runs, or manifests).
    `study`: the training runs of the reward-parameter study. Without a results folder the model-free
    `PLANNERS` are played on the spot (`planner_rates`; `planner_cases` of the suite's cases, all by default).
    """
    from aemcarl.benchmark.report import label, plot_gru_usage

    runs = list(dict.fromkeys(Path(r).resolve() for r in (*shipped_curves(), *runs)))
    recorded = recorded_rates()
    if results is None:
        data = {**recorded, **planner_rates(planner_cases)}
        source = ("the shipped checkpoints' recorded test metrics (`test_metrics_by_humans`: `aemcarl evaluate "
                  "--cases 500 --record` per crowd size; paired where a recording kept its per-case outcomes, "
                  "unpaired where it predates them; ORCA played when the page is written, 500 cases per crowd size; "
                  "`aemcarl benchmark --suite reproduction` then `--results results/reproduction` pairs every "
                  "cell)")
    else:
        data = method_cases(results)
        suite = played_suite(results)
        source = f"`{results}` ({suite.get('description', 'a results folder')})"
    lines = ["# The paper's claims, answered with seeds", "",
             f"Written by `{command}` from {source} and "
             "the learning curves of the training runs it was given. Paper preset (0.2 s steps, 20 s limit, "
             "collision first), invisible robot, ORCA humans, the same 500 seeded test cases for every policy. "
             "Every checkpoint here was trained at the default budget (30,000 gradient steps; the paper's is "
             "about 1,000,000) unless its learning curve below says otherwise.",
             "", "## Table II: five humans", "",
             "Measured: the seed means of success, collision and the navigation time of the successes; then "
             "success over the seeds (mean +- std, each seed).", "",
             "| method | paper: success / collision / time (s) | measured: success / collision / time (s) | "
             "measured success over seeds |", "|---|---|---|---|"]
    for name, (success, collision, seconds) in PAPER_TABLE_II.items():
        seeds = data.get(name, {}).get(5, [])
        lines.append(f"| {label(name)} | {success:.2f} / {collision:.2f} / {seconds:.2f} | {_table_two_cell(seeds)} | "
                     f"{_rate_cell(seeds)} |")
    lines += ["", "## Success and frequency in danger against crowd size", "",
              "The paper draws both for its baselines and AEMCARL (its evaluation figure, panels b and c) without "
              "printing their values; its text gives AEMCARL at least 0.74 at 20 humans and the lowest frequency "
              "in danger. Frequency in danger: the steps closer than 0.2 m to a human over all steps. Each cell: "
              "the seed mean +- std over seeds (each seed).", ""]
    lines += _crowd_tables(data)
    if results is None and (left_out := off_protocol_notes()):
        lines += ["Left out, recorded under another protocol than the paper's (the reproduction suite plays them "
                  "on it): " + "; ".join(left_out) + ".", ""]
    if figures is not None:
        plot_crowds(data, ("aemcarl", *BASELINES, "orca"), figures / "reproduction_crowds.png")
        lines += ["![success and frequency in danger against crowd size](figures/reproduction_crowds.png)", ""]
    lines += ["## The claims", "",
              "Each claim's table: the method's success (seed mean +- std, each seed) beside the paper's figure, or "
              "A - B, the difference of the two methods' seed means, with the paired bootstrap p over the cases "
              f"they share (unpaired where only recorded rates exist). A claim of superiority holds where every "
              f"difference is in its favour (higher success, lower danger) at p < {ALPHA}; it is not reproduced "
              "where a target is missed or a difference goes against it at that level, against a method measured with "
              f"its {SEEDS_WANTED} seeds (one seed's luck settles nothing, either way).", ""]
    for claim in CLAIMS:
        result, findings, gaps, split = verdict(claim, data)
        lines += [f"**\"{claim.quote}.\"** Verdict: **{result}**.", ""] + _findings_table(claim, findings)
        notes = [f"where: {split}"] * bool(split and result in ("not reproduced", "not shown (within the noise)"))
        notes += [f"{'also' if result == 'not reproduced' else 'why'}: {why}" for why in gaps]
        lines += [f"- {note}" for note in notes] + [""] * bool(notes)
    lines += _study_section(list(study)) + ["",
              "## The ablations: adaptive depth and the adaptive reward", "",
              "AEMCARL (adaptive halting of its hierarchical GRU, the collision-probability reward) against the "
              "same network with 1, 2 or 3 GRU steps for every token, and against the vanilla (CrowdNav) reward: "
              "the same command, preset and schedule. The GRU steps are the shares of tokens that halted after 1, "
              "2 or 3 steps in the recorded test episodes (`aemcarl evaluate --record`; the seed mean), the "
              "paper's GRU-usage histogram.", ""]
    lines += _ablation_table(data, recorded)
    if figures is not None:
        plot_crowds(data, ("aemcarl", *ABLATIONS), figures / "reproduction_ablations.png")
        lines += ["![the ablations: success and frequency in danger against crowd size]"
                  "(figures/reproduction_ablations.png)", ""]
        if plot_gru_usage(_gru_usage_rows(recorded), figures / "reproduction_gru_usage.png"):
            lines += ["![GRU steps per token against crowd size](figures/reproduction_gru_usage.png)", ""]
    lines += _ensemble_section(data)
    lines.pop()  # the blank line after the section's last block
    if runs:
        from aemcarl.benchmark.curves import budget_decision, curve_trend, plot_curves, summarize_curves

        lines += ["", "## Learning curves", "", "Validation success (50 cases per crowd size) against gradient steps "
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
        measured = budget_table(data)
        if measured:
            lines += ["", "The paper's budget on the 500 test cases, paired case by case: AEMCARL against SARL at "
                      "the same (paper's) budget, and each against its default budget's seeds (A - B of the seed "
                      "means, paired bootstrap p; the paper's budget is one seed each).", "", *measured[:-1]]
            chosen = chosen_budget(data)
            lines += ["", f"{chosen}."] if chosen else []
        if figures is not None:
            plot_curves(runs, figures / "learning_curves.png")
            lines += ["", "![learning curves](figures/learning_curves.png)"]
    return "\n".join(lines) + "\n"
