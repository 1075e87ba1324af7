"""Headless rendering to files: trajectory plots (PNG) and animations (GIF, MP4).

A trajectory is a list of snapshots `{"robot": (9,), "humans": (N, 5), "human_mask": (N,),
"time": s}`, optionally with `"obstacles"` (polygons (V, 2): walls drawn as thick lines, closed
polygons filled grey), `"human_weights": (N,)` (e.g. attention, drawn as colour) and
`"token_steps": (N + 1,)` (e.g. AEMCARL's GRU steps per token, drawn as a bar chart).
MP4 uses the ffmpeg binary shipped by `imageio-ffmpeg`; without it, ask for a GIF.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import cm  # noqa: E402
from matplotlib.patches import Circle, Polygon  # noqa: E402

from aemcarl.errors import ConfigError, DependencyNotInstalled  # noqa: E402
from aemcarl.sim.config import SimConfig  # noqa: E402

ANIMATION_FORMATS = (".gif", ".mp4")


def save_figure(fig: plt.Figure, path: Path, tight: bool = True) -> Path:
    """Write `fig` to `path` (folders made as needed); the caller closes it."""
    if tight:
        fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


def _grab(fig: plt.Figure) -> np.ndarray:
    """(H, W, 3) uint8 picture of the figure as drawn now."""
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def _draw_obstacles(ax: plt.Axes, snap: dict) -> None:
    """Walls as thick dark lines, closed polygons filled grey."""
    for shape in snap.get("obstacles", ()):
        if len(shape) == 2:
            ax.plot(shape[:, 0], shape[:, 1], color="dimgray", lw=4, solid_capstyle="butt", zorder=1)
        else:
            ax.add_patch(Polygon(shape, closed=True, facecolor="darkgray", edgecolor="dimgray", zorder=1))


def _limits(trajectory: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    points = [t["robot"][0:2] for t in trajectory] + [trajectory[0]["robot"][5:7]]
    points.extend(v for shape in trajectory[0].get("obstacles", ()) for v in shape)
    for t in trajectory:
        present = ~t["human_mask"].astype(bool)
        points.extend(t["humans"][present, 0:2])
    pts = np.asarray(points)
    low, high = pts.min(0) - 1.0, pts.max(0) + 1.0
    span = max(high - low)
    center = (low + high) / 2
    return center - span / 2, center + span / 2


def _draw(ax: plt.Axes, trajectory: list[dict], index: int, low: np.ndarray, high: np.ndarray) -> None:
    ax.clear()
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    snap = trajectory[index]
    _draw_obstacles(ax, snap)
    robot = snap["robot"]
    path = np.array([t["robot"][0:2] for t in trajectory[: index + 1]])
    ax.plot(path[:, 0], path[:, 1], color="gold", lw=1.5, zorder=1)
    ax.plot(*robot[5:7], marker="*", color="red", markersize=14, zorder=3, label="goal")
    ax.add_patch(Circle(robot[0:2], robot[4], color="gold", zorder=4, label="robot"))
    heading = robot[2:4] if np.hypot(*robot[2:4]) > 1e-6 else np.array([np.cos(robot[8]), np.sin(robot[8])])
    heading = heading / max(np.hypot(*heading), 1e-9) * robot[4]
    ax.arrow(*robot[0:2], *heading, color="black", width=0.02, zorder=5)
    weights = snap.get("human_weights")
    if weights is not None:  # colour by attention, from the least (blue) to the most (red) attended human
        weights = np.asarray(weights, dtype=float)
        weights = (weights - weights.min()) / max(float(np.ptp(weights)), 1e-6)
        ax.text(0.02, 0.97, "colour: attention (blue least, red most)", transform=ax.transAxes, fontsize=7,
                va="top")
    cmap = matplotlib.colormaps["coolwarm"]
    for i, (human, pad) in enumerate(zip(snap["humans"], snap["human_mask"], strict=True)):
        if pad:
            continue
        color = cmap(float(weights[i])) if weights is not None else cm.tab10(i % 10)
        ax.add_patch(Circle(human[0:2], human[4], fill=True, alpha=0.6, color=color, zorder=2))
        speed = np.hypot(*human[2:4])
        if speed > 1e-6:
            d = human[2:4] / speed * human[4]
            ax.arrow(*human[0:2], *d, color="black", width=0.01, zorder=5)
        ax.text(human[0], human[1], str(i), ha="center", va="center", fontsize=7, zorder=6)
    ax.set_title(f"t = {snap['time']:.2f} s")
    steps = snap.get("token_steps")
    if steps is not None:
        inset = ax.inset_axes([0.72, 0.02, 0.26, 0.18])
        inset.bar(np.arange(len(steps)), steps, color=["gold"] + ["tab:blue"] * (len(steps) - 1))
        inset.set_ylim(0, max(3, int(np.max(steps))))
        inset.set_title("GRU steps / token", fontsize=6)
        inset.tick_params(labelsize=5)


def new_canvas() -> tuple[plt.Figure, plt.Axes]:
    """A figure for `render_frame` to draw on again and again (an env keeps one; close it with plt.close)."""
    return plt.subplots(figsize=(6, 6), dpi=80)


def render_frame(trajectory: list[dict], cfg: SimConfig | None = None, index: int = -1,
                 canvas: tuple[plt.Figure, plt.Axes] | None = None) -> np.ndarray:
    """(H, W, 3) uint8 picture of snapshot `index`, on `canvas` if given (else on a figure of its own)."""
    fig, ax = canvas if canvas is not None else new_canvas()
    try:
        low, high = _limits(trajectory)
        _draw(ax, trajectory, index % len(trajectory), low, high)
        return _grab(fig)
    finally:
        if canvas is None:
            plt.close(fig)


def _draw_paths(ax: plt.Axes, trajectory: list[dict], title: str = "", limits: tuple | None = None) -> None:
    """The whole episode on `ax`: robot and human paths with time marks every 2 s."""
    low, high = limits if limits is not None else _limits(trajectory)
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    _draw_obstacles(ax, trajectory[0])
    robot = np.array([t["robot"][0:2] for t in trajectory])
    humans = np.array([t["humans"][:, 0:2] for t in trajectory])
    masks = np.array([t["human_mask"] for t in trajectory]).astype(bool)
    times = np.array([t["time"] for t in trajectory])
    for i in range(humans.shape[1]):
        keep = ~masks[:, i]
        if keep.any():
            ax.plot(humans[keep, i, 0], humans[keep, i, 1], color=cm.tab10(i % 10), lw=1, alpha=0.8)
            last = np.flatnonzero(keep)[-1]
            ax.text(*humans[last, i], str(i), fontsize=7)
    ax.plot(robot[:, 0], robot[:, 1], color="goldenrod", lw=2, label="robot")
    marks = np.flatnonzero(np.isclose(np.mod(times + 1e-9, 2.0), 0, atol=1e-6))
    for k in marks:
        r = trajectory[k]["robot"]
        ax.add_patch(Circle(robot[k], r[4], fill=False, color="goldenrod"))
        ax.text(*robot[k], f"{times[k]:.0f}", fontsize=6)
        for i in np.flatnonzero(~masks[k]):
            ax.add_patch(Circle(humans[k, i], trajectory[k]["humans"][i, 4], fill=False,
                                color=cm.tab10(i % 10), alpha=0.7))
    ax.plot(*trajectory[0]["robot"][5:7], marker="*", color="red", markersize=14, label="goal")
    ax.legend(loc="upper right")
    ax.set_title(title or f"episode of {times[-1]:.2f} s")


def plot_trajectory(trajectory: list[dict], path: str | Path, title: str = "") -> Path:
    """PNG of the whole episode: robot and human paths with time marks every 2 s."""
    path = Path(path)
    fig, ax = plt.subplots(figsize=(7, 7), dpi=100)
    try:
        _draw_paths(ax, trajectory, title)
        save_figure(fig, path, tight=False)
    finally:
        plt.close(fig)
    return path


def _shared_limits(panels: dict[str, list[dict]]) -> tuple[np.ndarray, np.ndarray]:
    lows, highs = zip(*(_limits(t) for t in panels.values()), strict=True)
    return np.min(lows, axis=0), np.max(highs, axis=0)


def _grid(count: int, size: float) -> tuple[plt.Figure, np.ndarray]:
    cols = min(count, 4)
    rows = -(-count // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(size * cols, size * rows), dpi=80, squeeze=False)
    for ax in axes.flat[count:]:
        ax.axis("off")
    return fig, axes.flat[:count]


def plot_side_by_side(panels: dict[str, list[dict]], path: str | Path) -> Path:
    """PNG with one whole-episode panel per title (e.g. the same case under every policy), same axes."""
    path = Path(path)
    fig, axes = _grid(len(panels), 4.5)
    try:
        limits = _shared_limits(panels)
        for ax, (title, trajectory) in zip(axes, panels.items(), strict=True):
            _draw_paths(ax, trajectory, title, limits)
        save_figure(fig, path)
    finally:
        plt.close(fig)
    return path


def animate_side_by_side(panels: dict[str, list[dict]], path: str | Path, fps: int = 5) -> Path:
    """GIF or MP4 with one animated panel per title; a finished episode holds its last frame."""
    path = Path(path)
    _check_animation_path(path)
    fig, axes = _grid(len(panels), 4.0)
    try:
        low, high = _shared_limits(panels)
        frames = []
        for index in range(max(len(t) for t in panels.values())):
            for ax, (title, trajectory) in zip(axes, panels.items(), strict=True):
                _draw(ax, trajectory, min(index, len(trajectory) - 1), low, high)
                ax.set_title(f"{title}  t = {trajectory[min(index, len(trajectory) - 1)]['time']:.1f} s",
                             fontsize=9)
            frames.append(_grab(fig))
    finally:
        plt.close(fig)
    _write_frames(frames, path, fps)
    return path


def _check_animation_path(path: Path) -> None:
    if path.suffix.lower() not in ANIMATION_FORMATS:
        raise ConfigError(f"animation file {str(path)!r} must end in {' or '.join(ANIMATION_FORMATS)}")
    if path.suffix.lower() == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError as exc:  # pragma: no cover - depends on the install
            raise DependencyNotInstalled(
                "MP4 needs ffmpeg from 'imageio-ffmpeg' (pip install imageio-ffmpeg); or write a .gif"
            ) from exc


def _write_frames(frames: list[np.ndarray], path: Path, fps: int) -> None:
    import imageio.v2 as imageio

    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".gif":
        imageio.mimsave(path, frames, duration=1000 / fps, loop=0)
    else:
        imageio.mimsave(path, frames, fps=fps, codec="libx264", macro_block_size=8)


def save_animation(trajectory: list[dict], path: str | Path, fps: int = 4) -> Path:
    """GIF or MP4 (by suffix) of the episode, one frame per step."""
    path = Path(path)
    _check_animation_path(path)
    fig, ax = plt.subplots(figsize=(6, 6), dpi=80)
    try:
        low, high = _limits(trajectory)
        frames = []
        for index in range(len(trajectory)):
            _draw(ax, trajectory, index, low, high)
            frames.append(_grab(fig))
    finally:
        plt.close(fig)
    _write_frames(frames, path, fps)
    return path


def check_render_path(path: str | Path) -> None:
    """Raise the one-line error for a render file `save_render` cannot write (call it before the episode runs)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".png":
        return
    if suffix not in ANIMATION_FORMATS:
        raise ConfigError(f"render file {str(path)!r} must end in .png, .gif or .mp4")
    _check_animation_path(Path(path))


def save_render(trajectory: list[dict], path: str | Path) -> Path:
    """Write a PNG plot or a GIF/MP4 animation, chosen by the file suffix."""
    check_render_path(path)
    if Path(path).suffix.lower() == ".png":
        return plot_trajectory(trajectory, path)
    return save_animation(trajectory, path)
