"""Named training schedules: the values they set, one flag changing one value, the run recording them."""

import json

from aemcarl.cli import main
from aemcarl.train.config import SCHEDULES, TRAIN_PRESETS, TrainConfig, gradient_steps, with_schedule


def test_the_official_aemcarl_schedule():
    config = with_schedule(TRAIN_PRESETS["paper"], "aemcarl_paper")
    assert (config.il.episodes, config.il.epochs, config.il.learning_rate) == (200, 50, 0.01)
    assert (config.rl.episodes, config.rl.train_batches, config.rl.batch_size) == (10000, 100, 100)
    assert (config.optim.name, config.optim.learning_rate, config.optim.betas, config.optim.eps) == (
        "adam", 0.001, (0.9, 0.99), 1e-3)
    assert (config.rl.target_update, config.rl.epsilon_decay, config.rl.capacity) == (50, 4000, 100000)
    assert gradient_steps(config) == 1_000_000 and config.sim_preset == "paper"
    assert TrainConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config


def test_crowdnav_is_sgd_and_default_is_todays():
    assert SCHEDULES["crowdnav"][2].name == "sgd" and gradient_steps(with_schedule(TrainConfig(), "crowdnav")) == 1e6
    assert with_schedule(TrainConfig(), "default") == TrainConfig()


def test_a_flag_changes_one_value_and_the_run_records_the_schedule(tmp_path):
    out = tmp_path / "run"
    assert main(["train", "--policy", "sarl", "--preset", "paper", "--schedule", "aemcarl_paper", "--il-episodes", "4",
                 "--il-epochs", "1", "--episodes", "0", "--val-cases", "2", "--test-cases", "0", "--workers", "0",
                 "--no-progress", "--out", str(out)]) == 0
    config = json.loads((out / "config.json").read_text())
    config = config["train"]
    assert config["schedule"] == "aemcarl_paper" and config["il"]["episodes"] == 4 and config["il"]["epochs"] == 1
    assert config["rl"]["train_batches"] == 100 and config["optim"]["betas"] == [0.9, 0.99]


def test_an_unknown_schedule_is_a_one_line_error(capsys):
    assert main(["train", "--policy", "sarl", "--schedule", "paper_budget"]) == 2
    assert "unknown schedule 'paper_budget'" in capsys.readouterr().err


def test_status_of_a_run_and_of_no_run(tmp_path, capsys):
    out = tmp_path / "run"
    main(["train", "--policy", "sarl", "--preset", "paper", "--il-episodes", "4", "--il-epochs", "2",
          "--episodes", "20", "--val-interval", "10", "--val-cases", "2", "--test-cases", "0", "--workers", "0",
          "--num-envs", "4", "--sync-interval", "10", "--no-progress", "--out", str(out)])
    capsys.readouterr()
    assert main(["train", "--status", str(out)]) == 0
    text = capsys.readouterr().out
    assert "phase done" in text and "imitation epochs 2 / 2; RL episodes 20 / 20" in text
    assert "validation at episode 20: success" in text
    kept = sorted(p.name for p in (out / "weights").glob("*.pt"))  # the network of every curve point
    assert kept == ["episode_000000.pt", "episode_000010.pt", "episode_000020.pt"]
    assert main(["evaluate", "--policy", "sarl", "--checkpoint", str(out / "weights" / kept[1]), "--preset", "paper",
                 "--cases", "2", "--workers", "1", "--no-progress"]) == 0
    assert main(["train", "--status", str(tmp_path / "none")]) == 2
    assert "no training run there" in capsys.readouterr().err


def test_status_of_a_run_without_imitation_says_so(tmp_path):
    from aemcarl.train.status import run_status

    (tmp_path / "config.json").write_text(json.dumps({"train": {
        "policy": "sarl_obstacles", "schedule": "default", "il": {"episodes": 0, "epochs": 50},
        "rl": {"episodes": 100}}}))
    (tmp_path / "log.csv").write_text("time,phase,epoch,episode\n10.0,rl,,50\n")
    assert run_status(tmp_path).lines()[1] == "no imitation; RL episodes 50 / 100 (50.0%)"


def test_status_of_a_folder_of_seeds_lists_each_seed(tmp_path):
    from aemcarl.train.status import run_statuses

    for seed, done in ((0, 100), (1, 50), (10, 0)):
        run = tmp_path / f"seed{seed}"
        run.mkdir()
        (run / "config.json").write_text(json.dumps({"train": {
            "policy": "aemcarl", "schedule": "default", "il": {"episodes": 0, "epochs": 50},
            "rl": {"episodes": 100}}}))
        (run / "log.csv").write_text(f"time,phase,epoch,episode\n10.0,rl,,{done}\n" if done else "")
    assert [status.path.name for status in run_statuses(tmp_path)] == ["seed0", "seed1", "seed10"]
    assert [status.rl_episodes[0] for status in run_statuses(tmp_path)] == [100, 50, 0]


def test_status_eta_follows_the_recent_pace_not_the_whole_run(tmp_path):
    from aemcarl.train.status import ETA_WINDOW, run_status

    (tmp_path / "config.json").write_text(json.dumps({"train": {
        "policy": "aemcarl", "schedule": "aemcarl_paper", "il": {"episodes": 200, "epochs": 50},
        "rl": {"episodes": 10000}}}))
    rows, clock = ["time,phase,epoch,episode", "100.0,il,49,"], 100.0
    for episode in range(50, 3001, 50):
        clock += 50 * (10.0 if episode <= 1000 else 2.0)  # 10 s an episode at first, then 2 s
        rows.append(f"{clock},rl,,{episode}")
        if episode == 2500:  # a validation inside the window: its minute counts in the pace
            clock += 60.0
            rows.append(f"{clock},val,,{episode}")
    (tmp_path / "log.csv").write_text("\n".join(rows) + "\n")
    status = run_status(tmp_path)
    assert status.rl_episodes == (3000, 10000) and ETA_WINDOW == 1000
    assert status.eta_seconds == (2.0 * 1000 + 60.0) / 1000 * 7000
    (tmp_path / "log.csv").write_text("time,phase,epoch,episode\n100.0,il,49,\n400.0,rl,,100\n")
    assert run_status(tmp_path).eta_seconds == 3.0 * 9900  # fewer than the window: since the RL phase began


def test_status_shows_each_validation_part_from_the_curve(tmp_path):
    from aemcarl.train.status import run_status

    (tmp_path / "config.json").write_text(json.dumps({"train": {
        "policy": "aemcarl", "schedule": "aemcarl_paper", "il": {"episodes": 200, "epochs": 50},
        "rl": {"episodes": 10000}}}))
    (tmp_path / "log.csv").write_text("time,phase,epoch,episode,epsilon,loss,success_rate,collision_rate,timeout_rate,"
                                      "discounted_return\n5.0,val,,500,,,0.53,0.34,0.13,0.08\n")
    parts = {"5h": {"success_rate": 0.86}, "10h": {"success_rate": 0.6}, "15h": {"success_rate": 0.4},
             "20h": {"success_rate": 0.26}}
    (tmp_path / "curve.json").write_text(json.dumps({"validations": [{"episode": 500, "parts": parts}]}))
    assert run_status(tmp_path).lines()[-1] == ("validation at episode 500: success 0.530 (5h 0.86, 10h 0.60, "
                                                 "15h 0.40, 20h 0.26), collision 0.340, return 0.080")
