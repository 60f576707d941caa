"""The numba twins of :mod:`sto.arm.kernels.arm_c` (the C code ``arm.c``): Eqs (1)-(4)
of the two-link arm and its RK4 arcs, the same operations in the same order, so the same
numbers bit for bit. Imported where ``STO_KERNELS=numba`` asks for them, where the C code
does not compile (:func:`sto.arm.kernels.arm`), and by the Seed's numba twins
(:mod:`sto.arm.kernels.seed_numba`), which inline the formulas below."""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from sto.core.constants import NODE_TOL

# The constant term of the denominator of Eqs (1)-(2), det M = 7/36 + 2/3 mu + (mu + 1/2)^2
# sin^2 theta_e; one name for every kernel below (numba freezes it at compile time;
# arm.c writes the same quotient).
DEN0 = 7.0 / 36.0


# -- Eqs (1)-(4), compiled ---------------------------------------------------------------
# Every kernel below calls these two, so each formula of the paper is written once.
@nb.njit(cache=True, inline="always")
def affine_sc_kernel(ws, we, s, c, mu):
    """Eqs (1)-(2) in control-affine form: omega' = (d + G u) / den, at
    s = sin(theta_e), c = cos(theta_e).

    Returns the drift numerators d1, d2, the control matrix G = [[g11, g12], [g21, g22]]
    (numerators) and the denominator den = det M (erratum 1: mu = M/m).
    """
    k = mu + 0.5
    a = mu + 1.0 / 3.0
    b = mu + 4.0 / 3.0
    den = DEN0 + 2.0 / 3.0 * mu + k * k * s * s  # denominator of Eqs (1)-(2)
    d1 = k * k * s * c * ws * ws + k * a * s * we * we  # Eq. (1), drift
    d2 = -k * b * s * ws * ws - k * k * s * c * we * we  # Eq. (2), drift
    return d1, d2, a, -(a + k * c), -k * c, b + k * c, den


@nb.njit(cache=True, inline="always")
def affine_kernel(ws, we, the, mu):
    """:func:`affine_sc_kernel` at theta_e."""
    return affine_sc_kernel(ws, we, math.sin(the), math.cos(the), mu)


@nb.njit(cache=True, inline="always")
def accel_sc_kernel(ws, we, s, c, us, ue, mu):
    """omega_s' and omega_e' of Eqs (1)-(2), with their numerators and denominator, at
    s = sin(theta_e), c = cos(theta_e)."""
    d1, d2, g11, g12, g21, g22, den = affine_sc_kernel(ws, we, s, c, mu)
    n1 = d1 + g11 * us + g12 * ue  # Eq. (1)
    n2 = d2 + g21 * us + g22 * ue  # Eq. (2)
    return n1 / den, n2 / den, n1, n2, den


@nb.njit(cache=True, inline="always")
def accel_kernel(ws, we, the, us, ue, mu):
    """:func:`accel_sc_kernel` at theta_e."""
    return accel_sc_kernel(ws, we, math.sin(the), math.cos(the), us, ue, mu)


@nb.njit(cache=True)
def fu_kernel(x, mu):
    """f_u of Eqs (1)-(2), shape (4, 2) (rows 3-4, Eqs 3-4, are zero)."""
    _, _, g11, g12, g21, g22, den = affine_kernel(x[0], x[1], x[2], mu)
    out = np.zeros((4, 2))
    out[0, 0] = g11 / den
    out[0, 1] = g12 / den
    out[1, 0] = g21 / den
    out[1, 1] = g22 / den
    return out


@nb.njit(cache=True)
def _rhs_many(X, U, mu):
    out = np.empty_like(X)
    for i in range(X.shape[0]):
        out[i] = rhs_kernel(X[i], U[i, 0], U[i, 1], mu)
    return out


@nb.njit(cache=True)
def _fu_many(X, mu):
    out = np.empty((X.shape[0], 4, 2))
    for i in range(X.shape[0]):
        out[i] = fu_kernel(X[i], mu)
    return out


