"""The regime map of an arm drawn (:mod:`sto.robots.regime_map`): tf against D, the
regimes marked as in Fig. 4 of Meier & Bryson (1990), the switch counts per joint below."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["regime_map_figure", "save", "SAVE_METADATA"]

# deterministic bytes: no creation dates or library versions in the files
SAVE_METADATA = {
    ".pdf": {"CreationDate": None, "ModDate": None, "Producer": "sto (matplotlib pdf backend)"},
    ".png": {"Software": "sto (matplotlib agg backend)"},
}
BOUNDARY_STYLES = {"kink": "-", "jump": "-.", "continuous": ":", "unresolved": "--"}
TIME_UNIT = r"$1/\sqrt{\tau_{max}/mL^2}$"


def regime_map_figure(recs: list[dict], bounds: list[dict], title: str):
    """tf(D) coloured by regime, the located boundaries, and the switch counts per joint.

    Parameters
    ----------
    recs : the map's records (:func:`sto.robots.regime_map.regime_sweep`), ascending D.
    bounds : its boundaries (:func:`sto.robots.regime_map.boundaries`).
    title : the figure's title (the arm).

    Returns
    -------
    matplotlib.figure.Figure
        Two panels sharing D (link lengths): tf above, switches per joint below.
    """
    D = np.array([r["D"] for r in recs])
    tf = np.array([r["tf"] for r in recs])
    ok = np.array([r["converged"] for r in recs])
    regimes = list(dict.fromkeys(r["regime"] for r in recs if r["converged"]))
    colors = {g: plt.get_cmap("tab20")(i % 20) for i, g in enumerate(regimes)}
    fig, (a0, a1) = plt.subplots(
        2, 1, figsize=(8, 7), sharex=True, layout="constrained", height_ratios=(3, 2)
    )
    a0.plot(D[ok], tf[ok], color="0.7", lw=1, zorder=1)
    for g in regimes:
        m = np.array([r["regime"] == g for r in recs]) & ok
        a0.scatter(D[m], tf[m], s=28, color=colors[g], label=g, zorder=2)
    if (~ok).any():
        a0.scatter(D[~ok], tf[~ok], s=28, marker="x", color="k", label="not converged")
    for b in bounds:
        for ax in (a0, a1):
            ax.axvline(b["D"], color="k", lw=0.8, ls=BOUNDARY_STYLES[b["kind"]], zorder=0)
    handles, _ = a0.get_legend_handles_labels()
    handles += [
        plt.Line2D([], [], color="k", lw=0.8, ls=ls, label=f"boundary: {k}")
        for k, ls in BOUNDARY_STYLES.items()
        if any(b["kind"] == k for b in bounds)
    ]
    a0.legend(handles=handles, fontsize=7, title="switches per joint", title_fontsize=7)
    a0.set_ylabel(rf"minimum time $t_f$ ({TIME_UNIT})")
    a0.set_title(title, fontsize=10)
    counts = np.array([r["switch_counts"] for r in recs], float)
    counts[~ok] = np.nan  # an unconverged point has no structure to show
    for j in range(counts.shape[1]):
        a1.step(D, counts[:, j] + 0.08 * (j - 1), where="mid", label=f"joint {j + 1}")
    a1.set_ylabel("switches of the torque")
    a1.set_xlabel(r"given tip distance $D/L$ (link lengths)")
    a1.legend(fontsize=7)
    return fig


def save(fig, path) -> None:
    """Write ``fig`` to ``path`` (.png or .pdf) without dates or versions."""
    from pathlib import Path

    suffix = Path(path).suffix.lower()
    fig.savefig(path, dpi=150, metadata=SAVE_METADATA[suffix])
