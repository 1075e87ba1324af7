"""What a benchmark writes: summaries (CSV, JSON), Markdown tables in the paper's layout, figures, pages."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import re
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from aemcarl.benchmark.execute import EpisodeLog
from aemcarl.benchmark.suite import Cell, PolicyEntry, Suite
from aemcarl.evaluate.ceiling import cached_ceiling
from aemcarl.evaluate.metrics import summarize
from aemcarl.sim.config import OBSTACLE_SCENES

METRICS = ("success_rate", "collision_rate", "timeout_rate", "nav_time", "discounted_return", "danger_frequency",
           "min_separation", "path_length", "intrusion_share", "jerk", "freezing_rate", "frozen_timeout_rate",
           "near_time", "collision_at_fault")
"""Summary metrics, in table order (defined in aemcarl.evaluate.metrics and docs/metrics.md)."""

LABELS = {"orca": "ORCA", "rvo": "RVO", "linear": "Linear", "search_cv": "Search-CV", "ceiling": "Clairvoyant",
          "lm_sarl_linear": "LM-SARL-Linear",
          "rgl_linear": "RGL-Linear", "rgl_linear_world": "RGL-Linear (world frame)",
          "mp_rgl_onestep": "MP-RGL-Onestep", "mp_rgl_multistep": "MP-RGL-Multistep",
          "g_gcnrl": "G-GCNRL", "sodarl": "SODARL", "cadrl": "CADRL", "lstm_rl": "LSTM-RL", "sarl": "SARL",
          "lstm_rl_paper": "LSTM-RL (paper preset)", "sarl_paper": "SARL (paper preset)",
          "sarl_full": "SARL (paper budget)",
          "aemcarl_full": "AEMCARL (paper budget)",
          "lm_sarl": "LM-SARL", "aemcarl": "AEMCARL", "aemcarl_vanilla": "AEMCARL (vanilla reward)",
          "aemcarl_linear": "AEMCARL-Linear", "aemcarl_robust": "AEMCARL (robust)", "sarl_robust": "SARL (robust)",
          "aemcarl_mp": "AEMCARL-MP",
          "aemcarl_gru1": "AEMCARL (1 GRU step)", "aemcarl_gru2": "AEMCARL (2 GRU steps)",
          "aemcarl_gru3": "AEMCARL (3 GRU steps)"}

PAPER_TABLE = {
    # The AEMCARL paper, Table II (paper preset, 5 humans, invisible robot): success, collision, time, timeout.
    "orca": (0.43, 0.57, 10.93, 0.00, "AEMCARL paper, Table II"),
    "lm_sarl_linear": (0.90, 0.09, 11.15, 0.01, "AEMCARL paper, Table II"),
    "rgl_linear": (0.91, 0.01, 10.37, 0.08, "AEMCARL paper, Table II"),
    "mp_rgl_onestep": (0.92, 0.02, 10.44, 0.06, "AEMCARL paper, Table II"),
    "mp_rgl_multistep": (0.97, 0.01, 10.95, 0.02, "AEMCARL paper, Table II"),
    "aemcarl": (1.00, 0.00, 11.09, 0.00, "AEMCARL paper, Table II"),
    # The SARL paper (CrowdNav, dt 0.25 s, 25 s limit, ground-truth lookahead): success, collision only.
    "cadrl": (0.78, None, None, None, "CrowdNav (SARL) paper"),
    "lstm_rl": (0.95, None, None, None, "CrowdNav (SARL) paper"),
    "sarl": (0.99, 0.01, None, None, "CrowdNav (SARL) paper"),
    "lm_sarl": (1.00, None, None, None, "CrowdNav (SARL) paper"),
}
"""Published figures beside ours (only what the papers state)."""


def label(policy: str) -> str:
    """Display name of a policy."""
    return LABELS.get(policy, policy)


def summarize_cells(suite: Suite, log: EpisodeLog) -> list[dict]:
    """One summary row per cell of the suite that has episodes."""
    rows = []
    for cell in suite.cells():
        records = log.records(cell)
        if not records:
            continue
        row = {"cell": cell.key, "policy": cell.policy, "scenario": cell.scenario,
               "recording": cell.recording, "humans": cell.humans, "visible": cell.visible,
               "human_policy": cell.human_policy, **summarize(records)}
        ceiling = cached_ceiling(cell.sim_config(suite.preset), [r.case for r in records], phase=suite.phase)
        if ceiling is not None:  # a non-reactive cell whose cases `aemcarl ceiling` (or --ceiling) has solved
            row["ceiling"] = ceiling
            row["success_over_ceiling"] = row["success_rate"] / ceiling if ceiling else float("nan")
        rows.append(row)
    return rows


def _in_package(path: Path) -> str:
    """A shipped checkpoint's path from the package: aemcarl/checkpoints/NAME/[seeds/]FILE."""
    parts = path.parts
    start = len(parts) - 1 - parts[::-1].index("checkpoints")
    return "/".join(("aemcarl", *parts[start:]))


