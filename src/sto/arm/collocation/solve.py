"""Solving the two problems: every start on the mesh (coarse first when there are several),
the best refined, and the :class:`CollocationResult`.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sto.arm.collocation.nlp import (
    DEFAULT_N,
    DEFAULT_SUBSTEPS,
    TF_BOUNDS,
    THETA_E,
    THETA_S,
    _bounds,
    _build_solver,
    _Layout,
)
from sto.arm.collocation.starts import _initial_point, _scaled, default_starts
from sto.arm.geometry import D_MAX
from sto.arm.spec import ProblemKind
from sto.arm.symbolic import distance
from sto.core.collocation.solve import N_COARSE  # one home: the generic collocation's
from sto.errors import InputError, check_number

__all__ = ["CollocationResult", "solve_given_distance", "solve_fixed_endpoints", "N_COARSE"]


_TIE_TOL = 1e-6


_REFINE_RTOL = 5e-3


_REFINE_MAX = 2


@dataclass
class CollocationResult:
    """Outcome of a direct-transcription solve.

    Attributes
    ----------
    tf : minimum time found.
    theta_e0 : initial elbow angle (free in the given-distance problem, given otherwise).
    success : IPOPT converged (``Solve_Succeeded`` or ``Solved_To_Acceptable_Level``) and
        the constraint violation is below 1e-6.
    status : IPOPT return status.
    N : number of mesh intervals.
    seconds : wall-clock seconds of the whole call (all starts, including the one-off
        construction of the solver for a new ``N``).
    iterations : IPOPT iterations of the returned start.
    t : (N+1,) node times.
    x : (N+1, 4) states (omega_s, omega_e, theta_e, theta_s) at the nodes.
    u : (N, 2) controls (u_s, u_e) per interval.
    start : name of the start that produced the result.
    problem : the problem data (``kind``, ``D`` or ``theta0``/``thetaf``, ``mu``,
        ``us_max``, ``ue_max``, ``substeps``), used by :func:`mesh_error_estimate`.
    constraint_violation : max absolute equality-constraint residual at the solution.
    starts_summary : (start name, tf, IPOPT status) of every start tried.
    """

    tf: float
    theta_e0: float
    success: bool
    status: str
    N: int
    seconds: float
    iterations: int
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    start: str
    problem: dict[str, Any] = field(default_factory=dict)
    constraint_violation: float = math.nan
    starts_summary: list[tuple[str, float, str]] = field(default_factory=list)

    @property
    def final_distance(self) -> float:
        """Corrected Eq. (5) evaluated at the solution (theta_s(0) = 0 assumed)."""
        return float(distance(self.x[0, THETA_E], self.x[-1, THETA_S], self.x[-1, THETA_E]))


def _solve_start(
    problem: dict[str, Any],
    N: int,
    name: str,
    guess: dict[str, Any],
    warm: bool = False,
) -> CollocationResult:
    """Solve from one start (``warm``: a near-optimal one); never raises on solver
    failure."""
    t0 = time.perf_counter()
    kind = problem["kind"]
    lay = _Layout(N)
    if kind == ProblemKind.GIVEN_DISTANCE:
        the0 = float(guess.get("theta_e0", 0.2))
        x0 = np.array([0.0, 0.0, the0, 0.0])
    else:
        th0 = problem["theta0"]
        x0 = np.array([0.0, 0.0, th0[1], th0[0]])
    tf, X, U = _initial_point(guess, x0, N, problem)
    tf = min(max(tf, TF_BOUNDS[0]), TF_BOUNDS[1])
    lbx, ubx = _bounds(problem, N)
    w0 = np.clip(lay.pack(tf, X, U), lbx, ubx)
    solver = _build_solver(
        kind,
        N,
        problem["substeps"],
        warm,
        problem.get("expand", False),
        problem.get("compiled"),
        problem.get("max_iter"),
    )
    ng = solver.size1_out("g")
    p = [problem["mu"], problem.get("D", 0.0)]
    sol = solver(x0=w0, lbx=lbx, ubx=ubx, lbg=np.zeros(ng), ubg=np.zeros(ng), p=p)
    stats = solver.stats()
    w = np.array(sol["x"]).ravel()
    g = np.array(sol["g"]).ravel()
    viol = float(np.max(np.abs(g))) if g.size else 0.0
    viol = max(viol, float(np.max(lbx - w)), float(np.max(w - ubx)), 0.0)
    tf, X, U = lay.unpack(w)
    if kind == ProblemKind.GIVEN_DISTANCE:
        # Eqs (1)-(5) depend on theta_e only through sin and cos: shift the elbow angle by
        # a multiple of 2 pi so that theta_e0 lies in [-pi, pi)
        X[:, THETA_E] -= 2.0 * math.pi * math.floor((X[0, THETA_E] + math.pi) / (2.0 * math.pi))
    status = str(stats.get("return_status", "unknown"))
    ok = bool(stats.get("success", False)) and viol < 1e-6
    return CollocationResult(
        tf=tf,
        theta_e0=float(X[0, THETA_E]),
        success=ok,
        status=status,
        N=N,
        seconds=time.perf_counter() - t0,
        iterations=int(stats.get("iter_count", -1)),
        t=np.linspace(0.0, tf, N + 1),
        x=X,
        u=U,
        start=name,
        problem=dict(problem),
        constraint_violation=viol,
    )


def _solve(
    problem: dict[str, Any],
    N: int,
    guess: dict[str, Any] | None,
    starts: Sequence[dict[str, Any]] | None,
) -> CollocationResult:
    t0 = time.perf_counter()
    cands: list[tuple[str, dict[str, Any], bool]] = []  # (name, start, warm)
    if guess is not None:
        cands.append((str(guess.get("name", "guess")), guess, True))
    for i, s in enumerate(starts or []):
        cands.append((str(s.get("name", f"starts[{i}]")), s, False))
    if not cands:
        # the default starts are for mu = 1 and unit bounds; stretch their times by
        # sqrt(inertia / torque): (4/3 + mu) is the shoulder inertia (mass matrix, erratum
        # 1) and the larger bound sets the pace (the paper: halving only u_s costs ~5%)
        factor = math.sqrt(
            (4.0 / 3.0 + problem["mu"]) / (7.0 / 3.0) / max(problem["us_max"], problem["ue_max"])
        )
        kw = (
            {"D": problem["D"]}
            if problem["kind"] == ProblemKind.GIVEN_DISTANCE
            else {"theta0": problem["theta0"], "thetaf": problem["thetaf"]}
        )
        cands = [
            (s["name"], _scaled(s, factor), False) for s in default_starts(problem["kind"], **kw)
        ]
    if len(cands) == 1 or N <= N_COARSE:
        results = [_solve_start(problem, N, name, g, warm) for name, g, warm in cands]
        summary = [(r.start, r.tf, r.status) for r in results]
    else:
        # multi-start: all starts on the coarse mesh, then the best distinct ones refined
        coarse = [_solve_start(problem, N_COARSE, name, g, warm) for name, g, warm in cands]
        summary = [(f"{r.start}@N={N_COARSE}", r.tf, r.status) for r in coarse]
        ok = [r for r in coarse if r.success] or coarse
        tf_min = min(r.tf for r in ok)
        chosen: list[CollocationResult] = []
        for r in ok:  # in start order
            if r.tf <= tf_min * (1.0 + _REFINE_RTOL) and all(
                abs(r.tf - c.tf) > _TIE_TOL for c in chosen
            ):
                chosen.append(r)
        chosen = sorted(chosen, key=lambda r: r.tf)[:_REFINE_MAX]
        chosen = [r for r in ok if any(r is c for c in chosen)]  # start order for ties
        results = [_solve_start(problem, N, r.start, _warm_from(r), True) for r in chosen]
        summary += [(r.start, r.tf, r.status) for r in results]
    ok = [r for r in results if r.success]
    if ok:
        # ties (mirror images, time-reversed twins) go to the earliest start: stable picks
        tf_min = min(r.tf for r in ok)
        best = next(r for r in ok if r.tf <= tf_min + _TIE_TOL)
    else:
        best = min(results, key=lambda r: (r.constraint_violation, r.tf))
    best.seconds = time.perf_counter() - t0
    best.starts_summary = summary
    return best


def _warm_from(result: CollocationResult) -> dict[str, Any]:
    """A warm start (internal ``u`` form) from the controls of a previous result."""
    return {
        "tf": result.tf,
        "theta_e0": result.theta_e0,
        "u": (result.t, result.u),
        "name": result.start,
    }


def _check_common(mu: float, us_max: float, ue_max: float, N: int, substeps: int) -> None:
    """Validate the common inputs (:class:`sto.errors.InputError`, a ValueError)."""
    check_number("mu", mu, lo=0.0)  # mu = 0: no tip mass (the atlas's first row)
    check_number("us_max", us_max, lo=0.0, lo_open=True)
    check_number("ue_max", ue_max, lo=0.0, lo_open=True)
    if isinstance(N, bool) or int(N) != N or N < 2:
        raise InputError("N", "must be an integer >= 2", N)
    if isinstance(substeps, bool) or int(substeps) != substeps or substeps < 1:
        raise InputError("substeps", "must be an integer >= 1", substeps)


def solve_given_distance(
    D: float,
    mu: float = 1.0,
    us_max: float = 1.0,
    ue_max: float = 1.0,
    N: int = DEFAULT_N,
    guess: dict[str, Any] | None = None,
    starts: Sequence[dict[str, Any]] | None = None,
    *,
    substeps: int = DEFAULT_SUBSTEPS,
    expand: bool = False,
    compiled: str | os.PathLike | None = None,
    max_iter: int | None = None,
) -> CollocationResult:
    """Minimum time for the tip to travel the distance ``D``, rest to rest.

    theta_s(0) = 0, theta_e(0) and the final angles are free, and the terminal condition
    is the corrected Eq. (5) (erratum 2) = ``D``.

    Parameters
    ----------
    D : distance in link lengths, 0 < D <= 4 (at D = 4 the terminal condition is
        degenerate: its gradient vanishes at the fully stretched configurations).
    mu : tip mass over link mass M/m (erratum 1), > 0.
    us_max, ue_max : bounds of the shoulder and elbow controls, > 0.
    N : number of mesh intervals (>= 2). With several starts and ``N > N_COARSE`` the
        starts are solved on ``N_COARSE`` intervals and the best (up to two distinct ones
        within 0.5% of the best tf) are refined on ``N``.
    guess : warm start, a bang-bang description (see the module docstring). If given,
        only this start (plus ``starts``) is solved.
    starts : list of guess dicts to try; the best successful result is returned.
    substeps : RK4 steps per mesh interval.
    expand : build the solver as one SX graph (:func:`_build_solver`): slower to build,
        faster to solve; for many solves of one size.
    compiled : a directory: the solver compiled to machine code, built once and kept
        there (:func:`_compiled_solver`); for many solves of one size across processes
        (the sweep audit).
    max_iter : IPOPT's iteration limit per start (default 1000); a start that needs
        more fails.

    Returns
    -------
    CollocationResult
        The best successful start (ties within 1e-6 go to the earliest start); if none
        succeeded, the one with the smallest constraint violation (``success`` False).

    Raises
    ------
    sto.errors.InputError
        (a ValueError) for D outside (0, 4], negative mu, non-positive bounds, bad N.
    """
    D = check_number("D", D, lo=0.0, hi=D_MAX, lo_open=True)
    _check_common(mu, us_max, ue_max, N, substeps)
    problem = {
        "kind": ProblemKind.GIVEN_DISTANCE,
        "D": float(D),
        "mu": float(mu),
        "us_max": float(us_max),
        "ue_max": float(ue_max),
        "substeps": int(substeps),
        "expand": bool(expand),
        "compiled": None if compiled is None else str(compiled),
        "max_iter": None if max_iter is None else int(check_number("max_iter", max_iter, lo=1)),
    }
    return _solve(problem, int(N), guess, starts)


def solve_fixed_endpoints(
    theta0: Sequence[float],
    thetaf: Sequence[float],
    mu: float = 1.0,
    us_max: float = 1.0,
    ue_max: float = 1.0,
    N: int = DEFAULT_N,
    guess: dict[str, Any] | None = None,
    starts: Sequence[dict[str, Any]] | None = None,
    *,
    substeps: int = DEFAULT_SUBSTEPS,
    expand: bool = False,
    compiled: str | os.PathLike | None = None,
    max_iter: int | None = None,
) -> CollocationResult:
    """Minimum time between given joint angles, rest to rest.

    Parameters
    ----------
    theta0, thetaf : (theta_s, theta_e) in radians at t = 0 and t = tf (the paper's
        Eq. (36) is ``theta0 = (0, 0)``, ``thetaf = (radians(135), radians(-360))``).
    mu, us_max, ue_max, N, guess, starts, substeps, expand, compiled, max_iter : as in
        :func:`solve_given_distance`
        (``theta_e0`` of a guess is ignored: it is given by ``theta0``).

    Returns
    -------
    CollocationResult
    """
    if len(theta0) != 2 or len(thetaf) != 2:
        raise InputError("theta0/thetaf", "must be (theta_s, theta_e) pairs", (theta0, thetaf))
    for name, pair in (("theta0", theta0), ("thetaf", thetaf)):
        for v in pair:
            check_number(name, v)
    _check_common(mu, us_max, ue_max, N, substeps)
    problem = {
        "kind": ProblemKind.FIXED_ENDPOINTS,
        "theta0": (float(theta0[0]), float(theta0[1])),
        "thetaf": (float(thetaf[0]), float(thetaf[1])),
        "mu": float(mu),
        "us_max": float(us_max),
        "ue_max": float(ue_max),
        "substeps": int(substeps),
        "expand": bool(expand),
        "compiled": None if compiled is None else str(compiled),
        "max_iter": None if max_iter is None else int(check_number("max_iter", max_iter, lo=1)),
    }
    return _solve(problem, int(N), guess, starts)
