"""The library of published time-optimal problems, solved with and without a guess
(issue 33, item 3; ``sto.examples.library``).

Every problem of :data:`sto.examples.library.LIBRARY` is solved twice, each solve in its
own process under a time limit: without a guess (``sto.solve(problem)``, the no-guess
search of ``sto.core.search``) and warm from the entry's rough guess. For each: tf,
status, switch counts per control, wall time; where a tf is below the published value,
the terminal residual max |Psi| by the solver's own RK4 and by an independent
integration of the bang-bang control (scipy DOP853, ``sto.examples.library.replay``).
Where a solution has a singular-arc candidate (the Dubins car), the arc is then followed
with its costates (``sto.core.singular_arc.follow_arc``, timed apart from the solve):
its tf, RK4 error estimate, certificate and status, in a note under the table.

    python benchmarks/bench_library.py [--limit 300] [--only NAME ...] [--write]
    python benchmarks/bench_library.py --in-process 5 [--write]

``--in-process N``: the no-guess search alone, in one process: one untimed search of
each problem (kernel compilation, caches), then N timed rounds of one search of each in
turn; medians of wall and CPU time (issue 33's targets: <= 2 s for <= 4 states, <= 10 s
for the six-state, three-control arm), between the bench_library_search markers.

``--arcs``: the followed arcs alone, from both solves of each problem whose expected
status is a singular one, in a marked section of their own (bench_library_arc).

``--write`` replaces the section of benchmarks/RESULTS.md between the bench_library
markers (or the bench_library_search / bench_library_arc ones).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "RESULTS.md"
BEGIN, END = "<!-- bench_library: begin -->", "<!-- bench_library: end -->"
SEARCH_MARKERS = ("<!-- bench_library_search: begin -->", "<!-- bench_library_search: end -->")
ARC_MARKERS = ("<!-- bench_library_arc: begin -->", "<!-- bench_library_arc: end -->")


def run_one(name: str, mode: str) -> dict:
    """Solve one library problem (``mode`` "search" or "warm"); the record as a dict."""
    import numpy as np

    import sto
    from sto.examples.library import LIBRARY, replay

    entry = LIBRARY[name]
    problem = entry.build()
    t0 = time.perf_counter()
    sol = sto.solve(problem) if mode == "search" else sto.solve(problem, entry.guess)
    seconds = time.perf_counter() - t0
    p0 = sol.structure.split(sol.z)[1]
    psi_rk4 = problem.terminal(sol.trajectory([sol.tf])[0], p0)[0]
    _, psi_ivp = replay(sol)
    out = {
        "tf": sol.tf,
        "status": sol.status,
        "switches": [len(s) for s in sol.switches],
        "free0": [float(v) for v in p0],
        "seconds": seconds,
        "psi_rk4": float(np.max(np.abs(psi_rk4))),
        "psi_ivp": float(np.max(np.abs(psi_ivp))),
    }
    if sol.certificate.singular_arcs:
        out["arc"] = followed(sol)
    return out


def followed(sol) -> dict:
    """The singular arc of ``sol`` followed with its costates (``follow_arc``), timed."""
    import numpy as np

    from sto.core.singular_arc import follow_arc

    t0 = time.perf_counter()
    r = follow_arc(sol)
    seconds = time.perf_counter() - t0
    if not r.success:
        return {"success": False, "message": r.message, "seconds": seconds}
    c = r.certificate
    return {
        "success": True,
        "tf": r.tf,
        "tf_fine": r.tf_fine,
        "error": r.error,
        "status": r.status,
        "a": r.a,
        "b": r.b,
        "switches": [len(s) for s in r.switches],
        "u_arc_max": float(np.max(np.abs(r.u_arc))),
        "checks": {k: float(c[k]) for k in ARC_CHECKS},
        "passed": bool(c["passed"]),
        "iterations": int(r.arc.iterations),
        "start": r.start,
        "seconds": seconds,
    }


# the certificate's checks printed (sto.core.singular_arc.arc_certificate)
ARC_CHECKS = ("proportional", "H_u_arc", "glc_min", "u_max", "eq21", "H_spread")


def run_limited(name: str, mode: str, limit: float) -> dict:
    """:func:`run_one` in a child process, stopped after ``limit`` seconds."""
    t0 = time.perf_counter()
    cmd = [sys.executable, __file__, "--child", name, mode]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=limit, check=False)
    except subprocess.TimeoutExpired:
        return {"timeout": True, "seconds": time.perf_counter() - t0}
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if out.returncode or not lines:
        return {"error": (out.stderr.strip().splitlines() or ["?"])[-1]}
    return json.loads(lines[-1])


def cell_tf(rec: dict, limit: float) -> str:
    if rec.get("timeout"):
        return f"stopped at {limit:.0f} s"
    if "error" in rec:
        return f"error: {rec['error'][:60]}"
    return f"{rec['tf']:.6f}"


def bound(value: float) -> str:
    """A residual at the rounding level is a bound."""
    return "< 1e-12" if value < 1e-12 else f"{value:.1e}"


def table(rows: list[tuple], limit: float) -> str:
    head = (
        "| problem | states / controls | published tf | ours, no guess | status | switches "
        "| time | ours, warm | warm status | warm switches | warm time | below published: "
        "max abs Psi (RK4; scipy DOP853) |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
    )
    lines = [head]
    for name, entry, search, warm in rows:
        pub = "not confirmed" if entry.published_tf is None else f"{entry.published_tf:.5f}"
        below = []
        for label, rec in (("no guess", search), ("warm", warm)):
            if "tf" in rec and entry.published_tf is not None:
                if round(rec["tf"], entry.digits) < round(entry.published_tf, entry.digits):
                    below.append(f"{label}: {bound(rec['psi_rk4'])}; {bound(rec['psi_ivp'])}")

        def word(rec):
            return rec.get("status", "")

        def sw(rec):
            return str(rec.get("switches", ""))

        def secs(rec):
            return f"{rec['seconds']:.1f} s" if "seconds" in rec else ""

        lines.append(
            f"| {name} | {entry.states} / {entry.controls} | {pub} | {cell_tf(search, limit)} "
            f"| {word(search)} | {sw(search)} | {secs(search)} | {cell_tf(warm, limit)} "
            f"| {word(warm)} | {sw(warm)} | {secs(warm)} | {'; '.join(below) or '-'} |"
        )
    notes = [
        f"- {name}, {label}: {arc_note(rec['arc'], entry)}"
        for name, entry, search, warm in rows
        for label, rec in (("no guess", search), ("warm", warm))
        if "arc" in rec
    ]
    if notes:
        lines += ["", "The singular arc followed with its costates (`follow_arc`):", *notes]
    return "\n".join(lines)


def arc_note(arc: dict, entry) -> str:
    """One line for a followed arc: tf, the error estimate, status, time."""
    if not arc["success"]:
        return f"not followed ({arc['message']}), {arc['seconds']:.2f} s"
    pub = ""
    if entry.published_tf is not None:
        pub = f", tf - published {arc['tf'] - entry.published_tf:+.1e}"
    return (
        f"tf {arc['tf']:.9f} (RK4 error estimate {arc['error']:.1e}{pub}), "
        f"{arc['status']}, {arc['seconds']:.2f} s"
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--limit", type=float, default=300.0, help="seconds per solve")
    ap.add_argument("--only", nargs="*", default=None, help="library names")
    ap.add_argument("--write", action="store_true", help="write into RESULTS.md")
    ap.add_argument("--in-process", type=int, default=0, metavar="N", help="search medians")
    ap.add_argument("--arcs", action="store_true", help="the followed singular arcs alone")
    ap.add_argument("--child", nargs=2, metavar=("NAME", "MODE"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(run_one(*args.child)), flush=True)
        return 0
    from sto.examples.library import LIBRARY

    if args.in_process:
        text = in_process(args.only or list(LIBRARY), args.in_process)
        print(text)
        if args.write:
            _write(text, *SEARCH_MARKERS)
        return 0

    if args.arcs:
        names = args.only or [n for n, e in LIBRARY.items() if "singular" in e.expected]
        text = arcs_section(names, args.limit)
        print(text)
        if args.write:
            _write(text, *ARC_MARKERS)
        return 0

    names = args.only or list(LIBRARY)
    rows = []
    for name in names:
        search = run_limited(name, "search", args.limit)
        warm = run_limited(name, "warm", args.limit)
        print(name, json.dumps(search), json.dumps(warm), flush=True)
        rows.append((name, LIBRARY[name], search, warm))
    stamp = time.strftime("%Y-%m-%d %H:%M")
    load = os.getloadavg()[0]
    header = (
        f"{stamp}, {platform.node() or 'vm'}, 2-core AMD EPYC shared with other jobs "
        f"(load average {load:.1f} at the end), python {platform.python_version()}; "
        f"one process per solve, stopped after {args.limit:.0f} s"
    )
    text = f"{BEGIN}\n{header}\n\n{table(rows, args.limit)}\n{END}"
    print(text)
    if args.write:
        _write(text, BEGIN, END)
    return 0


def _write(text: str, begin: str, end: str) -> None:
    """Replace the section between the markers of RESULTS.md (or append it)."""
    body = RESULTS.read_text()
    if begin in body:
        pre, rest = body.split(begin, 1)
        body = pre + text + rest.split(end, 1)[1]
    else:
        body = body.rstrip("\n") + "\n\n" + text + "\n"
    RESULTS.write_text(body)


def arcs_section(names: list[str], limit: float) -> str:
    """The followed arcs of both solves of each problem (each in its own process), as a
    marked section of RESULTS.md."""
    from sto.examples.library import LIBRARY

    lines = [
        f"{time.strftime('%Y-%m-%d %H:%M')}, {platform.node() or 'vm'}, 2-core AMD EPYC shared "
        f"with other jobs (load average {os.getloadavg()[0]:.1f} at the end), python "
        f"{platform.python_version()}; one process per solve, the arc followed after it",
        "",
        "| problem | from | bang-bang tf | switches | followed tf | halved step tf "
        "| RK4 error estimate | tf - published | a | b | max abs u on the arc "
        "| certificate | status | solve | follow |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in names:
        entry = LIBRARY[name]
        for mode, label in (("search", "no guess"), ("warm", "warm")):
            rec = run_limited(name, mode, limit)
            arc = rec.get("arc")
            print(name, mode, json.dumps(rec), flush=True)
            if arc is None or not arc["success"]:
                why = arc["message"] if arc else rec.get("error", "no candidate")
                lines.append(f"| {name} | {label} | {cell_tf(rec, limit)} | | {why} |" + " |" * 10)
                continue
            pub = "" if entry.published_tf is None else f"{arc['tf'] - entry.published_tf:+.1e}"
            checks = ", ".join(
                f"{k} {v:.3g}" if k == "glc_min" else f"{k} {bound(v)}"  # Kelley: >= 0
                for k, v in arc["checks"].items()
            )
            lines.append(
                f"| {name} | {label} | {rec['tf']:.6f} | {rec['switches']} | {arc['tf']:.12f} "
                f"| {arc['tf_fine']:.12f} | {arc['error']:.1e} | {pub} | {arc['a']:.12f} "
                f"| {arc['b']:.12f} | {bound(arc['u_arc_max'])} | {checks}, "
                f"{'passed' if arc['passed'] else 'FAILED'} | {arc['status']} "
                f"| {rec['seconds']:.2f} s | {arc['seconds']:.2f} s |"
            )
    begin, end = ARC_MARKERS
    return "\n".join([begin, *lines, end])


def in_process(names: list[str], repeat: int) -> str:
    """Medians of the no-guess search of each problem in one process (see the module's
    docstring), as a marked section of RESULTS.md."""
    import statistics

    import sto
    from sto.examples.library import LIBRARY

    problems = {n: LIBRARY[n].build() for n in names}
    last = {n: sto.solve(p) for n, p in problems.items()}  # untimed: compile, caches
    wall = {n: [] for n in names}
    cpu = {n: [] for n in names}
    for _ in range(repeat):
        for n, p in problems.items():
            w, c = time.perf_counter(), time.process_time()
            last[n] = sto.solve(p)
            wall[n].append(time.perf_counter() - w)
            cpu[n].append(time.process_time() - c)
    lines = [
        f"{time.strftime('%Y-%m-%d %H:%M')}, {platform.node() or 'vm'}, 2-core AMD EPYC shared "
        f"with other jobs (load average {os.getloadavg()[0]:.1f} at the end), python "
        f"{platform.python_version()}; medians of {repeat} no-guess searches after one "
        "untimed, one process",
        "",
        "| problem | states / controls | median s | median cpu s | tf | status | switches |",
        "|---|---|---|---|---|---|---|",
    ]
    for n, p in problems.items():
        sol = last[n]
        lines.append(
            f"| {n} | {p.system.n} / {p.system.m} | {statistics.median(wall[n]):.2f} | "
            f"{statistics.median(cpu[n]):.2f} | {sol.tf:.6f} | {sol.status} | "
            f"{[len(s) for s in sol.switches]} |"
        )
    begin, end = SEARCH_MARKERS
    return "\n".join([begin, *lines, end])


if __name__ == "__main__":
    raise SystemExit(main())
