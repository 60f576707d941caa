"""The numba twin of the step nodes of ``arcs.c`` (:mod:`sto.core.symbolic.kernels`):
the nodes of :func:`sto.core.system.substeps` for all arcs at once, by the same
operations in the same order, so the same numbers bit for bit. Imported only where
``STO_KERNELS=numba`` asks for the numba twins (the reference the C arcs are tested
against: tests/unit/test_kernels.py)."""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from sto.core.constants import NODE_TOL

__all__ = ["next_node", "step_nodes"]


@nb.njit(cache=True)
def next_node(t, b, hgrid):
    """The node after t of an arc ending at b: :func:`sto.core.system.substeps`, one step."""
    g = (math.floor(t / hgrid) + 1.0) * hgrid
    if g - t < NODE_TOL * hgrid:
        g += hgrid
    if b - g < NODE_TOL * hgrid:  # a node at the arc's end to rounding: the end
        return b
    return min(g, b)


@nb.njit(cache=True)
def step_nodes(times, U, hgrid):
    """The steps of all arcs, on the nodes :func:`sto.core.system.substeps` makes.

    Returns T (M + 1,) the node times (T[0] = times[0]), H (M,) the step lengths
    T[j + 1] - T[j], Ur (M, m + 1) each step's control with a last column 1.0 on the
    first step of an arc (else 0.0), arc (M,) the arc of each step and ends (K + 1,) the
    index in T of each arc boundary (an arc without steps ends where it starts).
    """
    K = times.shape[0] - 1
    m = U.shape[1]
    M = 0
    for k in range(K):
        t, b = times[k], times[k + 1]
        while t < b:
            t = next_node(t, b, hgrid)
            M += 1
    T = np.empty(M + 1)
    H = np.empty(M)
    Ur = np.zeros((M, m + 1))
    arc = np.empty(M, dtype=np.int64)
    ends = np.empty(K + 1, dtype=np.int64)
    T[0] = times[0]
    ends[0] = 0
    j = 0
    for k in range(K):
        t, b = times[k], times[k + 1]
        start = j
        while t < b:
            t = next_node(t, b, hgrid)
            arc[j] = k
            T[j + 1] = t
            H[j] = T[j + 1] - T[j]
            Ur[j, :m] = U[k]
            j += 1
        if j > start:
            Ur[start, m] = 1.0
        ends[k + 1] = j
    return T, H, Ur, arc, ends
