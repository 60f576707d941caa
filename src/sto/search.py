"""Global search for one problem: many starts, STO on each, distinct minima merged.

The paper gets its first guesses from the Seed program (Eqs 31-32) and notes that "many
local minima are possible" (the narrow symmetric minima are "not easy to find because
broader local minima exist in which each control has one switch"). The search therefore
combines two documented, deterministic families of starts:

1. **Seed starts** (:mod:`sto.seed`): the penalised continuous problem solved from zero
   controls at a few initial elbow angles; the zero crossings of its controls are the
   switch-time guesses (the paper's procedure). Used when ``seed=True``.
2. **Structure templates**: the four control shapes of Fig. 4 (one switch per control;
   two shoulder switches; the symmetric three-shoulder/one-elbow shape with its switches
   spread or bunched; the weak-shoulder shape with an elbow pulse, Fig. 14), scaled to a
   rough tf, each at a few initial elbow angles.

Every start is solved by STO with every initial sign pattern; certified results equal up
to the symmetries of :mod:`sto.symmetry` (they are compared in canonical form) are
merged, and the fastest is returned with the list of distinct local minima.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import numpy as np

from .api import best_result, to_solution
from .pontryagin import Tolerances, certify
from .problems import FixedEndpoints, GivenDistance, Problem
from .simulate import H_MAX, Structure, evaluate, grid_count
from .solution import Guess, Solution
from .sto import (
    DEFAULT_METHOD,
    StructureResult,
    insert_pairs,
    sign_patterns,
    solve_structure,
)
from .symmetry import canonical

__all__ = ["global_search", "template_starts", "Start"]

SAME_TF = 1e-6  # two minima with tf this close (relative) and as many switches are one
SAME_SINGULAR_TF = 1e-3
SINGULAR_REFINE = 2  # rounds of phase 3
REFINE = 3  # candidates (Eq. 21 violated) refined by switch insertion, at most
REFINE_MARGIN = 0.03  # ... and only those within 3% of the best certified tf: inserting
# switches lowers tf by about 1% in the singular cases (the paper: "~1% change in tf")


@dataclass(frozen=True)
class Start:
    """One documented start: a name and a guess (without initial signs)."""

    name: str
    switches: tuple[tuple[float, ...], ...]
    tf: float
    free0: tuple[float, ...]
    signs: tuple[tuple[int, ...], ...] | None = None  # None: every sign pattern


def rough_tf(problem: Problem) -> float:
    """A starting value for tf, fitted by eye to Fig. 4 (mu = 1: tf ~ 1.2 + 0.7 D up to
    ~3.1) and scaled with the stretched-arm inertia (mu) and the larger torque bound."""
    arm = problem.system
    D = max(problem.D, 0.05)
    inertia = (4.0 / 3.0 + arm.mu) + (1.0 / 3.0 + arm.mu)  # stretched arm, both links
    scale = math.sqrt(inertia / (5.0 / 3.0 + 2.0) / max(arm.us_max, arm.ue_max))
    return min(1.2 + 0.7 * D, 3.1) * scale


# name: (shoulder switches, elbow switches) as fractions of tf, and the theta_e0 start
SHAPES = {
    "one-switch": ((0.5,), (0.26,), 0.15),
    "two-shoulder": ((0.21, 0.71), (0.3,), 0.08),
    "symmetric-spread": ((0.18, 0.5, 0.82), (0.5,), -0.25),
    "symmetric-mid": ((0.3, 0.5, 0.7), (0.5,), -0.25),
    "symmetric-bunched": ((0.43, 0.5, 0.57), (0.5,), -0.25),
    "weak-shoulder": ((0.5,), (0.42, 0.5, 0.58), 0.03),
    "two-switch-each": ((0.45, 0.95), (0.16, 0.68), 0.1),
}
# The mirror image of a start (signs and theta_e0 negated) is redundant, so only
# u_s(0) = -1 is tried; u_e(0) takes both signs.
TEMPLATE_SIGNS = ((-1, 1), (-1, -1))


def template_starts(problem: Problem) -> list[Start]:
    """The structure templates of Fig. 4 scaled to :func:`rough_tf`."""
    tf0 = rough_tf(problem)
    out = []
    for name, (fs, fe, th) in SHAPES.items():
        sw = (tuple(f * tf0 for f in fs), tuple(f * tf0 for f in fe))
        free = (th,) if problem.k1 else ()
        out.append(Start(name, sw, tf0, free, TEMPLATE_SIGNS if problem.k1 else None))
    if isinstance(problem, FixedEndpoints):  # a slower time scale as well: fixed ends
        out += [
            Start(
                f"{s.name} slow",
                tuple(tuple(1.3 * t for t in v) for v in s.switches),
                1.3 * tf0,
                s.free0,
                None,
            )
            for s in out
        ]
    return out


SEED_STARTS = ("zero", "symmetric")  # Seed from zero controls (the paper) and from the
# symmetric long-maneuver pattern (sto.seed.symmetric_u0), which the zero start misses
# at D = 2.7 and 3.0


def seed_starts(problem: Problem, progress=None) -> list[Start]:
    """Starts from the Seed program (Eqs 31-32): its control zero crossings."""
    from .seed import seed, symmetric_u0

    out = []
    for kind in SEED_STARTS:
        u0 = None
        if kind == "symmetric":
            if problem.system.m != 2:
                continue
            u0 = symmetric_u0(100) * problem.system.bounds
        try:
            r = seed(problem, u0=u0, tf0=rough_tf(problem) if u0 is not None else None)
        except (np.linalg.LinAlgError, ValueError, FloatingPointError):
            continue
        g = r.guess()
        sw = (tuple(g.ts), tuple(g.te)) if g.switches is None else tuple(map(tuple, g.switches))
        if not any(sw):
            continue
        free = (g.theta_e0,) if problem.k1 and g.theta_e0 is not None else ()
        signs = ((g.us0, g.ue0),) if g.us0 is not None else None
        out.append(Start(f"seed-{kind}", sw, float(g.tf), free, signs))
        if progress:
            progress(f"Seed ({kind} start): tf = {r.tf:.4f}, crossings {r.zero_crossings()}")
    return out


def _key(result: StructureResult):
    name, st, z = canonical(result.problem, result.structure, result.z, result.evaluation.xf)
    sw, _, tf = st.split(z)
    singular = tuple(
        sorted({a[0] for a in result.certificate.singular_arcs if max(len(v) for v in sw) > 3})
    )
    return st, sw, tf, singular


def _same(a, b) -> bool:
    """Equal canonical forms; or two bang-bang approximations of one singular arc (the
    switch count there is not unique: within 0.1% of tf, both flagged singular)."""
    (sa, _, ta, sing_a), (sb, _, tb, sing_b) = a, b
    if sing_a and sing_b and sing_a == sing_b and abs(ta - tb) < SAME_SINGULAR_TF * ta:
        return True
    if abs(ta - tb) > SAME_TF * max(1.0, ta):
        return False
    if sorted(sa.counts) == sorted(sb.counts):
        # the same tf to 1e-6 and as many switches: one minimum seen through a symmetry
        # the canonical form does not cover (e.g. reversal + mirror of Fig. 3a's ends)
        return True
    return False


def global_search(
    problem: Problem,
    method: str = DEFAULT_METHOD,
    tol: Tolerances = Tolerances(),
    h_max: float = H_MAX,
    seed: bool = True,
    templates: bool = True,
    starts: list[Start] | None = None,
    progress: bool = False,
) -> Solution:
    """Search the minimum-time solution of ``problem`` from many starts.

    Returns the best certified solution; ``solution.local_minima`` lists every distinct
    certified minimum found (dicts with ``tf, ts, te, theta_e0, us0, ue0, status, start``),
    fastest first.
    """
    t0 = time.perf_counter()

    def say(msg: str) -> None:
        if progress:
            print(f"[sto search] {msg}", file=sys.stderr, flush=True)

    if isinstance(problem, GivenDistance) and problem.D >= 4.0:
        from .problems import stretched_equivalents

        sols = [
            global_search(p, method, tol, h_max, seed, templates, starts, progress)
            for p in stretched_equivalents(problem)
        ]
        best = min((s for s in sols if s.converged), key=lambda s: s.tf, default=sols[0])
        best.local_minima = sorted([m for s in sols for m in s.local_minima], key=lambda m: m["tf"])
        best.message += "; D = 4 solved as the equivalent fixed-end-point problems"
        best.seconds = time.perf_counter() - t0
        return best

    all_starts = list(starts or [])
    if starts is None:
        if seed:
            all_starts += seed_starts(problem, progress=say if progress else None)
        if templates:
            all_starts += template_starts(problem)
    say(f"{problem!r}: {len(all_starts)} starts")
    minima: list[tuple] = []  # (key, result, start name)
    tried = []
    candidates = []  # bang-bang optimal but for Eq. (21): switch pairs may be missing

    def record(r: StructureResult, name: str) -> None:
        tried.append(r)
        if not r.certificate.passed:
            return
        k = _key(r)
        if not any(_same(k, m[0]) for m in minima):
            minima.append((k, r, name))
            say(f"{name}: new minimum tf = {r.tf:.5f} {r.structure.counts}")

    # Phase 1: every start and sign pattern, no switch insertion (fast).
    for s in all_starts:
        for sg in s.signs or sign_patterns(problem.system.m):
            st = Structure(sg, tuple(len(v) for v in s.switches), problem.k1)
            z0 = Structure.pack(s.switches, s.free0 or problem.default_free(), s.tf)
            try:
                r = solve_structure(
                    problem, st, z0, method=method, tol=tol, h_max=h_max, insert=False
                )
            except (np.linalg.LinAlgError, ValueError, FloatingPointError):
                continue
            record(r, s.name)
            if r.certificate.failed == ["switching"]:
                candidates.append((r, s.name))
    # Phase 2: the fastest candidates get switch pairs inserted where H_ui has the wrong
    # sign (this is how the singular arcs of Fig. 7 are approximated).
    best_tf = min((m[1].tf for m in minima), default=np.inf)
    chosen: list = []
    for r, name in sorted(candidates, key=lambda c: c[0].tf):
        if len(chosen) == REFINE or r.tf > (1.0 + REFINE_MARGIN) * best_tf:
            break
        if all(abs(r.tf - c[0].tf) > SAME_TF * r.tf for c in chosen):
            chosen.append((r, name))
    for r, name in chosen:
        try:
            r2 = solve_structure(
                problem, r.structure, r.z, method=method, tol=tol, h_max=h_max, insert=True
            )
        except (np.linalg.LinAlgError, ValueError, FloatingPointError):
            continue
        record(r2, f"{name} + inserted switches")
    # Phase 3: where the best minimum has a singular-arc candidate (|H_ui| ~ 0 on a long
    # interval, excluded from the Eq. (21) check), a switch pair inside it may still
    # lower tf (Fig. 12: three shoulder switches -> five, 3.567775 -> 3.567549).
    for _ in range(SINGULAR_REFINE):
        if not minima:
            break
        r = min((m[1] for m in minima), key=lambda r: r.tf)
        if not r.certificate.singular_arcs:
            break
        tried_here = []
        # the result and its canonical image: the SQP path from the inserted pair differs
        _, st_c, z_c = canonical(problem, r.structure, r.z, r.evaluation.xf)
        for st0, z0 in ((r.structure, r.z), (st_c, z_c)):
            hist = r.history
            if st0 is not r.structure:
                ev0 = evaluate(problem, st0, z0, grid_count(z0[-1], h_max))
                hist = certify(problem, st0, ev0, tol)[1]
            st2, z2, added = insert_pairs(st0, z0, hist, tol.switching)
            if not added:
                continue
            try:
                r2 = solve_structure(problem, st2, z2, method=method, tol=tol, h_max=h_max)
            except (np.linalg.LinAlgError, ValueError, FloatingPointError):
                continue
            say(
                f"pair inserted in a singular-arc candidate: tf {r.tf:.6f} -> {r2.tf:.6f} "
                f"({'certified' if r2.certificate.passed else r2.certificate.failed})"
            )
            if r2.certificate.passed:
                tried_here.append(r2)
        better = [r2 for r2 in tried_here if r2.tf < r.tf - SAME_TF * r.tf]
        if not better:
            break
        record(min(better, key=lambda x: x.tf), "switch pair inserted in a singular-arc candidate")
    if minima:
        best = min((m[1] for m in minima), key=lambda r: r.tf)
    else:
        best = best_result(tried)
    sol = to_solution(best, time.perf_counter() - t0, tol, h_max)
    sol.local_minima = []
    for (st, sw, tf, _), r, name in sorted(minima, key=lambda m: m[0][2]):
        sol.local_minima.append(
            {
                "tf": float(tf),
                "ts": [float(v) for v in sw[0]],
                "te": [float(v) for v in sw[1]],
                "theta_e0": _canonical_theta(r),
                "us0": int(st.signs0[0]),
                "ue0": int(st.signs0[1]),
                "status": "converged",
                "start": name,
            }
        )
    sol.message = (
        f"global search: {len(all_starts)} starts, {len(tried)} solves, "
        f"{len(minima)} distinct certified minima"
    )
    sol.seconds = time.perf_counter() - t0
    say(f"done in {sol.seconds:.2f} s: tf = {sol.tf:.5f} ({sol.status})")
    return sol


def _canonical_theta(r: StructureResult) -> float | None:
    if r.problem.k1 == 0:
        return None
    _, st, z = canonical(r.problem, r.structure, r.z, r.evaluation.xf)
    return float(st.split(z)[1][0])


def as_guess(minimum: dict) -> Guess:
    """A local-minimum record of :func:`global_search` as a warm-start guess."""
    return Guess.from_record(minimum)
