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
    python benchmarks/bench_random.py --seed 33 --points 200 --mu 0 3 --D 0.3 3.95 \
        --from-colloc --jsonl rows.jsonl

``--skip K``: start at the K-th draw of the sample (the first K points already checked).
``--from-colloc`` (issue 33's check): STO also runs from the collocation's structure (the
zero crossings of its controls, its initial signs and theta_e0; switch insertion and
removal as everywhere), and the no-guess search is compared with the best of the two
independent answers, the collocation (tf + its mesh error) and STO from its structure
(where certified): "worst" is the largest relative excess of the no-guess tf over it.
``--jsonl``: every row appended to this file as it is computed (a long run loses nothing).
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time

import numpy as np

import sto
from sto.arm.collocation import broad_multistart, mesh_error_estimate

SEED = 9  # issue 9
SLACK = 1e-3


def sample(
    n: int, seed: int = SEED, mu=(0.3, 3.0), D=(0.0, 4.0)
) -> list[tuple[float, float, float, float]]:
    """(mu, us_max, ue_max, D) points: mu ~ U[mu], us_max ~ U[0.5, 1.5], ue_max = 1,
    D ~ U[D] (D rounded to 1e-3, kept in [0.05, 3.95]); the defaults are issue 9's."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        m = round(float(rng.uniform(*mu)), 3)
        us = round(float(rng.uniform(0.5, 1.5)), 3)
        d = round(float(np.clip(rng.uniform(*D), 0.05, 3.95)), 3)
        out.append((m, us, 1.0, d))
    return out


def colloc_guess(col) -> sto.Guess:
    """STO's first guess from a collocation result: the zero crossings of its controls
    (linear between interval midpoints, as the Seed's), its initial signs, theta_e0."""
    mid = 0.5 * (col.t[1:] + col.t[:-1])
    lists, signs = [], []
    for i in range(2):
        ui = np.asarray(col.u[:, i], float)
        nz = np.flatnonzero(ui != 0.0)
        cross = []
        for a, b in zip(nz[:-1], nz[1:], strict=True):
            if np.sign(ui[a]) != np.sign(ui[b]):
                cross.append(float(mid[a] + ui[a] / (ui[a] - ui[b]) * (mid[b] - mid[a])))
        lists.append(cross)
        signs.append(int(np.sign(ui[nz[0]])) if len(nz) else 1)
    return sto.Guess(
        ts=lists[0],
        te=lists[1],
        tf=float(col.tf),
        theta_e0=float(col.x[0, 2]),
        us0=signs[0],
        ue0=signs[1],
    )


def check_point(mu, us, ue, D, N=100, from_colloc=False) -> dict:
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
    out = {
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
    if from_colloc:
        out.update(_from_colloc(p, col[0] if col else None, sol, tf_c + err))
    return out


def _from_colloc(p, col, sol, tf_col_bound) -> dict:
    """STO from the collocation's structure and the no-guess search's excess over the
    best of the two independent answers (relative)."""
    tf_sc, st_sc = math.nan, "no collocation"
    if col is not None:
        try:
            sc = sto.solve(p, colloc_guess(col))
            tf_sc, st_sc = sc.tf, sc.status
            if not sc.converged:
                tf_sc = math.nan
        except sto.InputError as exc:  # e.g. crossings closer than the solver accepts
            st_sc = f"no start: {exc}"
    best = min(v for v in (tf_col_bound, tf_sc, math.inf) if np.isfinite(v))
    excess = (sol.tf - best) / best if np.isfinite(best) and sol.converged else math.nan
    return {"tf_from_colloc": tf_sc, "status_from_colloc": st_sc, "excess": excess}


def _excess(row) -> float:
    """The row's excess, a no-guess search that did not converge counting as infinite."""
    return math.inf if math.isnan(row["excess"]) else row["excess"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=12)
    ap.add_argument("--skip", type=int, default=0, help="start at this draw of the sample")
    ap.add_argument("--N", type=int, default=100)
    ap.add_argument("--seed", type=int, default=SEED, help="the sample's generator seed")
    ap.add_argument("--mu", type=float, nargs=2, default=(0.3, 3.0), help="mu range")
    ap.add_argument("--D", type=float, nargs=2, default=(0.0, 4.0), help="D range")
    ap.add_argument("--from-colloc", action="store_true", help="STO from its structures too")
    ap.add_argument("--jsonl", help="append every row to this file as it is computed")
    a = ap.parse_args()
    print(
        f"# {platform.node()} {platform.machine()}, python {platform.python_version()}, "
        f"{time.strftime('%Y-%m-%d')}, seed {a.seed}, draws {a.skip}..{a.skip + a.points - 1}"
    )
    print(
        "| mu | us_max | D | tf STO (no guess) | switches | tf colloc | mesh err | reached | "
        "STO s | colloc s |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    n_ok, worst = 0, None
    for mu, us, ue, D in sample(a.skip + a.points, a.seed, a.mu, a.D)[a.skip :]:
        r = check_point(mu, us, ue, D, a.N, a.from_colloc)
        n_ok += r["reached"]
        if a.jsonl:
            with open(a.jsonl, "a") as fh:
                fh.write(json.dumps(r) + "\n")
        if a.from_colloc and (worst is None or _excess(r) > _excess(worst)):
            worst = r
        print(
            f"| {mu:g} | {us:g} | {D:g} | {r['tf_sto']:.6f}{'' if r['certified'] else ' (!)'} "
            f"| {r['counts']} | {r['tf_colloc']:.6f} | {r['mesh_error']:.1e} | "
            f"{'yes' if r['reached'] else '**no**'} | {r['t_sto']:.2f} | {r['t_colloc']:.2f} |"
            + (f" {r['tf_from_colloc']:.6f} | {r['excess']:.1e} |" if a.from_colloc else ""),
            flush=True,
        )
    print(f"\nreached: {n_ok} of {a.points}")
    if worst is not None:
        print(
            f"worst excess over the best of collocation and STO from its structure: "
            f"{worst['excess']:.2e} at mu = {worst['mu']:g}, us_max = {worst['us_max']:g}, "
            f"D = {worst['D']:g} (no guess {worst['tf_sto']:.7f}, from the collocation "
            f"{worst['tf_from_colloc']:.7f} {worst['status_from_colloc']})"
        )


if __name__ == "__main__":
    main()
