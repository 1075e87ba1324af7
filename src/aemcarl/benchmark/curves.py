"""Learning curves: validation success against gradient steps, one panel per validation part, seeds as bands.

A training run rewrites `curve.json` in its folder at every validation (`aemcarl.train.trainer`), so a
curve can be drawn while the run is still going. Runs of the same policy and schedule are seeds of
one method: their mean is the line and their range the band.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aemcarl.errors import ConfigError

CURVE_FILE = "curve.json"
DEFAULT_BUDGET = 30_000
"""Gradient steps every shipped AEMCARL seed was trained for (`--episodes 3000 --train-batches 10`)."""
SYMLOG_BELOW = 10_000
"""Gradient steps below which a plot of runs of very different lengths stays linear (log above)."""
TREND_PARTS = ("15h", "20h")
"""The validation parts a budget decision reads: whether success in dense crowds still rises."""


def load_curve(run: str | Path) -> dict:
    """The curve of a run folder, a curve.json, or a checkpoint's manifest (its validations up to the kept one).

    A run folder without curve.json (a run older than it) falls back to its best.json manifest.
    """
    path = Path(run)
    file = path
    if path.is_dir():
        file = path / CURVE_FILE if (path / CURVE_FILE).is_file() else path / "best.json"
    if not file.is_file():
        raise ConfigError(f"{str(path)!r}: no {CURVE_FILE} (a run folder writes it at its first validation)")
    data = json.loads(file.read_text())
    if "train" in data:  # a checkpoint manifest
        train = data["train"]
        data = {"policy": data.get("policy", train["policy"]), "seed": train.get("seed"),
                "schedule": train.get("schedule", "default"), "teacher": train["il"].get("teacher", "orca"),
                "validation": train["rl"]["validation"], "train_batches": train["rl"]["train_batches"],
                "episodes": train["rl"]["episodes"], "val_cases": train["rl"].get("val_cases"),
                "validations": data.get("validations", [])}
    if not data.get("validations"):
        raise ConfigError(f"{str(file)!r}: no validations recorded yet")
    return data


def curve_points(curve: dict) -> dict[str, list[tuple[int, float]]]:
    """(gradient steps, success rate) per validation part ('all' for a set of one part), in order."""
    points: dict[str, list[tuple[int, float]]] = defaultdict(list)
    steps_per_episode = curve.get("train_batches", 1)
    for v in curve["validations"]:
        steps = v.get("gradient_steps", v["episode"] * steps_per_episode)  # older runs: episodes x batches
        parts = v.get("parts") or {"all": v}
        for label, metrics in parts.items():
            points[label].append((int(steps), float(metrics["success_rate"])))
    return dict(points)


def method_of(curve: dict) -> str:
    """The label a run's seeds share: its policy, schedule, and imitation teacher where not ORCA."""
    teacher = curve.get("teacher", "orca")
    return f"{curve['policy']} ({curve.get('schedule', 'default')}{'' if teacher == 'orca' else f', {teacher}-taught'})"


def summarize_curves(runs: list[str | Path]) -> list[dict]:
    """Per method and validation part: the seeds, and mean / min / max success at each shared step count."""
    by_method: dict[str, list[dict]] = defaultdict(list)
    for run in runs:
        curve = load_curve(run)
        by_method[method_of(curve)].append(curve)
    out = []
    for method, curves in by_method.items():
        per_seed = [curve_points(c) for c in curves]
        for part in sorted({p for points in per_seed for p in points}, key=_part_order):
            series = [dict(points[part]) for points in per_seed if part in points]
            steps = sorted(set.intersection(*(set(s) for s in series)))
            values = np.array([[s[k] for k in steps] for s in series]) if steps else np.zeros((len(series), 0))
            planned = [c["episodes"] * c["train_batches"] for c in curves if c.get("episodes")]
            out.append({"method": method, "part": part, "seeds": [c.get("seed") for c in curves],
                        "gradient_steps": steps, "mean": values.mean(0).tolist(), "min": values.min(0).tolist(),
                        "max": values.max(0).tolist(), "planned_steps": min(planned) if planned else None,
                        "val_cases": min((c["val_cases"] for c in curves if c.get("val_cases")), default=None)})
    return out


@dataclass(frozen=True)
class Trend:
    """Whether a curve still rises at its end: the least-squares slope over its last half of validations.

    The slope's margin is two standard errors under validation noise alone (each point a success rate over
    `val_cases` cases per seed, binomial); seed-to-seed spread is not in it. Fewer than 3 validations in the
    last half give no verdict.
    """

    method: str
    part: str
    seeds: int
    steps: int
    """The last validation's gradient steps (shared by every seed)."""
    planned: int | None
    """The schedule's gradient steps (RL episodes x batches); more than `steps` while the run is still going."""
    at_default: float | None
    """Success at the default budget (the validation at 30,000 steps), if the curve has one."""
    final: float
    best: float
    """The curve's highest seed-mean success."""
    best_steps: int
    """Gradient steps of its first validation at `best`: where a budget stops buying success."""
    half_from: int
    """Gradient steps where the last half begins."""
    slope: float | None
    """Success per 100,000 gradient steps over the last half."""
    margin: float | None

    @property
    def verdict(self) -> str:
        """The trend: rising or falling where the slope's interval excludes zero, else flat."""
        if self.slope is None or self.margin is None:
            return "too few validations"
        if self.slope - self.margin > 0:
            return "rising"
        return "falling" if self.slope + self.margin < 0 else "flat"

    @property
    def slope_text(self) -> str:
        """The slope +- its margin for a table cell ("-" without a verdict)."""
        return "-" if self.slope is None or self.margin is None else f"{self.slope:+.3f} +- {self.margin:.3f}"


