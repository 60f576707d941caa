"""Solving the transcription: every start (coarse first when there are several), the best
refined on the requested mesh, the :class:`CollocationResult`, the mesh-error estimate and
the switch structure read off a result as a guess for STO.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from sto.core.collocation.nlp import DEFAULT_SUBSTEPS, Layout, bounds, build_solver
from sto.core.collocation.starts import (
    RANDOM_SEED,
    RANDOM_STARTS,
    CollocationStart,
    as_start,
    broad_starts,
    initial_point,
)
from sto.core.problem import Problem
from sto.core.solution import Guess
from sto.errors import InputError

__all__ = [
    "CollocationResult",
    "collocate",
    "resolve",
    "mesh_error",
    "guess_from",
    "DEFAULT_INTERVALS",
    "N_COARSE",
]

DEFAULT_INTERVALS = 200  # mesh intervals of the cross-check (issue 31, item 3)
N_COARSE = 50  # several starts: each solved on this many intervals, the best refined
FEASIBLE = 1e-6  # a point with a larger constraint violation is no success
SAME_TF_RTOL = 5e-3  # coarse results within this (relative) of the best are refined ...
REFINED_AT_MOST = 2  # ... at most this many, distinct by more than ...
REFINE_DISTINCT = 1e-6  # ... this (time units); also the tie between refined results
IDLE_CONTROL = 1e-6  # guess_from: |u_i| / bound_i below this is no sign


@dataclass
class CollocationResult:
    """Outcome of a direct-transcription solve.

    Attributes
    ----------
    tf : the final time found (time units).
    success : IPOPT converged (``success`` of its stats) and the constraint violation is
        below ``FEASIBLE``.
    status : IPOPT's return status.
    N, substeps : mesh intervals and RK4 steps per interval.
    t : (N + 1,) node times; x : (N + 1, n) node states; u : (N, m) interval controls.
    free0 : (k1,) the free initial values p0 (Eq. 7).
    iterations : IPOPT iterations of the returned start.
    seconds : wall-clock seconds of the whole call (every start, solver construction
        included).
    constraint_violation : max |g| and bound violation at the solution.
    start : the name of the start that gave the result.
    starts_summary : (start name, tf, IPOPT status) of every start solved.
    problem : the problem solved (for :func:`resolve` and :func:`mesh_error`).
    """

    tf: float
    success: bool
    status: str
    N: int
    substeps: int
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    free0: np.ndarray
    iterations: int
    seconds: float
    constraint_violation: float
    start: str
    starts_summary: list[tuple[str, float, str]] = field(default_factory=list)
    problem: Problem | None = field(default=None, repr=False)


def _solve_start(
    problem: Problem, N: int, start: CollocationStart, substeps: int, **solver
) -> CollocationResult:
    """Solve the NLP from one start; a broad start that fails is solved again with the
    quasi-Newton Hessian (:data:`sto.core.collocation.nlp.QUASI_NEWTON`); never raises on
    IPOPT's failure."""
    r = _solve_once(problem, N, start, substeps, **solver)
    if r.success or start.warm:
        return r
    again = _solve_once(problem, N, start, substeps, quasi_newton=True, **solver)
    again.seconds += r.seconds
    again.start = f"{start.name} (quasi-Newton)"
    better = again.success or again.constraint_violation < r.constraint_violation
    return again if better else r


def _solve_once(
    problem: Problem, N: int, start: CollocationStart, substeps: int, **solver
) -> CollocationResult:
    """Solve the NLP from one start with one solver."""
    t0 = time.perf_counter()
    sys = problem.system
    lay = Layout(N, sys.n, sys.m, problem.k1)
    lbx, ubx = bounds(problem, N)
    w0 = np.clip(lay.pack(*initial_point(problem, start, N, substeps)), lbx, ubx)
    nlp = build_solver(problem, N, substeps, warm=start.warm, **solver)
    ng = nlp.size1_out("g")
    sol = nlp(x0=w0, lbx=lbx, ubx=ubx, lbg=np.zeros(ng), ubg=np.zeros(ng))
    stats = nlp.stats()
    w, g = np.array(sol["x"]).ravel(), np.array(sol["g"]).ravel()
    viol = max(float(np.max(np.abs(g), initial=0.0)), float(np.max(lbx - w)), 0.0)
    viol = max(viol, float(np.max(w - ubx)))
    if not np.isfinite(viol):
        viol = math.inf
    tf, p0, X, U = lay.unpack(w)
    return CollocationResult(
        tf=tf,
        success=bool(stats.get("success", False)) and viol < FEASIBLE,
        status=str(stats.get("return_status", "unknown")),
        N=N,
        substeps=substeps,
        t=np.linspace(0.0, tf, N + 1),
        x=X,
        u=U,
        free0=p0,
        iterations=int(stats.get("iter_count", -1)),
        seconds=time.perf_counter() - t0,
        constraint_violation=viol,
        start=start.name,
        problem=problem,
    )


