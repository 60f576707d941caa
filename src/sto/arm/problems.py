"""Boundary conditions of minimum-time problems, Eqs (7)-(9).

A problem adds to a bang-bang system the initial state, with k1 free components
x0^(k1) (Eq. 7), the q terminal conditions Psi(x(tf), x0^(k1)) = 0 with their Jacobians
(Eq. 8), and the cost J = tf (Eq. 9). The STO core sees only this interface.
"""

from __future__ import annotations

import math

import numpy as np

from sto.arm.model import THETA_E, THETA_S, TwoLinkArm, distance
from sto.arm.search import arm_starts, rough_tf
from sto.arm.symmetry import canonical_fixed_endpoints, canonical_given_distance
from sto.core.problem import Problem
from sto.errors import InputError, check_number

__all__ = ["GivenDistance", "FixedEndpoints", "stretched_equivalents", "D_MAX"]

D_MAX = 4.0  # fully stretched at both ends: the largest tip travel, in link lengths


class GivenDistance(Problem):
    """Rest to rest, the tip travels a given distance D; theta_e(t0) is free.

    theta_s(t0) = 0 without loss of generality (the problem is invariant under a rotation
    of the whole workspace). Terminal conditions: omega_s(tf) = omega_e(tf) = 0 and the
    corrected Eq. (5) (erratum 2) equal to D.

    At D = 4 (fully stretched at both ends) the gradient of the distance vanishes, so the
    distance condition is degenerate; :class:`GivenDistance` refuses D = 4 and
    ``sto.solve`` answers it by the equivalent fixed-end-point problems
    (see :func:`stretched_equivalents`).
    """

    kind = "given_distance"
    free_names = ("theta_e0",)
    psi_names = ("omega_s(tf)", "omega_e(tf)", "distance - D")

    def __init__(self, arm: TwoLinkArm, D: float):
        self.system = arm
        self.arm = arm
        self.D = check_number("D", D, lo=0.0, hi=D_MAX, lo_open=True)

    def __repr__(self) -> str:
        return f"GivenDistance({self.arm!r}, D={self.D:g})"

    def initial_state(self, p0):
        x0 = np.array([0.0, 0.0, p0[0], 0.0])
        dx0 = np.zeros((4, 1))
        dx0[THETA_E, 0] = 1.0
        return x0, dx0

    def terminal(self, xf, p0):
        the0 = p0[0]
        ths, the = xf[THETA_S], xf[THETA_E]
        # Corrected Eq. (5) (erratum 2): outer link at theta_s(tf) + theta_e(tf).
        dx = 1.0 + math.cos(the0) - math.cos(ths) - math.cos(ths + the)
        dy = math.sin(the0) - math.sin(ths) - math.sin(ths + the)
        d = math.hypot(dx, dy)
        psi = np.array([xf[0], xf[1], d - self.D])
        Px = np.zeros((3, 4))
        Px[0, 0] = 1.0
        Px[1, 1] = 1.0
        if d > 0.0:
            # d(d)/d(angle) = (dx * d(dx) + dy * d(dy)) / d
            Px[2, THETA_S] = (
                dx * (math.sin(ths) + math.sin(ths + the))
                + dy * (-math.cos(ths) - math.cos(ths + the))
            ) / d
            Px[2, THETA_E] = (dx * math.sin(ths + the) - dy * math.cos(ths + the)) / d
            Pp = np.array([[0.0], [0.0], [(-dx * math.sin(the0) + dy * math.cos(the0)) / d]])
        else:
            Pp = np.zeros((3, 1))
        return psi, Px, Pp

    def default_free(self):
        return np.zeros(1)

    def describe(self):
        a = self.arm
        return {
            "problem": self.kind,
            "mu": a.mu,
            "us_max": a.us_max,
            "ue_max": a.ue_max,
            "D": self.D,
        }

    def canonical(self, structure, z, xf):
        """Mirror and time reversal (:mod:`sto.arm.symmetry`)."""
        return canonical_given_distance(structure, z, xf)

    def equivalents(self):
        """At D = 4 the distance condition is degenerate: :func:`stretched_equivalents`."""
        return stretched_equivalents(self) if self.D >= D_MAX else None

    def rough_tf(self):
        return rough_tf(self)

    def search_starts(self, progress=None, seed=True, collocation=False):
        """The arm's starts (:func:`sto.arm.search.arm_starts`): Seed from zero, then the
        kinematic branches, the structure enumeration and (``collocation``) the
        collocation multistart."""
        return arm_starts(self, seed=seed, collocation=collocation, progress=progress)


