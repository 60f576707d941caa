"""Switch Time Optimization (STO), Eqs (22)-(30), and a second-order method.

The unknowns are the switch times t_ij of the bang-bang controls, the free initial
states x0^(k1) and the final time tf (packed as in :mod:`sto.core.simulate`). Two methods
drive dJ^1 (Eq. 27) and Psi to zero:

``method="gradient"``
    The paper's first-order method: simultaneous improvements of all switch times
    (Eq. 30), of x0^(k1) (Eq. 28) and of tf (Eq. 29), with the multipliers nu solved at
    every iteration so that the linearised terminal errors vanish (the step of Eq. 24 with
    the integral replaced by a sum over the dt_ij). Weights W (per control), V and b are
    parameters; the step along the projected gradient is adapted by a merit test.

``method="newton"`` (the default)
    Newton's method on the KKT conditions with the exact Hessian of the Lagrangian
    tf + nu^T Psi of the discrete map (:mod:`sto.core.second_order`): null-space steps,
    the reduced Hessian made positive definite where it is not, iterates restored onto
    Psi = 0 after each step, a trust region and backtracking on tf. Where it does not
    converge, SLSQP from the same start (so it fails only where SLSQP fails).

``method="slsqp"``
    Sequential quadratic programming (scipy's SLSQP, a quasi-Newton Hessian) with exact
    first derivatives from :func:`sto.core.simulate.evaluate`, the switch ordering as
    linear inequalities, after damped minimum-norm Newton steps that restore Psi = 0
    (the default before the exact Hessian: 4-20x slower on the near-singular cases,
    where BFGS crawls along flat directions).

Around every method, :func:`solve_structure` manages the switches (Sec. "Singular
Regions"): a pair of switches that coalesces, or a switch that leaves [0, tf], is
removed; where a switching function has the wrong sign on an arc without a switch
(Eq. 21 violated), a pair of switches is inserted there (:func:`insert_pairs`) and the
solve goes on. Newton-KKT asks once per structure, before it converges, whether such a
pair is due (:func:`pulse_due`), so a structure about to change is not converged first.
"""

from __future__ import annotations

import enum
import functools
import warnings
from dataclasses import dataclass, field

import numpy as np

from sto.core import linalg
from sto.core.blas import one_blas_thread
from sto.core.constants import MERGE_TOL
from sto.core.linalg import lstsq
from sto.core.pontryagin import (
    GRID_CHECKS,
    Certificate,
    Tolerances,
    certify,
    runs,
    switching_conditions,
    switching_functions,
)
from sto.core.problem import Problem
from sto.core.second_order import derivatives, reduced_hessian
from sto.core.simulate import H_MAX, Evaluation, Structure, evaluate, grid_count, schedule
from sto.core.system import BangBangSystem

# the largest entry of a vector, ndarray.max without its Python wrapper (hot loops)
_max = np.maximum.reduce

__all__ = [
    "StructureResult",
    "solve_structure",
    "gradient_method",
    "slsqp_method",
    "newton_kkt_method",
    "insert_pairs",
    "pulse_due",
    "METHODS",
    "DEFAULT_METHOD",
]

