"""The Seed program, ``sto.arm.seed``: the penalised problem of Eqs (31)-(32).

Known answers (mu = 1, unit bounds; converged STO solutions of this package, printed
values of Meier & Bryson 1990 Figs 3b, 5, 9): D = 1.4: tf = 2.1589, t_s = 1.079,
t_e = 0.563, theta_e0 = 0.160; D = 3.9: tf = 2.9139, t_s = (1.137, 1.457, 1.777),
t_e = 1.457, theta_e0 = -0.205; fixed end points (0, 0) -> (135 deg, -360 deg):
tf = 2.9588, t_s = (0.887, 1.479, 2.072), t_e = 1.479. Whole file: about 10 s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import sto
from sto.arm import seed as sd
from sto.arm.seed import SeedResult, seed

ARM = sto.TwoLinkArm(mu=1.0)
STO_ANSWERS = {
    # name: (problem, tf, shoulder switches, elbow switches)
    "D=1.4": (sto.GivenDistance(ARM, 1.4), 2.1589, [1.079], [0.563]),
    "D=3.9": (sto.GivenDistance(ARM, 3.9), 2.9139, [1.137, 1.457, 1.777], [1.457]),
    "135/-360": (
        sto.FixedEndpoints(ARM, (0.0, 0.0), (math.radians(135.0), math.radians(-360.0))),
        2.9588,
        [0.887, 1.479, 2.072],
        [1.479],
    ),
}


@pytest.fixture(scope="module")
def seeds():
    """Default Seed runs (zero start, both methods) of the three known cases."""
    return {
        (name, method): seed(case[0], method=method)
        for name, case in STO_ANSWERS.items()
        for method in sd.METHODS
    }


# -- acceptance: Seed -> STO -------------------------------------------------------------
@pytest.mark.parametrize("name", list(STO_ANSWERS))
def test_seed_guess_converges_to_the_sto_optimum(seeds, name):
    problem, tf, ts, te = STO_ANSWERS[name]
    res = seeds[(name, "fcnopt")]
    assert res.converged, res.message
    sol = sto.solve(problem, res.guess(), use_canonical=False)
    assert sol.converged, sol.status
    assert sol.tf == pytest.approx(tf, abs=2e-4)
    assert sol.ts == pytest.approx(ts, abs=2e-3)
    assert sol.te == pytest.approx(te, abs=2e-3)
    # the zero crossings are the STO switch times to within 0.1 (in fact one interval)
    cross = res.zero_crossings()
    for seeded, converged in zip(cross, (sol.ts, sol.te), strict=True):
        assert len(seeded) == len(converged)
        assert np.max(np.abs(np.subtract(seeded, converged))) < 0.1
    # the penalised optimum can only be slower than the bang-bang one (up to the grid)
    assert res.tf > tf - 5e-3


@pytest.mark.parametrize("name", ["D=1.4", "D=3.9"])
def test_given_distance_initial_angle(seeds, name):
    """theta_e0 and the signs of the canonical image (u_s starts at -1, u_e at +1)."""
    res = seeds[(name, "fcnopt")]
    g = res.guess()
    want = {"D=1.4": 0.160, "D=3.9": -0.205}[name]
    assert g.theta_e0 == pytest.approx(want, abs=0.06)
    assert (g.us0, g.ue0) == (-1, 1)
    assert g.tf == res.tf


# -- the penalised problem itself ------------------------------------------------------------
@pytest.mark.parametrize("name", list(STO_ANSWERS))
def test_terminal_conditions_hold(seeds, name):
    problem = STO_ANSWERS[name][0]
    for method in sd.METHODS:
        res = seeds[(name, method)]
        psi, _, _ = problem.terminal(res.x[-1], res.free0)
        assert np.max(np.abs(psi)) < 1e-8
        assert res.terminal_residual < 1e-8
        x0, _ = problem.initial_state(res.free0)
        np.testing.assert_allclose(res.x[0], x0)
        assert res.t[0] == 0.0 and res.t[-1] == pytest.approx(res.tf)
        assert res.u.shape == (len(res.t) - 1, 2) and res.x.shape == (len(res.t), 4)
        assert np.all(np.abs(res.u) <= problem.system.bounds + 1e-12)


def test_grid_dynamics_match_an_independent_integration(seeds):
    """The RK4 grid solution against scipy's DOP853 on the same piecewise constant u
    (one RK4 step per interval of 0.029: a global error of a few 1e-6)."""
    problem = STO_ANSWERS["D=3.9"][0]
    res = seeds[("D=3.9", "fcnopt")]
    arm = problem.system
    t = res.t

    def f(tt, x):
        k = min(int(np.searchsorted(t, tt, side="right")) - 1, len(res.u) - 1)
        return arm.rhs(x, res.u[k])

    x = res.x[0]
    for k in range(len(res.u)):
        x = solve_ivp(f, (t[k], t[k + 1]), x, method="DOP853", rtol=1e-11, atol=1e-12).y[:, -1]
    np.testing.assert_allclose(x, res.x[-1], atol=3e-5)
    psi, _, _ = problem.terminal(x, res.free0)
    assert np.max(np.abs(psi)) < 3e-5


@pytest.mark.parametrize("name", list(STO_ANSWERS))
def test_fcnopt_and_fast_agree(seeds, name):
    a, b = seeds[(name, "fcnopt")], seeds[(name, "fast")]
    assert a.converged and b.converged
    assert a.method == "fcnopt" and b.method == "fast"
    assert abs(a.tf - b.tf) < 1e-2
    assert abs(a.J - b.J) < 1e-2
    for ca, cb in zip(a.zero_crossings(), b.zero_crossings(), strict=True):
        assert len(ca) == len(cb)
        assert np.max(np.abs(np.subtract(ca, cb)), initial=0.0) < 0.05


@pytest.mark.parametrize("free0", [0.5, -0.5, 2.0])
def test_nonzero_initial_angle_starts(free0):
    """Other starts reach a feasible local minimum of the same problem (D = 1.4 has a
    second one with two shoulder switches, tf = 2.180, which -0.5 finds)."""
    problem, tf, _, _ = STO_ANSWERS["D=1.4"]
    res = seed(problem, free0=free0)
    assert res.converged, res.message
    assert res.terminal_residual < 1e-8
    assert tf - 5e-3 < res.tf < 2.19
    assert res.B == 100.0


def test_weak_shoulder_uses_normalised_controls():
    """us_max = 0.5: the penalty acts on u_s / 0.5, so the shoulder saturates at 0.5."""
    problem = sto.GivenDistance(sto.TwoLinkArm(1.0, us_max=0.5), 1.4)
    res = seed(problem, method="fast")
    assert res.converged and res.terminal_residual < 1e-8
    assert np.max(np.abs(res.u[:, 0])) == pytest.approx(0.5)
    assert np.max(np.abs(res.u[:, 1])) == pytest.approx(1.0)
    assert np.mean(np.isclose(np.abs(res.u[:, 0]), 0.5)) > 0.9


def test_generic_system_double_integrator():
    """Any bang-bang system through the numpy path: rest to rest, tf = 2 sqrt(d / u)."""
    res = seed(sto.RestToRest(d=1.0, u_max=1.0), N=40, method="fast")
    assert res.converged and res.terminal_residual < 1e-8
    assert res.tf == pytest.approx(2.0, abs=1e-3)
    (cross,) = res.zero_crossings()
    assert cross == pytest.approx([1.0], abs=0.05)
    g = res.guess()
    assert g.switches == [cross] and list(g.signs0) == [1] and g.free0 is None


# -- exact first derivatives -----------------------------------------------------------------
@pytest.mark.parametrize("name", ["D=1.4", "135/-360"])
def test_influence_functions_are_the_exact_gradient(name):
    problem = STO_ANSWERS[name][0]
    d = sd._Discrete(problem, 12, 100.0)
    rng = np.random.default_rng(3)
    z = d.pack(rng.uniform(-1.0, 1.0, (12, 2)), 2.3, [0.3] * problem.k1)
    ev = d.evaluate(z)
    eps = 1e-6
    for i in range(d.nz):
        e = np.zeros(d.nz)
        e[i] = eps
        a, b = d.evaluate(z + e, jac=False), d.evaluate(z - e, jac=False)
        np.testing.assert_allclose((a.psi - b.psi) / (2 * eps), ev.G[:, i], atol=1e-7)
        assert (a.J - b.J) / (2 * eps) == pytest.approx(ev.gJ[i], abs=1e-6)


def test_compiled_and_generic_paths_agree():
    problem = STO_ANSWERS["D=1.4"][0]
    d = sd._Discrete(problem, 10, 100.0)
    V = np.random.default_rng(5).uniform(-1.0, 1.0, (10, 2))
    x0, _ = problem.initial_state(np.array([0.4]))
    (fast, _), slow = d.forward(V, 2.0, [0.4], True), sd._generic_forward(ARM, x0, V, 2.0, True)
    for a, b in zip(fast, slow, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-13)


# -- zero crossings and the guess ------------------------------------------------------------
def _result(u, tf=2.0, free0=(0.0,), problem=None):
    n = len(u)
    return SeedResult(
        problem=problem or STO_ANSWERS["D=1.4"][0],
        t=np.linspace(0.0, tf, n + 1),
        u=np.asarray(u, float),
        x=np.zeros((n + 1, 4)),
        tf=tf,
        free0=np.asarray(free0, float),
        J=tf,
        terminal_residual=0.0,
        iterations=0,
        seconds=0.0,
        converged=True,
        message="",
        method="fcnopt",
        B=100.0,
    )


def test_zero_crossings_interpolate_between_midpoints():
    # intervals of 0.5 (midpoints 0.25, 0.75, 1.25, 1.75)
    u = [[-1.0, 1.0], [-1.0, 0.5], [0.0, -1.0], [1.0, -1.0]]
    res = _result(u, free0=(2 * math.pi + 0.1,))
    ts, te = res.zero_crossings()
    assert ts == pytest.approx([1.25])  # the exact zero is skipped: from 0.75 to 1.75
    assert te == pytest.approx([0.75 + 0.5 * 0.5 / 1.5])
    g = res.guess()
    assert (g.ts, g.te, g.tf, g.us0, g.ue0) == (ts, te, 2.0, -1, 1)
    assert g.theta_e0 == pytest.approx(0.1)  # wrapped by 2 pi (an exact symmetry)


def test_guess_without_free_state():
    problem = STO_ANSWERS["135/-360"][0]
    g = _result([[1.0, -1.0], [-1.0, -1.0]], free0=(), problem=problem).guess()
    assert g.theta_e0 is None and (g.us0, g.ue0) == (1, -1) and g.ts == [1.0] and g.te == []


# -- input checks -------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs",
    [
        {"method": "newton"},
        {"N": 2},
        {"B": -1.0},
        {"tf0": 0.0},
        {"free0": [0.1, 0.2]},
        {"u0": np.zeros((5, 2))},
        {"schedule": []},
    ],
)
def test_bad_input(kwargs):
    with pytest.raises(sto.InputError):
        seed(STO_ANSWERS["D=1.4"][0], **kwargs)


def test_default_start():
    u0 = sd.default_u0(10, 2)
    assert np.all(u0[:5, 0] < 0) and np.all(u0[:5, 1] > 0) and np.max(np.abs(u0)) < 1e-3
    assert sd.continuation(100.0) == pytest.approx([1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0])
    assert sd.default_tf0(STO_ANSWERS["D=1.4"][0]) < 2.1589  # an under-estimate on purpose


def test_lowfreq_start_finds_the_winding_maneuver_at_2_7():
    """Fig. 8: the shortest symmetric trajectory, D = 2.7, tf = 3.09 (the default start
    ends in the slower local minimum with a singular-like shoulder arc, tf = 3.150). The
    generic first cosine mode (u_s from -1, u_e from +1) at 1.5 tf0 reaches it."""
    problem = sto.GivenDistance(ARM, 2.7)
    u0 = sd.lowfreq_u0(100, (1, 1), (-1, 1)) * ARM.bounds
    res = seed(problem, u0=u0, tf0=1.5 * sd.default_tf0(problem))
    assert [len(c) for c in res.zero_crossings()] == [3, 1]
    assert res.x[-1, 2] - res.x[0, 2] == pytest.approx(2 * math.pi, abs=1.0)  # elbow winds
    sol = sto.solve(problem, res.guess())
    assert sol.converged and sol.tf == pytest.approx(3.09, abs=5e-3)