class FixedEndpoints(Problem):
    """Rest to rest between given joint angles (the problem of Fig. 3, Eqs 35-36).

    ``theta0 = (theta_s0, theta_e0)`` and ``thetaf = (theta_sf, theta_ef)`` in radians.
    No initial state is free (k1 = 0); Psi = (omega_s, omega_e, theta_e - theta_ef,
    theta_s - theta_sf) at tf.
    """

    kind = "fixed_endpoints"
    free_names = ()
    psi_names = ("omega_s(tf)", "omega_e(tf)", "theta_e(tf) - theta_ef", "theta_s(tf) - theta_sf")

    def __init__(self, arm: TwoLinkArm, theta0=(0.0, 0.0), thetaf=(0.0, 0.0)):
        self.system = arm
        self.arm = arm
        names = ("theta_s0", "theta_e0", "theta_sf", "theta_ef")
        vals = [check_number(nm, v) for nm, v in zip(names, (*theta0, *thetaf), strict=True)]
        self.theta0 = (vals[0], vals[1])
        self.thetaf = (vals[2], vals[3])
        if self.theta0 == self.thetaf:
            raise InputError("thetaf", "must differ from theta0 (a zero-time maneuver)")

    def __repr__(self) -> str:
        return f"FixedEndpoints({self.arm!r}, theta0={self.theta0}, thetaf={self.thetaf})"

    @property
    def D(self) -> float:
        """Tip travel between the end points (corrected Eq. 5 with a general theta_s0)."""
        (s0, e0), (sf, ef) = self.theta0, self.thetaf
        return distance(e0, sf - s0, ef)

    def initial_state(self, p0):
        return np.array([0.0, 0.0, self.theta0[1], self.theta0[0]]), np.zeros((4, 0))

    def terminal(self, xf, p0):
        psi = np.array([xf[0], xf[1], xf[THETA_E] - self.thetaf[1], xf[THETA_S] - self.thetaf[0]])
        Px = np.zeros((4, 4))
        Px[0, 0] = Px[1, 1] = Px[2, THETA_E] = Px[3, THETA_S] = 1.0
        return psi, Px, np.zeros((4, 0))

    def describe(self):
        a = self.arm
        return {
            "problem": self.kind,
            "mu": a.mu,
            "us_max": a.us_max,
            "ue_max": a.ue_max,
            "D": self.D,
            "ths0_deg": math.degrees(self.theta0[0]),
            "the0_deg": math.degrees(self.theta0[1]),
            "ths_f_deg": math.degrees(self.thetaf[0]),
            "the_f_deg": math.degrees(self.thetaf[1]),
        }

    def canonical(self, structure, z, xf):
        """Reversal + mirror where it maps the end points onto themselves."""
        return canonical_fixed_endpoints(self.theta0, self.thetaf, structure, z)

    def rough_tf(self):
        return rough_tf(self)

    def search_starts(self, progress=None, seed=True, collocation=False):
        """The arm's starts (:func:`sto.arm.search.arm_starts`): Seed from zero, then the
        kinematic branches, the structure enumeration and (``collocation``) the
        collocation multistart."""
        return arm_starts(self, seed=seed, collocation=collocation, progress=progress)


def stretched_equivalents(problem: GivenDistance) -> list[FixedEndpoints]:
    """Fixed-end-point problems equivalent to D = 4: the arm stretched at both ends.

    D = 4 forces theta_e(t0) = theta_e(tf) = 0 (mod 2 pi) and theta_s(tf) = pi (mod 2 pi).
    The elbow may also wind once (theta_ef = -/+ 2 pi), which is how the long symmetric
    maneuvers move; mirror images are equivalent, so one sign of each is enough.
    """
    arm = problem.arm
    return [
        FixedEndpoints(arm, (0.0, 0.0), (math.pi, 0.0)),
        FixedEndpoints(arm, (0.0, 0.0), (math.pi, -2.0 * math.pi)),
    ]
