"""Where a training run stands, read from its folder alone (config.json, log.csv): no torch, no checkpoint load.

What `aemcarl train --status RUN` prints while a run trains in the background, or after it died (for the
`--out` folder of several seeds, each seed's run): phase, imitation epochs and RL episodes done out of the
schedule's, elapsed training time, an ETA from the recent RL rate, and the last validations.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path

from aemcarl.errors import ConfigError

LOG_FIELDS = ("time", "phase", "epoch", "episode", "epsilon", "loss", "success_rate", "collision_rate",
              "timeout_rate", "discounted_return")
"""Columns of a run's log.csv (train/ and val/ scalars in TensorBoard)."""


@dataclass(frozen=True)
class RunStatus:
    """A run's progress."""

    path: Path
    policy: str
    schedule: str
    phase: str
    il_epochs: tuple[int, int]
    rl_episodes: tuple[int, int]
    seconds: float
    eta_seconds: float | None
    validations: list[dict]
    parts: dict[int, dict[str, float]] = field(default_factory=dict)
    """Success per validation part (e.g. 5h ... 20h) at each validated episode, from the run's curve.json."""

    def lines(self, last: int = 3) -> list[str]:
        """Human-readable lines: progress, time, the last `last` validations."""
        (epochs, of_epochs), (episodes, of_episodes) = self.il_epochs, self.rl_episodes
        eta = "-" if self.eta_seconds is None else f"{self.eta_seconds / 3600:.2f} h"
        imitation = f"imitation epochs {epochs} / {of_epochs}" if of_epochs else "no imitation"
        out = [f"{self.path}: {self.policy}, schedule {self.schedule}, phase {self.phase}",
               f"{imitation}; RL episodes {episodes} / {of_episodes} ({episodes / of_episodes:.1%})"
               if of_episodes else imitation,
               f"trained {self.seconds / 3600:.2f} h; ETA {eta}"]
        for v in self.validations[-last:]:
            parts = self.parts.get(int(float(v["episode"])), {})
            each = f" ({', '.join(f'{k} {rate:.2f}' for k, rate in parts.items())})" if len(parts) > 1 else ""
            out.append(f"validation at episode {v['episode']}: success {float(v['success_rate']):.3f}{each}, "
                       f"collision {float(v['collision_rate']):.3f}, return {float(v['discounted_return']):.3f}")
        return out


def _log_rows(log_file: Path) -> list[dict]:
    """The rows of a log.csv, read with the standard columns where its header line is missing.

    (A run killed before its first checkpoint used to resume into a log without one.)
    """
    with log_file.open() as handle:
        first = handle.readline()
        handle.seek(0)
        header = None if first.startswith(LOG_FIELDS[0] + ",") else list(LOG_FIELDS)
        return list(csv.DictReader(handle, fieldnames=header))


ETA_WINDOW = 1000
"""RL episodes the ETA's rate is measured over: the recent pace (a run resumed on another machine, or at another
priority, runs at its new speed), validations included."""


def _seconds_per_episode(rows: list[dict], rl_start: float) -> float:
    """Training seconds per RL episode over the last `ETA_WINDOW` episodes logged (since the RL phase began if fewer).

    `rows` are the RL and validation rows of log.csv in order; their `time` is training seconds, cumulative
    over resumes.
    """
    points = [(int(float(r["episode"])), float(r["time"])) for r in rows if r["episode"] and r["time"]]
    last_episode, last_time = points[-1]
    recent = [(e, t) for e, t in points if e < last_episode and e >= last_episode - ETA_WINDOW]
    first_episode, first_time = recent[0] if recent else (0, rl_start)
    return (last_time - first_time) / max(last_episode - first_episode, 1)


def run_statuses(path: Path) -> list[RunStatus]:
    """The run in folder `path`, or each seed's run (`seedN/`) of a `--out` folder; a one-line ConfigError if none."""
    path = Path(path)
    if (path / "config.json").is_file():
        return [run_status(path)]
    seeds = sorted((run for run in path.glob("seed*") if (run / "config.json").is_file()),
                   key=lambda run: (len(run.name), run.name))
    if not seeds:
        raise ConfigError(f"--status {str(path)!r}: no training run there (no config.json, nor seedN/config.json)")
    return [run_status(run) for run in seeds]


def run_status(path: Path) -> RunStatus:
    """The status of the run in folder `path`; a one-line ConfigError if it holds no run."""
    path = Path(path)
    config_file, log_file = path / "config.json", path / "log.csv"
    if not config_file.is_file():
        raise ConfigError(f"--status {str(path)!r}: no training run there (no config.json)")
    config = json.loads(config_file.read_text())["train"]
    rows = _log_rows(log_file) if log_file.is_file() else []
    il = [r for r in rows if r["phase"] == "il"]
    rl = [r for r in rows if r["phase"] == "rl"]
    validations = [r for r in rows if r["phase"] == "val"]
    episodes = max((int(float(r["episode"])) for r in rl + validations if r["episode"]), default=0)
    total = int(config["rl"]["episodes"])
    seconds = float(rows[-1]["time"]) if rows else 0.0
    eta = None
    if episodes and total > episodes:
        paced = [r for r in rows if r["phase"] in ("rl", "val")]  # in log order
        eta = _seconds_per_episode(paced, float(il[-1]["time"]) if il else 0.0) * (total - episodes)
    finished = episodes >= total and (path / "best.pt").is_file() and bool(validations)
    phase = "done" if finished else ("rl" if episodes or rl else "il" if rows else "starting")
    epochs = max((int(float(r["epoch"])) + 1 for r in il if r["epoch"]), default=0)
    planned = int(config["il"]["epochs"]) if int(config["il"]["episodes"]) else 0  # no demonstrations: no imitation
    return RunStatus(path, config["policy"], config.get("schedule", "default"), phase,
                     (epochs, planned), (episodes, total), seconds, eta, validations, _curve_parts(path / "curve.json"))


def _curve_parts(curve_file: Path) -> dict[int, dict[str, float]]:
    """{episode: {part: success}} of a run's curve.json (empty without one, or for a run older than it)."""
    if not curve_file.is_file():
        return {}
    return {int(v["episode"]): {part: float(m["success_rate"]) for part, m in (v.get("parts") or {}).items()}
            for v in json.loads(curve_file.read_text()).get("validations", [])}
