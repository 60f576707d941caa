"""A singular arc followed with its costates from any symbolic problem
(``sto.core.singular_arc.follow_arc``, issue 33, item 3): the library's Dubins car.

Known answer: the shortest LSL path to (4, 4, pi/2), tf = pi/2 + 3 sqrt(2) (Dubins 1957;
``sto.examples.library.dubins_tf``), a quarter turn of pi/4, the straight segment, pi/4.
For x' = cos h, y' = sin h, h' = u the straight segment is a singular arc of order 1:
F = (cos h, sin h, 0), g = (0, 0, 1), [F, g] = (sin h, -cos h, 0), [F, [F, g]] = 0 and
[g, [F, g]] = (cos h, sin h, 0), so u_sing = -lambda . [F, [F, g]] / lambda . [g, [F, g]]
= 0, and Kelley's -lambda . [g, [F, g]] = 1 with H = 1 + lambda . f = 0 on the arc.
The costate is lambda = -(cos pi/4, sin pi/4, lambda_h) with lambda_h' = sin(pi/4 - h) on
the turns, so max |lambda_h| = 1 - cos(pi/4).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import sto
from sto.core.singular_arc import INDIRECT_STATUS, follow_arc, hybrid_problem
from sto.core.singular_arc.model import _model
from sto.examples.library import LIBRARY, dubins_tf

RK4_ORDER = 4  # the error of tf(h) is 2^4 / (2^4 - 1) = 16/15 of |tf(h) - tf(h/2)|
JUNCTION_TOL = 1e-9  # a and b against the closed form's pi/4 and pi/4 + 3 sqrt(2)


@pytest.fixture(scope="module")
def dubins():
    entry = LIBRARY["dubins"]
    bang = sto.solve(entry.build(), entry.guess)
    return bang, follow_arc(bang)


def test_dubins_arc_reaches_the_closed_form(dubins):
    """The followed arc's tf is Dubins' LSL length within the RK4 error estimate (the
    halved-step re-solve); certified; below the bang-bang approximation."""
    bang, r = dubins
    assert bang.status == "extremal, singular arc approximated"
    assert r.success, r.message
    assert r.status == INDIRECT_STATUS and r.certificate["passed"]
    exact = dubins_tf()
    assert np.isfinite(r.error) and r.error < 1e-9
    # the halved step's tf: within the estimate; tf(h) itself: 16/15 of it for RK4, and
    # a factor 2 leaves room for the rounding of tf
    assert abs(r.tf_fine - exact) <= r.error
    assert abs(r.tf - exact) <= 2.0 * r.error * 2**RK4_ORDER / (2**RK4_ORDER - 1)
    assert r.tf < bang.tf - 1e-3  # the bang-bang pulses cost 8e-3 here


def test_dubins_singular_control_is_zero_and_junctions_are_analytic(dubins):
    """u_sing = 0 on the straight segment (the bracket [F, [F, g]] vanishes), Kelley's
    condition holds, and the arc is [pi/4, pi/4 + 3 sqrt(2)] with no switch outside."""
    bang, r = dubins
    assert r.control == 0 and r.control_name == "u"
    assert len(r.u_arc) > 100 and np.max(np.abs(r.u_arc)) < 1e-12
    # Kelley's -lambda . [g, [F, g]] = 1 on the arc over max |H_u| = |lambda_h| off it,
    # 1 - cos(pi/4) on either turn: 2 + sqrt(2)
    assert r.certificate["glc_min"] == pytest.approx(2.0 + math.sqrt(2.0), abs=1e-9)
    assert r.a == pytest.approx(math.pi / 4, abs=JUNCTION_TOL)
    assert r.b == pytest.approx(math.pi / 4 + 3.0 * math.sqrt(2.0), abs=JUNCTION_TOL)
    assert [len(s) for s in r.switches] == [0]
    rec = r.record()
    assert rec["tf"] == r.tf and rec["status"] == INDIRECT_STATUS
    assert rec["bang_bang_tf"] == float(bang.tf) and rec["checks"]["passed"] == 1.0


def test_no_candidate_is_a_clear_no():
    """A bang-bang solution without a singular-arc candidate: success False, a message
    that says so, no arc, and NaN where a number would be."""
    entry = LIBRARY["double_integrator"]
    sol = sto.solve(entry.build(), entry.guess)
    assert not sol.certificate.singular_arcs
    r = follow_arc(sol)
    assert not r.success and "no singular-arc candidate" in r.message
    assert math.isnan(r.tf) and r.record() is None and r.control == -1


def test_hybrid_problems_of_one_system_share_their_compiled_steps():
    """hybrid_problem keys the steps by the hash of f: two builds of the Dubins car share
    one model; its right-hand side is the system's."""
    import casadi as ca

    p1, p2 = LIBRARY["dubins"].build(), LIBRARY["dubins"].build()
    h1, h2 = hybrid_problem(p1), hybrid_problem(p2)
    assert h1.key == h2.key is not None
    assert _model(h1, 0).base_steps is _model(h2, 0).base_steps
    x, u = np.array([0.1, -0.2, 0.7]), np.array([0.4])
    f = ca.Function("f", [xs := ca.SX.sym("x", 3), us := ca.SX.sym("u", 1)], [h1.rhs(xs, us)])
    assert np.allclose(np.asarray(f(x, u)).ravel(), p1.system.rhs(x, u), atol=1e-15)
    assert (h1.nx, h1.nu, h1.k1) == (3, 1, 0)
