"""Pontryagin's conditions, Eqs (10)-(21), checked on a switch-time solution.

Given a converged z, the multipliers nu of the terminal conditions come from the
stationarity of dJ^1 (Eq. 27) in the least-squares sense; the costates are then
integrated *backward* from Lambda(tf) = Psi_x^T nu (Eq. 15, phi = tf has no x part), and
every condition is evaluated on them:

- terminal residual |Psi|,
- switching functions H_ui = Lambda^T f_ui and the bang-bang law u_i = -bound_i sign(H_ui)
  (Eq. 21) away from the switches,
- H = 1 + Lambda^T f, the Hamiltonian with the time state of Eq. (9), which must vanish
  along the whole trajectory (Eqs 17 and 20),
- the transversality of the free initial states (Eq. 16),
- H_ui = 0 at every switch time (the switch-time gradient of Eq. 27),
- intervals where |H_ui| stays near zero: candidates for singular arcs.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from sto.core import kernels
from sto.core.linalg import lstsq
from sto.core.problem import Problem
from sto.core.simulate import Evaluation, Structure
from sto.core.status import Verdict

__all__ = [
    "Certificate",
    "Tolerances",
    "certify",
    "costates",
    "multipliers",
    "switching_conditions",
    "GRID_CHECKS",
]

#: the checks that compare a minimum of the discrete problem (RK4 on n_grid steps) with the
#: continuous conditions on its costate: |H| (Eqs 17, 20), the transversality (Eq. 16) and
#: H_ui(t_ij) = 0 (Eq. 27). A discrete minimum meets them only to the RK4 error, O(h^4) in
#: the step h; the terminal residual (exact on the discrete map) and the signs of Eq. (21)
#: do not shrink with h (sto.core.optimize refines the grid where only these fail)
GRID_CHECKS = ("hamiltonian", "transversality", "switch_gradient")


@dataclass(frozen=True)
class Tolerances:
    """Pass marks of the certificate (nondimensional units)."""

    terminal: float = 1e-8  # max |Psi|
    switching: float = 1e-3  # max violation of Eq. (21), relative to max |H_ui|
    hamiltonian: float = 1e-5  # max |H| along the trajectory, Eq. (20)
    transversality: float = 1e-6  # Eq. (16), and H_ui at the switch times
    singular: float = 2e-2  # |H_ui| below this fraction of max |H_ui| counts as near zero
    singular_min_length: float = 0.05  # shortest singular candidate, fraction of tf


@dataclass
class Certificate:
    """Optimality evidence of one solution; ``passed`` only if every check passes."""

    terminal_residual: float
    switching_violation: float
    hamiltonian_spread: float
    hamiltonian_max_abs: float
    transversality_residual: float
    switch_gradient: float
    singular_arcs: list = field(default_factory=list)  # [(control, t_start, t_end)]
    singular_violation: float = 0.0  # Eq. (21) violation inside the singular candidates
    # the bang-bang switches only approximate a singular arc: Eq. (21) is violated (by
    # more than the switching tolerance) inside a singular candidate
    singular_approximated: bool = False
    nu: list = field(default_factory=list)
    failed: list = field(default_factory=list)
    # second order (sto.core.second_order): the SSC verdict, why, the smallest eigenvalue
    # of the reduced Hessian of the Lagrangian (1/time) and the dimension of the tangent
    # space it is restricted to
    ssc: Verdict = Verdict.UNDECIDED
    ssc_reason: str = "not checked"
    ssc_min_eigenvalue: float | None = None
    ssc_tangent_dim: int | None = None
    # strict bang-bang property: min over switches of |dH_ui/dt| tf / max|H_ui|
    switching_slope_min: float | None = None

    @property
    def passed(self) -> bool:
        """True when every check passed (``failed`` is empty)."""
        return not self.failed

    def to_dict(self) -> dict:
        """The certificate as a JSON-ready dict (the ``certificate`` field of a record)."""
        d = asdict(self)
        d["ssc"] = str(self.ssc)  # the word (sto.core.status)
        d["passed"] = self.passed
        return d


def multipliers(ev: Evaluation) -> tuple[np.ndarray, np.ndarray]:
    """nu minimising |e_tf + A^T nu|: the KKT residual of min tf s.t. Psi = 0 (Eq. 27)."""
    g = np.zeros(ev.A.shape[1])
    g[-1] = 1.0
    nu = lstsq(ev.A.T, -g)
    return nu, g + ev.A.T @ nu


def costates(problem: Problem, ev: Evaluation, nu: np.ndarray):
    """Backward costate integration (Eq. 10) from Lambda(tf) = Psi_x^T nu (Eq. 15).

    Returns node times (M,), states (M, n), costates (M, n) and the arc index (M,) of
    each node (the arc that ends there; node 0 belongs to arc 0).
    """
    system = problem.system
    _, Px, _ = problem.terminal(ev.xf, ev.p0)
    lamf = Px.T @ nu
    U = ev.sched.signs * system.bounds
    hgrid = ev.tf / ev.extra["n_grid"]
    T, X, L = system.costate_arcs(ev.xf, lamf, ev.sched.times, U, hgrid)
    arc = np.clip(np.searchsorted(ev.sched.times, T, side="left") - 1, 0, len(U) - 1)
    return T, X, L, arc


def switching_functions(problem: Problem, X: np.ndarray, L: np.ndarray, U) -> np.ndarray:
    """H_ui = Lambda^T df/du_i at every node, shape (M, m)."""
    return np.einsum("kn,knm->km", L, problem.system.jac_u_many(X, U))


def hamiltonian(problem: Problem, X, L, U) -> np.ndarray:
    """H = 1 + Lambda^T f(x, u) (Eq. 11 with the time state of Eq. 9)."""
    return 1.0 + np.einsum("kn,kn->k", L, problem.system.rhs_many(X, U))


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [i0, i1] of consecutive True entries (in order)."""
    edges = np.diff(np.concatenate(([0], np.asarray(mask, dtype=np.int8), [0])))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(int(i0), int(i1)) for i0, i1 in zip(starts, ends, strict=True)]