def _warm_from(result: CollocationResult) -> CollocationStart:
    """A warm start from the controls, tf and p0 of a previous result."""
    return CollocationStart(
        result.start,
        result.tf,
        tuple(float(v) for v in result.free0),
        breaks=result.t,
        values=result.u,
        warm=True,
    )


def _best(results: Sequence[CollocationResult]) -> CollocationResult:
    """The best successful result (ties within ``REFINE_DISTINCT`` to the earliest start), or
    the least infeasible one where none succeeded."""
    ok = [r for r in results if r.success]
    if not ok:
        return min(results, key=lambda r: (r.constraint_violation, r.tf))
    tf_min = min(r.tf for r in ok)
    return next(r for r in ok if r.tf <= tf_min + REFINE_DISTINCT)


def _refine_candidates(coarse: Sequence[CollocationResult]) -> list[CollocationResult]:
    """The coarse results worth refining: successful, within ``SAME_TF_RTOL`` of the best,
    distinct in tf, the ``REFINED_AT_MOST`` best (in start order)."""
    ok = [r for r in coarse if r.success] or list(coarse)
    tf_min = min(r.tf for r in ok)
    chosen: list[CollocationResult] = []
    for r in ok:
        near = r.tf <= tf_min * (1.0 + SAME_TF_RTOL)
        if near and all(abs(r.tf - c.tf) > REFINE_DISTINCT for c in chosen):
            chosen.append(r)
    keep = sorted(chosen, key=lambda r: r.tf)[:REFINED_AT_MOST]
    return [r for r in ok if any(r is c for c in keep)]


def _starts_of(problem: Problem, guess, starts, n_random: int, seed: int) -> list:
    """The starts to solve: the guess (warm), the given ``starts``, or the broad ones."""
    out = []
    if guess is not None:
        out.append(guess if isinstance(guess, CollocationStart) else as_start(problem, guess))
    out += list(starts or [])
    return out or broad_starts(problem, n_random, seed)


