import json

import pytest
import torch

from aemcarl.errors import CheckpointMismatch, ConfigError
from aemcarl.io import load_weights, save_weights
from aemcarl.policies.registry import build_value_policy
from aemcarl.sim import make_config
from aemcarl.train.config import ImitationConfig, RLConfig, TrainConfig
from aemcarl.train.memory import ReplayMemory
from aemcarl.train.trainer import Trainer, discounted_returns

TINY = TrainConfig(
    policy="sarl", sim_overrides={"human_num": 2}, il=ImitationConfig(episodes=40, epochs=3),
    rl=RLConfig(episodes=24, train_batches=5, num_envs=4, val_interval=12, val_cases=6, checkpoint_interval=6,
                target_update=6),
)


def test_tiny_run_end_to_end_improves_imitation_loss(tmp_path):
    trainer = Trainer(TINY, tmp_path / "run", show_progress=False)
    summary = trainer.fit()
    rows = [line.split(",") for line in (tmp_path / "run" / "log.csv").read_text().splitlines()]
    header = rows[0]
    il_losses = [float(r[header.index("loss")]) for r in rows[1:] if r[header.index("phase")] == "il"]
    assert len(il_losses) == 3 and il_losses[-1] < il_losses[0]
    assert len(trainer.progress.rl_done) == 24 and summary["best_episode"] >= 0
    manifest = json.loads((tmp_path / "run" / "best.json").read_text())
    for key in ("policy", "command", "commit", "train_seconds", "machine", "test_metrics"):
        assert key in manifest
    assert (tmp_path / "run" / "config.json").exists() and list((tmp_path / "run" / "tb").iterdir())


def test_resume_continues_without_losing_episodes(tmp_path, monkeypatch):
    run = tmp_path / "run"
    trainer = Trainer(TINY, run, show_progress=False)
    original = Trainer._save_checkpoint
    calls = {"n": 0}

    def save_then_die(self):
        original(self)
        calls["n"] += 1
        if self.progress.phase == "rl" and len(self.progress.rl_done) >= 12:
            raise KeyboardInterrupt  # killed right after a checkpoint at 12 episodes

    monkeypatch.setattr(Trainer, "_save_checkpoint", save_then_die)
    with pytest.raises(KeyboardInterrupt):
        trainer.fit()
    monkeypatch.setattr(Trainer, "_save_checkpoint", original)
    with pytest.raises(ConfigError, match="already holds a 'sarl' run: pass --resume"):
        Trainer(TINY, run, show_progress=False)
    resumed = Trainer(TINY, run, resume=True, show_progress=False)
    assert len(resumed.progress.rl_done) == 12 and resumed.progress.phase == "rl"
    resumed.fit()
    assert resumed.progress.rl_done == list(range(24))


def test_resume_refuses_another_config(tmp_path):
    Trainer(TINY, tmp_path / "run", show_progress=False)  # writes config.json
    other = TrainConfig(policy="sarl", sim_overrides={"human_num": 3}, il=TINY.il, rl=TINY.rl)
    with pytest.raises(ConfigError, match="started with sim_overrides"):
        Trainer(other, tmp_path / "run", resume=True, show_progress=False)


def test_unknown_policy_and_config_key():
    with pytest.raises(ConfigError, match="unknown learned policy 'sral'"):
        TrainConfig(policy="sral")
    with pytest.raises(ConfigError, match="unknown train config key 'epochs'"):
        TrainConfig.from_dict({"epochs": 3})


