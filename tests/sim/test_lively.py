"""The lively scenario: people alone, in groups of 2-4 and standing; seeded, clear at the start, physical."""

import numpy as np
import pytest

from aemcarl.evaluate.runner import run_episodes
from aemcarl.policies import LinearPolicy
from aemcarl.sim import CrowdSim, make_config, sample_episode
from aemcarl.sim.scenarios import GROUP_SPACING


@pytest.fixture(scope="module")
def cfg():
    return make_config("paper", scenario="lively", train_scenario="lively", human_num=12)


def _roles(humans: np.ndarray) -> tuple[np.ndarray, list[list[int]]]:
    standing = np.all(humans[:, 0:2] == humans[:, 2:4], axis=1)
    walking = np.flatnonzero(~standing)
    groups: dict[tuple, list[int]] = {}
    for i in walking:  # group members share their displacement and speed
        groups.setdefault((*np.round(humans[i, 2:4] - humans[i, 0:2], 9), humans[i, 5]), []).append(int(i))
    return standing, list(groups.values())


def test_seeded_and_different_per_seed(cfg):
    a, b = sample_episode(cfg, "test", 3)[1], sample_episode(cfg, "test", 3)[1]
    np.testing.assert_array_equal(a.humans, b.humans)
    assert not np.array_equal(a.humans, sample_episode(cfg, "test", 4)[1].humans)


def test_crowds_hold_standing_people_groups_and_single_walkers(cfg):
    standing_total, sizes = 0, []
    for case in range(30):
        humans = sample_episode(cfg, "test", case)[1].humans
        assert 1 <= len(humans) <= cfg.human_num
        standing, groups = _roles(humans)
        standing_total += int(standing.sum())
        sizes += [len(g) for g in groups]
        for group in groups:
            if len(group) > 1:  # side by side, GROUP_SPACING apart
                gaps = np.sort(np.linalg.norm(humans[group, 0:2] - humans[group[0], 0:2], axis=1))[1:]
                assert gaps[0] == pytest.approx(GROUP_SPACING)
    assert standing_total > 0 and max(sizes) >= 3 and sizes.count(1) > 0


def test_nobody_overlaps_anyone_or_the_robot_at_start_and_goal(cfg):
    disc = cfg.reward.discomfort_dist
    for case in range(30):
        c = sample_episode(cfg, "test", case)[1]
        h = c.humans
        for ends in (h[:, 0:2], h[:, 2:4]):
            gap = np.linalg.norm(ends[:, None] - ends[None], axis=-1)
            need = h[:, 4][:, None] + h[:, 4][None] + disc
            assert np.all(gap[~np.eye(len(h), dtype=bool)] >= need[~np.eye(len(h), dtype=bool)] - 1e-12)
            for point in (c.robot[0:2], c.robot[2:4]):
                assert np.all(np.linalg.norm(ends - point, axis=1) >= h[:, 4] + c.robot[4] + disc - 1e-12)


def test_standing_people_stay_near_their_spot_and_groups_keep_together(cfg):
    sim = CrowdSim(cfg, batch_size=1)
    case = next(c for c in (sample_episode(cfg, "test", k)[1] for k in range(50))
                if _roles(c.humans)[0].sum() >= 2 and any(len(g) > 1 for g in _roles(c.humans)[1]))
    sim.reset([case])
    standing, groups = _roles(case.humans)
    start = sim.state.human_pos[0].copy()
    for _ in range(15):  # 3 s, the robot standing still at its start
        sim.step(np.zeros((1, 2)))
    moved = np.linalg.norm(sim.state.human_pos[0] - start, axis=1)
    walking = ~standing
    assert moved[standing].mean() < 0.3 * moved[walking].mean()
    for group in (g for g in groups if len(g) > 1):
        pos = sim.state.human_pos[0, group]
        assert np.linalg.norm(pos - pos.mean(0), axis=1).max() < 2.5


def test_batched_equals_single(cfg):
    together, _ = run_episodes(LinearPolicy(), cfg, "test", range(4), batch_size=4)
    for record in together:
        assert run_episodes(LinearPolicy(), cfg, "test", [record.case], batch_size=1)[0][0] == record
