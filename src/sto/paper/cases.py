"""The printed cases of the paper, solved by the chain Seed -> STO (``sto case``).

Each case is solved by the global search of :mod:`sto.core.search` with the Seed guess (the
output of ``sto seed``) as one more start. The record is the global optimum, except for
Fig. 11, which the paper presents as a *suboptimal* local minimum beside Fig. 12: there
the record is the local minimum nearest the printed tf with a structure other than the
optimum's. Fig. 15's case is not stated in the paper; :mod:`sto.paper.fig15` identifies it
(both of its trajectories are the certified optima of their end points; the printed
"conventional" one lacks a short shoulder pulse before tf that certification adds, tf
3.4513 against the printed 3.45).
"""

from __future__ import annotations

import json
import math
import sys

from sto.api import solve
from sto.arm.search import template_starts
from sto.core.search import Start, global_search
from sto.core.solution import Guess
from sto.paper.published import published_case

__all__ = ["solve_case"]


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


def solve_case(figure: str, seed_json: str | None = None, progress: bool = False) -> dict:
    """Solve printed case ``figure``; the JSON record (``Solution.to_dict`` + extras)."""
    case = published_case(figure)
    if case.problem == "unstated":
        # Fig. 15: the case identified by sto.paper.fig15 (stretched start, shoulder to 45 deg,
        # elbow -360 deg for the optimum, 0 deg for the "conventional" trajectory)
        from sto.paper.fig15 import fig15_problems

        opt, conv = fig15_problems()
        problem = opt if figure == "15opt" else conv
    else:
        problem = case.build_problem()
    starts = _seed_start(seed_json) + template_starts(problem)
    sol = global_search(problem, seed=False, starts=starts, progress=progress)
    chosen = "global optimum"
    if "suboptimal" in case.note and sol.local_minima:
        others = [m for m in sol.local_minima if m["tf"] > sol.tf + 1e-3]
        if others:
            m = min(others, key=lambda m: abs(m["tf"] - case.tf))
            local = solve(problem, Guess.from_record(m))
            local.local_minima = sol.local_minima
            sol, chosen = local, "local minimum nearest the printed tf (printed: suboptimal)"
    rec = sol.to_dict()
    rec.update(
        {
            "figure": figure,
            "local_minima": sol.local_minima,
            "chosen": chosen,
            "seed_start": bool(seed_json),
        }
    )
    if progress:
        print(f"[sto case] {figure}: {chosen}, tf = {sol.tf:.5f}", file=sys.stderr)
    if rec.get("theta_e0") is not None and not math.isfinite(rec["theta_e0"]):
        rec["theta_e0"] = None
    return rec
