"""The methods of Switch Time Optimization on one switch structure, Eqs (22)-(30), and a
second-order method: each drives dJ^1 (Eq. 27) and Psi to zero from a start z (the
switch times t_ij of the bang-bang controls, the free initial states x0^(k1) and the
final time tf, packed as in :mod:`sto.core.simulate`) and says how it ended
(:class:`Outcome`). :mod:`sto.core.optimize` manages the structure around them.

``method="gradient"`` (:func:`gradient_method`)
    The paper's first-order method: simultaneous improvements of all switch times
    (Eq. 30), of x0^(k1) (Eq. 28) and of tf (Eq. 29), with the multipliers nu solved at
    every iteration so that the linearised terminal errors vanish (the step of Eq. 24 with
    the integral replaced by a sum over the dt_ij). Weights W (per control), V and b are
    parameters; the step along the projected gradient is adapted by a merit test.

``method="newton"`` (the default; :func:`newton_kkt_method`)
    Newton's method on the KKT conditions with the exact Hessian of the Lagrangian
    tf + nu^T Psi of the discrete map (:mod:`sto.core.second_order`): null-space steps,
    the reduced Hessian made positive definite where it is not, iterates restored onto
    Psi = 0 after each step, a trust region and backtracking on tf. Where it does not
    converge, SLSQP from the same start (:func:`sto.core.optimize.newton_with_fallback`:
    so it fails only where SLSQP fails).

``method="slsqp"`` (:func:`slsqp_method`)
    Sequential quadratic programming (scipy's SLSQP, a quasi-Newton Hessian) with exact
    first derivatives from :func:`sto.core.simulate.evaluate`, the switch ordering as
    linear inequalities, after damped minimum-norm Newton steps that restore Psi = 0
    (:func:`restore`; the default before the exact Hessian: 4-20x slower on the
    near-singular cases, where BFGS crawls along flat directions).
"""

from __future__ import annotations

import enum
import functools
import warnings
from dataclasses import dataclass

import numpy as np

from sto.core import linalg
from sto.core.constants import MERGE_TOL
from sto.core.linalg import lstsq
from sto.core.problem import Problem
from sto.core.second_order import derivatives, reduced_hessian
from sto.core.simulate import Structure, evaluate
from sto.core.system import BangBangSystem

# the largest entry of a vector, ndarray.max without its Python wrapper (hot loops)
_max = np.maximum.reduce
__all__ = [
    "Outcome",
    "StepResult",
    "ordering_matrix",
    "restore",
    "gradient_method",
    "slsqp_method",
    "newton_kkt_method",
]

ORDERING_PATIENCE = 8  # Newton-KKT gives the ordering to SLSQP after this many cut steps
STALL_ITERATIONS = 100  # gradient method: give up when |Psi| has not halved for this long
# the restoration of a sign pattern's start in the no-sign trial of sto.core.solve gives up
# once |Psi| fell by less than 1% in 5 iterations: the wrong pattern of the double
# integrator crawls at |Psi| ~ 1.0007 for 44 iterations (80% of the solve) before the
# halvings stop it; a start that restores falls by orders of magnitude an iteration
RESTORE_STALL = (5, 0.99)
NEWTON_CURVATURE = 1e-6  # Newton-KKT: smallest |reduced curvature| kept, relative to max
NC_RADIUS = 0.02  # Newton-KKT: step along negative curvature, fraction of tf
KINK_KKT = 1e-6  # Newton-KKT: KKT residual accepted where tf has stopped decreasing
# Newton-KKT asks once, when its KKT residual first falls below PROBE_KKT, whether a
# switch pair is due (:func:`pulse_due`, the test of the certificate on the adjoints of
# the map); the switching functions are then known to ~1e-4 of their scale, ten times
# finer than the switching tolerance (1e-3) that decides the insertion, and the
# iterations that would converge a structure about to change are saved (benchmarks/
# RESULTS.md, "Measurements behind the solver's rules")
PROBE_KKT = 1e-4
INSERT_PSI = 1e-6  # switch pairs are inserted only this close to Psi = 0


