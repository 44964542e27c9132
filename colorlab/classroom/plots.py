"""Pictures of simulator runs and sweeps. Imports matplotlib only when called.

Labels go through `lang.label`, so a Korean notebook's pictures speak Korean with the same code;
the Nanum font that koreanize-matplotlib ships is registered as a fallback for Hangul.
"""

from __future__ import annotations

import importlib.util
import math
import re
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..world.sim import SimResult
from .lang import tr as _tr

_FONT_READY = False


def korean_font() -> str | None:
    """Register the Nanum font shipped by koreanize-matplotlib (without importing that package,
    which imports distutils) as matplotlib's fallback for Hangul; its family name, or None."""
    global _FONT_READY
    spec = importlib.util.find_spec("koreanize_matplotlib")
    if spec is None or not spec.submodule_search_locations:
        return None
    ttf = Path(list(spec.submodule_search_locations)[0]) / "fonts" / "NanumGothic.ttf"
    if not ttf.is_file():
        return None
    if not _FONT_READY:
        import matplotlib
        from matplotlib import font_manager

        font_manager.fontManager.addfont(str(ttf))
        # an explicit family list: matplotlib (3.6+) falls back glyph by glyph along it, so Latin
        # text keeps DejaVu Sans and Hangul comes from Nanum
        matplotlib.rcParams["font.family"] = ["DejaVu Sans", "NanumGothic"]
        matplotlib.rcParams["axes.unicode_minus"] = False    # Nanum has no U+2212 minus
        _FONT_READY = True
    return "NanumGothic"

__all__ = [
    "animate", "animation_html", "format_metrics", "korean_font", "offline_player", "plot_path",
    "plot_signals", "plot_sweep", "show_images", "summary_figure",
]


def _plt():
    # headless (tests, CI) matplotlib falls back to Agg by itself; in JupyterLab it draws inline
    import matplotlib.pyplot as plt

    korean_font()
    return plt


if "matplotlib" in sys.modules:      # a lesson imported pyplot first: its own plots get Hangul too
    korean_font()


def plot_path(result: SimResult, ax=None):
    """Top-down view: the robot's path, its heading every second, the target and where it stopped."""
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    p = result.path
    # forward (x) points up the page and left (+y) to the left: plot (y, x) on an inverted x axis
    ax.plot(p[:, 2], p[:, 1], "-", color="0.3", label=_tr("robot path"))
    step = max(1, int(len(p) / max(1.0, p[-1, 0])))
    for _t, x, y, th in p[::step]:
        ax.arrow(y, x, 0.05 * math.sin(th), 0.05 * math.cos(th), head_width=0.02, color="0.5")
    targets = np.array([f.target_xy for f in result.log if not math.isnan(f.target_xy[0])])
    color = result.scenario.target_color
    if len(targets):
        ax.plot(targets[:, 1], targets[:, 0], ":", color=color)
        ax.add_patch(_circle(plt, targets[-1][1], targets[-1][0], result.scenario.radius_m, color))
    ax.plot(p[-1, 2], p[-1, 1], "s", color="k", label=_tr("end"))
    ax.set_xlabel(_tr("y (m, left is +)"))
    ax.set_ylabel(_tr("x (m, forward)"))
    ax.invert_xaxis()                       # so left of the robot is left on the page
    ax.set_aspect("equal", adjustable="datalim")
    m = result.metrics
    ax.set_title(_tr("{stopped} {yes_no}, {collided} {hit}, {final} {distance:.2f} m",
                     stopped=_tr("stopped"), yes_no=_yes_no(m.stopped), collided=_tr("collided"),
                     hit=_yes_no(m.collided), final=_tr("final"), distance=m.final_distance_m))
    ax.legend(loc="lower right", fontsize="small")
    return ax


def _circle(plt, x, y, r, color):
    return plt.Circle((x, y), r, color=color, alpha=0.8)


