"""Difference of two benchmark runs per cell and metric, with a two-sided significance test.

Rates use the two-proportion z-test (pooled); means and pooled ratios use a z-test on the
difference with each side's standard error taken from its 95% interval (half-width / 1.96).
With the hundreds of episodes of a suite the normal approximation is close; for a handful of
episodes read the p-values as rough.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from aemcarl.errors import ConfigError
from aemcarl.evaluate.metrics import Z95

RATES = ("success_rate", "collision_rate", "timeout_rate")
MEANS = ("nav_time", "discounted_return", "danger_frequency", "min_separation", "path_length", "intrusion_share",
         "jerk")


def _p_two_sided(z: float) -> float:
    return math.erfc(abs(z) / math.sqrt(2))


def rate_test(k_a: int, n_a: int, k_b: int, n_b: int) -> float:
    """p-value of equal rates k_a / n_a and k_b / n_b (pooled two-proportion z-test)."""
    if n_a == 0 or n_b == 0:
        return float("nan")
    pooled = (k_a + k_b) / (n_a + n_b)
    se = math.sqrt(pooled * (1 - pooled) * (1 / n_a + 1 / n_b))
    if se == 0:
        return 1.0
    return _p_two_sided((k_b / n_b - k_a / n_a) / se)


def mean_test(a: float, ci_a: list[float], b: float, ci_b: list[float]) -> float:
    """p-value of equal means from two estimates and their 95% intervals."""
    values = (a, b, *ci_a, *ci_b)
    if any(v is None or not math.isfinite(v) for v in values):
        return float("nan")
    se = math.hypot((ci_a[1] - ci_a[0]) / (2 * Z95), (ci_b[1] - ci_b[0]) / (2 * Z95))
    if se == 0:
        return 1.0 if a == b else 0.0
    return _p_two_sided((b - a) / se)


def load_summary(path: str | Path) -> dict:
    """summary.json of a results folder (or the file itself)."""
    path = Path(path)
    file = path / "summary.json" if path.is_dir() else path
    if not file.is_file():
        raise ConfigError(f"{str(path)!r} is not a benchmark results folder (no summary.json)")
    return json.loads(file.read_text())


def compare(a: dict, b: dict, alpha: float = 0.05) -> list[dict]:
    """Rows (cell, metric, a, b, difference b - a, p, significant) for the cells both runs hold."""
    cells_b = {row["cell"]: row for row in b["cells"]}
    out = []
    for row_a in a["cells"]:
        row_b = cells_b.get(row_a["cell"])
        if row_b is None:
            continue
        n_a, n_b = row_a["n_episodes"], row_b["n_episodes"]
        for metric in RATES + MEANS:
            va, vb = row_a.get(metric), row_b.get(metric)
            if metric in RATES:
                p = rate_test(round(va * n_a), n_a, round(vb * n_b), n_b)
            else:
                p = mean_test(va, row_a[f"{metric}_ci"], vb, row_b[f"{metric}_ci"])
            diff = vb - va if va is not None and vb is not None else float("nan")
            out.append({"cell": row_a["cell"], "metric": metric, "a": va, "b": vb, "difference": diff, "p": p,
                        "significant": bool(math.isfinite(p) and p < alpha)})
    return out


def format_comparison(rows: list[dict]) -> str:
    """A Markdown table of `compare`'s rows (significant differences marked *)."""
    lines = ["| cell | metric | A | B | B - A | p |", "|---|---|---|---|---|---|"]
    for r in rows:
        def fmt(v: float | None) -> str:
            return "-" if v is None or not math.isfinite(v) else f"{v:.3f}"
        mark = " *" if r["significant"] else ""
        lines.append(f"| {r['cell']} | {r['metric']} | {fmt(r['a'])} | {fmt(r['b'])} | {fmt(r['difference'])}{mark} | "
                     f"{fmt(r['p'])} |")
    return "\n".join(lines)
