"""The stability harness (issue 30): the same solves, their outcomes as JSON.

Run it once per environment variant (a BLAS kernel, a thread count, numba's CPU, a start
perturbed by a relative 1e-9) and compare the outputs with :func:`compare`: the same
status word and switch counts, tf within :data:`TF_TOL`, everywhere. The variants that
the environment decides (OpenBLAS's kernel, numba's target CPU) must be set before the
process starts, so each variant is a process of its own; tests/e2e/test_stability.py runs
them.

    python tests/stability/harness.py --out default.json
    OPENBLAS_CORETYPE=Prescott python tests/stability/harness.py --out prescott.json
    python tests/stability/harness.py --perturb 1e-9 --out perturbed.json
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

TF_TOL = 1e-8  # tf of one solve under two variants: the same minimum to this

#: the solves of the solver's unit tests (tests/unit/test_sto.py), given as
#: (name, mu, us_max, D, guess fields)
UNIT_SOLVES = (
    ("minimum_principle_d38", 1.0, 0.5, 3.8, dict(ts=[1.59], te=[1.57], tf=3.18, theta_e0=0.03)),
    ("one_switch_d15", 1.0, 1.0, 1.5, dict(ts=[1.1], te=[0.6], tf=2.24, theta_e0=0.08)),
    ("insertion_d39", 1.0, 1.0, 3.9, dict(ts=[1.44], te=[1.46], tf=2.91, theta_e0=-0.21)),
)
#: no-guess searches at sweep and atlas points nobody printed: (mu, us_max, D), over the
#: regimes of Figs 4, 10 and 13 and the atlas (one switch, two shoulder switches,
#: symmetric, singular; mu 0.6-3, shoulder bound 0.5-1.5)
SEARCH_POINTS = (
    (1.0, 1.0, 0.9),
    (1.0, 1.0, 2.2),
    (2.0, 1.0, 3.0),
    (1.0, 0.5, 2.6),
    (1.0, 0.5, 3.5),
    (0.6, 1.0, 3.3),
    (3.0, 1.0, 1.7),
    (1.5, 1.5, 2.4),
)


def _perturbed(guess, rel: float, rng):
    """``guess`` with every number multiplied by 1 + rel * (+-1), signs drawn by ``rng``
    (the same draws, in the same order, as before the generic Guess)."""
    import sto

    def f(v):
        return None if v is None else float(v) * (1.0 + rel * rng.choice((-1.0, 1.0)))

    ts, te = [f(v) for v in guess.ts], [f(v) for v in guess.te]
    tf, theta_e0 = f(guess.tf), f(guess.theta_e0)
    return sto.Guess(ts=ts, te=te, tf=tf, theta_e0=theta_e0, us0=guess.us0, ue0=guess.ue0)


def _outcome(sol) -> dict:
    return {
        "status": sol.status,
        "counts": [len(s) for s in sol.switches],
        "tf": float(sol.tf),
    }


def solves(perturb: float = 0.0, seed: int = 30):
    """(name, thunk) of every solve of the harness; ``perturb``: relative change of every
    number of a guess (the searches take no guess and are not perturbed)."""

    import sto
    from sto.paper.cases import case_problem
    from sto.paper.published import published_cases

    rng = np.random.default_rng(seed)
    out = []
    for case in published_cases():
        problem = case.build_problem()
        if problem is None or not (case.ts and case.te):  # Fig. 3 prints no switch times
            continue
        g = _perturbed(case.guess(), perturb, rng) if perturb else case.guess()
        out.append((f"fig{case.figure}", lambda p=problem, g=g: sto.solve(p, g)))
        # without the initial signs (as README's first example): every pattern is tried
        g = sto.Guess(ts=g.ts, te=g.te, tf=g.tf, theta_e0=g.theta_e0)
        out.append((f"fig{case.figure}_no_signs", lambda p=problem, g=g: sto.solve(p, g)))
    if not perturb:  # every printed case from no guess: the search
        for case in published_cases():
            problem = case_problem(case.figure)
            out.append((f"fig{case.figure}_no_guess", lambda p=problem: sto.solve(p)))
    for name, mu, us_max, D, fields in UNIT_SOLVES:
        problem = sto.GivenDistance(sto.TwoLinkArm(mu, us_max), D)
        g = sto.Guess(**fields, us0=-1, ue0=1)
        g = _perturbed(g, perturb, rng) if perturb else g
        out.append((name, lambda p=problem, g=g: sto.solve(p, g)))
    if not perturb:
        for mu, us_max, D in SEARCH_POINTS:
            problem = sto.GivenDistance(sto.TwoLinkArm(mu, us_max), D)
            out.append((f"search_mu{mu}_us{us_max}_D{D}", lambda p=problem: sto.solve(p)))
    return out


def run(perturb: float = 0.0) -> dict:
    """Every solve's outcome, by name."""
    return {name: _outcome(thunk()) for name, thunk in solves(perturb)}


def compare(a: dict, b: dict, tf_tol: float = TF_TOL) -> list[str]:
    """The differences between two runs' outcomes (names only in both are compared)."""
    diffs = []
    for name in sorted(set(a) & set(b)):
        x, y = a[name], b[name]
        if x["status"] != y["status"] or x["counts"] != y["counts"]:
            diffs.append(f"{name}: {x['status']} {x['counts']} != {y['status']} {y['counts']}")
        elif abs(x["tf"] - y["tf"]) > tf_tol:
            diffs.append(f"{name}: tf {x['tf']!r} != {y['tf']!r}")
    return diffs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, help="JSON file of the outcomes")
    ap.add_argument("--perturb", type=float, default=0.0, help="relative change of the guesses")
    args = ap.parse_args(argv)
    with open(args.out, "w") as fh:
        json.dump(run(args.perturb), fh, indent=1, sort_keys=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
