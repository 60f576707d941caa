"""The Seed program on the two-link arm: Eqs (31)-(32) with the arm's compiled RK4 step.

The penalised problem of Eq. (31), its discretisation, the restoration and the two
descents (``"fcnopt"``, ``"fast"``) are generic and live in :mod:`sto.core.seed`; this
module adds what is the arm's own: the RK4 step map with its Jacobians from the compiled
kernels of :mod:`sto.arm.kernels` (``_arm_forward``: C in ``seed.c``, its numba twin in
:mod:`sto.arm.kernels.seed_numba`), and the arm's guess form
``ArmGuess(ts, te, tf, theta_e0, us0, ue0)`` (:class:`SeedResult`). :func:`seed` is the
core's Seed with both; any other system runs through it unchanged (the generic path).

On the arm (mu = 1, unit bounds, N = 100; timings in benchmarks/RESULTS.md,
"Measurements behind the solver's rules") the zero crossings from the default start (zero
controls, theta_e0 = 0, tf0 of :func:`default_tf0`) are the STO switch times to within
one interval at D = 1.4, at D = 3.9 (the symmetric maneuver, the elbow turning about
380 deg) and for the fixed end points (0, 0) -> (135 deg, -360 deg). The Seed is a local
method: other starts can end in other local minima (at D = 1.4, theta_e0 = -0.5 gives the
two-shoulder-switch one, tf = 2.180); at D = 2.7 the winding maneuver is reached from the
low-frequency starts of :func:`lowfreq_u0` at a longer tf0 (the no-guess search runs a
small family of them, :mod:`sto.arm.search`).

The starting tf0 of :func:`default_tf0` lies below the optimum on purpose: with unit
bounds it is 1.68 at D = 1.4 and 2.47 at D = 3.9 (the optima: 2.16, 2.91). From a long
tf0 the descent prefers other local minima (at D = 1.4 the two-shoulder-switch one, tf =
2.180, from every tf0 >= 2.6 tried). The default start's signs, u_s negative and u_e
positive, are those of the canonical image (:mod:`sto.arm.symmetry`); it moves the tip a
little, since at u = 0 the arm does not move and the tip travel of Eq. (5), a distance,
is not differentiable.
"""

from __future__ import annotations

import numpy as np

from sto.arm.guess import ArmGuess
from sto.arm.kernels import seed_kernels
from sto.arm.model import TwoLinkArm
from sto.core import seed as _core
from sto.core.problem import Problem
from sto.core.seed import (  # noqa: F401 (re-exported: importable from here as before)
    DP_MAX,
    DTF_MAX,
    DV_MAX,
    FAST_RADIUS,
    METHODS,
    _generic_forward,  # the tests compare the compiled and generic paths
    continuation,
    default_tf0,
    default_u0,
    lowfreq_u0,
)

__all__ = ["SeedResult", "seed", "METHODS", "default_tf0", "default_u0", "lowfreq_u0"]


# -- the arm's discrete dynamics: RK4 steps with their Jacobians --------------------------
class _Discrete(_core._Discrete):
    """The penalised problem of Eq. (31) (:class:`sto.core.seed._Discrete`), with the
    compiled step map ``_arm_forward`` (:func:`sto.arm.kernels.seed_kernels`) for the arm
    itself (a subclass of :class:`TwoLinkArm` may change the dynamics: it takes the generic
    path)."""

    def __init__(self, problem: Problem, N: int, B: float):
        super().__init__(problem, N, B)
        self.arm = type(self.system) is TwoLinkArm

    def step_map(self, x0, V, tf, jac):
        if not self.arm:
            return super().step_map(x0, V, tf, jac)
        s = self.system
        return seed_kernels()._arm_forward(
            x0, np.ascontiguousarray(V), tf, s.mu, s.bounds[0], s.bounds[1], jac
        )


class SeedResult(_core.SeedResult):
    """A solution of the penalised problem of Eq. (31) and the STO guess it implies
    (:class:`sto.core.seed.SeedResult`), in the arm's guess form for the arm."""

    def guess(self) -> ArmGuess:
        """The STO first guess: switch times at the zero crossings, the initial signs.

        For the two-link arm ``ArmGuess(ts, te, tf, theta_e0, us0, ue0)``; theta_e0 is
        wrapped into [-pi, pi) (an exact symmetry of the given-distance problem: the
        state equations and Eq. 5 see theta_e only through sin and cos). Other systems get
        the generic ``Guess(switches=..., signs0=..., free0=..., tf=...)``.
        """
        if not (self.u.shape[1] == 2 and isinstance(self.problem.system, TwoLinkArm)):
            return super().guess()
        cross, signs, free0 = self._guess_parts()
        return ArmGuess(
            ts=cross[0],
            te=cross[1],
            tf=float(self.tf),
            theta_e0=float(free0[0]) if len(free0) else None,
            us0=signs[0],
            ue0=signs[1],
        )


def seed(problem: Problem, *args, **kwargs) -> SeedResult:
    """Solve the penalised problem of Eqs (31)-(32) from (nearly) zero controls:
    :func:`sto.core.seed.seed` (the same parameters, and its notes on the zero start and
    the phases) with the arm's compiled step map and guess form.

    Returns
    -------
    SeedResult
    """
    return _core.seed(problem, *args, discrete=_Discrete, result_type=SeedResult, **kwargs)
