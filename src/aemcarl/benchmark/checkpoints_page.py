"""The shipped checkpoints' tables (`aemcarl report checkpoints`): every checkpoint, the seeds, the README's headline.

Every number comes from a manifest's recorded test metrics (`test_metrics_by_humans`, written by `aemcarl
evaluate --policy P --preset PRESET --humans N --cases 500 --record`). The tables sit between their markers in
docs/checkpoints.md and README.md.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from aemcarl.io import rewrite_section
from aemcarl.policies.loading import shipped_root

BEGIN, END = "<!-- checkpoint table: aemcarl report checkpoints -->", "<!-- end checkpoint table -->"
HEADLINE_BEGIN, HEADLINE_END = "<!-- headline table: aemcarl report checkpoints -->", "<!-- end headline table -->"
SEEDS_BEGIN, SEEDS_END = "<!-- seeds table: aemcarl report checkpoints -->", "<!-- end seeds table -->"

CROWDS = ("5", "10", "15", "20")
HEADLINE = ("aemcarl", "aemcarl@ensemble", "aemcarl_robust", "aemcarl_linear", "aemcarl_mp", "sarl", "sarl_paper",
            "sarl_paper@ensemble", "sarl_robust", "lm_sarl", "rgl_linear", "mp_rgl_multistep", "g_gcnrl",
            "aemcarl_vanilla")
"""The policies of the README's table (the rest are on docs/checkpoints.md); NAME@ensemble is its seeds' plan."""


def checkpoint_table(root: Path) -> str:
    """One row per checkpoint and crowd size, from the manifests' test_metrics_by_humans."""
    lines = ["| policy | preset | lookahead | humans | success | collision | timeout | nav time (s) | train min | "
             "kept by validation | trained by |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for manifest_path in sorted(root.glob("*/*.json")):
        m = json.loads(manifest_path.read_text())
        by_crowd = m.get("test_metrics_by_humans", {})
        for humans, t in sorted(by_crowd.items(), key=lambda kv: [int(x) for x in kv[0].split("-")]):
            preset = m.get("train", {}).get("sim_preset", "?")
            lines.append(f"| {m['policy']} | {preset} | {m.get('lookahead', '?')} | {humans} | "
                         f"{t['success_rate']:.3f} | {t['collision_rate']:.3f} | {t['timeout_rate']:.3f} | "
                         f"{t['nav_time']:.2f} | {m.get('train_seconds', 0) / 60:.0f} | {validation_rule(m)} | "
                         f"`{m.get('command', '')}` @ {m.get('commit', '')[:8]} |")
    return "\n".join(lines)


def validation_rule(manifest: dict) -> str:
    """Which validation chose the checkpoint: the set's name, its cases and crowd, the episode it picked."""
    rl = manifest.get("train", {}).get("rl", {})
    name = rl.get("validation", "training_crowd")
    if name == "training_crowd":
        humans = rl.get("val_humans") or manifest.get("sim", {}).get("human_num", "?")
        name = f"{rl.get('val_cases', '?')} val cases at {humans} humans"
    return f"{name}, episode {manifest.get('best_episode', '?')}"


def headline_table(root: Path) -> str:
    """Success rate at 5 / 10 / 15 / 20 humans (500 test cases each) of the `HEADLINE` policies."""
    from aemcarl.policies.loading import ensemble_base, ensemble_record

    lines = ["| policy | trained under preset | lookahead | 5 | 10 | 15 | 20 humans |", "|---|---|---|---|---|---|---|"]
    for name in HEADLINE:
        if (base := ensemble_base(name)) is None:
            m = by_manifest = json.loads((root / name / f"{name}.json").read_text())
        else:  # the recorded plan of the seeds; its preset and lookahead are its members'
            record = ensemble_record(name, root=root)
            if not record.is_file():
                continue
            by_manifest = json.loads(record.read_text())
            m = json.loads((root / base / "seeds" / f"{by_manifest['ensemble_of'][0]}.json").read_text())
        by = by_manifest.get("test_metrics_by_humans", {})
        cells = [f"{by[h]['success_rate']:.3f}" if h in by else "-" for h in ("5", "10", "15", "20")]
        preset = m.get("train", {}).get("sim_preset", "?")
        lines.append(f"| {name} | {preset} | {m.get('lookahead', '?')} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def commits(manifests: list[dict]) -> str:
    """The commits that trained the seeds: `abc12345` when one did, else `abc12345 (seeds 0, 1), ...`."""
    by_commit: dict[str, list[str]] = {}
    for m in manifests:
        by_commit.setdefault(str(m.get("commit", ""))[:8], []).append(str(m.get("train", {}).get("seed", "?")))
    if len(by_commit) == 1:
        return next(iter(by_commit))
    return ", ".join(f"{commit} (seed{'s' if len(seeds) > 1 else ''} {', '.join(seeds)})"
                     for commit, seeds in by_commit.items())


def seed_command(manifests: list[dict]) -> str:
    """The command that trained the seeds: one, or `--seeds N` with N named when each seed was its own run."""
    commands = list(dict.fromkeys(m.get("command", "").replace(" --resume", "") for m in manifests))  # resuming
    if len(commands) == 1:  # changes no run
        return f"`{commands[0]}`"
    general = {re.sub(r"--seeds \S+", "--seeds N", command) for command in commands}
    if len(general) == 1:
        seeds = ", ".join(str(m.get("train", {}).get("seed", "?")) for m in manifests)
        return f"`{general.pop()}` (N = {seeds}, a run each)"
    return " / ".join(f"`{command}`" for command in commands)


def seeds_table(root: Path) -> str:
    """Per policy shipped as seeds: success and collision at each crowd, mean +- std (n - 1), then each seed."""
    lines = ["| policy | seeds | metric | " + " | ".join(f"{h} humans" for h in CROWDS) + " | trained by |",
             "|---|---|---|" + "---|" * len(CROWDS) + "---|"]
    for folder in sorted(path for path in root.glob("*/seeds") if path.is_dir()):
        manifests = sorted((json.loads(p.read_text()) for p in folder.glob("*@*.json")),
                           key=lambda m: m.get("train", {}).get("seed", 0))
        if not manifests:
            continue
        seeds = ", ".join(str(m.get("train", {}).get("seed", "?")) for m in manifests)
        for metric in ("success_rate", "collision_rate"):
            cells = []
            for h in CROWDS:
                values = [m["test_metrics_by_humans"][h][metric] for m in manifests
                          if h in m.get("test_metrics_by_humans", {})]
                if len(values) < len(manifests):
                    cells.append("-")
                    continue
                if len(values) == 1:  # one seed shipped so far: no spread to show
                    cells.append(f"{values[0]:.3f} (1 seed)")
                    continue
                mean = sum(values) / len(values)
                std = (sum((v - mean) ** 2 for v in values) / (len(values) - 1)) ** 0.5
                cells.append(f"{mean:.3f} +- {std:.3f} ({' / '.join(f'{v:.3f}' for v in values)})")
            lines.append(f"| {folder.parent.name} | {seeds} | {metric.split('_')[0]} | " + " | ".join(cells)
                         + f" | {seed_command(manifests)} @ {commits(manifests)} |")
        lines += _ensemble_rows(folder.parent, manifests)
    return "\n".join(lines)


def _ensemble_rows(folder: Path, seeds: list[dict]) -> list[str]:
    """`NAME@ensemble`'s recorded rates, its success paired against the mean of the seeds it plans with."""
    from aemcarl.benchmark.reproduction import SeedResult, paired_cell, seed_difference, seed_mean_difference
    from aemcarl.policies.loading import ensemble_record

    record = ensemble_record(f"{folder.name}@ensemble", root=folder.parent)
    if not record.is_file():
        return []
    ensemble = json.loads(record.read_text())
    by_crowd = ensemble.get("test_metrics_by_humans", {})
    members = ", ".join(name.partition("@")[2] for name in ensemble.get("ensemble_of", []))
    success, collision = [], []
    for h in CROWDS:
        if h not in by_crowd:
            success.append("-")
            collision.append("-")
            continue
        collision.append(f"{by_crowd[h]['collision_rate']:.3f}")
        cell = f"{by_crowd[h]['success_rate']:.3f}"
        theirs = [SeedResult.from_recorded(m["test_metrics_by_humans"][h]) for m in seeds
                  if h in m.get("test_metrics_by_humans", {})]
        mine = [SeedResult.from_recorded(by_crowd[h])]
        paired = seed_mean_difference(mine, theirs) if len(theirs) == len(seeds) else None
        if paired:  # and against each seed, paired on the same cases
            each = " / ".join(f"{seed_difference(mine, [seed]):+.3f}" for seed in theirs)
            cell += f"; vs the seeds' mean {paired_cell(*paired)}, vs each seed {each}"
        success.append(cell)
    first = next(iter(by_crowd), "")
    command = by_crowd.get(first, {}).get("command", "").replace(f"--humans {first}", "--humans N")
    return [f"| {folder.name}@ensemble | {members} | {metric} | " + " | ".join(cells)
            + f" | plans with the mean value of the seeds: `{command}` |"
            for metric, cells in (("success", success), ("collision", collision))]


def write_checkpoint_tables(page: Path, readme: Path | None, root: Path | None = None) -> list[Path]:
    """Rewrite the full and seeds tables of `page` and the headline table of `readme` (if given); the files written."""
    root = root or shipped_root()
    rewrite_section(page, BEGIN, END, checkpoint_table(root))
    rewrite_section(page, SEEDS_BEGIN, SEEDS_END, seeds_table(root))
    if readme is None:
        return [page]
    rewrite_section(readme, HEADLINE_BEGIN, HEADLINE_END, headline_table(root))
    return [page, readme]
