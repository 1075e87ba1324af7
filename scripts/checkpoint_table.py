"""Print the Markdown tables of the shipped checkpoints' recorded test metrics.

Usage: python scripts/checkpoint_table.py [--docs] [--readme]
  prints the full table (every checkpoint and crowd size) and the README's headline table;
  --docs rewrites the full one in docs/checkpoints.md, --readme the headline one in README.md.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from aemcarl.io import rewrite_section

REPO = Path(__file__).resolve().parents[1]
ROOT = REPO / "src" / "aemcarl" / "checkpoints"
BEGIN, END = "<!-- checkpoint table: python scripts/checkpoint_table.py -->", "<!-- end checkpoint table -->"
HEADLINE_BEGIN = "<!-- headline table: python scripts/checkpoint_table.py --readme -->"
HEADLINE_END = "<!-- end headline table -->"
HEADLINE = ("aemcarl", "aemcarl_robust", "aemcarl_linear", "sarl", "lm_sarl", "rgl_linear", "mp_rgl_multistep",
            "g_gcnrl", "aemcarl_vanilla")
"""The policies of the README's table (the rest are on docs/checkpoints.md)."""


def table() -> str:
    """One row per checkpoint and crowd size, from the manifests' test_metrics_by_humans."""
    lines = ["| policy | preset | lookahead | humans | success | collision | timeout | nav time (s) | train min | "
             "kept by validation | trained by |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for manifest_path in sorted(ROOT.glob("*/*.json")):
        m = json.loads(manifest_path.read_text())
        by_crowd = m.get("test_metrics_by_humans", {})
        for humans, t in sorted(by_crowd.items(), key=lambda kv: [int(x) for x in kv[0].split("-")]):
            preset = m.get("train", {}).get("sim_preset", "?")
            lines.append(f"| {m['policy']} | {preset} | {m.get('lookahead', '?')} | {humans} | "
                         f"{t['success_rate']:.3f} | {t['collision_rate']:.3f} | {t['timeout_rate']:.3f} | "
                         f"{t['nav_time']:.2f} | {m.get('train_seconds', 0) / 60:.0f} | {validation_rule(m)} | "
                         f"`{m.get('command', '')}` @ {m.get('commit', '')[:8]} |")
    return "\n".join(lines)


def validation_rule(manifest: dict) -> str:
    """Which validation chose the checkpoint: the set's name, its cases and crowd, the episode it picked."""
    rl = manifest.get("train", {}).get("rl", {})
    name = rl.get("validation", "training_crowd")
    if name == "training_crowd":
        humans = rl.get("val_humans") or manifest.get("sim", {}).get("human_num", "?")
        name = f"{rl.get('val_cases', '?')} val cases at {humans} humans"
    return f"{name}, episode {manifest.get('best_episode', '?')}"


def headline() -> str:
    """Success rate at 5 / 10 / 15 / 20 humans (500 test cases each) of the `HEADLINE` policies."""
    lines = ["| policy | trained under preset | lookahead | 5 | 10 | 15 | 20 humans |", "|---|---|---|---|---|---|---|"]
    for name in HEADLINE:
        m = json.loads((ROOT / name / f"{name}.json").read_text())
        by = m.get("test_metrics_by_humans", {})
        cells = [f"{by[h]['success_rate']:.3f}" if h in by else "-" for h in ("5", "10", "15", "20")]
        preset = m.get("train", {}).get("sim_preset", "?")
        lines.append(f"| {name} | {preset} | {m.get('lookahead', '?')} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    """Print the tables, or put them between their markers (--docs, --readme)."""
    flags = sys.argv[1:]
    if not flags:
        print(table(), headline(), sep="\n\n")
    if "--docs" in flags:
        rewrite_section(REPO / "docs" / "checkpoints.md", BEGIN, END, table())
    if "--readme" in flags:
        rewrite_section(REPO / "README.md", HEADLINE_BEGIN, HEADLINE_END, headline())


if __name__ == "__main__":
    main()
