"""Exact second derivatives of the discrete switch-time map (sto.core.second_order)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import sto
from sto.arm.problems import FixedEndpoints, GivenDistance
from sto.core.second_order import derivatives
from sto.core.simulate import Structure, evaluate, grid_count
from sto.examples.double_integrator import RestToRest

FD_EPS = 1e-6  # central differences of the exact gradient
FD_RTOL = 1e-5  # the acceptance of issue 13

CASES = [  # (problem, structure, z): away from an optimum, switches off the grid nodes
    (
        GivenDistance(sto.TwoLinkArm(1.0), 1.4),
        Structure((-1, 1), (1, 1), 1),
        np.array([1.0337, 0.6113, 0.2, 2.2]),
    ),
    (
        GivenDistance(sto.TwoLinkArm(2.0, 0.5, 1.0), 3.8),
        Structure((-1, 1), (3, 1), 1),
        np.array([0.9337, 1.7113, 2.5341, 1.8327, -0.3, 3.6]),
    ),
    (
        FixedEndpoints(sto.TwoLinkArm(1.0), (0.0, 0.0), (math.radians(135.0), 0.0)),
        Structure((1, -1), (3, 1), 0),
        np.array([0.9137, 1.5213, 2.1171, 1.4957, 3.0]),
    ),
    (RestToRest(1.7), Structure((1,), (2,), 0), np.array([1.2037, 1.6021, 2.5])),
]
IDS = ["fig5-like", "mu2-weak", "fig3b-like", "double-int"]


def _off_grid(z, n_grid, margin):
    """Every switch at least ``margin`` (time units) from a grid node: the discrete map is
    smooth within the finite-difference stencil (it has kinks where a switch crosses a
    node of the uniform grid)."""
    h = z[-1] / n_grid
    frac = np.asarray(z[:-1]) / h
    return bool(np.all(np.abs(frac - np.round(frac)) * h > margin))


def _fd_hessian(problem, st, z, n_grid, nu):
    cols = []
    for j in range(len(z)):
        dz = np.zeros(len(z))
        dz[j] = FD_EPS
        gp = derivatives(problem, st, z + dz, n_grid, nu=nu).grad
        gm = derivatives(problem, st, z - dz, n_grid, nu=nu).grad
        cols.append((gp - gm) / (2 * FD_EPS))
    return np.column_stack(cols)


@pytest.mark.parametrize("problem,st,z", CASES, ids=IDS)
def test_hessian_matches_finite_differences_of_the_exact_gradient(problem, st, z):
    """d^2 (tf + nu^T Psi) / dz^2 against central differences of d(tf + nu^T Psi)/dz."""
    n_grid = grid_count(z[-1])
    assert _off_grid(z[: st.n_switch].tolist() + [z[-1]], n_grid, 100 * FD_EPS)
    so = derivatives(problem, st, z, n_grid)
    fd = _fd_hessian(problem, st, z, n_grid, so.nu)
    err = np.max(np.abs(so.hess - fd)) / np.max(np.abs(fd))
    assert err <= FD_RTOL, err
    assert np.allclose(so.hess, so.hess.T)


@pytest.mark.parametrize("problem,st,z", CASES, ids=IDS)
def test_exact_jacobian_matches_finite_differences_of_psi(problem, st, z):
    """dPsi/dz of the discrete map; the continuous-time formulas of
    :func:`sto.core.simulate.evaluate` agree with it to the RK4 accuracy."""
    n_grid = grid_count(z[-1])
    so = derivatives(problem, st, z, n_grid)
    cols = []
    for j in range(len(z)):
        dz = np.zeros(len(z))
        dz[j] = FD_EPS
        psi_p = evaluate(problem, st, z + dz, n_grid, jacobian=False).psi
        psi_m = evaluate(problem, st, z - dz, n_grid, jacobian=False).psi
        cols.append((psi_p - psi_m) / (2 * FD_EPS))
    fd = np.column_stack(cols)
    assert np.max(np.abs(so.A - fd)) <= 1e-7 * max(1.0, np.max(np.abs(fd)))
    ev = evaluate(problem, st, z, n_grid)
    assert np.allclose(so.psi, ev.psi, rtol=0, atol=1e-13)
    assert np.max(np.abs(so.A - ev.A)) <= 1e-5 * np.max(np.abs(fd))


@pytest.mark.parametrize("problem,st,z", CASES, ids=IDS)
def test_symbolic_terminal_conditions_match_the_numeric_ones(problem, st, z):
    """Problem.terminal_symbolic (differentiated for the Hessian) is the same Psi as
    Problem.terminal (Eq. 8), with the same Jacobians."""
    from sto.core.codegen import _terminal_function

    _, check = _terminal_function(problem)
    xf = evaluate(problem, st, z, grid_count(z[-1])).xf
    p0 = st.split(z)[1]
    psi, Px, Pp = problem.terminal(xf, p0)
    s_psi, s_Px, s_Pp = (np.asarray(v) for v in check(xf, p0))
    assert np.allclose(psi, s_psi.ravel(), atol=1e-13)
    assert np.allclose(Px, s_Px, atol=1e-13)
    assert np.allclose(Pp, s_Pp.reshape(Pp.shape), atol=1e-13)


@pytest.mark.parametrize("problem,st,z", CASES, ids=IDS)
def test_buffered_terminal_hessian_is_the_casadi_call(problem, st, z):
    """The terminal Hessian through CasADi's buffer interface (2 us a call) gives the very
    numbers of the ordinary call of the same function (160 us), for random arguments."""
    from sto.core.codegen import _terminal_function

    term, _ = _terminal_function(problem)
    rng = np.random.default_rng(3)
    n, k1, q = problem.system.n, problem.k1, problem.q
    for _ in range(20):
        args = [rng.normal(size=s) for s in (n, k1, q, n)]
        want = [np.asarray(v) for v in term.fn(*args)]
        got = term(*args)
        for w, g in zip(want, got, strict=True):
            assert np.array_equal(w, g) and w.shape == g.shape


def test_double_integrator_hessian_is_analytic():
    """x'' = u, u = +1 then -1 from t1: x(tf) = t1^2/2 + t1 (tf - t1) - (tf - t1)^2/2 and
    v(tf) = 2 t1 - tf. RK4 is exact for this system, so the Hessian of nu^T Psi is
    nu_x [[-2, 2], [2, -1]] (v(tf) is linear)."""
    d = 1.0
    problem, st = RestToRest(d), Structure((1,), (1,), 0)
    t1, tf = 0.8137, 1.9311
    so = derivatives(problem, st, np.array([t1, tf]), grid_count(tf), nu=np.array([0.3, -0.7]))
    # x(tf) = t1^2/2 + t1 (tf - t1) - (tf - t1)^2/2,  v(tf) = 2 t1 - tf
    hx = np.array([[-2.0, 2.0], [2.0, -1.0]])
    assert np.allclose(so.hess, 0.3 * hx, atol=1e-12)


def test_step_kernels_compile_one_library_per_function_at_its_own_level(tmp_path, monkeypatch):
    """A model's ``compile_opt`` may give a level per step function (the singular-arc
    Hessian at -O0): one library per function, each built at its level, and the
    compiled derivatives are those of CasADi's virtual machine."""
    import sto.core.ccache as ccache
    import sto.core.codegen as so

    monkeypatch.setenv("STO_CACHE", str(tmp_path))
    built = []
    build = ccache._build
    monkeypatch.setattr(
        ccache, "_build", lambda src, lib, c, opt: (built.append(opt), build(src, lib, c, opt))
    )
    system = RestToRest(1.0).system
    monkeypatch.setattr(system, "compile_opt", {"sto_step_ww": "-O0"}, raising=False)
    steps = so._Steps(system)
    if steps.compiled is None:
        pytest.skip("no C compiler")
    assert sorted(built) == [f"-O0 {so.FLAGS}", f"-O2 {so.FLAGS}"]
    assert len(list(tmp_path.glob("sto_steps_*.so"))) == 2
    rng = np.random.default_rng(3)
    M = 7
    X, U = rng.normal(size=(M, system.n)), rng.choice([-1.0, 1.0], size=(M, system.m))
    H, L = rng.uniform(0.01, 0.1, M), rng.normal(size=(M, system.n))
    vm = so._Steps.__new__(so._Steps)
    vm.__dict__.update(steps.__dict__, compiled=None)
    assert np.array_equal(steps.jacobians(X, U, H), vm.jacobians(X, U, H))
    assert np.array_equal(steps.hessians(X, U, H, L), vm.hessians(X, U, H, L))
    so._Steps(system)  # a second model of the same code: loaded, not built again
    assert len(built) == 2