def policy_provenance(policies: tuple[PolicyEntry, ...]) -> dict[str, dict]:
    """Where each policy's weights came from (manifest: command, commit, training preset, lookahead), by label."""
    from aemcarl.policies.loading import checkpoint_files, ensemble_base
    from aemcarl.policies.registry import SCRIPTED

    info = {}
    for entry in policies:
        own = {k: v for k, v in dataclasses.asdict(entry).items() if v is not None and k not in ("name", "policy")}
        files = [Path(entry.checkpoint)] if entry.checkpoint else checkpoint_files(entry.policy)
        if ensemble_base(entry.policy):  # every seed's weights: the first seed's manifest tells how they trained
            own["ensemble_of"] = [path.stem for path in files]
        weights = files[0] if files else Path(entry.policy)
        path = weights.with_suffix(".json") if entry.policy not in SCRIPTED else None
        if path is None or not path.is_file():
            info[entry.name] = {"policy": entry.policy, "checkpoint": entry.checkpoint, **own}
            continue
        manifest = json.loads(path.read_text())
        where = entry.checkpoint or ", ".join(_in_package(path) for path in files)
        info[entry.name] = {"policy": entry.policy, "checkpoint": where, "command": manifest.get("command"),
                            "commit": manifest.get("commit"),
                            "trained_preset": manifest.get("train", {}).get("sim_preset"),
                            "lookahead": entry.lookahead or manifest.get("lookahead"),
                            "train_seconds": manifest.get("train_seconds"), **own}
    return info


def protocol(suite: Suite) -> dict:
    """The simulation protocol every cell shares, stated for the results page."""
    from aemcarl.sim.config import make_config

    cfg = make_config(suite.preset)
    return {"preset": suite.preset, "time_step": cfg.time_step, "time_limit": cfg.time_limit,
            "outcome_order": cfg.outcome_order, "human_policy": cfg.human_policy, "phase": suite.phase,
            "cases": suite.cases, "first_case": suite.first_case, "kinematics": cfg.kinematics,
            "scenarios": list(suite.scenarios), "recordings": list(suite.recordings)}


