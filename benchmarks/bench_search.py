"""The no-guess search per distance, its Seed and STO parts, and STO vs Seed alone.

For D = 0.5, 1.4, 2.6, 3.9 (mu = 1): median wall time of ``sto.solve(problem)`` (the
global search), of the Seed runs it contains, and of the STO solves. Then the paper's
comparison with a continuous-function method ("as much as 100 times faster"): the time of
STO started from the Seed guess (to |Psi| <= 1e-8) against the Seed program alone run to
the same tf accuracy, refining its grid (N = 100, 200, 400, ...) until its tf is within
TF_ACCURACY of the STO optimum (the penalised problem never reaches STO's 1e-8).

    python benchmarks/bench_search.py [--repeat 3]
    python benchmarks/bench_search.py --sweep-points [--every 1]
    python benchmarks/bench_search.py --sweep-points --ab sto.core.methods:ORDERING_PATIENCE 0 8

``--sweep-points``: the no-guess ``sto.solve`` (in process, after a warm-up) at every
``--every``-th of the 120 points of the three sweeps of config/config.yaml (mu = 1 and 2
with unit bounds, mu = 1 with us_max = 0.5; D = 0.1 ... 4.0): median and max wall time
(targets 1 s and 5 s).

``--ab MODULE:NAME A B``: the same points solved twice each, with the module constant
set to A and to B (Python literals), the order alternated from point to point, in one
process: the only comparison of two variants that this machine's two speeds (about 1.7x
apart, switching within minutes) leave fair. Prints both tf (flagging any that differ by
more than 1e-6) and both times, then median and max of each.
"""

from __future__ import annotations

import argparse
import ast
import importlib
import platform
import statistics
import time

import sto
from sto.arm.search import seed_start
from sto.arm.seed import seed
from sto.core.search import global_search

DISTANCES = (0.5, 1.4, 2.6, 3.9)
TF_ACCURACY = 1e-3


def median_time(fn, repeat):
    out, times = None, []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


SWEEP_SETS = ((1.0, 1.0, 1.0), (2.0, 1.0, 1.0), (1.0, 0.5, 1.0))


def points(every: int):
    """(k, mu, us_max, ue_max, D) of every ``every``-th sweep point, k counting from 1."""
    k = 0
    for mu, us, ue in SWEEP_SETS:
        for i in range(1, 41):
            k += 1
            if (k - 1) % every == 0:
                yield k, mu, us, ue, round(0.1 * i, 9)


def sweep_points(every: int) -> None:
    """Median and max of the no-guess solve over the sweep points."""
    sto.solve(sto.GivenDistance(sto.TwoLinkArm(), 1.0))  # warm-up (numba caches)
    times, worst = [], (0.0, None)
    print("| mu | us_max | D | tf | certified | s |")
    print("|---|---|---|---|---|---|")
    for _, mu, us, ue, D in points(every):
        t0 = time.perf_counter()
        sol = sto.solve(sto.GivenDistance(sto.TwoLinkArm(mu, us, ue), D))
        dt = time.perf_counter() - t0
        times.append(dt)
        worst = max(worst, (dt, (mu, us, D)))
        print(f"| {mu:g} | {us:g} | {D:g} | {sol.tf:.6f} | {sol.converged} | {dt:.2f} |")
    print(
        f"\n{len(times)} points: median {statistics.median(times):.2f} s, "
        f"max {worst[0]:.2f} s at (mu, us_max, D) = {worst[1]}"
    )


def ab_points(target: str, values: list, every: int) -> None:
    """:func:`sweep_points` for two values of a module constant, paired per point."""
    module, name = target.split(":")
    mod = importlib.import_module(module)
    getattr(mod, name)  # fail early on a wrong name
    vals = [ast.literal_eval(v) for v in values]
    sto.solve(sto.GivenDistance(sto.TwoLinkArm(), 1.0))  # warm-up
    times: dict[int, list] = {0: [], 1: []}
    print(f"| mu | us_max | D | tf ({vals[0]!r}) | tf ({vals[1]!r}) | s | s |")
    print("|---|---|---|---|---|---|---|")
    for k, mu, us, ue, D in points(every):
        tf, dt = {}, {}
        for j in (0, 1) if k % 2 else (1, 0):
            setattr(mod, name, vals[j])
            t0 = time.perf_counter()
            tf[j] = sto.solve(sto.GivenDistance(sto.TwoLinkArm(mu, us, ue), D)).tf
            dt[j] = time.perf_counter() - t0
            times[j].append(dt[j])
        flag = " **differ**" if abs(tf[0] - tf[1]) > 1e-6 else ""
        print(
            f"| {mu:g} | {us:g} | {D:g} | {tf[0]:.6f} | {tf[1]:.6f}{flag} | "
            f"{dt[0]:.2f} | {dt[1]:.2f} |",
            flush=True,
        )
    for j in (0, 1):
        print(
            f"{name} = {vals[j]!r}: median {statistics.median(times[j]):.2f} s, "
            f"max {max(times[j]):.2f} s, {sum(t > 5 for t in times[j])} points above 5 s"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--sweep-points", action="store_true")
    ap.add_argument("--every", type=int, default=1)
    ap.add_argument("--ab", nargs=3, metavar=("MODULE:NAME", "A", "B"))
    a = ap.parse_args()
    if a.ab:
        ab_points(a.ab[0], a.ab[1:], a.every)
        return
    if a.sweep_points:
        sweep_points(a.every)
        return
    arm = sto.TwoLinkArm()
    print(
        f"# {platform.node()} {platform.machine()}, python {platform.python_version()}, "
        f"{time.strftime('%Y-%m-%d')}"
    )
    print(
        "| D | search s | Seed part s | STO part s | tf | Seed alone to 1e-3 (N, s) "
        "| STO from Seed s | ratio |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for D in DISTANCES:
        p = sto.GivenDistance(arm, D)
        global_search(p)  # warm-up (numba caches)
        t_search, sol = median_time(lambda p=p: global_search(p), a.repeat)
        t_seed, starts = median_time(lambda p=p: seed_start(p), a.repeat)
        t_sto, _ = median_time(lambda p=p, s=starts: global_search(p, starts=s), a.repeat)
        guess = seed(p).guess()
        t_from_seed, warm = median_time(lambda p=p, g=guess: sto.solve(p, g), a.repeat)
        N, t_alone = 100, None
        while N <= 1600:
            t_alone, rs = median_time(lambda p=p, N=N: seed(p, N=N), 1)
            if abs(rs.tf - sol.tf) <= TF_ACCURACY:
                break
            N *= 2
        ratio = t_alone / t_from_seed if t_alone else float("nan")
        print(
            f"| {D} | {t_search:.2f} | {t_seed:.2f} | {t_sto:.2f} | {sol.tf:.5f} | "
            f"N={N}: {t_alone:.3f} | {t_from_seed * 1e3:.1f} ms ({warm.tf:.5f}) | "
            f"{ratio:.0f}x |"
        )


if __name__ == "__main__":
    main()