class Outcome(enum.Enum):
    """How a method's run ended (branches test these; the value is the log's word)."""

    CONVERGED = "converged"
    PULSE_DUE = "switch pair due"  # Newton-KKT stopped by its probe: insert a pair
    RESTORATION_FAILED = "restoration failed"  # the start not restored onto Psi = 0
    ORDERING_REACHED = "switch ordering reached"  # a pair about to coalesce: SLSQP decides
    LINE_SEARCH_FAILED = "line search failed"
    STEP_BELOW_ROUNDING = "step below rounding"
    ITERATION_LIMIT = "iteration limit"
    STALLED = "terminal conditions not reached (stalled)"
    SINGULAR_JACOBIAN = "singular constraint Jacobian (A W^-1 A^T)"
    COALESCED = "switches coalesced"  # the gradient method: prune and go on
    NO_SECOND_DERIVATIVES = "no second derivatives"  # no symbolic model: no Newton-KKT
    STOPPED = "stopped"  # SLSQP unconverged; its own words are the detail


@dataclass
class StepResult:
    """One run of a method: where it stopped, its counts and its :class:`Outcome`."""

    z: np.ndarray
    iterations: int
    evaluations: int
    outcome: Outcome
    detail: str = ""  # the words beyond the outcome's (SLSQP's message, an exception)
    coalesced: bool = False
    second: object = None  # SecondOrder at the returned z (Newton-KKT only)
    note: str = ""  # e.g. the fallback from Newton-KKT to SLSQP
    inserted: tuple | None = None  # (structure, z, pairs) of a probe that stopped it

    @property
    def message(self) -> str:
        """The outcome in words, as logged."""
        return self.detail or self.outcome.value


# -- ordering constraints: 0 <= t_i1 <= ... <= t_i,st(i) <= tf -----------------------------
def ordering_matrix(structure: Structure) -> np.ndarray:
    """G with G z >= 0 for the ordering of each control's switches within [0, tf]
    (read-only: built once per switch count and number of unknowns)."""
    return _ordering_matrix(tuple(structure.counts), structure.nz)


@functools.lru_cache(maxsize=256)
def _ordering_matrix(counts: tuple, nz: int) -> np.ndarray:
    rows, off = [], 0
    for c in counts:
        for j in range(c):
            r = np.zeros(nz)
            r[off + j] = 1.0
            if j > 0:
                r[off + j - 1] = -1.0
            rows.append(r)
        if c:
            r = np.zeros(nz)
            r[-1] = 1.0
            r[off + c - 1] = -1.0
            rows.append(r)
        off += c
    r = np.zeros(nz)
    r[-1] = 1.0  # tf >= 0
    rows.append(r)
    G = np.array(rows)
    G.flags.writeable = False
    return G


def _weights(problem: Problem, structure: Structure, W, V, b) -> np.ndarray:
    """Diagonal metric of Eqs (28)-(30): W_ii Delta u_i^2 per switch, V, b."""
    bounds = problem.system.bounds
    W = np.broadcast_to(np.asarray(W, float), (len(bounds),))
    w = []
    for i, c in enumerate(structure.counts):
        du = 2.0 * bounds[i]  # Delta u_i of Eq. (26)
        w += [W[i] * du * du] * c
    w += list(np.broadcast_to(np.asarray(V, float), (structure.k1,)))
    w.append(float(b))
    return np.array(w)


