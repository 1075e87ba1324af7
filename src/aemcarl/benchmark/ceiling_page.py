"""The ceiling page (`aemcarl report ceiling`): achievable success per setting and margin, beside the policies'.

Settings: the paper preset with an invisible robot among ORCA humans at 5 to 30 people (500 test
cases each) and each shipped recording (200 replayed crossings); margins 0, 0.1 and 0.2 m. Every
number comes from `aemcarl.evaluate.ceiling` (cached: a second call only reads). Policies' success
comes from benchmark result folders (`summary.json` of `aemcarl benchmark`), matched cell by cell,
and is shown as a share of the ceiling at zero margin (the protocol's own rule).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from aemcarl.benchmark.compare import case_successes
from aemcarl.benchmark.report import KEPT_SECTION
from aemcarl.errors import ConfigError
from aemcarl.evaluate.ceiling import compute_ceiling, progress_bar
from aemcarl.plan.clairvoyant import DEFAULT_EXPANSIONS
from aemcarl.sim.config import SimConfig, make_config

CROWDS = (5, 10, 15, 20, 25, 30)
RECORDINGS = ("eth_univ", "ucy_zara01")
MARGINS = (0.0, 0.1, 0.2)


@dataclass(frozen=True)
class Setting:
    """One case set of the page."""

    label: str
    humans: int | None
    recording: str | None
    cases: int
    preset: str = "paper"

    def config(self) -> SimConfig:
        """The simulator config of the setting (its preset, invisible robot)."""
        if self.recording is not None:
            return make_config(self.preset, scenario="replay", train_scenario="replay", recording=self.recording)
        return make_config(self.preset, human_num=self.humans)


SETTINGS = (*(Setting(f"{n} humans", n, None, 500) for n in CROWDS),
            *(Setting(f"replay {name}", None, name, 200) for name in RECORDINGS))
CROWDNAV_SETTINGS = tuple(Setting(f"{n} humans", n, None, 500, preset="crowdnav") for n in (5, 10, 15, 20))
"""CrowdNav's own preset (0.25 s steps, 25 s limit), where its four checkpoints were trained and tested."""
CROWDNAV_PROTOCOL = {"time_step": 0.25, "time_limit": 25.0, "scenario": "circle_crossing", "human_policy": "orca",
                     "robot_visible": False, "kinematics": "holonomic"}


def ceiling_rows(settings: tuple[Setting, ...] = SETTINGS, margins: tuple[float, ...] = MARGINS, workers: int = 1,
                 cache: Path | None = None, progress: bool = True, only_cached: bool = False) -> list[dict]:
    """One row per (setting, margin): the ceiling summary (computing only what the cache lacks).

    With `only_cached` nothing is searched: a (setting, margin) the cache does not hold whole gets a row
    without figures (`ceiling` None), so a page can be written while the rest is still being computed.
    """
    rows = []
    for setting in settings:
        for margin in margins:
            bar = progress_bar(setting.cases, f"{setting.label}, margin {margin:g}") if progress else None
            result = compute_ceiling(setting.config(), range(setting.cases), margin, workers=workers, cache=cache,
                                     progress=None if only_cached else bar, only_cached=only_cached)
            head = {"setting": setting.label, "humans": setting.humans, "recording": setting.recording}
            rows.append({**head, **result.summary()} if result is not None else
                        {**head, "margin": margin, "cases": setting.cases, "ceiling": None})
    return rows


def _run_name(run: dict) -> str:
    """The policy of an `aemcarl evaluate --out` JSON, with its lookahead where that is not its own."""
    lookahead = run["protocol"].get("lookahead")
    return run["policy"] + (f" ({lookahead})" if lookahead == "constant_velocity" and run["policy"] != "search_cv"
                            else "")