def write_summary(out: Path, suite: Suite, rows: list[dict], runs: list[dict]) -> None:
    """summary.json (everything) and summary.csv (one flat row per cell).

    `runs`: one entry per command that played episodes into this folder (seconds, workers, backend, episodes).
    """
    summary = {"suite": suite.to_dict(), "protocol": protocol(suite),
               "policies": policy_provenance(suite.policy_entries()), "cells": rows, "runs": runs}
    (out / "summary.json").write_text(json.dumps(_finite(summary), indent=1, default=_json_default) + "\n")
    columns = ["cell", "policy", "scenario", "recording", "humans", "visible", "n_episodes"]
    for metric in METRICS:
        columns += [metric, f"{metric}_lo", f"{metric}_hi"]
    columns += ["gru_1", "gru_2", "gru_3"]
    with open(out / "summary.csv", "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(columns)
        for row in rows:
            flat = [row[c] for c in columns[:7]]
            for metric in METRICS:  # collision_at_fault is absent where old records never classified collisions
                flat += [row.get(metric, ""), *row.get(f"{metric}_ci", ["", ""])]
            usage = row.get("gru_usage", {})
            flat += [usage.get(str(k), "") for k in (1, 2, 3)]
            writer.writerow(flat)


def _finite(value: object) -> object:
    """`value` with NaN and infinities as None (strict JSON)."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _json_default(value: object) -> object:
    if isinstance(value, float | np.floating):
        return None if not math.isfinite(value) else float(value)
    if isinstance(value, np.integer):
        return int(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _fmt(value: float | None, digits: int = 2) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{digits}f}"


def _setting(row: dict) -> tuple:
    return row["scenario"], row["recording"], row["visible"], row.get("human_policy")


def _groups(rows: list[dict]) -> dict[tuple, list[dict]]:
    """Rows by setting (scenario, recording, visible, the crowd's human model), in first-seen order."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault(_setting(row), []).append(row)
    return groups


def _title(scenario: str, recording: str | None, visible: bool, human_policy: str | None = None) -> str:
    where = f"{scenario} ({recording})" if recording else scenario
    crowd = f", {human_policy} humans" if human_policy and not recording else ""  # a replay keeps its pedestrians
    return f"{where}{crowd}, {'visible' if visible else 'invisible'} robot"


def markdown_tables(rows: list[dict], with_paper: bool = True) -> str:
    """The paper's layout per setting: main table, success vs humans, then the extended metrics."""
    parts = []
    for (scenario, recording, visible, human_policy), group in _groups(rows).items():
        parts.append(f"### {_title(scenario, recording, visible, human_policy)}\n")
        crowds = sorted({r["humans"] for r in group}, key=lambda h: -1 if h is None else h)
        main = 5 if 5 in crowds else crowds[0]
        crowd = "recorded pedestrians" if main is None else f"{main} humans"
        paper_col = with_paper and not visible and main == 5 and scenario == "circle_crossing"
        head = "| method | success | collision | time (s) | timeout |"
        parts.append(f"Main table ({crowd}; success with its 95% interval; time over successes):\n")
        parts.append(head + (" published (success / collision / time / timeout) |" if paper_col else ""))
        parts.append("|---" * (5 + paper_col) + "|")
        for r in (r for r in group if r["humans"] == main):
            lo, hi = r["success_rate_ci"]
            line = (f"| {label(r['policy'])} | {r['success_rate']:.3f} [{lo:.3f}, {hi:.3f}] | "
                    f"{r['collision_rate']:.3f} | {_fmt(r['nav_time'])} | {r['timeout_rate']:.3f} |")
            if paper_col:
                ref = PAPER_TABLE.get(r["policy"])
                line += (f" {' / '.join(_fmt(v) for v in ref[:4])} ({ref[4]}) |" if ref else " - |")
            parts.append(line)
        parts.append("")
        if len(crowds) > 1:
            trained = "" if scenario in OBSTACLE_SCENES else " (trained with 5, no retraining)"  # those: 5-20
            parts.append(f"Success rate vs number of humans{trained}:\n")
            parts.append("| method | " + " | ".join(str(h) for h in crowds) + " |")
            parts.append("|---" * (len(crowds) + 1) + "|")
            for policy in dict.fromkeys(r["policy"] for r in group):
                cells = {r["humans"]: r for r in group if r["policy"] == policy}
                parts.append(f"| {label(policy)} | "
                             + " | ".join(_fmt(cells[h]["success_rate"], 3) if h in cells else "-" for h in crowds)
                             + " |")
            ceilings = {r["humans"]: r["ceiling"] for r in group if "ceiling" in r}
            if ceilings:
                parts.append("| **ceiling** (clairvoyant, verified: achievable success) | "
                             + " | ".join(_fmt(ceilings.get(h), 3) for h in crowds) + " |")
            parts.append("")
        parts.extend(seed_spread(group, crowds))
        for humans in crowds:
            crowd = "recorded pedestrians" if humans is None else f"{humans} humans"
            parts.append(f"Extended metrics, {crowd}:\n")
            parts.append("| method | collision | robot at fault | timeout | froze > 5 s | time (s) | return | "
                         "danger freq | min sep (m) | path (m) | intrusion | within 0.5 m (s) | jerk (m/s^3) |")
            parts.append("|---" * 13 + "|")
            for r in (r for r in group if r["humans"] == humans):
                parts.append(
                    f"| {label(r['policy'])} | {r['collision_rate']:.3f} | "
                    f"{_fmt(r.get('collision_at_fault', math.nan), 3)} | {r['timeout_rate']:.3f} | "
                    f"{_fmt(r.get('freezing_rate', math.nan), 3)} | "
                    f"{_fmt(r['nav_time'])} | {_fmt(r['discounted_return'], 3)} | {_fmt(r['danger_frequency'], 3)} | "
                    f"{_fmt(r['min_separation'], 3)} | {_fmt(r['path_length'])} | {_fmt(r['intrusion_share'], 3)} | "
                    f"{_fmt(r.get('near_time', math.nan))} | {_fmt(r['jerk'])} |")
            parts.append("")
        usage = [r for r in group if "gru_usage" in r]
        if usage:
            parts.append("GRU usage (share of tokens using 1 / 2 / 3 GRU steps):\n")
            parts.append("| method | humans | 1 | 2 | 3 |")
            parts.append("|---|---|---|---|---|")
            for r in usage:
                shares = [r["gru_usage"].get(str(k), 0.0) for k in (1, 2, 3)]
                crowd = "recorded" if r["humans"] is None else r["humans"]
                parts.append(f"| {label(r['policy'])} | {crowd} | " + " | ".join(f"{s:.1%}" for s in shares) + " |")
            parts.append("")
    return "\n".join(parts)


def seed_spread(group: list[dict], crowds: list) -> list[str]:
    """Lines of a table of the policies played as several training seeds (NAME@SEED): success mean, std, each."""
    seeded: dict[str, dict[int, dict]] = {}
    for r in group:
        base, at, seed = str(r["policy"]).partition("@")
        if at and seed.isdigit():
            seeded.setdefault(base, {}).setdefault(int(seed), {})[r["humans"]] = r["success_rate"]
    seeded = {base: seeds for base, seeds in seeded.items() if len(seeds) > 1}
    if not seeded:
        return []
    lines = ["Success rate across training seeds (mean +- standard deviation over the seeds, then each seed):\n",
             "| method | seeds | " + " | ".join(str(h) for h in crowds) + " |", "|---" * (len(crowds) + 2) + "|"]
    for base, seeds in seeded.items():
        cells = []
        for h in crowds:
            values = [seeds[k][h] for k in sorted(seeds) if h in seeds[k]]
            if len(values) < 2:
                cells.append("-")
                continue
            each = " / ".join(f"{v:.3f}" for v in values)
            cells.append(f"{np.mean(values):.3f} +- {np.std(values, ddof=1):.3f} ({each})")
        lines.append(f"| {label(base)} | {', '.join(map(str, sorted(seeds)))} | " + " | ".join(cells) + " |")
    return [*lines, ""]


def headline(rows: list[dict]) -> str:
    """The first setting's title and main table (what the CLI prints)."""
    group = [r for r in rows if _setting(r) == _setting(rows[0])] if rows else []
    blocks = markdown_tables(group).split("\n\n")
    return "\n".join((blocks[0], blocks[2])) if len(blocks) > 2 else ""


def plot_versus_humans(rows: list[dict], metric: str, ylabel: str, path: Path) -> Path | None:
    """One panel per setting: `metric` (with its 95% interval) against the number of humans, a line per policy."""
    import matplotlib.pyplot as plt

    from aemcarl.envs.render import save_figure  # importing it selects the headless Agg backend

    groups = {k: g for k, g in _groups(rows).items() if len({r["humans"] for r in g} - {None}) > 1}
    if not groups:
        return None
    columns = min(len(groups), PANELS_PER_ROW)
    lines = -(-len(groups) // columns)
    fig, axes = plt.subplots(lines, columns, figsize=(5.5 * columns + 2.4, 4.2 * lines), dpi=100, squeeze=False)
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    used = axes.flat[: len(groups)]
    for spare in axes.flat[len(groups):]:  # a last row not full: its empty places hold the legend
        spare.axis("off")
    try:
        for ax, (key, group) in zip(used, groups.items(), strict=True):
            for policy in dict.fromkeys(r["policy"] for r in group):
                mine = sorted((r for r in group if r["policy"] == policy), key=lambda r: r["humans"])
                x = np.array([r["humans"] for r in mine])
                y = np.array([r[metric] for r in mine])
                ci = np.array([r[f"{metric}_ci"] for r in mine], dtype=float)
                # an interval may sit a rounding error off its estimate (all or no successes): clip at 0
                yerr = np.clip([y - ci[:, 0], ci[:, 1] - y], 0.0, None)
                ax.errorbar(x, y, yerr=yerr, capsize=3, label=label(policy), **line_style(policy, policies))
            ceiling = sorted({(r["humans"], r["ceiling"]) for r in group if "ceiling" in r and r["humans"]})
            if metric == "success_rate" and ceiling:
                ax.plot(*zip(*ceiling, strict=True), color="black", linewidth=2.5, linestyle="--", marker="D",
                        markersize=6, label="ceiling (clairvoyant)", zorder=5)  # the marker: a lone crowd size shows
            ax.set_xlabel("number of humans")
            ax.set_ylabel(ylabel)
            ax.set_title(_title(*key), fontsize=10)
            ax.grid(alpha=0.3)
            ax.set_xticks(sorted({r["humans"] for r in group}))
            if metric.endswith("_rate"):
                ax.set_ylim(-0.02, 1.02)
        handles, names = [], []  # every panel's lines once (a ceiling may be drawn in some panels only)
        for ax in used:
            for handle, name in zip(*ax.get_legend_handles_labels(), strict=True):
                if name not in names:
                    handles.append(handle)
                    names.append(name)
        used[-1].legend(handles, names, fontsize=8, loc="center left", bbox_to_anchor=(1.02, 0.5))  # outside the data
        save_figure(fig, path)
    finally:
        plt.close(fig)
    return path


PANELS_PER_ROW = 3
"""Settings side by side in a figure before it wraps (the obstacle suite's five scenes: two rows)."""
AEMCARL_RED = "#d62728"
"""AEMCARL's line colour, given to no other method."""
MARKERS = ("o", "s", "^", "v", "D", "P", "X", "<", ">", "h", "*", "p", "d", "8")


def line_style(policy: str, policies: list[str]) -> dict:
    """A distinct colour and marker per method (14 and more told apart); AEMCARL drawn on top, thicker, in red."""
    import matplotlib

    i = policies.index(policy)
    palette = [c for c in (*matplotlib.colormaps["tab10"].colors, *matplotlib.colormaps["Dark2"].colors)
               if matplotlib.colors.to_hex(c) != AEMCARL_RED]  # 17 distinct hues, AEMCARL's red not among them
    style = {"color": palette[i % len(palette)], "marker": MARKERS[i % len(MARKERS)], "linewidth": 1.2,
             "markersize": 5, "zorder": 2}
    if policy == "aemcarl":
        style.update(color=AEMCARL_RED, linewidth=3.0, markersize=8, zorder=10)
    return style


def plot_gru_usage(rows: list[dict], path: Path) -> Path | None:
    """Stacked bars: share of tokens using 1/2/3 GRU steps per crowd size, per AEMCARL variant (paper Fig. 4)."""
    import matplotlib.pyplot as plt

    from aemcarl.envs.render import save_figure  # importing it selects the headless Agg backend

    usage = [r for r in rows if "gru_usage" in r and not r["visible"] and r["humans"] is not None]
    if not usage:
        return None
    policies = list(dict.fromkeys(r["policy"] for r in usage))
    fig, axes = plt.subplots(1, len(policies), figsize=(4.5 * len(policies), 3.8), dpi=100, squeeze=False)
    try:
        for ax, policy in zip(axes.flat, policies, strict=True):
            mine = sorted((r for r in usage if r["policy"] == policy), key=lambda r: r["humans"])
            x = np.arange(len(mine))
            bottom = np.zeros(len(mine))
            for k, color in zip((1, 2, 3), ("tab:green", "tab:orange", "tab:red"), strict=True):
                share = np.array([r["gru_usage"].get(str(k), 0.0) for r in mine])
                ax.bar(x, share, bottom=bottom, color=color, label=f"{k} step{'s' if k > 1 else ''}")
                bottom += share
            ax.set_xticks(x, [str(r["humans"]) for r in mine])
            ax.set_xlabel("number of humans")
            ax.set_ylabel("share of tokens")
            ax.set_ylim(0, 1)
            ax.set_title(f"{label(policy)}: GRU steps per token", fontsize=10)
        axes.flat[0].legend(fontsize=8, loc="lower left")
        save_figure(fig, path)
    finally:
        plt.close(fig)
    return path


def _replay(suite: Suite, cell: Cell, cases: list[int]) -> tuple[list, dict]:
    """Play `cases` of `cell` again, one at a time, keeping their trajectories (a seeded episode is the same one)."""
    import torch

    from aemcarl.evaluate.runner import run_episodes
    from aemcarl.policies.loading import load_policy

    torch.set_num_threads(1)
    cfg = cell.sim_config(suite.preset)
    policy, _ = load_policy(cell.entry.policy, cfg, cell.entry.checkpoint, lookahead=cell.entry.lookahead)
    return run_episodes(policy, cfg, suite.phase, cases, batch_size=1, keep_trajectories=True)


def _in_processes(draw: Callable[..., Any], calls: list[tuple], workers: int) -> list:
    """`draw(*args)` for every args of `calls`, on up to `workers` processes (in order)."""
    if workers <= 1 or len(calls) <= 1:
        return [draw(*args) for args in calls]
    from aemcarl.evaluate.parallel import worker_pool

    with worker_pool(min(workers, len(calls))) as pool:
        return list(pool.map(draw, *zip(*calls, strict=True)))


def render_case(suite: Suite, case: int, out: Path) -> list[Path]:
    """Side-by-side trajectory plot (PNG) and animation (GIF) of one render case, every policy."""
    from aemcarl.envs.render import animate_side_by_side, plot_side_by_side

    spec = suite.render
    scenario = spec.scenario or suite.scenarios[0]
    humans = None if scenario == "replay" else spec.humans
    recording = spec.recording or (suite.recordings[0] if scenario == "replay" else None)
    panels = {}
    for entry in suite.policy_entries():
        (record,), trajectories = _replay(suite, Cell(entry, scenario, recording, humans, spec.visible), [case])
        panels[f"{label(entry.name)}: {record.outcome} {record.time:.1f} s"] = trajectories[case]
    crowd = "recorded" if humans is None else f"{humans}h"
    stem = out / "trajectories" / f"{suite.phase}{case}_{crowd}_{'visible' if spec.visible else 'invisible'}"
    written = [plot_side_by_side(panels, stem.with_suffix(".png"))]
    if spec.gif:
        written.append(animate_side_by_side(panels, stem.with_suffix(".gif")))
    return written


def render_cases(suite: Suite, out: Path, workers: int = 1) -> list[Path]:
    """`render_case` for every render case of the suite, on `workers` processes."""
    drawn = _in_processes(render_case, [(suite, case, out) for case in suite.render.cases], workers)
    return [path for paths in drawn for path in paths]


def failed_cases(suite: Suite, log: EpisodeLog) -> list[tuple[Cell, list[int]]]:
    """The cells whose failures are drawn (`render.failures`), each with its first failed cases.

    Every policy's cells at `render.humans` people and its replay cells; a failure is a collision or a timeout.
    """
    count = suite.render.failures
    if count <= 0:
        return []
    chosen = []
    for cell in suite.cells():
        if cell.humans is not None and cell.humans != suite.render.humans:
            continue
        failed = [record.case for record in log.records(cell) if record.outcome != "success"][:count]
        if failed:
            chosen.append((cell, failed))
    return chosen


def render_failures(suite: Suite, cell: Cell, cases: list[int], out: Path) -> list[Path]:
    """One figure of `cell`'s failed `cases`, played again, and its animation where the suite draws GIFs."""
    from aemcarl.envs.render import animate_side_by_side, plot_side_by_side

    records, trajectories = _replay(suite, cell, cases)
    panels = {f"{label(cell.policy)}, case {r.case}: {r.outcome} at {r.time:.1f} s": trajectories[r.case]
              for r in records}
    stem = out / "failures" / cell.key.replace("|", "_").replace(":", "-").replace("/", "-")
    written = [plot_side_by_side(panels, stem.with_suffix(".png"))]
    if suite.render.gif:
        written.append(animate_side_by_side(panels, stem.with_suffix(".gif")))
    return written


def render_all_failures(suite: Suite, log: EpisodeLog, out: Path, workers: int = 1) -> list[Path]:
    """`render_failures` of every cell `failed_cases` chooses, on `workers` processes."""
    drawn = _in_processes(render_failures, [(suite, cell, cases, out) for cell, cases in failed_cases(suite, log)],
                          workers)
    return [path for paths in drawn for path in paths]


def write_report(out: Path, suite: Suite, log: EpisodeLog, runs: list[dict], render: bool = True) -> dict:
    """Every file of a results folder from its episodes; returns the paths written, by kind."""
    rows = summarize_cells(suite, log)
    write_summary(out, suite, rows, runs)
    tables = markdown_tables(rows)
    (out / "tables.md").write_text(f"# Benchmark `{suite.name}`\n\n{suite.description}\n\n{tables}")
    figures = out / "figures"
    written = {"tables": [out / "tables.md"], "summary": [out / "summary.json", out / "summary.csv"], "figures": []}
    for metric, ylabel, name in (("success_rate", "success rate", "success_vs_humans.png"),
                                 ("danger_frequency", "danger frequency (per step)", "danger_vs_humans.png")):
        path = plot_versus_humans(rows, metric, ylabel, figures / name)
        if path:
            written["figures"].append(path)
    path = plot_gru_usage(rows, figures / "gru_usage.png")
    if path:
        written["figures"].append(path)
    workers = runs[-1]["workers"] if runs and runs[-1]["backend"] == "local" else 1
    written["trajectories"] = render_cases(suite, out, workers) if render else []
    if render:
        shutil.rmtree(out / "failures", ignore_errors=True)  # no figure of an earlier run's weights stays
    written["failures"] = render_all_failures(suite, log, out, workers) if render else []
    return written


KEPT_SECTION = re.compile(r"<!-- (?P<name>[\w ]+) table: [^\n]*-->\n.*?<!-- end (?P=name) table -->", re.DOTALL)
"""A section of a results page that another command writes (between its marker lines): kept on regeneration."""


def write_results_page(page: Path, out: Path, suite: Suite, command: str) -> Path:
    """A Markdown page (e.g. docs/results.md) of this run beside the published numbers, with its figures.

    Sections of the old page between `<!-- NAME table: COMMAND -->` and `<!-- end NAME table -->`
    were written by COMMAND from other runs: they are kept, before the figures.
    """
    kept = [m.group(0) for m in KEPT_SECTION.finditer(page.read_text())] if page.is_file() else []
    summary = json.loads((out / "summary.json").read_text())
    rows = summary["cells"]
    figure_dir = page.parent / "figures" / suite.name
    figure_dir.mkdir(parents=True, exist_ok=True)
    pictures = sorted((out / "figures").glob("*.png")) + sorted((out / "trajectories").glob("*"))
    for picture in pictures:
        shutil.copy2(picture, figure_dir / picture.name)
    proto = summary["protocol"]
    lines = [
        f"# Results: suite `{suite.name}`", "",
        f"Regenerate with `{command}` (episodes already in the results folder are not replayed).", "",
        "## Protocol", "",
        f"- {suite.description}.",
        f"- Simulator preset `{proto['preset']}`: dt {proto['time_step']} s, time limit {proto['time_limit']} s "
        "(times R / 4 m where a circle crossing's circle R is widened for more than 20 humans), "
        f"outcome order {proto['outcome_order']}, humans driven by {proto['human_policy']}, "
        f"{proto['kinematics']} robot.",
        f"- Cases {proto['first_case']}..{proto['first_case'] + proto['cases'] - 1} of phase `{proto['phase']}` "
        "(seeds as in CrowdNav); every policy plays the same cases.",
        "- Each learned policy plans with its own lookahead model and reward (below) and uses its shipped "
        "checkpoint, trained with an invisible robot and 5 humans (CADRL: 1), under the preset named below; "
        "it is tested under this suite's preset without retraining.",
        "- Episodes played: " + "; then ".join(
            f"{r['episodes']} in {r['seconds'] / 60:.1f} min on {r['workers']} {r['backend']} "
            f"worker{'s' if r['workers'] != 1 else ''}" for r in summary["runs"]) + ".", "",
        "| policy | checkpoint trained under preset | lookahead | training command | commit |",
        "|---|---|---|---|---|",
    ]
    for name, info in summary["policies"].items():
        if info.get("checkpoint"):
            lines.append(f"| {label(name)} | {info['trained_preset']} | {info['lookahead']} | "
                         f"`{info['command']}` | {str(info['commit'])[:10]} |")
        else:
            lines.append(f"| {label(name)} | (scripted) | - | - | - |")
    lines += ["", "Published numbers come from the AEMCARL paper's Table II (same preset) or the CrowdNav "
              "paper (dt 0.25 s, 25 s limit), as marked.", "", "## Tables", "", markdown_tables(rows)]
    lines += [line for section in kept for line in (section, "")] + ["## Figures", ""]
    rel = figure_dir.relative_to(page.parent)
    for picture in pictures:
        if picture.suffix == ".png":
            lines.append(f"![{picture.stem}]({rel}/{picture.name})")
            lines.append("")
        else:
            lines.append(f"- animation: [{picture.name}]({rel}/{picture.name})")
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text("\n".join(lines) + "\n")
    return page
