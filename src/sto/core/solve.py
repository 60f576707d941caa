"""``solve``: one call from a problem and a guess to a certified solution, any system."""

from __future__ import annotations

import time

from sto.core.blas import one_blas_thread
from sto.core.optimize import DEFAULT_METHOD, METHODS, RESTORE_STALL, Outcome, solve_structure
from sto.core.pontryagin import Tolerances
from sto.core.problem import Problem
from sto.core.search import best_result, global_search, to_solution
from sto.core.simulate import H_MAX, Structure
from sto.core.solution import Guess, Solution
from sto.errors import InputError

__all__ = ["solve"]


@one_blas_thread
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
        :class:`sto.core.problem.Problem`.
    guess : a :class:`Guess`: switch times per control, tf and optionally the free
        initial values and the initial signs. Without initial signs the patterns of
        :meth:`Problem.sign_patterns` are tried and the best certified result kept; a
        pattern whose start cannot be restored onto Psi = 0 is not a start of that
        pattern and is dropped (as is one whose restoration stalls,
        :data:`sto.core.methods.RESTORE_STALL`), unless no pattern gives a certified
        result (then they are solved again with the whole restoration and the SLSQP
        fallback from where it stopped).
        Without a guess, the search of :mod:`sto.core.search` runs from the
        problem's own starts (:meth:`Problem.search_starts`).
    method : ``"newton"`` (Newton-KKT with the exact Hessian, SLSQP fallback; the
        default), ``"slsqp"`` (quasi-Newton SQP) or ``"gradient"`` (the
        paper's Eqs 28-30).
    tol : pass marks of the certificate.
    h_max : largest RK4 step. A converged solve that fails only the checks of the
        costate conditions, whose RK4 error falls as h^4
        (:data:`sto.core.pontryagin.GRID_CHECKS`), is solved again on h_max / 2 and
        h_max / 4 and kept on the first grid where it passes (``sol.n_grid``).
    insert : insert switch pairs where Eq. (21) is violated (singular-arc approximation).
    use_canonical : report solutions in the problem's canonical form (:meth:`Problem.canonical`).
    options : passed to the method (e.g. ``W``, ``V``, ``b`` of Eqs 28-30).
    """
    if method not in METHODS:
        raise InputError("method", f"must be one of {', '.join(METHODS)}", method)
    if guess is None:
        return global_search(problem, method=method, tol=tol, h_max=h_max, **search_options)
    t0 = time.perf_counter()
    equivalents = problem.equivalents()
    if equivalents:  # the problem's own conditions are degenerate; it names equivalent ones
        args = (guess, method, tol, h_max, insert, use_canonical, options)
        return _best_equivalent(problem, [solve(p, *args) for p in equivalents], t0)
    lists, signs, p0, tf = guess.resolve(problem)
    z0 = Structure.pack(lists, p0, tf)

    def from_signs(sg, cascade: bool):
        st = Structure(tuple(sg), tuple(len(s) for s in lists), problem.k1)
        kw = dict(options or {})
        if not cascade and method == "newton":
            kw["unrestored"] = False  # and a restoration that stalls is given up
            kw["restore_stall"] = RESTORE_STALL
        return solve_structure(
            problem, st, z0, method=method, tol=tol, h_max=h_max, insert=insert, options=kw
        )

    if signs is not None:
        results = [from_signs(signs, cascade=True)]
    else:
        # a wrong pattern's start is far from Psi = 0; where the restoration cannot reach
        # it, the SLSQP fallback wanders from there to wherever the rounding of the
        # machine takes it (issue 30): that pattern is dropped while another one succeeds
        patterns = problem.sign_patterns()
        results = [from_signs(sg, cascade=False) for sg in patterns]
        if not any(r.certificate.passed for r in results):
            results = [
                from_signs(sg, cascade=True) if r.outcome is Outcome.RESTORATION_FAILED else r
                for sg, r in zip(patterns, results, strict=True)
            ]
    best = best_result(results)
    return to_solution(best, time.perf_counter() - t0, tol, h_max, use_canonical)


def _best_equivalent(problem: Problem, sols: list[Solution], t0: float) -> Solution:
    """The fastest converged solution of the problems equivalent to ``problem`` (all of
    them where none converged), its message noting the equivalence."""
    ok = [s for s in sols if s.converged] or sols
    best = min(ok, key=lambda s: s.tf)
    best.message += "; " + problem.equivalents_note(merged=False)
    best.seconds = time.perf_counter() - t0
    return best
