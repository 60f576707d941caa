"""The numba twins of :mod:`sto.core.kernels.seed_c` (the C code ``seed.c``): the loops
of the Seed's penalised problem, Eqs (31)-(32) (:mod:`sto.core.seed`), the same operations
in the same order, so the same numbers bit for bit. Imported where ``STO_KERNELS=numba``
asks for them or where the C code does not compile (:func:`sto.core.kernels.seed`)."""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["_influence", "_penalty", "_trust_factor", "_qp_dual"]


@nb.njit(cache=True)
def _influence(A, Bv, C, lamN):
    """Influence functions of the terminal conditions (discrete adjoint of the RK4 map).

    Lambda_N = Psi_x^T (n, q); Lambda_k = A_k^T Lambda_k+1 (the discrete Eq. 10);
    d Psi / d v_k = Bv_k^T Lambda_k+1, d Psi / d tf = sum_k c_k^T Lambda_k+1.
    Returns (dPsi/dv (N, m, q), dPsi/dtf (q,), Lambda_0 (n, q)).
    """
    N, n, m = Bv.shape
    q = lamN.shape[1]
    lam = lamN.copy()
    Gv = np.empty((N, m, q))
    Gt = np.zeros(q)
    new = np.empty((n, q))
    for k in range(N - 1, -1, -1):
        for j in range(q):
            for i in range(m):
                acc = 0.0
                for r in range(n):
                    acc += Bv[k, r, i] * lam[r, j]
                Gv[k, i, j] = acc
            acc = 0.0
            for r in range(n):
                acc += C[k, r] * lam[r, j]
            Gt[j] += acc
            for i in range(n):
                acc = 0.0
                for r in range(n):
                    acc += A[k, r, i] * lam[r, j]
                new[i, j] = acc
        lam[:, :] = new
    return Gv, Gt, lam


@nb.njit(cache=True)
def _penalty(V, tf, h, B):
    """The integrand of Eq. (31) per interval, L_k = 1 + B sum_i (v_ki^2 - 1)^2, and
    dJ/dv = tf h 4 B v (v^2 - 1) (N * m,). The sums are numpy's (the first term plus the
    rest), so the values are those of the array expressions they replace."""
    N, m = V.shape
    L = np.empty(N)
    g = np.empty(N * m)
    c = tf * h * 4.0 * B
    for k in range(N):
        s = 0.0
        for i in range(1, m):
            d = V[k, i] * V[k, i] - 1.0
            s += d * d
        d = V[k, 0] * V[k, 0] - 1.0
        L[k] = 1.0 + B * (d * d + s)
        for i in range(m):
            d = V[k, i] * V[k, i] - 1.0
            g[k * m + i] = c * V[k, i] * d
    return L, g


@nb.njit(cache=True)
def _trust_factor(step, tfz, nv, radius, dv_max, dtf_max, dp_max):
    """See :meth:`sto.core.seed._Discrete.trust` (the largest ratio of a step to its trust
    region)."""
    sv = 0.0
    for i in range(nv):
        sv = max(sv, abs(step[i]))
    sp = 0.0
    for i in range(nv + 1, step.shape[0]):
        sp = max(sp, abs(step[i]))
    r = max(1.0, sv / dv_max / radius)
    r = max(r, abs(step[nv]) / (dtf_max * tfz) / radius)
    r = max(r, sp / dp_max / radius)
    return 1.0 / r


@nb.njit(cache=True)
def _qp_primal(G, g, winv, dlo, dhi, mu, dz, F):
    nz = g.shape[0]
    q = mu.shape[0]
    for i in range(nz):
        acc = g[i]
        for j in range(q):
            acc += G[j, i] * mu[j]
        raw = -winv[i] * acc
        F[i] = dlo[i] < raw < dhi[i]
        dz[i] = min(max(raw, dlo[i]), dhi[i])


@nb.njit(cache=True)
def _qp_dualval(G, psi, g, winv, mu, dz, lam, r):
    """Dual function at mu (with its primal dz); r <- Psi_z dz + Psi - lam mu (its gradient)."""
    nz = g.shape[0]
    q = mu.shape[0]
    val = 0.0
    for i in range(nz):
        val += g[i] * dz[i] + 0.5 * dz[i] * dz[i] / winv[i]
    for j in range(q):
        acc = psi[j]
        for i in range(nz):
            acc += G[j, i] * dz[i]
        val += mu[j] * acc - 0.5 * lam * mu[j] * mu[j]
        r[j] = acc - lam * mu[j]
    return val


@nb.njit(cache=True)
def _qp_dual(G, psi, g, winv, dlo, dhi, mu, lam):
    """Newton ascent on the dual of the QP of :func:`sto.core.seed._qp_step` (see there)."""
    nz = g.shape[0]
    q = psi.shape[0]
    dz = np.empty(nz)
    F = np.empty(nz, dtype=np.bool_)
    _qp_primal(G, g, winv, dlo, dhi, mu, dz, F)
    if q == 0:
        return dz, mu, F
    r = np.empty(q)
    Dv = _qp_dualval(G, psi, g, winv, mu, dz, lam, r)
    dz1 = np.empty(nz)
    F1 = np.empty(nz, dtype=np.bool_)
    r1 = np.empty(q)
    mu1 = np.empty(q)
    Q = np.empty((q, q))
    scale = 1.0
    for j in range(q):
        scale = max(scale, abs(psi[j]))
    for _ in range(60):
        rmax = 0.0
        for j in range(q):
            rmax = max(rmax, abs(r[j]))
        if rmax <= 1e-13 * scale:
            break
        for a in range(q):
            for b in range(q):
                acc = 0.0
                for i in range(nz):
                    if F[i]:
                        acc += G[a, i] * winv[i] * G[b, i]
                Q[a, b] = acc
            Q[a, a] += lam
        dmu = np.linalg.lstsq(Q, r)[0]
        t = 1.0
        ok = False
        for _ in range(30):
            for j in range(q):
                mu1[j] = mu[j] + t * dmu[j]
            _qp_primal(G, g, winv, dlo, dhi, mu1, dz1, F1)
            D1 = _qp_dualval(G, psi, g, winv, mu1, dz1, lam, r1)
            if D1 >= Dv - 1e-15 * abs(Dv):
                ok = True
                break
            t *= 0.5
        if not ok:
            break
        same = t == 1.0
        if same:
            for i in range(nz):
                if F1[i] != F[i]:
                    same = False
                    break
        mu[:] = mu1
        dz[:] = dz1
        F[:] = F1
        r[:] = r1
        Dv = D1
        if same:
            break  # the free set did not change: the Newton step was exact
    return dz, mu, F
