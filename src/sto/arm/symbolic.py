"""The two-link arm in CasADi terms: Eqs (1)-(5) of Meier & Bryson (1990), written once.

The symbolic model of the direct transcription (:mod:`sto.arm.collocation`), of the
singular-arc fallback (:func:`sto.arm.singular.arm_hybrid_problem`) and of the second
derivatives of :mod:`sto.core.second_order` (:meth:`sto.arm.model.TwoLinkArm.rhs_symbolic`,
:meth:`sto.arm.problems.GivenDistance.terminal_symbolic`). The state equations are typed
apart from the compiled kernels of :mod:`sto.arm.model` on purpose: the collocation is an
independent cross-check of the switch-time solver, and ``tests/unit/test_collocation.py``
compares the two. The tip travel of Eq. (5) shares its two components with
:func:`sto.arm.geometry.tip_offset` (one formula for floats and CasADi expressions).

State x = (omega_s, omega_e, theta_e, theta_s), controls u = (u_s, u_e), as in
:mod:`sto.arm.model`; mu = M/m (erratum 1).
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from sto.arm.geometry import tip_offset

__all__ = [
    "rhs",
    "distance",
    "distance_sq",
    "generic_given_distance",
    "generic_fixed_endpoints",
    "generic",
]


def rhs(x: Any, u: Any, mu: Any) -> Any:
    """State equations (1)-(4) for CasADi (SX/MX) or float arguments.

    Parameters
    ----------
    x : state (omega_s, omega_e, theta_e, theta_s), a 4-vector.
    u : controls (u_s, u_e), torques divided by m L^2.
    mu : tip mass over link mass, mu = M/m (erratum 1: the text prints m/M, but Eqs (1)-(2)
        are a Lagrangian derivation only with M/m).

    Returns
    -------
    casadi.SX, casadi.MX or casadi.DM
        The 4-vector x' = f(x, u).
    """
    ws, we, the = x[0], x[1], x[2]
    us, ue = u[0], u[1]
    k = mu + 0.5
    a = mu + 1.0 / 3.0
    b = mu + 4.0 / 3.0
    s = ca.sin(the)
    c = ca.cos(the)
    # common denominator of Eqs (1)-(2): det of the mass matrix (erratum 1, mu = M/m)
    den = 7.0 / 36.0 + 2.0 / 3.0 * mu + k**2 * s**2
    # Eq. (1); sin(2 theta_e) / 2 = sin(theta_e) cos(theta_e)
    dws = (k**2 * s * c * ws**2 + k * a * s * we**2 + a * us - (a + k * c) * ue) / den
    # Eq. (2)
    dwe = (-k * b * s * ws**2 - k**2 * s * c * we**2 - k * c * us + (b + k * c) * ue) / den
    # Eq. (3): theta_e' = omega_e - omega_s; Eq. (4): theta_s' = omega_s
    return ca.vertcat(dws, dwe, we - ws, ws)


def distance(theta_e0: Any, theta_sf: Any, theta_ef: Any) -> Any:
    """Tip travel with theta_s(0) = 0, Eq. (5) corrected by erratum 2.

    The printed Eq. (5) uses cos/sin(theta_e(tf)); the geometry (and the worked example
    D/L = 3.6955 of Eqs (34)-(35)) needs the absolute angle of the outer link,
    theta_s(tf) + theta_e(tf)::

        D^2 = [1 + cos th_e0 - cos th_sf - cos(th_sf + th_ef)]^2
            + [sin th_e0 - sin th_sf - sin(th_sf + th_ef)]^2

    Works on floats and CasADi expressions alike.
    """
    return ca.sqrt(distance_sq(theta_e0, theta_sf, theta_ef))  # Eq. (5), erratum 2


def distance_sq(theta_e0: Any, theta_sf: Any, theta_ef: Any) -> Any:
    """Square of :func:`distance`, the sum under the root of the corrected Eq. (5) (smooth
    everywhere: the terminal condition of the collocation's NLP)."""
    dx, dy = tip_offset(theta_e0, theta_sf, theta_ef, ca)  # Eq. (5), erratum 2
    return dx**2 + dy**2


def generic_given_distance(problem):
    """A :class:`sto.GivenDistance` posed through the generic symbolic API
    (:class:`sto.core.symbolic.SymbolicProblem`): f from :func:`rhs` (Eqs 1-4),
    theta_s(0) = 0 with theta_e(0) free, and Psi = (omega_s, omega_e, distance - D) (the
    corrected Eq. 5, erratum 2). The same solutions as the hand-written arm are the check
    of the generic path (tests/unit/test_symbolic.py, benchmarks/bench_symbolic.py)."""
    from sto.core.symbolic import SymbolicProblem, SymbolicSystem

    a, D = problem.arm, problem.D
    system = SymbolicSystem(lambda x, u: rhs(x, u, a.mu), a.state_names, a.control_names, a.bounds)
    return SymbolicProblem(
        system,
        lambda p0: [0.0, 0.0, p0[0], 0.0],
        lambda xf, p0: [xf[0], xf[1], distance(p0[0], xf[3], xf[2]) - D],
        free_names=("theta_e0",),
        psi_names=problem.psi_names,
    )


def generic_fixed_endpoints(problem):
    """A :class:`sto.FixedEndpoints` posed through the generic symbolic API
    (:func:`sto.core.symbolic.fixed_endpoints`): f from :func:`rhs` (Eqs 1-4), rest to
    rest between the problem's joint angles, x = (omega_s, omega_e, theta_e, theta_s)."""
    from sto.core.symbolic import SymbolicSystem, fixed_endpoints

    a = problem.arm
    system = SymbolicSystem(lambda x, u: rhs(x, u, a.mu), a.state_names, a.control_names, a.bounds)
    (s0, e0), (sf, ef) = problem.theta0, problem.thetaf
    return fixed_endpoints(
        system, [0.0, 0.0, e0, s0], [0.0, 0.0, ef, sf], rough_tf=problem.rough_tf()
    )


def generic(problem):
    """The arm's ``problem`` (given distance or fixed end points) through the generic API."""
    from sto.arm.spec import ProblemKind

    if problem.kind == ProblemKind.FIXED_ENDPOINTS:
        return generic_fixed_endpoints(problem)
    return generic_given_distance(problem)
