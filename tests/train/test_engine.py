"""The training engine: explorers beside the learner give the same run wherever they play."""

import json
import os
import signal

import pytest
import torch

from aemcarl.train.config import ImitationConfig, RLConfig, TrainConfig
from aemcarl.train.explorers import ProcessPool, explorer_pool
from aemcarl.train.trainer import Trainer

# 24 RL episodes in rounds of 6: four rounds, so the explorers run ahead of the learner.
TINY = TrainConfig(
    policy="sarl", sim_overrides={"human_num": 2}, il=ImitationConfig(episodes=30, epochs=2),
    rl=RLConfig(episodes=24, train_batches=3, num_envs=4, val_interval=12, val_cases=4, checkpoint_interval=12,
                target_update=6, sync_interval=6),
)


def _run(tmp_path, name, **explorers):
    trainer = Trainer(TINY, tmp_path / name, show_progress=False, **explorers)
    summary = trainer.fit()
    blob = torch.load(tmp_path / name / "checkpoint.pt", weights_only=False)
    blob["journal"] = (tmp_path / name / "memory.journal").read_bytes()  # every push to the replay memory
    log = [line.split(",")[1:] for line in (tmp_path / name / "log.csv").read_text().splitlines()]  # no time
    return blob, log, summary


def _same_run(a, b):
    (blob_a, log_a, _), (blob_b, log_b, _) = a, b
    for key in blob_a["model"]:
        assert torch.equal(blob_a["model"][key], blob_b["model"][key]), key
    assert blob_a["memory"] == blob_b["memory"] and blob_a["journal"] == blob_b["journal"]  # the same memory
    assert blob_a["progress"]["rl_done"] == blob_b["progress"]["rl_done"] == list(range(24))
    assert log_a == log_b


def test_one_or_two_worker_processes_give_the_in_process_run_bit_for_bit(tmp_path):
    inline = _run(tmp_path, "inline", workers=0)
    one = _run(tmp_path, "one", workers=1)
    _same_run(inline, one)
    _same_run(inline, _run(tmp_path, "two", workers=2))
    timers = one[2]["timers"]
    assert timers["explorer_cpu"] > 0 and timers["learner_cpu"] > 0 and inline[2]["timers"]["explorer_cpu"] == 0
    manifest = json.loads((tmp_path / "one" / "best.json").read_text())
    assert manifest["explorers"] == {"kind": "process", "workers": 1} and manifest["cpu_utilisation"] > 0


def test_a_ray_explorer_gives_the_same_run_as_a_local_one(tmp_path):
    pytest.importorskip("ray")
    _same_run(_run(tmp_path, "local", workers=1), _run(tmp_path, "ray", workers=1, ray=True))


def test_rounds_cut_at_checkpoints_and_act_with_weights_one_round_old(tmp_path):
    trainer = Trainer(TINY, tmp_path / "run", show_progress=False)
    rounds = trainer.rounds()
    assert [len(r) for r in rounds] == [6, 6, 6, 6]
    assert [k for r in rounds for k, _ in r] == list(range(24))
    assert [trainer._acting_version(r) for r in range(4)] == [-1, -1, 0, 1]  # staleness 1


def test_a_dead_worker_is_an_error_not_a_hang():
    pool = explorer_pool(TINY, workers=1)
    assert isinstance(pool, ProcessPool)
    try:
        process = pool.links[0][0]
        os.kill(process.pid, signal.SIGKILL)
        process.join()
        with pytest.raises(RuntimeError, match="explorer process 0 died"):
            pool.submit(0, [(0, 3030)], {})
            pool.result(0)
    finally:
        pool.close()


def test_train_seeds_one_after_another_each_in_its_folder_and_resume_skips_finished_ones(tmp_path, capsys):
    from aemcarl.cli import main

    argv = ["train", "--policy", "sarl", "--humans", "2", "--il-episodes", "12", "--il-epochs", "1", "--episodes",
            "8", "--train-batches", "2", "--num-envs", "4", "--val-cases", "2", "--sync-interval", "4",
            "--test-cases", "2", "--workers", "0", "--no-progress", "--out", str(tmp_path / "runs")]
    assert main([*argv, "--seeds", "0,1"]) == 0
    for seed in (0, 1):
        manifest = json.loads((tmp_path / "runs" / f"seed{seed}" / "best.json").read_text())
        assert manifest["train"]["seed"] == seed and manifest["test_metrics"]["cases"] == 2
    capsys.readouterr()
    assert main([*argv, "--seeds", "0,1,2", "--resume"]) == 0
    out = capsys.readouterr().out
    assert out.count("trained and tested earlier, skipped") == 2 and "trained sarl (seed 2)" in out
    with pytest.raises(SystemExit) as bad:
        main([*argv, "--seeds", "0,0"])
    assert bad.value.code == 2 and "expected distinct seeds" in capsys.readouterr().err


def test_the_workers_of_a_killed_learner_exit():
    import subprocess
    import sys
    import time
    from pathlib import Path

    code = (
        "import os, signal\n"
        "from aemcarl.train.config import TrainConfig\n"
        "from aemcarl.train.explorers import ProcessPool\n"
        "if __name__ == '__main__':\n"
        "    pool = ProcessPool(TrainConfig(policy='sarl'), 1)\n"
        "    print(pool.links[0][0].pid, flush=True)\n"
        "    os.kill(os.getpid(), signal.SIGKILL)\n"
    )
    learner = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert learner.returncode == -signal.SIGKILL
    status = Path(f"/proc/{int(learner.stdout.split()[0])}/status")
    deadline = time.monotonic() + 30
    while status.exists() and "\nState:\tZ" not in status.read_text() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not status.exists() or "\nState:\tZ" in status.read_text()  # gone (or a zombie nobody reaps)
