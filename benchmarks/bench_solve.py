"""Median wall time of a warm-started solve of each published case (issue: core solver).

Warm start: the printed switch times, tf and theta_e0 with the canonical initial signs
(u_s(0) = -1, u_e(0) = +1). One process, one warm-up solve per case and method (numba
compilation, caches), then ``--repeat`` timed solves; the median is reported.

    python benchmarks/bench_solve.py [--repeat 20] [--method newton gradient]
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import time

import sto
from sto.paper.published import published_cases

FIG3_GUESSES = {
    "3a": sto.Guess(ts=[1.8, 3.8], te=[0.66, 2.7], tf=4.0, us0=1, ue0=-1),
    "3b": sto.Guess(ts=[0.9, 1.5, 2.1], te=[1.5], tf=3.0, us0=1, ue0=-1),
}


def cases():
    for c in published_cases():
        if c.problem == "given_distance":
            yield c.figure, c.build_problem(), c.guess()
        elif c.problem == "fixed_endpoints":
            p = sto.FixedEndpoints(
                sto.TwoLinkArm(), (0.0, 0.0), (math.radians(c.ths_f_deg), math.radians(c.the_f_deg))
            )
            yield c.figure, p, FIG3_GUESSES[c.figure]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--method", nargs="+", default=["newton", "gradient"])
    a = ap.parse_args()
    print(
        f"# {platform.node()} {platform.processor() or platform.machine()}, "
        f"python {platform.python_version()}, {time.strftime('%Y-%m-%d')}"
    )
    print(f"{'figure':>7} {'method':>9} {'median ms':>10} {'min ms':>8} {'tf':>9} status")
    for method in a.method:
        for fig, problem, guess in cases():
            sol = sto.solve(problem, guess, method=method)  # warm-up
            times = []
            for _ in range(a.repeat):
                t0 = time.perf_counter()
                sol = sto.solve(problem, guess, method=method)
                times.append(time.perf_counter() - t0)
            print(
                f"{fig:>7} {method:>9} {1e3 * statistics.median(times):10.2f} "
                f"{1e3 * min(times):8.2f} {sol.tf:9.5f} {sol.status}"
            )


if __name__ == "__main__":
    main()