@nb.njit(cache=True, inline="always")
def jac_entries_sc_kernel(ws, we, s, c, us, ue, mu, n1, n2, den):
    """The six entries of f_x that depend on the state: d(omega_s', omega_e') /
    d(omega_s, omega_e, theta_e), at s = sin(theta_e), c = cos(theta_e) and the
    numerators n1, n2 and denominator den of :func:`accel_sc_kernel` there. The other
    rows are Eqs (3)-(4): constant."""
    k = mu + 0.5
    a = mu + 1.0 / 3.0
    b = mu + 4.0 / 3.0
    c2 = c * c - s * s
    dden = 2.0 * k * k * s * c
    dn1 = k * k * c2 * ws * ws + k * a * c * we * we + k * s * ue
    dn2 = -k * b * c * ws * ws - k * k * c2 * we * we + k * s * us - k * s * ue
    return (
        2.0 * k * k * s * c * ws / den,
        2.0 * k * a * s * we / den,
        (dn1 * den - n1 * dden) / (den * den),
        -2.0 * k * b * s * ws / den,
        -2.0 * k * k * s * c * we / den,
        (dn2 * den - n2 * dden) / (den * den),
    )


@nb.njit(cache=True, inline="always")
def jac_entries_kernel(ws, we, the, us, ue, mu):
    """:func:`jac_entries_sc_kernel` at theta_e."""
    s = math.sin(the)
    c = math.cos(the)
    _, _, n1, n2, den = accel_sc_kernel(ws, we, s, c, us, ue, mu)
    return jac_entries_sc_kernel(ws, we, s, c, us, ue, mu, n1, n2, den)


@nb.njit(cache=True, fastmath=False)
def rhs_kernel(x, us, ue, mu):
    """Eqs (1)-(4): x' = f(x, u) for one state."""
    out = np.empty(4)
    out[0], out[1], _, _, _ = accel_kernel(x[0], x[1], x[2], us, ue, mu)
    out[2] = x[1] - x[0]  # Eq. (3)
    out[3] = x[0]  # Eq. (4)
    return out


@nb.njit(cache=True, fastmath=False)
def jac_kernel(x, us, ue, mu):
    """f_x of Eqs (1)-(4), analytic."""
    J = np.zeros((4, 4))
    J[0, 0], J[0, 1], J[0, 2], J[1, 0], J[1, 1], J[1, 2] = jac_entries_kernel(
        x[0], x[1], x[2], us, ue, mu
    )
    J[2, 0] = -1.0
    J[2, 1] = 1.0
    J[3, 0] = 1.0
    return J


@nb.njit(cache=True)
def _aug_rhs(y, us, ue, mu, out, stm):
    """Eqs (1)-(4) for y[:4] and, if ``stm``, the variational equation P' = f_x P for the
    row-major 4x4 matrix y[4:20]. Allocation-free: this is the hot path."""
    ws, we, the = y[0], y[1], y[2]
    s = math.sin(the)  # once for the state and the variational equation
    c = math.cos(the)
    out[0], out[1], n1, n2, den = accel_sc_kernel(ws, we, s, c, us, ue, mu)
    out[2] = we - ws  # Eq. (3)
    out[3] = ws  # Eq. (4)
    if stm:
        j00, j01, j02, j10, j11, j12 = jac_entries_sc_kernel(ws, we, s, c, us, ue, mu, n1, n2, den)
        for col in range(4):
            p0 = y[4 + col]
            p1 = y[8 + col]
            p2 = y[12 + col]
            out[4 + col] = j00 * p0 + j01 * p1 + j02 * p2
            out[8 + col] = j10 * p0 + j11 * p1 + j12 * p2
            out[12 + col] = p1 - p0
            out[16 + col] = p0


