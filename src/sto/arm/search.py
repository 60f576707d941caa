"""The two-link arm's starts for the no-guess search of :mod:`sto.core.search`.

Nothing here is taken from a printed solution: every start comes from a generator that
knows only the problem (its bounds, mu, D or end points). The generators, cheap first
(order: 1, 3 at theta_e0 = +0.3 in full, then 2, 3 at -0.3 and 4 only while the core's
stopping rule, :func:`sto.core.search.saturated`, says that more minima may exist):

1. **Seed from zero** (Eqs 31-32, the paper's procedure): the penalised continuous
   problem solved from (nearly) zero controls at tf0 = :func:`sto.arm.seed.default_tf0`;
   its control zero crossings are the switch-time guess. Covers the broad minima
   (one switch per control at short D) that the descent from rest falls into.
2. **Kinematic branches** (:func:`branch_starts`): the Seed from the low-frequency
   controls of :func:`sto.arm.seed.lowfreq_u0` (first and second cosine modes), the
   elbow torque in both senses relative to the shoulder, at tf0 and 1.5 tf0. The sense
   of the elbow decides whether the elbow's net rotation ends near 0 or winds towards
   +-360 deg; the longer horizon lets the shoulder turn further (past 180 deg at long D).
   For fixed end points the shoulder takes both senses too (no mirror symmetry).
3. **Structure enumeration** (:func:`enumeration_starts`): every initial sign pattern x
   every switch count 1..3 per control (a rest-to-rest maneuver needs at least one
   switch of each control: the zero-switch structures were never certified and cost
   seconds each), the switches evenly spread and at the cosine points
   (:func:`sto.core.search.spread_fractions`) over a time scale (the best certified tf
   so far, else the tf of the Seed from zero, else :func:`rough_tf`), theta_e0 = +-0.3
   rad.
4. **Collocation** (:func:`collocation_starts`, only with ``collocation=True``): a broad
   direct-collocation multistart (:mod:`sto.arm.collocation`, controls not assumed
   bang-bang); the sign changes of its controls are the structure, STO polishes it and
   keeps it if it certifies. The most expensive generator (seconds), used by the sweep
   audit.

The mirror image of a given-distance start (all signs and theta_e0 negated) is the same
minimum, so there u_s(0) = -1 only. The search (phases, merging of minima up to the
symmetries of :mod:`sto.arm.symmetry`) is the generic one of :mod:`sto.core.search`.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np

from sto.core.problem import Problem
from sto.core.search import SPREADS, Start, structure_starts

__all__ = [
    "arm_starts",
    "seed_start",
    "branch_starts",
    "enumeration_starts",
    "collocation_starts",
    "rough_tf",
]

BRANCH_WAVES = ((1, 1), (2, 1))  # lowfreq_u0 modes (shoulder, elbow) of the branch starts
BRANCH_TF_SCALES = (1.0, 1.5)  # ... at these multiples of default_tf0
ENUM_MAX_SWITCHES = 3  # enumeration: 1..3 switches per control
SEED_ERRORS = (np.linalg.LinAlgError, ValueError, FloatingPointError)


def rough_tf(problem: Problem) -> float:
    """Time scale of the starts (time units): :func:`sto.arm.seed.default_tf0` (a
    double-integrator estimate from D and the bounds) stretched by the square root of
    the shoulder inertia 4/3 + mu relative to mu = 1 (Eqs 1-2: time scales as
    sqrt(inertia / torque))."""
    from sto.arm.seed import default_tf0  # the Seed's modules: imported where it runs

    return default_tf0(problem) * math.sqrt((4.0 / 3.0 + problem.system.mu) / (7.0 / 3.0))


def _mirror_signs(problem: Problem, signs):
    """Given distance: u_s(0) = -1 only (the mirror image is the same minimum)."""
    if problem.k1:
        return tuple(s for s in signs if s[0] == -1)
    return tuple(signs)


def _from_seed(problem: Problem, name: str, u0=None, tf0=None, progress=None) -> Start | None:
    # imported where a Seed runs (its C kernels, sto.arm.kernels.seed_c): a solve from a
    # guess needs none of it
    from sto.arm.seed import seed as run_seed
    from sto.core.seed import SEED_MAXITER  # the Seed's iteration budget as a start

    try:
        r = run_seed(problem, u0=u0, tf0=tf0, maxiter=SEED_MAXITER)
    except SEED_ERRORS:
        return None
    g = r.guess()
    sw = tuple(map(tuple, g.switches))
    if not any(sw):
        return None
    free = tuple(g.free0) if problem.k1 and g.free0 is not None else ()
    signs = (tuple(g.signs0),) if g.signs0 is not None else None
    net_e = math.degrees(r.x[-1, 2] - r.x[0, 2])
    net_s = math.degrees(r.x[-1, 3] - r.x[0, 3])
    label = f"{name} (shoulder {net_s:+.0f} deg, elbow {net_e:+.0f} deg)"
    if progress:
        progress(f"Seed {label}: tf = {r.tf:.4f}, crossings {[len(c) for c in sw]}")
    return Start(f"seed {label}", sw, float(g.tf), free, signs)


def seed_start(problem: Problem, progress=None) -> list[Start]:
    """Generator 1: the Seed program (Eqs 31-32) from zero controls, the paper's start."""
    s = _from_seed(problem, "from zero", progress=progress)
    return [s] if s else []