def plot_signals(result: SimResult, axes=None):
    """error_x, angular.z and linear.x (commanded and actual) and the target's area against time."""
    plt = _plt()
    if axes is None:
        _, axes = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
    frames = [f for f in result.log if f.reason != "frame timeout"]
    t = np.array([f.t for f in frames])
    err = np.array([np.nan if f.error_x is None else f.error_x for f in frames], float)
    tol = result.config.image_center_tolerance
    axes[0].plot(t, err, ".", ms=3)
    axes[0].axhspan(-tol, tol, color="0.9", label=_tr("deadband"))
    axes[0].set_ylabel(_tr("error_x (px)"))
    axes[0].legend(loc="upper right", fontsize="small")
    axes[1].plot(t, [f.command.angular_z for f in frames], label=_tr("angular.z commanded"))
    axes[1].plot(t, [f.velocity[1] for f in frames], "--", label=_tr("actual"))
    axes[1].plot(t, [f.command.linear_x for f in frames], label=_tr("linear.x commanded"))
    axes[1].plot(t, [f.velocity[0] for f in frames], "--", label=_tr("actual"))
    axes[1].set_ylabel(_tr("command"))
    axes[1].legend(loc="upper right", fontsize="x-small", ncol=2)
    axes[2].plot(t, [f.area for f in frames])
    axes[2].axhline(result.config.stop_area, color="r", ls=":", label="stop_area")
    axes[2].axhline(result.config.min_area, color="0.5", ls=":", label="min_area")
    axes[2].set_ylabel(_tr("area (px)"))
    axes[2].set_xlabel(_tr("time (s)"))
    axes[2].legend(loc="upper left", fontsize="small")
    return axes


def summary_figure(result: SimResult):
    """The top-down path beside the signals, in one figure (for slides and `colorlab sim --out`)."""
    plt = _plt()
    fig = plt.figure(figsize=(11, 5))
    grid = fig.add_gridspec(3, 2, width_ratios=[1, 1.4])
    plot_path(result, fig.add_subplot(grid[:, 0]))
    first = fig.add_subplot(grid[0, 1])
    plot_signals(result, [first, fig.add_subplot(grid[1, 1], sharex=first),
                          fig.add_subplot(grid[2, 1], sharex=first)])
    fig.tight_layout()
    return fig


def animate(result: SimResult, fps: float = 10.0):
    """A matplotlib animation: the camera's debug view beside the top-down view, frame by frame.

    Needs a run made with keep_frames. Show it inline with `animation_html(result)`, or save it
    with `anim.save("run.gif", writer="pillow")`.
    """
    plt = _plt()
    from matplotlib.animation import FuncAnimation

    frames = [f for f in result.log if f.image is not None]
    if not frames:
        raise ValueError("this run kept no frames: simulate(..., keep_frames=3) keeps every 3rd")
    # constrained layout keeps the status line and the map's labels inside the picture
    fig, (ax_cam, ax_top) = plt.subplots(1, 2, figsize=(9, 4.0), layout="constrained")
    im = ax_cam.imshow(frames[0].image[:, :, ::-1])        # BGR -> RGB for matplotlib
    ax_cam.set_axis_off()
    p = result.path
    ax_top.plot(p[:, 2], p[:, 1], color="0.8")
    dot, = ax_top.plot([], [], "o", color="k")
    tgt, = ax_top.plot([], [], "o", color=result.scenario.target_color, ms=10, label=_tr("ball"))
    # the ball's whole track sets the limits too: set_data on an empty line does not rescale
    track = np.array([f.target_xy for f in frames if not math.isnan(f.target_xy[0])])
    if len(track):
        ax_top.plot(track[:, 1], track[:, 0], ":", color=result.scenario.target_color, alpha=0.6)
        ys = np.concatenate([p[:, 2], track[:, 1]])
        xs = np.concatenate([p[:, 1], track[:, 0]])
        pad = 0.15
        ax_top.set_xlim(ys.max() + pad, ys.min() - pad)      # inverted: left of the robot on the left
        ax_top.set_ylim(xs.min() - pad, xs.max() + pad)
        ax_top.set_aspect("equal", adjustable="box")        # keep these limits (datalim would warn)
    else:
        ax_top.invert_xaxis()
        ax_top.set_aspect("equal", adjustable="datalim")
    ax_top.legend(loc="lower right", fontsize="small")
    ax_top.set_xlabel(_tr("y (m)"))
    ax_top.set_ylabel(_tr("x (m)"))
    title = fig.suptitle("", fontsize="medium")     # above both views: constrained layout makes room

    def update(i):
        f = frames[i]
        im.set_data(f.image[:, :, ::-1])
        dot.set_data([f.pose[1]], [f.pose[0]])
        tgt.set_data([f.target_xy[1]], [f.target_xy[0]])
        title.set_text(_tr("t={t:.1f}s  {reason}  v={v:.2f} w={w:+.2f}", t=f.t, reason=_tr(f.reason),
                           v=f.command.linear_x, w=f.command.angular_z))
        return im, dot, tgt, title

    update(0)
    anim = FuncAnimation(fig, update, frames=len(frames), interval=1000 / fps, blit=False)
    plt.close(fig)
    return anim