def test_checkpoint_of_another_model_is_refused(tmp_path):
    cfg = make_config("crowdnav")
    sarl = build_value_policy("sarl", cfg)
    save_weights(sarl.model, tmp_path / "sarl.pt", {"policy": "sarl"})
    lm = build_value_policy("lm_sarl", cfg)
    with pytest.raises(CheckpointMismatch, match="holds a 'sarl' model, not 'lm_sarl'"):
        load_weights(lm.model, tmp_path / "sarl.pt", "lm_sarl")
    # same name, other shapes
    blob = torch.load(tmp_path / "sarl.pt", weights_only=True)
    blob["policy"] = "lm_sarl"
    torch.save(blob, tmp_path / "fake.pt")
    with pytest.raises(CheckpointMismatch, match="has shape"):
        load_weights(lm.model, tmp_path / "fake.pt", "lm_sarl")
    loaded = build_value_policy("sarl", cfg)
    load_weights(loaded.model, tmp_path / "sarl.pt", "sarl")
    rows = torch.randn(3, 5, 13)
    torch.testing.assert_close(loaded.model(rows), sarl.model(rows))


def test_discounted_returns_and_memory_ring():
    torch.testing.assert_close(discounted_returns([0.0, 0.0, 1.0], 0.5), torch.tensor([0.25, 0.5, 1.0]))
    memory = ReplayMemory(4, 2, 3)
    memory.push(torch.ones(3, 2, 3), torch.zeros(3, 2, dtype=torch.bool), torch.tensor([1.0, 2.0, 3.0]))
    memory.push(torch.ones(2, 1, 3), torch.zeros(2, 1, dtype=torch.bool), torch.tensor([4.0, 5.0]))
    assert len(memory) == 4 and memory.values.tolist() == [5.0, 2.0, 3.0, 4.0]
    assert memory.mask[0].tolist() == [False, True]  # one-human state padded to two


def test_model_predictive_training_learns_the_humans_next_states(tmp_path):
    """MP-RGL: the memory keeps the true next human states and the predictor's error on them falls."""
    import dataclasses

    config = dataclasses.replace(TINY, policy="mp_rgl_onestep", il=ImitationConfig(episodes=40, epochs=6))
    trainer = Trainer(config, tmp_path / "run", show_progress=False)
    before = None
    original = trainer._loss

    def spy(rows, mask, values, targets):
        nonlocal before
        assert targets is not None and targets.shape == (*rows.shape[:2], 4)
        with torch.no_grad():
            error = trainer.model.prediction_loss(rows, mask, targets, trainer.sim_cfg.time_step).item()
        before = error if before is None else before
        spy.last = error
        return original(rows, mask, values, targets)

    trainer._loss = spy
    trainer.fit()
    assert trainer.memory.human_targets is not None and trainer.memory.human_targets.abs().sum() > 0
    assert spy.last < 0.5 * before


def test_validation_sets_cover_the_crowds_they_name(tmp_path):
    import dataclasses

    from aemcarl.evaluate.metrics import summarize
    from aemcarl.evaluate.runner import run_episodes

    config = dataclasses.replace(TINY, rl=dataclasses.replace(TINY.rl, validation="crowds"))
    trainer = Trainer(config, tmp_path / "run", show_progress=False)
    metrics = trainer.validate(cases=3)
    assert set(metrics["parts"]) == {"5h", "10h", "15h", "20h"}
    per_crowd = []
    trainer.model.eval()
    for humans in (5, 10, 15, 20):  # the same episodes evaluate plays, val seeds only
        records, _ = run_episodes(trainer.policy, trainer.sim_cfg, "val", range(3), human_num=humans)
        per_crowd += records
        assert metrics["parts"][f"{humans}h"]["success_rate"] == summarize(records)["success_rate"]
    assert metrics["success_rate"] == pytest.approx(summarize(per_crowd)["success_rate"])
    mix = Trainer(dataclasses.replace(TINY, rl=dataclasses.replace(TINY.rl, validation="mix")), tmp_path / "mix",
                  show_progress=False).validate(cases=2)
    assert {"10h train_scenario=square_crossing", "10h human_policy=social_force"} <= set(mix["parts"])
    real = Trainer(dataclasses.replace(TINY, rl=dataclasses.replace(TINY.rl, validation="real")), tmp_path / "real",
                   show_progress=False)
    parts = real.validate(cases=2)["parts"]
    eth = "trainh scenario=replay train_scenario=replay recording=eth_univ"
    assert {"15h train_scenario=lively human_policy=mixed", eth} <= set(parts)
    real.model.eval()
    replay = dataclasses.replace(real.sim_cfg, scenario="replay", train_scenario="replay", recording="eth_univ")
    records, _ = run_episodes(real.policy, replay, "val", range(2))
    assert parts[eth]["success_rate"] == summarize(records)["success_rate"]  # evaluate's val crossings


