"""Newton-KKT with the exact Hessian (method="newton") against SLSQP (method="slsqp")."""

from __future__ import annotations

import numpy as np
import pytest

import sto
from sto.core.optimize import newton_kkt_method
from sto.core.simulate import Structure, grid_count
from sto.examples.double_integrator import RestToRest
from sto.paper.published import published_case

# Figs 7, 12 and 14: the near-singular cases where SLSQP's quasi-Newton Hessian crawls
FIGURES = ["5", "7", "11", "12", "14"]


@pytest.mark.parametrize("figure", FIGURES)
def test_newton_reaches_the_slsqp_solution_in_fewer_evaluations(figure):
    case = published_case(figure)
    problem, guess = case.build_problem(), case.guess()
    newton = sto.solve(problem, guess, method="newton")
    slsqp = sto.solve(problem, guess, method="slsqp")
    assert newton.converged and slsqp.converged
    assert newton.structure == slsqp.structure
    assert newton.tf <= slsqp.tf + 1e-9
    assert np.max(np.abs(newton.z - slsqp.z)) < 1e-6
    assert newton.status == slsqp.status
    if figure in ("7", "12", "14"):
        assert newton.evaluations < slsqp.evaluations


def test_newton_kkt_converges_quadratically_on_the_double_integrator():
    """From a feasible-ish start the exact-Hessian iteration needs a handful of steps
    and ends on the analytic optimum tf = 2 sqrt(d) (RK4 is exact here)."""
    problem, st = RestToRest(1.7), Structure((1,), (1,), 0)
    r = newton_kkt_method(problem, st, np.array([1.1, 2.4]), grid_count(2.4))
    assert r.message == "converged" and r.iterations <= 6
    assert r.z[-1] == pytest.approx(2.0 * np.sqrt(1.7), abs=1e-12)
    assert r.z[0] == pytest.approx(np.sqrt(1.7), abs=1e-12)
    assert r.second is not None and np.array_equal(r.second.z, r.z)


def test_newton_falls_back_to_slsqp_at_the_ordering_boundary():
    """mu = 1, us_max = 0.5: from the five-switch solution at D = 2.4, the Newton step
    toward D = 2.2 runs two switches into each other; SLSQP from the same start keeps
    the five switches and the lower tf, and the fallback is logged."""
    arm = sto.TwoLinkArm(1.0, 0.5, 1.0)
    start = sto.solve(sto.GivenDistance(arm, 2.4), method="slsqp")
    g = sto.Guess(
        ts=start.ts, te=start.te, tf=start.tf, theta_e0=start.theta_e0, us0=start.us0, ue0=start.ue0
    )
    newton = sto.solve(sto.GivenDistance(arm, 2.2), g, method="newton")
    slsqp = sto.solve(sto.GivenDistance(arm, 2.2), g, method="slsqp")
    assert newton.converged and abs(newton.tf - slsqp.tf) < 1e-9
    assert any("SLSQP fallback" in line for line in newton.log)


def test_a_system_without_symbolic_hooks_falls_back_and_is_undecided():
    """No rhs_symbolic: Newton falls back to SLSQP, the SSC verdict is "undecided" and the
    status "extremal" (first-order conditions only)."""
    from sto.examples.double_integrator import DoubleIntegrator

    class Plain(DoubleIntegrator):
        def rhs_symbolic(self, x, u):
            raise NotImplementedError("Plain has no rhs_symbolic")

    problem = RestToRest(1.0)
    problem.system = Plain()
    sol = sto.solve(problem, sto.Guess(switches=[[0.7]], tf=1.7, signs0=[1]))
    assert sol.converged and sol.tf == pytest.approx(2.0, abs=1e-10)
    assert sol.certificate.ssc == "undecided" and sol.status == "extremal"
    assert any("SLSQP fallback" in line for line in sol.log)