def switching_conditions(
    control_names, switches, tf: float, n_grid: int, T, Hu, signs, tol: Tolerances
) -> tuple[list, float, float]:
    """Eq. (21) and the singular candidates from switching functions on nodes.

    ``switches``: each control's switch times; ``T`` (M,) node times, ``Hu`` (M, m) the
    switching functions there, ``signs`` (M, m) the signs of the controls. Returns the
    singular candidates [(control, t_start, t_end)] (|H_ui| below ``tol.singular`` of its
    maximum for at least ``tol.singular_min_length`` tf), the largest violation of
    Eq. (21) away from the switches and outside the candidates, and the largest inside
    them (both relative to max |H_ui|). The loops run compiled
    (:func:`sto.core.kernels.core_numba.switching_kernel` and its C twin), the same
    comparisons and products as :func:`_switching_conditions_numpy`, the reference they
    are tested against bit for bit.
    """
    T = np.ascontiguousarray(T, dtype=float)
    Hu = np.ascontiguousarray(Hu, dtype=float)
    signs = np.ascontiguousarray(signs, dtype=float)
    scale = np.array([max(np.max(np.abs(Hu[:, i])), 1e-300) for i in range(Hu.shape[1])])
    sw_t = np.array([t for s in switches for t in s], dtype=float)
    sw_c = np.array([i for i, s in enumerate(switches) for _ in s], dtype=np.int64)
    cand, nc, viol, sing_viol = kernels.core().switching_kernel(
        T, Hu, signs, scale, sw_t, sw_c, tf, 2.0 * tf / n_grid, tol.singular,
        tol.singular_min_length * tf,
    )  # fmt: skip
    singular = [
        (control_names[int(cand[k, 0])], float(cand[k, 1]), float(cand[k, 2])) for k in range(nc)
    ]
    return singular, float(viol), float(sing_viol)