# matplotlib's player asks a CDN for font-awesome's icons: the kit draws them as plain characters
_ICONS = {"fa-minus": "&minus;", "fa-fast-backward": "|&#9664;", "fa-step-backward": "&#9664;|",
          "fa-play fa-flip-horizontal": "&#9664;", "fa-pause": "||", "fa-play": "&#9654;",
          "fa-step-forward": "|&#9654;", "fa-fast-forward": "&#9654;|", "fa-plus": "+"}
_PLAYER_WORDS = ("Decrease speed", "First frame", "Previous frame", "Play backwards", "Pause", "Play",
                 "Next frame", "Last frame", "Increase speed", "Repetition mode", "Once", "Loop", "Reflect")


def offline_player(html: str, lang: str | None = None) -> str:
    """matplotlib's animation HTML with no request leaving the page (no icon font from a CDN)
    and its buttons' words in the notebook's language."""
    html = re.sub(r'<link[^>]*font-awesome[^>]*>', "", html)
    html = re.sub(r'<i class="fa ([^"]+)"></i>', lambda m: _ICONS.get(m.group(1), ""), html)
    for word in _PLAYER_WORDS:
        html = re.sub(rf'(title="|aria-label="|>){re.escape(word)}("|</label>)',
                      lambda m, w=word: f"{m.group(1)}{_tr(w, lang)}{m.group(2)}", html)
    return html


def animation_html(result: SimResult, fps: float = 10.0) -> str:
    """The animation as self-contained HTML/JS (plays inline in JupyterLab, no ffmpeg needed,
    nothing fetched from the network)."""
    return offline_player(animate(result, fps).to_jshtml(fps=fps, default_mode="once"))


def plot_sweep(rows: Sequence[Mapping[str, Any]], x: str, y: str = "final_distance_m", ax=None):
    """One metric of a sweep against one parameter."""
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 3.2))
    xs = [r[x] for r in rows]
    ys = [np.nan if r[y] is None else float(r[y]) for r in rows]
    ax.plot(xs, ys, "o-")
    ax.set_xticks(xs, [f"{v:,}" if isinstance(v, int) else f"{v:g}" for v in xs])   # the swept values only
    ax.set_xlabel(_tr(x))
    ax.set_ylabel(_tr(y))
    ax.grid(True, alpha=0.3)
    return ax


def show_images(*images: np.ndarray, titles: Sequence[str] = (), width: float = 4.0, cols: int = 4):
    """Show BGR images (and 2-D masks) side by side, converted to RGB for matplotlib."""
    plt = _plt()
    n = len(images)
    cols = min(cols, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, width * 0.75 * rows), squeeze=False)
    for i, ax in enumerate(axes.flat):
        ax.set_axis_off()
        if i >= n:
            continue
        img = images[i]
        if img.ndim == 2:
            ax.imshow(img, cmap="gray", vmin=0, vmax=255)
        else:
            ax.imshow(img[:, :, ::-1])           # OpenCV is BGR, matplotlib wants RGB
        if i < len(titles):
            ax.set_title(_tr(titles[i]), fontsize=10)
    fig.tight_layout()
    return fig


_METRIC_WORDS = {
    "stopped": "stopped", "collided": "collided", "final_distance_m": "final distance",
    "min_distance_m": "closest", "time_to_center_s": "centred after", "oscillations": "oscillations",
    "time_to_arrive_s": "arrived after", "duration_s": "run length",
}


def _yes_no(value: bool, lang: str | None = None) -> str:
    return _tr("yes" if value else "no", lang)


def format_metrics(metrics: Any, lang: str | None = None) -> str:
    """A run's metrics on one line, two decimals, units and words in the notebook's language."""
    values = metrics.as_dict() if hasattr(metrics, "as_dict") else dict(metrics)
    parts = []
    for key, value in values.items():
        words = _tr(_METRIC_WORDS.get(key, key), lang)
        if isinstance(value, bool):
            shown = _yes_no(value, lang)
        elif value is None:
            shown = "-"
        elif isinstance(value, float):
            unit = " m" if key.endswith("_m") else " s" if key.endswith("_s") else ""
            shown = f"{value:.2f}{unit}"
        else:
            shown = str(value)
        parts.append(f"{words} {shown}")
    return ", ".join(parts)