def test_dense_validation_plays_each_crowd_under_the_config_evaluate_uses(tmp_path, monkeypatch):
    import dataclasses

    import aemcarl.train.trainer as trainer_module

    played = []
    real_run = trainer_module.run_episodes

    def spy(policy, cfg, phase, cases, *args, human_num=None, **kwargs):
        played.append((cfg.scenario, human_num, cfg.human_num_min, cfg.episode_time_limit, phase))
        return real_run(policy, cfg, phase, cases, *args, human_num=human_num, **kwargs)

    monkeypatch.setattr(trainer_module, "run_episodes", spy)
    config = dataclasses.replace(TINY, sim_preset="paper", sim_overrides={"human_num": 30, "human_num_min": 10},
                                 rl=dataclasses.replace(TINY.rl, validation="dense"))
    trainer = Trainer(config, tmp_path / "run", show_progress=False)
    assert trainer.sim_cfg.episode_time_limit == pytest.approx(37.5)  # training: every crowd gets the widened limit
    parts = trainer.validate(cases=1)["parts"]
    assert {"10h", "20h", "30h"} <= set(parts) and len(parts) == 5
    circle = {humans: (minimum, limit) for scenario, humans, minimum, limit, _ in played if scenario != "replay"}
    assert circle == {10: (None, 20.0), 20: (None, 20.0), 30: (None, pytest.approx(37.5))}
    assert {phase for *_, phase in played} == {"val"}
    assert sum(scenario == "replay" for scenario, *_ in played) == 2


def test_an_unknown_validation_set_is_a_config_error():
    with pytest.raises(ConfigError, match="unknown validation set 'all'"):
        TrainConfig(rl=RLConfig(validation="all"))


def test_training_on_mixed_crowd_sizes_stores_padded_episodes(tmp_path):
    import dataclasses

    config = dataclasses.replace(TINY, sim_overrides={"human_num": 6, "human_num_min": 1},
                                 il=ImitationConfig(episodes=12, epochs=1),
                                 rl=dataclasses.replace(TINY.rl, episodes=16, num_envs=8))
    trainer = Trainer(config, tmp_path / "run", show_progress=False)
    trainer.fit()  # slots grow mid-episode when a larger crowd starts in another env
    assert len(trainer.progress.rl_done) == 16 and trainer.memory.rows.shape[1] == 6
    filled = trainer.memory.mask[: len(trainer.memory)]
    assert filled.all(dim=1).sum() == 0 and filled.any(dim=1).any()  # some states padded, none empty


def test_init_from_starts_with_the_given_weights(tmp_path):
    import dataclasses

    from aemcarl.policies.loading import shipped_checkpoint

    config = dataclasses.replace(TINY, sim_overrides={}, init_from="sarl", il=ImitationConfig(episodes=0))
    trainer = Trainer(config, tmp_path / "run", show_progress=False)
    shipped = torch.load(shipped_checkpoint("sarl"), weights_only=True)["state_dict"]
    for key, value in trainer.model.state_dict().items():
        assert torch.equal(value, shipped[key])
    with pytest.raises(ConfigError, match="init_from 'nope.pt'"):
        Trainer(dataclasses.replace(config, init_from="nope.pt"), tmp_path / "other", show_progress=False)