def gradient_method(
    problem: Problem,
    structure: Structure,
    z0: np.ndarray,
    n_grid: int,
    W=1.0,
    V=1.0,
    b=1.0,
    maxiter: int = 3000,
    tol_psi: float = 1e-10,
    tol_grad: float = 1e-8,
    rho: float = 10.0,
    memory: int = 5,
) -> StepResult:
    """The paper's first-order STO iteration, Eqs (28)-(30).

    Each iteration takes dz = -W^-1 (g + A^T nu), g = d tf / dz, with nu such that the
    linearised terminal error vanishes, A dz = -Psi (Eq. 24 with the integral replaced by
    the sum over the dt_ij). It is split into the restoration -W^-1 A^T (A W^-1 A^T)^-1 Psi,
    taken whole, and the descent along the projected gradient, scaled by a step alpha.

    Step control (the paper leaves it to the user's choice of W, V and b): alpha is the
    Barzilai-Borwein step of the projected gradient in the W metric, accepted by a
    non-monotone Armijo test on the merit tf + nu^T Psi + rho |Psi|^2 and halved until
    it passes.
    """
    w = _weights(problem, structure, W, V, b)
    winv = 1.0 / w
    G = ordering_matrix(structure)
    g = np.zeros(structure.nz)
    g[-1] = 1.0
    z = np.array(z0, float)
    ev = evaluate(problem, structure, z, n_grid)
    nev = 1
    alpha = 1.0
    merits: list[float] = []
    prev = None  # (z, pg) of the previous accepted iterate
    best_psi, best_it = np.inf, 0
    for it in range(1, maxiter + 1):
        A, psi = ev.A, ev.psi
        npsi = float(np.max(np.abs(psi)))
        if npsi < 0.5 * best_psi:
            best_psi, best_it = npsi, it
        elif it - best_it > STALL_ITERATIONS and npsi > 1e-3:
            return StepResult(z, it, nev, Outcome.STALLED)
        try:
            nu0, rest = _projection(A, psi, g, winv)
        except np.linalg.LinAlgError:
            return StepResult(z, it, nev, Outcome.SINGULAR_JACOBIAN)
        pg = g + A.T @ nu0  # the gradient of dJ^1, Eq. (27), at the projected nu
        if np.max(np.abs(psi)) < tol_psi and np.max(np.sqrt(winv) * np.abs(pg)) < tol_grad:
            return StepResult(z, it, nev, Outcome.CONVERGED)
        if prev is not None:
            s_, y_ = z - prev[0], pg - prev[1]
            sy = s_ @ y_
            alpha = float(np.clip((s_ @ (w * s_)) / sy, 1e-6, 1e6)) if sy > 0 else 2.0 * alpha
        merit0 = z[-1] + nu0 @ psi + rho * psi @ psi
        merits = (merits + [merit0])[-memory:]
        ref = max(merits)
        decrease = alpha * (pg @ (winv * pg)) + rho * psi @ psi
        dz = rest - alpha * winv * pg  # Eqs (28)-(30)
        # stay inside the ordering: go at most half way to a coalescence, so that a pair
        # that really merges shrinks geometrically (then is pruned) instead of being
        # closed by one long, unconverged step
        frac = _fraction_to_boundary(G, z, dz)
        frac = 1.0 if frac >= 1.0 else 0.5 * frac
        lam, z1, ev1, n = _armijo(problem, structure, n_grid, z, dz, frac, nu0, rho, ref, decrease)
        nev += n
        if z1 is None:
            return StepResult(z, it, nev, Outcome.LINE_SEARCH_FAILED)
        alpha *= lam / frac if frac > 0 else 1.0
        prev = (z, pg)
        z, ev = z1, ev1
        if np.min(G @ z, initial=np.inf) < MERGE_TOL:
            return StepResult(z, it, nev, Outcome.COALESCED, coalesced=True)
    return StepResult(z, maxiter, nev, Outcome.ITERATION_LIMIT)


def _projection(A: np.ndarray, psi: np.ndarray, g: np.ndarray, winv: np.ndarray):
    """nu of the projected gradient g + A^T nu (Eq. 27) and the restoration step
    -W^-1 A^T (A W^-1 A^T)^-1 Psi, in the metric W = diag(1 / winv); raises
    ``LinAlgError`` where A W^-1 A^T is singular."""
    AW = A * winv
    M = AW @ A.T
    nu0 = -linalg.solve(M, AW @ g)
    rest = -winv * (A.T @ linalg.solve(M, psi))
    return nu0, rest


def _armijo(problem, structure, n_grid, z, dz, lam, nu0, rho, ref, decrease):
    """The non-monotone Armijo search of :func:`gradient_method` along ``dz`` from the
    step ``lam``, halved up to 40 times: (step, z1, evaluation, evaluations made), z1 and
    the evaluation None where no step passed."""
    for n in range(1, 41):
        z1 = z + lam * dz
        ev1 = evaluate(problem, structure, z1, n_grid)
        merit1 = z1[-1] + nu0 @ ev1.psi + rho * ev1.psi @ ev1.psi
        if merit1 <= ref - 1e-4 * lam * decrease + 1e-13:
            return lam, z1, ev1, n
        lam *= 0.5
    return lam, None, None, 40


def _fraction_to_boundary(G: np.ndarray, z: np.ndarray, dz: np.ndarray) -> float:
    """Largest step fraction <= 1 that keeps G (z + frac dz) >= 0 (switches ordered)."""
    Gz, Gd = G @ z, G @ dz
    hit = (Gd < 0) & (Gz + Gd < 0)
    return max(float((-Gz[hit] / Gd[hit]).min()), 0.0) if hit.any() else 1.0


