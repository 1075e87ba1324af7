import numpy as np
import pytest

from aemcarl.errors import ScenarioError
from aemcarl.sim import CrowdSim, make_config
from aemcarl.sim.recordings import load_recording, sample_replay_case


@pytest.mark.parametrize("name", ["eth_univ", "ucy_zara01"])
def test_replay_episode_geometry(name):
    cfg = make_config("crowdnav", scenario="replay", recording=name)
    rec = load_recording(name)
    for seed in (1000, 1001, 1002):
        case = sample_replay_case(seed, cfg)
        length = np.linalg.norm(case.robot[2:4] - case.robot[0:2])
        assert 8.0 <= length <= 12.0
        for point in (case.robot[0:2], case.robot[2:4]):
            assert np.all(point >= rec.area_low - 1e-9) and np.all(point <= rec.area_high + 1e-9)
        assert len(case.humans) > 0
    a, b = sample_replay_case(1000, cfg), sample_replay_case(1000, cfg)
    np.testing.assert_array_equal(a.robot, b.robot)


def test_replayed_pedestrians_follow_the_recording_and_enter_and_leave():
    cfg = make_config("crowdnav", scenario="replay", recording="eth_univ")
    sim = CrowdSim(cfg)
    case = sample_replay_case(1003, cfg)
    sim.reset([case])
    rec = load_recording("eth_univ")
    masks = [sim.state.human_mask[0].copy()]
    for _ in range(40):
        sim.step(np.zeros((1, 2)))
        masks.append(sim.state.human_mask[0].copy())
    t = case.start_time + float(sim.state.time[0])
    pos, _, absent = rec.positions_at(case.human_ids, t)
    present = ~absent
    np.testing.assert_allclose(sim.state.human_pos[0, : len(pos)][present], pos[present])
    masks = np.array(masks)
    assert (masks[:-1] & ~masks[1:]).any() or (~masks[:-1] & masks[1:]).any()  # someone enters or leaves


def test_missing_and_malformed_recordings(tmp_path):
    with pytest.raises(ScenarioError, match="not found"):
        load_recording(str(tmp_path / "nope.txt"))
    bad = tmp_path / "obsmat.txt"
    bad.write_text("1 1 0.0 0 1.0 0 0 0\n7 1 x 0 1.0 0 0 0\n")
    with pytest.raises(ScenarioError, match=r"obsmat.txt:2: not a number"):
        load_recording(str(bad))
    short = tmp_path / "short.txt"
    short.write_text("1 1 0.0 0 1.0 0 0\n")
    with pytest.raises(ScenarioError, match=r"short.txt:1: expected 8 columns"):
        load_recording(str(short))


def test_any_obsmat_file_works(tmp_path):
    path = tmp_path / "mine.txt"
    rows = [f"{f} {pid} {x:.2f} 0 {y:.2f} 0 0 0" for pid, y in ((1, 0.0), (2, 3.0))
            for f, x in zip(range(0, 200, 10), np.linspace(-10, 10, 20), strict=True)]
    path.write_text("\n".join(rows) + "\n")
    cfg = make_config("crowdnav", scenario="replay", recording=str(path))
    case = sample_replay_case(1000, cfg)
    assert len(case.humans) == 2