METHODS = ("newton", "slsqp", "gradient")
DEFAULT_METHOD = "newton"  # Newton-KKT, SLSQP fallback: fastest on every printed case
POLISH_PSI = 1e-4  # newton_with_fallback polishes an unconverged SLSQP end point this feasible
ORDERING_PATIENCE = 8  # Newton-KKT gives the ordering to SLSQP after this many cut steps
MAX_ROUNDS = 25  # rounds of solve -> remove/insert switches -> solve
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
# SLSQP's own test of convergence (a small change of tf, Psi feasible) also passes where
# the iterates stall far from a stationary point (mu = 2, D = 2.6 from the D = 3.8
# minimum: "converged" with |dL/dz| ~ 0.1 on one CPU, the iteration limit on another):
# its end point counts as converged only with a KKT residual below this, ten thousand
# times what it leaves at a minimum (~1e-8) and a thousandth of those stalls; otherwise
# Newton-KKT goes on from there as after an unconverged SLSQP
SLSQP_KKT = 1e-4
INSERT_PSI = 1e-6  # switch pairs are inserted only this close to Psi = 0
# where the solve that follows an insertion does not converge (typically: the pulse moved
# the end state too far for the restoration onto Psi = 0), the pair is inserted again,
# each time on the middle half of the last pulse, at most this many times
INSERT_RETRIES = 3
# a converged solve that fails only the checks of the continuous conditions on the RK4
# costate (:data:`sto.core.pontryagin.GRID_CHECKS`, whose RK4 error falls 16-fold per
# halving of the step) is solved again, warm, on a grid of half the step, at most this
# many times, and the finer solution kept where it passes (:func:`_refined`)
GRID_REFINEMENTS = 2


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


