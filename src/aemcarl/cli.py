"""`aemcarl simulate | cases | evaluate | train | benchmark | compare`: the command line.

User mistakes (`AemcarlError`) print one line on stderr and exit with code 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import difflib
import json
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, NoReturn

import numpy as np

from aemcarl.deploy.contract import DEFAULT_MAX_PEOPLE, DEFAULT_VIEW_RADIUS
from aemcarl.errors import AemcarlError, ConfigError
from aemcarl.io import save_json
from aemcarl.plan.clairvoyant import DEFAULT_EXPANSIONS
from aemcarl.sim.config import PRESETS, SCENARIOS, SimConfig, human_policies, make_config
from aemcarl.sim.driver import DEFAULT_BATCH
from aemcarl.sim.scenarios import CASE_FIELDS, case_seed

if TYPE_CHECKING:
    from aemcarl.policies.base import Policy
    from aemcarl.train.config import TrainConfig


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors: `aemcarl: error: ...` and exit code 2, never a usage dump."""

    def error(self, message: str) -> NoReturn:
        """Print the mistake on one line, pointing at --help (and at the closest flag for a misspelled one)."""
        if message.startswith("unrecognized arguments:"):
            unknown = message.split(":", 1)[1].split()[0]
            hint = difflib.get_close_matches(unknown.split("=")[0], sorted(_all_flags(self)), n=1)
            if hint:
                message += f"; did you mean {hint[0]}?"
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _all_flags(parser: argparse.ArgumentParser) -> set[str]:
    """Every option string of `parser` and of its subcommands."""
    flags = set()
    for action in parser._actions:
        flags.update(s for s in action.option_strings if s.startswith("--"))
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                flags |= _all_flags(sub)
    return flags


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def _real(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def _checked(parse: Callable[[str], float], ok: Callable[[float], bool], rule: str) -> Callable[[str], float]:
    """An argparse type: `parse` the text, then insist on `rule` (one-line error naming the value)."""

    def check(text: str) -> float:
        value = parse(text)
        if not ok(value):
            raise argparse.ArgumentTypeError(f"must be {rule}, got {text!r}")
        return value

    return check


positive_int = _checked(_integer, lambda v: v >= 1, "an integer >= 1")
count_int = _checked(_integer, lambda v: v >= 0, "an integer >= 0")


def seeds_or_all(text: str) -> list[int] | str:
    """`all` or a `seed_list`."""
    return "all" if text == "all" else seed_list(text)


def seed_list(text: str) -> list[int]:
    """`0,1,2`: distinct integer seeds >= 0, in the order given."""
    try:
        seeds = [int(part) for part in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seeds like 0,1,2, got {text!r}") from None
    if any(seed < 0 for seed in seeds) or len(set(seeds)) != len(seeds):
        raise argparse.ArgumentTypeError(f"expected distinct seeds >= 0 like 0,1,2, got {text!r}")
    return seeds
positive_float = _checked(_real, lambda v: v > 0, "a number > 0")
non_negative_float = _checked(_real, lambda v: v >= 0, "a number >= 0")
open_unit_float = _checked(_real, lambda v: 0 < v < 1, "a number in (0, 1)")
unit_float = _checked(_real, lambda v: 0 <= v <= 1, "a number in [0, 1]")


def crowd_size(text: str) -> tuple[int | None, int]:
    """`--humans N` or `--humans A-B` (each episode's crowd drawn in [A, B]): (A or None, N or B)."""
    try:
        count = int(text)
    except ValueError:
        low, dash, high = text.partition("-")
        try:
            values = (int(low), int(high)) if dash else None
        except ValueError:
            values = None
        if values is None:
            raise argparse.ArgumentTypeError(f"expected an integer N or a range A-B, got {text!r}") from None
        if not 0 <= values[0] <= values[1]:
            raise argparse.ArgumentTypeError(f"must be a range A-B with 0 <= A <= B, got {text!r}") from None
        return values
    if count < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text!r}")
    return None, count


def _sim_arguments(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("simulation")
    g.add_argument("--preset", default="crowdnav", help=f"config preset: {', '.join(PRESETS)} (default crowdnav)")
    g.add_argument("--scenario", default=None, help=f"scenario: {', '.join(SCENARIOS)} (default: the preset's)")
    g.add_argument("--humans", type=crowd_size, default=None,
                   help="number of humans, or A-B to draw each episode's crowd in [A, B] (default: the preset's, 5)")
    g.add_argument("--visible", action="store_true", help="humans see the robot (default: invisible robot)")
    g.add_argument("--kinematics", default=None, help="holonomic or unicycle (default holonomic)")
    g.add_argument("--human-policy", default=None, help=f"{', '.join(human_policies())} (default orca)")
    g.add_argument("--randomize-attributes", action="store_true", help="humans' radius/v_pref drawn at random")
    g.add_argument("--recording", default=None, help="replay scenario: eth_univ, ucy_zara01 or an obsmat.txt path")


def config_from_args(args: argparse.Namespace) -> SimConfig:
    """The simulator config the flags ask for (flags left out keep the preset's values)."""
    return make_config(args.preset, **sim_overrides(args))


def sim_overrides(args: argparse.Namespace) -> dict:
    """The `SimConfig` fields the simulation flags change from the preset (train stores them in its run)."""
    overrides: dict = {}
    if args.scenario is not None:
        overrides["scenario"] = args.scenario
        overrides["train_scenario"] = args.scenario
    if args.humans is not None:
        overrides["human_num_min"], overrides["human_num"] = args.humans
        if overrides["human_num_min"] is None:
            del overrides["human_num_min"]
    if args.visible:
        overrides["robot_visible"] = True
    if args.kinematics is not None:
        overrides["kinematics"] = args.kinematics
    if args.human_policy is not None:
        overrides["human_policy"] = args.human_policy
    if args.randomize_attributes:
        overrides["randomize_attributes"] = True
    if args.recording is not None:
        if (args.scenario or "replay") != "replay":
            raise ConfigError(f"--recording needs --scenario replay, got --scenario {args.scenario!r}")
        overrides["recording"] = args.recording
        overrides.setdefault("scenario", "replay")
        overrides.setdefault("train_scenario", "replay")
    return overrides


def _describe(cfg: SimConfig, policy: Policy | None = None) -> dict:
    """The protocol a result was measured under; for a value policy its lookahead and planning reward."""
    from aemcarl.policies.value_planner import ValuePolicy

    protocol = {
        "time_step": cfg.time_step, "time_limit": cfg.episode_time_limit, "outcome_order": cfg.outcome_order,
        "scenario": cfg.scenario, "human_num": cfg.human_num, "human_num_min": cfg.human_num_min,
        "human_policy": cfg.human_policy,
        "robot_visible": cfg.robot_visible, "kinematics": cfg.kinematics, "reward": cfg.reward.kind,
    }
    if cfg.recording:
        protocol["recording"] = cfg.recording
    if isinstance(policy, ValuePolicy):
        protocol["lookahead"] = policy.lookahead_model
        if policy.cfg.reward.kind != cfg.reward.kind:
            protocol["planning_reward"] = policy.cfg.reward.kind
    return protocol


def cmd_cases(args: argparse.Namespace) -> int:
    """Print the initial states of seeded cases."""
    from aemcarl.sim.simulator import sample_seeded

    cfg = config_from_args(args)
    case_seed(args.phase, args.start)  # both ends in range, or a one-line error naming the bad case
    case_seed(args.phase, args.start + max(args.count, 1) - 1)
    entries = []
    for k in range(args.start, args.start + args.count):
        seed = case_seed(args.phase, k)
        case = sample_seeded(cfg, seed, args.phase)
        entries.append({"case": k, "seed": seed, "robot": case.robot.tolist(), "humans": case.humans.tolist()})
    if args.json:
        print(json.dumps({"fields": list(CASE_FIELDS), args.phase: entries}))
    else:
        for e in entries:
            first = ", ".join(f"({h[0]:.5f}, {h[1]:.5f})" for h in e["humans"][:3])
            print(f"case {e['case']:4d} seed {e['seed']:5d}: {len(e['humans'])} humans, first at {first}")
    return 0


def _make_policy(args: argparse.Namespace, cfg: SimConfig, name: str | None = None) -> tuple[Policy, dict]:
    """`--policy` (or `name`, with its shipped weights) built as the flags ask, one torch thread."""
    import torch

    from aemcarl.policies.loading import load_policy

    torch.set_num_threads(1)
    if name is not None:
        return load_policy(name, cfg, None, args.safety_space, lookahead=args.lookahead)
    return load_policy(args.policy, cfg, args.checkpoint, args.safety_space, lookahead=args.lookahead)


def _resolve_policy(args: argparse.Namespace) -> None:
    """`--policy` left out: the policy `--checkpoint`'s manifest names, or ORCA without a checkpoint.

    A scripted policy has no weights, so a checkpoint beside one is refused rather than ignored.
    """
    from aemcarl.policies.registry import SCRIPTED

    if args.policy is None and args.checkpoint is not None:
        manifest = Path(args.checkpoint).with_suffix(".json")
        named = json.loads(manifest.read_text()).get("policy") if manifest.is_file() else None
        if not named:
            raise ConfigError(f"--checkpoint {args.checkpoint!r}: no manifest beside it ({manifest.name}) naming its "
                              "policy; give --policy")
        args.policy = named
    args.policy = args.policy or "orca"
    if args.checkpoint is not None and args.policy in SCRIPTED:
        raise ConfigError(f"--checkpoint {args.checkpoint!r}: {args.policy!r} is a scripted policy without weights; "
                          "give the learned --policy the checkpoint belongs to")


def cmd_simulate(args: argparse.Namespace) -> int:
    """Run and optionally render one episode."""
    from aemcarl.envs.render import check_render_path, save_render
    from aemcarl.evaluate.runner import run_episodes

    _resolve_policy(args)
    cfg = config_from_args(args)
    for path in args.render or []:  # before the episode: a bad name must not cost a whole run
        check_render_path(path)
    case_seed(args.phase, args.case)
    if args.beside_ceiling:
        from aemcarl.plan.clairvoyant import require_non_reactive

        require_non_reactive(cfg)
    policy, _ = _make_policy(args, cfg)
    _first_compile_notice()
    records, trajectories = run_episodes(policy, cfg, args.phase, [args.case], batch_size=1, keep_trajectories=True)
    rec = records[0]
    print(f"{args.phase} case {rec.case} (seed {rec.seed}): {rec.outcome} after {rec.time:.2f} s, "
          f"min separation {rec.min_separation:.3f} m, path {rec.path_length:.2f} m")
    panels = {f"{args.policy}: {rec.outcome}": trajectories[rec.case]}
    if args.beside_ceiling:  # the clairvoyant plan of the same case beside it
        from aemcarl.policies.clairvoyant import ClairvoyantPolicy

        plan, plan_trajectories = run_episodes(ClairvoyantPolicy(cfg), cfg, args.phase, [args.case], batch_size=1,
                                               keep_trajectories=True)
        print(f"clairvoyant plan: {plan[0].outcome} after {plan[0].time:.2f} s, "
              f"min separation {plan[0].min_separation:.3f} m")
        panels[f"clairvoyant plan: {plan[0].outcome}"] = plan_trajectories[args.case]
    for path in args.render or []:
        out = save_render(trajectories[rec.case], path) if len(panels) == 1 else _render_panels(panels, Path(path))
        print(f"wrote {out}")
    return 0


def _render_panels(panels: dict, path: Path) -> Path:
    """Panels side by side: an animation for .gif / .mp4, the whole paths for an image."""
    from aemcarl.envs.render import ANIMATION_FORMATS, animate_side_by_side, plot_side_by_side

    if path.suffix.lower() in ANIMATION_FORMATS:
        return animate_side_by_side(panels, path)
    return plot_side_by_side(panels, path)


def _fmt_ci(summary: dict, key: str, digits: int = 3) -> str:
    value, ci = summary[key], summary.get(f"{key}_ci", [math.nan, math.nan])
    return f"{value:.{digits}f} [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"


def _check_recordable(args: argparse.Namespace, cfg: SimConfig) -> None:
    """--record keeps a manifest's circle-crossing table by crowd size: any other setting would overwrite it."""
    changed = [f"{flag} {value}" for flag, value, default in (
        ("--scenario", cfg.scenario, "circle_crossing"), ("--human-policy", cfg.human_policy, "orca"),
        ("--kinematics", cfg.kinematics, "holonomic"), ("--lookahead", args.lookahead, None))
        if value != default]
    changed += ["--visible"] * cfg.robot_visible + ["--randomize-attributes"] * cfg.randomize_attributes
    if changed:
        raise ConfigError(f"--record keeps the manifest's circle-crossing results (ORCA humans, invisible robot, "
                          f"own lookahead) by crowd size; got {', '.join(changed)}: write this one with --out")


def _record_in_manifest(args: argparse.Namespace, cfg: SimConfig, policy: object, summary: dict,
                        records: list) -> None:
    """Write this evaluation into the checkpoint's manifest (test_metrics_by_humans; test_metrics at 5 humans).

    With its per-case outcomes (`outcomes`), so two recorded evaluations on the same cases can be paired.
    """
    from aemcarl.evaluate.metrics import case_outcomes
    from aemcarl.policies.loading import ensemble_base, ensemble_record, shipped_checkpoint, shipped_seeds
    from aemcarl.policies.registry import SCRIPTED

    if args.policy in SCRIPTED:
        raise ConfigError(f"--record needs a learned policy with a checkpoint, not {args.policy!r}")
    import fcntl

    if ensemble_base(args.policy):  # its own weightless manifest, naming the seeds it plans with
        manifest_path = ensemble_record(args.policy)
        manifest_path.parent.mkdir(exist_ok=True)
        first = {"policy": args.policy, "ensemble_of": [f"{ensemble_base(args.policy)}@{seed}"
                                                        for seed in shipped_seeds(ensemble_base(args.policy))]}
    else:
        path = Path(args.checkpoint) if args.checkpoint else shipped_checkpoint(args.policy)
        manifest_path, first = path.with_suffix(".json"), {"policy": args.policy}
    entry = {k: v for k, v in summary.items() if not k.endswith("_ci")}
    entry.update({"cases": args.cases, "phase": args.phase,
                  "protocol": _describe(cfg, policy),
                  "command": "aemcarl " + " ".join(sys.argv[1:]), "outcomes": case_outcomes(records)})
    with open(manifest_path.with_suffix(".lock"), "w") as lock:  # several evaluations may record at once
        fcntl.flock(lock, fcntl.LOCK_EX)
        manifest = json.loads(manifest_path.read_text()) if manifest_path.is_file() else first
        crowd = str(cfg.human_num) if cfg.human_num_min is None else f"{cfg.human_num_min}-{cfg.human_num}"
        manifest.setdefault("test_metrics_by_humans", {})[crowd] = entry
        if crowd == "5" and args.phase == "test":
            manifest["test_metrics"] = entry
        save_json(manifest, manifest_path)


def cmd_evaluate(args: argparse.Namespace) -> int:
    """Evaluate a robot policy on seeded cases and print metrics with 95% intervals (or across training seeds)."""
    from aemcarl.policies.registry import SCRIPTED
    from aemcarl.sim.simulator import sample_episode

    _resolve_policy(args)
    cfg = config_from_args(args)
    case_seed(args.phase, args.cases - 1)
    out_path = _checked_out_path(args.out)
    if args.record and args.policy in SCRIPTED:
        raise ConfigError(f"--record needs a learned policy with a checkpoint, not {args.policy!r}")
    if args.record:
        _check_recordable(args, cfg)
    if args.ceiling:
        from aemcarl.plan.clairvoyant import reactive_reason

        if reactive_reason(cfg):
            raise ConfigError(f"--ceiling needs a non-reactive setting: {reactive_reason(cfg)}")
        if args.seeds is not None:
            raise ConfigError("--ceiling with --seeds: the ceiling is the cases', the same for every seed; "
                              "run --ceiling once without --seeds")
    if args.seeds is not None:
        return _evaluate_seeds(args, cfg, out_path)
    policy, manifest = _make_policy(args, cfg)  # in this process too: a bad name or checkpoint fails here, at once
    sample_episode(cfg, args.phase, 0)  # so does a scenario that cannot be built (recording, crowd), before the bar
    _first_compile_notice()
    records, summary, elapsed, workers = _play_cases(args, cfg, policy, args.policy)
    if args.record:
        _record_in_manifest(args, cfg, policy, summary, records)
    result = {"policy": args.policy, "phase": args.phase, "protocol": _describe(cfg, policy),
              "checkpoint": manifest.get("commit") and {k: manifest.get(k) for k in ("command", "commit")}, **summary,
              "seconds": elapsed, "workers": workers, "episodes": [r.to_dict() for r in records]}
    if args.ceiling:
        result.update(_ceiling_columns(args, cfg, records))
    if out_path is not None:
        _write_result(result, out_path)
    if args.json:
        print(json.dumps(result, default=float))
        return 0
    print(f"policy {args.policy} on {args.cases} {args.phase} cases; "
          f"protocol {_describe(cfg, policy)}")
    print(f"success   {_fmt_ci(summary, 'success_rate')}")
    print(f"collision {_fmt_ci(summary, 'collision_rate')}")
    if "collision_at_fault" in summary:
        print(f"  of which the robot's fault {_fmt_ci(summary, 'collision_at_fault')}")
    if "collision_obstacle_rate" in summary:
        print(f"  of which with obstacles    {_fmt_ci(summary, 'collision_obstacle_rate')}")
    print(f"timeout   {_fmt_ci(summary, 'timeout_rate')}")
    if args.ceiling:
        print(f"ceiling   {result['ceiling']:.3f} (clairvoyant, verified; success / ceiling "
              f"{result['success_over_ceiling']:.3f}; {result['solvable_failures']} of {result['failures']} "
              "failures were solvable)")
    print(f"nav time (s, successes)     {_fmt_ci(summary, 'nav_time', 2)}")
    print(f"discounted return           {_fmt_ci(summary, 'discounted_return')}")
    print(f"danger frequency (per step) {_fmt_ci(summary, 'danger_frequency')}")
    print(f"time within 0.5 m (s)       {_fmt_ci(summary, 'near_time', 2)}")
    if "wall_clearance" in summary:
        print(f"wall clearance (m, min)     {_fmt_ci(summary, 'wall_clearance', 3)}")
    print(f"froze > 5 s (share)         {_fmt_ci(summary, 'freezing_rate')} "
          f"(of which timed out {summary['frozen_timeout_rate']:.3f})")
    print(f"min separation (m)          {_fmt_ci(summary, 'min_separation')}")
    print(f"path length (m, successes)  {_fmt_ci(summary, 'path_length', 2)}")
    if "gru_usage" in summary:
        usage = ", ".join(f"{k} steps {v:.1%}" for k, v in summary["gru_usage"].items())
        print(f"GRU usage (share of tokens) {usage}")
    print(f"({elapsed:.1f} s on {workers} process{'es' if workers > 1 else ''})")
    if out_path is not None:
        print(f"wrote {out_path}")
    return 0


def _ceiling_columns(args: argparse.Namespace, cfg: SimConfig, records: list) -> dict:
    """`ceiling`, `success_over_ceiling` and the solvable failures of the evaluated cases (cache first)."""
    from aemcarl.evaluate.ceiling import compute_ceiling, progress_bar

    bar = None if args.no_progress else progress_bar(args.cases, "ceiling")
    ceiling = compute_ceiling(cfg, range(args.cases), 0.0, args.phase, args.workers, progress=bar)
    failed = [r.case for r in records if r.outcome != "success"]
    solvable = sorted(set(failed) & ceiling.solvable)
    success = sum(r.outcome == "success" for r in records) / len(records)
    return {"ceiling": ceiling.rate, "success_over_ceiling": success / ceiling.rate if ceiling.rate else float("nan"),
            "failures": len(failed), "solvable_failures": len(solvable), "solvable_failed_cases": solvable}


def _play_cases(args: argparse.Namespace, cfg: SimConfig, policy: Policy, name: str) -> tuple[list, dict, float, int]:
    """Play `--cases` cases of `--phase` with `policy` (named `name`, for worker processes): records, summary."""
    from tqdm import tqdm

    from aemcarl.evaluate.metrics import summarize
    from aemcarl.evaluate.parallel import run_episodes_parallel
    from aemcarl.evaluate.runner import run_episodes

    started = time.perf_counter()
    workers = min(args.workers, max(1, args.cases // args.batch))
    bar = tqdm(total=args.cases, desc=f"evaluate {name}", unit="ep", file=sys.stderr, mininterval=1.0,
               disable=args.no_progress, smoothing=0)  # workers report in bursts: the average rate's ETA
    if workers > 1:
        records = run_episodes_parallel(name, cfg, args.phase, range(args.cases), workers, args.checkpoint,
                                        args.safety_space, args.batch, progress=bar.update,
                                        lookahead=args.lookahead)
    else:
        records, _ = run_episodes(policy, cfg, args.phase, range(args.cases), batch_size=args.batch,
                                  progress=lambda _record: bar.update(1))
    bar.close()
    return records, summarize(records), time.perf_counter() - started, workers


SEED_METRICS = ("success_rate", "collision_rate", "timeout_rate", "nav_time", "discounted_return",
                "danger_frequency", "near_time", "freezing_rate")
"""What `evaluate --seeds` reports per seed and as mean / standard deviation over the seeds."""


def _evaluate_seeds(args: argparse.Namespace, cfg: SimConfig, out_path: Path | None) -> int:
    """`evaluate --seeds`: the same cases played by each shipped training seed (NAME@SEED); mean, std, each."""
    from aemcarl.policies.loading import ensemble_base, shipped_seeds, split_seed

    if ensemble_base(args.policy):
        raise ConfigError(f"--seeds plays each shipped seed of a policy NAME, {args.policy!r} all of them at once: "
                          "drop the @ensemble or --seeds")
    base, seed = split_seed(args.policy)
    if seed is not None or args.checkpoint is not None or args.record:
        raise ConfigError("--seeds evaluates the shipped seeds of a policy NAME: drop the @SEED, --checkpoint "
                          "and --record")
    available = shipped_seeds(base)
    seeds = available if args.seeds == "all" else args.seeds
    if not seeds:
        raise ConfigError(f"--seeds: {base!r} ships no seeds (NAME@SEED checkpoints)")
    missing = [s for s in seeds if s not in available]
    if missing:
        raise ConfigError(f"--seeds: {base!r} has no seed {missing[0]} (shipped: {', '.join(map(str, available))})")
    _first_compile_notice()
    per_seed: dict[str, dict] = {}
    episodes: dict[str, list] = {}
    protocol = ""
    for s in seeds:
        name = f"{base}@{s}"
        policy, _ = _make_policy(args, cfg, name)
        records, summary, _, _ = _play_cases(args, cfg, policy, name)
        protocol = _describe(cfg, policy)
        per_seed[str(s)] = {key: float(summary[key]) for key in SEED_METRICS}
        episodes[str(s)] = [r.to_dict() for r in records]
    table = {key: np.array([per_seed[str(s)][key] for s in seeds]) for key in SEED_METRICS}
    mean = {key: float(np.nanmean(v)) for key, v in table.items()}
    std = {key: float(np.nanstd(v, ddof=1)) if len(seeds) > 1 else 0.0 for key, v in table.items()}
    result = {"policy": base, "phase": args.phase, "cases": args.cases, "protocol": protocol, "seeds": per_seed,
              "mean": mean, "std": std, "episodes": episodes}
    if out_path is not None:
        if out_path.suffix.lower() != ".json":
            raise ConfigError(f"--out {str(out_path)!r}: --seeds writes JSON (one summary per seed)")
        save_json(result, out_path)
    if args.json:
        print(json.dumps(result, default=float))
        return 0
    print(f"policy {base}, seeds {', '.join(map(str, seeds))}, on {args.cases} {args.phase} cases; protocol {protocol}")
    print("| metric | mean | std | " + " | ".join(f"seed {s}" for s in seeds) + " |")
    print("|---|---|---|" + "---|" * len(seeds))
    for key in SEED_METRICS:
        print(f"| {key} | {mean[key]:.3f} | {std[key]:.3f} | "
              + " | ".join(f"{per_seed[str(s)][key]:.3f}" for s in seeds) + " |")
    if out_path is not None:
        print(f"wrote {out_path}")
    return 0


OUT_FORMATS = (".json", ".csv")
FIRST_COMPILE_SECONDS = "10-40"
"""Measured: `NUMBA_CACHE_DIR=$(mktemp -d) aemcarl evaluate --policy orca --cases 1` took 12.2 s cold and 1.9 s
warm on an idle 2-core machine; the issue that asked for this line saw ~40 s on a loaded one."""


def _first_compile_notice() -> None:
    """Say so when numba is about to compile the kernels (a silent pause of tens of seconds looks like a hang)."""
    from aemcarl.sim.kernels import compiled_cache_present

    if not compiled_cache_present():
        print(f"aemcarl: first run: compiling the simulator's kernels with numba (~{FIRST_COMPILE_SECONDS} s on "
              "a 2-core machine, cached afterwards)", file=sys.stderr)


def _checked_out_path(out: str | None) -> Path | None:
    """`--out` as a path, or the one-line error for a format it cannot write (before any episode runs)."""
    if out is None:
        return None
    path = Path(out)
    if path.is_dir():
        raise ConfigError(f"--out {out!r} is a folder: give a file name ending in .json or .csv")
    if path.suffix.lower() not in OUT_FORMATS:
        raise ConfigError(f"--out {out!r}: must end in {' or '.join(OUT_FORMATS)}")
    return path


def _write_result(result: dict, path: Path) -> None:
    """The whole result as JSON, or one CSV row per episode (the summary's metrics stay in the JSON)."""
    import csv
    import io as text_io

    from aemcarl.io import atomic_write

    if path.suffix.lower() == ".json":
        save_json(result, path)
        return
    rows = result["episodes"]
    buffer = text_io.StringIO()
    fields = [k for k in rows[0] if k != "gru_steps"] if rows else []
    writer = csv.DictWriter(buffer, fieldnames=fields, extrasaction="ignore")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write(path, lambda tmp: Path(tmp).write_text(buffer.getvalue()))


def _suite_ceilings(suite: object, args: argparse.Namespace) -> None:
    """The ceiling of every non-reactive setting of `suite` on its cases, into the cache the report reads."""
    from aemcarl.evaluate.ceiling import compute_ceiling, progress_bar
    from aemcarl.plan.clairvoyant import reactive_reason

    configs = {}
    for cell in suite.cells():
        cfg = cell.sim_config(suite.preset)
        if not reactive_reason(cfg):
            configs[json.dumps(dataclasses.asdict(cfg), sort_keys=True, default=str)] = (cell, cfg)
    cases = range(suite.first_case, suite.first_case + suite.cases)
    for cell, cfg in configs.values():
        where = cell.recording or f"{cell.humans} humans"
        bar = None if args.no_progress else progress_bar(len(cases), f"ceiling {cell.scenario} {where}")
        compute_ceiling(cfg, cases, 0.0, suite.phase, args.workers, progress=bar)


def cmd_ceiling(args: argparse.Namespace) -> int:
    """Achievable success of a non-reactive case set: verified clairvoyant arrivals, per margin, cached."""
    from aemcarl.evaluate.ceiling import compute_ceiling, progress_bar
    from aemcarl.plan.clairvoyant import require_non_reactive
    from aemcarl.sim.simulator import sample_episode

    cfg = config_from_args(args)
    case_seed(args.phase, args.cases - 1)
    require_non_reactive(cfg)
    sample_episode(cfg, args.phase, 0)  # a scenario that cannot be built fails now, before the bar
    cache = Path(args.cache) if args.cache else None
    results = []
    for margin in args.margin:
        bar = None if args.no_progress else progress_bar(args.cases, f"ceiling margin {margin:g} m")
        results.append(compute_ceiling(cfg, range(args.cases), margin, args.phase, args.workers, cache=cache,
                                       progress=bar, max_expansions=args.max_expansions))
    protocol = _describe(cfg)
    if args.json:
        print(json.dumps({"protocol": protocol, "phase": args.phase, "results": [
            {**r.summary(), "per_case": [c.to_dict() for c in r.cases]} for r in results]}, default=float))
        return 0
    print(f"ceiling of {args.cases} {args.phase} cases; protocol {protocol}")
    print("| margin (m) | cases | ceiling | solvable | mean earliest arrival (s) | search, core s per case | "
          "wall s (computed) |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for r in results:
        s = r.summary()
        arrival = f"{s['mean_arrival']:.2f}" if s["mean_arrival"] is not None else "-"
        print(f"| {r.margin:g} | {s['cases']} | {s['ceiling']:.3f} | {s['solvable']} | {arrival} | "
              f"{s['search_core_seconds'] / max(1, s['cases']):.2f} | {s['seconds']:.0f} ({s['computed']}) |")
    return 0


REPORT_PAGES = ("ceiling", "reproduction", "obstacles", "fault", "seeds", "checkpoints", "robust",
                "robust-targets", "deployable")


def cmd_report(args: argparse.Namespace) -> int:
    """Write a docs page from the package's measurements (computed where the caches lack them)."""
    if args.page not in REPORT_PAGES:
        from aemcarl.errors import unknown_name

        raise unknown_name("report page", args.page, REPORT_PAGES)
    import shlex

    from aemcarl.io import atomic_write

    command = "aemcarl " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:] else "aemcarl report"
    if args.page == "reproduction":
        return _report_reproduction(args, command)
    if args.page == "obstacles":
        return _report_obstacles(args)
    if args.page == "seeds":
        return _report_seeds(args)
    if args.page == "checkpoints":
        return _report_checkpoints(args)
    if args.page in ("robust", "robust-targets", "deployable"):
        return _report_suite_section(args)
    for folder in args.results:
        if not ((Path(folder) / "summary.json").is_file() or Path(folder).suffix == ".json" and Path(folder).is_file()):
            raise ConfigError(f"--results {folder!r}: neither a folder `aemcarl benchmark` wrote (summary.json) nor "
                              "the .json of `aemcarl evaluate --out`")
    if args.page == "fault":
        return _report_fault(args, command)
    _refuse_flags(args, "ceiling", ("--runs", "--study"), "`report reproduction`")
    from aemcarl.benchmark.ceiling_page import (
        CROWDNAV_SETTINGS,
        blame_section,
        case_outcomes,
        ceiling_figure,
        ceiling_page,
        ceiling_rows,
        collision_blame,
        crowdnav_section,
        kept_fault_section,
        policy_success,
        recorded_crowdnav_success,
        recorded_success,
        search_section,
    )

    out = Path(args.out or f"docs/{args.page}.md")
    rows = ceiling_rows(margins=tuple(args.margin), workers=args.workers, progress=not args.no_progress,
                        only_cached=args.cached_only)
    success = recorded_success()
    for key, rates in policy_success([Path(f) for f in args.results]).items():  # a checkpoint's own 500-case test
        success[key] = {**rates, **success.get(key, {})}  # wins over a suite's smaller sample of it
    figure = out.parent / "figures" / "ceiling_vs_humans.png"
    ceiling_figure(rows, figure, success)
    page = ceiling_page(rows, success, command) + f"\n![ceiling vs humans](figures/{figure.name})\n"
    crowdnav = ceiling_rows(CROWDNAV_SETTINGS, (0.0,), workers=args.workers, progress=not args.no_progress,
                            only_cached=args.cached_only)
    page += "\n" + crowdnav_section(crowdnav, recorded_crowdnav_success())
    outcomes = case_outcomes([Path(f) for f in args.results])
    if any(policy == "search_cv" for policy, _ in outcomes):
        latency = None
        if args.latency:
            try:
                latency = json.loads(Path(args.latency).read_text())
            except (OSError, ValueError) as exc:
                raise ConfigError(f"--latency {args.latency!r}: not the JSON of benchmarks/search_latency.py --json "
                                  f"({type(exc).__name__})") from None
        page += "\n" + search_section(outcomes, latency)
    blame = collision_blame([Path(f) for f in args.results])
    if blame:
        page += "\n" + blame_section(blame)
    if args.teacher:
        from aemcarl.benchmark.ceiling_page import teacher_section

        orca, planned = (Path(f) for f in args.teacher)
        for folder in (orca, planned):
            if not (folder / "episodes.jsonl").is_file():
                raise ConfigError(f"--teacher {str(folder)!r}: not a results folder of `aemcarl benchmark`")
        page += "\n" + teacher_section(orca, planned, [Path(r) for r in args.teacher_runs],
                                       out.parent / "figures" / "teacher_curves.png")
    kept = kept_fault_section(out)  # written by `aemcarl report fault` from other results: kept
    page += f"\n{kept}" if kept else ""
    atomic_write(out, lambda tmp: Path(tmp).write_text(page))
    print(f"wrote {out} and {figure}")
    return 0


def _refuse_flags(args: argparse.Namespace, page: str, flags: tuple[str, ...], owner: str) -> None:
    """A one-line error naming the given `flags` of `report PAGE` that belong to another page (`owner`)."""
    given = [flag for flag in flags if getattr(args, flag[2:].replace("-", "_"))]
    if given:
        raise ConfigError(f"report {page}: {', '.join(given)} belong to {owner}")


OTHER_PAGES_FLAGS = ("--teacher", "--teacher-runs", "--latency", "--runs", "--cached-only", "--study")
"""The flags of `report ceiling` and `report reproduction`, refused by the section pages."""


def _report_fault(args: argparse.Namespace, command: str) -> int:
    """`aemcarl report fault --results FOLDER...`: every given policy's at-fault table, a section of docs/ceiling.md."""
    from aemcarl.benchmark.ceiling_page import write_fault_section

    _refuse_flags(args, "fault", OTHER_PAGES_FLAGS, "`report ceiling` / `report reproduction`")
    if not args.results:
        raise ConfigError("report fault: --results takes the results folders (or `evaluate --out` .json files) "
                          "whose collisions it classifies, got none")
    page = write_fault_section(Path(args.out or "docs/ceiling.md"), [Path(f) for f in args.results], command)
    print(f"wrote the at-fault section of {page}")
    return 0


def _report_obstacles(args: argparse.Namespace) -> int:
    """`aemcarl report obstacles --results FOLDER`: the obstacles suite's section of docs/results.md."""
    from aemcarl.benchmark.obstacles_page import scene_ceilings, scene_rows, write_obstacles_section

    _refuse_flags(args, "obstacles", ("--teacher", "--teacher-runs", "--latency", "--runs", "--study"),
                  "`report ceiling` / `report reproduction`")
    if len(args.results) != 1:
        raise ConfigError("report obstacles: --results takes one results folder of `aemcarl benchmark --suite "
                          f"obstacles`, got {' '.join(args.results) or 'none'}")
    folder = Path(args.results[0])
    rows = scene_rows(folder)
    ceilings = scene_ceilings(sorted({r["humans"] for r in rows}), max(r["n_episodes"] for r in rows))
    page = write_obstacles_section(Path(args.out or "docs/results.md"), folder, ceilings)
    print(f"wrote the obstacles section of {page}")
    return 0


def _report_seeds(args: argparse.Namespace) -> int:
    """`aemcarl report seeds --results FOLDER`: the paired seeds section of docs/results.md."""
    from aemcarl.benchmark.seeds_page import write_seeds_section

    _refuse_flags(args, "seeds", OTHER_PAGES_FLAGS, "`report ceiling` / `report reproduction`")
    if len(args.results) != 1:
        raise ConfigError("report seeds: --results takes one results folder of `aemcarl benchmark --suite seeds`, "
                          f"got {' '.join(args.results) or 'none'}")
    page = write_seeds_section(Path(args.out or "docs/results.md"), Path(args.results[0]))
    print(f"wrote the paired seeds section of {page}")
    return 0


def _report_suite_section(args: argparse.Namespace) -> int:
    """`report robust`, `report robust-targets`, `report deployable`: a suite's section between its markers."""
    _refuse_flags(args, args.page, OTHER_PAGES_FLAGS, "`report ceiling` / `report reproduction`")
    folders = [Path(f) for f in args.results]
    if args.page == "robust":
        from aemcarl.benchmark.robust_page import write_robust_section

        folders = folders or [Path("results/robust"), Path("results/robust_mix")]
        page = write_robust_section(Path(args.out or "docs/results.md"), folders)
    elif args.page == "robust-targets":
        from aemcarl.benchmark.robust_page import write_targets_section

        if len(folders) > 1:
            raise ConfigError("report robust-targets: --results takes one folder of the replays' `aemcarl evaluate "
                              f"--out` results, got {' '.join(args.results)}")
        replays = folders[0] if folders else Path("runs/replay")
        page = write_targets_section(Path(args.out or "docs/results.md"), replays)
    else:
        from aemcarl.benchmark.deployable_page import default_page, suite_of, write_deployable_table

        if len(folders) != 1:
            raise ConfigError("report deployable: --results takes one results folder of `aemcarl benchmark --suite "
                              f"deployable|deployable_robust|deployable_all`, got {' '.join(args.results) or 'none'}")
        page = write_deployable_table(Path(args.out) if args.out else default_page(suite_of(folders[0])), folders[0])
    print(f"wrote the {args.page} section of {page}")
    return 0


def _report_checkpoints(args: argparse.Namespace) -> int:
    """`aemcarl report checkpoints`: the manifests' tables in docs/checkpoints.md and the README's headline table."""
    from aemcarl.benchmark.checkpoints_page import write_checkpoint_tables

    _refuse_flags(args, "checkpoints", (*OTHER_PAGES_FLAGS, "--results"), "other pages")
    page = Path(args.out or "docs/checkpoints.md")
    readme = page.parent.parent / "README.md"  # the docs folder's project
    written = write_checkpoint_tables(page, readme if readme.is_file() else None)
    print("rewrote the tables of " + " and ".join(map(str, written)))
    return 0


def _report_reproduction(args: argparse.Namespace, command: str) -> int:
    """`aemcarl report reproduction --results FOLDER [--teacher-runs RUN...]`: docs/reproduction.md."""
    from aemcarl.benchmark.reproduction import reproduction_page
    from aemcarl.io import atomic_write

    _refuse_flags(args, "reproduction", ("--teacher", "--teacher-runs", "--latency", "--cached-only"),
                  "`report ceiling`")
    if len(args.results) > 1 or (args.results and not (Path(args.results[0]) / "episodes.jsonl").is_file()):
        raise ConfigError("report reproduction: --results takes one results folder of `aemcarl benchmark` (the "
                          "reproduction suite; without it: the shipped checkpoints' recorded rates), got "
                          + " ".join(args.results))
    out = Path(args.out or "docs/reproduction.md")
    figures = out.parent / "figures"
    results = Path(args.results[0]) if args.results else None
    page = reproduction_page(results, [Path(r) for r in args.runs], figures, command, [Path(r) for r in args.study])
    atomic_write(out, lambda tmp: Path(tmp).write_text(page))
    print(f"wrote {out} and its figures in {figures}")
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    """Train a learned policy: imitation from ORCA, then RL; resumable; tests the best checkpoint at the end."""
    import dataclasses
    import shlex

    from aemcarl.train.config import TRAIN_PRESETS

    if args.status is not None:
        from aemcarl.train.status import run_statuses

        print("\n\n".join("\n".join(status.lines()) for status in run_statuses(Path(args.status))))
        return 0
    if args.policy is None:
        raise ConfigError("train: --policy is required (or --status RUN to see where a run stands)")
    base = TRAIN_PRESETS.get(args.preset)
    if base is None:
        from aemcarl.errors import unknown_name

        raise unknown_name("preset", args.preset, TRAIN_PRESETS)
    if args.schedule is not None:
        from aemcarl.train.config import with_schedule

        base = with_schedule(base, args.schedule)
    policy = args.policy
    if args.gru_steps not in (None, "adaptive"):
        if policy != "aemcarl" or args.gru_steps not in ("1", "2", "3"):
            raise ConfigError(f"--gru-steps {args.gru_steps!r}: expected 1, 2, 3 or adaptive, with --policy aemcarl")
        policy = f"aemcarl_gru{args.gru_steps}"
    overrides: dict = {}
    reward = {k: v for k, v in (("beta", args.beta), ("sigma_xy", args.sigma_xy), ("sigma_theta", args.sigma_theta),
                                ("dt_agent", args.dt_agent), ("dt_obstacle", args.dt_obstacle),
                                ("progress", args.progress_reward)) if v is not None}
    if args.reward is not None:
        if args.reward == "vanilla" and policy == "aemcarl":
            policy = "aemcarl_vanilla"
        reward["kind"] = args.reward
    if reward:
        from aemcarl.policies.registry import learned_spec

        reward.setdefault("kind", learned_spec(policy).reward)
        overrides["reward"] = reward
    simulation = sim_overrides(args)
    make_config(args.preset, **simulation)  # a bad scenario or recording fails now, not after imitation
    overrides.update(simulation)
    il = dataclasses.replace(base.il, **{k: v for k, v in (("episodes", args.il_episodes), ("epochs", args.il_epochs),
                                                           ("teacher", args.il_policy)) if v is not None})
    if il.teacher in ("ceiling", "ceiling_orca"):
        from aemcarl.plan.clairvoyant import reactive_reason

        why = reactive_reason(make_config(args.preset, **simulation))
        if why:
            raise ConfigError(f"--il-policy {il.teacher} needs a non-reactive training setting: {why}")
    rl_fields = {"episodes": args.episodes, "train_batches": args.train_batches, "num_envs": args.num_envs,
                 "epsilon_start": args.epsilon_start, "epsilon_end": args.epsilon_end,
                 "val_interval": args.val_interval, "val_cases": args.val_cases, "val_humans": args.val_humans,
                 "validation": args.validation, "sync_interval": args.sync_interval, "staleness": args.staleness}
    rl = dataclasses.replace(base.rl, **{k: v for k, v in rl_fields.items() if v is not None})
    optim = dataclasses.replace(base.optim, **{k: v for k, v in (("name", args.optimizer), ("learning_rate", args.lr))
                                               if v is not None})
    config = dataclasses.replace(base, policy=policy, sim_overrides=overrides, il=il, rl=rl, optim=optim,
                                 seed=args.seed or 0, device=args.device, init_from=args.init_from,
                                 compile=args.compile)
    if args.device == "cuda":
        import torch

        if not torch.cuda.is_available():
            raise ConfigError("--device cuda: no CUDA device is available here")
    if args.seeds is not None and args.seed is not None:
        raise ConfigError("--seed and --seeds: give one of them")
    out = Path(args.out or f"runs/{policy}")
    command = "aemcarl " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:] else "aemcarl train"
    runs = [(config, out)] if args.seeds is None else [
        (dataclasses.replace(config, seed=seed), out / f"seed{seed}") for seed in args.seeds]
    for config, run_dir in runs:
        if args.seeds is not None:
            print(f"seed {config.seed} -> {run_dir}", flush=True)
        # --resume over several seeds: a seed not started yet starts, a finished and tested one is skipped
        resume = args.resume and (args.seeds is None or (run_dir / "config.json").exists())
        _train_one(args, config, run_dir, command, resume)
    return 0


def _train_one(args: argparse.Namespace, config: TrainConfig, out: Path, command: str, resume: bool) -> None:
    """Train (or resume) one run, then test its kept checkpoint on `--test-cases` test cases."""
    import dataclasses

    from aemcarl.io import read_manifest
    from aemcarl.train.trainer import Trainer

    policy = config.policy
    trainer = Trainer(config, out, resume=resume, command=command, show_progress=not args.no_progress,
                      workers=args.workers, ray=args.ray, ray_address=args.ray_address)
    tested = read_manifest(out / "best.pt").get("test_metrics", {}).get("cases")
    if resume and trainer.progress.phase == "done" and tested == (args.test_cases or None):
        print(f"{out}: trained and tested earlier, skipped")
        return
    _first_compile_notice()
    summary = trainer.fit()
    timers = summary["timers"]
    print(f"trained {policy} (seed {config.seed}) in {summary['seconds'] / 60:.1f} min, "
          f"{summary['cpu_utilisation']:.2f} cores busy on average "
          f"(exploration {timers['simulation'] / 60:.1f} min of which lookahead+network "
          f"{timers['lookahead'] / 60:.1f}, gradient steps {timers['gradient'] / 60:.1f}, "
          f"imitation fit {timers['imitation_fit'] / 60:.1f}, validation {timers['validation'] / 60:.1f}, "
          f"learner waiting {timers['waiting'] / 60:.1f}); "
          f"best on validation at episode {summary['best_episode']}: {out / 'best.pt'}")
    if args.test_cases:
        from aemcarl.evaluate.metrics import summarize
        from aemcarl.evaluate.runner import run_episodes
        from aemcarl.policies.loading import load_policy

        test_cfg = dataclasses.replace(trainer.sim_cfg, reward=make_config(config.sim_preset).reward)
        learned, manifest = load_policy(policy, test_cfg, out / "best.pt")
        records, _ = run_episodes(learned, test_cfg, "test", range(args.test_cases))
        metrics = {k: v for k, v in summarize(records).items() if not k.endswith("_ci")}
        metrics["cases"] = args.test_cases
        manifest["test_metrics"] = metrics
        save_json(manifest, out / "best.json")
        print(f"test ({args.test_cases} cases): success {metrics['success_rate']:.3f}, "
              f"collision {metrics['collision_rate']:.3f}, timeout {metrics['timeout_rate']:.3f}, "
              f"nav time {metrics['nav_time']:.2f} s")


def cmd_benchmark(args: argparse.Namespace) -> int:
    """Run a suite (resuming what a results folder already holds) and write its tables, figures and page."""
    import shlex

    from aemcarl.benchmark import load_suite, play, write_report, write_results_page
    from aemcarl.benchmark.execute import SUITE_FILE, played_suite
    from aemcarl.benchmark.report import headline, summarize_cells
    from aemcarl.benchmark.suite import changed_policies, suite_settings

    suite = load_suite(args.suite)
    playing = suite
    if args.only:
        names = suite.policy_names()
        unknown = [name for name in args.only if name not in names]
        if unknown:
            raise ConfigError(f"--only {' '.join(unknown)}: not a policy of suite {suite.name!r} "
                              f"(its policies: {', '.join(names)})")
        playing = dataclasses.replace(suite, policies=tuple(suite.entry(name) for name in dict.fromkeys(args.only)))
    out = Path(args.out or f"results/{suite.name}")
    stored = out / SUITE_FILE
    settings = suite_settings(suite)
    episodes = out / "episodes.jsonl"
    if stored.is_file() and not (episodes.is_file() and episodes.stat().st_size):
        stored.unlink()  # a folder whose first run failed before its first episode holds nothing to keep
    if stored.is_file():
        saved = played_suite(out)
        if suite_settings(saved) != settings:
            changed = changed_policies(saved, suite)
            if changed is None:
                raise ConfigError(f"results folder {str(out)!r} holds another suite ({saved.get('name')!r} with other "
                                  "settings): choose another --out")
            added, dropped = changed
            parts = [f"adds {', '.join(added)}"] if added else []
            if dropped:
                parts.append(f"drops {', '.join(dropped)} (their episodes stay in the folder, out of its tables)")
            print(f"{out}: the suite {' and '.join(parts)}; its episodes so far are kept")
    out.mkdir(parents=True, exist_ok=True)
    save_json(suite.to_dict(), stored)
    _first_compile_notice()
    backend = "ray" if args.ray or args.ray_address else "local"
    log, seconds = play(playing, out, workers=args.workers, use_ray=args.ray, ray_address=args.ray_address,
                        chunk=args.chunk, batch=args.batch, show_progress=not args.no_progress)
    timing = out / "timing.json"  # one entry per run that played episodes
    runs = json.loads(timing.read_text())["runs"] if timing.is_file() else []
    played = len(log.rows) - sum(r["episodes"] for r in runs)
    if played > 0:
        runs.append({"seconds": seconds, "workers": args.workers, "backend": backend, "episodes": played})
    save_json({"runs": runs}, timing)
    total = sum(r["seconds"] for r in runs)
    if args.ceiling:
        _suite_ceilings(suite, args)
    written = write_report(out, suite, log, runs, render=not args.no_render)
    print(f"benchmark {suite.name}: {len(log.rows)} episodes in {out} ({seconds / 60:.1f} min this run, "
          f"{total / 60:.1f} min in all)")
    for kind, paths in written.items():
        for path in paths:
            print(f"  {kind}: {path}")
    if args.results_page:
        command = "aemcarl " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:] else "aemcarl benchmark"
        page = write_results_page(Path(args.results_page), out, suite, command)
        print(f"  page: {page}")
    print(headline(summarize_cells(suite, log)))
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    """Print how run B differs from run A per cell and metric, with p-values."""
    from aemcarl.benchmark import compare, format_comparison, load_summary
    from aemcarl.benchmark.compare import compare_paired
    from aemcarl.benchmark.execute import EPISODES_FILE, load_log

    summaries = load_summary(args.a), load_summary(args.b)  # both must be results folders (or summary files)
    folders = [Path(args.a), Path(args.b)]
    if all((f / EPISODES_FILE).is_file() for f in folders):  # the same seeded cases: paired tests
        rows = compare_paired(*(list(load_log(f).rows.values()) for f in folders), alpha=args.alpha)
    else:
        rows = compare(*summaries, alpha=args.alpha)
    if not rows:
        raise ConfigError(f"{args.a!r} and {args.b!r} share no cell (policy, scenario, humans, visibility)")
    if args.significant:
        rows = [r for r in rows if r["significant"]]
    if args.json:
        print(json.dumps(rows))
    else:
        print(format_comparison(rows))
        print(f"* p < {args.alpha} (two-sided)")
    return 0


def cmd_plot_curves(args: argparse.Namespace) -> int:
    """Draw the runs' learning curves and print each method's last validation and trend per part."""
    from aemcarl.benchmark.curves import curve_trend, plot_curves, summarize_curves

    if Path(args.out).suffix.lower() != ".png":
        raise ConfigError(f"--out {args.out!r}: expected a .png file")
    rows = [r for r in summarize_curves(args.runs) if r["gradient_steps"]]
    trends = [curve_trend(r) for r in rows]
    for r, t in zip(rows, trends, strict=True):
        r["trend"] = {"verdict": t.verdict, "slope_per_100k": t.slope, "margin": t.margin, "half_from": t.half_from}
    if args.json:
        print(json.dumps(rows))
    else:
        print("| method | part | seeds | gradient steps | success (mean) | min | max | slope, last half | trend |")
        print("|---|---|---|---:|---:|---:|---:|---|---|")
        for r, t in zip(rows, trends, strict=True):
            print(f"| {r['method']} | {r['part']} | {','.join(map(str, r['seeds']))} | {r['gradient_steps'][-1]} | "
                  f"{r['mean'][-1]:.3f} | {r['min'][-1]:.3f} | {r['max'][-1]:.3f} | {t.slope_text} | {t.verdict} |")
    print(f"wrote {plot_curves(args.runs, args.out)}", file=sys.stderr if args.json else sys.stdout)
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    """Export a value network to ONNX and check it against torch on simulated states."""
    import torch

    from aemcarl.deploy.export import export_onnx, parity
    from aemcarl.deploy.navigator import load_value_policy, provenance

    torch.set_num_threads(1)
    out = Path(args.out)
    if out.suffix != ".onnx":
        raise ConfigError(f"--out must end in .onnx, got {args.out!r}")
    policy, manifest, _ = load_value_policy(args.checkpoint or args.policy, args.kinematics,
                                            expect=args.policy if args.checkpoint else None)
    lookahead_model = "learned" if policy.lookahead_model == "learned" else "constant_velocity"
    export_onnx(policy, out, provenance(policy.name, lookahead_model, "onnx", manifest))
    check = parity(policy, out.read_bytes(), states=args.check_states)
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB, policy {policy.name}); checked on {check['states']} "
          f"simulated states: max |value difference| {check['max_value_difference']:.2e}, "
          f"same action in {check['same_action']}/{check['states']}")
    return 0


