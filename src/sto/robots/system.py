"""A robot's minimum-time problem: x = (q, qd), normalised torques, rest to rest.

x' = (qd, M(q)^-1 (tau - h(q, qd))) with tau_i = tau_max_i u_i, |u_i| <= 1 (Eq. 6 of
Meier & Bryson 1990 for any serial arm; their Eqs 1-4 are the case n = 2). Time is
measured in ``time_unit`` seconds: with s = t / T the rates are dq/ds = T qd and
d^2 q / ds^2 = T^2 qdd, so the same equations hold in s with M^-1 scaled by T^2.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca

from sto.core.symbolic import SymbolicSystem, fixed_endpoints
from sto.core.symbolic.problem import SymbolicProblem
from sto.errors import InputError, check_number
from sto.robots.dynamics import JointDynamics

__all__ = ["RobotSystem", "robot_system", "rest_to_rest"]


class RobotSystem(SymbolicSystem):
    """A :class:`sto.SymbolicSystem` that keeps its :class:`JointDynamics` and time unit."""

    dynamics: JointDynamics
    time_unit: float


def robot_system(dynamics: JointDynamics, time_unit: float = 1.0) -> RobotSystem:
    """The bang-bang system of a robot's free joints.

    Parameters
    ----------
    dynamics : M and h of the free joints (:func:`sto.robots.urdf_dynamics`).
    time_unit : T, the unit of time in seconds (states' rates are per T).

    Returns
    -------
    RobotSystem
        States ``q_<joint>`` (n) then ``qd_<joint>`` (n, per unit T), controls
        ``u_<joint>`` = tau / tau_max, bounds 1.
    """
    T = check_number("time_unit", time_unit, lo=0.0, lo_open=True)
    n, tau_max = dynamics.n, ca.DM(dynamics.torque_limits)

    def f(x, u):  # Eq. (6): x' = (qd, T^2 M^-1 (tau_max u - h(q, qd / T)))
        q, w = x[:n], x[n:]
        qdd = dynamics.forward_dynamics(q, w / T, tau_max * u)
        return ca.vertcat(w, T**2 * qdd)

    names = dynamics.joints
    system = RobotSystem(
        f,
        state_names=[f"q_{j}" for j in names] + [f"qd_{j}" for j in names],
        control_names=[f"u_{j}" for j in names],
        bounds=[1.0] * n,
    )
    system.dynamics, system.time_unit = dynamics, T
    return system


def rest_to_rest(
    system: RobotSystem, q0: Sequence[float], qf: Sequence[float], rough_tf: float = 1.0
) -> SymbolicProblem:
    """Rest at q0 to rest at qf (joint space): x(0) = (q0, 0), Psi = x(tf) - (qf, 0)
    (Eqs 7-8 through :func:`sto.fixed_endpoints`; the arm's Eqs 35-36 for n = 2)."""
    n = system.dynamics.n
    if len(q0) != n or len(qf) != n:
        raise InputError("q0/qf", f"{n} joint values each, one per joint {system.dynamics.joints}")
    zeros = [0.0] * n
    return fixed_endpoints(
        system, [*q0, *zeros], [*qf, *zeros], rough_tf=rough_tf, kind="robot_rest_to_rest"
    )
