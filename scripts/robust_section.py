"""The robust suites' section of docs/results.md: success per crowd, scenario and human model, failures drawn.

Usage: python scripts/robust_section.py [RESULTS ...] [--docs]
  RESULTS: the folders of `aemcarl benchmark --suite robust` and `--suite robust_mix` (default
  results/robust and results/robust_mix), each with the summary.json the benchmark wrote. Prints, per
  scenario and human model, success (collision, froze > 5 s) per policy and crowd size, then the replay of
  each recording; a cell both suites play (circle crossing, 20 ORCA humans) is the same seeded episodes and
  shown once. --docs rewrites the section between its markers in docs/results.md (kept when `aemcarl
  benchmark --results-page` regenerates the page) and copies the failure figures (`[render] failures`) to
  docs/figures/robust/failures/.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

from aemcarl.benchmark.report import label
from aemcarl.io import rewrite_section

REPO = Path(__file__).resolve().parents[1]
BEGIN = "<!-- robust table: python scripts/robust_section.py --docs -->"
END = "<!-- end robust table -->"
FIGURES = Path("figures") / "robust" / "failures"
INTRO = """## Robust crowds

Dense, mixed and recorded crowds: the crowd-size sweep on the circle and the replay of each shipped
recording (`aemcarl benchmark --suite robust --out results/robust --workers 2`), and the kinds of crowd
at 20 humans, circle and square crossing and the lively crowd, each with ORCA and social-force humans
(`aemcarl benchmark --suite robust_mix --out results/robust_mix --workers 2`); then `python
scripts/robust_section.py --docs`. 100 test cases per cell, the same seeded cases for every policy,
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


def main() -> None:
    """Print the section, or write it (and the failure figures) into docs/ (--docs)."""
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    folders = [Path(a) for a in args] or [REPO / "results" / "robust", REPO / "results" / "robust_mix"]
    for folder in folders:
        if not (folder / "summary.json").is_file():
            print(f"{str(folder)!r} holds no summary.json: run `aemcarl benchmark --suite {folder.name} --out "
                  f"{folder}` first", file=sys.stderr)
            sys.exit(2)
    body = section(merged([json.loads((folder / "summary.json").read_text()) for folder in folders]))
    failures = sorted(figure for folder in folders for figure in (folder / "failures").glob("*.png"))
    if "--docs" not in sys.argv[1:]:
        print(body + "\n" + failure_links(failures))
        return
    target = REPO / "docs" / FIGURES
    shutil.rmtree(target, ignore_errors=True)
    target.mkdir(parents=True)
    for figure in failures:
        shutil.copy2(figure, target / figure.name)
    rewrite_section(REPO / "docs" / "results.md", BEGIN, END, INTRO + body + "\n" + failure_links(failures))


if __name__ == "__main__":
    main()
