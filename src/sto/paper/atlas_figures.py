"""The regime atlas drawn from its tables (:mod:`sto.arm.atlas`, :mod:`sto.io.atlas_tables`).

One function, :func:`atlas_figure`, for both atlases (``paper_figures/atlas_mu``,
``paper_figures/atlas_bounds``). Left: the minimum time tf over (D, row parameter) as a
heat map with contour lines. Right: the regime of every grid point (the four structures of
Fig. 4), the located boundaries as curves (solid: kink, dashed: jump, dotted: continuous
structure change), and a sketch of the controls of one point per region, as in the Fig. 4
insets. Both panels mark the paper's rows: mu = 1 and 2 (Figs 4, 10), or us_max/ue_max =
1 and 0.5 (Figs 4, 13). No I/O.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402

from sto.paper.figures import (  # noqa: E402
    D_LABEL,
    REGIME_COLORS,
    REGIME_LABELS,
    TIME_UNIT,
    _regime_sketch,
)

__all__ = ["atlas_figure", "PAPER_ROWS", "AXIS_LABELS", "BOUNDARY_STYLES"]

#: the paper's rows of each atlas: (value, label)
PAPER_ROWS = {
    "mu": ((1.0, r"$\mu$ = 1 (Fig. 4)"), (2.0, r"$\mu$ = 2 (Fig. 10)")),
    "torque_ratio": ((1.0, "equal bounds (Fig. 4)"), (0.5, r"$u_{s,max}$ = 0.5 (Fig. 13)")),
}
AXIS_LABELS = {
    "mu": r"payload $\mu = M/m$",
    "torque_ratio": r"torque ratio $u_{s,max}/u_{e,max}$ ($\mu$ = 1)",
}
BOUNDARY_STYLES = {"kink": "-", "jump": "--", "continuous": ":", "unresolved": "-."}
_REGIMES = list(REGIME_COLORS)
JOIN_DMAX = 0.3  # boundary points of neighbouring rows farther apart in D are not joined


def _grid(df: pd.DataFrame, column: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(D values, row values, column as an array of shape (n_rows, n_D))."""
    D = np.sort(df["D"].unique())
    v = np.sort(df["row_value"].unique())
    table = df.pivot_table(index="row_value", columns="D", values=column, aggfunc="first")
    return D, v, table.reindex(index=v, columns=D).to_numpy()


def _edges(x: np.ndarray) -> np.ndarray:
    if len(x) == 1:
        return np.array([x[0] - 0.5, x[0] + 0.5])
    mid = 0.5 * (x[1:] + x[:-1])
    return np.concatenate([[x[0] - (mid[0] - x[0])], mid, [x[-1] + (x[-1] - mid[-1])]])


def _paper_rows(ax, axis: str, D: np.ndarray) -> None:
    for value, label in PAPER_ROWS.get(axis, ()):
        ax.axhline(value, color="w", lw=2.4, zorder=3)
        ax.axhline(value, color="k", lw=1.0, ls=(0, (4, 2)), zorder=3)
        ax.annotate(
            label, (D[0], value), xytext=(2, 2), textcoords="offset points", fontsize=7, zorder=4
        )


def _boundaries(ax, bd: pd.DataFrame) -> None:
    """Boundary points, each joined to the nearest one of the same regime pair in the row
    below (within :data:`JOIN_DMAX` in D), drawn in the style of its type."""
    if bd.empty:
        return
    rows = np.sort(bd["row_value"].unique())
    ax.plot(bd["D"], bd["row_value"], "o", ms=3.5, color="k", ls="none", zorder=5)
    for _, g in bd.groupby(["regime_lo", "regime_hi"]):
        for below, above in zip(rows[:-1], rows[1:], strict=True):
            lo = g[g["row_value"] == below]
            if lo.empty:
                continue
            for _, b in g[g["row_value"] == above].iterrows():
                dist = (lo["D"] - b["D"]).abs()
                if dist.min() > JOIN_DMAX:
                    continue
                a = lo.loc[dist.idxmin()]
                ax.plot(
                    [a["D"], b["D"]],
                    [a["row_value"], b["row_value"]],
                    color="k",
                    lw=1.4,
                    ls=BOUNDARY_STYLES.get(b["kind"], "-"),
                    zorder=5,
                )