def curve_trend(row: dict) -> Trend:
    """The trend of one `summarize_curves` row, under the noise of its runs' validation cases per part."""
    steps, mean = np.array(row["gradient_steps"], dtype=float), np.array(row["mean"], dtype=float)
    if steps.size == 0:
        raise ConfigError(f"{row['method']} {row['part']}: no validation shared by its seeds")
    cases = row.get("val_cases") or 50  # a curve.json older than its val_cases: 50, what every such run used
    half = (steps.size - 1) // 2  # the last half, the middle validation included
    x, y = steps[half:], mean[half:]
    slope = margin = None
    if x.size >= 3:
        spread = float(((x - x.mean()) ** 2).sum())
        p = min(max(float(y.mean()), 0.5 / cases), 1 - 0.5 / cases)
        variance = p * (1 - p) / (cases * len(row["seeds"]))
        slope = float(((x - x.mean()) * (y - y.mean())).sum() / spread) * 1e5
        margin = 2 * math.sqrt(variance / spread) * 1e5
    at_default = dict(zip(row["gradient_steps"], row["mean"], strict=True)).get(DEFAULT_BUDGET)
    peak = int(np.argmax(mean))
    return Trend(row["method"], row["part"], len(row["seeds"]), int(steps[-1]), row.get("planned_steps"),
                 at_default, float(mean[-1]), float(mean[peak]), int(steps[peak]), int(x[0]), slope, margin)


def budget_decision(trends: list[Trend]) -> str:
    """One sentence per method: still rising in dense crowds at its end (train longer), or flat (a smaller budget)."""
    dense = [t for t in trends if t.part in TREND_PARTS] or trends
    rising = [t for t in dense if t.verdict == "rising"]
    judged = [t for t in dense if t.slope is not None]
    if not judged:
        return "too few validations in the last half of the run for a verdict"
    steps, planned = dense[0].steps, dense[0].planned
    where = f"at {steps:,} gradient steps" + (f" (the run is at {steps:,} of its {planned:,})" if planned
                                                and steps < planned else "")
    parts = ", ".join(t.part for t in (rising or judged))
    if rising:
        return (f"still rising {where} at {parts}: a longer budget pays"
                + (", so the run goes on to its end" if planned and steps < planned else ""))
    return (f"flat or falling over the last half {where} at {parts}: "
            f"{dense[0].half_from:,} steps buy what the rest of the run did")


def _part_order(label: str) -> tuple[int, str]:
    head = label.split("h")[0]
    return (int(head), label) if head.isdigit() else (10**6, label)


def plot_curves(runs: list[str | Path], out: str | Path) -> Path:
    """A PNG of every method's validation success against gradient steps, a panel per part."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = summarize_curves(runs)
    parts = sorted({r["part"] for r in rows}, key=_part_order)
    methods = sorted({r["method"] for r in rows})
    fig, axes = plt.subplots(1, len(parts), figsize=(4.2 * len(parts), 3.6), squeeze=False, sharey=True)
    ends = [r["gradient_steps"][-1] for r in rows if r["gradient_steps"]]
    wide = bool(ends) and max(ends) > 10 * min(ends)
    colours = matplotlib.colormaps["tab10"]
    for ax, part in zip(axes[0], parts, strict=True):
        for i, method in enumerate(methods):
            for r in rows:
                if r["method"] == method and r["part"] == part and r["gradient_steps"]:
                    x = np.array(r["gradient_steps"])
                    label = f"{method}, {len(r['seeds'])} seed{'s' if len(r['seeds']) > 1 else ''}"
                    ax.plot(x, r["mean"], color=colours(i % 10), marker="o", ms=3, label=label)
                    if len(r["seeds"]) > 1:
                        ax.fill_between(x, r["min"], r["max"], color=colours(i % 10), alpha=0.2)
        ax.set_title(part if part != "all" else "validation")
        ax.set_xlabel("gradient steps")
        if wide:  # a 30,000-step run beside a 1,000,000-step one: both readable
            ax.set_xscale("symlog", linthresh=SYMLOG_BELOW)
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("validation success")
    axes[0][-1].legend(loc="center left", bbox_to_anchor=(1.02, 0.5), fontsize=8)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, bbox_inches="tight", dpi=110)
    plt.close(fig)
    return out
