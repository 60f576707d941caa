"""The Seed program on the two-link arm: Eqs (31)-(32) with the arm's compiled RK4 step.

The penalised problem of Eq. (31), its discretisation, the restoration and the two
descents (``"fcnopt"``, ``"fast"``) are generic and live in :mod:`sto.core.seed`; this
module adds what is the arm's own: the RK4 step map with its Jacobians from the compiled
kernels of :mod:`sto.arm.model` (:func:`_arm_forward`), and the arm's guess form
``ArmGuess(ts, te, tf, theta_e0, us0, ue0)`` (:class:`SeedResult`). :func:`seed` is the
core's Seed with both; any other system runs through it unchanged (the generic path).

On the arm (mu = 1, unit bounds, N = 100; timings in benchmarks/RESULTS.md,
"Measurements behind the solver's rules") the zero crossings from the default start (zero
controls, theta_e0 = 0, tf0 of :func:`default_tf0`) are the STO switch times to within
one interval at D = 1.4, at D = 3.9 (the symmetric maneuver, the elbow turning about
380 deg) and for the fixed end points (0, 0) -> (135 deg, -360 deg). The Seed is a local
method: other starts can end in other local minima (at D = 1.4, theta_e0 = -0.5 gives the
two-shoulder-switch one, tf = 2.180); at D = 2.7 the winding maneuver is reached from the
low-frequency starts of :func:`lowfreq_u0` at a longer tf0 (the no-guess search runs a
small family of them, :mod:`sto.arm.search`).

The starting tf0 of :func:`default_tf0` lies below the optimum on purpose: with unit
bounds it is 1.68 at D = 1.4 and 2.47 at D = 3.9 (the optima: 2.16, 2.91). From a long
tf0 the descent prefers other local minima (at D = 1.4 the two-shoulder-switch one, tf =
2.180, from every tf0 >= 2.6 tried). The default start's signs, u_s negative and u_e
positive, are those of the canonical image (:mod:`sto.arm.symmetry`); it moves the tip a
little, since at u = 0 the arm does not move and the tip travel of Eq. (5), a distance,
is not differentiable.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from sto.arm.guess import ArmGuess
from sto.arm.kernels.arm_numba import accel_kernel, affine_kernel, jac_entries_kernel
from sto.arm.model import TwoLinkArm
from sto.core import seed as _core
from sto.core.problem import Problem
from sto.core.seed import (  # noqa: F401 (re-exported: importable from here as before)
    DP_MAX,
    DTF_MAX,
    DV_MAX,
    FAST_RADIUS,
    METHODS,
    _generic_forward,  # the tests compare the compiled and generic paths
    continuation,
    default_tf0,
    default_u0,
    lowfreq_u0,
)

__all__ = ["SeedResult", "seed", "METHODS", "default_tf0", "default_u0", "lowfreq_u0"]


# -- the arm's discrete dynamics: RK4 steps with their Jacobians --------------------------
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


class _Discrete(_core._Discrete):
    """The penalised problem of Eq. (31) (:class:`sto.core.seed._Discrete`), with the
    compiled step map :func:`_arm_forward` for the arm itself (a subclass of
    :class:`TwoLinkArm` may change the dynamics: it takes the generic path)."""

    def __init__(self, problem: Problem, N: int, B: float):
        super().__init__(problem, N, B)
        self.arm = type(self.system) is TwoLinkArm

    def step_map(self, x0, V, tf, jac):
        if not self.arm:
            return super().step_map(x0, V, tf, jac)
        s = self.system
        return _arm_forward(x0, np.ascontiguousarray(V), tf, s.mu, s.bounds[0], s.bounds[1], jac)


class SeedResult(_core.SeedResult):
    """A solution of the penalised problem of Eq. (31) and the STO guess it implies
    (:class:`sto.core.seed.SeedResult`), in the arm's guess form for the arm."""

    def guess(self) -> ArmGuess:
        """The STO first guess: switch times at the zero crossings, the initial signs.

        For the two-link arm ``ArmGuess(ts, te, tf, theta_e0, us0, ue0)``; theta_e0 is
        wrapped into [-pi, pi) (an exact symmetry of the given-distance problem: the
        state equations and Eq. 5 see theta_e only through sin and cos). Other systems get
        the generic ``Guess(switches=..., signs0=..., free0=..., tf=...)``.
        """
        if not (self.u.shape[1] == 2 and isinstance(self.problem.system, TwoLinkArm)):
            return super().guess()
        cross, signs, free0 = self._guess_parts()
        return ArmGuess(
            ts=cross[0],
            te=cross[1],
            tf=float(self.tf),
            theta_e0=float(free0[0]) if len(free0) else None,
            us0=signs[0],
            ue0=signs[1],
        )


def seed(problem: Problem, *args, **kwargs) -> SeedResult:
    """Solve the penalised problem of Eqs (31)-(32) from (nearly) zero controls:
    :func:`sto.core.seed.seed` (the same parameters, and its notes on the zero start and
    the phases) with the arm's compiled step map and guess form.

    Returns
    -------
    SeedResult
    """
    return _core.seed(problem, *args, discrete=_Discrete, result_type=SeedResult, **kwargs)
