"""Switch Time Optimization (STO), Eqs (22)-(30): the switch structure managed around the
methods of :mod:`sto.core.methods` (the paper's gradient method, Newton-KKT with its SLSQP
fallback, SLSQP).

:func:`solve_structure` manages the switches (Sec. "Singular Regions"): a pair of
switches that coalesces, or a switch that leaves [0, tf], is removed (:func:`prune`);
where a switching function has the wrong sign on an arc without a switch (Eq. 21
violated), a pair of switches is inserted there (:func:`insert_pairs`) and the solve goes
on. Newton-KKT asks once per structure, before it converges, whether such a pair is due
(:func:`pulse_due`), so a structure about to change is not converged first. Where
Newton-KKT does not converge, SLSQP runs from the same start
(:func:`newton_with_fallback`). A converged solve that fails only the checks of the
continuous conditions on the RK4 costate is solved again on a finer grid (:func:`_refined`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from sto.core.blas import one_blas_thread
from sto.core.constants import MERGE_TOL
from sto.core.methods import (  # noqa: F401 (RESTORE_STALL, StepResult: importable from here)
    INSERT_PSI,
    RESTORE_STALL,
    Outcome,
    StepResult,
    gradient_method,
    newton_kkt_method,
    ordering_matrix,
    restore,
    slsqp_method,
)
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
from sto.core.second_order import derivatives
from sto.core.simulate import H_MAX, Evaluation, Structure, evaluate, grid_count, schedule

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
MAX_ROUNDS = 25  # rounds of solve -> remove/insert switches -> solve
# SLSQP's own test of convergence (a small change of tf, Psi feasible) also passes where
# the iterates stall far from a stationary point (mu = 2, D = 2.6 from the D = 3.8
# minimum: "converged" with |dL/dz| ~ 0.1 on one CPU, the iteration limit on another):
# its end point counts as converged only with a KKT residual below this, ten thousand
# times what it leaves at a minimum (~1e-8) and a thousandth of those stalls; otherwise
# Newton-KKT goes on from there as after an unconverged SLSQP
SLSQP_KKT = 1e-4
# where the solve that follows an insertion does not converge (typically: the pulse moved
# the end state too far for the restoration onto Psi = 0), the pair is inserted again,
# each time on the middle half of the last pulse, at most this many times
INSERT_RETRIES = 3
# a converged solve that fails only the checks of the continuous conditions on the RK4
# costate (:data:`sto.core.pontryagin.GRID_CHECKS`, whose RK4 error falls 16-fold per
# halving of the step) is solved again, warm, on a grid of half the step, at most this
# many times, and the finer solution kept where it passes (:func:`_refined`)
GRID_REFINEMENTS = 2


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
