"""Kill a training with SIGKILL at random points (during a checkpoint write too), resume it, and get the
uninterrupted run, bit for bit: weights, target network, optimizer, replay memory (its journal), best checkpoint,
log."""

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

CHILD = r'''
import os, signal, sys, tempfile
from pathlib import Path
import dataclasses
import aemcarl.io as io
from aemcarl.train import TRAIN_PRESETS, Trainer

out, resume, die_in_write = Path(sys.argv[1]), sys.argv[2] == "1", int(sys.argv[3])
writes = 0
original = io.atomic_write


def faulty(path, write):
    """The `die_in_write`-th checkpoint write leaves half a temporary file, then the process is killed."""
    global writes
    if Path(path).name == "checkpoint.pt":
        writes += 1
        if writes == die_in_write:
            fd, tmp = tempfile.mkstemp(dir=Path(path).parent, prefix=f".{Path(path).name}.", suffix=".tmp")
            os.close(fd)
            write(tmp)
            os.truncate(tmp, os.path.getsize(tmp) // 2)
            os.kill(os.getpid(), signal.SIGKILL)
    return original(path, write)


io.atomic_write = faulty
base = TRAIN_PRESETS["paper"]
config = dataclasses.replace(
    base, policy="sarl", sim_overrides={"human_num": 3}, seed=3, compile=os.environ.get("AEMCARL_COMPILE", "off"),
    il=dataclasses.replace(base.il, episodes=12, epochs=2),
    rl=dataclasses.replace(base.rl, episodes=40, num_envs=4, train_batches=2, batch_size=16, val_interval=8,
                           val_cases=4, checkpoint_interval=4, target_update=6, epsilon_decay=20),
)
Trainer(config, out, resume=resume, show_progress=False).fit()
'''


def _checkpoint_id(out: Path) -> tuple[int, int] | None:
    try:
        stat = (out / "checkpoint.pt").stat()
    except FileNotFoundError:
        return None
    return stat.st_ino, stat.st_mtime_ns


def _train(out: Path, resume: bool, die_in_write: int = -1, kill_after: tuple[int, float] | None = None,
           compile_mode: str = "off") -> int:
    """Run the child; returns its exit code.

    `kill_after = (k, seconds)`: SIGKILL it `seconds` after it has written its k-th checkpoint, if it is
    still running. Counted in checkpoints, not seconds, so the kill lands mid-run however fast the
    machine is at the moment.
    """
    env = {**os.environ, "PYTHONHASHSEED": "0", "AEMCARL_COMPILE": compile_mode}
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(out), "1" if resume else "0", str(die_in_write)],
                             env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    if kill_after is None:
        child.wait()
    else:
        checkpoints, seconds = kill_after
        seen, written = _checkpoint_id(out), 0
        while child.poll() is None and written < checkpoints:
            time.sleep(0.02)
            now = _checkpoint_id(out)
            written, seen = written + (now != seen), now
        try:
            child.wait(timeout=seconds)
        except subprocess.TimeoutExpired:
            child.send_signal(signal.SIGKILL)
            child.wait()
    if child.returncode not in (0, -signal.SIGKILL):
        raise AssertionError(child.stderr.read().decode()[-2000:])
    return child.returncode


def _state(out: Path) -> dict:
    blob = torch.load(out / "checkpoint.pt", weights_only=False)
    best = torch.load(out / "best.pt", weights_only=True)
    rows = list(csv.DictReader(open(out / "log.csv")))
    journal = (out / "memory.journal").read_bytes()  # every push, so the memory, bit for bit
    assert len(journal) == blob["memory"]["journal_bytes"]
    return {"model": blob["model"], "target": blob["target"], "optimizer": blob["optimizer"]["state"],
            "memory": blob["memory"], "journal": journal, "best": best["state_dict"],
            "rl_done": blob["progress"]["rl_done"],
            "validations": blob["progress"]["validations"], "log": [{k: v for k, v in r.items() if k != "time"}
                                                                    for r in rows]}


def _equal(a: object, b: object) -> bool:
    if isinstance(a, torch.Tensor):
        return isinstance(b, torch.Tensor) and a.shape == b.shape and torch.equal(a, b)
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_equal(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b, strict=True))
    return a == b


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> tuple[dict, float]:
    """The state at the end of the uninterrupted run, and its seconds."""
    out = tmp_path_factory.mktemp("whole")
    start = time.perf_counter()
    assert _train(out, resume=False) == 0
    return _state(out), time.perf_counter() - start


def test_a_run_killed_during_imitation_resumes_at_its_next_epoch(tmp_path, uninterrupted):
    reference, _ = uninterrupted
    out = tmp_path / "killed"
    assert _train(out, resume=False, die_in_write=2) == -signal.SIGKILL  # write 1: after imitation epoch 0
    blob = torch.load(out / "checkpoint.pt", weights_only=False)
    assert blob["progress"]["phase"] == "il" and blob["progress"]["il_epochs"] == 1
    assert _train(out, resume=True) == 0
    resumed = _state(out)
    for key in reference:
        assert _equal(resumed[key], reference[key]), key
    epochs = [row["epoch"] for row in resumed["log"] if row["phase"] == "il"]
    assert epochs == ["0", "1"]  # each imitation epoch logged once


def test_killed_and_resumed_training_equals_the_uninterrupted_run(tmp_path, uninterrupted):
    reference, whole_seconds = uninterrupted

    out = tmp_path / "killed"
    rng = np.random.default_rng(7)
    kills = [_train(out, resume=False, die_in_write=3)]  # dies inside its 3rd checkpoint write
    assert kills == [-signal.SIGKILL]
    assert list(out.glob(".checkpoint.pt.*.tmp")), "the fault left no half-written file behind"
    interval = whole_seconds / 10  # ~ the time between two of its checkpoints
    for _ in range(3):  # then killed at random moments: 1-2 checkpoints on, then up to one more interval
        kill_after = (int(rng.integers(1, 3)), float(rng.uniform(0.0, 1.0)) * interval)
        kills.append(_train(out, resume=True, kill_after=kill_after))
        if kills[-1] == 0:
            break
    assert kills.count(-signal.SIGKILL) >= 2, kills  # the write fault and at least one random kill
    while _train(out, resume=True) != 0:
        pass
    assert not list(out.glob(".*.tmp"))
    resumed = _state(out)
    for key in reference:
        assert _equal(resumed[key], reference[key]), key


def test_a_compiled_run_killed_and_resumed_equals_the_uninterrupted_compiled_run(tmp_path):
    """The rule for compiled runs: reproducible bit for bit with themselves, across a kill and a resume
    (their bits differ from an eager run's: Inductor orders the arithmetic its own way)."""
    whole = tmp_path / "whole"
    assert _train(whole, resume=False, compile_mode="on") == 0
    reference = _state(whole)
    out = tmp_path / "killed"
    assert _train(out, resume=False, die_in_write=3, compile_mode="on") == -signal.SIGKILL
    assert _train(out, resume=True, compile_mode="on") == 0
    resumed = _state(out)
    for key in reference:
        assert _equal(resumed[key], reference[key]), key