@nb.njit(cache=True)
def _rk4(y, h, us, ue, mu, stm, k1, k2, k3, k4, tmp):
    """One classical RK4 step of length h (negative: backward) on y, in place."""
    n = 20 if stm else 4
    _aug_rhs(y, us, ue, mu, k1, stm)
    for i in range(n):
        tmp[i] = y[i] + 0.5 * h * k1[i]
    _aug_rhs(tmp, us, ue, mu, k2, stm)
    for i in range(n):
        tmp[i] = y[i] + 0.5 * h * k2[i]
    _aug_rhs(tmp, us, ue, mu, k3, stm)
    for i in range(n):
        tmp[i] = y[i] + h * k3[i]
    _aug_rhs(tmp, us, ue, mu, k4, stm)
    for i in range(n):
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@nb.njit(cache=True)
def _next_node(t, b, hgrid):
    """End of the substep that starts at t inside an arc ending at b.

    Steps end on the nodes of the uniform grid j * hgrid and on the switch times, so the
    discrete flow is a smooth function of the switch times (no step count that jumps).
    """
    g = (math.floor(t / hgrid) + 1.0) * hgrid
    if g - t < NODE_TOL * hgrid:
        g += hgrid
    if b - g < NODE_TOL * hgrid:  # a node at the arc's end to rounding: the end
        return b
    return min(g, b)


@nb.njit(cache=True)
def _flow_arcs(x0, times, U, hgrid, mu, stm=True):
    """States at the arc boundaries (K + 1, 4) and, with ``stm``, each arc's state
    transition matrix (K, 4, 4; without it (0, 4, 4): the states alone, by the same
    operations)."""
    K = times.shape[0] - 1
    X = np.empty((K + 1, 4))
    PHI = np.empty((K if stm else 0, 4, 4))
    y = np.zeros(20)
    k1 = np.empty(20)
    k2 = np.empty(20)
    k3 = np.empty(20)
    k4 = np.empty(20)
    tmp = np.empty(20)
    y[:4] = x0
    X[0] = x0
    for kk in range(K):
        if stm:
            for i in range(16):
                y[4 + i] = 0.0
            y[4] = y[9] = y[14] = y[19] = 1.0
        a = times[kk]
        b = times[kk + 1]
        t = a
        while t < b:
            nxt = _next_node(t, b, hgrid)
            _rk4(y, nxt - t, U[kk, 0], U[kk, 1], mu, stm, k1, k2, k3, k4, tmp)
            t = nxt
        X[kk + 1] = y[:4]
        if stm:
            for i in range(4):
                for j in range(4):
                    PHI[kk, i, j] = y[4 + 4 * i + j]
    return X, PHI


@nb.njit(cache=True)
def _count_nodes(times, hgrid):
    total = 1
    for kk in range(times.shape[0] - 1):
        t = times[kk]
        b = times[kk + 1]
        while t < b:
            t = _next_node(t, b, hgrid)
            total += 1
    return total


@nb.njit(cache=True)
def _nodes_into(x0, times, U, hgrid, mu, T, X, A, XB):
    """The step nodes T (M,), the states there X (M, 4) and the arc of each A (M,;
    zeroed by the caller); XB (K + 1, 4) the states at the arc boundaries, those of
    :func:`_flow_arcs` without ``stm`` (the same steps), or (0, 4): not asked for."""
    y = np.zeros(20)
    k1 = np.empty(20)
    k2 = np.empty(20)
    k3 = np.empty(20)
    k4 = np.empty(20)
    tmp = np.empty(20)
    bounds = XB.shape[0] > 0
    y[:4] = x0
    T[0] = 0.0
    X[0] = x0
    if bounds:
        XB[0] = x0
    i = 1
    for kk in range(times.shape[0] - 1):
        t = times[kk]
        b = times[kk + 1]
        while t < b:
            nxt = _next_node(t, b, hgrid)
            _rk4(y, nxt - t, U[kk, 0], U[kk, 1], mu, False, k1, k2, k3, k4, tmp)
            t = nxt
            T[i] = t
            X[i] = y[:4]
            A[i] = kk
            i += 1
        if bounds:
            XB[kk + 1] = y[:4]


