"""The paper's printed cases, started from their printed switch times (issue: core).

Tolerances: the paper prints two decimals, so |tf - printed| <= 0.01, |theta_e0 -
printed| <= 0.01 in the canonical form (u_s(0) = -1, u_e(0) = +1), and every printed
switch time within 0.01 of a converged one where the converged structure is the printed
one.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import sto
from sto.paper.published import published_case

PRINTED_TOL = 0.01

SAME_STRUCTURE = ["5", "6", "8", "9", "11", "14"]

# Printed switch times we do not reproduce to 0.01, with the evidence. In both cases the
# converged, certified solution is symmetric about tf/2, as the paper says the controls
# are, and the middle switch sits at tf/2 exactly; the printed one is 0.017 / 0.022 off.
# H_us (Fig. 9) and H_ue (Fig. 14) are flat near tf/2 (the paper: "H_us approaches zero
# again near the middle"), so a middle switch moves tf by ~1e-5 per 0.02 and the printed
# value is within the paper's own convergence, not ours.
DOCUMENTED = {("9", "ts", 1): 1.44, ("14", "te", 1): 1.57}


@pytest.mark.parametrize("figure", SAME_STRUCTURE)
def test_printed_case_reproduced(printed_solutions, figure):
    case = published_case(figure)
    sol = printed_solutions(figure)
    assert sol.converged, sol.status
    assert sol.tf == pytest.approx(case.tf, abs=PRINTED_TOL)
    assert sol.theta_e0 == pytest.approx(case.the0_rad, abs=PRINTED_TOL)
    assert (sol.us0, sol.ue0) == (-1, 1)
    assert len(sol.ts) == len(case.ts) and len(sol.te) == len(case.te)
    for name, ours, printed in (("ts", sol.ts, case.ts), ("te", sol.te, case.te)):
        for j, (a, b) in enumerate(zip(ours, printed, strict=True)):
            if (figure, name, j) in DOCUMENTED:
                assert a == pytest.approx(sol.tf / 2, abs=1e-6)
                assert 0.01 < abs(a - b) < 0.03
            else:
                assert a == pytest.approx(b, abs=PRINTED_TOL), (name, j)


def test_fig12_converges_with_a_different_shoulder_structure(printed_solutions):
    """Fig. 12 (mu = 2, D = 3.8): H_us stays within ~1e-3 of zero over the middle third, so
    the shoulder switches are weakly determined. From the printed (1.64, 1.78, 1.92) the
    solve ends on another three-switch point (or a five-switch refinement) with the
    printed tf and theta_e0; only those are checked."""
    case = published_case("12")
    sol = printed_solutions("12")
    assert sol.converged, sol.status
    assert sol.tf == pytest.approx(case.tf, abs=PRINTED_TOL)
    assert sol.theta_e0 == pytest.approx(case.the0_rad, abs=PRINTED_TOL)
    assert sol.certificate.singular_arcs, "the flat middle of H_us should be reported"


def test_fig7_singular_arc_approximation(printed_solutions):
    """Fig. 7 (D = 2.6): the shoulder is singular towards the end; the bang-bang
    approximation converges with extra switches and tf within 0.01 of 3.10."""
    sol = printed_solutions("7")
    assert sol.converged, sol.status
    assert sol.tf == pytest.approx(3.10, abs=PRINTED_TOL)
    assert len(sol.ts) >= 5
    assert any(name == "u_s" and t1 > 0.9 * sol.tf for name, _, t1 in sol.certificate.singular_arcs)


def test_fig11_is_a_distinct_local_minimum(printed_solutions):
    s11, s12 = printed_solutions("11"), printed_solutions("12")
    assert s11.converged and s12.converged
    assert s11.tf == pytest.approx(3.58, abs=PRINTED_TOL)
    assert s11.tf - s12.tf > 5e-3  # two different minima, Fig. 12 the faster
    assert s11.ts[0] < 1.1 and s11.ts[-1] > 2.5  # spread shoulder switches


@pytest.mark.parametrize(
    "figure,the_f_deg,guess",
    [
        ("3a", 0.0, sto.Guess(ts=[1.8, 3.8], te=[0.66, 2.7], tf=4.0)),
        ("3b", -360.0, sto.Guess(ts=[0.9, 1.5, 2.1], te=[1.5], tf=3.0)),
    ],
)
def test_fig3_fixed_endpoints(figure, the_f_deg, guess):
    """Fig. 3: both fixed-end-point problems converge to certified optima. We get 3.9997
    and 2.9588 where the paper prints 3.99 and 2.95: both within 0.01, but both above the
    printed value where the other printed times are rounded (Fig. 5: 2.1589 -> 2.16), as
    if these two were truncated. The collocation cross-check finds the same optima."""
    case = published_case(figure)
    arm = sto.TwoLinkArm()
    problem = sto.FixedEndpoints(arm, (0.0, 0.0), (math.radians(135), math.radians(the_f_deg)))
    assert problem.D == pytest.approx(3.6955, abs=5e-5)
    sol = sto.solve(problem, guess)
    assert sol.converged, sol.status
    assert sol.tf == pytest.approx(case.tf, abs=PRINTED_TOL)
    assert sol.tf > case.tf  # the documented discrepancy: not below the printed value
    if figure == "3b":
        assert len(sol.ts) == 3 and len(sol.te) == 1
        np.testing.assert_allclose(
            np.array(sol.ts) + np.array(sol.ts)[::-1], sol.tf, atol=1e-6
        )  # symmetric about tf/2
        assert sol.te[0] == pytest.approx(sol.tf / 2, abs=1e-6)


def test_fig7_gradient_method_reaches_the_same_singular_approximation(printed_solutions):
    """The paper's method (Eqs 28-30) with switch management on the singular case."""
    a, b = printed_solutions("7"), printed_solutions("7", "gradient")
    assert a.converged and b.converged, b.status
    assert b.tf == pytest.approx(a.tf, abs=1e-3)
