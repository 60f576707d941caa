"""The step loops written by sto.core.lanes (two points per evaluation, in the lanes of a
vector) give the bytes of CasADi's virtual machine: on the RK4-step derivatives of the
arm and of the F-8, on every operation the lanes support, for odd and even step counts;
a function with another operation keeps CasADi's code."""

from __future__ import annotations

import numpy as np
import pytest

import sto
from sto.core import codegen, lanes
from sto.examples.library import LIBRARY

ca = pytest.importorskip("casadi")


def _loop(fn, n, m, tmp_path, monkeypatch):
    """``fn``'s compiled loop {name}_many (a fresh cache), or skip without a compiler."""
    monkeypatch.setenv("STO_CACHE", str(tmp_path))
    libs = codegen._compile_libraries([fn], n, m, "-O2")
    if libs is None:
        pytest.skip("no C compiler")
    return codegen._bind_steps(libs[0][1], fn.name())


def _both(fn, loop, X, U, H, L):
    """(compiled, virtual machine) results of ``fn`` at the M points (X, U, H, L)."""
    from sto.core.kernels.loader import address

    M, nout = len(H), fn.size1_out(0)
    X, U, H, L = (np.ascontiguousarray(a, dtype=float) for a in (X, U, H, L))
    out = np.full((M, nout), np.nan)
    assert loop(M, address(X), address(U), address(H), address(L), address(out)) == 0
    args = (X.T, U.T, H[None, :], L.T)[: fn.n_in()]
    return out, np.asarray(fn.map(M)(*args)).T


@pytest.mark.parametrize("name", ["arm", "f8_aircraft"])
@pytest.mark.parametrize("k", [0, 1])
def test_step_derivatives_in_lanes_are_the_virtual_machine_s(name, k, tmp_path, monkeypatch):
    system = sto.TwoLinkArm() if name == "arm" else LIBRARY[name].build().system
    fn = codegen._step_expressions(system)[k]
    assert lanes.pair_source(fn, system.n, system.m) is not None
    loop = _loop(fn, system.n, system.m, tmp_path, monkeypatch)
    rng = np.random.default_rng(11)
    for M in (1, 2, 7, 40):
        X, L = rng.normal(size=(M, system.n)), rng.normal(size=(M, system.n))
        U = rng.choice([-1.0, 1.0], size=(M, system.m)) * system.bounds
        H = rng.uniform(0.001, 0.05, M)
        got, vm = _both(fn, loop, X, U, H, L)
        assert got.tobytes() == vm.tobytes()


def test_every_operation_of_the_lanes_is_the_virtual_machine_s(tmp_path, monkeypatch):
    x, u, h, lam = ca.SX.sym("x", 3), ca.SX.sym("u", 1), ca.SX.sym("h"), ca.SX.sym("lam", 3)
    a, b, c = x[0], x[1], x[2]
    t = ca.tanh(a)  # in (-1, 1): the domain of asin and acos
    e = [a + b, a - b, a * b, a / b, -a, a**2, 2 * a, 1 / b, ca.sin(a), ca.cos(b), ca.tan(c)]
    e += [ca.exp(a), ca.log(ca.fabs(b)), ca.sqrt(ca.fabs(c)), ca.atan(a), ca.asin(t)]
    e += [ca.acos(t), ca.sinh(b), ca.cosh(c), ca.fabs(a) ** b, a**2.5, ca.atan2(a, b)]
    e += [h * u[0] * lam[1], ca.SX(-0.0) * a, ca.SX(1e-300) * b]
    fn = ca.Function("sto_lanes_ops", [x, u, h, lam], [ca.vertcat(*e)])
    loop = _loop(fn, 3, 1, tmp_path, monkeypatch)
    rng = np.random.default_rng(12)
    M = 9
    X = rng.normal(scale=2.0, size=(M, 3))
    X[0] = [0.0, -0.0, 1e-310]  # signed zeros, a subnormal, a division by zero
    got, vm = _both(fn, loop, X, rng.normal(size=(M, 1)), rng.normal(size=M), X)
    assert got.tobytes() == vm.tobytes()


def test_another_operation_keeps_casadi_s_code(tmp_path, monkeypatch):
    x, u, h = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("h")
    fn = ca.Function("sto_step_w", [x, u, h], [ca.vertcat(ca.fmin(x[0], x[1]), h * u)])
    assert lanes.pair_source(fn, 2, 1) is None
    loop = _loop(fn, 2, 1, tmp_path, monkeypatch)
    X = np.array([[1.0, 2.0], [3.0, -1.0], [0.5, 0.5]])
    got, vm = _both(fn, loop, X, np.ones((3, 1)), np.full(3, 0.1), X)
    assert got.tobytes() == vm.tobytes()


def test_the_lanes_are_in_the_index_key(monkeypatch):
    system = sto.TwoLinkArm()
    key = codegen._Steps.index_key(system)
    monkeypatch.setattr(codegen, "LANES", False)
    assert codegen._Steps.index_key(system) not in (None, key)


def test_a_long_function_compiled_with_optimisation_keeps_casadi_s_code(monkeypatch):
    """Above LANES_MAX_LINES the lanes are written only for -O0 (gcc's register
    allocation on long functions of vectors: the UR5's step Hessian at -O2)."""
    sources = []
    monkeypatch.setattr(codegen, "LANES_MAX_LINES", 10)
    monkeypatch.setattr(codegen, "cached_library", lambda src, prefix, flags: sources.append(src))
    system = LIBRARY["rayleigh"].build().system
    fw = codegen._step_expressions(system)[0]
    codegen._compile_libraries([fw], system.n, system.m, "-O2")
    codegen._compile_libraries([fw], system.n, system.m, {"sto_step_w": "-O0"})
    assert ["sto_v2" in src for src in sources] == [False, True]
