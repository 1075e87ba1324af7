"""The compiled float32 ORCA equals the RVO2 library (pyrvo) bit for bit."""

import numpy as np
import pytest

from aemcarl.evaluate import run_episodes
from aemcarl.policies import OrcaPolicy
from aemcarl.sim import make_config
from aemcarl.sim.humans.orca import OrcaBackend


def test_random_worlds_bit_identical():
    rng = np.random.default_rng(0)
    batch, agents = 64, 16
    for trial in range(8):
        pos = rng.uniform(-5, 5, (batch, agents, 2)) * (0.3 if trial % 2 else 1.0)  # odd trials overlap
        vel = rng.uniform(-1, 1, (batch, agents, 2))
        radius = rng.uniform(0.31, 0.51, (batch, agents))
        speed = rng.uniform(0.5, 1.5, (batch, agents))
        pref = rng.uniform(-1, 1, (batch, agents, 2))
        present = rng.random((batch, agents)) < 0.8
        solve = present & (rng.random((batch, agents)) < 0.7)
        a = OrcaBackend(0.25, "numba")(pos, vel, radius, speed, pref, present, solve)
        b = OrcaBackend(0.25, "rvo2")(pos, vel, radius, speed, pref, present, solve)
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("kwargs", [{}, {"human_num": 10, "robot_visible": True, "scenario": "square_crossing"}])
def test_trajectories_identical_across_backends(kwargs):
    outcomes = {}
    for backend in ("numba", "rvo2"):
        cfg = make_config("crowdnav", orca_backend=backend, **kwargs)
        records, traj = run_episodes(OrcaPolicy(cfg.time_step, backend=backend), cfg, "test", range(40),
                                     batch_size=8, keep_trajectories=True)
        outcomes[backend] = ([r.outcome for r in records], [r.time for r in records],
                             [t[-1]["humans"] for t in traj.values()])
    assert outcomes["numba"][0] == outcomes["rvo2"][0] and outcomes["numba"][1] == outcomes["rvo2"][1]
    for x, y in zip(outcomes["numba"][2], outcomes["rvo2"][2], strict=True):
        np.testing.assert_array_equal(x, y)


def test_rvo2_library_reproduces_crowdnav_too():
    cfg = make_config("crowdnav", orca_backend="rvo2")
    records, _ = run_episodes(OrcaPolicy(cfg.time_step, backend="rvo2"), cfg, "test", range(500), batch_size=50)
    outcomes = [r.outcome for r in records]
    assert outcomes.count("success") == 213 and outcomes.count("collision") == 284