def branch_starts(problem: Problem, progress=None) -> Iterator[Start]:
    """Generator 2: the Seed from the low-frequency controls of
    :func:`sto.arm.seed.lowfreq_u0` (modes ``BRANCH_WAVES``), every sign pattern up to
    the mirror, at ``BRANCH_TF_SCALES`` times :func:`sto.arm.seed.default_tf0`: the
    kinematic branches (elbow net rotation near 0 or winding, shoulder either way and
    far). Fixed end points: the first mode only (all four sign patterns). A generator:
    each Seed runs only when the search draws its start."""
    from sto.arm.seed import default_tf0, lowfreq_u0

    N = 100
    tf0 = default_tf0(problem)
    bounds = np.asarray(problem.system.bounds, float)
    signs = _mirror_signs(problem, ((-1, 1), (-1, -1), (1, 1), (1, -1)))
    waves = BRANCH_WAVES if problem.k1 else BRANCH_WAVES[:1]
    for scale in BRANCH_TF_SCALES:
        for w in waves:
            for sg in signs:
                u0 = lowfreq_u0(N, w, sg) * bounds
                name = f"modes {w} signs {sg} tf0 x{scale:g}"
                s = _from_seed(problem, name, u0, scale * tf0, progress=progress)
                if s:
                    yield s


ENUM_THETA_E0 = (0.3, -0.3)  # enumeration: theta_e0 starts (rad), off the stretched arm
ENUM_SEED_TF = True  # enumeration: the Seed's tf as the time scale before a certified one


def enumeration_starts(
    problem: Problem,
    found,
    theta_e0: float | None = None,
    seed_tf: float | None = None,
    spreads=SPREADS,
) -> list[Start]:
    """Generator 3: :func:`sto.core.search.structure_starts` with 1..3 switches per
    control and every sign pattern up to the mirror, placed by ``spreads`` (even and
    cosine) over the best certified tf of ``found``, else ``seed_tf`` (the tf of the Seed
    from zero, which solves the same problem penalised, Eqs 31-32), else
    :func:`rough_tf`, at ``theta_e0`` (given distance; rad): off the stretched arm
    theta_e0 = 0, from which the SQP stalls at long D (mu = 2, D = 3.8: no certified
    result from theta_e0 = 0).

    The Seed's tf matters where the double-integrator estimate is far too short: at
    mu = 1.428, us_max = 1.064, D = 3.08 (a draw of benchmarks/bench_random.py) the
    Seed from zero does not certify, :func:`rough_tf` is 2.42, and from switches spread
    over 2.42 every start at theta_e0 = +0.3 converged to a (1, 1) extremal of tf
    3.6575, so the stopping rule skipped the other tiers; over the Seed's 3.677 the
    (3, 1) start reaches the minimum 3.3302 (10% faster). Over the 120 sweep points and
    64 draws of that sample, no other tf changed."""
    tfs = [r.tf for r in found]
    tf = min(tfs) if tfs else (seed_tf or rough_tf(problem))
    signs = _mirror_signs(problem, ((-1, 1), (-1, -1), (1, 1), (1, -1)))
    free0 = (theta_e0,) if problem.k1 and theta_e0 is not None else None
    return structure_starts(
        problem,
        max_switches=ENUM_MAX_SWITCHES,
        min_switches=1,
        tf=tf,
        free0=free0,
        signs=signs,
        spreads=spreads,
    )


def _tier(fn, required: bool = False):
    fn.required = required
    return fn


def collocation_starts(problem: Problem, N: int = 60, progress=None) -> list[Start]:
    """Generator 4: the structures of a broad collocation multistart
    (:func:`sto.arm.collocation.broad_multistart`): the sign changes of each control
    (interval midpoints) with its tf and theta_e0, one start per distinct local minimum."""
    from sto.arm.collocation import broad_multistart, switching_structure

    out = []
    for r in broad_multistart(problem, N=N):
        sw, signs = switching_structure(r)
        if not all(sw):
            continue
        free = (r.theta_e0,) if problem.k1 else ()
        out.append(Start(f"collocation {r.start} tf {r.tf:.5f}", sw, r.tf, free, (signs,)))
        if progress:
            progress(f"collocation {r.start}: tf = {r.tf:.5f}, {[len(v) for v in sw]}")
    return out


def arm_starts(problem: Problem, seed: bool = True, collocation: bool = False, progress=None):
    """The arm's starts for :func:`sto.core.search.global_search`, in this order: the
    Seed from zero (``seed``); the enumeration at theta_e0 = +0.3 (run in full: the Seed
    starts are correlated, all may fall into one basin, so the stopping rule does not
    judge them alone); then, while the stopping rule allows, the kinematic branches
    (``seed``), the enumeration at theta_e0 = -0.3 and (``collocation``) the
    collocation multistart."""
    out: list = []
    th = ENUM_THETA_E0
    seeds = seed_start(problem, progress=progress) if seed else []
    out += seeds
    seed_tf = seeds[0].tf if seeds and ENUM_SEED_TF else None
    out.append(
        _tier(lambda found: enumeration_starts(problem, found, th[0], seed_tf), required=True)
    )
    if seed:
        out.append(_tier(lambda found: branch_starts(problem, progress=progress)))
    if problem.k1:
        out.append(_tier(lambda found: enumeration_starts(problem, found, th[1], seed_tf)))
    if collocation:
        out.append(_tier(lambda found: collocation_starts(problem, progress=progress)))
    return out
