"""The regime map of a three-link planar arm (issue 31, item 5): tf against the given
tip distance D with the optimal structure marked, the analogue of Fig. 4.

Three unit rods, tip mass 1, |tau_i| <= 1, gravity off (the planar arm of
``bench_robots.py``); the problems are ``sto.robots.given_distance`` (q1(0) = 0,
q2(0), q3(0) free); the map is ``sto.robots.regime_map.regime_sweep`` (no-guess anchors,
continuation, polish) and its ``boundaries``. Writes the table (parquet and JSON), the
boundaries and the figure (PNG, PDF) to ``--out`` (default ``benchmarks/robots_map``, the
copy of RESULTS.md's run), prints a markdown summary with the wall time.

    python benchmarks/bench_robots_map.py [--d-start 0.3 --d-stop 5.5 --d-step 0.2]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path


def problems():
    """``build(D)`` of the three-link arm's given-distance problems (one system, compiled once)."""
    from sto.robots.regime_map import planar_map_problems

    return planar_map_problems(3, payload=1.0, gravity=0.0)


def summary(recs: list[dict], bounds: list[dict], stats: dict) -> str:
    """Markdown: the regimes' D ranges, the boundaries, the counts and the wall time."""
    runs, out = [], []
    for r in recs:
        if runs and runs[-1][0] == r["regime"]:
            runs[-1][2] = r["D"]
        else:
            runs.append([r["regime"], r["D"], r["D"]])
    out += ["| regime (switches per joint) | D from | D to | points |", "|---|---|---|---|"]
    for g, a, b in runs:
        n = sum(1 for r in recs if a <= r["D"] <= b)
        out.append(f"| {g} | {a:g} | {b:g} | {n} |")
    out += ["", "| D_lo | D_hi | from | to | kind | D | tf lo->hi | tf hi->lo |", "|---|" * 8]
    out[-1] = "|---|---|---|---|---|---|---|---|"
    for b in bounds:
        out.append(
            f"| {b['D_lo']:g} | {b['D_hi']:g} | {b['regime_lo']} | {b['regime_hi']} "
            f"| {b['kind']} | {b['D']:.3f} | {b['tf_lo_at_hi']:.5f} | {b['tf_hi_at_lo']:.5f} |"
        )
    status = {}
    for r in recs:
        status[r["status"]] = status.get(r["status"], 0) + 1
    out += [
        "",
        f"points {len(recs)}, anchors {stats['anchors']}, solves {stats['solves']}, "
        f"statuses {status}",
        f"map {stats['seconds']:.0f} s, boundaries {stats['boundary_seconds']:.0f} s, "
        f"total {stats['seconds'] + stats['boundary_seconds']:.0f} s wall",
    ]
    return "\n".join(out)


def _no_nan(row: dict) -> dict:
    """The row with NaN (a branch that does not reach) as null: strict JSON."""
    return {k: None if isinstance(v, float) and math.isnan(v) else v for k, v in row.items()}


def main() -> None:
    import numpy as np
    import pandas as pd

    from sto.robots.map_figure import regime_map_figure, save
    from sto.robots.regime_map import ANCHOR_EVERY, boundaries, regime_sweep

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--d-start", type=float, default=0.3)
    parser.add_argument("--d-stop", type=float, default=5.5)
    parser.add_argument("--d-step", type=float, default=0.2)
    parser.add_argument("--anchor-every", type=int, default=ANCHOR_EVERY)
    parser.add_argument("--out", type=Path, default=Path("benchmarks/robots_map"))
    args = parser.parse_args()
    n = int(round((args.d_stop - args.d_start) / args.d_step)) + 1
    Ds = np.round(args.d_start + args.d_step * np.arange(n), 9)
    build = problems()
    recs, stats = regime_sweep(build, Ds, args.anchor_every, progress=print)
    t0 = time.perf_counter()
    bounds = boundaries(build, recs)
    stats["boundary_seconds"] = time.perf_counter() - t0
    args.out.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(recs).to_parquet(args.out / "three_link_map.parquet")
    pd.DataFrame(bounds).to_parquet(args.out / "three_link_boundaries.parquet")
    table = {"points": recs, "boundaries": [_no_nan(b) for b in bounds], "stats": stats}
    (args.out / "three_link_map.json").write_text(json.dumps(table, indent=1) + "\n")
    fig = regime_map_figure(
        recs, bounds, "three-link planar arm: unit rods, tip mass 1, $|\\tau_i| \\leq 1$"
    )
    for suffix in (".png", ".pdf"):
        save(fig, args.out / f"three_link_map{suffix}")
    print(summary(recs, bounds, stats))


if __name__ == "__main__":
    main()