def test_a_run_killed_before_its_first_checkpoint_resumes_with_its_log_header(tmp_path):
    """Resumed with nothing to resume from, the run starts its log over: header first, not rows alone."""
    from aemcarl.train.status import LOG_FIELDS, run_status

    run = tmp_path / "run"
    Trainer(TINY, run, show_progress=False)._log({"phase": "val", "episode": 0, "success_rate": 0.5})
    assert not (run / "checkpoint.pt").exists()  # killed here, before its first checkpoint
    resumed = Trainer(TINY, run, resume=True, show_progress=False)
    resumed._log({"phase": "val", "episode": 0, "success_rate": 0.5})
    lines = (run / "log.csv").read_text().splitlines()
    assert lines[0] == ",".join(LOG_FIELDS) and len(lines) == 2
    (run / "log.csv").write_text("\n".join(lines[1:]) + "\n")  # a log written before the fix: no header
    assert run_status(run).validations[0]["success_rate"] == "0.5"


def test_checkpoints_hold_the_journal_length_not_the_memory_and_a_run_begun_without_a_journal_resumes(
        tmp_path, monkeypatch):
    """Each checkpoint is kept (small: the memory is in memory.journal) and resumes to the same end; an older
    run's checkpoint, which holds its memory, resumes to the same run and keeps no journal."""
    run = tmp_path / "run"
    whole = Trainer(TINY, run, show_progress=False)
    whole.fit()
    blob = torch.load(run / "checkpoint.pt", weights_only=False)
    assert set(blob["memory"]) == {"journal_bytes", "cursor", "size"}
    assert (run / "memory.journal").stat().st_size == blob["memory"]["journal_bytes"]
    kept = sorted(p.name for p in (run / "checkpoints").iterdir())
    assert kept[0] == "rl_episode_000000.pt"  # the end of imitation; its epochs' checkpoints are not kept
    assert kept[-1] == "rl_episode_000024.pt" and "rl_episode_000012.pt" in kept

    import shutil

    shutil.copy(run / "checkpoints" / "rl_episode_000012.pt", run / "checkpoint.pt")  # back to episode 12
    again = Trainer(TINY, run, resume=True, show_progress=False)
    again.fit()
    assert all(torch.equal(a, b) for a, b in zip(again.model.state_dict().values(),
                                                 whole.model.state_dict().values(), strict=True))

    old = tmp_path / "old"  # the same run, killed at 12 episodes, as an older version wrote it
    original = Trainer._save_checkpoint

    def save_then_die(self):
        original(self)
        if self.progress.phase == "rl" and len(self.progress.rl_done) >= 12:
            raise KeyboardInterrupt

    monkeypatch.setattr(Trainer, "_save_checkpoint", save_then_die)
    with pytest.raises(KeyboardInterrupt):
        Trainer(TINY, old, show_progress=False).fit()
    monkeypatch.setattr(Trainer, "_save_checkpoint", original)
    killed = torch.load(old / "checkpoint.pt", weights_only=False)
    memory = ReplayMemory(TINY.rl.capacity, 2, whole.memory.rows.shape[2])
    from aemcarl.train.memory import MemoryJournal

    memory.journal = MemoryJournal(old / "memory.journal")
    memory.load_state_dict(killed["memory"])
    memory.journal = None
    killed["memory"] = memory.state_dict()  # the tensors themselves
    torch.save(killed, old / "checkpoint.pt")
    for path in [old / "memory.journal", *(old / "checkpoints").iterdir()]:
        path.unlink()
    resumed = Trainer(TINY, old, resume=True, show_progress=False)
    resumed.fit()
    assert resumed.memory.journal is None and not (old / "memory.journal").exists()
    assert all(torch.equal(a, b) for a, b in zip(resumed.model.state_dict().values(),
                                                 whole.model.state_dict().values(), strict=True))
    assert "rows" in torch.load(old / "checkpoint.pt", weights_only=False)["memory"]
