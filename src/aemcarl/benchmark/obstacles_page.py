"""The `obstacles` suite's section of docs/results.md: every scene and crowd, wall hits, the ceiling, the targets.

Written by `aemcarl report obstacles` from a results folder of `aemcarl benchmark --suite obstacles`, between
its marker lines on the results page, so a regeneration of the page by `aemcarl benchmark --results-page` keeps
it. The targets are those the obstacle-trained AEMCARL is held to; a policy trained as several seeds
(`NAME@SEED`) is judged on its seed mean, with the spread beside it.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aemcarl.benchmark.compare import case_successes, paired_success_difference
from aemcarl.benchmark.execute import episode_rows, played_suite, under_older_wall_rules
from aemcarl.benchmark.report import label
from aemcarl.errors import ConfigError

SCENES = ("corridor", "doorway", "pillars", "circle_obstacles", "room")
SUCCESS_TARGETS = {("corridor", 10): 0.95, ("doorway", 10): 0.95, ("corridor", 20): 0.90, ("doorway", 20): 0.90}
"""(scene, humans) -> the least success of the obstacle-trained AEMCARL (its seed mean)."""
WALL_LIMIT = 0.01
"""The most wall collisions (share of episodes) the obstacle-trained AEMCARL may have in any cell."""
JUDGED = ("aemcarl_obstacles", "sarl_obstacles")
"""The obstacle-trained policies the targets are checked for (AEMCARL's are the issue's; SARL's for comparison)."""
BEGIN = "<!-- obstacles table: aemcarl report obstacles -->"
END = "<!-- end obstacles table -->"
FIGURES = Path("figures") / "obstacles"
SUCCESS_FIGURE = "success_vs_humans.png"
"""The section's figure: success against crowd size, a panel per scene."""


@dataclass(frozen=True)
class Cell:
    """One policy's (or one seed mean's) figures in one scene at one crowd size."""

    success: float
    collision: float
    wall: float
    spread: float | None = None  # standard deviation of success over the seeds; None for one run
    episodes: int | None = None
    """Episodes played (the fewest of the seeds'); the suite's cases once the cell is whole."""
    cases: int | None = None
    """The suite's cases a cell: a cell still being played says how far it is."""

    @property
    def partial(self) -> bool:
        """Whether the cell has fewer episodes than the suite's cases (its benchmark is still running)."""
        return self.episodes is not None and self.cases is not None and self.episodes < self.cases

    def text(self) -> str:
        """The table cell: success (+- seed spread) (collision, wall collisions[; n of N played])."""
        spread = f" +- {self.spread:.2f}" if self.spread is not None else ""
        played = f"; {self.episodes} of {self.cases} played" if self.partial else ""
        return f"{self.success:.3f}{spread} ({self.collision:.2f}, {self.wall:.2f}{played})"


def base_name(policy: str) -> str:
    """`aemcarl_obstacles@1` -> `aemcarl_obstacles`; a name without a seed is its own base."""
    base, at, seed = policy.partition("@")
    return base if at and seed.isdigit() else policy


def cells(rows: list[dict]) -> dict[tuple[str, str, int], Cell]:
    """{(policy, scene, humans): Cell} of a suite summary's rows, plus a seed mean under each `NAME@SEED`'s base."""
    out: dict[tuple[str, str, int], Cell] = {}
    seeded: dict[tuple[str, str, int], list[dict]] = {}
    cases = max((r.get("n_episodes", 0) for r in rows), default=0) or None  # the suite's cases: its whole cells'
    for r in rows:
        key = (r["policy"], r["scenario"], r["humans"])
        out[key] = Cell(r["success_rate"], r["collision_rate"], r.get("collision_obstacle_rate", 0.0),
                        episodes=r.get("n_episodes"), cases=cases)
        if base_name(r["policy"]) != r["policy"]:
            seeded.setdefault((base_name(r["policy"]), r["scenario"], r["humans"]), []).append(r)
    for key, group in seeded.items():
        if key not in out:  # one seed so far: its own figures, no spread
            out[key] = Cell(*(float(np.mean([r[m] if m in r else 0.0 for r in group]))
                              for m in ("success_rate", "collision_rate", "collision_obstacle_rate")),
                            spread=float(np.std([r["success_rate"] for r in group])) if len(group) > 1 else None,
                            episodes=min((r.get("n_episodes", 0) for r in group), default=None), cases=cases)
    return out


def figure_rows(rows: list[dict], ceilings: dict[tuple[str, int], float]) -> list[dict]:
    """The rows the success figure draws, with the ceiling of their scene and crowd where it has been computed.

    Each policy once: one trained with seeds (`NAME@SEED` rows) as its seed mean, the interval its seeds' range.
    """
    drawn = [dict(r) for r in rows if base_name(r["policy"]) == r["policy"]]
    seeded: dict[tuple[str, str, int], list[dict]] = {}
    for r in rows:
        if base_name(r["policy"]) != r["policy"]:
            seeded.setdefault((base_name(r["policy"]), r["scenario"], r["humans"]), []).append(r)
    for (policy, _, _), group in seeded.items():
        rates = [r["success_rate"] for r in group]
        drawn.append({**group[0], "policy": policy, "success_rate": float(np.mean(rates)),
                      "success_rate_ci": [min(rates), max(rates)]})
    for r in drawn:
        r.pop("ceiling", None)
        if (r["scenario"], r["humans"]) in ceilings:
            r["ceiling"] = ceilings[(r["scenario"], r["humans"])]
    return drawn


def success_figure(rows: list[dict], ceilings: dict[tuple[str, int], float], path: Path) -> Path | None:
    """Success against crowd size, a panel per scene (`report.plot_versus_humans`), from `figure_rows`."""
    from aemcarl.benchmark.report import plot_versus_humans

    return plot_versus_humans(figure_rows(rows, ceilings), "success_rate", "success rate", path)


def scene_ceilings(humans: list[int], cases: int, cache: Path | None = None) -> dict[tuple[str, int], float]:
    """{(scene, humans): clairvoyant ceiling} of the suite's cases that the ceiling cache holds whole (no search)."""
    from aemcarl.evaluate.ceiling import cached_ceiling
    from aemcarl.sim.config import make_config

    found = {}
    for scene in SCENES:
        for n in humans:
            cfg = make_config("paper", scenario=scene, train_scenario=scene, robot_visible=False, human_num=n)
            value = cached_ceiling(cfg, range(cases), 0.0, cache=cache)
            if value is not None:
                found[(scene, n)] = value
    return found


def scene_outcomes(folder: Path) -> dict[tuple[str, str, int], dict[int, bool]]:
    """{(policy, scene, humans): {case: success}} from a results folder's episode records."""
    return case_successes(folder, key=lambda row: (row["policy"], row["scenario"], row["humans"]))


def suite_policies(folder: Path) -> list[str]:
    """The policies the folder's suite lists (its `suite.json`, written by the benchmark); none without one."""
    return list(played_suite(Path(folder)).get("policies", []))


def older_wall_rules(folder: Path) -> list[str]:
    """The learned policies with episodes among walls played under other wall rules than the planners' now."""
    return sorted({row["policy"] for row in episode_rows(Path(folder))
                   if row["scenario"] in SCENES and under_older_wall_rules(row)})


def target_lines(table: dict[tuple[str, str, int], Cell], humans: list[int],
                 outcomes: dict[tuple[str, str, int], dict[int, bool]]) -> list[str]:
    """The targets, measured, for each obstacle-trained policy the suite played (paired with ORCA case by case)."""
    lines = []
    for policy in (p for p in JUDGED if any(k[0] == p for k in table)):
        lines += [f"#### {label(policy)} against the targets", "",
                  "| target | measured | verdict |", "|---|---|---|"]
        for (scene, n), least in SUCCESS_TARGETS.items():
            cell = table.get((policy, scene, n))
            if cell is None:
                lines.append(f"| success >= {least:.2f}, {scene}, {n} humans | not played | - |")
                continue
            verdict = "met" if cell.success >= least else f"short by {least - cell.success:.3f}"
            if cell.partial:
                verdict = f"so far {verdict} (the cell is still being played)"
            lines.append(f"| success >= {least:.2f}, {scene}, {n} humans | {cell.text()} | {verdict} |")
        above, played, worst, unfinished = [], 0, [], False
        for scene in SCENES:
            for n in humans:
                cell, orca = table.get((policy, scene, n)), table.get(("orca", scene, n))
                if cell is None or orca is None:
                    continue
                played += 1
                unfinished = unfinished or cell.partial
                worst.append((cell.wall, scene, n))
                if cell.success > orca.success:
                    above.append((scene, n))
        if played:
            so_far = "so far " if unfinished else ""  # some cells are still being played
            below = [f"{s} {n}" for s in SCENES for n in humans
                     if (policy, s, n) in table and ("orca", s, n) in table and (s, n) not in above]
            runs = [name for name, _, _ in outcomes if base_name(name) == policy]  # the policy, or each of its seeds
            pairs = [paired_success_difference(outcomes[(name, s, n)], outcomes[("orca", s, n)])
                     for name in dict.fromkeys(runs) for s in SCENES for n in humans
                     if (name, s, n) in outcomes and ("orca", s, n) in outcomes]
            p_max = max((pair[1] for pair in pairs if pair), default=float("nan"))
            lines.append(f"| above ORCA in every cell | {len(above)} of {played} cells above"
                         + (f" (not: {', '.join(below)})" if below else "")
                         + (f"; largest paired p {p_max:.2g}" if np.isfinite(p_max) else "")
                         + f" | {so_far}{'met' if len(above) == played else 'not met'} |")
            wall, scene, n = max(worst, key=lambda item: item[0])  # the first of the worst cells
            lines.append(f"| wall collisions <= {WALL_LIMIT:.2f} in every cell | at most {wall:.3f} ({scene}, "
                         f"{n} humans) | {so_far}{'met' if wall <= WALL_LIMIT else 'not met'} |")
        lines.append("")
    return lines


def scene_rows(folder: Path) -> list[dict]:
    """The summary rows of a results folder's cells in the obstacle scenes; a one-line error without any."""
    summary_path = Path(folder) / "summary.json"
    if not summary_path.is_file():
        raise ConfigError(f"--results {str(folder)!r}: no summary.json there; run `aemcarl benchmark --suite "
                          f"obstacles --out {folder}` first")
    rows = [r for r in json.loads(summary_path.read_text())["cells"] if r["scenario"] in SCENES]
    if not rows:
        raise ConfigError(f"--results {str(folder)!r}: no cell of the scenes {', '.join(SCENES)}")
    return rows


def obstacles_section(folder: Path, ceilings: dict[tuple[str, int], float] | None = None,
                      figure: str | None = None) -> str:
    """The section's Markdown: a table per scene (success (collision, wall hits) per policy and crowd), the targets.

    `figure`: the success figure's link, relative to the page, where one was drawn.
    """
    rows = scene_rows(folder)
    table = cells(rows)
    humans = sorted({r["humans"] for r in rows})
    cases = max(r["n_episodes"] for r in rows)
    policies = list(dict.fromkeys(p for p, _, _ in table))
    seeded = [p for p in policies if any(base_name(q) == p and q != p for q in policies)]
    policies = [p for p in policies if p not in seeded] + seeded  # a seed mean after its seeds
    ceilings = ceilings or {}
    lines = ["## Crowds between walls", "",
             f"Every scene with static obstacles at {' / '.join(map(str, humans))} ORCA humans, {cases} test cases a "
             "cell, invisible robot, paper preset (20 s; the robot's route is 8 m in every scene), the same seeded "
             "cases for every policy: `aemcarl benchmark --suite obstacles --out results/obstacles`, then "
             "`aemcarl report obstacles --results results/obstacles`. A cell is success (collision, wall "
             "collisions), collisions counting the wall hits; a `NAME` row under its `NAME@SEED` rows is their "
             "mean +- standard deviation over the seeds (while one seed is shipped, that seed). The pre-obstacle "
             "checkpoints cannot see walls (their lookahead still refuses a step into one); the ceiling row is the "
             "clairvoyant planner's verified "
             "achievable success on the same cases where it has been computed (a lower bound: a case whose search "
             "ran out of its budget counts as unsolved; `aemcarl ceiling --preset paper "
             f"--scenario SCENE --humans N --cases {cases}`).", ""]
    played = {r["policy"] for r in rows}
    older = [p for p in older_wall_rules(Path(folder)) if p in played]  # the suite's now
    if older:
        lines += [f"Played under older wall rules (before the planners refused a wall while a free move exists; "
                  f"a rerun of the benchmark replays them): {', '.join(label(p) for p in older)}.", ""]
    unplayed = [p for p in suite_policies(Path(folder)) if p not in played]
    if unplayed:
        lines += [f"Listed by the suite but not played in this folder yet (`aemcarl benchmark --suite obstacles "
                  f"--only NAME` plays one): {', '.join(label(p) for p in unplayed)}.", ""]
    for scene in SCENES:
        if not any(k[1] == scene for k in table):
            continue
        lines += [f"### {scene}", "", "| policy | " + " | ".join(f"{n} humans" for n in humans) + " |",
                  "|---" * (len(humans) + 1) + "|"]
        for p in policies:
            if any((p, scene, n) in table for n in humans):
                lines.append(f"| {label(p)} | " + " | ".join(table[(p, scene, n)].text() if (p, scene, n) in table
                                                             else "-" for n in humans) + " |")
        if any((scene, n) in ceilings for n in humans):
            lines.append("| **ceiling** (clairvoyant) | " + " | ".join(
                f"{ceilings[(scene, n)]:.3f}" if (scene, n) in ceilings else "-" for n in humans) + " |")
        lines.append("")
    if figure is not None:
        lines += [f"![Success against crowd size in every scene: a policy trained with seeds at its seed mean, its "
                  f"bar spanning its seeds; the others with their 95% interval; the ceiling dashed where computed]"
                  f"({figure})", ""]
    lines += target_lines(table, humans, scene_outcomes(Path(folder)))
    failures = sorted((Path(folder) / "failures").glob("*"))
    if failures:
        lines += ["Failed episodes, drawn (each policy's first failures in the suite's render scene):", ""]
        lines += [f"- [{f.stem}]({(FIGURES / f.name).as_posix()})" for f in failures]
        lines.append("")
    return "\n".join(lines)


def write_obstacles_section(page: Path, folder: Path, ceilings: dict[tuple[str, int], float] | None = None) -> Path:
    """Write the section into `page` between its markers (added before the figures the first time), with figures."""
    rows = scene_rows(folder)  # a folder without the suite's cells fails here, before the page is touched
    page = Path(page)
    if not page.is_file():
        raise ConfigError(f"--out {str(page)!r}: no results page there; write it first with `aemcarl benchmark "
                          "--results-page`")
    text = page.read_text()
    if BEGIN not in text:
        head, figures, tail = text.partition("\n## Figures\n")
        page.write_text(f"{head}\n{BEGIN}\n{END}\n{figures}{tail}" if figures else f"{text}\n{BEGIN}\n{END}\n")
    target = page.parent / FIGURES
    shutil.rmtree(target, ignore_errors=True)
    target.mkdir(parents=True)
    for figure in sorted((Path(folder) / "failures").glob("*")):
        shutil.copy2(figure, target / figure.name)
    drawn = success_figure(rows, ceilings or {}, target / SUCCESS_FIGURE)  # None: one crowd size
    body = obstacles_section(folder, ceilings, (FIGURES / SUCCESS_FIGURE).as_posix() if drawn else None)
    from aemcarl.io import rewrite_section

    rewrite_section(page, BEGIN, END, body)
    return page
