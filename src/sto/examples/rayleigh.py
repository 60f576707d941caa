"""The time-optimal Rayleigh problem: a second published bang-bang system for the core.

The Rayleigh oscillator of Maurer & Augustin (2001) and Maurer & Osmolovskii (2004,
"Second order sufficient conditions for time-optimal bang-bang control", SIAM J. Control
Optim. 42, Sec. on the Rayleigh problem):

    x1' = x2,   x2' = -x1 + x2 (1.4 - 0.14 x2^2) + 4 u,   |u| <= 1,

steered from x(0) = (-5, -5) to the origin in minimum time. The optimal control is
bang-bang with two switches, and the literature verifies the SSC for it. It uses
:mod:`sto.core` alone, like :mod:`sto.examples.double_integrator`.
"""

from __future__ import annotations

import numpy as np

from sto.core.problem import Problem
from sto.core.system import BangBangSystem
from sto.errors import check_number

__all__ = ["Rayleigh", "RayleighToOrigin"]

DAMPING = 1.4  # the coefficients of the Rayleigh equation as published
CUBIC = 0.14
GAIN = 4.0


class Rayleigh(BangBangSystem):
    """x1' = x2, x2' = -x1 + x2 (1.4 - 0.14 x2^2) + 4 u, |u| <= u_max: state (x1, x2)."""

    state_names = ("x1", "x2")
    control_names = ("u",)

    def __init__(self, u_max: float = 1.0):
        self.u_max = check_number("u_max", u_max, lo=0.0, lo_open=True)
        self.bounds = np.array([self.u_max])

    def rhs(self, x, u):
        return np.array([x[1], -x[0] + x[1] * (DAMPING - CUBIC * x[1] ** 2) + GAIN * u[0]])

    def jac_x(self, x, u):
        return np.array([[0.0, 1.0], [-1.0, DAMPING - 3.0 * CUBIC * x[1] ** 2]])

    def jac_u(self, x, u):
        return np.array([[0.0], [GAIN]])

    def rhs_symbolic(self, x, u):
        import casadi as ca

        return ca.vertcat(x[1], -x[0] + x[1] * (DAMPING - CUBIC * x[1] ** 2) + GAIN * u[0])

    def rhs_symbolic_key(self):
        return 0  # u_max enters through u only


class RayleighToOrigin(Problem):
    """Minimum time from ``x0`` (default (-5, -5)) to the origin, Psi = x(tf)."""

    kind = "rayleigh"
    free_names = ()
    psi_names = ("x1(tf)", "x2(tf)")

    def __init__(self, x0=(-5.0, -5.0), u_max: float = 1.0):
        self.x0 = np.array([check_number(f"x0[{i}]", v) for i, v in enumerate(x0)], float)
        if self.x0.shape != (2,) or not np.any(self.x0):
            raise ValueError("x0: two numbers, not both zero")
        self.system = Rayleigh(u_max)

    def initial_state(self, p0):
        return self.x0.copy(), np.zeros((2, 0))

    def terminal(self, xf, p0):
        return np.array(xf, float), np.eye(2), np.zeros((2, 0))

    def terminal_symbolic(self, xf, p0):
        return xf

    def rough_tf(self):
        return 4.0

    def describe(self):
        return {
            "problem": self.kind,
            "x0": [float(v) for v in self.x0],
            "u_max": self.system.u_max,
        }
