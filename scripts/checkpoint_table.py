"""Print the Markdown table of the shipped checkpoints' recorded test metrics (README "Results").

Usage: python scripts/checkpoint_table.py
"""

from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "src" / "aemcarl" / "checkpoints"


def main() -> None:
    """One row per checkpoint and crowd size, from the manifests' test_metrics_by_humans."""
    print("| policy | preset | humans | success | collision | timeout | nav time (s) | train min | trained by |")
    print("|---|---|---|---|---|---|---|---|---|")
    for manifest_path in sorted(ROOT.glob("*/*.json")):
        m = json.loads(manifest_path.read_text())
        for humans, t in sorted(m.get("test_metrics_by_humans", {}).items(), key=lambda kv: int(kv[0])):
            preset = m.get("train", {}).get("sim_preset", "?")
            print(f"| {m['policy']} | {preset} | {humans} | {t['success_rate']:.3f} | {t['collision_rate']:.3f} | "
                  f"{t['timeout_rate']:.3f} | {t['nav_time']:.2f} | {m.get('train_seconds', 0) / 60:.0f} | "
                  f"`{m.get('command', '')}` @ {m.get('commit', '')[:8]} |")


if __name__ == "__main__":
    main()