def cmd_ros2(args: argparse.Namespace) -> int:
    """Drive a ROS 2 robot: odometry, goal and people over DDS in, Twist on cmd_vel out."""
    try:
        import cyclonedds  # noqa: F401
    except ImportError:
        raise ConfigError("the ROS 2 bridge needs cyclonedds: pip install 'aemcarl[deploy]'") from None
    from aemcarl.deploy import Navigator
    from aemcarl.deploy.contract import load_obstacles
    from aemcarl.deploy.navigator import CrowdLimit
    from aemcarl.deploy.ros2 import BridgeConfig, Ros2Bridge, dds_config_from_environment

    # every flag is checked before the seconds of loading a network: a bad one is exit 2 now, not a crash later
    config = BridgeConfig(
        odom_topic=args.odom_topic, goal_topic=args.goal_topic, people_topic=args.people_topic,
        cmd_topic=args.cmd_topic, status_topic=args.status_topic, rate=args.rate, stale_after=args.stale_after,
        odom_max_age=args.odom_max_age, people_max_age=args.people_max_age, max_future=args.max_future,
        person_radius=args.person_radius, goal_tolerance=args.goal_tolerance, robot_radius=args.robot_radius,
        v_pref=args.v_pref, max_speed=args.max_speed, max_accel=args.max_accel,
        status_interval=args.status_interval, domain_id=args.domain_id,
        dds_config=dds_config_from_environment(args.dds_from_environment),
    )
    limit = CrowdLimit(args.max_people or None, args.view_radius or None)
    walls = load_obstacles(args.obstacles) if args.obstacles else None
    if args.backend == "torch":
        import torch

        torch.set_num_threads(1)
    navigator = Navigator.from_checkpoint(args.checkpoint, lookahead=args.lookahead, backend=args.backend,
                                          kinematics=args.kinematics, limit=limit)
    if walls is not None:
        navigator.set_obstacles(walls)
    bridge = Ros2Bridge(navigator, config)
    network = "CYCLONEDDS_URI" if config.dds_config else "loopback only"
    print(f"aemcarl ros2: {navigator!r} on DDS domain {config.domain_id} ({network}); "
          f"{config.odom_topic}, {config.goal_topic}, {config.people_topic} -> {config.cmd_topic} "
          f"at {1 / bridge.period:.1f} Hz, status on {config.status_topic}"
          + (f"; {len(walls)} static obstacle segments" if walls is not None else ""), flush=True)

    import signal

    def interrupt(_signum: int, _frame: object) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, interrupt)  # a service manager's stop: stand still, then exit
    sent = None
    try:
        sent = bridge.spin(args.duration)
    except KeyboardInterrupt:
        pass
    finally:
        bridge.stop()
    bridge.report()
    print(f"stopped{'' if sent is None else f' after {sent} commands'}", flush=True)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    from aemcarl import __version__

    parser = Parser(prog="aemcarl", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"aemcarl {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("cases", help="print the initial states of seeded cases")
    _sim_arguments(p)
    p.add_argument("--phase", default="test", help="val, test or train (default test)")
    p.add_argument("--count", type=count_int, default=10, help="number of cases (default 10)")
    p.add_argument("--start", type=count_int, default=0, help="first case number (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_cases)

    for name, func, text in (
        ("simulate", cmd_simulate, "run (and render) one episode"),
        ("evaluate", cmd_evaluate, "evaluate a robot policy on seeded cases"),
    ):
        p = sub.add_parser(name, help=text)
        _sim_arguments(p)
        p.add_argument("--policy", default=None,
                       help="robot policy: orca, rvo, linear, a learned one (aemcarl, sarl, ...) or your own "
                            "module:Class (default orca; with --checkpoint, the policy its manifest names)")
        p.add_argument("--checkpoint", default=None, help="weights of a learned policy (default: the shipped ones)")
        p.add_argument("--safety-space", type=non_negative_float, default=0.0, help="ORCA robot's extra radius (m)")
        p.add_argument("--lookahead", default=None,
                       help="how a value policy predicts people when planning: ground_truth (the simulator's "
                            "oracle), constant_velocity or learned (default: as trained)")
        p.add_argument("--phase", default="test", help="val, test or train (default test)")
        if name == "simulate":
            p.add_argument("--case", type=count_int, default=0, help="case number (default 0)")
            p.add_argument("--render", action="append", help="write a .png, .gif or .mp4 (repeatable)")
            p.add_argument("--beside-ceiling", action="store_true",
                           help="also play the clairvoyant plan of the case and render it beside (non-reactive "
                                "settings)")
        else:
            p.add_argument("--cases", type=positive_int, default=500, help="number of cases from 0 (default 500)")
            p.add_argument("--batch", type=positive_int, default=DEFAULT_BATCH,
                           help=f"episodes simulated together (default {DEFAULT_BATCH})")
            p.add_argument("--json", action="store_true", help="print one JSON object")
            p.add_argument("--record", action="store_true",
                           help="write the result into the checkpoint's manifest, with its per-case outcomes (for "
                                "paired tests); NAME@ensemble's into NAME/ensemble/NAME@ensemble.json")
            p.add_argument("--ceiling", action="store_true",
                           help="also the clairvoyant ceiling of these cases (non-reactive settings; cached in "
                                "results/ceiling): achievable success, success / ceiling, solvable failures")
            p.add_argument("--workers", type=positive_int, default=os.cpu_count() or 1,
                           help="processes playing the cases (default: the cores; results do not depend on it)")
            p.add_argument("--out", default=None, help="also write the result to FILE.json or FILE.csv (per episode)")
            p.add_argument("--no-progress", action="store_true", help="no progress bar")
            p.add_argument("--seeds", type=seeds_or_all, default=None,
                           help="play the cases with each shipped training seed of --policy (0,1,2 or all): "
                                "mean, standard deviation and each seed")
        p.set_defaults(func=func)

    p = sub.add_parser("ceiling", help="achievable success: the clairvoyant planner on non-reactive cases (cached)")
    _sim_arguments(p)
    p.add_argument("--cases", type=positive_int, default=500, help="number of cases from 0 (default 500)")
    p.add_argument("--phase", default="test", help="val, test or train (default test)")
    p.add_argument("--margin", type=non_negative_float, nargs="+", default=[0.0],
                   help="clearance (m) required at every step, one or more (default 0: the protocol's rule)")
    p.add_argument("--workers", type=positive_int, default=os.cpu_count() or 1,
                   help="processes (default: one per core)")
    p.add_argument("--max-expansions", type=positive_int, default=DEFAULT_EXPANSIONS,
                   help=f"the search's node budget per case (default {DEFAULT_EXPANSIONS:,}); a larger one searches "
                        "again only the cached cases a smaller one left undecided")
    p.add_argument("--cache", default=None, help="cache folder (default results/ceiling)")
    p.add_argument("--json", action="store_true", help="print one JSON object (per-case rows included)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_ceiling)

    p = sub.add_parser("report", help="write a results page of the docs from the package's own measurements")
    p.add_argument("page", help="ceiling: achievable success per setting and margin (docs/ceiling.md); "
                   "fault: who closed the gap, every policy of --results (a section of docs/ceiling.md); "
                   "obstacles: the obstacles suite's section of docs/results.md (--out: that page); "
                   "seeds: the seeds suite's paired section of docs/results.md; "
                   "checkpoints: the shipped checkpoints' tables (docs/checkpoints.md, README.md); "
                   "robust, robust-targets: the robust suites' sections of docs/results.md; "
                   "deployable: a deployable suite's table (docs/guide/robot.md; deployable_all: docs/results.md); "
                                "reproduction: the paper's claims with seeds (docs/reproduction.md)")
    p.add_argument("--out", default=None, help="the page to write (default docs/PAGE.md; obstacles, seeds: "
                                                  "docs/results.md; fault: docs/ceiling.md)")
    p.add_argument("--results", nargs="*", default=[],
                   help="benchmark result folders, or `evaluate --out` .json files, whose policies' success the "
                        "page sets against the ceiling")
    p.add_argument("--margin", type=non_negative_float, nargs="+", default=[0.0, 0.1, 0.2],
                   help="ceiling: the clearances (m) of its rows (default 0 0.1 0.2)")
    p.add_argument("--cached-only", action="store_true",
                   help="ceiling: search nothing; rows the cache does not hold whole say so")
    p.add_argument("--teacher", nargs=2, default=None, metavar=("ORCA_TAUGHT", "PLANNER_TAUGHT"),
                   help="ceiling: add the teacher experiment from these two results folders (benchmarks/teacher/)")
    p.add_argument("--runs", nargs="*", default=[],
                   help="reproduction: training runs (or manifests) whose learning curves the page draws beside "
                        "the shipped AEMCARL and SARL seeds'")
    p.add_argument("--study", nargs="*", default=[],
                   help="reproduction: the training runs of the reward-parameter study (each changes one parameter "
                        "of the adaptive reward, evaluated at 20 humans with `evaluate --record`)")
    p.add_argument("--latency", default=None,
                   help="ceiling: search_cv's decision times, the JSON `python benchmarks/search_latency.py --json` "
                        "printed")
    p.add_argument("--teacher-runs", nargs="*", default=[],
                   help="ceiling: training runs or manifests whose validation curves the teacher section draws")
    p.add_argument("--workers", type=positive_int, default=os.cpu_count() or 1,
                   help="processes (default: one per core)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("benchmark", help="run a benchmark suite: tables, figures, videos (resumable)")
    p.add_argument("--suite", default="quick",
                   help="paper, realcrowd, quick, deployable, deployable_robust, deployable_all, robust, robust_mix, "
                        "seeds, reproduction, obstacles or a suite .toml file (default quick)")
    p.add_argument("--out", default=None, help="results folder (default results/SUITE)")
    p.add_argument("--workers", type=positive_int, default=1, help="worker processes (or Ray CPUs) (default 1)")
    p.add_argument("--ray", action="store_true", help="run the episodes as tasks on a local Ray instance")
    p.add_argument("--ray-address", default=None, help="run on the Ray cluster at ADDRESS (implies --ray)")
    p.add_argument("--chunk", type=positive_int, default=250, help="cases per task (default 250)")
    p.add_argument("--batch", type=positive_int, default=DEFAULT_BATCH,
                   help=f"episodes simulated together in a task (default {DEFAULT_BATCH})")
    p.add_argument("--results-page", default=None, help="also write a Markdown results page (e.g. docs/results.md)")
    p.add_argument("--no-render", action="store_true", help="skip the trajectory plots and GIFs")
    p.add_argument("--only", nargs="+", default=None, metavar="POLICY",
                   help="play only these of the suite's policies now (e.g. one just shipped); the folder keeps the "
                        "whole suite, a later run without --only plays the rest")
    p.add_argument("--ceiling", action="store_true",
                   help="also the clairvoyant ceiling of every non-reactive setting (a ceiling row in the tables and "
                        "a line in the success plot; cached, so a second run only reads it)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_benchmark)

    p = sub.add_parser("compare", help="difference of two benchmark results per method and metric")
    p.add_argument("a", help="results folder A")
    p.add_argument("b", help="results folder B")
    p.add_argument("--alpha", type=open_unit_float, default=0.05, help="significance level (default 0.05)")
    p.add_argument("--significant", action="store_true", help="only the significant differences")
    p.add_argument("--json", action="store_true", help="print JSON rows")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("plot-curves", help="learning curves of training runs: validation success vs gradient steps")
    p.add_argument("runs", nargs="+", help="run folders (each holds curve.json; seeds of one policy share a band)")
    p.add_argument("--out", default="curves.png", help="the PNG to write (default curves.png)")
    p.add_argument("--json", action="store_true", help="print the curves as JSON rows instead of a table")
    p.set_defaults(func=cmd_plot_curves)

    p = sub.add_parser("export", help="export a value network to ONNX for `Navigator(backend='onnx')`")
    p.add_argument("--policy", required=True, help="learned policy (aemcarl, sarl, ...)")
    p.add_argument("--checkpoint", default=None, help="weights (default: the shipped ones)")
    p.add_argument("--out", required=True, help="the .onnx file to write")
    p.add_argument("--kinematics", default=None, help="holonomic or unicycle (default: as trained)")
    p.add_argument("--check-states", type=positive_int, default=50,
                   help="simulated states the export is checked on against torch (default 50)")
    p.set_defaults(func=cmd_export)

    p = sub.add_parser("ros2", help="drive a ROS 2 robot over DDS (odometry, goal, people in; cmd_vel out)")
    p.add_argument("--checkpoint", required=True, help="policy name, .pt checkpoint or exported .onnx")
    p.add_argument("--backend", default="torch", help="torch or onnx (default torch)")
    p.add_argument("--lookahead", default="constant_velocity", help="constant_velocity or learned (MP-RGL)")
    p.add_argument("--kinematics", default=None, help="holonomic or unicycle (default: as trained)")
    p.add_argument("--odom-topic", default="/odom", help="nav_msgs/Odometry (default /odom)")
    p.add_argument("--goal-topic", default="/goal_pose", help="geometry_msgs/PoseStamped (default /goal_pose)")
    p.add_argument("--people-topic", default="/people", help="people_msgs/People (default /people)")
    p.add_argument("--cmd-topic", default="/cmd_vel", help="geometry_msgs/Twist out (default /cmd_vel)")
    p.add_argument("--rate", type=positive_float, default=None,
                   help="commands per second (default: 1 / the control period the policy was trained for)")
    p.add_argument("--stale-after", type=positive_float, default=0.5,
                   help="seconds without odometry or people before it commands zero velocity (default 0.5)")
    p.add_argument("--odom-max-age", type=positive_float, default=0.5,
                   help="largest age of odometry by its header.stamp, s (default 0.5)")
    p.add_argument("--people-max-age", type=positive_float, default=0.5,
                   help="largest age of the people by their header.stamp, s (default 0.5)")
    p.add_argument("--max-future", type=non_negative_float, default=0.1,
                   help="how far a stamp may lie ahead of this clock, s (default 0.1)")
    p.add_argument("--person-radius", type=positive_float, default=0.3, help="radius of a tracked person (0.3 m)")
    p.add_argument("--robot-radius", type=positive_float, default=0.3, help="the robot's radius (0.3 m)")
    p.add_argument("--v-pref", type=positive_float, default=1.0, help="the robot's top speed (1.0 m/s)")
    p.add_argument("--goal-tolerance", type=positive_float, default=None,
                   help="distance at which the goal is reached, m (default: the robot's radius)")
    p.add_argument("--max-speed", type=positive_float, default=None, help="speed limit, m/s (default: --v-pref)")
    p.add_argument("--max-accel", type=positive_float, default=None,
                   help="limit on the change of the command, m/s^2 (default: off, as the networks trained)")
    p.add_argument("--max-people", type=count_int, default=DEFAULT_MAX_PEOPLE,
                   help=f"only the nearest K people reach the network (default {DEFAULT_MAX_PEOPLE}; 0: all)")
    p.add_argument("--view-radius", type=non_negative_float, default=DEFAULT_VIEW_RADIUS,
                   help=f"only people within R m reach the network (default {DEFAULT_VIEW_RADIUS:g}; 0: any distance)")
    p.add_argument("--status-topic", default="/aemcarl/status", help="std_msgs/String JSON status out")
    p.add_argument("--obstacles", default=None,
                   help="static obstacles: a .json or .yaml list of [x0, y0, x1, y1] segments in the odometry frame")
    p.add_argument("--status-interval", type=positive_float, default=5.0,
                   help="seconds between status lines and messages (default 5)")
    p.add_argument("--domain-id", type=count_int, default=0, help="ROS_DOMAIN_ID (default 0)")
    p.add_argument("--dds-from-environment", action="store_true",
                   help="use the Cyclone DDS config in CYCLONEDDS_URI (default: loopback only, multicast off)")
    p.add_argument("--duration", type=positive_float, default=None, help="stop after SECONDS (default: run on)")
    p.set_defaults(func=cmd_ros2)

    p = sub.add_parser("train", help="train a learned policy (imitation + RL), resumable")
    p.add_argument("--status", default=None, metavar="RUN",
                   help="print where the run in folder RUN stands (progress, ETA, last validations; each seed's "
                        "for a --out folder of seeds) and exit")
    p.add_argument("--policy", required=False,
                   help="learned policy (cadrl, sarl, rgl_linear, aemcarl, ...; an unknown name lists all)")
    p.add_argument("--gru-steps", default=None, help="aemcarl: 1, 2, 3 or adaptive (default adaptive)")
    p.add_argument("--reward", default=None, help="vanilla or adaptive (default: the policy's own)")
    for flag, text in (("beta", "weight of p_collision (2.0)"), ("sigma-xy", "position std (2.0)"),
                       ("sigma-theta", "heading std (2.0)"), ("dt-agent", "robot look-ahead s (0.4)"),
                       ("dt-obstacle", "human look-ahead s (0.5)")):
        kind = non_negative_float if flag == "beta" else positive_float
        p.add_argument(f"--{flag}", type=kind, default=None, help=f"adaptive reward: {text}")
    p.add_argument("--progress-reward", type=non_negative_float, default=None, metavar="W",
                   help="add W per metre of progress toward the goal along the route (default 0: CrowdNav's "
                        "reward; for scenes with obstacles)")
    _sim_arguments(p)
    p.add_argument("--out", default=None, help="run directory (default runs/POLICY)")
    p.add_argument("--resume", action="store_true", help="continue the run in --out")
    p.add_argument("--init-from", default=None,
                   help="start from these weights (a shipped name or a .pt of the same policy), e.g. to train on "
                        "denser crowds; add --il-episodes 0 to skip imitation")
    p.add_argument("--schedule", default=None,
                   help="named schedule: default, aemcarl_paper (the official AEMCARL configuration) or crowdnav "
                        "(CrowdNav's SARL); the flags below change one value of it at a time")
    p.add_argument("--compile", choices=("auto", "on", "off"), default="auto",
                   help="torch.compile the training step: auto (default: where it pays, AEMCARL's networks), on, off")
    p.add_argument("--il-episodes", type=count_int, default=None, help="ORCA demonstrations (default 3000)")
    p.add_argument("--il-epochs", type=count_int, default=None, help="imitation epochs (default 50)")
    p.add_argument("--il-policy", default=None,
                   help="who demonstrates: orca (default, CrowdNav), ceiling (the clairvoyant planner's verified "
                        "arrivals; invisible robot or replay only) or ceiling_orca (the two alternating)")
    p.add_argument("--episodes", type=count_int, default=None, help="RL episodes (default 10000)")
    p.add_argument("--train-batches", type=count_int, default=None, help="gradient steps per episode (default 25)")
    p.add_argument("--num-envs", type=positive_int, default=None, help="episodes explored at once (default 16)")
    p.add_argument("--epsilon-start", type=unit_float, default=None,
                   help="exploration rate at the first RL episode (default 0.5; lower it to fine-tune)")
    p.add_argument("--epsilon-end", type=unit_float, default=None,
                   help="exploration rate after the decay (default 0.1)")
    p.add_argument("--val-interval", type=positive_int, default=None,
                   help="episodes between validations (default 1000)")
    p.add_argument("--val-cases", type=positive_int, default=None, help="validation cases (default 100)")
    p.add_argument("--validation", default=None,
                   help="validation set choosing the kept checkpoint: training_crowd (CrowdNav's), crowds "
                        "(--val-cases at each of 5/10/15/20 humans), mix (crowds + square crossing + social force), "
                        "real (crowds + lively mixed crowds + replay of the recordings), dense (10/20/30 "
                        "humans + replay) or obstacles (every scene with obstacles at 10 humans, corridor and "
                        "doorway at 20)")
    p.add_argument("--val-humans", type=count_int, default=None,
                   help="humans in validation (default: as in training)")
    p.add_argument("--optimizer", default=None, help="adam or sgd (default adam)")
    p.add_argument("--lr", type=positive_float, default=None, help="RL learning rate (default 0.001)")
    p.add_argument("--sync-interval", type=positive_int, default=None,
                   help="episodes per exploration round, played with one set of weights (default 50)")
    p.add_argument("--staleness", type=count_int, default=None,
                   help="rounds the acting weights lag the learner (default 1: explorers and learner overlap; 0: "
                        "they take turns)")
    p.add_argument("--workers", type=count_int, default=1,
                   help="explorer processes beside the learner (default 1: both cores busy; 0: one process). "
                        "The run is the same for any number")
    p.add_argument("--ray", action="store_true", help="explorers as Ray actors on a local Ray instance (127.0.0.1)")
    p.add_argument("--ray-address", default=None,
                   help="explorers as actors of this Ray cluster; the learner stays here")
    p.add_argument("--seed", type=count_int, default=None, help="torch / exploration seed (default 0)")
    p.add_argument("--seeds", type=seed_list, default=None,
                   help="train these seeds one after another (e.g. 0,1,2), each in OUT/seedS")
    p.add_argument("--device", default="cpu", help="cpu or cuda (default cpu)")
    p.add_argument("--test-cases", type=count_int, default=500, help="test cases run on the best checkpoint (0: none)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_train)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the `aemcarl` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    np.set_printoptions(precision=5)
    try:
        return args.func(args)
    except AemcarlError as exc:
        print(f"aemcarl: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader went away (`aemcarl ... | head`): stop quietly, as Unix tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
