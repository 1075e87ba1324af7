"""The paired seeds section of docs/results.md (`aemcarl report seeds`): every training seed on the same cases.

A method is its shipped seeds (`NAME@SEED`; a bare name is a method of one seed), played on the same seeded
cases (the `seeds` suite), so every comparison is paired: two seeds by the exact McNemar test on the
per-case successes, two methods' seed means by the paired bootstrap over the cases (a case's outcome is
shared by every seed's row, so the cases, not the seed-case pairs, are resampled). A seed ensemble
(`NAME@ensemble`: one plan from the mean value of every seed) is its own row, paired with each seed of its
method and with their mean: what planning with all seeds buys over one.
"""

from __future__ import annotations

import itertools
from collections import defaultdict
from pathlib import Path

import numpy as np

from aemcarl.benchmark.compare import case_successes, method_of, paired_success_difference
from aemcarl.benchmark.execute import played_suite
from aemcarl.benchmark.reproduction import RESAMPLES, seed_mean_difference
from aemcarl.errors import ConfigError

ALPHA = 0.05
BEGIN = "<!-- paired seeds table: aemcarl report seeds -->"
END = "<!-- end paired seeds table -->"
INTRO = """## Training seeds, paired

A learned result is a distribution over training seeds. Here every shipped seed of AEMCARL and of SARL
trained by AEMCARL's own command (`sarl_paper`: the same preset, schedule, engine and checkpoint
selection), the seed ensembles (`NAME@ensemble`: one plan from the mean value of the three seeds) and the
shipped RGL-Linear play the same 500 seeded test cases (`aemcarl benchmark --suite seeds --out
results/seeds --workers 2`, then `aemcarl report seeds --results results/seeds`). Differences of two
seeds, or of an ensemble and one seed, are exact McNemar tests on the per-case successes; differences of
two methods' seed means (or of an ensemble and its seeds' mean) are paired bootstrap tests over the cases.
Every seed's rate equals the one its manifest records from `aemcarl evaluate` (a replay of the same seeded
cases plays the same episodes).

"""


def methods(policies: list[str]) -> dict[str, list[str]]:
    """Methods -> their policies, in the order given."""
    out: dict[str, list[str]] = defaultdict(list)
    for policy in policies:
        out[method_of(policy)].append(policy)
    return dict(out)


def suite_order(folder: Path, played: set[str]) -> list[str]:
    """The played policies in the suite's order (its suite.json), any others after them."""
    listed = played_suite(folder).get("policies", [])
    names = [p if isinstance(p, str) else p["name"] for p in listed]
    return [p for p in names if p in played] + sorted(played - set(names))


def _significance(p: float, resamples: int | None = None) -> str:
    shown = f"< {1 / resamples:.0e}" if resamples and p == 0 else f"{p:.3g}"  # a bootstrap resolves 1 / resamples
    return f"{shown}{', significant' if p < ALPHA else ''}"


def _pairs(groups: dict[str, list[str]]) -> list[tuple[str, list[str], str, list[str]]]:
    """The method pairs compared: an ensemble with its own seeds only; any two other methods with each other."""
    ensembles = [m for m in groups if m.endswith("@ensemble")]
    pairs = [(m, groups[m], m.split("@")[0], groups[m.split("@")[0]]) for m in ensembles
             if m.split("@")[0] in groups]
    plain = [(m, s) for m, s in groups.items() if m not in ensembles]
    return pairs + [(a, sa, b, sb) for (a, sa), (b, sb) in itertools.combinations(plain, 2)]


def seeds_table(folder: Path) -> str:
    """Per-seed success with method means, then the paired differences, as Markdown.

    Only the crowd sizes every played policy has played whole are shown (a suite still being played, or played
    with `--only`, says which are pending); a policy with no episode yet is left out.
    """
    data = case_successes(folder)
    groups = methods(suite_order(folder, {policy for policy, _ in data}))
    suite = played_suite(folder)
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
    for name_a, seeds_a, name_b, seeds_b in _pairs(groups):
        if len(seeds_a) > 1 and len(seeds_b) > 1:  # seed i against seed i
            pairs = list(zip(seeds_a, seeds_b, strict=False))
        else:  # a single-seed method (or an ensemble) against each seed of the other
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
    unplayed = [p if isinstance(p, str) else p["name"] for p in suite.get("policies", [])]
    unplayed = [p for p in unplayed if p not in every]
    if unplayed:
        lines += ["", f"Not played yet: {', '.join(unplayed)}."]
    return "\n".join(lines)


def write_seeds_section(page: Path, folder: Path) -> Path:
    """Put the section between its markers of `page` (docs/results.md; kept when the benchmark rewrites it)."""
    if not (Path(folder) / "episodes.jsonl").is_file():
        raise ConfigError(f"--results {str(folder)!r}: holds no episodes.jsonl; play it first with "
                          f"`aemcarl benchmark --suite seeds --out {folder}`")
    body = INTRO + seeds_table(Path(folder))  # read before the page is touched
    page = Path(page)
    if not page.is_file():
        raise ConfigError(f"--out {str(page)!r}: no results page there; write it first with `aemcarl benchmark "
                          "--results-page`")
    from aemcarl.io import rewrite_section

    rewrite_section(page, BEGIN, END, body)
    return page