def policy_success(results: list[Path]) -> dict[tuple, dict[str, float]]:
    """{(humans, recording): {policy: success}} of invisible-robot paper-preset results.

    Each result is a benchmark folder (its `summary.json`, every cell) or the JSON `aemcarl evaluate --out`
    wrote (one policy in one setting; its name says the lookahead where it is not the policy's own); of two
    results of one policy and setting, the one with more episodes.
    """
    found: dict[tuple, dict[str, float]] = {}
    episodes: dict[tuple, int] = {}

    def keep(key: tuple, policy: str, run: dict) -> None:  # the larger sample of a policy and setting wins
        n = int(run.get("n_episodes") or 0)
        if n >= episodes.get((*key, policy), 0):
            found.setdefault(key, {})[policy], episodes[(*key, policy)] = run["success_rate"], n

    for folder in results:
        if Path(folder).is_file():
            run = json.loads(Path(folder).read_text())
            protocol = run["protocol"]
            paper = protocol.get("time_step") == 0.2 and protocol.get("human_policy") == "orca"
            if protocol.get("robot_visible") or not paper or protocol["scenario"] not in ("circle_crossing", "replay"):
                continue
            key = ((protocol["human_num"], None) if protocol["scenario"] == "circle_crossing"
                   else (None, protocol.get("recording")))
            name = _run_name(run)
            keep(key, name, run)
            continue
        summary = json.loads((Path(folder) / "summary.json").read_text())
        if summary.get("protocol", {}).get("preset") != "paper":
            continue
        for cell in summary["cells"]:
            if cell.get("visible") or cell.get("human_policy") not in (None, "orca") or \
                    cell["scenario"] not in ("circle_crossing", "replay"):
                continue
            key = (cell["humans"], None) if cell["scenario"] == "circle_crossing" else (None, cell.get("recording"))
            keep(key, cell["policy"], cell)
    return found


PAPER_PROTOCOL = {"time_step": 0.2, "time_limit": 20.0, "outcome_order": "collision_first",
                  "scenario": "circle_crossing", "human_policy": "orca", "robot_visible": False,
                  "kinematics": "holonomic"}
"""The protocol of the ceiling's crowd rows, as an evaluation records it (each policy with its own lookahead)."""


def _recorded(protocol: dict) -> dict[int, dict[str, float]]:
    """{humans: {checkpoint: success}} the shipped manifests recorded on 500 test cases of `protocol`."""
    from aemcarl.policies.loading import shipped_root

    root = shipped_root()
    found: dict[int, dict[str, float]] = {}
    for manifest in sorted(root.glob("*/*.json")):
        data = json.loads(manifest.read_text())
        for humans, metrics in (data.get("test_metrics_by_humans") or {}).items():
            recorded = metrics.get("protocol", {})
            if metrics.get("cases") == 500 and all(recorded.get(k) == v for k, v in protocol.items()):
                found.setdefault(int(humans), {})[manifest.stem] = float(metrics["success_rate"])
    return found


def recorded_success() -> dict[tuple, dict[str, float]]:
    """{(humans, None): {policy: success}} every shipped checkpoint's manifest recorded on the ceiling's own cases.

    `test_metrics_by_humans` holds `aemcarl evaluate --cases 500 --record`; only evaluations of the paper
    protocol count, each policy planning with its own lookahead (CrowdNav-preset checkpoints were tested in
    their own preset).
    """
    return {(humans, None): rates for humans, rates in _recorded(PAPER_PROTOCOL).items()}


def _label(name: str) -> str:
    """Display name of a policy, with the lookahead it was run with where that is not its own."""
    from aemcarl.benchmark.report import label

    base, _, rest = name.partition(" (")
    return label(base) + (f" ({rest}" if rest else "")


def recorded_crowdnav_success() -> dict[int, dict[str, float]]:
    """{humans: {checkpoint: success}} of the shipped checkpoints tested in CrowdNav's preset (500 cases)."""
    return _recorded(CROWDNAV_PROTOCOL)


def _ceiling_cells(row: dict) -> str:
    """A ceiling row's cells: ceiling, solvable, not shown, mean earliest arrival, core seconds per case."""
    if row["ceiling"] is None:
        return "not computed yet | | | |"
    arrival = "-" if row["mean_arrival"] is None else f"{row['mean_arrival']:.2f}"
    return (f"{row['ceiling']:.3f} | {row['solvable']} | {row['exhausted']} | {arrival} | "
            f"{row['search_core_seconds'] / max(1, row['cases']):.2f}")