@nb.njit(cache=True)
def _nodes_arcs(x0, times, U, hgrid, mu):
    M = _count_nodes(times, hgrid)
    T = np.empty(M)
    X = np.empty((M, 4))
    A = np.zeros(M, dtype=np.int64)
    _nodes_into(x0, times, U, hgrid, mu, T, X, A, np.empty((0, 4)))
    return T, X, A


@nb.njit(cache=True)
def _nodes_states_arcs(x0, times, U, hgrid, mu):
    """:func:`_nodes_arcs` and the states at the arc boundaries (K + 1, 4) of the same
    pass (those of :func:`_flow_arcs` without ``stm``, bit for bit)."""
    M = _count_nodes(times, hgrid)
    T = np.empty(M)
    X = np.empty((M, 4))
    A = np.zeros(M, dtype=np.int64)
    XB = np.empty((times.shape[0], 4))
    _nodes_into(x0, times, U, hgrid, mu, T, X, A, XB)
    return T, X, A, XB


@nb.njit(cache=True)
def _costate_rhs(y, us, ue, mu, out, f):
    """State and costate: x' = f(x, u), Lambda' = -f_x^T Lambda (Eq. 10); f: scratch
    (sin, cos and the accelerations once for both)."""
    s = math.sin(y[2])
    c = math.cos(y[2])
    f[0], f[1], n1, n2, den = accel_sc_kernel(y[0], y[1], s, c, us, ue, mu)
    f[2] = y[1] - y[0]  # Eq. (3)
    f[3] = y[0]  # Eq. (4)
    j00, j01, j02, j10, j11, j12 = jac_entries_sc_kernel(y[0], y[1], s, c, us, ue, mu, n1, n2, den)
    l0, l1, l2, l3 = y[4], y[5], y[6], y[7]
    for i in range(4):
        out[i] = f[i]
    out[4] = -(j00 * l0 + j10 * l1 - l2 + l3)
    out[5] = -(j01 * l0 + j11 * l1 + l2)
    out[6] = -(j02 * l0 + j12 * l1)
    out[7] = 0.0


@nb.njit(cache=True)
def _costate_arcs(xf, lamf, times, U, hgrid, mu):
    M = _count_nodes(times, hgrid)
    T = np.empty(M)
    Y = np.empty((M, 8))
    y = np.empty(8)
    y[:4] = xf
    y[4:] = lamf
    k1 = np.empty(8)
    k2 = np.empty(8)
    k3 = np.empty(8)
    k4 = np.empty(8)
    tmp = np.empty(8)
    f = np.empty(20)
    K = times.shape[0] - 1
    i = M - 1
    T[i] = times[K]
    Y[i] = y
    nodes = np.empty(M)
    for kk in range(K - 1, -1, -1):
        # substep nodes of arc kk, forward order, then walked backward
        a = times[kk]
        b = times[kk + 1]
        nn = 0
        t = a
        nodes[0] = a
        while t < b:
            t = _next_node(t, b, hgrid)
            nn += 1
            nodes[nn] = t
        us, ue = U[kk, 0], U[kk, 1]
        for j in range(nn, 0, -1):
            h = nodes[j - 1] - nodes[j]  # negative: backward in time
            _costate_rhs(y, us, ue, mu, k1, f)
            for q in range(8):
                tmp[q] = y[q] + 0.5 * h * k1[q]
            _costate_rhs(tmp, us, ue, mu, k2, f)
            for q in range(8):
                tmp[q] = y[q] + 0.5 * h * k2[q]
            _costate_rhs(tmp, us, ue, mu, k3, f)
            for q in range(8):
                tmp[q] = y[q] + h * k3[q]
            _costate_rhs(tmp, us, ue, mu, k4, f)
            for q in range(8):
                y[q] += h / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q])
            i -= 1
            T[i] = nodes[j - 1]
            Y[i] = y
    return T, Y[:, :4].copy(), Y[:, 4:].copy()
