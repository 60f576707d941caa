"""Exact first and second derivatives of the discrete switch-time map, and the SSC.

The solver's map z -> Psi(z) (:func:`sto.core.simulate.evaluate`) is a composition of
classical RK4 steps x_{j+1} = S(x_j, h_j; u_j) on the step nodes of
:func:`sto.core.system.substeps`: arc boundaries (the switch times, Eq. 6) and the nodes
m tf / N of the uniform grid. Every step length h_j is an affine function of z (a
switch time, tf, or a grid node m tf / N), so with the grid count N fixed the map is
smooth and its derivatives follow by the chain rule through the steps:

    D_{j+1} = S_x D_j + S_h dh_j / dz                         (Eq. 23 for the discrete map)
    lambda_j = S_x^T lambda_{j+1},  lambda_N = Psi_x^T nu      (Eqs 10 and 15, discrete)
    d^2 L / dz^2 = sum_j W_j^T [lambda_{j+1}^T S_ww] W_j + terminal and initial terms

with L = tf + nu^T Psi the Lagrangian of the switch-time problem (Eq. 27), D_j = dx_j/dz,
W_j = d(x_j, h_j)/dz and S_ww the second derivative of one RK4 step in (x, h). The step
derivatives S_x, S_h, S_ww come from CasADi's automatic differentiation of the RK4 step of
the system's symbolic right-hand side (:meth:`BangBangSystem.rhs_symbolic`), so they are
exact for the discrete map (no finite differences, no hand-typed second derivatives);
:mod:`sto.core.codegen` compiles them, and the terminal Hessian, to C.

:func:`ssc` checks the second-order sufficient conditions of the induced optimization
problem (Agrachev, Stefani & Zezza 2002; Maurer & Osmolovskii 2004): the Hessian of L
restricted to the tangent space {dz : A dz = 0} of the terminal conditions is positive
definite, at distinct (non-coalescing) switches. Together with the first-order
conditions and the strict bang-bang property of the switching functions this makes the
bang-bang extremal a strict (strong) local minimum.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from sto.core import kernels, linalg
from sto.core.codegen import _steps, _terminal_function
from sto.core.constants import MERGE_TOL
from sto.core.linalg import lstsq
from sto.core.problem import Problem
from sto.core.simulate import Structure, recall_nodes, schedule
from sto.core.status import Verdict

__all__ = ["SecondOrder", "SSC", "derivatives", "ssc", "attach_ssc", "SSC_TOL"]

SSC_TOL = 1e-7  # smallest reduced eigenvalue counted as positive, relative to max |eig|


# -- recursions through the steps (compiled: a few hundred small products) -------------
def _forward_w(D0, Sw, dh):
    """D_{j+1} = S_x D_j + S_h dh_j through the steps: (W, D_M), W_j = d(x_j, h_j)/dz
    (M, n + 1, nz) (:func:`sto.core.kernels.core_numba.forward_w`, or its C twin)."""
    return kernels.core().forward_w(D0, Sw, dh)


def _backward_w(lamN, Sw):
    """lambda_j = S_x^T lambda_{j+1}: (M + 1, n) adjoints of the step nodes
    (:func:`sto.core.kernels.core_numba.backward_w`, or its C twin)."""
    return kernels.core().backward_w(lamN, Sw)


@dataclass
class SecondOrder:
    """Exact derivatives of the discrete map at one z (all times in time units).

    ``psi`` (q,), ``A`` (q, nz) dPsi/dz, ``nu`` (q,) the multipliers used, ``grad``
    (nz,) dL/dz and ``hess`` (nz, nz) d^2 L/dz^2 of L = tf + nu^T Psi, ``dxf`` (n, nz)
    dx(tf)/dz, ``n_steps`` the number of RK4 steps M; on the M + 1 step nodes:
    ``nodes`` their times, ``states`` x_j, ``adjoints`` lambda_j (the costates of the
    discrete map for this nu, Eq. 10 discrete) and ``node_arc`` the arc of the step
    ending there (node 0: arc 0).

    The Hessian is summed over the steps when first asked for (``hessian``: the array,
    or the function that sums it): an iterate where Newton-KKT stops to insert a switch
    pair, or where the KKT residual alone is wanted, never needs it; ``gram`` (q, q) is
    A A^T, formed when first asked for (Newton-KKT's step and its restorations share it).
    """

    z: np.ndarray
    psi: np.ndarray
    A: np.ndarray
    nu: np.ndarray
    grad: np.ndarray
    hessian: np.ndarray | Callable[[], np.ndarray]
    dxf: np.ndarray
    n_steps: int
    nodes: np.ndarray | None = None
    states: np.ndarray | None = None
    adjoints: np.ndarray | None = None
    node_arc: np.ndarray | None = None
    _gram: np.ndarray | None = field(default=None, repr=False)

    @property
    def gram(self) -> np.ndarray:
        """A A^T (q, q)."""
        if self._gram is None:
            self._gram = self.A @ self.A.T
        return self._gram

    @property
    def hess(self) -> np.ndarray:
        """d^2 L/dz^2 (nz, nz)."""
        if callable(self.hessian):
            self.hessian = self.hessian()
        return self.hessian


def _node_derivatives(sched, T, arc, tf: float, nz: int):
    """dh_j/dz (M, nz) of the step lengths: each node is a switch time, tf or m tf / N."""
    K = len(sched.times) - 1
    # dtimes[k]: d(arc boundary k)/dz as the index of the z entry it equals (-1: none,
    # t = 0); boundary K is tf, the last entry
    dtimes = np.full(K + 1, -1, dtype=np.int64)
    dtimes[K] = nz - 1
    dtimes[1:K] = sched.event_z
    return kernels.core().node_derivatives_kernel(dtimes, sched.times, T, arc, tf, nz)


def _trajectory(problem: Problem, structure: Structure, z: np.ndarray, n_grid: int):
    """(schedule, p0, tf, x0, dx0/dp0, U, step nodes T, states X, arc of each) at z: those
    :func:`sto.core.simulate.evaluate` kept from its last Psi at this z, else integrated."""
    traj = recall_nodes(problem, structure, z, n_grid)
    if traj is not None:
        return traj
    system = problem.system
    sched = schedule(structure, z)
    _, p0, tf = structure.split(z)
    x0, dx0 = problem.initial_state(p0)
    U = sched.signs * system.bounds
    return (sched, p0, tf, x0, dx0, U, *system.nodes_arcs(x0, sched.times, U, tf / n_grid))


def derivatives(
    problem: Problem,
    structure: Structure,
    z: np.ndarray,
    n_grid: int,
    nu: np.ndarray | None = None,
) -> SecondOrder:
    """Exact Jacobian of Psi and Hessian of L = tf + nu^T Psi for the discrete map.

    Parameters
    ----------
    problem, structure : the switch-time problem (:mod:`sto.core.simulate`).
    z : (nz,) switch times, free initial states, tf.
    n_grid : number N of grid steps over [0, tf] (held fixed, as in the solve).
    nu : (q,) multipliers of Psi; default the least-squares solution of
        e_tf + A^T nu = 0 (Eq. 27).

    Returns
    -------
    SecondOrder
    """
    system = problem.system
    z = np.asarray(z, float)
    nz, n, k1 = structure.nz, system.n, structure.k1
    nsw = structure.n_switch
    sched, p0, tf, x0, dx0, U, T, X, arc = _trajectory(problem, structure, z, n_grid)
    M = len(T) - 1
    dh = _node_derivatives(sched, T, arc, tf, nz)
    steps = _steps(system)
    Xs = np.ascontiguousarray(X[:-1])
    Us = np.ascontiguousarray(U[arc[1:]], dtype=float)
    Hs = T[1:] - T[:-1]  # np.diff(T), without its dispatch
    Sw = steps.jacobians(Xs, Us, Hs)  # [j, a, i] = dS_i / dw_a
    D0 = np.zeros((n, nz))
    D0[:, nsw : nsw + k1] = dx0
    W, DM = _forward_w(D0, Sw, dh)  # W_j = d(x_j, h_j)/dz, D_M = dx_M/dz
    dp = np.zeros((k1, nz))
    dp[:, nsw : nsw + k1] = np.eye(k1)
    term, _ = _terminal_function(problem)
    psi, Px, Pp = problem.terminal(X[-1], p0)  # Eq. (8)
    A = Px @ DM + Pp @ dp
    e = np.zeros(nz)
    e[-1] = 1.0
    if nu is None:
        nu = lstsq(A.T, -e)
    nu = np.asarray(nu, float)
    lam = _backward_w(np.ascontiguousarray(Px.T @ nu), Sw)

    def hessian():
        Hv, H0 = term(X[-1], p0, nu, lam[0])
        Hw = steps.hessians(Xs, Us, Hs, np.ascontiguousarray(lam[1:]))  # lam_{j+1}^T S_ww
        HW = np.matmul(Hw, W)  # (M, n + 1, nz)
        hess = W.reshape(-1, nz).T @ HW.reshape(-1, nz)  # sum_j W_j^T Hw_j W_j
        V = np.concatenate([DM, dp])
        hess += V.T @ Hv @ V
        if k1:
            hess += dp.T @ H0 @ dp
        return 0.5 * (hess + hess.T)

    return SecondOrder(z, psi, A, nu, e + A.T @ nu, hessian, DM, M, T, X, lam, arc)


@dataclass
class SSC:
    """Second-order sufficient conditions of the switch-time problem at one z.

    ``min_eigenvalue``: smallest eigenvalue of Z^T (d^2 L/dz^2) Z, Z an orthonormal basis
    of the tangent space {A dz = 0} (dimension ``tangent_dim``), in units of 1/time;
    ``verdict``: "holds", "fails" (an eigenvalue <= -tol: a direction of negative
    curvature, a saddle or maximum of the switch-time problem) or "undecided" (with the
    ``reason``); ``kkt_residual``: |dL/dz| with the exact derivatives.
    """

    min_eigenvalue: float
    max_eigenvalue: float
    tangent_dim: int
    verdict: Verdict
    reason: str
    kkt_residual: float
    min_switch_gap: float

    @property
    def holds(self) -> bool:
        """True when the second-order sufficient conditions hold."""
        return self.verdict == Verdict.HOLDS

    def to_dict(self) -> dict:
        """The verdict and its numbers as a JSON-ready dict."""
        return dict(asdict(self), verdict=str(self.verdict))


def reduced_hessian(A: np.ndarray, hess: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hessian restricted to the kernel of the constraint Jacobian.

    Parameters
    ----------
    A : (q, nz) dPsi/dz.
    hess : (nz, nz) Hessian of the Lagrangian.

    Returns
    -------
    Z : (nz, nz - rank A) orthonormal basis of {A dz = 0} (QR of A^T; SVD if A is
        rank-deficient).
    R : (nz - rank A, nz - rank A) Z^T hess Z.
    """
    nz = hess.shape[0]
    if not A.size:
        return np.eye(nz), hess
    Q, d = linalg.qr_complete_diagonal(A.T)
    d = np.abs(d)
    rank = int(np.count_nonzero(d > 1e-12 * max(float(d.max()), 1e-300)))  # d: not empty
    if rank < min(A.shape):  # rank-deficient Jacobian: the SVD decides the kernel
        from scipy.linalg import null_space  # rare: not imported by every solve (~0.3 s)

        Z = null_space(A)
    else:
        Z = Q[:, rank:]
    return Z, Z.T @ hess @ Z


def ssc(
    problem: Problem,
    structure: Structure,
    z: np.ndarray,
    n_grid: int,
    tol: float = SSC_TOL,
    second: SecondOrder | None = None,
) -> SSC:
    """Check the SSC of the induced optimization problem (Maurer-Osmolovskii form).

    The Hessian of L = tf + nu^T Psi (exact for the discrete map, :func:`derivatives`) is
    restricted to the tangent space of the terminal conditions; positive definite there,
    with distinct switches, is "holds". An eigenvalue below -tol max|eig| is "fails";
    between the two, or at coalescing switches, "undecided".

    Parameters
    ----------
    problem, structure : the switch-time problem.
    z : (nz,) switch times, free initial states, tf (time units).
    n_grid : number N of RK4 grid steps over [0, tf].
    tol : relative tolerance of the eigenvalue test (:data:`SSC_TOL`).
    second : the :class:`SecondOrder` at ``z`` if already computed (Newton-KKT's last).

    Returns
    -------
    SSC
        Verdict, reason, smallest and largest reduced eigenvalue (1/time), tangent
        dimension nz - q, the KKT residual and the smallest gap between switches.
    """
    so = second if second is not None else derivatives(problem, structure, z, n_grid)
    gaps = [np.diff(s) for s in structure.split(np.asarray(z, float))[0] if len(s) > 1]
    gap = float(min((float(g.min()) for g in gaps), default=np.inf))
    _, R = reduced_hessian(so.A, so.hess)
    eig = linalg.eigvalsh(R) if R.size else np.array([np.inf])
    lo, hi = float(eig[0]), float(eig[-1])
    scale = max(float(np.abs(eig).max()) if R.size else 1.0, 1e-300)
    kkt = float(np.abs(so.grad).max())
    if not R.size:
        verdict, reason = Verdict.HOLDS, "tangent space is {0}: isolated feasible point"
    elif lo > tol * scale:
        verdict, reason = Verdict.HOLDS, "reduced Hessian positive definite"
    elif lo < -tol * scale:
        verdict, reason = Verdict.FAILS, "reduced Hessian has a negative eigenvalue"
    else:
        verdict, reason = Verdict.UNDECIDED, "smallest reduced eigenvalue within tolerance of 0"
    if gap <= MERGE_TOL and verdict == Verdict.HOLDS:
        verdict, reason = Verdict.UNDECIDED, f"switches coalesce (gap {gap:.1e})"
    return SSC(lo, hi, int(R.shape[0]), verdict, reason, kkt, gap)


STRICT_SLOPE = 1e-3  # |dH_ui/dt| tf / max|H_ui| at a switch below this: not strict bang-bang


def switching_slopes(structure: Structure, z: np.ndarray, hist: dict) -> float | None:
    """min over switches of |dH_ui/dt| tf / max|H_ui| (dimensionless), from the backward
    costates of the certificate (``hist`` of :func:`sto.core.pontryagin.certify`).

    A simple switch of a strict bang-bang control has H_ui crossing zero with a nonzero
    slope (Maurer & Osmolovskii); None without switches.
    """
    T, Hu = hist["t"], hist["H_u"]
    tf = float(z[-1])
    out = None
    for i, s in enumerate(structure.split(np.asarray(z, float))[0]):
        scale = max(float(np.abs(Hu[:, i]).max()), 1e-300)
        for ts in s:
            k = min(max(int(np.searchsorted(T, ts)), 1), len(T) - 2)  # np.clip's, cheaper
            slope = abs(Hu[k + 1, i] - Hu[k - 1, i]) / max(T[k + 1] - T[k - 1], 1e-300)
            v = slope * tf / scale
            out = v if out is None else min(out, v)
    return out


def attach_ssc(problem: Problem, structure: Structure, ev, cert, hist, second=None) -> None:
    """Fill the second-order fields of ``cert`` (a :class:`sto.core.pontryagin.Certificate`)
    in place: ``ssc``, ``ssc_reason``, ``ssc_min_eigenvalue`` (1/time),
    ``ssc_tangent_dim``, ``switching_slope_min``.

    ``ev`` is the :class:`sto.core.simulate.Evaluation` of the solution, ``hist`` the
    histories of :func:`sto.core.pontryagin.certify`, ``second`` an already computed
    :class:`SecondOrder` at ``ev.z`` (or None).

    The SSC verdict of :func:`ssc` ("holds" / "fails" / "undecided") is downgraded to
    "undecided" where a switching function has (numerically) zero slope at a switch
    (the strict bang-bang property fails) or the system or problem has no symbolic form.
    """
    cert.switching_slope_min = switching_slopes(structure, ev.z, hist)
    try:
        res = ssc(problem, structure, ev.z, ev.extra["n_grid"], second=second)
    except NotImplementedError as exc:
        cert.ssc, cert.ssc_reason = Verdict.UNDECIDED, f"no second derivatives: {exc}"
        return
    cert.ssc, cert.ssc_reason = res.verdict, res.reason
    cert.ssc_min_eigenvalue = res.min_eigenvalue if res.tangent_dim else None
    cert.ssc_tangent_dim = res.tangent_dim
    slope = cert.switching_slope_min
    if res.verdict == Verdict.HOLDS and slope is not None and slope < STRICT_SLOPE:
        cert.ssc = Verdict.UNDECIDED
        cert.ssc_reason = (
            f"reduced Hessian positive definite, but a switching function has slope "
            f"{slope:.1e} at a switch (not strict bang-bang)"
        )
