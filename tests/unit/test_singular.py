"""Singular arcs (sto.arm.singular): the Lie-bracket singular control against finite
differences, a textbook singular optimum reproduced, and Fig. 7's singular arc resolved."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import sto
from sto.arm import singular as sg
from sto.arm.collocation import rhs as arm_rhs
from sto.paper.published import published_case


def _flow(system, x, lam, u, t, steps=200):
    """x' = f(x, u), lambda' = -f_x^T lambda with sto.arm.model's kernels (RK4)."""
    h = t / steps

    def f(y):
        xx, ll = y[:4], y[4:]
        return np.concatenate([system.rhs(xx, u), -system.jac_x(xx, u).T @ ll])

    y = np.concatenate([x, lam])
    for _ in range(steps):
        k1 = f(y)
        k2 = f(y + 0.5 * h * k1)
        k3 = f(y + 0.5 * h * k2)
        k4 = f(y + h * k3)
        y = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y[:4], y[4:]


@pytest.mark.parametrize("i", [0, 1])
def test_switching_function_derivatives_match_finite_differences(i):
    """d/dt H_ui and d2/dt2 H_ui from the brackets equal central differences of
    H_ui(t) = lambda(t) . g_i(x(t)) along a flow of the arm (sto.arm.model's kernels, an
    implementation independent of the CasADi model the brackets are taken of)."""
    mu = 1.3
    arm = sto.TwoLinkArm(mu=mu)
    fn = sg.singular_feedback(lambda x, u: arm_rhs(x, u, mu), 4, 2, i)
    rng = np.random.default_rng(7)
    for _ in range(3):
        x = rng.uniform(-1, 1, 4)
        lam = rng.uniform(-1, 1, 4)
        u = rng.choice([-1.0, 1.0], 2) * rng.uniform(0.3, 1.0, 2)
        dt = 1e-3
        hm, h0, hp = (_switching(arm, x, lam, u, t, i) for t in (-dt, 0.0, dt))
        out = fn(x, lam, u)
        assert float(out[0]) == pytest.approx(h0, rel=1e-12, abs=1e-12)
        assert float(out[1]) == pytest.approx((hp - hm) / (2 * dt), rel=1e-5, abs=1e-8)
        assert float(out[4]) == pytest.approx((hp - 2 * h0 + hm) / dt**2, rel=1e-4, abs=1e-6)


def _switching(arm, x, lam, u, t, i):
    """H_ui = lambda . g_i(x) at time t along the flow from (x, lambda)."""
    xt, lt = _flow(arm, x, lam, u, t) if t != 0.0 else (x, lam)
    return float(lt @ arm.jac_u(xt, u)[:, i])


def test_singular_control_keeps_the_switching_function_flat():
    """With u_i = u_sing the second derivative vanishes (a known identity of the formula)."""
    mu = 2.0
    fn = sg.singular_feedback(lambda x, u: arm_rhs(x, u, mu), 4, 2, 0)
    x, lam = np.array([0.3, -0.2, 0.7, 1.0]), np.array([0.5, -1.0, 0.2, 0.1])
    us = float(fn(x, lam, [0.0, 1.0])[2])
    assert abs(float(fn(x, lam, [us, 1.0])[4])) < 1e-12


def _textbook(c: float, A: float) -> sg.HybridProblem:
    """x1' = 1 - x2^2, x2' = u, |u| <= 1, from (0, c) to x1 = A, x2 = 0 in minimum time:
    the time-optimal form of the classic first-order singular example min int x^2 dt,
    x' = u, |u| <= 1 (Bryson & Ho, Applied Optimal Control, 1975, ch. 8). Optimum: u = -1
    until x2 = 0 (t = c), then the singular arc x2 = 0, u = 0; tf = A + c^3 / 3."""
    return sg.HybridProblem(
        rhs=lambda x, u: ca.vertcat(1.0 - x[1] ** 2, u[0]),
        nx=2,
        bounds=np.array([1.0]),
        initial=lambda p0: ca.DM([0.0, c]),
        terminal=lambda x0, xf, p0: ca.vertcat(xf[0] - A, xf[1]),
    )


def test_textbook_singular_optimum_reproduced():
    c, A = 1.0, 2.0
    problem = _textbook(c, A)
    # a generic start: no switch, the arc guessed to start at 0.5, tf = 3 (none of it is
    # the answer); the junction and tf are unknowns of the NLP
    warm = {"switches": [[]], "signs0": (-1,), "tf": 3.0, "p0": np.zeros(0), "a": 0.5, "b": 3.0}
    r = sg.resolve_singular(problem, warm, 0)
    assert r.success
    assert r.tf == pytest.approx(A + c**3 / 3.0, abs=1e-6)
    spacing = float(np.max(np.diff(r.t_grid)))
    assert r.junctions[0] == pytest.approx(c, abs=spacing)  # the junction: x2 = 0 at t = c
    unsat = np.abs(r.u_grid) < 1.0 - 1e-6
    arc = np.abs(r.u_grid[unsat])  # the singular control u = 0, but for a decaying ripple
    assert np.median(arc) < 1e-9 and arc.max() < 1e-4  # in the first pieces after the junction
    assert r.checks["glc_min"] >= 0.0  # Kelley's condition: -lambda . [g, [F, g]] >= 0


@pytest.mark.slow
def test_fig07_singular_arc_resolved_below_its_bang_bang_approximation():
    """Fig. 7 (D = 2.6): the direct fallback on the singular-arc candidate of the STO
    solution lowers tf below the bang-bang approximation and below the project's
    collocation at N = 200 (whose piecewise-constant controls cover the same family)."""
    from sto.arm.collocation import solve_given_distance

    case = published_case("7")
    bang = sto.solve(case.build_problem(), case.guess())
    r = sg.resolve_solution(bang, m_max=100)
    assert r.success and r.error < 1e-6
    assert r.tf < bang.tf - 5e-4
    col = solve_given_distance(2.6, N=200)
    assert r.tf <= col.tf + 1e-7
    assert r.checks["H_u_max"] < 1e-2  # H_us vanishes on the arc (relative to outside)
    assert r.checks["glc_min"] > 0.0