# -- a stationary point that is a maximum: the SSC must fail -----------------------------
class SwitchTimeCircle(RestToRest):
    """x'' = u from rest, u = +1 then -1 after t1, and one terminal condition that puts
    the feasible set on a circle in the switch-time plane.

    With c = tf - t1 the end state is p = t1^2/2 + t1 c - c^2/2, v = t1 - c, so
    t1 = sqrt(p + v^2/2) and c = t1 - v are smooth functions of (p, v). The condition
    Psi = (t1 - 1)^2 + (c - 1)^2 - R^2 = 0 makes {(t1, c)} a circle of radius R about
    (1, 1); tf = t1 + c is smallest at t1 = c = 1 - R/sqrt(2) and *largest* at
    t1 = c = 1 + R/sqrt(2). Both are stationary points of the switch-time problem; the
    second is a strict local maximum of tf on the feasible set, so the Hessian of the
    Lagrangian on the tangent space is negative there.
    """

    R = 0.5
    psi_names = ("circle",)

    def __init__(self):
        super().__init__(1.0)
        import casadi as ca

        xf = ca.SX.sym("xf", 2)
        psi = self.terminal_symbolic(xf, ca.SX.sym("p0", 0))
        self._fn = ca.Function("psi", [xf], [psi, ca.jacobian(psi, xf)])

    def terminal_symbolic(self, xf, p0):
        import casadi as ca

        t1 = ca.sqrt(xf[0] + xf[1] ** 2 / 2)
        c = t1 - xf[1]
        return (t1 - 1) ** 2 + (c - 1) ** 2 - self.R**2

    def terminal(self, xf, p0):
        psi, Px = self._fn(xf)
        return np.atleast_1d(float(psi)), np.asarray(Px).reshape(1, 2), np.zeros((1, 0))


