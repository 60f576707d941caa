"""The printed cases of the paper, solved by the chain Seed -> STO (``sto case``).

Each case is solved by the global search of :mod:`sto.core.search` from the problem's own
starts (:mod:`sto.arm.search`), plus two explicitly labelled extra starts: the Seed guess
(the output of ``sto seed``) and the paper's printed switch times and tf as a *warm start*
(the paper's own "initial guess" path; its name in ``local_minima`` says "printed"). The
printed values enter nowhere else in the search: ``sto solve`` without a guess and
``sto sweep`` never see them, and the record's ``found_without_printed`` says whether
the search without the printed warm start reaches the same tf.

The record is the best certified minimum, except for Fig. 11, which the paper presents as
a *suboptimal* local minimum beside Fig. 12: there the record is the next-best minimum
found, the lowest tf more than :data:`DISTINCT_TF` above the optimum
(:data:`SUBOPTIMAL_RULE`; the printed tf is not used to choose). Fig. 15's case is not
stated in the paper; :mod:`sto.paper.fig15` identifies it (both of its trajectories are
the certified optima of their end points; the printed "conventional" one lacks a short
shoulder pulse before tf that certification adds, tf 3.4513 against the printed 3.45).
:func:`case_problem` is the problem of each figure.
"""

from __future__ import annotations

import json
import math
import sys

from sto.api import solve
from sto.arm.guess import ArmGuess
from sto.arm.problems import problem_from_spec
from sto.arm.singular import singular_record
from sto.core.search import Start, global_search
from sto.paper.catalog import BEST_FOUND
from sto.paper.published import case_spec, published_case

__all__ = ["solve_case", "case_problem", "SUBOPTIMAL_RULE", "DISTINCT_TF"]

#: minima closer than this in tf are one minimum (a switch pair more or less on a
#: near-singular arc moves tf by ~1e-4)
DISTINCT_TF = 1e-3
#: the rule that picks the record of a case the paper prints as a suboptimal local minimum
SUBOPTIMAL_RULE = (
    "next-best local minimum: the lowest tf more than 1e-3 above the optimum found "
    "(the paper prints this case as a suboptimal local minimum)"
)


def _seed_start(seed_json: str | None) -> list[Start]:
    if not seed_json:
        return []
    with open(seed_json) as fh:
        g = json.load(fh)["guess"]
    free = (g["theta_e0"],) if g.get("theta_e0") is not None else ()
    return [
        Start(
            "seed",
            (tuple(g["ts"]), tuple(g["te"])),
            float(g["tf"]),
            free,
            ((int(g["us0"]), int(g["ue0"])),),
        )
    ]


PRINTED_WARM_START = "printed guess (warm start)"
FOUND_TOL = 1e-6  # relative: the search without printed values found the record's tf


def _printed_start(case, problem) -> list[Start]:
    """The paper's printed switch times and tf, labelled, as the warm start of ``sto
    case`` (none where the paper prints no switch times, Fig. 3)."""
    if not (case.ts and case.te) or problem is None:
        return []
    free = (case.the0_rad,) if problem.k1 and case.the0_rad is not None else ()
    if problem.k1 and not free:
        free = (0.0,)
    signs = ((-1, 1),) if problem.k1 else None  # the canonical signs the printed values fit
    return [Start(PRINTED_WARM_START, (case.ts, case.te), case.tf, free, signs)]


def _found(own, tf: float) -> bool:
    """Whether the search without the printed values has a certified minimum at ``tf``
    (or a faster one)."""
    tfs = [m["tf"] for m in own.local_minima] + ([own.tf] if own.converged else [])
    return any(abs(t - tf) <= FOUND_TOL * tf for t in tfs) or (
        own.converged and own.tf <= tf * (1.0 + FOUND_TOL)
    )


def case_problem(figure: str):
    """The problem ``sto case FIGURE`` solves.

    Parameters
    ----------
    figure : str
        A figure label of the packaged printed table ("3a", "5", ..., "15opt").

    Returns
    -------
    sto.arm.problems.GivenDistance or sto.arm.problems.FixedEndpoints
        The printed case's problem; for Fig. 15, whose case the paper does not state, the
        case identified by :mod:`sto.paper.fig15` (stretched start, shoulder to 45 deg, the
        elbow to -360 deg for the optimum, to 0 deg for the "conventional" trajectory).
    """
    return problem_from_spec(case_spec(figure), where=f"case {figure}")


def solve_case(figure: str, seed_json: str | None = None, progress: bool = False) -> dict:
    """Solve printed case ``figure``; the JSON record (``Solution.to_dict`` + extras)."""
    case = published_case(figure)
    problem = case_problem(figure)
    # the search without the printed values (Seed json start: the Seed program's output)
    own = global_search(
        problem, starts=_seed_start(seed_json) + problem.search_starts(), progress=progress
    )
    sol = own
    printed = _printed_start(case, problem)
    if printed:  # the labelled warm start, solved on its own and merged
        warm = global_search(problem, starts=printed)
        if warm.converged and (not own.converged or warm.tf < own.tf - FOUND_TOL * own.tf):
            warm.local_minima = sorted(own.local_minima + warm.local_minima, key=lambda m: m["tf"])
            sol = warm
        else:
            sol.local_minima = sorted(
                own.local_minima
                + [
                    m
                    for m in warm.local_minima
                    if all(abs(m["tf"] - o["tf"]) > FOUND_TOL * o["tf"] for o in own.local_minima)
                ],
                key=lambda m: m["tf"],
            )
    tf_no_guess = own.tf if own.converged else None
    chosen = BEST_FOUND
    if case.printed_suboptimal and sol.local_minima:
        # the printed suboptimal minimum: the fastest one with another structure
        others = [m for m in sol.local_minima if m["tf"] > sol.tf + DISTINCT_TF]
        if others:  # the printed tf plays no part in the choice
            m = min(others, key=lambda m: m["tf"])
            local = solve(problem, ArmGuess.from_record(m))
            local.local_minima = sol.local_minima
            sol, chosen = local, SUBOPTIMAL_RULE
    rec = sol.to_dict()
    rec.update(
        {
            "figure": figure,
            "local_minima": sol.local_minima,
            "chosen": chosen,
            "seed_start": bool(seed_json),
            "tf_no_guess": tf_no_guess,
            "found_without_printed": _found(own, sol.tf),
            "singular": singular_record(sol) if sol.converged else None,
        }
    )
    if progress:
        print(f"[sto case] {figure}: {chosen}, tf = {sol.tf:.5f}", file=sys.stderr)
    if rec.get("theta_e0") is not None and not math.isfinite(rec["theta_e0"]):
        rec["theta_e0"] = None
    return rec
