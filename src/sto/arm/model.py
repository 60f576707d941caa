"""The planar two-link manipulator of Meier & Bryson (1990), Eqs (1)-(5).

State x = (omega_s, omega_e, theta_e, theta_s): the absolute angular rates of the inner
and outer link, the relative (elbow) angle and the shoulder angle. Controls u = (u_s,
u_e): shoulder and elbow torques divided by m L^2, |u_s| <= us_max, |u_e| <= ue_max.
Time is in units of 1/sqrt(T_max/(m L^2)), lengths in link lengths L.

Erratum 1 (mu): the text says mu = m/M, but Eqs (1)-(2) follow from a Lagrangian
derivation only with mu = M/m, the tip mass over the link mass. The denominator of
Eqs (1)-(2), 7/36 + 2/3 mu + (mu + 1/2)^2 sin^2 theta_e, is then the determinant of the
mass matrix [[4/3 + mu, (1/2 + mu) cos], [(1/2 + mu) cos, 1/3 + mu]] (checked in
tests/unit/test_model.py against an independent derivation).

Erratum 2 (Eq. 5): the printed distance uses cos/sin(theta_e(tf)) where the geometry,
and the worked example D/L = 3.6955 of Eqs (34)-(35), need the absolute angle of the
outer link, theta_s(tf) + theta_e(tf). :func:`distance` implements the corrected form.
"""

from __future__ import annotations

import math

import numpy as np

from sto.arm.geometry import D_MAX, distance, tip_offset, tip_position  # noqa: F401 (re-exported)
from sto.arm.kernels import arm
from sto.core.system import BangBangSystem
from sto.errors import check_number

__all__ = ["TwoLinkArm", "mass_matrix"]

OMEGA_S, OMEGA_E, THETA_E, THETA_S = 0, 1, 2, 3

# Eqs (1)-(4) and the arcs are compiled kernels (sto.arm.kernels: C, or their numba twins
# where no C compiler works); the numba names of the formulas, which the Seed's kernels
# inline, are importable from here as before, numba imported only when one is asked for.
_NUMBA_NAMES = ("DEN0", "affine_kernel", "accel_kernel", "jac_entries_kernel", "fu_kernel",
                "rhs_kernel", "jac_kernel")  # fmt: skip


