"""The no-guess search from a continuous relaxation (issue 33, item 2): ``sto.core.relaxation``.

Known answers: the double integrator (tf = 2 sqrt(d / u_max), one switch), the Rayleigh
problem (tf = 3.66817, two switches; Maurer & Osmolovskii 2004) and two systems with three
controls whose answers follow from those: one mass pushed by three actuators of bounds
b_i (x'' = u1 + u2 + u3: the double integrator with u_max = sum b_i) and the Rayleigh
oscillator driven by three actuators with bounds summing to 1. In both, the switching
functions are H_ui = b_i lambda_2 (Eq. 20), so the three controls switch together at the
switch times of the one-control problem; the minimum is regular (two terminal
conditions of rank two) and strict. The enumeration would need (3 + 1)^3 - 1 = 63
switch-count combinations x 8 sign patterns = 504 solves for them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import sto
from sto.core import relaxation
from sto.core.search import Start, global_search
from sto.core.seed import _generic_forward
from sto.examples.actuators import one_mass, rayleigh_three
from sto.examples.double_integrator import RestToRest
from sto.examples.rayleigh import RayleighToOrigin

TF = 1e-6  # a known tf, reached from no guess
RAYLEIGH_TF = 3.66817  # Maurer & Osmolovskii (2004), printed to 6 digits
PRINTED = 5e-6  # ... half a unit of its last digit
STRICT = "strict local minimum"
BOUNDS = (0.5, 0.3, 0.2)  # three actuators, sum 1


def actuators(b=(1.0, 0.5, 0.25), d=1.75):
    return one_mass(b, d)


def rayleigh3(b=BOUNDS):
    return rayleigh_three(b)


def relaxation_line(sol) -> str:
    lines = [line for line in sol.log if line.startswith("relaxation:")]
    assert len(lines) == 1, sol.log
    return lines[0]


def search_line(sol) -> str:
    return [line for line in sol.log if line.startswith("global search:")][-1]


@pytest.fixture(scope="module")
def rayleigh_guessed():
    """test_rayleigh's solve from a guess: the minimum the search must reach."""
    return sto.solve(RayleighToOrigin(), sto.Guess(switches=[[1.0, 3.0]], tf=3.6, signs0=[1]))


def test_the_casadi_steps_are_the_numpy_recursion():
    """The Seed's RK4 steps and Jacobians through CasADi equal those of
    sto.core.seed._generic_forward (the same steps, to rounding)."""
    rng = np.random.default_rng(2)
    for problem in (RayleighToOrigin(), rayleigh3()):
        V = rng.uniform(-1.0, 1.0, (100, problem.system.m))
        x0 = np.asarray(problem.initial_state(problem.default_free())[0], float)
        d = relaxation._SymbolicDiscrete(problem, 100, 1.0)
        for a, b in zip(
            _generic_forward(problem.system, x0, V, 2.3, True),
            d.step_map(x0, V, 2.3, True),
            strict=True,
        ):
            assert np.max(np.abs(a - b)) <= 1e-13 * max(1.0, np.max(np.abs(a)))


@pytest.mark.parametrize("d,u_max", [(1.0, 1.0), (2.5, 0.5)])
def test_double_integrator_from_the_relaxation_alone(d, u_max):
    sol = sto.solve(RestToRest(d, u_max))
    assert sol.status == STRICT
    assert abs(sol.tf - 2.0 * math.sqrt(d / u_max)) < TF
    assert [len(s) for s in sol.switches] == [1]
    line = relaxation_line(sol)
    assert line.startswith("relaxation: 6 Seed starts") and "1 distinct extremals" in line
    assert sol.local_minima[0]["start"].startswith("relaxation from")


def test_rayleigh_from_the_relaxation_alone(rayleigh_guessed):
    """The library's symbolic Rayleigh problem (compiled kernels: 1-2 s, the hand-written
    numpy one of sto.examples.rayleigh 20 s) from no guess, against the hand-written
    problem's solve from a guess: two implementations, one minimum."""
    from sto.examples.library import LIBRARY

    sol = sto.solve(LIBRARY["rayleigh"].build())
    assert sol.status == STRICT
    assert abs(sol.tf - RAYLEIGH_TF) < PRINTED
    assert abs(sol.tf - rayleigh_guessed.tf) < TF
    assert [len(s) for s in sol.switches] == [2]
    assert "1 distinct extremals from them" in relaxation_line(sol)  # the relaxation's


