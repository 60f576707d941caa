"""Any bang-bang system from one symbolic model (issue 33, item 1): ``sto.core.symbolic``.

Known answers: the compiled kernels are the numpy defaults of ``BangBangSystem`` (the same
steps on the same nodes, to rounding); the double integrator, the Rayleigh problem and
the two-link arm written through the symbolic API give the tf, switch counts and status
of their hand-written versions from the same guess; the double integrator with a free
final velocity has the analytic optimum tf = sqrt(2 d / u_max) without a switch.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import sto
from sto.core.status import Verdict
from sto.core.symbolic import SymbolicProblem, SymbolicSystem, fixed_endpoints
from sto.core.system import BangBangSystem
from sto.examples.double_integrator import RestToRest
from sto.examples.rayleigh import CUBIC, DAMPING, GAIN, RayleighToOrigin
from sto.paper.published import published_case, published_cases

REL = 1e-12  # compiled kernels against the numpy defaults: rounding only
TF = 1e-9  # the same solution through the symbolic API and by hand


def double_integrator(u_max=1.0):
    return SymbolicSystem(lambda x, u: [x[1], u[0]], ("position", "velocity"), ("u",), [u_max])


def rayleigh():
    return SymbolicSystem(
        lambda x, u: [x[1], -x[0] + x[1] * (DAMPING - CUBIC * x[1] ** 2) + GAIN * u[0]],
        ("x1", "x2"),
        ("u",),
        [1.0],
    )


def pendulum_cart():
    """A nonlinear 3-state, 2-control system (no closed form; only the kernels use it)."""
    import casadi as ca

    return SymbolicSystem(
        lambda x, u: [x[1], -ca.sin(x[0]) - 0.1 * x[1] * x[2] + u[0], ca.cos(x[0]) * u[1] - x[2]],
        ("a", "b", "c"),
        ("u1", "u2"),
        [1.0, 0.5],
    )


def random_arcs(system, rng, K=5, tf=3.0):
    """Arc boundaries with a zero-length arc and a boundary on a grid node, controls."""
    inner = np.sort(rng.uniform(0.0, tf, K - 2))
    times = np.concatenate([[0.0], inner[:1], inner, [0.6, tf]])  # a repeated boundary
    times = np.sort(times)
    signs = rng.choice([-1.0, 1.0], (len(times) - 1, system.m))
    return times, signs * system.bounds, tf / 97


def rel(a, b):
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-300))


@pytest.mark.parametrize("make", [rayleigh, pendulum_cart, double_integrator])
def test_compiled_kernels_are_the_numpy_defaults(make):
    system = make()
    rng = np.random.default_rng(7)
    x0 = rng.normal(size=system.n)
    for _ in range(3):
        times, U, h = random_arcs(system, rng)
        X, PHI = system.flow_arcs(x0, times, U, h)
        Xd, PHId = BangBangSystem.flow_arcs(system, x0, times, U, h)
        assert X.shape == Xd.shape and PHI.shape == PHId.shape
        assert rel(X, Xd) < REL and rel(PHI, PHId) < REL
        assert rel(system.states_arcs(x0, times, U, h), Xd) < REL
        T, XN, A = system.nodes_arcs(x0, times, U, h)
        Td, XNd, Ad = BangBangSystem.nodes_arcs(system, x0, times, U, h)
        np.testing.assert_array_equal(T, Td)  # the same step nodes, exactly
        np.testing.assert_array_equal(A, Ad)
        assert rel(XN, XNd) < REL
        lamf = rng.normal(size=system.n)
        T, XC, L = system.costate_arcs(X[-1], lamf, times, U, h)  # Eq. (10)
        Td, XCd, Ld = BangBangSystem.costate_arcs(system, X[-1], lamf, times, U, h)
        np.testing.assert_array_equal(T, Td)
        assert rel(XC, XCd) < REL and rel(L, Ld) < REL
        Us = U[A]
        assert rel(system.rhs_many(XN, Us), BangBangSystem.rhs_many(system, XN, Us)) < REL
        fu, fud = system.jac_u_many(XN, Us), BangBangSystem.jac_u_many(system, XN, Us)
        assert fu.shape == (len(XN), system.n, system.m) and rel(fu, fud) < REL


def test_derived_jacobians_are_the_hand_written_ones():
    from sto.examples.rayleigh import Rayleigh

    system, hand = rayleigh(), Rayleigh()
    x, u = np.array([0.3, -1.7]), np.array([-1.0])
    np.testing.assert_allclose(system.rhs(x, u), hand.rhs(x, u), rtol=1e-15)
    np.testing.assert_allclose(system.jac_x(x, u), hand.jac_x(x, u), rtol=1e-15)
    np.testing.assert_allclose(system.jac_u(x, u), hand.jac_u(x, u), rtol=1e-15)


@pytest.mark.parametrize("d,u_max", [(1.0, 1.0), (2.5, 1.0), (0.3, 0.5)])
def test_double_integrator_through_the_api(d, u_max):
    """tf = 2 sqrt(d / u_max), one switch at tf / 2, as the hand-written RestToRest."""
    problem = fixed_endpoints(double_integrator(u_max), [0, 0], [d, 0])
    guess = sto.Guess(switches=[[0.4 * d + 0.2]], tf=1.5 * d + 1.0)
    sol, hand = sto.solve(problem, guess), sto.solve(RestToRest(d, u_max), guess)
    assert sol.status == hand.status and sol.converged
    assert abs(sol.tf - hand.tf) < TF and abs(sol.tf - 2.0 * math.sqrt(d / u_max)) < 1e-8
    assert [len(s) for s in sol.switches] == [len(s) for s in hand.switches] == [1]


def test_free_final_velocity_has_the_analytic_optimum():
    """Reach position d from rest, any final velocity: u = +u_max throughout,
    tf = sqrt(2 d / u_max), no switch."""
    d, u_max = 2.0, 0.5
    problem = fixed_endpoints(double_integrator(u_max), [0, 0], [d, None])
    assert problem.psi_names == ("position(tf) - 2",) and problem.q == 1
    sol = sto.solve(problem, sto.Guess(switches=[[]], tf=2.0, signs0=[1]))
    assert sol.converged, sol.status
    assert abs(sol.tf - math.sqrt(2.0 * d / u_max)) < 1e-8 and sol.switches[0].size == 0


def test_free_initial_components_and_their_jacobians():
    system = pendulum_cart()
    problem = fixed_endpoints(system, [0.1, None, 2.0], [None, 0, 0], free_initial={"b": 0.4})
    assert problem.free_names == ("b0",) and problem.k1 == 1
    np.testing.assert_array_equal(problem.default_free(), [0.4])
    x0, dx0 = problem.initial_state(np.array([0.7]))  # Eq. (7)
    np.testing.assert_array_equal(x0, [0.1, 0.7, 2.0])
    np.testing.assert_array_equal(dx0, [[0.0], [1.0], [0.0]])
    psi, Px, Pp = problem.terminal(np.array([5.0, 0.25, -1.0]), np.array([0.7]))  # Eq. (8)
    np.testing.assert_array_equal(psi, [0.25, -1.0])
    np.testing.assert_array_equal(Px, [[0, 1, 0], [0, 0, 1]])
    assert Pp.shape == (2, 1) and not Pp.any()
    with pytest.raises(sto.InputError):
        fixed_endpoints(system, [0.1, None, 2.0], [0, 0, 0])  # b(0) neither given nor free


def test_a_model_of_the_wrong_size_is_refused():
    with pytest.raises(ValueError, match="2 components"):
        SymbolicSystem(lambda x, u: [x[1]], ("p", "v"), ("u",), [1.0])
    with pytest.raises(ValueError, match="bounds"):
        SymbolicSystem(lambda x, u: [x[1], u[0]], ("p", "v"), ("u",), [1.0, 2.0])


RAYLEIGH_GUESS = sto.Guess(switches=[[1.0, 3.0]], tf=3.6, signs0=[1])  # test_rayleigh's


@pytest.fixture(scope="module")
def rayleigh_solutions():
    problem = fixed_endpoints(rayleigh(), [-5, -5], [0, 0], rough_tf=4.0)
    return sto.solve(problem, RAYLEIGH_GUESS), sto.solve(RayleighToOrigin(), RAYLEIGH_GUESS)


def test_rayleigh_through_the_api(rayleigh_solutions):
    sol, hand = rayleigh_solutions
    assert sol.status == hand.status == "strict local minimum"
    assert abs(sol.tf - hand.tf) < TF
    assert [len(s) for s in sol.switches] == [len(s) for s in hand.switches] == [2]
    np.testing.assert_allclose(sol.switches[0], hand.switches[0], atol=TF)


def test_the_second_order_conditions_are_decided(rayleigh_solutions):
    """rhs_symbolic and terminal_symbolic give the SSC their second derivatives: the
    verdict is decided (it holds, as Maurer & Osmolovskii verify), not "undecided"."""
    sol, hand = rayleigh_solutions
    assert sol.certificate.ssc == Verdict.HOLDS, sol.certificate.ssc_reason
    assert sol.certificate.ssc_tangent_dim == hand.certificate.ssc_tangent_dim == 1
    assert sol.certificate.ssc_min_eigenvalue == pytest.approx(
        hand.certificate.ssc_min_eigenvalue, rel=1e-6
    )


def arm_given_distance(problem) -> SymbolicProblem:
    """The arm's given-distance problem through the symbolic API (Eqs 1-5)."""
    from sto.arm.symbolic import generic_given_distance

    return generic_given_distance(problem)


