"""The numba twins of :mod:`sto.core.kernels.core_c` (the C code ``core.c``): the same
loops, the same operations in the same order, so the same numbers bit for bit. Imported
only where ``STO_KERNELS=numba`` asks for them or the C code does not compile
(:func:`sto.core.kernels.core`), and by the tests that compare the two."""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = [
    "schedule_kernel",
    "switching_kernel",
    "forward_w",
    "backward_w",
    "node_derivatives_kernel",
]


@nb.njit(cache=True)
def schedule_kernel(zs, tf, ev_c, signs0):
    """:func:`sto.core.simulate._schedule_numpy` compiled, by the same operations
    (clipping, a stable sort by time and then control, products of +-1: every number is
    the same), at a tenth of its cost: the arcs are rebuilt at every evaluation of Psi.
    Returns an empty ``order`` where tf or a switch time is NaN (the NumPy code then
    decides)."""
    nsw = zs.shape[0]
    m = signs0.shape[0]
    if tf != tf:
        return _no_schedule(m)
    ev_t = np.empty(nsw)
    for i in range(nsw):
        v = zs[i]
        if v != v:
            return _no_schedule(m)
        if v <= 0.0:  # np.maximum(v, 0.0): -0.0 becomes +0.0
            v = 0.0
        if v >= tf:  # np.minimum(v, tf)
            v = tf
        ev_t[i] = v
    order = np.arange(nsw)
    for i in range(1, nsw):  # insertion sort, stable: np.lexsort((ev_c, ev_t))
        k = order[i]
        j = i - 1
        while j >= 0 and (
            ev_t[order[j]] > ev_t[k] or (ev_t[order[j]] == ev_t[k] and ev_c[order[j]] > ev_c[k])
        ):
            order[j + 1] = order[j]
            j -= 1
        order[j + 1] = k
    times = np.empty(nsw + 2)
    times[0] = 0.0
    times[nsw + 1] = tf
    ev_i = np.empty(nsw, np.int64)
    signs = np.empty((nsw + 1, m))
    for c in range(m):
        signs[0, c] = signs0[c]
    for r in range(nsw):
        times[r + 1] = ev_t[order[r]]
        ev_i[r] = ev_c[order[r]]
        for c in range(m):
            signs[r + 1, c] = -signs[r, c] if c == ev_i[r] else signs[r, c]
    return times, signs, ev_i, order


@nb.njit(cache=True)
def _no_schedule(m):
    """The empty result of :func:`schedule_kernel` (built only where it is returned)."""
    return np.empty(0), np.empty((0, m)), np.empty(0, np.int64), np.empty(0, np.int64)


@nb.njit(cache=True)
def switching_kernel(T, Hu, signs, scale, sw_t, sw_c, tf, margin, tol_singular, min_length):
    """The loops of :func:`sto.core.pontryagin.switching_conditions`: candidates
    (control, t0, t1) in order of control then time, their count, and the two
    violations. A NaN among a control's violations leaves the running maximum as it was,
    as Python's max does there."""
    M, m = Hu.shape
    cand = np.empty((M * m + 1, 3))
    nc = 0
    for i in range(m):
        thr = tol_singular * scale[i]
        k = 0
        while k < M:
            if abs(Hu[k, i]) < thr:
                j = k
                while j + 1 < M and abs(Hu[j + 1, i]) < thr:
                    j += 1
                if T[j] - T[k] >= min_length:
                    cand[nc, 0] = i
                    cand[nc, 1] = T[k]
                    cand[nc, 2] = T[j]
                    nc += 1
                k = j + 1
            else:
                k += 1
    viol = 0.0
    sing_viol = 0.0
    for i in range(m):
        best_out, best_in = -np.inf, -np.inf
        nan_out, nan_in = False, False
        any_out, any_in = False, False
        for k in range(M):
            far = True
            for s in range(sw_t.shape[0]):
                if sw_c[s] == i and not (abs(T[k] - sw_t[s]) > margin):
                    far = False
            if not far:
                continue
            inside = False
            for c in range(nc):
                if cand[c, 0] == i and T[k] >= cand[c, 1] and T[k] <= cand[c, 2]:
                    inside = True
            a = signs[k, i] * Hu[k, i]
            v = (a if a > 0.0 or a != a else 0.0) / scale[i]
            if inside:
                any_in = True
                if v != v:
                    nan_in = True
                elif v > best_in:
                    best_in = v
            else:
                any_out = True
                if v != v:
                    nan_out = True
                elif v > best_out:
                    best_out = v
        if any_out and not nan_out and best_out > viol:
            viol = best_out
        if any_in and not nan_in and best_in > sing_viol:
            sing_viol = best_in
    return cand, nc, viol, sing_viol


