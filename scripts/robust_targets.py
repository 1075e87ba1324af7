"""The robust-crowd targets, measured: aemcarl_robust's seeds on the circle by crowd size, and on each recording.

Usage: python scripts/robust_targets.py [REPLAY_DIR] [--docs]
  Circle crossing (paper preset, 500 test cases): the seeds' manifests, written by
      aemcarl evaluate --policy aemcarl_robust@SEED --preset paper --humans N --cases 500 --record
  (N = 30 for the default checkpoint, seed 0, whose manifest's entry is read for seed 0).
  Replay (test seeds, 200 crossings of each shipped recording): REPLAY_DIR (default runs/replay) holds
      aemcarl evaluate --policy aemcarl_robust --seeds all --preset paper --scenario replay --recording REC \
          --cases 200 --out REPLAY_DIR/aemcarl_robust-REC.json
  and the same with --policy sarl_robust (--seeds all: its seeds' mean) and --policy orca (without --seeds).
  sarl_robust's circle rows come from its seeds' manifests, as aemcarl_robust's.
Prints the two tables, each target and by how much the three-seed mean misses it; --docs rewrites them
between their markers in docs/results.md.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from aemcarl.benchmark.compare import paired_success_difference
from aemcarl.io import rewrite_section
from aemcarl.policies.loading import shipped_checkpoint

REPO = Path(__file__).resolve().parents[1]
BEGIN = "<!-- robust targets table: python scripts/robust_targets.py --docs -->"
END = "<!-- end robust targets table -->"
SEEDS = (0, 1, 2)
CROWDS = ("5", "10", "15", "20", "30")
SUCCESS_TARGETS = {"5": 0.99, "10": 0.98, "15": 0.95, "20": 0.93, "30": 0.90}
COLLISION_TARGETS = {"5": 0.02, "10": 0.02}
RECORDINGS = ("eth_univ", "ucy_zara01")
REPLAY_TARGET = 0.95
INTRO = """## Robust crowds: aemcarl_robust against its targets

`aemcarl_robust` is AEMCARL fine-tuned on crowds of 5-20 humans per episode (three training seeds,
`NAME@SEED`; the default is seed 0). Circle crossing, paper preset, invisible robot, 500 test cases
(`aemcarl evaluate --policy aemcarl_robust@SEED --preset paper --humans N --cases 500 --record`; at 30
humans the circle widens to 7.5 m and the time limit to 37.5 s by the documented rule). Replay: 200 test
crossings of each shipped recording (`aemcarl evaluate --policy aemcarl_robust --seeds all --preset paper
--scenario replay --recording REC --cases 200`, `sarl_robust` the same way, ORCA without `--seeds`).
`sarl_robust` is SARL fine-tuned by the same command (its seeds from `sarl_paper@SEED`, seed 0 from the
default `sarl`); its circle rows come from its seeds' manifests. Regenerate with `python
scripts/robust_targets.py --docs`. Each gap is the three-seed mean's distance to the target; "-" is a
cell not measured yet.

"""


def _manifest(name: str) -> dict:
    return json.loads(shipped_checkpoint(name).with_suffix(".json").read_text())


def _seed_metrics(name: str = "aemcarl_robust") -> dict[int, dict[str, dict]]:
    """Per seed, per crowd size: the recorded 500-case test metrics (seed 0 also from the default's manifest).

    A seed not shipped yet has no entry.
    """
    out = {}
    for seed in SEEDS:
        try:
            out[seed] = dict(_manifest(f"{name}@{seed}").get("test_metrics_by_humans", {}))
        except FileNotFoundError:
            out[seed] = {}
    default = _manifest(name)
    if default["train"]["seed"] == 0:
        for crowd, entry in default.get("test_metrics_by_humans", {}).items():
            out[0].setdefault(crowd, entry)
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
    reference = _successes(orca["episodes"])
    cells = []
    for seed in SEEDS:
        paired = paired_success_difference(_successes(robust["episodes"].get(str(seed), [])), reference)
        cells.append("-" if paired is None else f"{paired[0]:+.3f} ({paired[1]:.2g})")
    return " / ".join(cells)


def main() -> None:
    """Print the tables, or write them into docs/results.md (--docs)."""
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    folder = Path(args[0]) if args else REPO / "runs" / "replay"
    body = circle_table() + "\n\n" + replay_table(folder) + "\n"
    if "--docs" in sys.argv[1:]:
        rewrite_section(REPO / "docs" / "results.md", BEGIN, END, INTRO + body)
    else:
        print(body)


if __name__ == "__main__":
    main()
