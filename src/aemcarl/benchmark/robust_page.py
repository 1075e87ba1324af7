"""The robust suites' sections of docs/results.md (`aemcarl report robust`, `aemcarl report robust-targets`).

`robust`: success per crowd size, scenario and human model of the `robust` and `robust_mix` suites, and the
replay of each recording; a cell both suites play (circle crossing, 20 ORCA humans) is the same seeded
episodes and shown once; the failure figures (`[render] failures`) are copied beside the page.
`robust-targets`: `aemcarl_robust`'s seeds against their targets, on the circle from the seeds' manifests
(`aemcarl evaluate --policy aemcarl_robust@SEED --preset paper --humans N --cases 500 --record`, N = 5 to
30), and on each recording from a folder of
`aemcarl evaluate --policy aemcarl_robust --seeds all --preset paper --scenario replay --recording REC
--cases 200 --out DIR/aemcarl_robust-REC.json` results (the same with `sarl_robust`, and `orca` without
`--seeds`).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np

from aemcarl.benchmark.compare import paired_success_difference
from aemcarl.benchmark.report import label
from aemcarl.errors import ConfigError
from aemcarl.io import rewrite_section
from aemcarl.policies.loading import shipped_checkpoint

BEGIN, END = "<!-- robust table: aemcarl report robust -->", "<!-- end robust table -->"
TARGETS_BEGIN = "<!-- robust targets table: aemcarl report robust-targets -->"
TARGETS_END = "<!-- end robust targets table -->"

FIGURES = Path("figures") / "robust" / "failures"
SECTION_INTRO = """## Robust crowds