@nb.njit(cache=True)
def forward_w(D0, Sw, dh):
    """D_{j+1} = S_x D_j + S_h dh_j on the step Jacobians as they come, Sw[j, a, i] =
    d S_i / d w_a (no transposed copies): the sensitivities of the step nodes, written as
    W_j = d(x_j, h_j)/dz (M, n + 1, nz) for the Hessian sum; returns (W, D_M)."""
    M, n1, n = Sw.shape
    nz = D0.shape[1]
    W = np.empty((M, n1, nz))
    D = D0.copy()
    Dn = np.empty((n, nz))
    for j in range(M):
        for i in range(n):
            for c in range(nz):
                W[j, i, c] = D[i, c]
        for c in range(nz):
            W[j, n, c] = dh[j, c]
        for i in range(n):
            # c innermost: independent sums the compiler vectorises; each is still
            # S_h dh + S_x[0] D[0] + S_x[1] D[1] + ..., in that order
            for c in range(nz):
                Dn[i, c] = Sw[j, n, i] * dh[j, c]
            for a in range(n):
                s = Sw[j, a, i]
                for c in range(nz):
                    Dn[i, c] += s * D[a, c]
        D, Dn = Dn, D
    return W, D


@nb.njit(cache=True)
def backward_w(lamN, Sw):
    """lambda_j = S_x^T lambda_{j+1} on Sw[j, a, i] = d S_i / d w_a: (M + 1, n) adjoints
    of the step nodes."""
    M, n = Sw.shape[0], Sw.shape[2]
    lam = np.empty((M + 1, n))
    lam[M] = lamN
    for j in range(M - 1, -1, -1):
        for a in range(n):
            acc = 0.0
            for i in range(n):
                acc += Sw[j, a, i] * lam[j + 1, i]
            lam[j, a] = acc
    return lam


@nb.njit(cache=True)
def node_derivatives_kernel(dtimes, times, T, arc, tf, nz):
    """The loop of :func:`sto.core.second_order._node_derivatives`: step j runs from
    node j to node j + 1 of arc ``arc[j + 1]``; a node is an arc boundary (its z entry,
    or none at t = 0) or a grid node m tf / N (d/dtf = T / tf)."""
    M = T.shape[0] - 1
    dh = np.zeros((M, nz))
    prev = -1  # the node before step 0 is t = 0
    prev_grid = 0.0  # its d/dtf when it is a grid node (prev == -2)
    for j in range(M):
        a = arc[j + 1]
        if j == 0 or arc[j] != a:  # the first step of an arc starts on its boundary
            start, start_grid = dtimes[a], 0.0
        else:
            start, start_grid = prev, prev_grid
        if T[j + 1] == times[a + 1]:  # ends on the arc's end
            end, end_grid = dtimes[a + 1], 0.0
        else:  # on a grid node m tf / N
            end, end_grid = -2, T[j + 1] / tf
        if end >= 0:
            dh[j, end] = 1.0
        elif end == -2:
            dh[j, nz - 1] = end_grid
        if start >= 0:
            dh[j, start] -= 1.0
        elif start == -2:
            dh[j, nz - 1] -= start_grid
        prev, prev_grid = end, end_grid
    return dh