def _share_lines(keys: list, zero: dict, success: dict) -> list[str]:
    """One table row per policy: its success at each key as a share of the ceiling there (itself in brackets)."""
    lines = []
    for policy in dict.fromkeys(p for k in keys for p in success[k]):
        cells = [f"{success[k][policy] / zero[k]:.3f} ({success[k][policy]:.3f})"
                 if policy in success[k] and zero[k] else "-" for k in keys]
        lines.append(f"| {_label(policy)} | " + " | ".join(cells) + " |")
    return lines


def crowdnav_section(rows: list[dict], success: dict[int, dict[str, float]]) -> str:
    """The ceiling of CrowdNav's preset (margin 0) and its checkpoints' recorded success as a share of it."""
    done = [r for r in rows if r["ceiling"] is not None]
    lines = ["## CrowdNav's preset", "",
             "The checkpoints `sarl`, `lm_sarl`, `lstm_rl` and `cadrl` were trained and tested in CrowdNav's own "
             "preset (0.25 s steps, 25 s limit, invisible robot, ORCA humans): its ceiling on the same 500 test "
             "cases, at the protocol's rule (margin 0), and their recorded success as a share of it (success in "
             "brackets; `aemcarl ceiling --preset crowdnav --humans N`).", "",
             "| humans | ceiling | solvable | not shown (search limit) | mean earliest arrival (s) | "
             "search, core s per case |", "|---:|---:|---:|---:|---:|---:|"]
    lines += [f"| {r['humans']} | {_ceiling_cells(r)} |" for r in rows]
    zero = {r["humans"]: r["ceiling"] for r in done}
    crowds = [h for h in zero if h in success]
    if crowds:
        lines += ["", "| method | " + " | ".join(f"{h} humans" for h in crowds) + " |",
                  "|---" * (len(crowds) + 1) + "|", *_share_lines(crowds, zero, success)]
    lines.append("")
    return "\n".join(lines)


def ceiling_page(rows: list[dict], success: dict[tuple, dict[str, float]] | None = None,
                 command: str | None = None) -> str:
    """The Markdown page; `command` is the one that wrote it (said on the page)."""
    margins = " ".join(f"{m:g}" for m in dict.fromkeys(r["margin"] for r in rows))
    lines = ["# The ceiling: how much success is achievable", "",
             "With an invisible robot the people never react to it, and on a replayed recording they follow "
             "their tracks: the people's whole future is fixed by the test case, so whether a collision-free "
             "path to the goal exists within the time limit has an answer. The clairvoyant planner "
             "(`aemcarl.plan`) rolls the people forward, searches the protocol's own 81 actions over space and "
             "time (A*, the simulator's own step rule, nodes merged on a 5 cm grid) for the earliest arrival, "
             "and replays every plan through the ordinary simulator: a case counts as solvable only if that "
             "replay succeeds with the asked clearance at every step. The ceiling is therefore a lower bound "
             "of the achievable success rate. Margin 0 is the protocol's rule (plans then pass people within "
             "millimetres); 0.1 and 0.2 m ask for a comfortable clearance at every step.", "",
             "Paper preset (0.2 s steps, 20 s limit, stretched with the circle widened for 25 and 30 humans; "
             "collision first), invisible robot, ORCA humans; "
             "500 test cases per crowd, 200 replayed crossings per recording. Reproduce: "
             f"`{command or f'aemcarl report ceiling --margin {margins}'}` "
             "(one cell: `aemcarl ceiling --preset paper --humans 20 --margin 0 0.1 0.2`; the policies' results: "
             "`aemcarl evaluate --policy P --preset paper --humans N --cases 500 --out P_N.json`). \"Not shown "
             f"(search limit)\": cases the search's budget ({DEFAULT_EXPANSIONS:,} nodes a case) left undecided, "
             "counted as unsolved; `aemcarl ceiling --max-expansions N` searches only those again.", "",
             "| setting | margin (m) | cases | ceiling | solvable | not shown (search limit) | mean earliest arrival "
             "(s) | search, core s per case |", "|---|---:|---:|---:|---:|---:|---:|---:|"]
    lines += [f"| {r['setting']} | {r['margin']:g} | {r['cases']} | {_ceiling_cells(r)} |" for r in rows]
    done = [r for r in rows if r["ceiling"] is not None]
    total = sum(r["search_core_seconds"] for r in done)
    lines += ["", f"The {len(done)} computed rows: {total / 3600:.2f} core hours of search (cached per case in "
              "`results/ceiling/`).", ""]
    if success:
        zero = {(r["humans"], r["recording"]): r["ceiling"] for r in done if r["margin"] == 0}
        keys = [k for k in zero if k in success]
        lines += ["## The policies against it", "",
                  "Success as a share of the zero-margin ceiling (success itself in brackets) on the same test "
                  "cases: every shipped checkpoint's own recorded test (its manifest's `test_metrics_by_humans`, "
                  "500 cases, paper protocol, each with its own lookahead), else the results the page was given "
                  "(the `robust` suite: 100 cases; the CrowdNav-preset checkpoints `sarl`, `lm_sarl`, `lstm_rl`, "
                  "`cadrl` appear here as that suite played them in the paper preset, and against their own "
                  "preset's ceiling below):",
                  "", "| method | " + " | ".join(f"{h} humans" if h else f"replay {rec}" for h, rec in keys) + " |",
                  "|---" * (len(keys) + 1) + "|", *_share_lines(keys, zero, success)]
        lines.append("")
    return "\n".join(lines)


