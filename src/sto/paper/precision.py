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


class _AxisGrid:
    """Rounding on one axis, in the axis's own scale (linear, log, symlog): a value is
    mapped by the scale's transform, rounded to :func:`quantum` of the transformed
    limits' span and mapped back."""

    def __init__(self, axis, lims):
        self.t = axis.get_transform()
        with np.errstate(all="ignore"):
            lo, hi = self.t.transform(np.asarray(lims, float).reshape(-1, 1)).ravel()
        self.step = quantum(hi - lo)
        self.linear = axis.get_scale() == "linear"

    def __call__(self, v) -> np.ndarray:
        v = np.asarray(v, float)
        if self.step <= 0.0 or not v.size:
            return v
        if self.linear:
            return round_to(v, self.step)
        with np.errstate(all="ignore"):
            tv = self.t.transform(v.reshape(-1, 1)).ravel()
            back = self.t.inverted().transform(round_to(tv, self.step).reshape(-1, 1)).ravel()
        back = back.reshape(v.shape)
        return np.where(np.isfinite(back), back, v)  # e.g. a zero on a log axis: as drawn


def _xy(a, gx, gy) -> np.ndarray:
    a = np.asarray(a, float)
    return np.column_stack([gx(a[:, 0]), gy(a[:, 1])])


def quantize_figure(fig) -> None:
    """Round, in place, the data coordinates of every line, scatter, polygon and text of
    ``fig`` and the limits of its axes to :func:`quantum` of the axis's span in its own
    scale (the limits as they are now, found from the data where the axis scales
    itself)."""
    for ax in fig.axes:
        xlim, ylim = ax.get_xlim(), ax.get_ylim()
        gx, gy = _AxisGrid(ax.xaxis, xlim), _AxisGrid(ax.yaxis, ylim)
        data = ax.transData
        for line in ax.lines:
            if line.get_transform() == data:
                x, y = line.get_xdata(orig=True), line.get_ydata(orig=True)
                if np.ndim(x) and np.ndim(y):
                    line.set_data(gx(x), gy(y))
        for coll in ax.collections:
            if coll.get_offset_transform() == data:
                off = np.asarray(coll.get_offsets(), float)
                if off.ndim == 2 and off.shape[1] == 2 and len(off):
                    coll.set_offsets(_xy(off, gx, gy))
            if coll.get_transform() == data:
                for path in coll.get_paths():
                    v = path.vertices
                    if v.ndim == 2 and v.shape[1] == 2 and len(v) and v.flags.writeable:
                        v[:, 0], v[:, 1] = gx(v[:, 0]), gy(v[:, 1])
        for patch in ax.patches:
            if patch.get_transform() == data and hasattr(patch, "get_xy"):
                xy = np.asarray(patch.get_xy(), float)
                if xy.ndim == 2 and xy.shape[1] == 2:
                    patch.set_xy(_xy(xy, gx, gy))
        for text in ax.texts:  # labels placed at data points (annotations)
            if getattr(text, "xycoords", None) == "data":
                text.xy = tuple(float(v) for v in _xy([text.xy], gx, gy)[0])
            if text.get_transform() == data:
                text.set_position(tuple(float(v) for v in _xy([text.get_position()], gx, gy)[0]))
        if gx.step:
            ax.set_xlim(*gx(xlim))
        if gy.step:
            ax.set_ylim(*gy(ylim))
