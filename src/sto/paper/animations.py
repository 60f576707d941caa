"""Animations of the printed cases: the arm moving with its tip path, a cursor on the controls.

:func:`case_animation` builds one :class:`matplotlib.animation.FuncAnimation` from a row of
the cases table and the case's time history (:data:`sto.io.tables.HISTORY_SCHEMA`), so
re-animating re-runs no optimisation; :func:`case_gif` (what ``sto animate`` uses) writes
the same frames as a GIF with Pillow (it ships with matplotlib), drawing the still parts
once and only the moving artists per frame (blitting). A GIF holds no date or software
entry, so the same inputs give the same bytes.
"""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.animation import FuncAnimation  # noqa: E402
from PIL import Image  # noqa: E402

from sto.arm.draw import CONTROL_COLORS  # noqa: E402
from sto.arm.model import tip_position  # noqa: E402
from sto.paper.catalog import ANIMATION_FPS, ANIMATION_FRAMES  # noqa: E402
from sto.paper.precision import quantize_figure, quantum, round_to  # noqa: E402

__all__ = ["case_animation", "case_gif", "DEFAULT_FRAMES", "DEFAULT_FPS"]

DEFAULT_FRAMES = ANIMATION_FRAMES  # frames over [0, tf]
DEFAULT_FPS = ANIMATION_FPS  # frames per second of the GIF
_REACH = 2.15  # axis half-width of the arm panel, link lengths (the arm reaches 2)


def _arm_panel(ax, ths: np.ndarray, the: np.ndarray) -> tuple:
    """Faint full tip path, the traced path and the two links; returns the artists."""
    x_tip, y_tip = tip_position(ths, the)
    ax.plot(x_tip, y_tip, color="0.6", lw=0.9, ls="--")
    (traced,) = ax.plot([], [], color="#c44e52", lw=1.6, label="tip path")
    (links,) = ax.plot([], [], "o-", color="k", lw=2.5, ms=5)
    ax.plot([0.0], [0.0], "ks", ms=7)
    ax.set_xlim(-_REACH, _REACH)
    ax.set_ylim(-_REACH, _REACH)
    ax.set_aspect("equal")
    ax.set_xlabel("x / L")
    ax.set_ylabel("y / L")
    ax.grid(alpha=0.3)
    return traced, links, x_tip, y_tip


def _control_panels(axes, history: pd.DataFrame, row: Mapping) -> list:
    """Both controls as steps (each node carries the control of the arc ending there), with
    a vertical cursor each; returns the cursors."""
    t = history["t"].to_numpy()
    cursors = []
    for i, (ax, key, bound, label) in enumerate(
        zip(axes, ("u_s", "u_e"), ("us_max", "ue_max"), ("$u_s$", "$u_e$"), strict=True)
    ):
        b = float(row[bound]) if row.get(bound) is not None else 1.0
        ax.step(t, history[key].to_numpy(), where="pre", color=CONTROL_COLORS[i], lw=1.8)
        ax.set_ylim(-1.3 * b, 1.3 * b)
        ax.set_xlim(0.0, float(t[-1]))
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        cursors.append(ax.axvline(0.0, color="k", lw=1.2))
    axes[-1].set_xlabel("time t")
    return cursors


