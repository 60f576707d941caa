"""The numba twins of :mod:`sto.arm.kernels.seed_c` (the C code ``seed.c``, compiled
after ``arm.c``): the Seed's RK4 step map on the two-link arm with its Jacobians
(:mod:`sto.arm.seed`), the same operations in the same order, so the same numbers bit for
bit. Imported where ``STO_KERNELS=numba`` asks for them or where the C code does not
compile (:func:`sto.arm.kernels.seed_kernels`)."""

from __future__ import annotations

import numba as nb
import numpy as np

from sto.arm.kernels.arm_numba import accel_kernel, affine_kernel, jac_entries_kernel

__all__ = ["_arm_forward"]


@nb.njit(cache=True)
def _arm_forward(x0, V, tf, mu, bs, be, jac):
    """RK4 on dx/dtau = tf f(x, v * bounds), one step per interval of h = 1 / N.

    Returns the states X (N+1, 4) and, if ``jac``, the step Jacobians
    A_k = dx_k+1/dx_k (N, 4, 4), Bv_k = dx_k+1/dv_k (N, 4, 2), c_k = dx_k+1/dtf (N, 4),
    by forward differentiation through the four RK4 stages (:func:`_stage_jacobian`).

    The hot path of the Seed (one call per evaluation): nothing is allocated inside the
    loop, and f_x is used with its structure (rows 3-4 are Eqs 3-4, constant; theta_s
    enters nowhere), which skips only products with its zero entries.
    """
    N = V.shape[0]
    H = tf / N
    X = np.empty((N + 1, 4))
    A = np.zeros((N, 4, 4))
    Bv = np.zeros((N, 4, 2))
    C = np.zeros((N, 4))
    X[0] = x0
    coef = (0.0, 0.5, 0.5, 1.0)
    wts = (1.0, 2.0, 2.0, 1.0)
    y = np.empty(4)
    f = np.empty(4)
    kp = np.zeros(4)  # previous stage
    kx = np.zeros((4, 4))  # d k_prev / d x
    kv = np.zeros((4, 2))  # d k_prev / d v
    kh = np.zeros(4)  # d k_prev / d H
    yx = np.empty((4, 4))
    yv = np.empty((4, 2))
    yh = np.empty(4)
    S = np.empty(4)
    Sx = np.empty((4, 4))
    Sv = np.empty((4, 2))
    Sh = np.empty(4)
    H6 = H / 6.0
    for k in range(N):
        us = V[k, 0] * bs
        ue = V[k, 1] * be
        S[:] = 0.0
        Sh[:] = 0.0
        Sx[:, :] = 0.0
        Sv[:, :] = 0.0
        for st in range(4):
            a = coef[st]
            aH = a * H
            for i in range(4):
                y[i] = X[k, i] + aH * kp[i]
            f[0], f[1], _, _, _ = accel_kernel(y[0], y[1], y[2], us, ue, mu)  # Eqs (1)-(2)
            f[2] = y[1] - y[0]  # Eq. (3)
            f[3] = y[0]  # Eq. (4)
            if jac:
                _stage_jacobian(
                    y, a, aH, H, wts[st], us, ue, mu, bs, be, kp, kx, kv, kh, yx, yv, yh, Sx, Sv, Sh
                )
            for i in range(4):
                kp[i] = f[i]
                S[i] += wts[st] * f[i]
        for i in range(4):
            X[k + 1, i] = X[k, i] + H6 * S[i]
        if jac:
            _step_jacobian(k, N, H6, S, Sx, Sv, Sh, A, Bv, C)
        kp[:] = 0.0
        kh[:] = 0.0
        kx[:, :] = 0.0
        kv[:, :] = 0.0
    return X, A, Bv, C


@nb.njit(cache=True, inline="always")
def _stage_jacobian(y, a, aH, H, w, us, ue, mu, bs, be, kp, kx, kv, kh, yx, yv, yh, Sx, Sv, Sh):
    """One RK4 stage of :func:`_arm_forward` differentiated: from the previous stage's
    derivatives kx, kv, kh (d k_prev / d x, v, H) to this stage's, in place, and their
    weighted sums Sx, Sv, Sh (weight ``w``). ``kp`` is the previous stage itself."""
    # y = x + a H k_prev: dy/dx, dy/dv, dy/dH
    for i in range(4):
        for j in range(4):
            yx[i, j] = aH * kx[i, j]
        yx[i, i] += 1.0
        for j in range(2):
            yv[i, j] = aH * kv[i, j]
        yh[i] = a * (kp[i] + H * kh[i])
    j00, j01, j02, j10, j11, j12 = jac_entries_kernel(y[0], y[1], y[2], us, ue, mu)
    _, _, g11, g12, g21, g22, den = affine_kernel(y[0], y[1], y[2], mu)
    # k = f_x y_z (+ f_v): rows 1-2 of f_x are (j0., 0), rows 3-4 (-1, 1, 0, 0)
    # and (1, 0, 0, 0)
    for j in range(4):
        kx[0, j] = j00 * yx[0, j] + j01 * yx[1, j] + j02 * yx[2, j]
        kx[1, j] = j10 * yx[0, j] + j11 * yx[1, j] + j12 * yx[2, j]
        kx[2, j] = yx[1, j] - yx[0, j]
        kx[3, j] = yx[0, j]
    fu0 = (g11 / den * bs, g12 / den * be)
    fu1 = (g21 / den * bs, g22 / den * be)
    for j in range(2):
        kv[0, j] = fu0[j] + j00 * yv[0, j] + j01 * yv[1, j] + j02 * yv[2, j]
        kv[1, j] = fu1[j] + j10 * yv[0, j] + j11 * yv[1, j] + j12 * yv[2, j]
        kv[2, j] = yv[1, j] - yv[0, j]
        kv[3, j] = yv[0, j]
    kh[0] = j00 * yh[0] + j01 * yh[1] + j02 * yh[2]
    kh[1] = j10 * yh[0] + j11 * yh[1] + j12 * yh[2]
    kh[2] = yh[1] - yh[0]
    kh[3] = yh[0]
    for i in range(4):
        for j in range(4):
            Sx[i, j] += w * kx[i, j]
        for j in range(2):
            Sv[i, j] += w * kv[i, j]
        Sh[i] += w * kh[i]


@nb.njit(cache=True, inline="always")
def _step_jacobian(k, N, H6, S, Sx, Sv, Sh, A, Bv, C):
    """The Jacobians of step ``k`` of :func:`_arm_forward` from the weighted stage sums:
    A_k = I + H/6 Sx, Bv_k = H/6 Sv, c_k = (S / 6 + H/6 Sh) / N."""
    for i in range(4):
        for j in range(4):
            A[k, i, j] = H6 * Sx[i, j]
        A[k, i, i] += 1.0
        for j in range(2):
            Bv[k, i, j] = H6 * Sv[i, j]
        C[k, i] = (S[i] / 6.0 + H6 * Sh[i]) / N