def collocate(
    problem: Problem,
    N: int = DEFAULT_INTERVALS,
    guess=None,
    starts: Sequence[CollocationStart] | None = None,
    *,
    substeps: int = DEFAULT_SUBSTEPS,
    n_random: int = RANDOM_STARTS,
    seed: int = RANDOM_SEED,
    expand: bool = False,
    max_iter: int | None = None,
) -> CollocationResult:
    """Minimum time of ``problem`` by direct transcription (:mod:`sto.core.collocation`).

    Parameters
    ----------
    problem : any problem whose system gives f(x, u) symbolically (``rhs_symbolic``, Eq. 6)
        and whose boundary conditions do (``initial_state_symbolic``, Eq. 7, and
        ``terminal_symbolic``, Eq. 8): a :class:`sto.SymbolicProblem`, the arm's problems.
    N : mesh intervals (>= 2).
    guess : a warm start: a :class:`sto.core.solution.Guess` (switch lists per control,
        tf, signs0, free0), a :class:`sto.core.solution.Solution`, or a
        :class:`CollocationStart`. Without ``guess`` and ``starts``: the broad starts
        (:func:`sto.core.collocation.starts.broad_starts`, ``n_random`` and ``seed``).
    starts : further starts (:class:`CollocationStart`) to solve.
    substeps : RK4 steps per interval.
    expand, max_iter : of :func:`sto.core.collocation.nlp.build_solver`.

    Returns
    -------
    CollocationResult
        With one start, that start solved on N intervals. With several and
        ``N > N_COARSE``, every start solved on ``N_COARSE`` intervals and the
        ``REFINED_AT_MOST`` best distinct ones (within ``SAME_TF_RTOL``) re-solved warm
        on N; the best successful result (ties to the earliest start), or the least
        infeasible one (``success`` False).
    """
    if isinstance(N, bool) or int(N) != N or N < 2:
        raise InputError("N", "must be an integer >= 2", N)
    if isinstance(substeps, bool) or int(substeps) != substeps or substeps < 1:
        raise InputError("substeps", "must be an integer >= 1", substeps)
    N, substeps = int(N), int(substeps)
    t0 = time.perf_counter()
    solver = {"expand": expand, "max_iter": max_iter}
    cands = _starts_of(problem, guess, starts, n_random, seed)
    if len(cands) == 1 or N <= N_COARSE:
        results = [_solve_start(problem, N, s, substeps, **solver) for s in cands]
        summary = [(r.start, r.tf, r.status) for r in results]
    else:
        coarse = [_solve_start(problem, N_COARSE, s, substeps, **solver) for s in cands]
        summary = [(f"{r.start}@N={N_COARSE}", r.tf, r.status) for r in coarse]
        results = [
            _solve_start(problem, N, _warm_from(r), substeps, **solver)
            for r in _refine_candidates(coarse)
        ]
        summary += [(r.start, r.tf, r.status) for r in results]
    best = _best(results)
    best.seconds = time.perf_counter() - t0
    best.starts_summary = summary
    return best


def resolve(result: CollocationResult, N: int) -> CollocationResult:
    """The problem of ``result`` re-solved on ``N`` intervals, warm from its controls,
    tf and free initial values (the same substeps)."""
    if result.problem is None:
        raise InputError("result", "must carry its problem (result.problem)")
    return collocate(result.problem, N, guess=_warm_from(result), substeps=result.substeps)


def mesh_error(result: CollocationResult) -> float:
    """``|tf_N - tf_2N|``: the change of tf when the mesh is halved (:func:`resolve` on
    2N intervals); NaN where that re-solve fails.

    On nested meshes tf_2N <= tf_N up to the integration error (every control of N
    intervals is one of 2N), so this is the part of the error of tf_N that the finer mesh
    already recovers: an estimate, not a bound (the arm's
    :func:`sto.arm.collocation.mesh_error_estimate` discusses its failure modes)."""
    fine = resolve(result, 2 * result.N)
    return abs(result.tf - fine.tf) if fine.success else math.nan


def guess_from(result: CollocationResult) -> Guess:
    """STO's guess (Sec. "Obtaining Good Initial Guesses") from a collocation result.

    The switch times of control i are the sign changes of u_i / bounds[i] between
    interval midpoints, placed by linear interpolation (intervals with
    |u_i| / bounds[i] < ``IDLE_CONTROL`` are skipped); its initial sign is the sign on
    the first interval above that threshold (+1 if none); the free initial values are
    the result's p0 (mapped into one period where the problem is periodic in them,
    ``Problem.wrap_free``). A singular arc comes out as many crossings: STO's switch
    removal and insertion (:mod:`sto.core.search`) correct them.
    """
    mid = 0.5 * (result.t[1:] + result.t[:-1])
    bnd = np.asarray(result.problem.system.bounds, float)
    switches, signs = [], []
    for i, b in enumerate(bnd):
        v = result.u[:, i] / b
        idx = np.flatnonzero(np.abs(v) > IDLE_CONTROL)
        signs.append(int(np.sign(v[idx[0]])) if len(idx) else 1)
        cross = [
            float(mid[a] + v[a] / (v[a] - v[c]) * (mid[c] - mid[a]))
            for a, c in zip(idx[:-1], idx[1:], strict=True)
            if np.sign(v[a]) != np.sign(v[c])
        ]
        switches.append(cross)
    free = result.problem.wrap_free(np.asarray(result.free0, float))
    return Guess(switches=switches, tf=result.tf, signs0=signs, free0=[float(v) for v in free])
