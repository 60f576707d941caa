"""Median wall time of a warm-started solve of each published case (issue 13).

Warm start: the printed switch times, tf and theta_e0 with the canonical initial signs
(u_s(0) = -1, u_e(0) = +1; Fig. 3: the guesses below). One process, one warm-up solve per
case and method (numba compilation, the compiled second-derivative kernels, caches), then
``--repeat`` rounds of one timed solve of each case in turn (a machine that changes speed
during the run slows every case alike); the median is reported, with the machine's
calibration (:func:`bench_atlas.calibration`) before and after. In the same run:

- ``cpu ms``: the median CPU time of this process for the same solves (on a loaded
  shared machine the wall time also counts the other processes' time slices);
- ``ssc ms`` / ``ssc %``: the time spent in the second-order check
  (:func:`sto.core.second_order.attach_ssc`, timed inside the solve) and its share of the
  solve (target <= 20%);
- ``iters`` / ``evals``: the solve's iterations (Newton-KKT: one exact Hessian each, over
  all rounds of switch insertion) and evaluations of Psi (with or without its Jacobian);
- ``colloc ms``: the project's direct collocation (:mod:`sto.arm.collocation`, N = 200,
  warm from the same guess, IPOPT), median of ``--repeat-colloc`` runs after one warm-up,
  and ``ratio`` = colloc / STO (target >= 10x).

    python benchmarks/bench_solve.py [--repeat 20] [--method newton slsqp gradient]
        [--no-colloc] [--write]

``--write`` replaces the section of benchmarks/RESULTS.md between the bench_solve markers.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import sto
import sto.core.search as search

sys.path.insert(0, str(Path(__file__).resolve().parent))
from printed_cases import FIG3_GUESSES, cases  # noqa: E402, F401 (importable from here)

RESULTS = Path(__file__).resolve().parent / "RESULTS.md"
BEGIN = "<!-- bench_solve: begin -->"
END = "<!-- bench_solve: end -->"
COLLOC_N = 200


class SSCTimer:
    """Wraps the search module's ``attach_ssc`` to add up the time spent in it."""

    def __init__(self):
        self.inner = search.attach_ssc
        self.seconds = 0.0

    def __call__(self, *args, **kwargs):
        t0 = time.perf_counter()
        try:
            return self.inner(*args, **kwargs)
        finally:
            self.seconds += time.perf_counter() - t0


def time_sto(problem, guess, method: str, repeat: int, timer: SSCTimer):
    """(median wall s, median CPU s, median SSC s, last solution) of ``repeat`` warm
    solves of one case. The CPU time of this process is the better measure on a shared
    machine."""
    return time_round_robin([(problem, guess)], method, repeat, timer)[0]


def time_round_robin(work: list, method: str, repeat: int, timer: SSCTimer) -> list:
    """:func:`time_sto` of every (problem, guess) of ``work``, the solves taken in turn
    (one of each case per round, ``repeat`` rounds, after one warm-up each): a machine
    that changes speed during the run then slows every case alike, instead of the
    cases that happen to run in its slow minutes."""
    sols = [sto.solve(problem, guess, method=method) for problem, guess in work]  # warm-up
    times = [([], [], []) for _ in work]
    for _ in range(repeat):
        for k, (problem, guess) in enumerate(work):
            timer.seconds = 0.0
            t0, c0 = time.perf_counter(), time.process_time()
            sols[k] = sto.solve(problem, guess, method=method)
            times[k][0].append(time.perf_counter() - t0)
            times[k][1].append(time.process_time() - c0)
            times[k][2].append(timer.seconds)
    return [(*(statistics.median(v) for v in t), sol) for t, sol in zip(times, sols, strict=True)]


def time_colloc(kw: dict, guess, repeat: int):
    """(median s, tf, success) of the collocation warm from ``guess`` (N = 200)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_collocation import colloc, colloc_guess

    cg = colloc_guess(guess)
    res = colloc(kw, COLLOC_N, cg)  # warm-up: IPOPT solver construction
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = colloc(kw, COLLOC_N, cg)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), float(res.tf), bool(res.success)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--repeat-colloc", type=int, default=3)
    ap.add_argument("--method", nargs="+", default=["newton", "slsqp", "gradient"])
    ap.add_argument("--no-colloc", action="store_true")
    ap.add_argument("--write", action="store_true", help="update benchmarks/RESULTS.md")
    a = ap.parse_args()
    timer = SSCTimer()
    search.attach_ssc = timer
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_atlas import calibration

    cal0 = calibration()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    head = (
        f"# {platform.node()} {platform.processor() or platform.machine()}, "
        f"python {platform.python_version()}, {time.strftime('%Y-%m-%d %H:%M')}, "
        f"load average {load:.1f}, repeat {a.repeat}"
    )
    cols = f"{'figure':>6} {'method':>8} {'median ms':>9} {'cpu ms':>6} {'ssc ms':>6} {'ssc %':>5}"
    cols += f" {'iters':>5} {'evals':>5} {'tf':>9} {'colloc ms':>9} {'colloc tf':>9} {'ratio':>6}"
    cols += "  status"
    lines = [head, cols]
    print(head)
    print(cols, flush=True)
    colloc_cache: dict = {}
    all_cases = list(cases())
    for method in a.method:
        timed = time_round_robin([(c[1], c[2]) for c in all_cases], method, a.repeat, timer)
        for (fig, _, guess, kw), (med, cpu, ssc, sol) in zip(all_cases, timed, strict=True):
            row = (
                f"{fig:>6} {method:>8} {1e3 * med:9.2f} {1e3 * cpu:6.2f} {1e3 * ssc:6.2f} "
                f"{100 * ssc / med:5.1f} {sol.iterations:5d} {sol.evaluations:5d} {sol.tf:9.5f}"
            )
            if not a.no_colloc and method == a.method[0]:
                colloc_cache[fig] = time_colloc(kw, guess, a.repeat_colloc)
            if fig in colloc_cache and method == a.method[0]:
                cs, ctf, ok = colloc_cache[fig]
                row += f" {1e3 * cs:9.1f} {ctf:9.5f}{'' if ok else '!'} {cs / med:5.0f}x"
            else:
                row += f" {'':>9} {'':>9} {'':>6}"
            row += f"  {sol.status}"
            lines.append(row)
            print(row, flush=True)
    tail = (
        f"# the machine's speed: calibration (eight no-guess solves, bench_atlas) "
        f"{cal0:.2f} s before, {calibration():.2f} s after; the solves taken in turn, "
        f"one of each case per round"
    )
    lines.append(tail)
    print(tail)
    if a.write:
        write_section(lines)


def write_section(lines: list[str], path: Path = RESULTS) -> None:
    """Replace the bench_solve section of RESULTS.md (between BEGIN and END)."""
    body = "\n".join(
        [
            BEGIN,
            "## Warm-started STO per published case (`benchmarks/bench_solve.py`)",
            "",
            "Warm start: the printed switch times, tf and theta_e0, canonical signs. Targets "
            "(issue 13): <= 10 ms median per case, SSC check <= 20% of the solve, >= 10x "
            "faster than the collocation (N = 200, warm from the same guess; `!`: IPOPT "
            "not successful).",
            "",
            "```",
            *lines,
            "```",
            END,
        ]
    )
    text = path.read_text()
    if BEGIN in text and END in text:
        pre, rest = text.split(BEGIN, 1)
        post = rest.split(END, 1)[1]
        text = pre + body + post
    else:
        text = text.rstrip() + "\n\n" + body + "\n"
    path.write_text(text)


if __name__ == "__main__":
    main()