def _glyphs(ax, df: pd.DataFrame) -> None:
    """One control sketch per regime, at the region's median point (axes fraction)."""
    regs = [r for r in _REGIMES if r in set(df["regime"]) and r != "other"]
    D0, D1 = df["D"].min(), df["D"].max()
    v0, v1 = df["row_value"].min(), df["row_value"].max()
    for reg in regs:
        g = df[df["regime"] == reg].sort_values(["D", "row_value"])
        rep = g.iloc[len(g) // 2]
        x = (rep["D"] - D0) / max(D1 - D0, 1e-9)
        y = (rep["row_value"] - v0) / max(v1 - v0, 1e-9)
        x0, y0 = min(max(x - 0.09, 0.0), 0.82), min(max(y - 0.05, 0.0), 0.88)
        ins = ax.inset_axes([x0, y0, 0.18, 0.1])
        _regime_sketch(ins, rep)
        ins.set_xticks([])
        ins.set_yticks([])
        for spine in ins.spines.values():
            spine.set_edgecolor(REGIME_COLORS[reg])
            spine.set_linewidth(1.5)
        ins.patch.set_alpha(0.85)


def atlas_figure(df: pd.DataFrame, bd: pd.DataFrame):
    """The atlas of one table: tf heat map with contours; regimes, boundaries, glyphs.

    Parameters
    ----------
    df : pandas.DataFrame
        An atlas table (:data:`sto.io.atlas_tables.ATLAS_SCHEMA`), one row per grid point.
    bd : pandas.DataFrame
        Its boundary table (:data:`sto.io.atlas_tables.BOUNDARY_SCHEMA`).

    Returns
    -------
    matplotlib.figure.Figure
        Two panels, D (link lengths) across, the row parameter up.
    """
    axis = str(df["axis"].iloc[0])
    D, v, tf = _grid(df, "tf")
    _, _, reg = _grid(df.assign(code=df["regime"].map(_REGIMES.index)), "code")
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(13, 6.0), layout="constrained", sharey=True)
    mesh = a0.pcolormesh(_edges(D), _edges(v), tf, cmap="viridis", shading="flat")
    fig.colorbar(mesh, ax=a0, location="bottom", label=rf"minimum time $t_f$ ({TIME_UNIT})")
    if len(D) > 1 and len(v) > 1:
        cs = a0.contour(D, v, tf, levels=10, colors="w", linewidths=0.7)
        a0.clabel(cs, fontsize=6, fmt="%.2f")
    a0.set_title(r"minimum time $t_f$", fontsize=10)
    cmap = ListedColormap([REGIME_COLORS[r] for r in _REGIMES])
    norm = BoundaryNorm(np.arange(len(_REGIMES) + 1) - 0.5, cmap.N)
    a1.pcolormesh(_edges(D), _edges(v), reg, cmap=cmap, norm=norm, alpha=0.45, shading="flat")
    _boundaries(a1, bd)
    _glyphs(a1, df)
    handles = [
        plt.Rectangle((0, 0), 1, 1, color=REGIME_COLORS[r], alpha=0.45, label=REGIME_LABELS[r])
        for r in _REGIMES
        if r in set(df["regime"])
    ]
    handles += [
        plt.Line2D([], [], color="k", ls=BOUNDARY_STYLES[k], label=f"boundary: {k}")
        for k in BOUNDARY_STYLES
        if not bd.empty and k in set(bd["kind"])
    ]
    a1.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    a1.set_title("optimal switching structure and located boundaries", fontsize=10)
    for ax in (a0, a1):
        _paper_rows(ax, axis, D)
        ax.set_xlabel(D_LABEL)
        ax.set_xlim(_edges(D)[0], _edges(D)[-1])
        ax.set_ylim(_edges(v)[0], _edges(v)[-1])
    a0.set_ylabel(AXIS_LABELS.get(axis, axis))
    fig.suptitle(f"Regime atlas over D and {AXIS_LABELS.get(axis, axis)}", fontsize=11)
    return fig
