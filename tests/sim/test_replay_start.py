"""Replayed crowds: the robot never starts on top of a pedestrian, and a policy can train on a recording."""

import numpy as np

from aemcarl.sim import make_config, sample_episode
from aemcarl.sim.recordings import load_recording


def test_no_pedestrian_stands_on_the_robots_start():
    for name in ("eth_univ", "ucy_zara01"):
        cfg = make_config("paper", scenario="replay", train_scenario="replay", recording=name)
        rec = load_recording(name)
        clearance = cfg.robot_radius + cfg.human_radius + cfg.reward.discomfort_dist
        for case in range(120):
            drawn = sample_episode(cfg, "test", case)[1]
            for times, xy in rec.tracks.values():
                t = drawn.start_time
                if len(times) > 1 and times[0] <= t <= times[-1]:
                    where = np.array([np.interp(t, times, xy[:, 0]), np.interp(t, times, xy[:, 1])])
                    assert np.linalg.norm(where - drawn.robot[0:2]) >= clearance


def test_training_on_a_recording_widens_the_replay_memory(tmp_path):
    from aemcarl.train.config import ImitationConfig, RLConfig, TrainConfig
    from aemcarl.train.trainer import Trainer

    config = TrainConfig(policy="sarl", sim_preset="paper",
                         sim_overrides={"scenario": "replay", "train_scenario": "replay", "recording": "eth_univ"},
                         il=ImitationConfig(episodes=4, epochs=1),
                         rl=RLConfig(episodes=4, train_batches=1, num_envs=4, val_interval=4, val_cases=2,
                                     checkpoint_interval=4, target_update=4))
    trainer = Trainer(config, tmp_path / "run", show_progress=False)
    trainer.fit()
    assert trainer.memory.rows.shape[1] > 5 and len(trainer.progress.rl_done) == 4