def collision_blame(results: list[Path]) -> dict[tuple[str, str], dict]:
    """{(policy, setting): {"n", "collision", "at_fault"}} of paper-preset results (`policy_success`'s inputs).

    Settings read "N humans" or "replay REC", with ", visible" for a visible robot; where two results hold
    the same policy and setting, the one with more episodes.
    """
    found: dict[tuple[str, str], dict] = {}

    def keep(policy: str, scenario: str, humans: int | None, recording: str | None, visible: bool,
             run: dict) -> None:
        if run.get("collision_at_fault") is None:
            return
        if scenario == "circle_crossing":
            setting = f"{humans} humans"
        elif scenario == "replay":
            setting = f"replay {recording}"
        else:
            setting = f"{scenario} {humans} humans"
        setting += ", visible" if visible else ""
        entry = {"n": int(run["n_episodes"]), "collision": float(run["collision_rate"]),
                 "at_fault": float(run["collision_at_fault"])}
        if entry["n"] > found.get((policy, setting), {"n": -1})["n"]:
            found[(policy, setting)] = entry

    for folder in results:
        if Path(folder).is_file():
            run = json.loads(Path(folder).read_text())
            protocol = run["protocol"]
            if protocol.get("time_step") != 0.2 or protocol.get("human_policy") != "orca":
                continue
            name = _run_name(run)
            keep(name, protocol["scenario"], protocol.get("human_num"), protocol.get("recording"),
                 bool(protocol.get("robot_visible")), run)
            continue
        summary = json.loads((Path(folder) / "summary.json").read_text())
        if summary.get("protocol", {}).get("preset") != "paper":
            continue
        for cell in summary["cells"]:
            if cell.get("human_policy") not in (None, "orca"):
                continue
            keep(cell["policy"], cell["scenario"], cell.get("humans"), cell.get("recording"),
                 bool(cell.get("visible")), cell)
    return found


BLAME_HEADING = "## Who closed the gap: collisions that were the robot's"

FAULT_BEGIN = "<!-- fault table: aemcarl report fault -->"
FAULT_END = "<!-- end fault table -->"
"""Markers of the section `aemcarl report fault` writes into the ceiling page (kept when the page is rewritten)."""

FAULT_HEADING = "## Who closed the gap, every policy of the paper suite"


