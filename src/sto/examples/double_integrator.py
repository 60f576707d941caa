"""The double integrator x'' = u, |u| <= u_max: an analytic reference for the core.

Rest to rest over a distance d, the minimum time is tf = 2 sqrt(d / u_max) with one switch
at tf / 2. It uses :mod:`sto.core` alone, which is how any other bang-bang system is added.
"""

from __future__ import annotations

import numpy as np

from sto.core.problem import Problem
from sto.core.system import BangBangSystem
from sto.errors import check_number

__all__ = ["DoubleIntegrator", "RestToRest"]


class DoubleIntegrator(BangBangSystem):
    """x'' = u, |u| <= u_max: state (position, velocity).

    The rest-to-rest transfer over a distance d has the known optimum
    tf = 2 sqrt(d / u_max) with one switch at tf / 2; the tests use it as an analytic
    reference for every part of the STO machinery. RK4 is exact for this system.
    """

    state_names = ("position", "velocity")
    control_names = ("u",)

    def __init__(self, u_max: float = 1.0):
        self.u_max = float(u_max)
        self.bounds = np.array([self.u_max])

    def rhs(self, x, u):
        return np.array([x[1], u[0]])

    def jac_x(self, x, u):
        return np.array([[0.0, 1.0], [0.0, 0.0]])

    def jac_u(self, x, u):
        return np.array([[0.0], [1.0]])

    def rhs_symbolic(self, x, u):
        import casadi as ca

        return ca.vertcat(x[1], u[0])

    def rhs_symbolic_key(self):
        return 0  # u_max enters through u only

    def flow_arcs(self, x0, times, U, hgrid):
        """Exact flow (what RK4 gives for this system, without the steps)."""
        taus = np.maximum(np.diff(times), 0.0)
        X = np.empty((len(taus) + 1, 2))
        PHI = np.empty((len(taus), 2, 2))
        X[0] = x0
        for k, (tau, u) in enumerate(zip(taus, U[:, 0], strict=True)):
            p, v = X[k]
            X[k + 1] = (p + v * tau + 0.5 * u * tau * tau, v + u * tau)
            PHI[k] = ((1.0, tau), (0.0, 1.0))
        return X, PHI


class RestToRest(Problem):
    """Double integrator from rest at 0 to rest at ``d``: tf = 2 sqrt(d / u_max)."""

    kind = "double_integrator"
    free_names = ()
    psi_names = ("position - d", "velocity")

    def __init__(self, d: float = 1.0, u_max: float = 1.0):
        self.d = check_number("d", d, lo=0.0, lo_open=True)
        self.system = DoubleIntegrator(check_number("u_max", u_max, lo=0.0, lo_open=True))

    def initial_state(self, p0):
        return np.zeros(2), np.zeros((2, 0))

    def terminal(self, xf, p0):
        return np.array([xf[0] - self.d, xf[1]]), np.eye(2), np.zeros((2, 0))

    def terminal_symbolic(self, xf, p0):
        import casadi as ca

        return ca.vertcat(xf[0] - self.d, xf[1])

    def describe(self):
        return {"problem": self.kind, "d": self.d, "u_max": self.system.u_max}