@dataclass
class StructureResult:
    """Outcome of :func:`solve_structure` for one initial sign pattern."""

    problem: Problem
    structure: Structure
    z: np.ndarray
    evaluation: Evaluation
    certificate: Certificate
    history: dict
    iterations: int
    evaluations: int
    rounds: int
    method: str
    message: str
    log: list = field(default_factory=list)
    second: object = None  # the SecondOrder of the last Newton-KKT iterate, if any
    outcome: Outcome | None = None  # of the last method run

    @property
    def tf(self) -> float:
        """Final time (time units)."""
        return float(self.z[-1])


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
    from ``z0``, if already computed (:func:`newton_with_fallback` shares it with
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
    :func:`newton_with_fallback` fall back to SLSQP. ``restored``: as in
    :func:`slsqp_method`. ``probe``: called once with the :class:`SecondOrder` of the
    first unconverged iterate within 1e-6 of Psi = 0 whose KKT residual is below
    :data:`PROBE_KKT` (:func:`pulse_due`); where it returns switch pairs to insert, the
    method stops there with the outcome ``Outcome.PULSE_DUE`` and them in ``inserted``.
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


# -- switch management ----------------------------------------------------------------
def prune(structure: Structure, z: np.ndarray, tol: float = MERGE_TOL):
    """Remove coalesced switch pairs and switches that left [0, tf].

    A switch at (or before) t0 flips the initial sign of its control; one at (or after)
    tf disappears. Returns (structure, z, changed).
    """
    switches, p0, tf = structure.split(z)
    signs = list(structure.signs0)
    changed = False
    new = []
    for i, s in enumerate(switches):
        s = list(np.sort(s))
        while s and s[0] <= tol:
            s.pop(0)
            signs[i] = -signs[i]
            changed = True
        while s and s[-1] >= tf - tol:
            s.pop()
            changed = True
        j = 0
        while j < len(s) - 1:
            if s[j + 1] - s[j] <= tol:
                del s[j : j + 2]
                changed = True
            else:
                j += 1
        new.append(s)
    st = Structure(tuple(signs), tuple(len(s) for s in new), structure.k1)
    return st, Structure.pack(new, p0, tf), changed


def insert_pairs(
    structure: Structure,
    z: np.ndarray,
    history: dict,
    tol: float,
    min_length: float = 0.01,
    whole_interior: bool = False,
    narrowing: int = 0,
):
    """Insert a switch pair where Eq. (21) is violated on an arc without a switch.

    For each control, the longest run of nodes with sign(u_i) H_ui > tol max|H_ui| that
    lies inside one of its arcs, and lasts at least ``min_length`` tf, becomes a pulse of
    the opposite sign on the run's middle half (one pair per control and round: the
    solve that follows moves it). Eq. (21) violated on the run says a pulse there lowers
    the Lagrangian to first order in its width; a wide pulse also moves the end state by
    more than that, so the middle half, not the whole run, is the default. Where the run
    reaches t = 0 or tf the optimal pulse can be much narrower still (a pulse reaching
    the end would change the initial or final sign, a different structure).

    ``whole_interior``: an interior run becomes the pulse itself (the search's refinement
    of a singular-arc candidate, and the SLSQP and gradient methods, which do better from
    it; benchmarks/RESULTS.md, "Switch-pair insertion"). ``narrowing``: the pulse is the
    middle 2^-narrowing of what the rules above give (the retry of
    :func:`solve_structure` where the solve from the wider pulse did not converge,
    :data:`INSERT_RETRIES`). Shorter runs are left to the certificate: in a singular
    region they would only add ever narrower pulses. Returns (structure, z, number of
    pairs inserted).
    """
    switches, p0, tf = structure.split(z)
    T, Hu, U = history["t"], history["H_u"], history["u"]
    added = 0
    new = []
    for i, s in enumerate(switches):
        s = list(s)
        scale = max(_max(np.abs(Hu[:, i])), 1e-300)
        bad = np.sign(U[:, i]) * Hu[:, i] > tol * scale
        best = None
        for i0, i1 in runs(bad):
            ta, tb = T[i0], T[i1]
            inside = not any(ta - 1e-9 <= t <= tb + 1e-9 for t in s)
            if not inside or tb - ta < min_length * tf:
                continue
            whole = whole_interior and ta > MERGE_TOL and tb < tf - MERGE_TOL
            if narrowing:  # the middle 2^-narrowing of the pulse below
                half = (0.5 if whole else 0.25) * (tb - ta) * 0.5**narrowing
                pulse = (0.5 * (ta + tb) - half, 0.5 * (ta + tb) + half)
            elif whole:
                pulse = (ta, tb)
            else:
                pulse = (ta + 0.25 * (tb - ta), tb - 0.25 * (tb - ta))
            if best is None or tb - ta > best[2]:
                best = (*pulse, tb - ta)
        if best is not None:
            s += list(best[:2])
            added += 1
        new.append(sorted(s))
    st = Structure(structure.signs0, tuple(len(s) for s in new), structure.k1)
    return st, Structure.pack(new, p0, tf), added


def pulse_due(problem: Problem, structure: Structure, so, n_grid: int, tol: Tolerances):
    """The switch pairs :func:`solve_structure` would insert at ``so.z``, or None.

    Decided as there (Eq. 21 violated away from the switches and the singular
    candidates, and :func:`insert_pairs` finding a run to fill), on the switching
    functions of the adjoints of the discrete map at its step nodes, which
    :func:`derivatives` computed with the Hessian (``so``, a
    :class:`sto.core.second_order.SecondOrder`), instead of the certificate's costates
    integrated backward: the same nodes, the same function to ~1e-7 of its scale
    (tests/unit/test_newton_kkt.py), no integration. Returns an :class:`Insertion`.
    """
    system = problem.system
    signs = schedule(structure, so.z).signs[so.node_arc]
    U = signs * system.bounds
    Hu = switching_functions(problem, so.states, so.adjoints, U)
    scale = np.maximum(np.abs(Hu).max(axis=0), 1e-300)
    if (signs * Hu / scale).max() <= tol.switching:  # Eq. (21) holds at every node
        return None
    switches, _, tf = structure.split(so.z)
    _, viol, _ = switching_conditions(
        system.control_names, switches, tf, n_grid, so.nodes, Hu, signs, tol
    )
    if viol <= tol.switching:
        return None
    hist = {"t": so.nodes, "H_u": Hu, "u": U}
    inserted = Insertion.make(structure, so.z, hist, tol.switching)
    return inserted if inserted.pairs else None


@dataclass(frozen=True)
class Insertion:
    """Switch pairs inserted by :func:`insert_pairs`: the new ``structure`` and ``z``, the
    number of ``pairs``, and what is needed to insert them again narrower (the point
    before the insertion, its switching functions, the rule's options)."""

    structure: Structure
    z: np.ndarray
    pairs: int
    before: tuple  # (structure, z, history, tol) of insert_pairs
    whole_interior: bool = False
    narrowing: int = 0

    @classmethod
    def make(cls, structure, z, history, tol, whole_interior=False, narrowing=0):
        """:func:`insert_pairs` at ``z`` with these options, kept for a narrower retry."""
        st, z2, added = insert_pairs(
            structure, z, history, tol, whole_interior=whole_interior, narrowing=narrowing
        )
        before = (structure, z, history, tol)
        return cls(st, z2, added, before, whole_interior, narrowing)

    def narrower(self) -> Insertion:
        """The same pairs on the middle half of their pulses."""
        return Insertion.make(*self.before, self.whole_interior, self.narrowing + 1)


@one_blas_thread
def solve_structure(
    problem: Problem,
    structure: Structure,
    z0: np.ndarray,
    method: str = DEFAULT_METHOD,
    tol: Tolerances = Tolerances(),
    h_max: float = H_MAX,
    max_rounds: int = MAX_ROUNDS,
    insert: bool = True,
    options: dict | None = None,
) -> StructureResult:
    """Solve for one initial sign pattern, adding and removing switches as needed."""
    if method not in METHODS:
        raise ValueError(f"method: must be one of {METHODS} (got {method!r})")
    step = STEPS[method]
    options = options or {}
    z = np.array(z0, float)
    st = structure
    iters = nevs = 0
    log = []
    msg = ""
    outcome = None  # the Outcome of the last method run
    rounds = 0
    probed = set()  # structures already solved with a probe (no second one: no cycles)
    last = None  # the Insertion that made (st, z), while it can be retried narrower
    for rounds in range(1, max_rounds + 1):
        st, z, _ = prune(st, z)
        n_grid = grid_count(z[-1], h_max)
        retry = last is not None and last.narrowing < INSERT_RETRIES
        kw = _step_options(problem, st, n_grid, tol, options, method, insert, probed, retry)
        r = step(problem, st, z, n_grid, **kw)
        iters += r.iterations
        nevs += r.evaluations
        if r.outcome is Outcome.PULSE_DUE:  # stopped short of convergence: insert, as below
            log.append(f"round {rounds}: {st.counts} signs {st.signs0}: {r.message}")
            last = r.inserted
            st, z = last.structure, last.z
            log.append(f"round {rounds}: inserted {last.pairs} switch pair(s)")
            continue
        if retry and r.outcome is not Outcome.CONVERGED and not r.coalesced:
            # the pulse took the iterate where the method cannot go on from: the same
            # pair on the middle half of the pulse (a narrower pulse moves the end state
            # less), instead of an outcome decided by where that method happened to stop
            ins = last.narrower()
            log.append(
                f"round {rounds}: {st.counts} signs {st.signs0}: {r.message}; "
                f"inserted again on the middle 2^-{ins.narrowing} of the pulse"
            )
            last = ins
            st, z = ins.structure, ins.z
            continue
        last = None
        z, msg, outcome = r.z, r.message, r.outcome
        if getattr(r, "note", ""):
            log.append(f"round {rounds}: {r.note}")
        log.append(f"round {rounds}: {st.counts} signs {st.signs0}: {msg}, tf={z[-1]:.6f}")
        st2, z2, changed = prune(st, z)
        if changed or r.coalesced:
            st, z = st2, z2
            continue
        ev = evaluate(problem, st, z, n_grid)
        cert, hist = certify(problem, st, ev, tol)
        if insert and "switching" in cert.failed and _max(np.abs(ev.psi)) < INSERT_PSI:
            ins = Insertion.make(st, z, hist, tol.switching, whole_interior=method != "newton")
            if ins.pairs:
                log.append(f"round {rounds}: inserted {ins.pairs} switch pair(s)")
                last = ins
                st, z = ins.structure, ins.z
                continue
        break
    else:
        ev = evaluate(problem, st, z, grid_count(z[-1], h_max))
        cert, hist = certify(problem, st, ev, tol)
        msg = f"{msg}; switch management did not settle in {max_rounds} rounds"
        outcome = Outcome.ITERATION_LIMIT
    res = StructureResult(problem, st, z, ev, cert, hist, iters, nevs, rounds, method, msg, log)
    res = _settled(res, outcome, r.second)
    if outcome is Outcome.CONVERGED:
        res = _refined(problem, res, step, tol, h_max, options)
    return res


def _grid_limited(cert: Certificate) -> bool:
    """Whether ``cert`` fails, and only checks that a finer RK4 grid can pass
    (:data:`sto.core.pontryagin.GRID_CHECKS`)."""
    return bool(cert.failed) and set(cert.failed) <= set(GRID_CHECKS)


def _refined(problem, res: StructureResult, step, tol, h_max, options) -> StructureResult:
    """``res`` solved again on grids of h_max / 2, h_max / 4, ... (at most
    :data:`GRID_REFINEMENTS`) while it fails only :data:`GRID_CHECKS`: the first finer
    solution that passes every check, with the same structure; else ``res`` unchanged.

    The minimum of the discrete problem on n_grid RK4 steps meets H_ui(t_ij) = 0 (Eq. 27),
    H = 0 (Eq. 20) and Eq. (16) on its costate only to the RK4 error; where that error is
    above the pass marks (the three-link planar moves of config/robots.yaml), the finer
    grid's minimum -- a warm start a few Newton-KKT iterations away -- is the certified
    one. No probe and no switch management: a solution whose structure changes on the
    finer grid is not kept.
    """
    fine, h = res, h_max
    for _ in range(GRID_REFINEMENTS):
        if not _grid_limited(fine.certificate):
            break
        h *= 0.5
        n_grid = grid_count(fine.z[-1], h)
        st = fine.structure
        r = step(problem, st, fine.z, n_grid, **(options or {}))
        _, _, changed = prune(st, r.z)
        if r.outcome is not Outcome.CONVERGED or changed or r.coalesced:
            break
        ev = evaluate(problem, st, r.z, n_grid)
        cert, hist = certify(problem, st, ev, tol)
        line = f"grid refined to h_max = {h:g} ({n_grid} steps): {r.message}, tf={r.z[-1]:.6f}"
        fine = StructureResult(
            problem,
            st,
            r.z,
            ev,
            cert,
            hist,
            fine.iterations + r.iterations,
            fine.evaluations + r.evaluations,
            fine.rounds,
            fine.method,
            r.message,
            [*fine.log, line],
        )
        fine = _settled(fine, r.outcome, r.second)
    return fine if fine.certificate.passed else res


def _settled(res: StructureResult, outcome: Outcome | None, second) -> StructureResult:
    """``res`` with the last step's outcome; "optimizer" among the failed checks unless
    it converged; ``second`` (the last step's exact Hessian) kept where it is at the
    solution, for the SSC check."""
    if outcome is not Outcome.CONVERGED and "optimizer" not in res.certificate.failed:
        res.certificate.failed.append("optimizer")
    res.outcome = outcome
    if second is not None and second.z.shape == res.z.shape and np.array_equal(second.z, res.z):
        res.second = second
    return res


def _step_options(problem, st, n_grid, tol, options, method, insert, probed, retry) -> dict:
    """The keywords of one run of the step method in :func:`solve_structure`: the
    caller's ``options``; for Newton-KKT a probe for a pulse (:func:`pulse_due`) on a
    structure not probed before (``probed``, updated), and ``unrestored=False`` while an
    insertion can still be ``retry``-ed narrower (an unrestorable pulse is retried, not
    given to SLSQP)."""
    kw = dict(options)
    if insert and method == "newton" and (st.signs0, st.counts) not in probed:
        probed.add((st.signs0, st.counts))
        kw["probe"] = functools.partial(pulse_due, problem, st, n_grid=n_grid, tol=tol)
    if retry and method == "newton":
        kw["unrestored"] = False
    return kw


def newton_with_fallback(
    problem: Problem,
    structure: Structure,
    z0: np.ndarray,
    n_grid: int,
    maxiter: int | None = None,
    unrestored: bool = True,
    probe=None,
    restore_stall: tuple[int, float] | None = None,
) -> StepResult:
    """:func:`newton_kkt_method`; where it does not converge, SLSQP
    (:func:`slsqp_method`, at most ``maxiter`` iterations, default its own) from the same
    start, so it fails only where SLSQP fails; where SLSQP stops unconverged with
    |Psi| < POLISH_PSI, Newton-KKT once more from where SLSQP stopped. ``unrestored``:
    also fall back where the start could not be restored onto Psi = 0 (the search's
    phase 1 says False: see :data:`sto.core.search.PHASE1_UNRESTORED`). ``probe``: that of
    the first Newton-KKT run (:func:`newton_kkt_method`). ``restore_stall``: the ``stall``
    of the restoration of the start (:func:`restore`)."""
    restored = restore(problem, structure, z0, n_grid, stall=restore_stall)  # both start here
    try:
        r = newton_kkt_method(problem, structure, z0, n_grid, restored=restored, probe=probe)
    except NotImplementedError as exc:  # no symbolic model: no exact Hessian
        r = StepResult(
            np.array(z0, float),
            0,
            0,
            Outcome.NO_SECOND_DERIVATIVES,
            f"no second derivatives ({exc})",
        )
    if r.outcome in (Outcome.CONVERGED, Outcome.PULSE_DUE) or (
        r.outcome is Outcome.RESTORATION_FAILED and not unrestored
    ):
        return r
    kw = {} if maxiter is None else {"maxiter": maxiter}
    r2 = slsqp_method(problem, structure, z0, n_grid, restored=restored, **kw)
    r2.iterations += r.iterations
    r2.evaluations += r.evaluations
    r2.note = f"Newton-KKT: {r.message}; SLSQP fallback"
    if r.outcome is Outcome.NO_SECOND_DERIVATIVES:  # Newton-KKT cannot run here
        return r2
    stalled = r2.outcome is Outcome.CONVERGED and not _stationary(problem, structure, r2.z, n_grid)
    if stalled:
        r2.outcome, r2.detail = Outcome.STOPPED, f"converged with |dL/dz| >= {SLSQP_KKT:g}"
    if (
        r2.outcome is not Outcome.CONVERGED
        and np.max(np.abs(evaluate(problem, structure, r2.z, n_grid, jacobian=False).psi))
        < POLISH_PSI
    ):
        # SLSQP stopped on Psi = 0 but unconverged, often beside the minimum after a long
        # path (a pulse narrowing from 10% to 0.5% of tf), or stalled: Newton-KKT from
        # there, once; a stall it does not converge from ends where Newton-KKT stops
        # (a coalescing pair, say, which the cascade then removes)
        r3 = newton_kkt_method(problem, structure, r2.z, n_grid)
        if r3.outcome is Outcome.CONVERGED or (stalled and r3.iterations):
            r3.iterations += r2.iterations
            r3.evaluations += r2.evaluations
            r3.note = f"{r2.note}: {r2.message}; Newton-KKT polish"
            return r3
    return r2


def _stationary(problem, structure, z, n_grid) -> bool:
    """Whether the KKT residual max |dL/dz| at z is below :data:`SLSQP_KKT`, or z is on
    the switch ordering's boundary (a pair meeting, a switch at 0 or tf: SLSQP's
    inequality multipliers make up the rest of dL/dz, and the cascade prunes there)."""
    if (ordering_matrix(structure) @ z).min(initial=np.inf) < MERGE_TOL:
        return True
    try:
        so = derivatives(problem, structure, z, n_grid)
    except NotImplementedError:  # no second derivatives: SLSQP's word stands
        return True
    return bool(_max(np.abs(so.grad)) < SLSQP_KKT)


STEPS = {"newton": newton_with_fallback, "slsqp": slsqp_method, "gradient": gradient_method}
