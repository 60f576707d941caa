"""Drawing one solution of the arm: its controls, switching functions and motion.

Each function draws into given axes or returns a Figure; no I/O (matplotlib ``Agg``).
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sto.arm.geometry import tip_position  # noqa: E402
from sto.arm.model import THETA_E, THETA_S  # noqa: E402
from sto.core.solution import Solution  # noqa: E402

__all__ = ["trajectory_figure", "draw_arm", "draw_controls", "draw_arm_path"]

ARM_COLOR = "#1f3a5f"
PATH_COLOR = "#d1495b"
CONTROL_COLORS = ("#1f77b4", "#ff7f0e")


def draw_arm(ax, sol: Solution, instants: int = 11) -> None:
    """The arm at ``instants`` equally spaced times and the path of the tip."""
    t = np.linspace(0.0, sol.tf, 400)
    x = sol.trajectory(t)
    xi = sol.trajectory(np.linspace(0.0, sol.tf, instants))
    draw_arm_path(ax, x[:, THETA_S], x[:, THETA_E], xi[:, THETA_S], xi[:, THETA_E])


def draw_arm_path(ax, theta_s, theta_e, theta_s_i, theta_e_i) -> None:
    """Tip path of the joint angle histories ``theta_s``, ``theta_e`` (rad, shape (M,)) and
    the arm drawn at the instants ``theta_s_i``, ``theta_e_i`` (shape (K,))."""
    tx, ty = tip_position(np.asarray(theta_s), np.asarray(theta_e))
    ax.plot(tx, ty, color=PATH_COLOR, lw=1.8, zorder=3, label="tip path")
    instants = len(theta_s_i)
    for j, (ths, the) in enumerate(zip(theta_s_i, theta_e_i, strict=True)):
        ex, ey = np.cos(ths), np.sin(ths)
        px, py = tip_position(ths, the)
        alpha = 0.25 + 0.75 * j / max(instants - 1, 1)
        ax.plot([0, ex, px], [0, ey, py], "-o", color=ARM_COLOR, alpha=alpha, lw=1.4, ms=2.5)
    ax.plot([tx[0]], [ty[0]], "s", color=PATH_COLOR, ms=6, label="start")
    ax.plot([tx[-1]], [ty[-1]], "*", color=PATH_COLOR, ms=10, label="end")
    ax.plot([0], [0], "ko", ms=5)
    ax.set_aspect("equal")
    ax.set_xlim(-2.2, 2.2)
    ax.set_ylim(-2.2, 2.2)
    ax.grid(alpha=0.3)
    ax.set_xlabel("x / L")
    ax.set_ylabel("y / L")
    ax.legend(loc="lower left", fontsize=7, frameon=False)


def draw_controls(axes, sol: Solution) -> None:
    """Both controls with their switching functions H_ui superimposed (scaled)."""
    hist = sol.history
    names = ("u_s", "u_e")
    labels = ("shoulder", "elbow")
    t = np.linspace(0.0, sol.tf, 2000)
    U = sol.controls(t)
    for i, ax in enumerate(axes):
        bound = sol.problem.system.bounds[i]
        ax.step(
            t,
            U[:, i] / bound,
            where="post",
            color=CONTROL_COLORS[i],
            lw=2,
            label=f"${names[i][0]}_{names[i][2]}$ / bound",
        )
        if "H_u" in hist:
            Hu = hist["H_u"][:, i]
            scale = max(np.max(np.abs(Hu)), 1e-300)
            ax.plot(
                hist["t"],
                -Hu / scale,
                color="0.35",
                lw=1.1,
                ls="--",
                label=r"$-H_{u}$ / max$|H_{u}|$",
            )
        for s in sol.switches[i]:
            ax.axvline(s, color=CONTROL_COLORS[i], lw=0.6, alpha=0.5)
        for name, a, b in sol.certificate.singular_arcs:
            if name == names[i]:
                ax.axvspan(a, b, color="0.85", zorder=0, label="|H_u| near 0")
        ax.axhline(0, color="k", lw=0.5)
        ax.set_ylim(-1.25, 1.25)
        ax.set_xlim(0, sol.tf)
        ax.set_ylabel(labels[i])
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, frameon=False, ncol=3)
    axes[-1].set_xlabel(r"time $t$ (units of $1/\sqrt{T_{max}/mL^2}$)")


def trajectory_figure(sol: Solution, title: str | None = None, published: dict | None = None):
    """The paper's layout for one trajectory: controls left, arm and tip path right.

    ``published`` (optional) holds the printed ``ts``, ``te`` and ``tf``; they are drawn
    as markers on the control panels.
    """
    fig = plt.figure(figsize=(10, 4.6), layout="constrained")
    gs = fig.add_gridspec(2, 2, width_ratios=[1.5, 1.0])
    ax_s = fig.add_subplot(gs[0, 0])
    ax_e = fig.add_subplot(gs[1, 0], sharex=ax_s)
    ax_arm = fig.add_subplot(gs[:, 1])
    draw_controls([ax_s, ax_e], sol)
    draw_arm(ax_arm, sol)
    if published:
        for ax, key in ((ax_s, "ts"), (ax_e, "te")):
            vals = published.get(key) or []
            ax.plot(vals, np.zeros(len(vals)), "v", color="k", ms=6, label="printed switch")
            ax.legend(loc="upper right", fontsize=7, frameon=False, ncol=4)
    d = sol.problem.describe()
    head = title or d.get("problem", "")
    sub = (
        f"tf = {sol.tf:.3f}"
        + (f", $\\theta_{{e0}}$ = {sol.theta_e0:.3f} rad" if sol.theta_e0 is not None else "")
        + f", D/L = {d.get('D', float('nan')):.4g}, $\\mu$ = {d.get('mu', float('nan')):g}"
        + f", |u_s| <= {d.get('us_max', float('nan')):g}; {sol.status}"
    )
    fig.suptitle(f"{head}\n{sub}", fontsize=10)
    return fig