def _animated_figure(row: Mapping, history: pd.DataFrame, frames: int):
    """The figure of :func:`case_animation`, its frame function and the frame count."""
    t = history["t"].to_numpy(float)
    ths, the = history["theta_s"].to_numpy(float), history["theta_e"].to_numpy(float)
    fig = plt.figure(figsize=(8.0, 3.8), layout="constrained")
    gs = fig.add_gridspec(2, 2, width_ratios=[1.0, 1.35])
    ax_arm = fig.add_subplot(gs[:, 0])
    ax_s = fig.add_subplot(gs[0, 1])
    ax_e = fig.add_subplot(gs[1, 1], sharex=ax_s)
    traced, links, x_tip, y_tip = _arm_panel(ax_arm, ths, the)
    cursors = _control_panels((ax_s, ax_e), history, row)
    fig.suptitle(f"Fig. {row['figure']}: tf = {float(row['tf']):.4f}", fontsize=10)
    times = np.linspace(0.0, float(t[-1]), int(frames))
    # every drawn number at the precision the frames can show (sto.paper.precision): the
    # still parts here, the moving ones in update()
    quantize_figure(fig)
    q_arm, q_t = quantum(2.0 * _REACH), quantum(float(t[-1]))
    # lay the figure out once: the frames move lines only, and constrained layout on
    # every draw was half of the writing time
    fig.canvas.draw()
    fig.set_layout_engine("none")

    def update(k: int):
        tk = times[k]
        s, e = np.interp(tk, t, ths), np.interp(tk, t, the)
        x1, y1 = np.cos(s), np.sin(s)
        xt, yt = tip_position(s, e)
        links.set_data(round_to([0.0, x1, xt], q_arm), round_to([0.0, y1, yt], q_arm))
        n = int(np.searchsorted(t, tk, side="right"))
        traced.set_data(
            round_to(np.append(x_tip[:n], xt), q_arm), round_to(np.append(y_tip[:n], yt), q_arm)
        )
        for c in cursors:
            c.set_xdata(round_to([tk, tk], q_t))
        return [links, traced, *cursors]

    return fig, update, len(times), [links, traced, *cursors]


def case_animation(row: Mapping, history: pd.DataFrame, frames: int = DEFAULT_FRAMES):
    """The arm of one printed case moving along its trajectory.

    Parameters
    ----------
    row : mapping
        The case's row of the cases table (``figure``, ``tf``, ``us_max``, ``ue_max``).
    history : pandas.DataFrame
        Its time history: ``t`` (M,), ``theta_s``, ``theta_e`` (rad), ``u_s``, ``u_e``.
    frames : int
        Frames, evenly spaced over [0, tf].

    Returns
    -------
    matplotlib.animation.FuncAnimation
        Left: the two links and the tip path traced so far (faint: the whole path); right:
        both controls with a cursor at the frame's time.
    """
    fig, update, n, _ = _animated_figure(row, history, frames)
    return FuncAnimation(fig, update, frames=n, blit=False)


def case_gif(
    row: Mapping,
    history: pd.DataFrame,
    path,
    frames: int = DEFAULT_FRAMES,
    fps: int = DEFAULT_FPS,
    dpi: float = 60,
) -> None:
    """The animation of :func:`case_animation` written as a GIF, blitted.

    ``Animation.save`` redraws the whole figure for every frame (axes, ticks, labels:
    nine tenths of the time went into text layout). Here the still parts are drawn once
    with the moving artists hidden, and each frame restores that background and draws
    only the links, the traced path and the cursors (matplotlib's blitting:
    ``copy_from_bbox``, ``restore_region``, ``draw_artist``). The frames are written by
    Pillow as matplotlib's ``PillowWriter`` writes opaque frames (RGB, loop 0, duration
    1000 / fps ms).

    Parameters
    ----------
    row, history, frames : as :func:`case_animation`.
    path : str or pathlib.Path
        Output file (.gif).
    fps : int
        Frames per second.
    dpi : float
        Resolution of the frames, dots per inch.
    """
    fig, update, n, moving = _animated_figure(row, history, frames)
    try:
        fig.set_dpi(dpi)
        canvas = fig.canvas
        for a in moving:
            a.set_animated(True)  # left out of canvas.draw(): the background
        canvas.draw()
        background = canvas.copy_from_bbox(fig.bbox)
        size = canvas.get_width_height()
        images = []
        for k in range(n):
            canvas.restore_region(background)
            for a in update(k):
                a.axes.draw_artist(a)
            buf = np.asarray(canvas.buffer_rgba())
            im = Image.frombuffer("RGBA", size, buf.tobytes(), "raw", "RGBA", 0, 1)
            images.append(im.convert("RGB"))  # opaque: RGB quantizes to P better
        images[0].save(
            str(path), save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0
        )
    finally:
        plt.close(fig)
