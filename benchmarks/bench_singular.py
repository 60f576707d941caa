"""Singular arcs resolved (sto.arm.singular) against the bang-bang approximation and a
mesh-converged collocation (issue 11).

For Fig. 7 (mu = 1, D = 2.6): the warm STO solve (bang-bang, switches inserted where Eq.
21 fails), the direct fallback on its singular-arc candidate (median time over
``--repeat`` runs), the singular-arc element with the costates on the arc
(sto.core.singular_arc: the warm solve from the bang-bang solution, median over 5 x
``--repeat`` runs, without and with its certificate), and the project's collocation
(sto.arm.collocation) at N = 200, 400 and 800 warm from the STO solution, with Richardson
extrapolation of those three tf values (observed order p from the ratio of the
differences). Then every point of the singular regime D = 2.1 .. 2.6 (mu = 1, unit
bounds), and every point of the us_max = 0.5 set (D = 0.2 .. 3.8) with a singular-arc
candidate, solved with no guess: the fallback against collocation at N = 200 from the same
structure, and the singular-arc element where it converges with its certificate passed.

    python benchmarks/bench_singular.py [--repeat 3] [--out benchmarks/singular.md]
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import time
from datetime import date

import sto
from sto.arm.collocation import solve_given_distance
from sto.arm.singular import arc_start, indirect_record, resolve_solution
from sto.core.singular_arc import solve_arc
from sto.paper.crosscheck import warm_guess
from sto.paper.published import published_case


def median_time(fn, repeat: int):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def richardson(tfs: list[float]) -> tuple[float, float, float]:
    """(extrapolated tf, observed order p, error estimate) from tf at N, 2N, 4N."""
    d1, d2 = tfs[0] - tfs[1], tfs[1] - tfs[2]
    p = math.log2(d1 / d2) if d1 * d2 > 0 else math.nan
    if not math.isfinite(p) or p <= 0:
        return tfs[2], p, abs(d2)
    ext = tfs[2] - d2 / (2.0**p - 1.0)
    return ext, p, abs(ext - tfs[2])


def fig07(repeat: int) -> list[str]:
    case = published_case("7")
    t_sto, bang = median_time(lambda: sto.solve(case.build_problem(), case.guess()), repeat)
    resolve_solution(bang)  # warm-up: CasADi builds its integrators once per model
    t_sing, sing = median_time(lambda: resolve_solution(bang), repeat)
    hp, layout, z0 = arc_start(bang)
    solve_arc(hp, layout, z0)  # warm-up: the compiled arc steps are loaded once
    t_arc, arc = median_time(lambda: solve_arc(hp, layout, z0, certify=False), 5 * repeat)
    t_cert, arc = median_time(lambda: solve_arc(hp, layout, z0), 5 * repeat)
    t_rec, rec = median_time(lambda: indirect_record(bang), repeat)
    record = bang.to_dict()
    cols = []
    for N in (200, 400, 800):
        t0 = time.perf_counter()
        r = solve_given_distance(2.6, N=N, guess=warm_guess(record))
        cols.append((N, r.tf, r.success, time.perf_counter() - t0))
    ext, p, err = richardson([c[1] for c in cols])
    lines = [
        "### Fig. 7 (mu = 1, D = 2.6)",
        "",
        "| method | tf | note | seconds |",
        "| --- | --- | --- | --- |",
        f"| STO, bang-bang (warm) | {bang.tf:.7f} | {len(bang.ts)} shoulder switches, "
        f"{bang.status} | {t_sto:.3f} |",
        f"| STO + singular arc (direct fallback) | {sing.tf:.7f} | M = {sing.M}, "
        f"levels {[(m, round(t, 9)) for m, t in sing.levels]}, error {sing.error:.1e}, "
        f"junctions {sing.junctions[0]:.4f}, {sing.junctions[1]:.4f} | {t_sing:.3f} |",
        f"| STO + singular arc (costates on the arc), warm solve | {arc.tf:.7f} | "
        f"{arc.iterations} Newton iterations, junctions {arc.a:.4f}, {arc.b:.4f} | "
        f"{t_arc:.4f} |",
        f"| ... with its certificate | {arc.tf:.7f} | passed {arc.certificate['passed']}, "
        f"costate proportionality {arc.certificate['proportional']:.1e}, Kelley min "
        f"{arc.certificate['glc_min']:.2f}, max u_sing {arc.certificate['u_max']:.2f} | "
        f"{t_cert:.4f} |",
        f"| ... the record (certificate + the solve at h/2 for the error) | {rec['tf']:.7f} | "
        f"error {rec['error']:.1e} | {t_rec:.3f} |",
    ]
    for N, tf, ok, sec in cols:
        lines.append(f"| collocation N = {N} (warm) | {tf:.7f} | success {ok} | {sec:.2f} |")
    lines += [
        f"| collocation, Richardson (N = 200, 400, 800) | {ext:.7f} | observed order "
        f"{p:.2f}, error estimate {err:.1e} | |",
        "",
        f"Singular fallback minus extrapolated collocation: {sing.tf - ext:+.2e}; "
        f"costates on the arc minus extrapolated collocation: {arc.tf - ext:+.2e} (target: "
        f"within 1e-5). Warm singular solve (costates on the arc, median of {5 * repeat}): "
        f"{1e3 * t_arc:.1f} ms (target 50 ms); with the certificate {1e3 * t_cert:.1f} ms. "
        f"Direct fallback's arc checks: {sing.checks}.",
        "",
    ]
    return lines


def regime(mu: float, us_max: float, distances) -> list[str]:
    """Every point of ``distances`` with a singular-arc candidate: the fallback against
    collocation at N = 200 warm from the same (bang-bang) structure."""
    lines = [
        f"### Singular-arc candidates, mu = {mu:g}, us_max = {us_max:g}, ue_max = 1 (no guess)",
        "",
        "| D | STO bang-bang | direct fallback | costates on the arc | collocation N = 200 "
        "| direct - colloc | costates - colloc | verdict |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    arm = sto.TwoLinkArm(mu=mu, us_max=us_max)
    for D in distances:
        bang = sto.solve(sto.GivenDistance(arm, D))
        sing = resolve_solution(bang)
        if sing is None:
            continue
        col = solve_given_distance(D, mu=mu, us_max=us_max, N=200, guess=warm_guess(bang.to_dict()))
        diff = sing.tf - col.tf
        verdict = "singular arc" if sing.is_arc(bang.tf) else "no arc"
        if sing.collapsed:
            verdict += " (the interval vanished: a bang-bang switch)"
        rec = indirect_record(bang)
        ind = f"{rec['tf']:.7f}" if rec else "-"
        ind_diff = f"{rec['tf'] - col.tf:+.1e}" if rec else "-"
        row = f"| {D:.1f} | {bang.tf:.7f} | {sing.tf:.7f} | {ind} | {col.tf:.7f} | {diff:+.1e} "
        lines.append(row + f"| {ind_diff} | {verdict} |")
    return lines + [""]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", default=None, help="also write the Markdown here")
    a = ap.parse_args()
    head = [f"# {platform.machine()}, python {platform.python_version()}, {date.today()}", ""]
    singular_set = regime(1.0, 1.0, [2.1, 2.2, 2.3, 2.4, 2.5, 2.6])
    half_shoulder = regime(1.0, 0.5, [round(0.2 * k, 1) for k in range(1, 20)])
    text = "\n".join(head + fig07(a.repeat) + singular_set + half_shoulder)
    print(text)
    if a.out:
        with open(a.out, "w") as fh:
            fh.write(text + "\n")


if __name__ == "__main__":
    main()