@pytest.mark.parametrize("sign,verdict", [(-1.0, "holds"), (1.0, "fails")])
def test_ssc_tells_the_minimum_from_the_maximum(sign, verdict):
    """The two stationary points of :class:`SwitchTimeCircle`: first-order conditions of
    the switch-time problem at both, SSC holds at the minimum and fails at the maximum."""
    from sto.core.second_order import ssc

    problem, st = SwitchTimeCircle(), Structure((1,), (1,), 0)
    t1 = 1.0 + sign * problem.R / math.sqrt(2.0)
    z = np.array([t1, 2.0 * t1])
    n_grid = grid_count(z[-1])
    so = derivatives(problem, st, z, n_grid)
    assert abs(so.psi[0]) < 1e-12 and np.max(np.abs(so.grad)) < 1e-10  # stationary
    res = ssc(problem, st, z, n_grid)
    assert res.verdict == verdict and res.tangent_dim == 1
    assert (res.min_eigenvalue > 0) == (verdict == "holds")


def test_a_maximum_is_not_called_a_strict_local_minimum():
    """Through the whole certificate: the maximum of :class:`SwitchTimeCircle` gets the
    SSC verdict "fails" and a status other than "strict local minimum"."""
    from sto.core.pontryagin import certify
    from sto.core.second_order import attach_ssc
    from sto.core.status import Status, Verdict

    problem, st = SwitchTimeCircle(), Structure((1,), (1,), 0)
    t1 = 1.0 + problem.R / math.sqrt(2.0)
    z = np.array([t1, 2.0 * t1])
    ev = evaluate(problem, st, z, grid_count(z[-1]))
    cert, hist = certify(problem, st, ev)
    attach_ssc(problem, st, ev, cert, hist)
    assert cert.ssc is Verdict.FAILS and cert.ssc_min_eigenvalue < 0
    assert Status.of(cert) is Status.EXTREMAL