def blame_section(blame: dict[tuple[str, str], dict], heading: str = BLAME_HEADING,
                  source: str = "From the results the page was given (their episode counts below the table).") -> str:
    """Who closed the gap: each policy's collision rate, the robot's share of it, per setting."""

    def order(setting: str) -> tuple:
        head = setting.split(" ")[0]
        return (setting.endswith("visible"), not head.isdigit(), int(head) if head.isdigit() else 0, setting)

    settings = sorted(dict.fromkeys(s for _, s in blame), key=order)
    policies = list(dict.fromkeys(p for p, _ in blame))
    lines = [heading, "",
             "At first contact the robot is at fault when it was closing the gap: it moved toward the person "
             "at least as fast as the person moved toward it (a robot standing still, backing away or overtaken "
             "is never at fault, a head-on at equal speeds is; a wall is always the robot's; "
             "`aemcarl.evaluate.metrics.robot_at_fault`, tested on head-on, overtaking, standing and side-swipe "
             "encounters). Each cell: collision rate / robot at fault (both shares of all episodes), and in "
             f"brackets the robot's share of the collisions. {source}", "",
             "| method | " + " | ".join(settings) + " |", "|---" * (len(settings) + 1) + "|"]
    counts: dict[str, set[int]] = {}
    for policy in policies:
        cells = []
        for setting in settings:
            entry = blame.get((policy, setting))
            if entry is None:
                cells.append("-")
                continue
            counts.setdefault(setting, set()).add(entry["n"])
            share = f" ({entry['at_fault'] / entry['collision']:.0%})" if entry["collision"] else ""
            cells.append(f"{entry['collision']:.3f} / {entry['at_fault']:.3f}{share}")
        lines.append(f"| {_label(policy)} | " + " | ".join(cells) + " |")
    lines += ["", "Episodes per cell: " + "; ".join(
        f"{s}: {'/'.join(str(n) for n in sorted(counts.get(s, ())))}" for s in settings) + ".", ""]
    return "\n".join(lines)


def _setting(scenario: str, humans: int | None, recording: str | None) -> str:
    return f"{humans} humans" if scenario == "circle_crossing" else f"replay {recording}"


def _invisible_setting(row: dict) -> tuple[str, str] | None:
    """(policy, setting) of a benchmark row the ceiling bounds (invisible robot, ORCA or recorded people)."""
    if row.get("visible") or row.get("human_policy") not in (None, "orca") or \
            row["scenario"] not in ("circle_crossing", "replay"):
        return None
    return row["policy"], _setting(row["scenario"], row.get("humans"), row.get("recording"))


def case_outcomes(results: list[Path]) -> dict[tuple[str, str], dict[int, bool]]:
    """{(policy, setting): {case: success}} of the invisible-robot paper-preset results, case by case.

    From the `episodes` of an `aemcarl evaluate --out` JSON, or a benchmark folder's `episodes.jsonl`.
    """
    found: dict[tuple[str, str], dict[int, bool]] = {}
    for folder in results:
        if Path(folder).is_file():
            run = json.loads(Path(folder).read_text())
            protocol = run["protocol"]
            if protocol.get("robot_visible") or protocol.get("time_step") != 0.2 or not run.get("episodes") or \
                    protocol["scenario"] not in ("circle_crossing", "replay"):
                continue
            name = _run_name(run)
            key = (name, _setting(protocol["scenario"], protocol.get("human_num"), protocol.get("recording")))
            found.setdefault(key, {}).update({e["case"]: e["outcome"] == "success" for e in run["episodes"]})
            continue
        summary = json.loads((Path(folder) / "summary.json").read_text())
        if summary.get("protocol", {}).get("preset") != "paper" or not (Path(folder) / "episodes.jsonl").is_file():
            continue
        for key, cases in case_successes(folder, key=_invisible_setting).items():
            found.setdefault(key, {}).update(cases)
    return found


