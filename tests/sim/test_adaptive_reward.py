"""The closed-form adaptive reward against a brute-force fine-grid integration."""

import numpy as np
import pytest

from aemcarl.sim import CrowdSim, make_config, sample_episode
from aemcarl.sim.adaptive_reward import collision_probability
from aemcarl.sim.dynamics import Event


def brute_force(center, radius, human_pos, human_vel, sigma_xy=2.0, sigma_theta=2.0, dt_obstacle=0.5, cell=0.002):
    total = 0.0
    for pos, vel in zip(human_pos, human_vel, strict=True):
        rho = np.hypot(*vel) * dt_obstacle
        lo, hi = np.maximum(pos - rho, center - radius), np.minimum(pos + rho, center + radius)
        if rho == 0 or radius == 0 or np.any(lo >= hi):
            continue
        x, y = np.meshgrid(np.arange(lo[0], hi[0], cell) + cell / 2, np.arange(lo[1], hi[1], cell) + cell / 2)
        dx, dy = x - pos[0], y - pos[1]
        inside = ((x - center[0]) ** 2 + (y - center[1]) ** 2 <= radius**2) & (dx**2 + dy**2 <= rho**2)
        delta = (np.arctan2(dy, dx) - np.arctan2(vel[1], vel[0]) + np.pi) % (2 * np.pi) - np.pi
        density = (np.exp(-(dx**2 + dy**2) / (2 * sigma_xy**2)) / (2 * np.pi * sigma_xy**2)
                   * np.exp(-(delta**2) / (2 * sigma_theta**2)) / (np.sqrt(2 * np.pi) * sigma_theta))
        total += (density * inside).sum() * cell * cell
    return total


def test_matches_brute_force_to_1e_3():
    rng = np.random.default_rng(0)
    errors = []
    for trial in range(12):
        human_pos = rng.uniform(-1.5, 1.5, (3, 2))
        human_vel = rng.uniform(-1.5, 1.5, (3, 2))
        center = human_pos[0] + 0.05 if trial % 4 == 0 else rng.uniform(-0.5, 0.5, 2)  # also a centre inside
        radius = rng.uniform(0.05, 0.6)
        ours = collision_probability(center[None, None], np.array([[radius]]), human_pos[None], human_vel[None],
                                     np.zeros((1, 3), bool), 2.0, 2.0, 0.5)[0, 0]
        ref = brute_force(center, radius, human_pos, human_vel)
        errors.append(abs(ours - ref))
        assert abs(ours - ref) <= 1e-3 * max(1.0, ref)
        assert abs(ours - ref) <= 0.02 * ref + 1e-6  # and 2% relative: the values are small
    assert max(errors) < 1e-4


def test_reward_cases_and_all_candidates_at_once():
    cfg = make_config("paper", reward={"kind": "adaptive"})
    sim = CrowdSim(cfg, batch_size=2)
    sim.reset([sample_episode(cfg, "test", k)[1] for k in (0, 1)])
    for _ in range(8):
        sim.step(np.tile([[0.0, 1.0]], (2, 1)))
    look = sim.lookahead(sim.actions)
    r, event = look.reward, look.outcome.event
    assert r.shape == (2, 81)
    assert np.all(r[event == Event.COLLISION] == -0.25) and np.all(r[event == Event.SUCCESS] == 1.0)
    other = (event != Event.COLLISION) & (event != Event.SUCCESS)
    assert np.all(r[other] <= 0) and np.all(r[other] >= -0.25 * 2.0 * 5)
    assert np.all(r[:, 0][other[:, 0]] == 0)  # a stopped robot covers nothing


def test_no_mass_from_still_or_padded_humans():
    center, radius = np.zeros((1, 1, 2)), np.full((1, 1), 0.5)
    pos = np.array([[[0.1, 0.0], [0.0, 0.1]]])
    vel = np.array([[[0.0, 0.0], [1.0, 0.0]]])
    assert collision_probability(center, radius, pos, vel, np.array([[False, True]]), 2, 2, 0.5)[0, 0] == 0
    assert collision_probability(center, radius, pos, vel, np.array([[False, False]]), 2, 2, 0.5)[0, 0] > 0


@pytest.mark.parametrize("sigma_theta", [0.5, 2.0])
def test_heading_term_prefers_the_way_the_human_walks(sigma_theta):
    pos, vel = np.zeros((1, 1, 2)), np.array([[[1.0, 0.0]]])
    ahead = collision_probability(np.array([[[0.4, 0.0]]]), np.full((1, 1), 0.2), pos, vel, np.zeros((1, 1), bool),
                                  2.0, sigma_theta, 0.5)
    behind = collision_probability(np.array([[[-0.4, 0.0]]]), np.full((1, 1), 0.2), pos, vel, np.zeros((1, 1), bool),
                                   2.0, sigma_theta, 0.5)
    assert ahead[0, 0] > behind[0, 0] > 0
