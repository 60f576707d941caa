"""The two-link arm's starts for the no-guess search of :mod:`sto.core.search`.

The paper gets its first guesses from the Seed program (Eqs 31-32) and notes that "many
local minima are possible" (the narrow symmetric minima are "not easy to find because
broader local minima exist in which each control has one switch"). The arm's problems
(:mod:`sto.arm.problems`) therefore hand the core two deterministic families of starts:

1. **Seed starts** (:mod:`sto.arm.seed`): the penalised continuous problem solved from
   zero controls and from a symmetric pattern; the zero crossings of its controls are the
   switch-time guesses (the paper's procedure). Used when ``seed=True``.
2. **Structure templates**: the control shapes of Fig. 4 scaled to a rough tf.

The search itself (phases, merging of minima up to the symmetries of
:mod:`sto.arm.symmetry`) is the generic one of :mod:`sto.core.search`.
"""

from __future__ import annotations

import math

import numpy as np

from sto.arm.seed import seed as run_seed
from sto.arm.seed import symmetric_u0
from sto.core.problem import Problem
from sto.core.search import Start

__all__ = ["arm_starts", "template_starts", "seed_starts", "rough_tf"]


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
    if problem.k1 == 0:  # fixed end points: a slower time scale as well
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
# symmetric long-maneuver pattern (sto.arm.seed.symmetric_u0), which the zero start misses
# at D = 2.7 and 3.0


def seed_starts(problem: Problem, progress=None) -> list[Start]:
    """Starts from the Seed program (Eqs 31-32): its control zero crossings."""
    out = []
    for kind in SEED_STARTS:
        u0 = None
        if kind == "symmetric":
            if problem.system.m != 2:
                continue
            u0 = symmetric_u0(100) * problem.system.bounds
        try:
            r = run_seed(problem, u0=u0, tf0=rough_tf(problem) if u0 is not None else None)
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


def arm_starts(problem: Problem, seed: bool = True, templates: bool = True, progress=None):
    """The arm's starts: Seed starts (``seed``) and structure templates (``templates``)."""
    out: list[Start] = []
    if seed:
        out += seed_starts(problem, progress=progress)
    if templates:
        out += template_starts(problem)
    return out
