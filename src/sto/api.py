"""``sto.solve``: one call from a problem and a guess to a certified solution."""

from __future__ import annotations

import time

import numpy as np

from .pontryagin import Tolerances
from .problems import D_MAX, GivenDistance, Problem, stretched_equivalents
from .simulate import H_MAX, Structure
from .solution import Guess, Solution
from .sto import DEFAULT_METHOD, METHODS, StructureResult, sign_patterns, solve_structure
from .symmetry import canonical

__all__ = ["solve", "best_result"]


def best_result(results: list[StructureResult]) -> StructureResult:
    """The certified result with the lowest tf; without one, the least failed."""
    ok = [r for r in results if r.certificate.passed]
    if ok:
        return min(ok, key=lambda r: r.tf)
    return min(
        results, key=lambda r: (len(r.certificate.failed), r.certificate.terminal_residual, r.tf)
    )


def _status(cert) -> str:
    return "converged" if cert.passed else "not converged: " + ", ".join(cert.failed)


def to_solution(
    result: StructureResult,
    seconds: float,
    tol: Tolerances,
    h_max: float = H_MAX,
    use_canonical: bool = True,
) -> Solution:
    """Wrap a structure result, in the canonical form of :mod:`sto.symmetry`."""
    problem, st, z = result.problem, result.structure, result.z
    ev, cert, hist = result.evaluation, result.certificate, result.history
    name = "identity"
    if use_canonical:
        name, st2, z2 = canonical(problem, st, z, ev.xf)
        if name != "identity":
            # the image is exact, its RK4 grid is not: polish it on its own grid (one or
            # two SQP iterations), keeping the structure
            polished = solve_structure(
                problem, st2, z2, method="newton", tol=tol, h_max=h_max, insert=False
            )
            st, z = polished.structure, polished.z
            ev, hist = polished.evaluation, polished.history
            cert = polished.certificate
            if "optimizer" in result.certificate.failed and "optimizer" not in cert.failed:
                cert.failed.append("optimizer")
    return Solution(
        problem=problem,
        structure=st,
        z=np.asarray(z, float),
        status=_status(cert),
        certificate=cert,
        iterations=result.iterations,
        evaluations=result.evaluations,
        method=result.method,
        seconds=seconds,
        message=result.message,
        history=hist,
        log=result.log,
        n_grid=ev.extra["n_grid"],
        transform=name,
    )


def solve(
    problem: Problem,
    guess: Guess | None = None,
    method: str = DEFAULT_METHOD,
    tol: Tolerances = Tolerances(),
    h_max: float = H_MAX,
    insert: bool = True,
    use_canonical: bool = True,
    options: dict | None = None,
    **search_options,
) -> Solution:
    """Minimum-time solution of ``problem`` from ``guess``.

    Parameters
    ----------
    problem : :class:`sto.GivenDistance`, :class:`sto.FixedEndpoints` or any
        :class:`sto.problems.Problem`.
    guess : switch times, tf and optionally theta_e0 and the initial signs. Without
        initial signs every sign pattern is tried and the best certified result kept.
        Without a guess, the global search of :mod:`sto.search` runs (Seed + STO).
    method : ``"newton"`` (SQP, the default: fewer evaluations) or ``"gradient"`` (the
        paper's Eqs 28-30).
    tol : pass marks of the certificate.
    h_max : largest RK4 step.
    insert : insert switch pairs where Eq. (21) is violated (singular-arc approximation).
    use_canonical : report given-distance solutions in the canonical form.
    options : passed to the method (e.g. ``W``, ``V``, ``b`` of Eqs 28-30).
    """
    if method not in METHODS:
        from .errors import InputError

        raise InputError("method", f"must be one of {', '.join(METHODS)}", method)
    if guess is None:
        from .search import global_search

        return global_search(problem, method=method, tol=tol, h_max=h_max, **search_options)
    t0 = time.perf_counter()
    if isinstance(problem, GivenDistance) and problem.D >= D_MAX:
        # D = 4: the distance condition is degenerate (its gradient vanishes at the fully
        # stretched arm); solve the equivalent fixed-end-point problems instead.
        sols = [
            solve(p, guess, method, tol, h_max, insert, use_canonical, options)
            for p in stretched_equivalents(problem)
        ]
        ok = [s for s in sols if s.converged] or sols
        best = min(ok, key=lambda s: s.tf)
        best.message += "; D = 4 solved as the equivalent fixed-end-point problem"
        best.seconds = time.perf_counter() - t0
        return best
    lists, signs, p0, tf = guess.resolve(problem)
    patterns = [signs] if signs is not None else sign_patterns(problem.system.m)
    results = []
    for sg in patterns:
        st = Structure(tuple(sg), tuple(len(s) for s in lists), problem.k1)
        z0 = Structure.pack(lists, p0, tf)
        results.append(
            solve_structure(
                problem, st, z0, method=method, tol=tol, h_max=h_max, insert=insert, options=options
            )
        )
    best = best_result(results)
    return to_solution(best, time.perf_counter() - t0, tol, h_max, use_canonical)
