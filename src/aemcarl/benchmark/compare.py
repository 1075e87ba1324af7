"""Difference of two benchmark runs per cell and metric, with a two-sided significance test.

Both runs of a suite play the same seeded cases, so the tests are paired by case whenever both
results folders hold their episode records (`episodes.jsonl`): McNemar's exact test on per-case
outcomes (success, collision, timeout), and a paired bootstrap (10,000 resamples of the common
cases, fixed seed) on the means and pooled ratios; navigation time and path length are compared on
the cases both runs succeed in. Without episode records (a bare summary.json) it falls back to
unpaired tests: the two-proportion z-test for rates and a z-test on the difference of means with
each side's standard error taken from its 95% interval.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Hashable
from pathlib import Path

import numpy as np

from aemcarl.benchmark.execute import episode_rows
from aemcarl.errors import ConfigError
from aemcarl.evaluate.metrics import Z95
from aemcarl.sim.config import OBSTACLE_SCENES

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


def mcnemar_exact(only_a: int, only_b: int) -> float:
    """Two-sided exact McNemar p-value from the discordant pairs (event in A only, in B only)."""
    n = only_a + only_b
    if n == 0:
        return 1.0
    k = min(only_a, only_b)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2**n
    return min(1.0, 2 * tail)


def paired_bootstrap(a: np.ndarray, b: np.ndarray, statistic: Callable[[np.ndarray], float],
                     resamples: int = 10_000, seed: int = 0) -> float:
    """Two-sided p-value of statistic(b) - statistic(a) = 0, resampling the paired rows (axis 0) together."""
    if len(a) < 2:
        return float("nan")
    rng = np.random.default_rng(seed)
    index = rng.integers(0, len(a), size=(resamples, len(a)))
    diffs = np.array([statistic(b[i]) - statistic(a[i]) for i in index])
    diffs = diffs[np.isfinite(diffs)]
    if len(diffs) == 0:
        return float("nan")
    if np.all(diffs == 0):
        return 1.0
    return float(min(1.0, 2 * min((diffs <= 0).mean(), (diffs >= 0).mean())))


def _pooled(column: int) -> Callable[[np.ndarray], float]:
    def ratio(rows: np.ndarray) -> float:
        steps = rows[:, 0].sum()
        return float(rows[:, column].sum() / steps) if steps else float("nan")
    return ratio


def _mean(rows: np.ndarray) -> float:
    return float(rows[:, 0].mean()) if len(rows) else float("nan")


def method_of(policy: str) -> str:
    """The method a played policy is a seed of: `aemcarl@1` -> `aemcarl`; `aemcarl@ensemble` is its own."""
    name, _, seed = policy.partition("@")
    return name if seed.isdigit() else policy


def by_policy_and_crowd(row: dict) -> tuple[str, int]:
    """The default key of `case_successes`: (policy, humans)."""
    return row["policy"], row["humans"]


def case_successes(folder: str | Path, key: Callable[[dict], Hashable | None] = by_policy_and_crowd
                   ) -> dict:
    """{key(row): {case: success}} from a results folder's episode records; rows keyed None are left out.

    What every paired table reads (the ceiling and obstacles sections, the reproduction page, scripts/).
    With the default key, cells that differ in anything but policy and crowd size collide.
    """
    out: dict = {}
    for row in episode_rows(Path(folder)):
        group = key(row)
        if group is not None:
            out.setdefault(group, {})[row["case"]] = row["outcome"] == "success"
    return out


def paired_success_difference(a: dict[int, bool], b: dict[int, bool]) -> tuple[float, float] | None:
    """A's success rate minus B's on the cases both played ({case: success} each), and its exact McNemar p.

    None when they share no case.
    """
    common = set(a) & set(b)
    if not common:
        return None
    only_a = sum(a[c] and not b[c] for c in common)
    only_b = sum(b[c] and not a[c] for c in common)
    return (only_a - only_b) / len(common), mcnemar_exact(only_a, only_b)


def compare_paired(a: list[dict], b: list[dict], alpha: float = 0.05) -> list[dict]:
    """Rows like `compare`'s from two runs' episode records, every test paired by (cell, case)."""
    by_cell_b: dict[str, dict[int, dict]] = {}
    for row in b:
        by_cell_b.setdefault(row["cell"], {})[row["case"]] = row
    cells_a: dict[str, dict[int, dict]] = {}
    for row in a:
        cells_a.setdefault(row["cell"], {})[row["case"]] = row
    out = []
    for cell, rows_a in cells_a.items():
        rows_b = by_cell_b.get(cell)
        if rows_b is None:
            continue
        cases = sorted(set(rows_a) & set(rows_b))
        pa, pb = [rows_a[c] for c in cases], [rows_b[c] for c in cases]

        def add(metric: str, va: float, vb: float, p: float, test: str, pairs: int, cell: str = cell) -> None:
            out.append({"cell": cell, "metric": metric, "a": va, "b": vb, "difference": vb - va, "p": p,
                        "significant": bool(math.isfinite(p) and p < alpha), "test": test, "pairs": pairs})

        events = {"success_rate": lambda r: r["outcome"] == "success",
                  "collision_rate": lambda r: r["outcome"] == "collision",
                  "timeout_rate": lambda r: r["outcome"] == "timeout"}
        if pa and pa[0]["scenario"] in OBSTACLE_SCENES:  # the wall hits among the collisions
            events["collision_obstacle_rate"] = lambda r: bool(r.get("obstacle_collision"))
        for metric, happened in events.items():
            xa, xb = np.array([happened(r) for r in pa]), np.array([happened(r) for r in pb])
            p = mcnemar_exact(int((xa & ~xb).sum()), int((~xa & xb).sum()))
            add(metric, float(xa.mean()), float(xb.mean()), p, "McNemar exact", len(cases))
        both = [i for i, (ra, rb) in enumerate(zip(pa, pb, strict=True))
                if ra["outcome"] == "success" and rb["outcome"] == "success"]
        for metric, key, subset in (("nav_time", "time", both), ("path_length", "path_length", both),
                                    ("discounted_return", "discounted_return", range(len(cases))),
                                    ("jerk", "jerk", range(len(cases)))):
            xa = np.array([[pa[i][key]] for i in subset], dtype=float).reshape(-1, 1)
            xb = np.array([[pb[i][key]] for i in subset], dtype=float).reshape(-1, 1)
            add(metric, _mean(xa), _mean(xb), paired_bootstrap(xa, xb, _mean), "paired bootstrap", len(xa))
        for metric, key in (("danger_frequency", "danger_steps"), ("intrusion_share", "intrusion_steps")):
            xa = np.array([[r["steps"], r[key]] for r in pa], dtype=float)
            xb = np.array([[r["steps"], r[key]] for r in pb], dtype=float)
            add(metric, _pooled(1)(xa), _pooled(1)(xb), paired_bootstrap(xa, xb, _pooled(1)), "paired bootstrap",
                len(cases))
    return out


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
                        "significant": bool(math.isfinite(p) and p < alpha), "test": "unpaired z",
                        "pairs": None})
    return out


def format_comparison(rows: list[dict]) -> str:
    """A Markdown table of `compare`'s rows (significant differences marked *)."""
    lines = ["| cell | metric | A | B | B - A | p | test (pairs) |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        def fmt(v: float | None) -> str:
            return "-" if v is None or not math.isfinite(v) else f"{v:.3f}"
        mark = " *" if r["significant"] else ""
        pairs = f" ({r['pairs']})" if r.get("pairs") is not None else ""
        lines.append(f"| {r['cell']} | {r['metric']} | {fmt(r['a'])} | {fmt(r['b'])} | {fmt(r['difference'])}{mark} | "
                     f"{fmt(r['p'])} | {r.get('test', '')}{pairs} |")
    return "\n".join(lines)
