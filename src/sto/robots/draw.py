"""The figure of one move: each joint's torque u_i = tau_i / tau_max,i from STO (its
switches marked, its singular-arc candidates shaded) beside the collocation's piecewise
constant controls, and the joint paths q_i(t) of both.

Drawn from the move's record (:func:`sto.robots.records.move_record`) and its history
table (:data:`sto.io.robot_tables.ROBOT_HISTORY_SCHEMA`), so re-drawing re-runs no solve.
"""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

__all__ = ["move_figure", "JOINT_COLORS"]

JOINT_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")
_COLLOCATION = {"color": "0.35", "lw": 0.9, "ls": "--", "drawstyle": "steps-post"}


def _of(history: pd.DataFrame, source: str, joint: str) -> pd.DataFrame:
    return history[(history["source"] == source) & (history["joint"] == joint)]


def _bang_bang(tf: float, switches, sign0: int) -> tuple[np.ndarray, np.ndarray]:
    """Step points of a bang-bang control from its switch times and initial sign."""
    t = np.concatenate([[0.0], switches, [tf]])
    u = sign0 * (-1.0) ** np.arange(len(t) - 1)
    return np.repeat(t, 2)[1:-1], np.repeat(u, 2)


def _torque_panel(ax, record: Mapping, history: pd.DataFrame, i: int) -> None:
    joint, color = record["joints"][i], JOINT_COLORS[i % len(JOINT_COLORS)]
    ts, us = _bang_bang(record["tf"], record["switches"][i], record["signs0"][i])
    ax.plot(ts, us, color=color, lw=1.6, label="STO")
    col = _of(history, "collocation", joint)
    N = record["collocation"]["N"]
    ax.plot(col["t"], col["u"], label=f"collocation, N = {N}", **_COLLOCATION)
    for t in record["switches"][i]:
        ax.axvline(t, color=color, lw=0.5, ls=":")
    for c, a, b in record["certificate"].get("singular_arcs", []):
        if c == f"u_{joint}":  # the certificate names the control
            ax.axvspan(a, b, color=color, alpha=0.15, lw=0, label="singular-arc candidate")
    ax.set_ylim(-1.25, 1.25)
    ax.set_ylabel(rf"$u$ {joint}", fontsize=7)
    ax.tick_params(labelsize=7)


def _paths_panel(ax, record: Mapping, history: pd.DataFrame) -> None:
    for i, joint in enumerate(record["joints"]):
        color = JOINT_COLORS[i % len(JOINT_COLORS)]
        sto = _of(history, "sto", joint)
        col = _of(history, "collocation", joint)
        ax.plot(sto["t"], np.degrees(sto["q"]), color=color, lw=1.6, label=joint)
        ax.plot(col["t"], np.degrees(col["q"]), color="0.35", lw=0.9, ls="--")
    ax.set_ylabel("joint angle $q$ (deg)", fontsize=7)
    ax.legend(fontsize=6, loc="best")
    ax.tick_params(labelsize=7)


def _title(record: Mapping) -> str:
    col = record["collocation"]
    unit = record["time_unit_s"]
    tf_c = f"{col['tf']:.6f}" if col["success"] else f"failed ({col['status']})"
    err = col.get("mesh_error")
    err_text = f", mesh error {err:.1e}" if err is not None else ""
    verdict = "" if record["certified"] else "  [not certified]"
    return (
        f"{record['move']}: tf = {record['tf']:.6f} T ({record['tf'] * unit:.4f} s, T = {unit:g} s)"
        f", {record['status']}{verdict}\ncollocation N = {col['N']}: tf = {tf_c}{err_text}"
    )


def move_figure(record: Mapping, history: pd.DataFrame):
    """One move's torques (left column, one panel per joint) and joint paths (right).

    Parameters
    ----------
    record : the move's record (``tf``, ``joints``, ``switches``, ``signs0``, ``status``,
        ``certified``, ``certificate.singular_arcs``, ``collocation``).
    history : its history table: ``source``, ``joint``, ``t``, ``q`` (rad), ``u``.

    Returns
    -------
    matplotlib.figure.Figure
        STO's bang-bang torques (solid, switches dotted, singular-arc candidates shaded)
        with the collocation's controls (dashed grey); the joint angles in degrees of
        both (STO solid, collocation dashed).
    """
    n = len(record["joints"])
    fig = plt.figure(figsize=(9.0, 1.5 + 1.3 * n))
    grid = fig.add_gridspec(n, 2, width_ratios=(1.2, 1.0))
    axes = [fig.add_subplot(grid[i, 0]) for i in range(n)]
    for i, ax in enumerate(axes):
        _torque_panel(ax, record, history, i)
        if i < n - 1:
            ax.tick_params(labelbottom=False)
    axes[0].legend(fontsize=6, loc="upper right", ncol=3)
    axes[-1].set_xlabel("time $t$ (units T)", fontsize=7)
    paths = fig.add_subplot(grid[:, 1])
    _paths_panel(paths, record, history)
    paths.set_xlabel("time $t$ (units T)", fontsize=7)
    fig.suptitle(_title(record), fontsize=8)
    fig.tight_layout()
    return fig
