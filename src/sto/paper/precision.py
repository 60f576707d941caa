"""Data drawn at the precision a figure can show.

Two machines compute a trajectory to the same digits but the last few: a tf that differs
by 1e-15, a state by 1e-14 (other BLAS kernels, other SIMD paths). A PNG does not show
that, but a PDF writes every coordinate with ten decimals, and a GIF's palette can move
with one pixel's shade. So every number drawn is first rounded to a grid far finer than
the eye or a printer resolves and far coarser than rounding noise: a millionth of its
axis's span (:data:`QUANTUM`, a power of ten). A value then changes its drawn position
only where it lies within the noise of a grid point, once in about 10^7 values for noise
of 1e-14 of the span.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["QUANTUM", "round_to", "quantum", "quantize_figure"]

QUANTUM = 1e-6  # drawn data are rounded to this fraction of their axis's span


def quantum(span: float, rel: float = QUANTUM) -> float:
    """The grid step for an axis of ``span``: the power of ten at or below rel * span
    (a power of ten, so that noise in the span does not move the grid)."""
    span = abs(float(span))
    if not math.isfinite(span) or span == 0.0:
        return 0.0
    return 10.0 ** math.floor(math.log10(span * rel))


def round_to(values, step: float) -> np.ndarray:
    """``values`` rounded to multiples of ``step`` (unchanged where step is 0); NaN and
    infinities stay as they are."""
    v = np.asarray(values, float)
    if step <= 0.0:
        return v
    with np.errstate(invalid="ignore"):
        return np.round(v / step) * step


def _steps(ax) -> tuple[float, float]:
    """(x step, y step) of ``ax``: 0 on a log axis (left as drawn)."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    sx = quantum(x1 - x0) if ax.get_xscale() == "linear" else 0.0
    sy = quantum(y1 - y0) if ax.get_yscale() == "linear" else 0.0
    return sx, sy


def _xy(a, sx: float, sy: float) -> np.ndarray:
    a = np.asarray(a, float)
    return np.column_stack([round_to(a[:, 0], sx), round_to(a[:, 1], sy)])


def quantize_figure(fig) -> None:
    """Round, in place, the data coordinates of every line, scatter and polygon of
    ``fig`` and the limits of its linear axes to :func:`quantum` of the axis's span (the
    limits as they are now, found from the data where the axis scales itself)."""
    for ax in fig.axes:
        sx, sy = _steps(ax)
        data = ax.transData
        for line in ax.lines:
            if line.get_transform() == data:
                x, y = line.get_xdata(orig=True), line.get_ydata(orig=True)
                if np.ndim(x) and np.ndim(y):
                    line.set_data(round_to(x, sx), round_to(y, sy))
        for coll in ax.collections:
            if coll.get_offset_transform() == data:
                off = np.asarray(coll.get_offsets(), float)
                if off.ndim == 2 and off.shape[1] == 2 and len(off):
                    coll.set_offsets(_xy(off, sx, sy))
            if coll.get_transform() == data:
                for path in coll.get_paths():
                    v = path.vertices
                    if v.ndim == 2 and v.shape[1] == 2 and len(v) and v.flags.writeable:
                        v[:, 0], v[:, 1] = round_to(v[:, 0], sx), round_to(v[:, 1], sy)
        for patch in ax.patches:
            if patch.get_transform() == data and hasattr(patch, "get_xy"):
                xy = np.asarray(patch.get_xy(), float)
                if xy.ndim == 2 and xy.shape[1] == 2:
                    patch.set_xy(_xy(xy, sx, sy))
        if sx:
            ax.set_xlim(*round_to(ax.get_xlim(), sx))
        if sy:
            ax.set_ylim(*round_to(ax.get_ylim(), sy))
