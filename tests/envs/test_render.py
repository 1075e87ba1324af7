import imageio.v2 as imageio
import pytest

from aemcarl.envs import CrowdNavEnv
from aemcarl.envs.render import render_frame, save_render
from aemcarl.errors import ConfigError


def short_trajectory():
    env = CrowdNavEnv(record_trajectory=True)
    env.reset(options={"phase": "test", "case": 1})
    for _ in range(6):
        env.step(1 + 4 * 5 + 4)
    return env.trajectory


@pytest.mark.parametrize("suffix", [".png", ".gif", ".mp4"])
def test_render_files(tmp_path, suffix):
    traj = short_trajectory()
    out = save_render(traj, tmp_path / f"ep{suffix}")
    assert out.stat().st_size > 1000
    if suffix == ".gif":
        assert len(imageio.mimread(out)) == len(traj)


def test_render_frame_with_attention_and_gru_bars():
    traj = short_trajectory()
    traj[-1]["human_weights"] = [0.1, 0.9, 0.0, 0.5, 0.2]
    traj[-1]["token_steps"] = [3, 1, 2, 2, 1, 3]
    frame = render_frame(traj)
    assert frame.ndim == 3 and frame.shape[2] == 3


def test_bad_render_suffix(tmp_path):
    with pytest.raises(ConfigError, match="must end in .png, .gif or .mp4"):
        save_render(short_trajectory(), tmp_path / "x.avi")
