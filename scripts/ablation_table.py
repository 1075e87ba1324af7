"""AEMCARL's ablation (the paper's Fig. 4) from the shipped checkpoints' recorded test metrics.

Every number comes from a manifest's `test_metrics_by_humans`, written by
`aemcarl evaluate --policy P --preset paper --humans N --cases 500 --record` (scripts/ship_checkpoint.sh).

Usage: python scripts/ablation_table.py [--docs]
  prints the table; with --docs rewrites it between the ablation markers in docs/checkpoints.md and redraws
  docs/figures/ablation_success.png and docs/figures/ablation_gru_usage.png.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from aemcarl.benchmark.report import label, plot_gru_usage, plot_versus_humans
from aemcarl.evaluate.metrics import wilson_interval
from aemcarl.io import rewrite_section

REPO = Path(__file__).resolve().parents[1]
ROOT = REPO / "src" / "aemcarl" / "checkpoints"
FIGURES = REPO / "docs" / "figures"
VARIANTS = ("aemcarl", "aemcarl_vanilla", "aemcarl_gru1", "aemcarl_gru2", "aemcarl_gru3")
BEGIN, END = "<!-- ablation table: python scripts/ablation_table.py -->", "<!-- end ablation table -->"


def rows() -> list[dict]:
    """One row per shipped variant and crowd size, shaped like the benchmark's summary rows."""
    out = []
    for policy in VARIANTS:
        manifest_path = ROOT / policy / f"{policy}.json"
        if not manifest_path.exists():
            continue
        manifest = json.loads(manifest_path.read_text())
        for humans, t in sorted(manifest.get("test_metrics_by_humans", {}).items(), key=lambda kv: int(kv[0])):
            n = t["n_episodes"]
            out.append({**t, "policy": policy, "humans": int(humans), "scenario": "circle_crossing",
                        "recording": None, "visible": False,
                        "success_rate_ci": wilson_interval(round(t["success_rate"] * n), n),
                        "train_minutes": manifest.get("train_seconds", 0.0) / 60})
    return out


def table(summary: list[dict]) -> str:
    """Success / collision / time and the GRU-usage shares (1 / 2 / 3 steps) per variant and crowd size."""
    lines = ["| variant | humans | success [95% CI] | collision | timeout | nav time (s) | "
             "GRU steps 1 / 2 / 3 (share of tokens) | train min |",
             "|---|---|---|---|---|---|---|---|"]
    for r in summary:
        low, high = r["success_rate_ci"]
        usage = " / ".join(f"{r.get('gru_usage', {}).get(str(k), 0.0):.2f}" for k in (1, 2, 3))
        lines.append(f"| {label(r['policy'])} | {r['humans']} | {r['success_rate']:.3f} [{low:.3f}, {high:.3f}] | "
                     f"{r['collision_rate']:.3f} | {r['timeout_rate']:.3f} | {r['nav_time']:.2f} | {usage} | "
                     f"{r['train_minutes']:.0f} |")
    return "\n".join(lines)


def main() -> None:
    """Print the table, or with --docs put it between the markers in docs/checkpoints.md and redraw the figures."""
    summary = rows()
    if "--docs" not in sys.argv[1:]:
        print(table(summary))
        return
    rewrite_section(REPO / "docs" / "checkpoints.md", BEGIN, END, table(summary))
    plot_versus_humans(summary, "success_rate", "success rate", FIGURES / "ablation_success.png")
    plot_gru_usage([r for r in summary if r["policy"] in ("aemcarl", "aemcarl_vanilla")],
                   FIGURES / "ablation_gru_usage.png")


if __name__ == "__main__":
    main()
