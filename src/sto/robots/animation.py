"""The animation of one move: the arm drawn in 3-D as lines between the origins of its
link frames (:func:`sto.robots.kinematics.link_points`, ADAM's forward kinematics) along
STO's trajectory, the path of the last frame traced, written as a GIF by Pillow.

Every frame is drawn whole (3-D axes do not blit); the points are rounded to
:data:`POINT_QUANTUM` so that last-digit differences of the inputs give the same bytes.
A GIF holds no date or software entry.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

__all__ = ["arm_gif", "ARM_GIF_FRAMES", "ARM_GIF_FPS", "POINT_QUANTUM"]

ARM_GIF_FRAMES = 40  # frames over [0, tf]
ARM_GIF_FPS = 12  # frames per second
POINT_QUANTUM = 1e-6  # link points rounded to this (URDF units, m)


def _limits(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre and half-width of a cube holding every point."""
    lo, hi = points.reshape(-1, 3).min(0), points.reshape(-1, 3).max(0)
    return 0.5 * (lo + hi), 0.55 * float(np.max(hi - lo)) + 1e-3


def arm_gif(title: str, t: np.ndarray, points: np.ndarray, path, dpi: float = 60) -> None:
    """Write the GIF of an arm moving through ``points``.

    Parameters
    ----------
    title : the text above the arm (the move and its tf).
    t : (M,) the frames' times.
    points : (M, K, 3) origins of the K link frames at each frame (base frame).
    path : output file (.gif).
    dpi : resolution of the frames.
    """
    points = np.round(np.asarray(points, float) / POINT_QUANTUM) * POINT_QUANTUM
    centre, half = _limits(points)
    planar = np.ptp(points[..., 2]) < 1e-9
    fig = plt.figure(figsize=(4.0, 4.0), dpi=dpi)
    ax = fig.add_subplot(projection="3d")
    ax.view_init(elev=90, azim=-90) if planar else ax.view_init(elev=25, azim=-60)
    if planar:
        ax.set_zticks([])
    for k, c in enumerate(centre):
        (ax.set_xlim, ax.set_ylim, ax.set_zlim)[k](c - half, c + half)
    ax.set_xlabel("x (m)", fontsize=6)
    ax.set_ylabel("y (m)", fontsize=6)
    ax.set_zlabel("z (m)", fontsize=6)
    ax.tick_params(labelsize=5)
    tip = points[:, -1, :]
    ax.plot(tip[:, 0], tip[:, 1], tip[:, 2], color="0.7", lw=0.8, ls="--")
    (links,) = ax.plot([], [], [], "-o", color="tab:blue", lw=2.0, ms=3)
    (traced,) = ax.plot([], [], [], color="tab:red", lw=1.0)
    label = fig.text(0.03, 0.03, "", fontsize=7)
    fig.suptitle(title, fontsize=7)
    images = []
    try:
        for m in range(len(t)):
            p = points[m]
            links.set_data_3d(p[:, 0], p[:, 1], p[:, 2])
            traced.set_data_3d(tip[: m + 1, 0], tip[: m + 1, 1], tip[: m + 1, 2])
            label.set_text(f"t = {t[m]:.3f}")
            fig.canvas.draw()
            buf = np.asarray(fig.canvas.buffer_rgba())
            images.append(Image.fromarray(buf[..., :3].copy()))
        images[0].save(
            str(path),
            save_all=True,
            append_images=images[1:],
            duration=int(1000 / ARM_GIF_FPS),
            loop=0,
        )
    finally:
        plt.close(fig)