def search_section(outcomes: dict[tuple[str, str], dict[int, bool]], latency: list[dict] | None = None,
                   planner: str = "search_cv") -> str:
    """`planner` paired with every other policy on the cases both played, per setting, and its decision time."""
    from aemcarl.benchmark.compare import paired_success_difference

    lines = ["## The search planner against the other policies", "",
             f"`{planner}` plans from what a robot sees (constant-velocity predictions); the learned policies plan "
             "with their own lookahead: the simulator's human model (an oracle of the people's next step) unless "
             "the name says `constant_velocity`. Paired on the cases both played (exact McNemar test on the "
             "discordant cases; difference = the planner's success minus the policy's).", "",
             f"| setting | method | cases | {planner} success | method success | difference | p |",
             "|---|---|---:|---:|---:|---:|---:|"]
    settings = sorted({s for p, s in outcomes if p == planner}, key=lambda s: (not s[0].isdigit(), len(s), s))
    for setting in settings:
        mine = outcomes[(planner, setting)]
        for (policy, other), theirs in sorted(outcomes.items()):
            if other != setting or policy == planner:
                continue
            paired = paired_success_difference(mine, theirs)
            if paired is None:
                continue
            common = sorted(set(mine) & set(theirs))
            rate = sum(mine[c] for c in common) / len(common)
            lines.append(f"| {setting} | {_label(policy)} | {len(common)} | {rate:.3f} | {rate - paired[0]:.3f} | "
                         f"{paired[0]:+.3f} | {paired[1]:.1e} |")
    if latency:
        lines += ["", "Decision time on one core (`python benchmarks/search_latency.py --json`: every decision of "
                  "its episodes, on the machine and day the page was written):", "",
                  "| humans | decisions | p50 (ms) | p99 (ms) | control period (ms) | p99 / period |",
                  "|---:|---:|---:|---:|---:|---:|"]
        for row in latency:
            lines.append(f"| {row['humans']} | {row['decisions']} | {row['p50_ms']:.1f} | {row['p99_ms']:.1f} | "
                         f"{row['period_ms']:.0f} | {row['p99_over_period']:.2f} |")
    lines.append("")
    return "\n".join(lines)


