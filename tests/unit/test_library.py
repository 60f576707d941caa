"""The library of published time-optimal problems (issue 33, item 3): ``sto.examples.library``.

Known answers: each problem solved from the rough guess of its entry (switch counts and
initial signs of the published structure, evenly spread times) reaches its published tf
within the value's printed precision, or below it with a feasible end point (terminal
residual, and an independent integration of the bang-bang control by scipy); the status
is the one expected. The exceptions, explained: the Dubins car's straight segment is a
singular arc, which switches approximate from above (its tf is checked to lie above
Dubins' closed form and within a tolerance of it; the arc itself, followed with its
costates, is tests/unit/test_follow_arc.py); the Rayleigh problem's printed value
was not confirmed, so its tf is compared with the hand-written
:mod:`sto.examples.rayleigh` instead. The no-guess solves run here for the small
problems (about a second each); the 6-state arm's (about 10 s) is in the benchmark
(``benchmarks/bench_library.py``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import sto
from sto.examples.library import LIBRARY, dubins_tf, replay

FEASIBLE = 1e-8  # |Psi| of the independent integration at a tf below the published one
SINGULAR_GAP = 2e-2  # the Dubins tf may exceed the closed form by this (pulses, not u = 0)


@pytest.fixture(scope="module")
def solutions():
    return {}


def solved(solutions, name):
    if name not in solutions:
        entry = LIBRARY[name]
        solutions[name] = sto.solve(entry.build(), entry.guess)
    return solutions[name]


def test_the_registry_meets_issue_33():
    """At least six problems; one with >= 3 controls and >= 6 states, one with a free
    initial state, one whose minimum-time solution has a singular arc."""
    assert len(LIBRARY) >= 6
    assert any(e.controls >= 3 and e.states >= 6 for e in LIBRARY.values())
    problems = {name: e.build() for name, e in LIBRARY.items()}
    assert any(p.k1 > 0 for p in problems.values())
    assert any("singular" in e.expected for e in LIBRARY.values())
    for name, e in LIBRARY.items():
        p = problems[name]
        assert (p.system.n, p.system.m) == (e.states, e.controls), name
        assert e.citation and e.obtained


PUBLISHED = [n for n, e in LIBRARY.items() if e.published_tf is not None and n != "dubins"]


@pytest.mark.parametrize("name", PUBLISHED)
def test_warm_solve_reaches_the_published_value(solutions, name):
    entry = LIBRARY[name]
    sol = solved(solutions, name)
    assert sol.status == entry.expected, sol.status
    half_digit = 0.5 * 10.0 ** (-entry.digits)
    assert sol.tf <= entry.published_tf + half_digit, (sol.tf, entry.published_tf)
    if round(sol.tf, entry.digits) < entry.published_tf:  # below: show it is feasible
        _, psi = replay(sol)
        assert np.max(np.abs(psi)) < FEASIBLE, psi


@pytest.mark.parametrize("name", list(LIBRARY))
def test_the_end_point_holds_under_an_independent_integrator(solutions, name):
    """scipy's DOP853 of the solution's bang-bang control ends on Psi = 0 too."""
    sol = solved(solutions, name)
    _, psi = replay(sol)
    assert np.max(np.abs(psi)) < 1e-6, psi


def test_f8_found_the_best_published_structure(solutions):
    """Three switches from v = +1: the 3.78086 solution, not mintOC's slower 5.72864."""
    sol = solved(solutions, "f8_aircraft")
    assert [len(s) for s in sol.switches] == [3] and sol.signs0 == [1]


def test_cops_robot_is_below_the_transcription_and_feasible(solutions):
    """u_rho and u_phi switch twice, u_theta once; the state bounds of COPS hold."""
    sol = solved(solutions, "cops_robot")
    assert [len(s) for s in sol.switches] == [2, 1, 2]
    X = sol.trajectory(np.linspace(0.0, sol.tf, 401))
    assert np.all((X[:, 0] >= 0) & (X[:, 0] <= 5.0))  # 0 <= rho <= L
    assert np.all(np.abs(X[:, 2]) <= math.pi) and np.all((X[:, 4] >= 0) & (X[:, 4] <= math.pi))


def test_the_free_initial_velocity(solutions):
    """x2(0) = sqrt(1 - (1 - a)^2) = 1 for a = 1, on the arc u = -1, no switch."""
    sol = solved(solutions, "oscillator_free_start")
    assert sol.switches[0].size == 0 and sol.signs0 == [-1]
    assert abs(sol.free0[0] - 1.0) < 1e-8  # the free initial value


def test_dubins_singular_arc_is_approximated_from_above(solutions):
    entry = LIBRARY["dubins"]
    sol = solved(solutions, "dubins")
    assert sol.status == entry.expected
    assert dubins_tf() == pytest.approx(math.pi / 2 + 3 * math.sqrt(2), rel=1e-15)
    assert entry.published_tf < sol.tf < entry.published_tf + SINGULAR_GAP
    assert len(sol.switches[0]) > 2  # the straight segment as pulses


def test_rayleigh_is_the_hand_written_example(solutions):
    from sto.examples.rayleigh import RayleighToOrigin

    sol = solved(solutions, "rayleigh")
    hand = sto.solve(RayleighToOrigin(), LIBRARY["rayleigh"].guess)
    assert sol.status == hand.status == LIBRARY["rayleigh"].expected
    assert abs(sol.tf - hand.tf) < 1e-9


SMALL = [n for n, e in LIBRARY.items() if e.states <= 3]


@pytest.mark.parametrize("name", SMALL)
def test_no_guess_search_finds_the_warm_answer(solutions, name):
    """sto.solve(problem) without a guess: the warm solve's status and tf (or better)."""
    entry = LIBRARY[name]
    sol = sto.solve(entry.build())
    warm = solved(solutions, name)
    assert sol.status == entry.expected, sol.status
    if "singular" in entry.expected:  # pulse approximations differ; both above the arc
        assert entry.published_tf < sol.tf < entry.published_tf + SINGULAR_GAP
    else:
        assert sol.tf <= warm.tf + 1e-8 and [len(s) for s in sol.switches] == [
            len(s) for s in warm.switches
        ]
