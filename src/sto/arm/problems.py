"""Boundary conditions of minimum-time problems, Eqs (7)-(9).

A problem adds to a bang-bang system the initial state, with k1 free components
x0^(k1) (Eq. 7), the q terminal conditions Psi(x(tf), x0^(k1)) = 0 with their Jacobians
(Eq. 8), and the cost J = tf (Eq. 9). The STO core sees only this interface.
"""

from __future__ import annotations

import math

import numpy as np

from sto.arm.geometry import D_MAX, distance, tip_offset, tip_offset_terms
from sto.arm.guess import arm_fields
from sto.arm.model import THETA_E, THETA_S, TwoLinkArm
from sto.arm.search import arm_starts, rough_tf
from sto.arm.spec import END_ANGLES, ProblemKind, problem_fields
from sto.arm.symmetry import (
    canonical_fixed_endpoints,
    canonical_given_distance,
    reversed_mirror,
    reversible,
)
from sto.core.problem import Problem
from sto.errors import InputError, check_number

__all__ = [
    "ProblemKind",
    "GivenDistance",
    "FixedEndpoints",
    "stretched_equivalents",
    "problem_from_spec",
    "D_MAX",
]


class _ArmProblem(Problem):
    """What the arm's problems share: their parameters and the starts of the search."""

    arm: TwoLinkArm
    D: float

    def describe(self):
        """mu, the torque bounds and the tip travel D, as record keys."""
        a = self.arm
        out = {"problem": self.kind.value, "mu": a.mu, "us_max": a.us_max, "ue_max": a.ue_max}
        out["D"] = self.D
        return out

    def solution_fields(self, switches, signs0, free0):
        """The arm's names: theta_e0, ts, te, us0, ue0 (:func:`sto.arm.guess.arm_fields`)."""
        return arm_fields(switches, signs0, free0)

    def rough_tf(self):
        """A time scale for the search's starts (:func:`sto.arm.search.rough_tf`)."""
        return rough_tf(self)

    def search_starts(self, progress=None, seed=True, collocation=False):
        """The arm's starts (:func:`sto.arm.search.arm_starts`): Seed from zero, then the
        kinematic branches, the structure enumeration and (``collocation``) the
        collocation multistart."""
        return arm_starts(self, seed=seed, collocation=collocation, progress=progress)


class GivenDistance(_ArmProblem):
    """Rest to rest, the tip travels a given distance D; theta_e(t0) is free.

    theta_s(t0) = 0 without loss of generality (the problem is invariant under a rotation
    of the whole workspace). Terminal conditions: omega_s(tf) = omega_e(tf) = 0 and the
    corrected Eq. (5) (erratum 2) equal to D.

    At D = 4 (fully stretched at both ends) the gradient of the distance vanishes, so the
    distance condition is degenerate; :class:`GivenDistance` refuses D = 4 and
    ``sto.solve`` answers it by the equivalent fixed-end-point problems
    (see :func:`stretched_equivalents`).
    """

    kind = ProblemKind.GIVEN_DISTANCE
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
        xf = np.asarray(xf, float).tolist()  # Python floats: the same values, faster scalars
        the0 = float(p0[0])
        ths, the = xf[THETA_S], xf[THETA_E]
        # the corrected Eq. (5) (erratum 2), its sines and cosines kept for Psi_x
        dx, dy, (c0, s0, cs, ss, ce, se) = tip_offset_terms(the0, ths, the)
        d = math.hypot(dx, dy)
        psi = np.array([xf[0], xf[1], d - self.D])
        Px = np.zeros((3, 4))
        Px[0, 0] = 1.0
        Px[1, 1] = 1.0
        if d > 0.0:
            # d(d)/d(angle) = (dx * d(dx) + dy * d(dy)) / d
            Px[2, THETA_S] = (dx * (ss + se) + dy * (-cs - ce)) / d
            Px[2, THETA_E] = (dx * se - dy * ce) / d
            Pp = np.array([[0.0], [0.0], [(-dx * s0 + dy * c0) / d]])
        else:
            Pp = np.zeros((3, 1))
        return psi, Px, Pp

    def terminal_value(self, xf, p0):
        """Psi alone, as :meth:`terminal` computes it."""
        xf = np.asarray(xf, float).tolist()
        dx, dy = tip_offset(float(p0[0]), xf[THETA_S], xf[THETA_E])  # corrected Eq. (5)
        return np.array([xf[0], xf[1], math.hypot(dx, dy) - self.D])

    def initial_state_symbolic(self, p0):
        import casadi as ca

        return ca.vertcat(0.0, 0.0, p0[0], 0.0)

    def terminal_symbolic(self, xf, p0):
        """Psi for CasADi symbols (second derivatives, :mod:`sto.core.second_order`)."""
        import casadi as ca

        from sto.arm.symbolic import distance as distance_symbolic

        d = distance_symbolic(p0[0], xf[THETA_S], xf[THETA_E])  # corrected Eq. (5)
        return ca.vertcat(xf[0], xf[1], d - self.D)

    def symbolic_key(self):
        """Psi depends on D alone (the arm's mu and torque bounds do not enter it)."""
        return self.D

    def default_free(self):
        """theta_e0 starts at 0 rad."""
        return np.zeros(1)

    def canonical(self, structure, z, xf):
        """Mirror and time reversal (:mod:`sto.arm.symmetry`)."""
        return canonical_given_distance(structure, z, xf)

    def sign_patterns(self):
        """The canonical signs (u_s(0), u_e(0)) = (-1, +1), then (+1, +1). The mirror maps
        the start (signs s, theta_e0) onto (-s, -theta_e0), and both are reported in the
        same canonical form: the patterns with u_e(0) = -1 are the mirror images of these
        two, their starts taken with -theta_e0."""
        return [(-1, 1), (1, 1)]

    def equivalents(self):
        """At D = 4 the distance condition is degenerate: :func:`stretched_equivalents`."""
        return stretched_equivalents(self) if self.D >= D_MAX else None

    def equivalents_note(self, merged):
        """The message's note at D = 4."""
        if merged:
            return "D = 4 solved as the equivalent fixed-end-point problems"
        return "D = 4 solved as the equivalent fixed-end-point problem"

    def wrap_free(self, free0):
        """theta_e0 into [-pi, pi): an exact symmetry (the state equations and Eq. 5 see
        theta_e only through sin and cos)."""
        out = np.array(free0, float)
        out[0] = (out[0] + math.pi) % (2.0 * math.pi) - math.pi
        return out