Dense, mixed and recorded crowds: the crowd-size sweep on the circle and the replay of each shipped
recording (`aemcarl benchmark --suite robust --out results/robust --workers 2`), and the kinds of crowd
at 20 humans, circle and square crossing and the lively crowd, each with ORCA and social-force humans
(`aemcarl benchmark --suite robust_mix --out results/robust_mix --workers 2`); then `aemcarl report
robust --results results/robust results/robust_mix`. 100 test cases per cell, the same seeded cases for every policy,
invisible robot, paper preset. Above 20 humans the circle widens by its documented rule and the time
limit with it (30 humans: 7.5 m, 37.5 s; CrowdNav's cases are unchanged up to 20). Each cell gives
success, then collision and the share of episodes in which the robot froze (no progress for more than
5 s) in brackets. The 500-case circle-crossing figures of the learned policies are on
[checkpoints](checkpoints.md).

"""


def _cell(row: dict) -> str:
    return f"{row['success_rate']:.2f} ({row['collision_rate']:.2f}, {row.get('freezing_rate', float('nan')):.2f})"


def _setting(row: dict) -> tuple[str, str | None]:
    """A cell's scenario and human model (its crowd size aside)."""
    return row["scenario"], row.get("human_policy")


def section(summary: dict) -> str:
    """Markdown tables of a robust-suite summary: one per scenario and human model, then the replays."""
    rows = summary["cells"]
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    lines: list[str] = []
    crowds = [r for r in rows if r["recording"] is None]
    groups = list(dict.fromkeys(_setting(r) for r in crowds))
    sweeps = [g for g in groups if len({r["humans"] for r in crowds if _setting(r) == g}) > 1]
    kinds = [g for g in groups if g not in sweeps]  # settings played at one crowd size: one table, a column each
    kind_lines: list[str] = []
    if kinds:
        by = {(r["policy"], r["scenario"], r.get("human_policy")): r for r in crowds}
        sizes = sorted({r["humans"] for r in crowds if _setting(r) in kinds})
        kind_lines += [f"### kinds of crowd, {' / '.join(map(str, sizes))} humans", "",
                       "| policy | " + " | ".join(f"{scenario}, {model or 'preset'}" for scenario, model in kinds)
                       + " |", "|---" * (len(kinds) + 1) + "|"]
        kind_lines += [f"| {label(p)} | " + " | ".join(_cell(by[(p, *g)]) if (p, *g) in by else "-" for g in kinds)
                       + " |" for p in policies]
        kind_lines.append("")
    for scenario, human_policy in sweeps:
        group = [r for r in crowds if _setting(r) == (scenario, human_policy)]
        sizes = sorted({r["humans"] for r in group})
        by = {(r["policy"], r["humans"]): r for r in group}
        lines += [f"### {scenario}, {human_policy or 'preset'} humans", "",
                  "| policy | " + " | ".join(f"{h} humans" for h in sizes) + " |", "|---" * (len(sizes) + 1) + "|"]
        lines += [f"| {label(p)} | " + " | ".join(_cell(by[(p, h)]) if (p, h) in by else "-" for h in sizes) + " |"
                  for p in policies]
        lines.append("")
    lines += kind_lines
    replays = [r for r in rows if r["recording"] is not None]
    if replays:
        recordings = list(dict.fromkeys(r["recording"] for r in replays))
        by = {(r["policy"], r["recording"]): r for r in replays}
        lines += ["### replay of the recorded pedestrians", "",
                  "| policy | " + " | ".join(recordings) + " |", "|---" * (len(recordings) + 1) + "|"]
        lines += [f"| {label(p)} | " + " | ".join(_cell(by[(p, rec)]) if (p, rec) in by else "-" for rec in recordings)
                  + " |" for p in policies]
        lines.append("")
    return "\n".join(lines)


def merged(summaries: list[dict]) -> dict:
    """One summary of several suites' cells; a cell two suites share (the same seeded episodes) kept once."""
    cells: dict[tuple, dict] = {}
    for summary in summaries:
        for row in summary["cells"]:
            key = (row["policy"], row["scenario"], row["recording"], row["humans"], row.get("human_policy"))
            cells.setdefault(key, row)
    return {"cells": list(cells.values())}


def failure_links(figures: list[Path]) -> str:
    """Links to the copied failure figures, one line per cell."""
    if not figures:
        return ""
    return "Failed episodes, drawn (each policy's first failure at 30 humans and on each recording):\n\n" + \
        "\n".join(f"- [{figure.stem}]({(FIGURES / figure.name).as_posix()})" for figure in figures) + "\n"



SEEDS = (0, 1, 2)
CROWDS = ("5", "10", "15", "20", "30")
SUCCESS_TARGETS = {"5": 0.99, "10": 0.98, "15": 0.95, "20": 0.93, "30": 0.90}
COLLISION_TARGETS = {"5": 0.02, "10": 0.02}
RECORDINGS = ("eth_univ", "ucy_zara01")
REPLAY_TARGET = 0.95
TARGETS_INTRO = """## Robust crowds: aemcarl_robust against its targets

`aemcarl_robust` is AEMCARL fine-tuned on crowds of 5-20 humans per episode (three training seeds,
`NAME@SEED`; the default is seed 1, the best `crowds` validation). Circle crossing, paper preset, invisible
robot, 500 test cases (`aemcarl evaluate --policy aemcarl_robust@SEED --preset paper --humans N --cases 500
--record`; at 30 humans the circle widens to 7.5 m and the time limit to 37.5 s by the documented rule).
Replay: 200 test crossings of each shipped recording (`aemcarl evaluate --policy aemcarl_robust --seeds all
--preset paper --scenario replay --recording REC --cases 200`, `sarl_robust` the same way, ORCA without
`--seeds`). `sarl_robust` is SARL fine-tuned by the same command (its seeds from `sarl_paper@SEED`, seed 0
from the default `sarl`); its circle rows come from its seeds' manifests. Regenerate with `aemcarl report
robust-targets --results runs/replay`. Each gap is the three-seed mean's distance to the target; "-" is a cell
not measured yet.

"""


def _manifest(name: str) -> dict:
    return json.loads(shipped_checkpoint(name).with_suffix(".json").read_text())


def _seed_metrics(name: str = "aemcarl_robust") -> dict[int, dict[str, dict]]:
    """Per seed, per crowd size: the recorded 500-case test metrics; a seed not shipped yet has no entry."""
    out = {}
    for seed in SEEDS:
        try:
            out[seed] = dict(_manifest(f"{name}@{seed}").get("test_metrics_by_humans", {}))
        except FileNotFoundError:
            out[seed] = {}
    return out


def _spread(values: list[float]) -> str:
    if not values:
        return "-"
    if len(values) == 1:
        return f"{values[0]:.3f} (1 seed)"
    return f"{np.mean(values):.3f} +- {np.std(values, ddof=1):.3f}"


def circle_table() -> str:
    """Success (and collision at 5 / 10 humans) per seed and crowd size, the mean, the target and the shortfall."""
    metrics = _seed_metrics()
    crowds = [c for c in CROWDS if any(c in metrics[s] for s in SEEDS)]
    lines = ["| aemcarl_robust, circle crossing | " + " | ".join(f"{c} humans" for c in crowds) + " |",
             "|---" * (len(crowds) + 1) + "|"]
    lines += _metric_rows(metrics, crowds, "success_rate", SUCCESS_TARGETS, "success")
    lines += _metric_rows(metrics, crowds, "collision_rate", COLLISION_TARGETS, "collision")
    lines += _baseline_rows(metrics, _seed_metrics("sarl_robust"), crowds, "sarl_robust")
    return "\n".join(lines)


def _baseline_rows(metrics: dict, baseline: dict, crowds: list[str], name: str) -> list[str]:
    """A baseline's success per seed and its mean, and aemcarl_robust's seed mean minus the baseline's."""
    ours = {c: [metrics[s][c]["success_rate"] for s in SEEDS if c in metrics[s]] for c in crowds}
    theirs = {c: [baseline[s][c]["success_rate"] for s in SEEDS if c in baseline[s]] for c in crowds}
    if not any(theirs.values()):
        return []

    def row(title: str, text) -> str:
        return f"| {title} | " + " | ".join(text(c) for c in crowds) + " |"

    rows = [row(f"{name} success, seed {seed}", lambda c, seed=seed: f"{baseline[seed][c]['success_rate']:.3f}"
                if c in baseline[seed] else "-") for seed in SEEDS]
    return rows + [
        row(f"**{name} success, mean +- std**", lambda c: f"**{_spread(theirs[c])}**"),
        row(f"aemcarl_robust mean - {name} mean", lambda c: f"{np.mean(ours[c]) - np.mean(theirs[c]):+.3f}"
            if ours[c] and theirs[c] else "-"),
    ]


def _metric_rows(metrics: dict, crowds: list[str], key: str, targets: dict, name: str) -> list[str]:
    """Each seed, the mean +- std, the target and the gap, for the crowd sizes `targets` names."""
    values = {c: [metrics[s][c][key] for s in SEEDS if c in metrics[s]] for c in crowds}
    sign = 1 if key == "success_rate" else -1

    def row(title: str, text) -> str:
        return f"| {title} | " + " | ".join(text(c) if c in targets else "" for c in crowds) + " |"

    rows = [row(f"{name}, seed {seed}", lambda c, seed=seed: f"{metrics[seed][c][key]:.3f}" if c in metrics[seed]
                else "-") for seed in SEEDS]
    return rows + [
        row(f"**{name}, mean +- std**", lambda c: f"**{_spread(values[c])}**"),
        row(f"{name} target", lambda c: f"{'>=' if sign > 0 else '<='} {targets[c]:.2f}"),
        row(f"{name}: mean {'short by' if sign > 0 else 'over by'}",
            lambda c: _shortfall(sign * (targets[c] - np.mean(values[c]))) if values[c] else "-"),
    ]


def _shortfall(gap: float) -> str:
    return "met" if gap <= 0 else f"{gap:.3f}"


def _load(folder: Path, name: str) -> dict | None:
    path = folder / f"{name}.json"
    return json.loads(path.read_text()) if path.is_file() else None


def replay_table(folder: Path) -> str:
    """Success on each recording: aemcarl_robust's seeds, their mean, ORCA, sarl_robust, the target, the gaps."""
    lines = ["| replay (200 test crossings) | " + " | ".join(f"seed {s}" for s in SEEDS) +
             " | **mean +- std** | ORCA | sarl_robust | target | mean short by | mean - ORCA |"
             " each seed - ORCA, paired (McNemar p) |",
             "|---" * 11 + "|"]
    for rec in RECORDINGS:
        robust, orca, sarl = (_load(folder, f"{name}-{rec}") for name in ("aemcarl_robust", "orca", "sarl_robust"))
        if robust is None:
            lines.append(f"| {rec} | " + " | ".join("-" for _ in range(10)) + " |")
            continue
        seeds = [robust["seeds"][str(s)]["success_rate"] for s in SEEDS if str(s) in robust["seeds"]]
        mean = float(np.mean(seeds))
        lines.append(f"| {rec} | " + " | ".join(f"{v:.3f}" for v in seeds) + f" | **{_spread(seeds)}** | "
                     + (f"{orca['success_rate']:.3f}" if orca else "-") + " | "
                     + (_seed_spread(sarl) if sarl else "-") + f" | >= {REPLAY_TARGET:.2f} | "
                     + _shortfall(REPLAY_TARGET - mean) + " | "
                     + (f"{mean - orca['success_rate']:+.3f}" if orca else "-") + " | "
                     + (_paired_with(robust, orca) if orca else "-") + " |")
    return "\n".join(lines)


ENSEMBLES = ("aemcarl_robust", "sarl_robust")


def ensemble_replay_table(folder: Path) -> str:
    """`NAME@ensemble` on each recording against the seeds it plans with, paired on the same crossings.

    Read from `NAME@ensemble-REC.json` (`aemcarl evaluate --policy NAME@ensemble ... --out`) beside the seeds'
    `NAME-REC.json`; "" where no ensemble was played.
    """
    rows = []
    for name in ENSEMBLES:
        for rec in RECORDINGS:
            ensemble, seeds = _load(folder, f"{name}@ensemble-{rec}"), _load(folder, f"{name}-{rec}")
            if ensemble is None:
                continue
            cells = [f"{ensemble['success_rate']:.3f}", f"{ensemble['collision_rate']:.3f}", "-", "-"]
            if seeds is not None and "episodes" in seeds and "episodes" in ensemble:
                mine = _successes(ensemble["episodes"])
                rates = [seeds["seeds"][str(s)]["success_rate"] for s in SEEDS if str(s) in seeds["seeds"]]
                cells[2] = f"{ensemble['success_rate'] - float(np.mean(rates)):+.3f}"
                cells[3] = _each_seed_paired(seeds, mine, seed_first=False)
            rows.append(f"| {name}@ensemble | {rec} | " + " | ".join(cells) + " |")
    if not rows:
        return ""
    return "\n".join(["The seeds' ensemble (`NAME@ensemble`: one plan from the mean value of the three seeds) on the "
                      "same crossings (`aemcarl evaluate --policy NAME@ensemble --preset paper --scenario replay "
                      "--recording REC --cases 200`):", "",
                      "| ensemble | recording | success | collision | - the seeds' mean | - each seed, paired "
                      "(McNemar p) |", "|---|---|---|---|---|---|", *rows])


def _seed_spread(result: dict) -> str:
    """A result's success: over its seeds (mean +- std) when it played several (`--seeds all`)."""
    if "seeds" in result:
        return _spread([entry["success_rate"] for entry in result["seeds"].values()])
    return f"{result['success_rate']:.3f}"


def _successes(episodes: list[dict]) -> dict[int, bool]:
    return {e["case"]: e["outcome"] == "success" for e in episodes}


def _paired_with(robust: dict, orca: dict) -> str:
    """Each seed's success minus ORCA's on the same crossings, with the exact McNemar p."""
    if "episodes" not in robust or "episodes" not in orca:
        return "-"
    return _each_seed_paired(robust, _successes(orca["episodes"]))


def _each_seed_paired(seeded: dict, reference: dict[int, bool], seed_first: bool = True) -> str:
    """Each seed of a `--seeds all` result against one reference on the same cases: "diff (McNemar p)" per seed.

    `seed_first`: the difference is seed - reference, else reference - seed.
    """
    cells = []
    for seed in SEEDS:
        mine = _successes(seeded["episodes"].get(str(seed), []))
        paired = paired_success_difference(*((mine, reference) if seed_first else (reference, mine)))
        cells.append("-" if paired is None else f"{paired[0]:+.3f} ({paired[1]:.2g})")
    return " / ".join(cells)


def write_robust_section(page: Path, folders: list[Path]) -> Path:
    """The robust suites' section of `page` from their results folders, the failure figures copied beside it."""
    for folder in folders:
        if not (folder / "summary.json").is_file():
            raise ConfigError(f"report robust: {str(folder)!r} holds no summary.json: run `aemcarl benchmark --suite "
                              f"{folder.name} --out {folder}` first")
    body = section(merged([json.loads((folder / "summary.json").read_text()) for folder in folders]))
    failures = sorted(figure for folder in folders for figure in (folder / "failures").glob("*.png"))
    target = page.parent / FIGURES
    shutil.rmtree(target, ignore_errors=True)
    target.mkdir(parents=True)
    for figure in failures:
        shutil.copy2(figure, target / figure.name)
    rewrite_section(page, BEGIN, END, SECTION_INTRO + body + "\n" + failure_links(failures))
    return page


def write_targets_section(page: Path, replays: Path) -> Path:
    """aemcarl_robust's targets section of `page`: the circle from the manifests, the replays from `replays`."""
    if not replays.is_dir():  # not an empty table over the measured one
        raise ConfigError(f"report robust-targets: no folder {str(replays)!r} of the replays' `aemcarl evaluate "
                          "--out DIR/POLICY-RECORDING.json` results")
    rewrite_section(page, TARGETS_BEGIN, TARGETS_END,
                    TARGETS_INTRO + circle_table() + "\n\n" + replay_table(replays) + "\n"
                    + (f"\n{table}\n" if (table := ensemble_replay_table(replays)) else ""))
    return page