def _switching_conditions_numpy(
    control_names, switches, tf: float, n_grid: int, T, Hu, signs, tol: Tolerances
) -> tuple[list, float, float]:
    """The NumPy reference of :func:`switching_conditions` (the tests compare them)."""
    singular = []
    for i, name in enumerate(control_names):
        scale = max(np.max(np.abs(Hu[:, i])), 1e-300)
        for i0, i1 in runs(np.abs(Hu[:, i]) < tol.singular * scale):
            if T[i1] - T[i0] >= tol.singular_min_length * tf:
                singular.append((name, float(T[i0]), float(T[i1])))

    # Eq. (21) away from the switches of each control, sign(u_i) H_ui <= 0. Inside the
    # singular candidates, where |H_ui| ~ 0, the violation is reported separately
    # (singular_violation); above the switching tolerance the solution is a bang-bang
    # approximation of a singular arc, and its status says so (sto.core.status).
    margin = 2.0 * tf / n_grid
    viol = sing_viol = 0.0
    for i, name in enumerate(control_names):
        scale = max(np.max(np.abs(Hu[:, i])), 1e-300)
        far = np.ones(len(T), bool)
        for ts in switches[i]:
            far &= np.abs(T - ts) > margin
        in_sing = np.zeros(len(T), bool)
        for c, t0, t1 in singular:
            if c == name:
                in_sing |= (T >= t0) & (T <= t1)
        v = np.maximum(signs[:, i] * Hu[:, i], 0.0) / scale
        if np.any(far & ~in_sing):
            viol = max(viol, float(np.max(v[far & ~in_sing])))
        if np.any(far & in_sing):
            sing_viol = max(sing_viol, float(np.max(v[far & in_sing])))
    return singular, viol, sing_viol


def certify(
    problem: Problem, structure: Structure, ev: Evaluation, tol: Tolerances = Tolerances()
) -> tuple[Certificate, dict]:
    """Evaluate every optimality condition on the solution of ``ev``.

    Returns the certificate and the time histories it was computed on (``t``, ``x``,
    ``lam``, ``u``, ``H_u``, ``H``), which the plots reuse.
    """
    system = problem.system
    nu, _ = multipliers(ev)
    T, X, L, arc = costates(problem, ev, nu)
    signs = ev.sched.signs[arc]
    Uk = signs * system.bounds
    Hu = switching_functions(problem, X, L, Uk)
    H = hamiltonian(problem, X, L, Uk)

    switches, p0, tf = structure.split(ev.z)
    singular, viol, sing_viol = switching_conditions(
        system.control_names, switches, tf, ev.extra["n_grid"], T, Hu, signs, tol
    )

    # H_ui at the switch times: the switch-time gradient, Eq. (27), = 0 at an optimum.
    sw_grad = 0.0
    for i in range(system.m):
        for ts in switches[i]:
            sw_grad = max(sw_grad, abs(float(np.interp(ts, T, Hu[:, i]))))

    # Eq. (16): Lambda^(k1)(t0) + nu^T dPsi/dx0^(k1) = 0 (phi = tf has no x0 part).
    x0, dx0 = problem.initial_state(p0)
    _, _, Pp = problem.terminal(ev.xf, p0)
    transv = L[0] @ dx0 + nu @ Pp if problem.k1 else np.zeros(0)
    transv_res = float(np.max(np.abs(transv))) if problem.k1 else 0.0

    cert = Certificate(
        terminal_residual=float(np.max(np.abs(ev.psi))),
        switching_violation=viol,
        hamiltonian_spread=float(np.max(H) - np.min(H)),
        hamiltonian_max_abs=float(np.max(np.abs(H))),
        transversality_residual=transv_res,
        switch_gradient=sw_grad,
        singular_arcs=singular,
        singular_violation=sing_viol,
        singular_approximated=bool(sing_viol > tol.switching),
        nu=[float(v) for v in nu],
    )
    if cert.terminal_residual > tol.terminal:
        cert.failed.append("terminal")
    if cert.switching_violation > tol.switching:
        cert.failed.append("switching")
    if cert.hamiltonian_max_abs > tol.hamiltonian:
        cert.failed.append("hamiltonian")
    if cert.transversality_residual > tol.transversality:
        cert.failed.append("transversality")
    if cert.switch_gradient > tol.transversality:
        cert.failed.append("switch_gradient")
    hist = {"t": T, "x": X, "lam": L, "u": Uk, "H_u": Hu, "H": H, "arc": arc}
    return cert, hist
