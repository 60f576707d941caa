"""The given tip distance for n-link arms (issue 31, item 1b): sto.robots.distance.

The two-link arm through the n-link code against the arm of sto.arm on every printed
given-distance case (Figs 5-14; Eqs 33-36), and the n-link pieces on their own.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

import sto
from sto.errors import InputError
from sto.paper.published import published_cases

pytest.importorskip("adam")

from sto.robots import (  # noqa: E402
    frame_position,
    given_distance,
    planar_urdf,
    robot_system,
    urdf_dynamics,
)

SAME_TF = 1e-9  # issue 31: the arm's tf through the n-link path
SAME_P0 = 1e-7  # theta_e0 against q2(0) (the optimum's flat direction: tf to 1e-9)
FK_REL = 1e-14  # ADAM's tip against the planar chain formula
GIVEN = [c for c in published_cases() if c.problem == "given_distance"]


def arm_problem(n, D, payload=1.0, torque_limits=1.0, lengths=1.0):
    """The n-link planar arm of unit rods (gravity off) and its given-distance problem."""
    urdf = planar_urdf(n, lengths=lengths, payload=payload, torque_limits=torque_limits)
    dyn = urdf_dynamics(urdf, gravity=0.0)
    return given_distance(robot_system(dyn), D, frame_position(urdf, dyn))


@pytest.mark.parametrize("case", GIVEN, ids=[f"fig{c.figure}" for c in GIVEN])
def test_two_links_reproduce_the_arm_on_every_printed_case(case):
    """Issue 31: tf (1e-9), status, switch counts and theta_e0 = q2(0) as sto.arm's.

    The arm's controls (u_s, u_e) are the joint torques of joints 1 and 2; its state
    (omega_s, omega_e, theta_e, theta_s) holds absolute rates, the robot's (q, qd)
    joint rates, so the guess maps as switches = (ts, te), free0 = (theta_e0,)."""
    hand_problem, g = case.build_problem(), case.guess()
    hand = sto.solve(hand_problem, g)
    problem = arm_problem(2, case.D, case.mu, [case.us_max, case.ue_max])
    guess = sto.Guess(
        switches=[list(g.ts), list(g.te)], tf=g.tf, signs0=[g.us0, g.ue0], free0=[g.theta_e0]
    )
    sol = sto.solve(problem, guess)
    assert hand.converged
    assert sol.status == hand.status
    assert abs(sol.tf - hand.tf) <= SAME_TF
    assert [len(s) for s in sol.switches] == [len(hand.ts), len(hand.te)]
    assert abs(sol.free0[0] - hand.theta_e0) <= SAME_P0


def test_the_tip_is_the_planar_chain():
    """ADAM's tip frame: sum_i l_i (cos, sin)(q1 + .. + qi), z = 0."""
    lengths = [1.0, 0.8, 0.6]
    urdf = planar_urdf(3, lengths=lengths)
    tip = frame_position(urdf, urdf_dynamics(urdf, gravity=0.0))
    rng = np.random.default_rng(31)
    for _ in range(50):
        q = rng.uniform(-math.pi, math.pi, 3)
        a = np.cumsum(q)
        ref = [np.dot(lengths, np.cos(a)), np.dot(lengths, np.sin(a)), 0.0]
        np.testing.assert_allclose(np.array(tip(q)).ravel(), ref, atol=FK_REL * sum(lengths))