def test_terminal_functions_are_shared_by_symbolic_key():
    """Problems with the same class and symbolic_key (a sweep builds a new one for every
    solve) share one set of terminal second derivatives; another key builds its own, a
    problem without a key keeps its own, and the shared functions give the numbers of
    functions built for the problem itself."""
    from sto.core import codegen as so

    a = GivenDistance(sto.TwoLinkArm(1.0), 2.345678)
    b = GivenDistance(sto.TwoLinkArm(2.0, 0.5, 1.0), 2.345678)  # mu, bounds: not in Psi
    c = GivenDistance(sto.TwoLinkArm(1.0), 2.345679)
    assert so._terminal_function(a) is so._terminal_function(b)
    assert so._terminal_function(c) is not so._terminal_function(a)
    e1 = FixedEndpoints(sto.TwoLinkArm(1.0), (0.0, 0.1), (1.0, 0.0))
    e2 = FixedEndpoints(sto.TwoLinkArm(3.0), (0.0, 0.1), (1.0, 0.0))
    e3 = FixedEndpoints(sto.TwoLinkArm(1.0), (0.0, 0.2), (1.0, 0.0))
    assert so._terminal_function(e1) is so._terminal_function(e2)
    assert so._terminal_function(e3) is not so._terminal_function(e1)
    d1, d2 = RestToRest(1.5), RestToRest(1.5)
    assert so._terminal_function(d1) is not so._terminal_function(d2)
    rng = np.random.default_rng(5)
    for p in (b, e2):
        own_term, own_check = so._build_terminal(p)
        term, check = so._terminal_function(p)
        n, k1, q = p.system.n, p.k1, p.q
        for _ in range(5):
            args = [rng.normal(size=s) for s in (n, k1, q, n)]
            for w, g in zip(own_term(*args), term(*args), strict=True):
                assert np.array_equal(w, g)
            for w, g in zip(own_check(*args[:2]), check(*args[:2]), strict=True):
                assert np.array_equal(np.asarray(w), np.asarray(g))


@pytest.mark.parametrize(
    ("v", "text"),
    [(0.0, "0"), (3.5e-14, "< 1e-12"), (2.8e-14, "< 1e-12"), (3.7e-7, "3.7e-07"), (None, "-")],
)
def test_residuals_are_printed_at_the_precision_they_carry(v, text):
    """Rounding-level residuals print as a bound (the same on every CPU), others with two
    digits (issue 30: REPORT's |Psi| columns differed in noise digits between machines)."""
    from sto.core.status import residual_text

    assert residual_text(v) == text
    assert residual_text(float("nan")) == "-"


def test_a_huge_generated_function_is_compiled_at_O0(monkeypatch):
    """A generated function longer than LARGE_C_LINES that its model does not give a level
    is compiled at -O0 (the six-joint UR5's step Hessian: 535k lines, gcc -O2 unfinished
    after 20 min); one the model names keeps its level."""
    import casadi as ca

    import sto.core.codegen as cg

    levels = []
    monkeypatch.setattr(cg, "LARGE_C_LINES", 10)
    monkeypatch.setattr(cg, "cached_library", lambda src, prefix, level: levels.append(level))
    x, u, h = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("h")
    fn = ca.Function("sto_step", [x, u, h], [x + h * ca.vertcat(x[1], u)])
    cg._compile_libraries([fn], 2, 1, "-O2")
    cg._compile_libraries([fn], 2, 1, {"sto_step": "-O1"})
    assert levels == [f"-O0 {cg.FLAGS}", f"-O1 {cg.FLAGS}"]
    monkeypatch.setattr(cg, "LARGE_C_LINES", 10**9)
    cg._compile_libraries([fn], 2, 1, "-O2")
    assert levels[-1] == f"-O2 {cg.FLAGS}"