def _states_alone(system) -> bool:
    """Psi without its Jacobian is cheaper for ``system``: it integrates its states alone
    (an override of :meth:`sto.core.system.BangBangSystem.states_arcs`, such as the arm's
    compiled kernel; the default integrates the transition matrices too)."""
    return type(system).states_arcs is not BangBangSystem.states_arcs


def restore(
    problem: Problem,
    structure: Structure,
    z0: np.ndarray,
    n_grid: int,
    tol: float = 1e-6,
    maxiter: int = 50,
    max_step: float = 0.25,
    max_halvings: int = 12,
    stall: tuple[int, float] | None = None,
):
    """Damped minimum-norm Newton steps on Psi(z) = 0 (the restoration part of Eq. 24).

    Brings a poor guess near the constraint surface before the SQP iteration, whose
    quasi-Newton model is only trusted near it. Steps are limited to ``max_step`` tf and
    halved, at most ``max_halvings`` times (a step of 2^-12 of the Newton step that
    still does not lower |Psi| means the start is stuck), until |Psi| decreases.

    A halved trial needs Psi alone: where the system integrates its states alone
    (:func:`_states_alone`; the same states by the same operations) it is evaluated
    without the transition matrices, and the Jacobian only where it is accepted and not
    yet on Psi = 0. The full step, usually accepted near a solution (a warm start), is
    evaluated with its Jacobian (most trials of a poor start are refused: benchmarks/
    RESULTS.md, "Measurements behind the solver's rules"). ``evaluations`` counts trial
    points, each once. Returns (z, iterations, evaluations, the Evaluation at z), its Jacobian
    None where z was a halved trial.

    ``stall = (k, ratio)``: also stop (not restored) once |Psi| is above ``ratio`` times
    its value k iterations before: a start that crawls along a valley of |Psi| > 0 (a
    sign pattern that cannot meet Psi = 0 with its switch counts) is given up after k
    slow iterations instead of ``maxiter`` (:data:`RESTORE_STALL`, the no-sign trial of
    :func:`sto.core.solve.solve`).
    """
    G = ordering_matrix(structure)
    z = np.array(z0, float)
    halved_jac = not _states_alone(problem.system)
    ev = evaluate(problem, structure, z, n_grid)
    nev = 1
    norms = []
    for it in range(maxiter):
        r0 = linalg.norm(ev.psi)
        if r0 < tol:
            return z, it, nev, ev
        norms.append(r0)
        if stall is not None and it >= stall[0] and r0 > stall[1] * norms[it - stall[0]]:
            return z, it, nev, ev
        if ev.A is None:  # the accepted point's Jacobian (same z, same psi)
            ev = evaluate(problem, structure, z, n_grid)
        dz = -lstsq(ev.A, ev.psi)
        size = _max(np.abs(dz)) / (max_step * z[-1])
        lam = min(1.0, 1.0 / size if size > 0 else 1.0, _fraction_to_boundary(G, z, dz))
        for halving in range(max_halvings):
            ev1 = evaluate(
                problem, structure, z + lam * dz, n_grid, jacobian=not halving or halved_jac
            )
            nev += 1
            if linalg.norm(ev1.psi) < (1.0 - 1e-4 * lam) * r0:
                break
            lam *= 0.5
        else:
            return z, it, nev, ev
        z, ev = z + lam * dz, ev1
    return z, maxiter, nev, ev