def test_three_links_pose_the_free_initial_state():
    """q1(0) = 0, q2(0), q3(0) free, at rest; Psi = (qd(tf), travel - D)."""
    problem = arm_problem(3, 2.0)
    assert problem.free_names == ("q_joint_20", "q_joint_30")
    assert problem.psi_names[-1] == "distance - D" and problem.q == 4
    x0, dx0 = problem.initial_state(np.array([0.3, -0.2]))
    np.testing.assert_array_equal(x0, [0.0, 0.3, -0.2, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(dx0[1:3], np.eye(2))
    # stretched along x, the tip ends at (0, 3) (q1 = 90 deg): travel sqrt(18)
    xf = np.array([math.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])
    psi, _, _ = problem.terminal(xf, np.zeros(2))
    np.testing.assert_allclose(psi, [0.0, 0.0, 0.0, math.sqrt(18.0) - 2.0], atol=1e-14)


def test_the_mirror_image_is_the_same_distance():
    """q -> -q: the travel of the mirrored motion is the same (the distance is even)."""
    problem = arm_problem(3, 1.0)
    rng = np.random.default_rng(7)
    for _ in range(20):
        xf, p0 = rng.uniform(-3.0, 3.0, 6), rng.uniform(-3.0, 3.0, 2)
        a, _, _ = problem.terminal(xf, p0)
        b, _, _ = problem.terminal(-xf, -p0)
        assert abs(a[-1] - b[-1]) <= 1e-13


def test_inputs_are_checked():
    urdf = planar_urdf(1)
    dyn = urdf_dynamics(urdf, gravity=0.0)
    with pytest.raises(InputError):
        given_distance(robot_system(dyn), 1.0, frame_position(urdf, dyn))
    urdf = planar_urdf(2)
    dyn = urdf_dynamics(urdf, gravity=0.0)
    with pytest.raises(InputError):
        frame_position(urdf, dyn, "no_such_link")
    with pytest.raises(InputError):
        given_distance(robot_system(dyn), -1.0, ca.Function("p", [ca.SX.sym("q", 2)], [0]))


# -- the regime map's pieces (sto.robots.regime_map; the map itself: bench_robots_map.py) --
def test_regimes_are_named_by_switch_counts():
    from sto.robots.regime_map import regime

    assert regime([2, 1, 1], False) == "2-1-1"
    assert regime([3, 7, 1], True) == "3-7-1 singular"


def test_boundaries_are_classified():
    """Both branches on both sides and crossing: a kink at the chords' crossing; a
    branch continued onto the other side's solution: continuous; a branch ending:
    unresolved."""
    from sto.robots.regime_map import _classify

    row = {"D_lo": 1.0, "D_hi": 2.0, "tf_lo_at_lo": 1.0, "tf_hi_at_hi": 2.0}
    kink = _classify({**row, "tf_lo_at_hi": 2.2, "tf_hi_at_lo": 1.2})
    assert kink["kind"] == "kink" and kink["D"] == pytest.approx(1.5)
    assert _classify({**row, "tf_lo_at_hi": 2.0, "tf_hi_at_lo": 1.3})["kind"] == "continuous"
    ends = _classify({**row, "tf_lo_at_hi": float("nan"), "tf_hi_at_lo": 1.3})
    assert ends["kind"] == "unresolved" and ends["D"] == 1.5


def test_a_short_map_continues_one_branch():
    """Two grid points of the three-link map, one no-guess anchor each: both converge
    and the record carries the regime of its switch counts."""
    from sto.robots.regime_map import regime_sweep

    urdf = planar_urdf(3, payload=1.0)
    dyn = urdf_dynamics(urdf, gravity=0.0)
    system, tip = robot_system(dyn), frame_position(urdf, dyn)
    recs, stats = regime_sweep(lambda D: given_distance(system, D, tip, rough_tf=2.0), [1.5, 1.6])
    assert stats["anchors"] == [1.5, 1.6]
    assert all(r["converged"] for r in recs)
    for r in recs:
        assert r["regime"].split()[0] == "-".join(map(str, r["switch_counts"]))
        assert r["terminal_residual"] < 1e-10
        assert r["signs0"][0] == -1  # the mirror image's form, as the arm's
    mirror = sto.solve(given_distance(system, 1.5, tip), sto.Guess.from_record(recs[0]))
    assert abs(mirror.tf - recs[0]["tf"]) <= SAME_TF  # the record (maybe mirrored) solves
