"""Print the Markdown table of the shipped checkpoints' recorded test metrics (README "Results").

Usage: python scripts/checkpoint_table.py [--readme]   (--readme: rewrite the table in README.md in place)
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
ROOT = REPO / "src" / "aemcarl" / "checkpoints"
BEGIN, END = "<!-- checkpoint table: python scripts/checkpoint_table.py -->", "<!-- end checkpoint table -->"


def table() -> str:
    """One row per checkpoint and crowd size, from the manifests' test_metrics_by_humans."""
    lines = ["| policy | preset | humans | success | collision | timeout | nav time (s) | train min | trained by |",
             "|---|---|---|---|---|---|---|---|---|"]
    for manifest_path in sorted(ROOT.glob("*/*.json")):
        m = json.loads(manifest_path.read_text())
        for humans, t in sorted(m.get("test_metrics_by_humans", {}).items(), key=lambda kv: int(kv[0])):
            preset = m.get("train", {}).get("sim_preset", "?")
            lines.append(f"| {m['policy']} | {preset} | {humans} | {t['success_rate']:.3f} | "
                         f"{t['collision_rate']:.3f} | {t['timeout_rate']:.3f} | {t['nav_time']:.2f} | "
                         f"{m.get('train_seconds', 0) / 60:.0f} | "
                         f"`{m.get('command', '')}` @ {m.get('commit', '')[:8]} |")
    return "\n".join(lines)


def main() -> None:
    """Print the table, or with --readme put it between the README's markers."""
    if "--readme" not in sys.argv[1:]:
        print(table())
        return
    readme = REPO / "README.md"
    text = readme.read_text()
    if BEGIN not in text or END not in text:
        sys.exit(f"README.md lacks the markers {BEGIN!r} ... {END!r}")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    readme.write_text(f"{head}{BEGIN}\n{table()}\n{END}{tail}")


if __name__ == "__main__":
    main()