class FixedEndpoints(_ArmProblem):
    """Rest to rest between given joint angles (the problem of Fig. 3, Eqs 35-36).

    ``theta0 = (theta_s0, theta_e0)`` and ``thetaf = (theta_sf, theta_ef)`` in radians.
    No initial state is free (k1 = 0); Psi = (omega_s, omega_e, theta_e - theta_ef,
    theta_s - theta_sf) at tf.
    """

    kind = ProblemKind.FIXED_ENDPOINTS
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

    def terminal_symbolic(self, xf, p0):
        """Psi for CasADi symbols (second derivatives, :mod:`sto.core.second_order`)."""
        import casadi as ca

        return ca.vertcat(xf[0], xf[1], xf[THETA_E] - self.thetaf[1], xf[THETA_S] - self.thetaf[0])

    def symbolic_key(self):
        """x0 and Psi depend on the end angles alone."""
        return (self.theta0, self.thetaf)

    def describe(self):
        """The arm's parameters, D and the end angles (degrees), as record keys."""
        return {
            **super().describe(),
            "ths0_deg": math.degrees(self.theta0[0]),
            "the0_deg": math.degrees(self.theta0[1]),
            "ths_f_deg": math.degrees(self.thetaf[0]),
            "the_f_deg": math.degrees(self.thetaf[1]),
        }

    def canonical(self, structure, z, xf):
        """Reversal + mirror where it maps the end points onto themselves."""
        return canonical_fixed_endpoints(self.theta0, self.thetaf, structure, z)

    def start_images(self, structure, z):
        """Reversal + mirror (:func:`sto.arm.symmetry.reversed_mirror`) where it maps the
        end points onto themselves (:func:`sto.arm.symmetry.reversible`): at D = 4 both
        equivalent problems; the search then skips about a quarter of its enumeration."""
        if reversible(self.theta0, self.thetaf):
            return [reversed_mirror(structure, z)]
        return []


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


def problem_from_spec(spec, where: str = "", labels=None) -> GivenDistance | FixedEndpoints:
    """The one builder of the arm's problems, from a record-like mapping: its fields as
    :func:`sto.arm.spec.problem_fields` parses them (the keys of a JSON record, each in
    its range; ``where`` and ``labels`` name the fields in error messages).

    Raises
    ------
    InputError
        Naming the field and its allowed range.
    """
    f = problem_fields(spec, where, labels)
    arm = TwoLinkArm(mu=f["mu"], us_max=f["us_max"], ue_max=f["ue_max"])
    if f["problem"] is ProblemKind.GIVEN_DISTANCE:
        return GivenDistance(arm, f["D"])
    r = [math.radians(f[k]) for k in END_ANGLES]
    return FixedEndpoints(arm, (r[0], r[1]), (r[2], r[3]))
