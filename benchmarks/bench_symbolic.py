"""Warm solves of systems written through ``sto.core.symbolic`` against their hand-written
versions (issue 33, item 1).

Pairs, each solved from the same guess: the double integrator (rest to rest, d = 1) and the
Rayleigh problem (``tests/unit/test_rayleigh.py``'s guess), hand-written with the numpy
kernels of ``BangBangSystem`` against ``SymbolicSystem`` + ``fixed_endpoints``; the
two-link arm's printed cases (every row of the paper's table but the unstated Fig. 15;
Fig. 3's switch times are not printed: its guess is the hand-written arm's no-guess
answer), the hand-written arm with its numba kernels against the arm posed through the
symbolic API (:func:`sto.arm.symbolic.generic`; the composition of
``tests/unit/test_symbolic.py``). One process; ``--warmup`` untimed solves of every
problem (compilation, caches), then ``--repeat`` rounds of one timed solve of each problem
in turn (a machine that changes speed slows every problem alike); medians of wall and CPU
time, with the machine's calibration (:func:`bench_atlas.calibration`) before and after.
Targets: the symbolic arm within 3x of the hand-written arm; warm solves <= 10 ms for
<= 4 states.

    python benchmarks/bench_symbolic.py [--repeat 20] [--warmup 3] [--only WORD] [--write]

``--only WORD`` keeps the problems whose name contains WORD (``--only Rayleigh``,
``--only double``: the small problems in seconds; ``--only "Fig. 5"``). ``--write``
replaces the section of benchmarks/RESULTS.md between the bench_symbolic markers.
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
from sto.core.symbolic import SymbolicProblem, SymbolicSystem, fixed_endpoints
from sto.examples.double_integrator import RestToRest
from sto.examples.rayleigh import CUBIC, DAMPING, GAIN, RayleighToOrigin
from sto.paper.published import published_cases

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_atlas import calibration  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "RESULTS.md"
BEGIN = "<!-- bench_symbolic: begin -->"
END = "<!-- bench_symbolic: end -->"
TITLE = "## The generic core, compiled (issue 33, item 1)"


def arm_generic(problem) -> SymbolicProblem:
    """The arm's problem through the symbolic API (Eqs 1-5)."""
    from sto.arm.symbolic import generic

    return generic(problem)


def pairs(only: str = ""):
    """(name, states, hand-written problem, symbolic problem, guess), of the problems
    whose name contains ``only`` (the arm's are built only where it can match them)."""
    only = only.lower()
    for row in _pairs(arm=not only or "arm" in only or "fig" in only):
        if only in row[0].lower():
            yield row


def _pairs(arm: bool):
    di = SymbolicSystem(lambda x, u: [x[1], u[0]], ("position", "velocity"), ("u",), [1.0])
    for signs, label in ((None, "no signs: both patterns"), ([1], "with its sign")):
        yield (
            f"double integrator, d = 1, {label}",
            2,
            RestToRest(1.0),
            fixed_endpoints(di, [0, 0], [1, 0]),
            sto.Guess(switches=[[0.6]], tf=2.5, signs0=signs),
        )
    ray = SymbolicSystem(
        lambda x, u: [x[1], -x[0] + x[1] * (DAMPING - CUBIC * x[1] ** 2) + GAIN * u[0]],
        ("x1", "x2"),
        ("u",),
        [1.0],
    )
    yield (
        "Rayleigh",
        2,
        RayleighToOrigin(),
        fixed_endpoints(ray, [-5, -5], [0, 0], rough_tf=4.0),
        sto.Guess(switches=[[1.0, 3.0]], tf=3.6, signs0=[1]),
    )
    for case in published_cases() if arm else ():
        if case.problem == "unstated":
            continue
        hand, guess = case.build_problem(), case.guess()
        if not case.ts and not case.te:  # Fig. 3: no switch times printed
            guess = sto.Guess.from_record(sto.solve(hand).to_dict())
        yield f"arm, Fig. {case.figure}", 4, hand, arm_generic(hand), guess


def timed(problem, guess):
    w, c = time.perf_counter(), time.process_time()
    sol = sto.solve(problem, guess)
    return time.perf_counter() - w, time.process_time() - c, sol


def run(repeat: int, warmup: int, only: str = "") -> str:
    cal0 = calibration()
    rows = list(pairs(only))
    sols = {}
    for name, _, hand, sym, guess in rows:
        for _ in range(warmup):
            sols[name] = (timed(hand, guess)[2], timed(sym, guess)[2])
    wall = {(r[0], k): [] for r in rows for k in (0, 1)}
    cpu = {key: [] for key in wall}
    for _ in range(repeat):
        for name, _, hand, sym, guess in rows:
            for k, p in enumerate((hand, sym)):
                w, c, _ = timed(p, guess)
                wall[name, k].append(w)
                cpu[name, k].append(c)
    cal1 = calibration()
    head = (
        f"{time.strftime('%Y-%m-%d %H:%M')}, {platform.node()}, {_cpu()} "
        f"({os.cpu_count()} cores, shared with other jobs), python "
        f"{platform.python_version()}, calibration {cal0:.2f} s before, {cal1:.2f} s after; "
        f"medians of {repeat} warm solves after {warmup} warm-ups, one process\n"
    )
    lines = [
        "| problem | states | hand ms | symbolic ms | symbolic / hand | hand cpu ms | "
        "symbolic cpu ms | same tf, status, switches |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, n, *_ in rows:
        h, s = statistics.median(wall[name, 0]), statistics.median(wall[name, 1])
        hc, sc = statistics.median(cpu[name, 0]), statistics.median(cpu[name, 1])
        a, b = sols[name]
        same = (
            abs(a.tf - b.tf) < 1e-9
            and a.status == b.status
            and [len(v) for v in a.switches] == [len(v) for v in b.switches]
        )
        lines.append(
            f"| {name} | {n} | {1e3 * h:.2f} | {1e3 * s:.2f} | {s / h:.3g} | {1e3 * hc:.2f} | "
            f"{1e3 * sc:.2f} | {'yes' if same else 'NO'} (tf {b.tf:.6f}, {b.status}) |"
        )
    return head + "\n" + "\n".join(lines) + "\n"


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def write(table: str) -> None:
    text = RESULTS.read_text()
    block = f"{BEGIN}\n{table}{END}"
    if BEGIN in text:
        pre, rest = text.split(BEGIN, 1)
        text = pre + block + rest.split(END, 1)[1]
    else:
        text = text.rstrip("\n") + f"\n\n{TITLE}\n\n{block}\n"
    RESULTS.write_text(text)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--only", default="", help="keep the problems whose name contains this")
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args()
    if args.write and args.only:
        ap.error("--write replaces the whole table: run it without --only")
    table = run(args.repeat, args.warmup, args.only)
    print(table)
    if args.write:
        write(table)


if __name__ == "__main__":
    main()
