"""STO against direct collocation (CasADi + IPOPT) on every published case: time and tf.

For each printed case with a stated problem (Figs 5-14 given distance, Fig. 3 fixed end
points), in one process:

- STO warm: ``sto.solve(problem, guess)`` from the printed values
  (``published_case(fig).guess()``; Fig. 3 prints no switch times: the guesses of
  ``bench_solve.py``);
- STO search: ``sto.solve(problem)``, no guess (the global search);
- collocation warm, N = 100 and 200: :func:`sto.arm.collocation.solve_given_distance` /
  ``solve_fixed_endpoints`` from the same printed guess;
- collocation multistart, N = 100 and 200: the same without a guess (default starts).

Median wall seconds over ``--repeat`` runs (``--repeat-slow`` for the search and the
multistart), after one untimed warm-up per method and problem kind (numba compilation, the
one-off construction of each IPOPT solver). The tf error is against the best tf known for
the case: the minimum over all methods (converged STO or successful collocation). Prints a
Markdown table and writes it to ``benchmarks/RESULTS.md`` (its own section, between
markers; other sections are kept).

    python benchmarks/bench_collocation.py [--repeat 3] [--repeat-slow 1] [--no-write]
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import sys
import time
from pathlib import Path

import casadi

import sto
from sto.arm import collocation as col

sys.path.insert(0, str(Path(__file__).resolve().parent))
from printed_cases import cases  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "RESULTS.md"
BEGIN = "<!-- bench_collocation: begin -->"
END = "<!-- bench_collocation: end -->"
METHODS = (
    "STO warm",
    "STO search",
    "colloc warm N=100",
    "colloc warm N=200",
    "colloc multistart N=100",
    "colloc multistart N=200",
)
NOTE_TOL = 1e-4  # collocation below STO by more than this: named in the notes
OFF_TOL = 1e-3  # a method this far above the best tf: another local minimum
SLOW = {"STO search", "colloc multistart N=100", "colloc multistart N=200"}


def colloc_guess(g: sto.Guess) -> dict:
    out = {"tf": g.tf, "ts": list(g.ts), "te": list(g.te), "us0": g.us0, "ue0": g.ue0}
    if g.theta_e0 is not None:
        out["theta_e0"] = g.theta_e0
    return out


def colloc(kw: dict, N: int, guess: dict | None):
    p = {k: v for k, v in kw.items() if k != "kind"}
    if kw["kind"] == "distance":
        return col.solve_given_distance(N=N, guess=guess, **p)
    return col.solve_fixed_endpoints(N=N, guess=guess, **p)


def timed(fn, repeat: int, warm_up: bool):
    """(median seconds, last result) of ``repeat`` calls, after one untimed call if
    ``warm_up``."""
    out = fn() if warm_up else None
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def run_case(problem, guess, kw, repeat: int, repeat_slow: int, warmed: set) -> dict:
    """method -> (median seconds, tf, ok) for one case; ``warmed`` holds the (kind,
    method) pairs already warmed up (compiled code and IPOPT solvers are cached)."""
    cg = colloc_guess(guess)
    calls = {
        "STO warm": lambda: sto.solve(problem, guess),
        "STO search": lambda: sto.solve(problem),
        "colloc warm N=100": lambda: colloc(kw, 100, cg),
        "colloc warm N=200": lambda: colloc(kw, 200, cg),
        "colloc multistart N=100": lambda: colloc(kw, 100, None),
        "colloc multistart N=200": lambda: colloc(kw, 200, None),
    }
    out = {}
    for name in METHODS:
        key = (kw["kind"], name)
        seconds, res = timed(
            calls[name], repeat_slow if name in SLOW else repeat, key not in warmed
        )
        warmed.add(key)
        ok = res.converged if name.startswith("STO") else res.success
        out[name] = (seconds, float(res.tf), bool(ok))
    return out


def _sec(s: float) -> str:
    return f"{1e3 * s:.1f} ms" if s < 1.0 else f"{s:.2f} s"


def markdown(results: dict, repeat: int, repeat_slow: int, wall: float) -> str:
    machine = (
        f"{platform.node()}: {platform.platform()}, {platform.machine()} "
        f"({platform.processor() or 'processor unknown'}), python {platform.python_version()}, "
        f"sto {sto.__version__}, casadi {casadi.__version__}"
    )
    lines = [
        BEGIN,
        "## Direct collocation against STO (`benchmarks/bench_collocation.py`)",
        "",
        f"Date {time.strftime('%Y-%m-%d %H:%M')}; machine {machine}. Median wall time of "
        f"{repeat} runs ({repeat_slow} for the search and the multistart) after one untimed "
        "warm-up per problem kind (numba compilation, construction of the IPOPT solvers); "
        "in brackets the "
        "ratio to STO warm. Warm starts: the printed values (Fig. 3: the guesses of "
        f"`bench_solve.py`). Whole run {wall:.0f} s.",
        "",
        "| Fig. | " + " | ".join(METHODS) + " |",
        "|---|" + "---|" * len(METHODS),
    ]
    ratios: dict[str, list[float]] = {m: [] for m in METHODS}
    for fig, res in results.items():
        base = res["STO warm"][0]
        cells = []
        for m in METHODS:
            s = res[m][0]
            ratios[m].append(s / base)
            cells.append(_sec(s) if m == "STO warm" else f"{_sec(s)} ({s / base:.0f}x)")
        lines.append(f"| {fig} | " + " | ".join(cells) + " |")
    lines.append(
        "| median ratio | "
        + " | ".join(
            "1x" if m == "STO warm" else f"{statistics.median(ratios[m]):.0f}x" for m in METHODS
        )
        + " |"
    )
    lines += [
        "",
        "tf - best known tf (the minimum over all methods of the case; `!` not converged / "
        "not successful):",
        "",
        "| Fig. | best tf | " + " | ".join(METHODS) + " |",
        "|---|---|" + "---|" * len(METHODS),
    ]
    for fig, res in results.items():
        ok = [tf for _, tf, good in res.values() if good]
        best = min(ok) if ok else math.nan
        cells = [f"{tf - best:+.1e}{'' if good else ' !'}" for _, tf, good in res.values()]
        lines.append(f"| {fig} | {best:.6f} | " + " | ".join(cells) + " |")
    lower, off = [], []
    for fig, res in results.items():
        sto_tf = min(
            (tf for m, (_, tf, good) in res.items() if m.startswith("STO") and good),
            default=math.nan,
        )
        col_tf = min(
            (tf for m, (_, tf, good) in res.items() if m.endswith("N=200") and good),
            default=math.nan,
        )
        if sto_tf - col_tf > NOTE_TOL:
            lower.append(f"Fig. {fig} ({sto_tf - col_tf:.1e})")
        best = min((tf for _, tf, good in res.values() if good), default=math.nan)
        far = [m for m, (_, tf, good) in res.items() if good and tf - best > OFF_TOL]
        if far:
            off.append(f"Fig. {fig}: {', '.join(far)}")
    lines += [
        "",
        "Reading: a collocation tf is an upper bound of the continuous minimum of its local "
        "minimum (a feasible piecewise constant control) with an O(1/N) mesh error; STO's "
        "is exact for its switch structure. Collocation (N = 200, the better start) is lower "
        f"than the better STO tf by more than {NOTE_TOL:g} for: "
        + (", ".join(lower) or "none")
        + f". Methods more than {OFF_TOL:g} above the best tf (another local minimum; Fig. "
        "11 is the suboptimal minimum the paper prints, so the warm starts stay in it): "
        + ("; ".join(off) or "none")
        + ".",
        END,
    ]
    return "\n".join(lines)


def write_section(text: str, path: Path = RESULTS) -> None:
    """Replace this benchmark's section of RESULTS.md (or append it), keep the rest."""
    old = path.read_text() if path.exists() else "# Benchmark results\n"
    if BEGIN in old and END in old:
        head, rest = old.split(BEGIN, 1)
        new = head + text + rest.split(END, 1)[1]
    else:
        new = old.rstrip("\n") + "\n\n" + text + "\n"
    path.write_text(new)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs of the warm starts (3)")
    ap.add_argument("--repeat-slow", type=int, default=1, help="runs of search, multistart (1)")
    ap.add_argument("--no-write", action="store_true", help="do not write benchmarks/RESULTS.md")
    a = ap.parse_args()
    t0 = time.perf_counter()
    results, warmed = {}, set()
    for fig, problem, guess, kw in cases():
        results[fig] = run_case(problem, guess, kw, a.repeat, a.repeat_slow, warmed)
        print(
            f"[bench] {fig}: "
            + ", ".join(f"{m} {_sec(s)} tf {tf:.6f}" for m, (s, tf, _) in results[fig].items()),
            file=sys.stderr,
            flush=True,
        )
    text = markdown(results, a.repeat, a.repeat_slow, time.perf_counter() - t0)
    print(text)
    if not a.no_write:
        write_section(text)


if __name__ == "__main__":
    main()