def __getattr__(name: str):
    """The numba kernels of :data:`_NUMBA_NAMES` (PEP 562: imported on first use)."""
    if name in _NUMBA_NAMES:
        from sto.arm.kernels import arm_numba

        return getattr(arm_numba, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# -- the arm as a bang-bang system -------------------------------------------------------
def mass_matrix(theta_e: float, mu: float) -> np.ndarray:
    """Mass matrix in (omega_s, omega_e), in units of m L^2 (erratum 1: mu = M/m)."""
    c = math.cos(theta_e)
    return np.array([[4.0 / 3.0 + mu, (0.5 + mu) * c], [(0.5 + mu) * c, 1.0 / 3.0 + mu]])


class TwoLinkArm(BangBangSystem):
    """Two rigid links of length L and mass m with a tip mass M = mu m, Eqs (1)-(4).

    Parameters
    ----------
    mu : tip mass over link mass, M/m (erratum 1), >= 0 (0: two bare links).
    us_max, ue_max : torque bounds of shoulder and elbow (units of m L^2 / time^2).
    """

    state_names = ("omega_s", "omega_e", "theta_e", "theta_s")
    control_names = ("u_s", "u_e")

    def __init__(self, mu: float = 1.0, us_max: float = 1.0, ue_max: float = 1.0):
        self.mu = check_number("mu", mu, lo=0.0)  # mu = 0: no tip mass (the atlas row)
        self.us_max = check_number("us_max", us_max, lo=0.0, lo_open=True)
        self.ue_max = check_number("ue_max", ue_max, lo=0.0, lo_open=True)
        self.bounds = np.array([self.us_max, self.ue_max])

    def __repr__(self) -> str:
        return f"TwoLinkArm(mu={self.mu:g}, us_max={self.us_max:g}, ue_max={self.ue_max:g})"

    def rhs(self, x, u):
        return arm().rhs_kernel(np.asarray(x, float), float(u[0]), float(u[1]), self.mu)

    def jac_x(self, x, u):
        return arm().jac_kernel(np.asarray(x, float), float(u[0]), float(u[1]), self.mu)

    def jac_u(self, x, u):
        """f_u: the columns multiplying u_s and u_e in Eqs (1)-(2) (f is affine in u)."""
        return arm().fu_kernel(np.asarray(x, float), self.mu)

    def rhs_symbolic(self, x, u):
        """Eqs (1)-(4) for CasADi symbols (the CasADi form of :mod:`sto.arm.symbolic`,
        so the formulas are not typed a third time); differentiated automatically by
        :mod:`sto.core.second_order`."""
        from sto.arm.symbolic import rhs

        return rhs(x, u, self.mu)

    def rhs_symbolic_key(self):
        return self.mu  # the bounds enter through u only

    def rhs_many(self, X, U):
        """f at many points: X (M, 4), U (M, 2) -> (M, 4)."""
        X = np.ascontiguousarray(X, dtype=float)
        U = np.ascontiguousarray(U, dtype=float)
        return arm()._rhs_many(X, U, self.mu)

    def jac_u_many(self, X, U=None):
        """f_u at many points: X (M, 4) -> (M, 4, 2) (f is affine in u: U is not used)."""
        return arm()._fu_many(np.ascontiguousarray(X, dtype=float), self.mu)

    def flow_arcs(self, x0, times, U, hgrid, stm=True):
        """The compiled kernel ``_flow_arcs`` (:mod:`sto.arm.kernels`); ``stm=False``
        integrates the states alone (the transition matrices then have shape (0, 4, 4))."""
        x0, times = np.asarray(x0, float), np.asarray(times, float)
        U = np.ascontiguousarray(U, dtype=float)
        return arm()._flow_arcs(x0, times, U, float(hgrid), self.mu, stm)

    def flow_jumps(self, x0, times, U, hgrid):
        """The compiled kernel ``_flow_jumps`` where C compiled; else the default's
        composition of the numba twins (the same numbers)."""
        fused = getattr(arm(), "_flow_jumps", None)
        if fused is None:
            return super().flow_jumps(x0, times, U, hgrid)
        x0, times = np.asarray(x0, float), np.asarray(times, float)
        return fused(x0, times, np.ascontiguousarray(U, dtype=float), float(hgrid), self.mu)

    def states_arcs(self, x0, times, U, hgrid):
        return self.flow_arcs(x0, times, U, hgrid, stm=False)[0]

    def nodes_arcs(self, x0, times, U, hgrid):
        return arm()._nodes_arcs(*self._arc_args(x0, times, U, hgrid))

    def nodes_states_arcs(self, x0, times, U, hgrid):
        """:meth:`nodes_arcs` and the states at the arc boundaries of :meth:`states_arcs`
        (the same numbers) from one pass of the compiled kernel."""
        return arm()._nodes_states_arcs(*self._arc_args(x0, times, U, hgrid))

    def _arc_args(self, x0, times, U, hgrid) -> tuple:
        """The arguments of the compiled arc kernels: float arrays, U C-contiguous."""
        x0, times = np.asarray(x0, float), np.asarray(times, float)
        return x0, times, np.ascontiguousarray(U, dtype=float), float(hgrid), self.mu

    def costate_arcs(self, xf, lamf, times, U, hgrid):
        return arm()._costate_arcs(
            np.asarray(xf, float),
            np.asarray(lamf, float),
            np.asarray(times, float),
            np.ascontiguousarray(U, dtype=float),
            float(hgrid),
            self.mu,
        )

    def kinetic_energy(self, x: np.ndarray) -> float:
        """T = 1/2 w^T M(theta_e) w with w = (omega_s, omega_e)."""
        w = np.array([x[OMEGA_S], x[OMEGA_E]])
        return 0.5 * float(w @ mass_matrix(x[THETA_E], self.mu) @ w)

    def joint_power(self, x: np.ndarray, u: np.ndarray) -> float:
        """Power of the joint torques: u_s omega_s + u_e (omega_e - omega_s)."""
        return float(u[0] * x[OMEGA_S] + u[1] * (x[OMEGA_E] - x[OMEGA_S]))
