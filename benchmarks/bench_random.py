"""No-guess search against a broad collocation multistart on random configurations.

Issue 9's independent check: a fixed random sample (``SEED``) of mu in [0.3, 3], us_max
in [0.5, 1.5], ue_max = 1, D in (0, 4). At each point the no-guess ``sto.solve`` (STO
from the starts of :mod:`sto.arm.search`) and a broad direct-collocation multistart
(:func:`sto.arm.collocation.broad_multistart`: controls not assumed bang-bang, random
bang-bang starts, IPOPT; it shares neither the model code nor the starts of the search).
The search "reaches" the collocation minimum when tf_sto <= tf_colloc + mesh error +
1e-3 (a collocation tf is an upper bound of its minimum up to the O(1/N) control
parametrisation error, estimated by |tf_N - tf_2N|).

    python benchmarks/bench_random.py [--points 12] [--skip 0] [--N 100]

``--skip K``: start at the K-th draw of the sample (the first K points already checked).
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

import sto
from sto.arm.collocation import broad_multistart, mesh_error_estimate

SEED = 9  # issue 9
SLACK = 1e-3


def sample(n: int, seed: int = SEED) -> list[tuple[float, float, float, float]]:
    """(mu, us_max, ue_max, D) points: mu ~ U[0.3, 3], us_max ~ U[0.5, 1.5], ue_max = 1,
    D ~ U(0, 4) (D rounded to 1e-3, kept in [0.05, 3.95])."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        mu = round(float(rng.uniform(0.3, 3.0)), 3)
        us = round(float(rng.uniform(0.5, 1.5)), 3)
        D = round(float(np.clip(rng.uniform(0.0, 4.0), 0.05, 3.95)), 3)
        out.append((mu, us, 1.0, D))
    return out


def check_point(mu, us, ue, D, N=100) -> dict:
    """The no-guess search and the collocation multistart at one point."""
    p = sto.GivenDistance(sto.TwoLinkArm(mu, us, ue), D)
    t0 = time.perf_counter()
    sol = sto.solve(p)
    t_sto = time.perf_counter() - t0
    t0 = time.perf_counter()
    col = broad_multistart(p, N=N)
    t_col = time.perf_counter() - t0
    tf_c = col[0].tf if col else float("nan")
    err = mesh_error_estimate(col[0], "doubling") if col else float("nan")
    err = 0.0 if not np.isfinite(err) else err
    reached = (not col) or (sol.converged and sol.tf <= tf_c + err + SLACK)
    return {
        "mu": mu,
        "us_max": us,
        "D": D,
        "tf_sto": sol.tf,
        "certified": sol.converged,
        "counts": (len(sol.ts), len(sol.te)),
        "tf_colloc": tf_c,
        "mesh_error": err,
        "reached": reached,
        "t_sto": t_sto,
        "t_colloc": t_col,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=12)
    ap.add_argument("--skip", type=int, default=0, help="start at this draw of the sample")
    ap.add_argument("--N", type=int, default=100)
    a = ap.parse_args()
    print(
        f"# {platform.node()} {platform.machine()}, python {platform.python_version()}, "
        f"{time.strftime('%Y-%m-%d')}, seed {SEED}, draws {a.skip}..{a.skip + a.points - 1}"
    )
    print(
        "| mu | us_max | D | tf STO (no guess) | switches | tf colloc | mesh err | reached | "
        "STO s | colloc s |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    n_ok = 0
    for mu, us, ue, D in sample(a.skip + a.points)[a.skip :]:
        r = check_point(mu, us, ue, D, a.N)
        n_ok += r["reached"]
        print(
            f"| {mu:g} | {us:g} | {D:g} | {r['tf_sto']:.6f}{'' if r['certified'] else ' (!)'} "
            f"| {r['counts']} | {r['tf_colloc']:.6f} | {r['mesh_error']:.1e} | "
            f"{'yes' if r['reached'] else '**no**'} | {r['t_sto']:.2f} | {r['t_colloc']:.2f} |",
            flush=True,
        )
    print(f"\nreached: {n_ok} of {a.points}")


if __name__ == "__main__":
    main()
