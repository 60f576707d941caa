"""The RK4 grid refinement of sto.core.optimize: a converged solve that fails only the
checks of the continuous conditions on the RK4 costate (sto.core.pontryagin.GRID_CHECKS)
is solved again on a grid of half the step.

The case: the robots catalogue's three-link planar arm (config/robots.yaml: unit rods,
tip mass 1, |tau_i| <= 1, rest at (0, 0, 0) deg). On the default grid (h_max = 0.01) its
minima meet H_ui(t_ij) = 0 (Eq. 27) only to ~1e-6, the pass mark; the guesses below are
switch times to five digits, as the search's no-guess runs print them.
"""

from __future__ import annotations

import math

import pytest

import sto
import sto.core.optimize
from sto.core.optimize import _grid_limited
from sto.core.pontryagin import GRID_CHECKS, Certificate
from sto.core.search import _insertion_candidate
from sto.robots import planar_urdf, rest_to_rest, robot_system, urdf_dynamics

DEG = math.pi / 180.0
RK4_ORDER = 4  # the RK4 error of the grid checks falls as h^4
# planar3_c's collocation on N = 200 (benchmarks/RESULTS.md, "Robots workflow"): an upper
# bound of its minimum to within its mesh error 1.9e-4
PLANAR3_C_COLLOCATION_TF = 4.447556
PLANAR3_C_MESH_ERROR = 1.9e-4


def _certificate(failed) -> Certificate:
    return Certificate(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, failed=list(failed))


def test_only_the_costate_checks_are_left_to_the_grid():
    assert set(GRID_CHECKS) == {"hamiltonian", "transversality", "switch_gradient"}
    assert _grid_limited(_certificate(["switch_gradient"]))
    assert _grid_limited(_certificate(["hamiltonian", "switch_gradient"]))
    for failed in ([], ["terminal"], ["switching"], ["switch_gradient", "optimizer"]):
        assert not _grid_limited(_certificate(failed)), failed


def test_phase2_takes_eq21_violations_with_grid_level_failures():
    assert _insertion_candidate(_certificate(["switching"]))
    assert _insertion_candidate(_certificate(["switching", "switch_gradient"]))
    for failed in ([], ["switch_gradient"], ["switching", "terminal"], ["switching", "optimizer"]):
        assert not _insertion_candidate(_certificate(failed)), failed


def planar3(qf_deg):
    system = robot_system(urdf_dynamics(planar_urdf(3, payload=1.0), gravity=0.0))
    return rest_to_rest(system, [0.0] * 3, [v * DEG for v in qf_deg], rough_tf=2.0)


PLANAR3_B = sto.Guess(
    switches=[[2.15541], [0.50979, 3.50416], [0.96335, 2.92303]], tf=4.310826, signs0=[1, -1, 1]
)


def test_planar3_b_certified_on_the_refined_grid(monkeypatch):
    """(45, 45, 45) deg: the minimum on h_max = 0.01 fails only the switch gradient; the
    minimum on h_max / 2 passes, with the same structure and tf to 1e-7, its switch
    gradient 2^4 times smaller (the RK4 error, not a structure that is wrong)."""
    problem = planar3([45, 45, 45])
    with monkeypatch.context() as m:
        m.setattr(sto.core.optimize, "GRID_REFINEMENTS", 0)
        coarse = sto.solve(problem, PLANAR3_B, insert=False)
    assert coarse.certificate.failed == ["switch_gradient"]
    sol = sto.solve(problem, PLANAR3_B, insert=False)
    assert sol.status == "strict local minimum"
    assert sol.n_grid == math.ceil(sol.tf / 0.005)  # solved on h_max / 2
    assert [len(s) for s in sol.switches] == [1, 2, 2]
    assert abs(sol.tf - coarse.tf) < 1e-7
    ratio = coarse.certificate.switch_gradient / sol.certificate.switch_gradient
    assert 2.0**RK4_ORDER / 2 < ratio < 2.0**RK4_ORDER * 2
    assert any(line.startswith("grid refined to h_max = 0.005") for line in sol.log)


def test_refinement_leaves_a_passing_solution_alone():
    """The same start on h_max = 0.005 passes at once: no refinement, one grid."""
    sol = sto.solve(planar3([45, 45, 45]), PLANAR3_B, insert=False, h_max=0.005)
    assert sol.status == "strict local minimum"
    assert sol.n_grid == math.ceil(sol.tf / 0.005)
    assert not any(line.startswith("grid refined") for line in sol.log)


@pytest.mark.slow
def test_planar3_c_insertion_reaches_the_four_switch_minimum():
    """(120, -90, 0) deg from the [1, 2, 2] extremal the search used to stop at (Eq. 21
    violated, switch gradient at the RK4 level): switch insertion gives joint 1 a short
    pulse near t = 0, and the [4, 2, 2] minimum is certified, below the collocation."""
    guess = sto.Guess(
        switches=[[2.22677], [1.23174, 4.10292], [0.59377, 3.08278]],
        tf=4.453533,
        signs0=[1, 1, -1],
    )
    sol = sto.solve(planar3([120, -90, 0]), guess)
    assert sol.status == "strict local minimum"
    assert [len(s) for s in sol.switches] == [4, 2, 2]
    assert sol.tf <= PLANAR3_C_COLLOCATION_TF + PLANAR3_C_MESH_ERROR


@pytest.mark.slow
def test_planar3_b_no_guess_search_certifies_its_relaxation_minimum():
    """The no-guess search on (45, 45, 45) deg: the relaxation's [1, 2, 2] start now
    certifies (on the refined grid), below the collocation's 4.310924 (N = 200, mesh
    error 7.6e-5; benchmarks/RESULTS.md, "Robots workflow")."""
    sol = sto.solve(planar3([45, 45, 45]))
    assert sol.status == "strict local minimum"
    assert [len(s) for s in sol.switches] == [1, 2, 2]
    assert sol.tf <= 4.310924
