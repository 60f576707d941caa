"""The generic direct collocation, ``sto.core.collocation`` (issue 31 item 3, issue 33).

Known answers: the double integrator's tf = 2 (closed form); STO's tf on the Rayleigh
problem and on a three-link planar arm (the collocation of the same local minimum may not
lie below it by more than its mesh error); the two-link arm's own collocation
(:mod:`sto.arm.collocation`) on the same mesh, the arm posed through the generic API.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import sto
from sto.core.collocation import (
    CollocationStart,
    broad_starts,
    collocate,
    guess_from,
    mesh_error,
)
from sto.core.collocation.nlp import Layout
from sto.core.collocation.starts import pc_average
from sto.core.solution import Guess
from sto.errors import InputError
from sto.examples.library import LIBRARY, double_integrator, oscillator_free_start

FEASIBLE_TF = 1e-9  # a feasible collocation point's tf below the exact minimum by at most
SAME_DISCRETISATION = 1e-6  # two transcriptions of one discrete problem: the same tf
CLOSE_TO_STO = 1e-3  # the collocation at N = 200 above STO's tf by at most


# -- pieces ---------------------------------------------------------------------------
def test_pc_average_is_exact():
    t = np.linspace(0.0, 2.0, 5)  # intervals of 0.5
    avg = pc_average(t, np.array([0.0, 0.75, 2.0]), np.array([1.0, -1.0]))
    assert avg == pytest.approx([1.0, 0.0, -1.0, -1.0], abs=1e-15)


def test_layout_round_trip():
    lay = Layout(N=3, n=2, m=1, k1=1)
    X, U = np.arange(8.0).reshape(4, 2), np.array([[0.1], [0.2], [0.3]])
    w = lay.pack(2.5, [7.0], X, U)
    assert w.size == lay.size
    tf, p0, X2, U2 = lay.unpack(w)
    assert (tf, p0.tolist()) == (2.5, [7.0])
    assert np.array_equal(X2, X) and np.array_equal(U2, U)


def test_broad_starts_are_seeded():
    a, b = broad_starts(double_integrator(), n=3), broad_starts(double_integrator(), n=3)
    assert [s.name for s in a] == ["zero controls", "random 0", "random 1", "random 2"]
    assert [(s.tf, s.switches, s.signs0) for s in a] == [(s.tf, s.switches, s.signs0) for s in b]


def test_bad_inputs():
    with pytest.raises(InputError):
        collocate(double_integrator(), N=1)
    with pytest.raises(ValueError, match="one switch list per control"):
        collocate(double_integrator(), N=10, guess=Guess(switches=[[0.5], [0.7]], tf=2.0))


# -- known answers ----------------------------------------------------------------------
def test_double_integrator_tf_2():
    """0 -> 1, rest to rest, |u| <= 1: tf = 2, one switch at 1. On N = 50 the switch is a
    node and RK4 is exact for x'' = const; on N = 51 it is not, and the error is the mesh
    error (tf_51 - tf_102, tf_102 exact)."""
    even = collocate(double_integrator(), N=50)
    assert even.success and even.constraint_violation < 1e-9
    assert even.tf == pytest.approx(2.0, abs=1e-8)
    odd = collocate(double_integrator(), N=51)
    err = mesh_error(odd)
    assert odd.success and odd.tf >= 2.0 - FEASIBLE_TF
    assert abs(odd.tf - 2.0) <= err + 1e-8
    assert 1e-5 < err < 1e-3  # a switch inside an interval: O(h^2)
    g = guess_from(odd)
    assert g.signs0 == [1] and len(g.switches[0]) == 1
    assert g.switches[0][0] == pytest.approx(1.0, abs=2.0 / 51)


def test_free_initial_value():
    """The library's oscillator with x2(0) free (k1 = 1): tf = pi / 2, no switch."""
    r = collocate(oscillator_free_start(), N=50, n_random=1)
    assert r.success and r.free0.shape == (1,)
    assert r.tf == pytest.approx(math.pi / 2, abs=1e-6)