PRINTED = [c.figure for c in published_cases() if c.problem != "unstated"]


@pytest.mark.parametrize("figure", PRINTED)
def test_the_arm_through_the_api(figure):
    """Issue 33: every printed case through the generic API gives the hand-written arm's
    tf (1e-9), status and switch counts: from the printed guess, and where no switch
    times are printed (Fig. 3) from the hand-written arm's no-guess answer."""
    from sto.arm.symbolic import generic

    case = published_case(figure)
    hand_problem, guess = case.build_problem(), case.guess()
    if not case.ts and not case.te:
        guess = sto.Guess.from_record(sto.solve(hand_problem).to_dict())
    sol = sto.solve(generic(hand_problem), guess)
    hand = sto.solve(hand_problem, guess)
    assert hand.converged
    assert sol.status == hand.status
    assert abs(sol.tf - hand.tf) < TF
    assert [len(s) for s in sol.switches] == [len(s) for s in hand.switches]


def test_without_a_c_compiler_the_numpy_defaults_run(monkeypatch, tmp_path):
    monkeypatch.setenv("STO_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    system = rayleigh()
    assert system.kernels() is None
    times, U, h = np.array([0.0, 1.0, 2.5]), np.array([[1.0], [-1.0]]), 0.05
    X, PHI = system.flow_arcs(np.array([-5.0, -5.0]), times, U, h)
    Xd, PHId = BangBangSystem.flow_arcs(system, np.array([-5.0, -5.0]), times, U, h)
    np.testing.assert_array_equal(X, Xd)
    np.testing.assert_array_equal(PHI, PHId)


def test_the_search_without_a_guess():
    """sto.solve(problem) with no guess: the generic search finds tf = 2 sqrt(d)."""
    sol = sto.solve(fixed_endpoints(double_integrator(), [0, 0], [1.5, 0]))
    assert sol.converged and abs(sol.tf - 2.0 * math.sqrt(1.5)) < 1e-8


# -- keys without CasADi (sto.core.symbolic.trace) and the compiled point functions --------
def test_an_arithmetic_model_is_keyed_by_its_trace():
    """The same f, the same key; another constant, another key; f through a CasADi
    function (untraceable) keyed by CasADi's expression, as before."""
    from sto.core.symbolic.trace import Untraceable, trace_key

    assert rayleigh().rhs_symbolic_key() == rayleigh().rhs_symbolic_key()
    other = SymbolicSystem(
        lambda x, u: [x[1], -x[0] + x[1] * (DAMPING - 0.15 * x[1] ** 2) + GAIN * u[0]],
        ("x1", "x2"),
        ("u",),
        [1.0],
    )
    assert other.rhs_symbolic_key() != rayleigh().rhs_symbolic_key()
    cart = pendulum_cart()
    assert cart.rhs_symbolic_key() == cart._casadi().key
    for f in (
        lambda x, u: [x[1] if x[0] > 0 else -x[1], u[0]],  # a branch on a symbol
        lambda x, u: [x[0:1], u[0]],  # a slice
        lambda x, u: x,  # a whole vector
    ):
        with pytest.raises(Untraceable):
            trace_key(f, {"x": 2, "u": 1}, 2, "f")
    with pytest.raises(ValueError, match="must return 2 components"):
        SymbolicSystem(lambda x, u: [x[1]], ("a", "b"), ("u",), [1.0])
    with pytest.raises(ValueError, match="does not depend on x"):
        SymbolicSystem(lambda x, u: [u[0], 1.0], ("a", "b"), ("u",), [1.0])


@pytest.mark.parametrize("make", [rayleigh, pendulum_cart])
def test_compiled_points_are_casadis_virtual_machine(make, monkeypatch):
    """f, f_x, f_u and x0, Psi with their Jacobians: the compiled functions give the bytes
    of CasADi's virtual machine (codegen._Buffered)."""
    from sto.core.codegen import _Buffered
    from sto.core.symbolic import kernels

    monkeypatch.setattr(kernels, "_point_compiles", [0])  # this process may compile one

    system = make()
    if system.kernels() is None:
        pytest.skip("no C compiler")
    vm = [_Buffered(fn) for fn in system._casadi().point]
    rng = np.random.default_rng(8)
    for _ in range(20):
        x, u = rng.normal(size=system.n), rng.normal(size=system.m)
        for c, v in zip(system._points(), vm, strict=True):
            assert all(a.tobytes() == b.tobytes() for a, b in zip(c(x, u), v(x, u), strict=True))
    problem = fixed_endpoints(
        system,
        [0.3] + [None] * (system.n - 1),
        [1.5] + [None] * (system.n - 1),
        free_initial=system.state_names[1:],
    )
    pts = problem._points()
    assert all(isinstance(c, kernels.Point) for c in pts)
    vm = [_Buffered(fn) for fn in problem._casadi().points]
    p0, xf = rng.normal(size=problem.k1), rng.normal(size=system.n)
    for c, v, args in zip(pts, vm, [(p0,), (xf, p0)], strict=True):
        assert all(a.tobytes() == b.tobytes() for a, b in zip(c(*args), v(*args), strict=True))


def test_a_warm_symbolic_solve_imports_neither_numba_scipy_nor_casadi():
    """Rayleigh through the symbolic API, from a guess, its libraries cached: found by the
    trace of its expressions (sto.core.libindex), no CasADi and no numba."""
    import os
    import subprocess
    import sys

    code = (
        "import sys, sto\n"
        "from sto.core.symbolic import SymbolicSystem, fixed_endpoints\n"
        "s = SymbolicSystem(lambda x, u: [x[1], -x[0] + x[1] * (1.4 - 0.14 * x[1] ** 2)"
        " + 4.0 * u[0]], ('x1', 'x2'), ('u',), [1.0])\n"
        "p = fixed_endpoints(s, [-5, -5], [0, 0], rough_tf=4.0)\n"
        "g = sto.Guess(switches=[[1.0, 3.0]], tf=3.6, signs0=[1])\n"
        "assert sto.solve(p, g).status == 'strict local minimum'\n"
        "print(sorted(m for m in ('numba', 'scipy', 'casadi') if m in sys.modules))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "STO_KERNELS"}
    runs = [
        subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
        )
        for _ in range(2)  # the first may build and index what the cache lacks
    ]
    assert runs[1].stdout.split("\n")[-2] == "[]", runs[1].stdout + runs[1].stderr