def ceiling_figure(rows: list[dict], path: Path, success: dict[tuple, dict[str, float]] | None = None) -> None:
    """Success vs crowd size: the ceiling at each margin as lines, the policies' success as markers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2))
    styles = ("-", "--", ":", "-.")
    for i, margin in enumerate(dict.fromkeys(r["margin"] for r in rows)):
        style = styles[i % len(styles)]
        points = sorted((r["humans"], r["ceiling"]) for r in rows
                        if r["margin"] == margin and r["humans"] and r["ceiling"] is not None)
        if points:
            ax.plot(*zip(*points, strict=True), style, color="black", linewidth=2,
                    label=f"ceiling, margin {margin:g} m")
    for policy in dict.fromkeys(p for cell in (success or {}).values() for p in cell):
        from aemcarl.benchmark.report import label

        points = sorted((h, cell[policy]) for (h, rec), cell in (success or {}).items() if h and policy in cell)
        if points:
            ax.plot(*zip(*points, strict=True), marker="o", linewidth=1, label=label(policy))
    ax.set_xlabel("humans")
    ax.set_ylabel("success rate")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def teacher_section(orca: Path, ceiling: Path, runs: list[Path], figure: Path | None = None) -> str:
    """The teacher experiment: each method imitating ORCA against the same command imitating the planner.

    `orca` and `ceiling` are benchmark result folders of the same suite cells and labels (the
    `benchmarks/teacher/` suites), paired by case (exact McNemar); `runs` are the training runs (or
    shipped manifests) whose validation curves are drawn to `figure`.
    """
    from aemcarl.benchmark.compare import compare_paired
    from aemcarl.benchmark.curves import plot_curves, summarize_curves
    from aemcarl.benchmark.execute import load_log

    rows = [r for r in compare_paired(list(load_log(orca).rows.values()), list(load_log(ceiling).rows.values()))
            if r["metric"] in ("success_rate", "collision_rate")]
    by_cell: dict[str, dict[str, dict]] = {}
    for r in rows:
        by_cell.setdefault(r["cell"], {})[r["metric"]] = r
    lines = ["## The clairvoyant planner as a teacher", "",
             "The same training command (AEMCARL's: paper preset, 10 imitation epochs, 3,000 RL episodes x 10 "
             "gradient steps, `crowds` validation, seed 0) with the demonstrations of ORCA (CrowdNav's teacher; "
             "the shipped `aemcarl@0` and `sarl_paper@0`) or of the clairvoyant planner (`--il-policy ceiling`: "
             "its verified arrivals at 0.15 m clearance), on the same 500 test cases (paired: exact McNemar). "
             f"Results: `{orca}` and `{ceiling}` (`aemcarl benchmark --suite benchmarks/teacher/orca_taught.toml` "
             "and `ceiling_taught.toml`).", "",
             "| method | humans | ORCA-taught success | planner-taught success | difference | p | collision, "
             "ORCA-taught / planner-taught |", "|---|---:|---:|---:|---:|---:|---|"]
    for cell, metrics in sorted(by_cell.items(), key=lambda kv: (kv[0].split("|")[0], int(kv[0].split("|")[2]))):
        s, c = metrics["success_rate"], metrics["collision_rate"]
        method, _, humans, _ = cell.split("|")
        lines.append(f"| {method} | {humans} | {s['a']:.3f} | {s['b']:.3f} | {s['difference']:+.3f} | "
                     f"{s['p']:.2g} | {c['a']:.3f} / {c['b']:.3f} |")
    if runs:
        lines += ["", "Validation during training (`aemcarl plot-curves`; 50 validation cases per crowd size):", "",
                  "| method | validation part | gradient steps | success |", "|---|---|---:|---:|"]
        for r in summarize_curves(runs):
            if r["gradient_steps"]:
                lines.append(f"| {r['method']} | {r['part']} | {r['gradient_steps'][-1]} | {r['mean'][-1]:.3f} |")
        if figure is not None:
            plot_curves(runs, figure)
            lines += ["", f"![teacher curves](figures/{figure.name})"]
    return "\n".join(lines) + "\n"


def kept_fault_section(page: Path) -> str:
    """The `report fault` section of an existing page, markers included ("" when it has none; `KEPT_SECTION`)."""
    text = Path(page).read_text() if Path(page).is_file() else ""
    return next((m.group(0) + "\n" for m in KEPT_SECTION.finditer(text) if m["name"] == "fault"), "")


def write_fault_section(page: Path, results: list[Path], command: str = "aemcarl report fault") -> Path:
    """Write every given result's at-fault table into `page` between the fault markers (appended the first time).

    Shown apart from the ceiling page's own at-fault table: these folders hold every policy of a suite (e.g.
    `benchmarks/fault/paper_invisible.toml`, the paper suite on 100 test cases), where that table
    holds the results the ceiling was measured against.
    """
    blame = collision_blame(results)  # a folder that is not a results folder fails here, before the page is touched
    if not blame:
        raise ConfigError("report fault: no paper-preset result among --results classifies its collisions "
                          "(`collision_at_fault`); play them with this version of `aemcarl benchmark`")
    page = Path(page)
    if not page.is_file():
        raise ConfigError(f"--out {str(page)!r}: no page there; write it first with `aemcarl report ceiling`")
    text = page.read_text()
    if FAULT_BEGIN not in text:
        page.write_text(f"{text.rstrip()}\n\n{FAULT_BEGIN}\n{FAULT_END}\n")
    from aemcarl.io import rewrite_section

    source = (f"From `{command}` (their episode counts below the table); `aemcarl benchmark --suite "
              "benchmarks/fault/paper_invisible.toml --out results/fault_paper` (and `paper_visible.toml`, "
              "`results/fault_paper_visible`) plays every policy of the `paper` suite, the first 100 of its 500 "
              "test cases, each collision classified.")
    rewrite_section(page, FAULT_BEGIN, FAULT_END, blame_section(blame, FAULT_HEADING, source))
    return page
