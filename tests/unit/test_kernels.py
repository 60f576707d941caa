"""The C kernels and their numba twins give the same numbers, bit for bit.

:mod:`sto.core.kernels` runs the loops of a solve as C (``core.c``, the arm's ``arm.c``)
where a compiler works and as numba otherwise; a solve's record must not depend on which.
Each kernel is compared on random inputs (ties, clipped and NaN switch times, near-zero
switching functions) and on the trajectories of printed cases, by the bytes of every
result (NaN and the sign of zero included); the Seed's kernels (Eqs 31-32) also by whole
Seeds of printed cases.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from sto.arm import seed as arm_seed
from sto.arm.kernels import arm_c, arm_numba
from sto.arm.kernels import seed_c as arm_seed_c
from sto.arm.kernels import seed_numba as arm_seed_numba
from sto.arm.model import TwoLinkArm
from sto.arm.problems import FixedEndpoints, GivenDistance
from sto.core import seed as core_seed
from sto.core.kernels import core_c, core_numba, seed_c, seed_numba
from sto.core.simulate import Structure, grid_count, schedule
from sto.core.system import BangBangSystem

pytestmark = pytest.mark.skipif(
    not (core_c.available() and arm_c.available()), reason="no C compiler (or STO_KERNELS=numba)"
)

# printed cases as (problem, structure, z): Fig. 5 (D = 1.4), a three-switch D = 3.9 and
# the fixed end points of Fig. 3
CASES = [
    (
        GivenDistance(TwoLinkArm(), 1.4),
        Structure((-1, 1), (1, 1), 1),
        [1.0794293081185578, 0.5629689731911354, 0.15965572686747417, 2.1588586155046747],
    ),
    (
        GivenDistance(TwoLinkArm(), 3.9),
        Structure((-1, 1), (3, 1), 1),
        [1.13, 1.44, 1.77, 1.46, 0.1, 2.91],
    ),
    (
        FixedEndpoints(TwoLinkArm(0.5, 1.0, 0.7), (0.0, 0.0), (np.radians(135), -2 * np.pi)),
        Structure((1, -1), (3, 1), 0),
        [0.4, 1.5, 2.6, 1.5, 3.0],
    ),
]


def same(a, b) -> bool:
    """The same results: equal structure, dtypes, shapes and bytes."""
    if isinstance(a, tuple):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return type(a) is type(b) and np.asarray(a).tobytes() == np.asarray(b).tobytes()


def both(name, module_c, module_numba, *args):
    out_c = getattr(module_c, name)(*args)
    out_nb = getattr(module_numba, name)(*args)
    assert same(out_c, out_nb), name
    return out_c


# -- sto.core ------------------------------------------------------------------------------
def test_schedule_kernel_random():
    rng = np.random.default_rng(0)
    for _ in range(300):
        nsw, m = int(rng.integers(0, 7)), int(rng.integers(1, 4))
        tf = float(rng.uniform(0.5, 3.0))
        zs = rng.uniform(-0.5, tf + 0.5, nsw)
        if nsw > 1 and rng.random() < 0.3:
            zs[1] = zs[0]  # simultaneous switches: the control decides
        if nsw and rng.random() < 0.2:
            zs[0] = -0.0
        ev_c = np.sort(rng.integers(0, m, nsw)).astype(np.int64)
        signs0 = rng.choice([-1.0, 1.0], m)
        both("schedule_kernel", core_c, core_numba, zs, tf, ev_c, signs0)
    zs = np.array([0.3, np.nan])
    ev_c = np.array([0, 1], np.int64)
    out = both("schedule_kernel", core_c, core_numba, zs, 1.0, ev_c, np.ones(2))
    assert out[3].shape == (0,)
    both("schedule_kernel", core_c, core_numba, zs[:1], np.nan, ev_c[:1], np.ones(2))


def test_switching_kernel_random():
    rng = np.random.default_rng(1)
    for _ in range(100):
        M, m = int(rng.integers(5, 60)), int(rng.integers(1, 3))
        T = np.sort(rng.uniform(0, 2, M))
        Hu = rng.normal(size=(M, m))
        Hu[rng.random((M, m)) < 0.4] *= 1e-4  # near-zero runs: singular candidates
        if rng.random() < 0.2:
            Hu[int(rng.integers(M)), 0] = np.nan
        signs = rng.choice([-1.0, 1.0], (M, m))
        scale = np.array([max(np.nanmax(np.abs(Hu[:, i])), 1e-300) for i in range(m)])
        nsw = int(rng.integers(0, 4))
        sw_t, sw_c = rng.uniform(0, 2, nsw), rng.integers(0, m, nsw).astype(np.int64)
        cand_c, *rest_c = core_c.switching_kernel(
            T, Hu, signs, scale, sw_t, sw_c, 2.0, 0.04, 2e-2, 0.05
        )
        cand_nb, *rest_nb = core_numba.switching_kernel(
            T, Hu, signs, scale, sw_t, sw_c, 2.0, 0.04, 2e-2, 0.05
        )
        nc = rest_c[0]
        assert same(tuple(rest_c), tuple(rest_nb)) and same(cand_c[:nc], cand_nb[:nc])


def test_step_recursions_random():
    rng = np.random.default_rng(2)
    for _ in range(50):
        M, n, nz = int(rng.integers(0, 40)), int(rng.integers(1, 6)), int(rng.integers(1, 8))
        D0, Sw, dh = (
            rng.normal(size=(n, nz)),
            rng.normal(size=(M, n + 1, n)),
            rng.normal(size=(M, nz)),
        )
        both("forward_w", core_c, core_numba, D0, Sw, dh)
        both("backward_w", core_c, core_numba, rng.normal(size=n), Sw)


@pytest.mark.parametrize("case", range(len(CASES)))
def test_core_kernels_on_printed_cases(case):
    problem, st, z = CASES[case]
    z = np.asarray(z, float)
    arm = problem.system
    sched = schedule(st, z)
    _, p0, tf = st.split(z)
    x0, _ = problem.initial_state(p0)
    U = sched.signs * arm.bounds
    T, X, arc = arm_c._nodes_arcs(x0, sched.times, U, tf / grid_count(tf), arm.mu)
    K = sched.n_arcs
    dtimes = np.full(K + 1, -1, dtype=np.int64)
    dtimes[K] = st.nz - 1
    dtimes[1:K] = sched.event_z
    dh = both("node_derivatives_kernel", core_c, core_numba, dtimes, sched.times, T, arc, tf, st.nz)
    assert np.count_nonzero(dh)
    from sto.core.codegen import _steps

    steps = _steps(arm)
    a = arc[1:]
    Sw = steps.jacobians(X[:-1].copy(), U[a].copy(), np.diff(T))
    D0 = np.zeros((arm.n, st.nz))
    D0[2, st.n_switch : st.n_switch + st.k1] = 1.0
    both("forward_w", core_c, core_numba, D0, Sw, dh)
    both("backward_w", core_c, core_numba, np.arange(1.0, 5.0), Sw)


# -- the arm -------------------------------------------------------------------------------
def random_states(rng, M):
    X = rng.normal(scale=[2.0, 2.0, 3.0, 3.0], size=(M, 4))
    U = rng.choice([-1.0, 1.0], (M, 2)) * rng.uniform(0.1, 3.0, (M, 2))
    return X, U


def test_arm_formulas_random():
    rng = np.random.default_rng(4)
    X, U = random_states(rng, 500)
    for mu in (0.0, 1.0, 0.37, 12.5):
        both("_rhs_many", arm_c, arm_numba, X, U, mu)
        both("_fu_many", arm_c, arm_numba, X, mu)
        for x, u in zip(X[:50], U[:50], strict=True):
            both("rhs_kernel", arm_c, arm_numba, x, u[0], u[1], mu)
            both("jac_kernel", arm_c, arm_numba, x, u[0], u[1], mu)
            both("fu_kernel", arm_c, arm_numba, x, mu)


def test_arm_arcs_random():
    rng = np.random.default_rng(5)
    for _ in range(40):
        K = int(rng.integers(1, 6))
        tf = float(rng.uniform(0.5, 3.0))
        times = np.concatenate(([0.0], np.sort(rng.uniform(0, tf, K - 1)), [tf]))
        if K > 2 and rng.random() < 0.3:
            times[2] = times[1]  # an empty arc
        hgrid = tf / grid_count(tf)
        if K > 1 and rng.random() < 0.3:
            times[1] = hgrid * 3 * (1 + 1e-12)  # a switch on a grid node to rounding
        U = rng.choice([-1.0, 1.0], (K, 2)) * rng.uniform(0.5, 2.0, 2)
        x0 = rng.normal(size=4)
        mu = float(rng.uniform(0, 3))
        both("_flow_arcs", arm_c, arm_numba, x0, times, U, hgrid, mu, True)
        both("_flow_arcs", arm_c, arm_numba, x0, times, U, hgrid, mu, False)
        nodes = both("_nodes_arcs", arm_c, arm_numba, x0, times, U, hgrid, mu)
        both_nodes_states(nodes, x0, times, U, hgrid, mu)
        both("_costate_arcs", arm_c, arm_numba, x0, rng.normal(size=4), times, U, hgrid, mu)
        fused_flow_jumps(x0, times, U, hgrid, mu)


def fused_flow_jumps(x0, times, U, hgrid, mu):
    """_flow_jumps (C, one call): the numbers of _flow_arcs, _rhs_many and rhs_kernel
    composed as BangBangSystem.flow_jumps does, in numba."""
    K = len(times) - 1
    X, PHI = arm_numba._flow_arcs(x0, times, U, hgrid, mu, True)
    dF = arm_numba._rhs_many(X[1:K], U[: K - 1], mu) - arm_numba._rhs_many(X[1:K], U[1:K], mu)
    f_tf = arm_numba.rhs_kernel(X[-1], U[-1, 0], U[-1, 1], mu)
    assert same(tuple(arm_c._flow_jumps(x0, times, U, hgrid, mu)), (X, PHI, dF, f_tf))


def both_nodes_states(nodes, x0, times, U, hgrid, mu):
    """_nodes_states_arcs: the nodes of _nodes_arcs and the boundary states of _flow_arcs
    without transition matrices, the same bytes, in C and numba."""
    out = both("_nodes_states_arcs", arm_c, arm_numba, x0, times, U, hgrid, mu)
    assert same(out[:3], nodes)
    assert same(out[3], arm_c._flow_arcs(x0, times, U, hgrid, mu, False)[0])


@pytest.mark.parametrize("case", range(len(CASES)))
def test_arm_arcs_on_printed_cases(case):
    problem, st, z = CASES[case]
    z = np.asarray(z, float)
    arm = problem.system
    sched = schedule(st, z)
    _, p0, tf = st.split(z)
    x0, _ = problem.initial_state(p0)
    U = sched.signs * arm.bounds
    hgrid = tf / grid_count(tf)
    X, _ = both("_flow_arcs", arm_c, arm_numba, x0, sched.times, U, hgrid, arm.mu, True)
    both("_flow_arcs", arm_c, arm_numba, x0, sched.times, U, hgrid, arm.mu, False)
    T, XN, arc = both("_nodes_arcs", arm_c, arm_numba, x0, sched.times, U, hgrid, arm.mu)
    both_nodes_states((T, XN, arc), x0, sched.times, U, hgrid, arm.mu)
    lamf = np.array([0.3, -1.2, 0.8, 0.1])
    both("_costate_arcs", arm_c, arm_numba, X[-1], lamf, sched.times, U, hgrid, arm.mu)
    both("_rhs_many", arm_c, arm_numba, XN, U[arc], arm.mu)
    both("_fu_many", arm_c, arm_numba, XN, arm.mu)
    fused_flow_jumps(x0, sched.times, U, hgrid, arm.mu)
    composed = BangBangSystem.flow_jumps(arm, x0, sched.times, U, hgrid)
    assert same(tuple(arm.flow_jumps(x0, sched.times, U, hgrid)), tuple(composed))


# -- the Seed (Eqs 31-32) ---------------------------------------------------------------
def test_the_seed_kernels_are_c_where_the_solver_s_are():
    """arm.c + seed.c compile together (seed.c calls arm.c's formulas), and scipy's
    dgelsd is found: no silent fallback to numba."""
    assert seed_c.available() and arm_seed_c.available()


def nan_canonical(arrays):
    """The arrays with every NaN replaced by numpy's own (sign and payload dropped). On a
    coarse grid (N ~ 10, tf ~ 4) the RK4 state can overflow into NaN, and gcc at -O3 may
    commute the operands of an addition of two NaNs, which picks the other one's sign;
    where a NaN is, and every other byte, must still agree."""
    return tuple(np.where(np.isnan(a), np.nan, a) for a in arrays)


def test_seed_step_map_and_influence_random():
    test_the_seed_kernels_are_c_where_the_solver_s_are()
    rng = np.random.default_rng(6)
    for _ in range(40):
        N = int(rng.integers(1, 30))
        x0 = rng.normal(scale=[1.0, 1.0, 3.0, 3.0])
        V = rng.uniform(-1.0, 1.0, (N, 2))
        tf, mu = float(rng.uniform(0.5, 4.0)), float(rng.uniform(0.0, 3.0))
        bs, be = rng.uniform(0.3, 2.0, 2)
        for jac in (True, False):
            out_c = arm_seed_c._arm_forward(x0, V, tf, mu, bs, be, jac)
            out_nb = arm_seed_numba._arm_forward(x0, V, tf, mu, bs, be, jac)
            assert same(nan_canonical(out_c), nan_canonical(out_nb))
        n, m, q = int(rng.integers(1, 6)), int(rng.integers(1, 4)), int(rng.integers(1, 5))
        A, Bv, C = rng.normal(size=(N, n, n)), rng.normal(size=(N, n, m)), rng.normal(size=(N, n))
        both("_influence", seed_c, seed_numba, A, Bv, C, rng.normal(size=(n, q)))
        Vm = rng.uniform(-1.2, 1.2, (N, m))
        both("_penalty", seed_c, seed_numba, Vm, tf, 1.0 / N, float(rng.choice([0.0, 1e-3, 100.0])))


def test_seed_qp_random():
    test_the_seed_kernels_are_c_where_the_solver_s_are()
    rng = np.random.default_rng(7)
    for trial in range(300):
        nz, q = int(rng.integers(1, 40)), int(rng.integers(0, 5))
        G, psi = rng.normal(size=(q, nz)), rng.normal(scale=10.0 ** rng.uniform(-12, 0), size=q)
        g, winv = rng.normal(size=nz), rng.uniform(0.01, 1.0, nz)
        dlo, dhi = -rng.uniform(0.0, 0.2, nz), rng.uniform(0.0, 0.2, nz)
        dlo[rng.random(nz) < 0.2], dhi[rng.random(nz) < 0.2] = -np.inf, np.inf
        if trial % 50 == 49 and q:
            G[0] *= 1e200  # an inf reaches the least squares: both raise
        lam = float(rng.choice([0.0, 1e-12, 1e-3]))
        mu0 = rng.normal(size=q) if rng.random() < 0.5 else np.zeros(q)
        results = []
        for module in (seed_c, seed_numba):
            try:
                results.append(module._qp_dual(G, psi, g, winv, dlo, dhi, mu0.copy(), lam))
            except np.linalg.LinAlgError as exc:
                results.append(str(exc))
        assert (
            same(results[0], results[1])
            if not isinstance(results[0], str)
            else (results[0] == results[1])
        )
        step = rng.normal(size=nz) * 10.0 ** rng.uniform(-3, 1)
        nv = int(rng.integers(0, nz))
        for radius in (1.0, 2.5):
            both("_trust_factor", seed_c, seed_numba, step, 1.7, nv, radius, 0.1, 0.05, 0.25)


SEED_CASES = [  # Fig. 5 (D = 1.4), Fig. 11 (mu = 2, D = 3.8), the fixed end points of Fig. 3a
    GivenDistance(TwoLinkArm(), 1.4),
    GivenDistance(TwoLinkArm(2.0), 3.8),
    FixedEndpoints(TwoLinkArm(), (0.0, 0.0), (np.radians(135), 0.0)),
]


@pytest.mark.parametrize("case", range(len(SEED_CASES)))
def test_seeds_of_printed_cases(case, monkeypatch):
    """A whole Seed, C against numba: the same controls, states, tf and iterations."""
    test_the_seed_kernels_are_c_where_the_solver_s_are()
    problem = SEED_CASES[case]
    r_c = arm_seed.seed(problem, maxiter=300)
    monkeypatch.setattr(core_seed, "seed_kernels", lambda: seed_numba)
    monkeypatch.setattr(arm_seed, "seed_kernels", lambda: arm_seed_numba)
    r_nb = arm_seed.seed(problem, maxiter=300)
    for name in ("t", "u", "x", "free0"):
        assert same(getattr(r_c, name), getattr(r_nb, name)), name
    assert (r_c.tf, r_c.J, r_c.iterations, r_c.stages) == (
        r_nb.tf,
        r_nb.J,
        r_nb.iterations,
        r_nb.stages,
    )


@pytest.mark.parametrize(
    "env", [{"STO_KERNELS": "numba"}, {"CC": "/bin/false"}], ids=["asked", "no_compiler"]
)
def test_numba_twins_run_where_asked_or_without_a_compiler(env, tmp_path):
    code = (
        "import sto.arm.kernels as a, sto.core.kernels as c\n"
        "print(c.core().__name__, a.arm().__name__)\n"
        "print(c.seed_kernels().__name__, a.seed_kernels().__name__)\n"
    )
    env = dict(os.environ, STO_CACHE=str(tmp_path), **env)
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert out.stdout.split() == [
        "sto.core.kernels.core_numba",
        "sto.arm.kernels.arm_numba",
        "sto.core.kernels.seed_numba",
        "sto.arm.kernels.seed_numba",
    ]


def test_a_seed_imports_no_numba(tmp_path):
    """The C kernels of the Seed spare a process numba's start-up (issue 34)."""
    code = (
        "import sys\n"
        "from sto.arm.model import TwoLinkArm\n"
        "from sto.arm.problems import GivenDistance\n"
        "from sto.arm.seed import seed\n"
        "seed(GivenDistance(TwoLinkArm(), 1.4), N=20, maxiter=30)\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] == 'numba'))\n"
        "import scipy.linalg\n"  # scipy's LAPACK, loaded from its file, imports as usual
        "print(hasattr(scipy.linalg, 'cython_lapack'))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "STO_KERNELS"}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert out.stdout.split() == ["[]", "True"]


# -- a symbolic system: the arcs of arcs.c against the numba node walk ---------------------
def symbolic_systems():
    import casadi as ca

    from sto.core.symbolic import SymbolicSystem

    yield SymbolicSystem(
        lambda x, u: [x[1], -x[0] + x[1] * (1.4 - 0.14 * x[1] ** 2) + 4.0 * u[0]],
        ("x1", "x2"),
        ("u",),
        [1.0],
    )  # Rayleigh
    yield SymbolicSystem(
        lambda x, u: [x[1], -ca.sin(x[0]) - 0.1 * x[1] * x[2] + u[0], ca.cos(x[0]) * u[1] - x[2]],
        ("a", "b", "c"),
        ("u1", "u2"),
        [1.0, 0.5],
    )


def symbolic_arcs(ker, reference, x0, lamf, times, U, hgrid):
    ker.reference, before = reference, ker.reference
    try:
        return (
            ker.flow(x0, times, U, hgrid),
            ker.states(x0, times, U, hgrid),
            ker.nodes(x0, times, U, hgrid),
            ker.costate(x0, lamf, times, U, hgrid),
        )
    finally:
        ker.reference = before


@pytest.mark.parametrize("system", range(2))
def test_symbolic_arcs_random(system):
    sy = list(symbolic_systems())[system]
    ker = sy.kernels()
    if ker is None:
        pytest.skip("no C compiler")
    rng = np.random.default_rng(6)
    for trial in range(60):
        K = int(rng.integers(1, 7))
        tf = float(rng.uniform(0.5, 3.0)) if trial else 0.0  # tf = 0: no steps at all
        times = np.concatenate(([0.0], np.sort(rng.uniform(0, tf, K - 1)), [tf]))
        if K > 2 and rng.random() < 0.3:
            times[2] = times[1]  # an empty arc
        hgrid = tf / grid_count(tf) if tf else 0.0
        if K > 1 and rng.random() < 0.3:
            times[1] = hgrid * 3 * (1 + 1e-12)  # a switch on a grid node to rounding
        if trial == 1:
            hgrid = tf / 600  # more steps than the node buffers first hold
        U = rng.choice([-1.0, 1.0], (K, sy.m)) * sy.bounds
        x0, lamf = rng.normal(size=sy.n), rng.normal(size=sy.n)
        c = symbolic_arcs(ker, False, x0, lamf, times, U, hgrid)
        r = symbolic_arcs(ker, True, x0, lamf, times, U, hgrid)
        assert same(c, r), trial
