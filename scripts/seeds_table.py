"""The seeds table: every training seed of a method on the same seeded cases, and paired tests between methods.

Usage: python scripts/seeds_table.py [RESULTS] [--docs]
  RESULTS: the folder of `aemcarl benchmark --suite seeds --out RESULTS` (default results/seeds).
  Prints each seed's success per crowd size with each method's mean +- std over its seeds, then, for every
  pair of methods, the difference of each seed pair (exact McNemar on the per-case successes: both play the
  same cases) and of the methods' seed means (paired bootstrap over the cases, 10,000 resamples: a case's
  outcome is shared by every seed's row, so the cases, not the seed-case pairs, are resampled). A method
  shipped with one seed (rgl_linear) is paired with every seed of the other. --docs rewrites the section
  between its markers in docs/results.md (kept when `aemcarl benchmark --results-page` regenerates the page).
"""

from __future__ import annotations

import itertools
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from aemcarl.benchmark.compare import case_successes, paired_success_difference
from aemcarl.benchmark.reproduction import RESAMPLES, seed_mean_difference
from aemcarl.io import rewrite_section

REPO = Path(__file__).resolve().parents[1]
ALPHA = 0.05
BEGIN = "<!-- paired seeds table: python scripts/seeds_table.py --docs -->"
END = "<!-- end paired seeds table -->"
INTRO = """## Training seeds, paired

A learned result is a distribution over training seeds. Here every shipped seed of AEMCARL and of SARL
trained by AEMCARL's own command (`sarl_paper`: the same preset, schedule, engine and checkpoint
selection), and the shipped RGL-Linear, play the same 500 seeded test cases (`aemcarl benchmark --suite
seeds --out results/seeds --workers 2`, then `python scripts/seeds_table.py --docs`). Differences of two
seeds are exact McNemar tests on the per-case successes; differences of two methods' seed means are
paired bootstrap tests over the cases. Every rate equals the one the checkpoint's manifest records from
`aemcarl evaluate` (a replay of the same seeded cases plays the same episodes).

"""


def methods(policies: list[str]) -> dict[str, list[str]]:
    """Methods -> their policies, in the order given (NAME@SEED grouped under NAME; a bare name is its own method)."""
    out: dict[str, list[str]] = defaultdict(list)
    for policy in policies:
        out[policy.split("@")[0]].append(policy)
    return dict(out)


def suite_order(folder: Path, played: set[str]) -> list[str]:
    """The played policies in the suite's order (its suite.json), any others after them."""
    listed = json.loads((folder / "suite.json").read_text())["policies"] if (folder / "suite.json").is_file() else []
    names = [p if isinstance(p, str) else p["name"] for p in listed]
    return [p for p in names if p in played] + sorted(played - set(names))


def _significance(p: float, resamples: int | None = None) -> str:
    shown = f"< {1 / resamples:.0e}" if resamples and p == 0 else f"{p:.3g}"  # a bootstrap resolves 1 / resamples
    return f"{shown}{', significant' if p < ALPHA else ''}"


def table(folder: Path) -> str:
    """Per-seed success with method means, then the paired differences, as Markdown."""
    data = case_successes(folder)
    groups = methods(suite_order(folder, {policy for policy, _ in data}))
    suite = json.loads((folder / "suite.json").read_text()) if (folder / "suite.json").is_file() else {}
    cases = suite.get("cases")
    every = [policy for members in groups.values() for policy in members]
    played = sorted({humans for _, humans in data} | set(suite.get("humans", [])))
    crowds = [h for h in played if cases is None or all(len(data.get((p, h), {})) == cases for p in every)]
    if not crowds:
        return "No crowd size has been played by every policy yet."
    header = "| " + " | ".join(f"{h} humans" for h in crowds) + " |"
    lines = ["| policy | seeds |" + header[1:], "|---|---|" + "---|" * len(crowds)]

    def rate(policy: str, humans: int) -> float | None:
        cell = data.get((policy, humans), {})
        return sum(cell.values()) / len(cell) if len(cell) else None

    for method, members in groups.items():
        for policy in members:
            lines.append(f"| {policy} | 1 | " + " | ".join(
                "-" if (r := rate(policy, h)) is None else f"{r:.3f} (n={len(data[(policy, h)])})"
                for h in crowds) + " |")
        if len(members) > 1:
            cells = []
            for h in crowds:
                rates = [r for p in members if (r := rate(p, h)) is not None]
                cells.append(f"**{np.mean(rates):.3f} +- {np.std(rates, ddof=1):.3f}**" if len(rates) > 1 else "-")
            lines.append(f"| **{method}** (mean +- std) | {len(members)} | " + " | ".join(cells) + " |")
    lines += ["", "| A vs B | " + " | ".join(f"{h} humans: A - B (p)" for h in crowds) + " |",
              "|---|" + "---|" * len(crowds)]
    for (name_a, seeds_a), (name_b, seeds_b) in itertools.combinations(groups.items(), 2):
        if len(seeds_a) > 1 and len(seeds_b) > 1:  # seed i against seed i
            pairs = list(zip(seeds_a, seeds_b, strict=False))
        else:  # a single-seed method against each seed of the other
            pairs = [(a, b) for a in seeds_a for b in seeds_b]
        for a, b in pairs:
            cells = []
            for h in crowds:
                paired = paired_success_difference(data.get((a, h), {}), data.get((b, h), {}))
                cells.append("-" if paired is None else f"{paired[0]:+.3f} ({_significance(paired[1])})")
            lines.append(f"| {a} vs {b} | " + " | ".join(cells) + " |")
        if len(seeds_a) > 1 or len(seeds_b) > 1:
            cells = []
            for h in crowds:  # the reproduction page's test: paired bootstrap of the seed means over the cases
                paired = seed_mean_difference([data.get((p, h), {}) for p in seeds_a],
                                              [data.get((p, h), {}) for p in seeds_b])
                cells.append("-" if paired is None else
                             f"**{paired[0]:+.3f}** ({_significance(paired[1], RESAMPLES)})")
            lines.append(f"| **{name_a} vs {name_b}** (seed means) | " + " | ".join(cells) + " |")
    pending = [h for h in played if h not in crowds]
    if pending:
        lines += ["", f"Not yet played by every policy (resumable, left out above): "
                      f"{', '.join(map(str, pending))} humans."]
    return "\n".join(lines)


def main() -> None:
    """Print the table, or put it between its markers in docs/results.md (--docs)."""
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    folder = Path(args[0]) if args else REPO / "results" / "seeds"
    if not (folder / "episodes.jsonl").is_file():
        print(f"{str(folder)!r} holds no episodes.jsonl: run `aemcarl benchmark --suite seeds --out {folder}` first",
              file=sys.stderr)
        sys.exit(2)
    body = table(folder)
    if "--docs" in sys.argv[1:]:
        rewrite_section(REPO / "docs" / "results.md", BEGIN, END, INTRO + body)
    else:
        print(body)


if __name__ == "__main__":
    main()