def test_three_actuators_analytic():
    problem, tf = actuators()
    sol = sto.solve(problem)
    assert sol.status == STRICT and abs(sol.tf - tf) < TF
    np.testing.assert_allclose([s[0] for s in sol.switches], tf / 2, atol=TF)  # together
    assert search_line(sol) == "global search: 1 starts, 1 solves"  # not 504


def test_three_controls_rayleigh_without_a_guess(rayleigh_guessed, capsys):
    """Three controls from no guess in a few solves: each control switches at the
    Rayleigh switch times; the progress line says what ran."""
    sol = global_search(rayleigh3(), progress=True)
    assert sol.status == STRICT
    assert abs(sol.tf - rayleigh_guessed.tf) < TF
    assert [len(s) for s in sol.switches] == [2, 2, 2]
    for s in sol.switches:
        np.testing.assert_allclose(s, rayleigh_guessed.switches[0], atol=1e-5)
    line = relaxation_line(sol)
    assert line.startswith("relaxation: 6 Seed starts") and "1 distinct extremals" in line
    err = capsys.readouterr().err
    assert "relaxation: 6 Seed starts" in err and "global search:" in err


def test_a_start_with_too_few_switches_gets_a_pair_inserted():
    """u3 without a crossing: H_u3 changes sign at tf / 2 (Eq. 21 fails), phase 2 inserts
    a pair and the search reaches the analytic minimum."""
    problem, tf = actuators()
    start = Start("relaxation, u3 without a crossing", ((0.9,), (1.1,), ()), 2.2, (), ((1, 1, 1),))
    sol = global_search(problem, starts=[start])
    assert sol.status == STRICT and abs(sol.tf - tf) < TF
    assert [len(s) for s in sol.switches] == [1, 1, 1]
    assert sol.local_minima[0]["start"].endswith("+ inserted switches")


def test_a_start_with_too_many_switches_is_pruned(rayleigh_guessed):
    start = Start("relaxation, four crossings", ((1.1, 2.0, 2.1, 3.3),), 3.7, (), ((1,),))
    sol = global_search(RayleighToOrigin(), starts=[start])
    assert sol.status == STRICT and abs(sol.tf - rayleigh_guessed.tf) < TF
    assert [len(s) for s in sol.switches] == [2]


def test_repeated_seed_results_are_one_start():
    a = Start("a", ((1.0,), (0.5, 1.5)), 2.0, (), ((1, -1),))
    b = Start("b", ((1.005,), (0.5, 1.51)), 2.01, (), ((1, -1),))
    assert relaxation._same(a, b)
    assert not relaxation._same(a, Start("c", ((1.0,), (0.5, 1.5)), 2.0, (), ((1, 1),)))
    assert not relaxation._same(a, Start("d", ((1.0,), (0.5, 1.7)), 2.0, (), ((1, -1),)))
    assert not relaxation._same(a, Start("e", ((1.0,), (1.5,)), 2.0, (), ((1, -1),)))


def test_the_enumeration_runs_where_the_relaxation_certifies_nothing(monkeypatch):
    monkeypatch.setattr(relaxation, "seed_inputs", lambda problem: [])
    sol = sto.solve(RestToRest(1.0))
    assert sol.status == STRICT and abs(sol.tf - 2.0) < TF
    line = relaxation_line(sol)
    assert line.startswith("relaxation: 0 Seed starts") and "the enumeration ran (3 starts)" in line


def test_the_enumeration_alone_on_request():
    sol = sto.solve(RestToRest(1.0), generic_starts="enumeration")
    assert sol.status == STRICT and abs(sol.tf - 2.0) < TF
    assert not [line for line in sol.log if line.startswith("relaxation:")]
    with pytest.raises(ValueError, match="generic_starts"):
        global_search(RestToRest(1.0), generic_starts="random")
