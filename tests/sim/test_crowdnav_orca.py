"""The ORCA robot on CrowdNav's 500 test cases gives exactly CrowdNav's result (see docs/protocol.md)."""

import numpy as np

from aemcarl.evaluate import run_episodes, summarize
from aemcarl.policies import OrcaPolicy
from aemcarl.sim import make_config


def test_orca_robot_reproduces_crowdnav_exactly():
    cfg = make_config("crowdnav")
    records, _ = run_episodes(OrcaPolicy(cfg.time_step, safety_space=0.0), cfg, "test", range(500), batch_size=50)
    outcomes = np.array([r.outcome for r in records])
    assert (outcomes == "success").sum() == 213
    assert (outcomes == "collision").sum() == 284
    assert np.flatnonzero(outcomes == "timeout").tolist() == [118, 168, 224]
    summary = summarize(records)
    assert summary["success_rate"] == 0.426 and summary["collision_rate"] == 0.568
    assert round(summary["nav_time"], 2) == 10.86
