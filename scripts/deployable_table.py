"""The deployable table: AEMCARL with the simulator's oracle against the lookaheads a robot can run.

Usage: python scripts/deployable_table.py [RESULTS] [--docs]
  RESULTS: the folder of `aemcarl benchmark --suite deployable --out RESULTS` (default results/deployable).
  Prints success per policy and crowd size (500 seeded test cases each), and exact McNemar tests on the
  per-case successes of the pairs that matter (every policy plays the same cases, so the test is paired);
  --docs rewrites the section of docs/guide/robot.md between its markers.
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict
from pathlib import Path

from aemcarl.benchmark.compare import mcnemar_exact
from aemcarl.io import rewrite_section

REPO = Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- deployable table: python scripts/deployable_table.py --docs -->", "<!-- end deployable table -->"
POLICIES = ("aemcarl", "aemcarl_cv", "aemcarl_linear", "aemcarl_mp", "rgl_linear", "mp_rgl_multistep")
LOOKAHEAD = {"aemcarl": "ground truth (oracle)", "aemcarl_cv": "constant velocity",
             "aemcarl_linear": "constant velocity", "aemcarl_mp": "learned", "rgl_linear": "constant velocity",
             "mp_rgl_multistep": "learned"}
PAIRS = (("aemcarl", "aemcarl_cv"), ("aemcarl", "aemcarl_linear"), ("aemcarl", "aemcarl_mp"),
         ("aemcarl_cv", "rgl_linear"), ("aemcarl_cv", "mp_rgl_multistep"), ("aemcarl_linear", "rgl_linear"),
         ("aemcarl_linear", "mp_rgl_multistep"), ("aemcarl_mp", "rgl_linear"), ("aemcarl_mp", "mp_rgl_multistep"))
ALPHA = 0.05


def successes(folder: Path) -> dict[tuple[str, int], dict[int, bool]]:
    """(policy, humans) -> {case: success} from the folder's episodes.jsonl."""
    out: dict[tuple[str, int], dict[int, bool]] = defaultdict(dict)
    for line in (folder / "episodes.jsonl").read_text().splitlines():
        row = json.loads(line)
        out[(row["policy"], row["humans"])][row["case"]] = row["outcome"] == "success"
    return out


def table(folder: Path) -> str:
    """Success rates, then the paired tests, as Markdown."""
    data = successes(folder)
    crowds = sorted({humans for _, humans in data})
    lines = ["| policy | lookahead | " + " | ".join(f"{h} humans" for h in crowds) + " |",
             "|---|---|" + "---|" * len(crowds)]
    for policy in POLICIES:
        cells = [data.get((policy, h), {}) for h in crowds]
        lines.append(f"| {policy} | {LOOKAHEAD[policy]} | "
                     + " | ".join(f"{sum(c.values()) / len(c):.3f} (n={len(c)})" if c else "-" for c in cells) + " |")
    lines += ["", "| A vs B | " + " | ".join(f"{h} humans: A - B (p)" for h in crowds) + " |",
              "|---|" + "---|" * len(crowds)]
    for a, b in PAIRS:
        cells = []
        for h in crowds:
            sa, sb = data.get((a, h), {}), data.get((b, h), {})
            common = sorted(set(sa) & set(sb))
            if not common:
                cells.append("-")
                continue
            only_a = sum(sa[c] and not sb[c] for c in common)
            only_b = sum(sb[c] and not sa[c] for c in common)
            p = mcnemar_exact(only_a, only_b)
            diff = (sum(sa[c] for c in common) - sum(sb[c] for c in common)) / len(common)
            cells.append(f"{diff:+.3f} ({p:.3g}{', significant' if p < ALPHA else ''})")
        lines.append(f"| {a} vs {b} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    """Print the table, or put it between the markers of the robot page (--docs)."""
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    body = table(Path(args[0]) if args else REPO / "results" / "deployable")
    if "--docs" in sys.argv:
        rewrite_section(REPO / "docs" / "guide" / "robot.md", BEGIN, END, body)
    else:
        print(body)


if __name__ == "__main__":
    main()