def slsqp_method(
    problem: Problem,
    structure: Structure,
    z0: np.ndarray,
    n_grid: int,
    maxiter: int = 150,
    tol: float = 1e-13,
    restored: tuple | None = None,
) -> StepResult:
    """SQP (SLSQP) on min tf s.t. Psi(z) = 0, G z >= 0, with exact Jacobians.

    ``restored``: the result (z, iterations, evaluations, evaluation) of :func:`restore`
    from ``z0``, if already computed (:func:`sto.core.optimize.newton_with_fallback` shares it with
    Newton-KKT)."""
    # the last point evaluated: SLSQP asks for Psi at every line-search trial and for its
    # Jacobian only at the accepted ones, so Psi is integrated alone first (the same
    # states by the same operations) and the Jacobian on demand; a point counts as one
    # evaluation
    cache: dict = {}
    alone = _states_alone(problem.system)

    def ev(z, jacobian=True):
        jacobian = jacobian or not alone
        key = z.tobytes()
        hit = cache.get(key)
        if hit is not None and (hit.A is not None or not jacobian):
            return hit
        if hit is None:
            cache.clear()
            counter[0] += 1
        cache[key] = evaluate(problem, structure, z, n_grid, jacobian=jacobian)
        return cache[key]

    from scipy.optimize import minimize  # imported where SLSQP runs: ~0.5 s a process

    counter = [0]
    z0, it0, nev0, _ = restored or restore(problem, structure, z0, n_grid)
    G = ordering_matrix(structure)
    g = np.zeros(structure.nz)
    g[-1] = 1.0
    cons = [
        {"type": "eq", "fun": lambda z: ev(z, jacobian=False).psi, "jac": lambda z: ev(z).A},
        {"type": "ineq", "fun": lambda z: G @ z, "jac": lambda z: G},
    ]
    # loose boxes keep a poor start from wandering off (tf within a factor 4 of its start)
    lo = np.full(structure.nz, -np.inf)
    hi = np.full(structure.nz, np.inf)
    lo[-1], hi[-1] = 0.25 * z0[-1], 4.0 * z0[-1]
    hi[: structure.n_switch] = hi[-1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = minimize(
            lambda z: z[-1],
            np.array(z0, float),
            jac=lambda z: g,
            method="SLSQP",
            constraints=cons,
            bounds=list(zip(lo, hi, strict=True)),
            options={"maxiter": maxiter, "ftol": tol},
        )
    z = np.asarray(res.x, float)
    if res.success:
        return StepResult(z, it0 + int(res.nit), nev0 + counter[0], Outcome.CONVERGED)
    return StepResult(z, it0 + int(res.nit), nev0 + counter[0], Outcome.STOPPED, str(res.message))


def _kkt_step(so, radius: float = 0.0) -> tuple[np.ndarray, float]:
    """Newton-KKT step of min tf s.t. Psi = 0 in null-space form, exact Hessian.

    dz = -A^+ Psi + Z p with Z an orthonormal basis of {A dz = 0} and
    (Z^T H Z) p = -Z^T (e_tf + H dz_n): the solution of the KKT system
    [[H, A^T], [A, 0]] (dz, nu) = -(e_tf, Psi) where the reduced Hessian Z^T H Z is
    positive definite. Elsewhere its eigenvalues are replaced by their absolute values
    (at least NEWTON_CURVATURE max|eig|), so dz is a descent direction of tf on Psi = 0,
    and, with a negative eigenvalue, its eigenvector (downhill) is added up to an
    inf-norm step of ``radius`` (time units). Returns (dz, smallest reduced eigenvalue).
    """
    H, A, psi = so.hess, so.A, so.psi
    nz = H.shape[0]
    e = np.zeros(nz)
    e[-1] = 1.0
    dz_n = -_min_norm(A, psi, so.gram)
    Z, R = reduced_hessian(A, H)
    if not R.size:
        return dz_n, np.inf
    lam, V = linalg.eigh(R)
    floor = NEWTON_CURVATURE * max(float(_max(np.abs(lam))), 1e-300)
    mod = np.maximum(np.abs(lam), floor)
    g = Z.T @ (e + H @ dz_n)
    p = -V @ ((V.T @ g) / mod)
    if lam[0] < -floor and radius > 0:
        # negative curvature: also move along its direction, downhill, to the radius
        # (the trust region's step on a nonconvex model)
        v = V[:, 0] if V[:, 0] @ g <= 0 else -V[:, 0]
        p = p + max(radius - float(_max(np.abs(Z @ p))), 0.0) * v / _max(np.abs(Z @ v))
    return dz_n + Z @ p, float(lam[0])


def _min_norm(A: np.ndarray, r: np.ndarray, gram: np.ndarray | None = None) -> np.ndarray:
    """A^+ r for A of full row rank: A^T (A A^T)^-1 r (least squares if singular);
    ``gram``: A A^T if already computed (the chord steps' fixed A)."""
    try:
        return A.T @ linalg.solve(A @ A.T if gram is None else gram, r)
    except np.linalg.LinAlgError:
        return lstsq(A, r)


def _restore_exactly(
    problem, structure, z, n_grid, tol: float, A=None, maxiter: int = 8, ev=None, gram=None
):
    """Minimum-norm Newton steps z <- z - A^+ Psi back onto Psi = 0: chord steps with a
    fixed ``A`` (the exact Jacobian at the point the step started from) or, without it
    or where the chord stalls, Gauss-Newton with the Jacobian of
    :func:`sto.core.simulate.evaluate`. ``ev``: the Evaluation at z with its Jacobian,
    if already computed (Gauss-Newton starts from it; not counted again). Returns
    (z, evaluations, Psi(z)); z is None if |Psi| does not fall below ``tol`` within
    ``maxiter`` steps. ``gram``: A A^T of the chord's ``A``, if already computed."""
    chord = A is not None
    if chord and gram is None:
        gram = A @ A.T  # the chord's A A^T, the same at every chord step
    if ev is None or chord or ev.A is None:
        ev = evaluate(problem, structure, z, n_grid, jacobian=not chord)
        nev = 1
    else:
        nev = 0
    r_old = np.inf
    for _ in range(maxiter):
        r = float(_max(np.abs(ev.psi)))
        if r < tol:
            return z, nev, ev.psi
        if not np.isfinite(r):
            return None, nev, ev.psi
        if r > 0.5 * r_old:
            if not chord:
                return None, nev, ev.psi
            chord = False  # the chord stalls: fresh Jacobians from here
            ev = evaluate(problem, structure, z, n_grid)
            nev += 1
        r_old = r
        z = z - (_min_norm(A, ev.psi, gram) if chord else _min_norm(ev.A, ev.psi))
        ev = evaluate(problem, structure, z, n_grid, jacobian=not chord)
        nev += 1
    ok = float(_max(np.abs(ev.psi))) < tol
    return (z if ok else None), nev, ev.psi


def newton_kkt_method(
    problem: Problem,
    structure: Structure,
    z0: np.ndarray,
    n_grid: int,
    maxiter: int = 30,
    tol_psi: float = 1e-12,
    tol_kkt: float = 1e-9,
    max_step: float = 0.1,
    restored: tuple | None = None,
    probe=None,
) -> StepResult:
    """Newton's method on the KKT conditions of min tf s.t. Psi(z) = 0, exact Hessian.

    Each iteration solves [[H, A^T], [A, 0]] (dz, nu) = -(e_tf, Psi) with H the exact
    Hessian of the Lagrangian tf + nu^T Psi (Eq. 27 and its second derivative, nu the
    least-squares multipliers) and A = dPsi/dz of the discrete map
    (:func:`sto.core.second_order.derivatives`); where the Hessian reduced to {A dz = 0}
    is not positive definite it is shifted on that subspace. The iterates are kept on
    Psi = 0 (Gauss-Newton restoration after each step, the restoration of Eq. 24), so tf
    itself is the merit function. Safeguards: a trust region (|dz| <= ``max_step`` tf,
    inf-norm), the switch ordering (at most half way to a coalescence, as in
    :func:`gradient_method`) and backtracking until tf decreases. An outcome other than
    ``Outcome.CONVERGED`` (including ``ORDERING_REACHED``: a pair of switches about to
    coalesce, or ``ORDERING_PATIENCE`` steps in a row cut by the ordering) makes
    :func:`sto.core.optimize.newton_with_fallback` fall back to SLSQP. ``restored``: as in
    :func:`slsqp_method`. ``probe``: called once with the :class:`SecondOrder` of the
    first unconverged iterate within 1e-6 of Psi = 0 whose KKT residual is below
    :data:`PROBE_KKT` (:func:`sto.core.optimize.pulse_due`); where it returns switch pairs
    to insert, the method stops with ``Outcome.PULSE_DUE`` and them in ``inserted``.
    """
    G = ordering_matrix(structure)
    z, nev = _restored_start(problem, structure, z0, n_grid, tol_psi, restored)
    if z is None:
        return StepResult(np.array(z0, float), 0, nev, Outcome.RESTORATION_FAILED)
    if (G @ z).min(initial=np.inf) < MERGE_TOL:
        return StepResult(z, 0, nev, Outcome.ORDERING_REACHED)
    noise = 1e-12 * z[-1]  # tf changes below this are rounding
    tf_prev = np.inf
    limited = 0  # consecutive steps cut by the switch ordering
    for it in range(1, maxiter + 1):
        so = derivatives(problem, structure, z, n_grid)
        nev += 1
        kkt = float(_max(np.abs(so.grad)))
        # A switch on a node of the RK4 grid is a kink of the discrete map (its one-sided
        # derivatives differ by ~1e-8); a minimum there stops tf from decreasing with a
        # small KKT residual left: also convergence.
        feasible = float(_max(np.abs(so.psi))) < 1e2 * tol_psi
        if feasible and (kkt < tol_kkt or (kkt < KINK_KKT and z[-1] > tf_prev - noise)):
            return StepResult(z, it, nev, Outcome.CONVERGED, second=so)
        if probe is not None and kkt < PROBE_KKT and _max(np.abs(so.psi)) < INSERT_PSI:
            inserted = probe(so)
            if inserted is not None:
                return StepResult(z, it, nev, Outcome.PULSE_DUE, second=so, inserted=inserted)
            probe = None  # asked once
        tf_prev = z[-1]
        dz, lam, frac = _trust_step(so, G, z, max_step)
        limited = limited + 1 if frac < 1.0 else 0
        if ORDERING_PATIENCE and limited >= ORDERING_PATIENCE:
            # the ordering has cut this many steps in a row: the gap closes geometrically
            # towards "switch ordering reached" below, which SLSQP then decides from z0
            return StepResult(z, it, nev, Outcome.ORDERING_REACHED)
        lam *= 1.0 if frac >= 1.0 else 0.5 * frac
        # far from the solution the iterates need not sit on Psi = 0 to rounding: the
        # merit tf + nu^T Psi is compared, with Psi restored to ~ |dL/dz|^2
        tol_r = float(np.clip(1e-2 * kkt * kkt, tol_psi, 1e-7))
        z1, k = _backtrack_restored(problem, structure, n_grid, G, so, z, lam * dz, tol_r, noise)
        nev += k
        if z1 is None:
            return StepResult(z, it, nev, Outcome.LINE_SEARCH_FAILED)
        if _max(np.abs(z1 - z)) < 1e-13 * z[-1]:
            return StepResult(z1, it, nev, Outcome.STEP_BELOW_ROUNDING)
        z = z1
        if (G @ z).min(initial=np.inf) < MERGE_TOL:
            # a pair of switches meets or one reaches 0 or tf: the equality-constrained
            # Newton step cannot tell a real coalescence from a path along the ordering
            # constraint that leaves it again, so SLSQP (which treats it as an
            # inequality) decides from the same start
            return StepResult(z, it, nev, Outcome.ORDERING_REACHED)
    return StepResult(z, maxiter, nev, Outcome.ITERATION_LIMIT)


def _restored_start(problem, structure, z0, n_grid, tol_psi, restored):
    """Newton-KKT's start on Psi = 0: the damped restoration that keeps the ordering
    (``restored``, its result if already computed), then Gauss-Newton from its last
    Jacobian to ``tol_psi``. (z or None, evaluations made)."""
    z, _, nev, ev = restored or restore(problem, structure, z0, n_grid)
    z, k, _ = _restore_exactly(problem, structure, z, n_grid, tol_psi, ev=ev)
    return z, nev + k


def _trust_step(so, G, z, max_step):
    """The Newton-KKT step of :func:`_kkt_step` with its trust-region factor (|dz| <=
    ``max_step`` tf, inf-norm) and the fraction of it to the ordering boundary."""
    dz, _ = _kkt_step(so, NC_RADIUS * z[-1])
    size = float(_max(np.abs(dz))) / (max_step * z[-1])
    lam = 1.0 / size if size > 1.0 else 1.0
    return dz, lam, _fraction_to_boundary(G, z, lam * dz)


def _backtrack_restored(problem, structure, n_grid, G, so, z, step, tol_r, noise):
    """Newton-KKT's backtracking: the step halved (up to 12 times) until its point,
    restored onto Psi = 0 to ``tol_r`` from the Jacobian ``so.A``, keeps the ordering and
    does not raise the merit tf + nu^T Psi by more than ``noise``. (the point, the
    evaluations made); the point None where no step passed."""
    merit0 = z[-1] + float(so.nu @ so.psi)
    lam, nev = 1.0, 0
    for _ in range(12):
        z1, k, psi1 = _restore_exactly(
            problem, structure, z + lam * step, n_grid, tol_r, so.A, gram=so.gram
        )
        nev += k
        if z1 is not None and z1[-1] + float(so.nu @ psi1) <= merit0 + noise:
            if (G @ z1).min() >= 0:
                return z1, nev
        lam *= 0.5
    return None, nev