def test_rayleigh_against_sto():
    """Broad starts at N = 200 against STO's strict local minimum: at or above it, by at
    most the mesh error (and a little), and STO from the collocation's structure returns
    to STO's tf."""
    entry = LIBRARY["rayleigh"]
    problem = entry.build()
    ref = sto.solve(problem, entry.guess)
    assert ref.status == "strict local minimum"
    r = collocate(problem, N=200)
    assert r.success
    err = mesh_error(r)
    assert r.tf >= ref.tf - err - FEASIBLE_TF
    assert r.tf - ref.tf < CLOSE_TO_STO
    back = sto.solve(problem, guess_from(r))
    assert back.tf == pytest.approx(ref.tf, abs=1e-9)
    assert [len(s) for s in back.switches] == [len(s) for s in ref.switches]
    warm = collocate(problem, N=200, guess=ref)  # warm from a Solution: the same minimum
    assert warm.tf == pytest.approx(r.tf, abs=1e-8)


def test_two_link_arm_matches_the_arms_collocation():
    """The paper's arm, D = 1.4, posed through the generic API, against
    :mod:`sto.arm.collocation` on the same mesh, same substeps, same start: the same
    discrete problem (the generic Psi is the distance, the arm's its square; the arm's
    IPOPT stops 1e-8 off the defects, the generic one at rounding)."""
    from sto.arm import collocation as arm_col
    from sto.arm.symbolic import generic_given_distance

    problem = sto.GivenDistance(sto.TwoLinkArm(mu=1.0), 1.4)
    ref = sto.solve(problem, sto.Guess(ts=[1.08], te=[0.56], tf=2.16, theta_e0=0.16))
    (ts, te), (us0, ue0), the0 = ref.switches, ref.signs0, ref.free0[0]
    arm_guess = {"tf": ref.tf, "theta_e0": the0, "ts": list(ts), "te": list(te)}
    arm = arm_col.solve_given_distance(1.4, N=100, guess={**arm_guess, "us0": us0, "ue0": ue0})
    guess = Guess(switches=[list(ts), list(te)], tf=ref.tf, signs0=ref.signs0, free0=[the0])
    ours = collocate(generic_given_distance(problem), N=100, guess=guess)
    assert arm.success and ours.success
    assert ours.tf == pytest.approx(arm.tf, abs=SAME_DISCRETISATION)
    assert ours.free0[0] == pytest.approx(arm.theta_e0, abs=SAME_DISCRETISATION)
    assert ours.tf >= ref.tf - FEASIBLE_TF  # STO at or below the collocation


def test_three_link_planar_arm_at_n_200():
    """Three unit rods, tip mass 1, |tau| <= 1, (0, 0, 0) -> (90, -45, 45) deg: warm from
    STO's no-guess structure (benchmarks/RESULTS.md, "Robots (issue 31)"), N = 200. STO's
    strict local minimum is at or below the collocation's tf, and close."""
    from sto.robots import planar_urdf, rest_to_rest, robot_system, urdf_dynamics

    deg = math.pi / 180.0
    system = robot_system(urdf_dynamics(planar_urdf(3, payload=1.0), gravity=0.0))
    problem = rest_to_rest(system, [0.0] * 3, [90 * deg, -45 * deg, 45 * deg], rough_tf=2.0)
    sto_tf = 4.562562951053315
    guess = Guess(
        switches=[[2.175822, 4.070106, 4.175566], [0.451961, 2.855533], [0.928049, 3.664683]],
        tf=sto_tf,
        signs0=[1, -1, 1],
    )
    r = collocate(problem, N=200, guess=guess)
    assert r.success
    assert sto_tf <= r.tf < sto_tf + CLOSE_TO_STO
    g = guess_from(r)
    assert g.signs0 == [1, -1, 1] and [len(s) for s in g.switches] == [3, 2, 2]


def test_a_collocation_start_is_a_guess_too():
    start = CollocationStart("mine", 2.0, (), ((1.0,),), (1,), warm=True)
    r = collocate(double_integrator(), N=20, guess=start)
    assert r.start == "mine" and r.tf == pytest.approx(2.0, abs=1e-8)
