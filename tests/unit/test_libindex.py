"""The second derivatives' libraries found without CasADi (sto.core.libindex).

A warm solve loads the compiled RK4-step derivatives and the terminal Hessian by an index
key of the model (class, ``rhs_symbolic_key`` / ``symbolic_key``, shapes, CasADi's
version, sto's source), so CasADi is not imported; the libraries it finds are the ones
CasADi's code would name, and the compiled terminal Hessian gives the numbers of CasADi's
virtual machine bit for bit.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import sto
from sto.arm.problems import FixedEndpoints, GivenDistance
from sto.core import codegen as so
from sto.core import libindex
from sto.examples.double_integrator import RestToRest


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("STO_CACHE", str(tmp_path))
    monkeypatch.setattr(so, "_STEPS", {})
    monkeypatch.setattr(so, "_terminal_compiles", [0])
    return tmp_path


def test_index_keys_name_the_model():
    arm = sto.TwoLinkArm
    k = libindex.index_key("steps", arm, 1.0, 4, 2, "-O2", False)
    assert k == libindex.index_key("steps", arm, 1.0, 4, 2, "-O2", False)
    assert k != libindex.index_key("steps", arm, 2.0, 4, 2, "-O2", False)  # mu
    assert k != libindex.index_key("steps", arm, 1.0, 4, 2, "-O1", False)  # flags
    assert k != libindex.index_key("terminal", arm, 1.0, 4, 2, "-O2", False)
    assert k != libindex.index_key("steps", GivenDistance, 1.0, 4, 2, "-O2", False)
    assert libindex.index_key("steps", arm, None, 4, 2) is None  # no key: not indexed
    typed = type("Typed", (), {"__module__": "__no_such_module__"})  # no file: not indexed
    assert libindex.index_key("steps", typed, 1.0, 4, 2) is None
    outside = type("Outside", (), {"__module__": "pytest"})  # outside sto: not indexed
    assert libindex.index_key("steps", outside, 1.0, 4, 2) is None


def test_the_index_names_a_changed_package_anew(monkeypatch):
    """sto's source is part of the key: an edited generator or model is a new key."""
    k = libindex.index_key("steps", sto.TwoLinkArm, 1.0, 4, 2)
    monkeypatch.setattr(libindex, "_package_hash", lambda: "another source")
    assert libindex.index_key("steps", sto.TwoLinkArm, 1.0, 4, 2) != k


def test_steps_load_from_the_index_with_the_same_numbers(cache):
    system = sto.TwoLinkArm(0.7)
    built = so._Steps.load(system)  # built through CasADi, indexed
    if built.compiled is None:
        pytest.skip("no C compiler")
    assert libindex.lookup(so._Steps.index_key(system)) is not None
    loaded = so._Steps.load(system)
    assert "fw" not in loaded.__dict__  # no CasADi function built
    rng = np.random.default_rng(0)
    M = 9
    X, U = rng.normal(size=(M, 4)), rng.choice([-1.0, 1.0], (M, 2))
    H, L = rng.uniform(0.001, 0.02, M), rng.normal(size=(M, 4))
    assert built.jacobians(X, U, H).tobytes() == loaded.jacobians(X, U, H).tobytes()
    assert built.hessians(X, U, H, L).tobytes() == loaded.hessians(X, U, H, L).tobytes()
    # a library gone from the cache: the entry is not used, the steps are built again
    for lib in cache.glob("sto_steps_*.so"):
        lib.unlink()
    assert libindex.lookup(so._Steps.index_key(system)) is None
    assert so._Steps.load(system).compiled is not None


@pytest.mark.parametrize(
    "problem",
    [
        GivenDistance(sto.TwoLinkArm(), 1.4),
        FixedEndpoints(sto.TwoLinkArm(), (0.0, 0.0), (2.356, -6.283)),
        RestToRest(1.5),
    ],
    ids=["given_distance", "fixed_endpoints", "double_integrator"],
)
def test_compiled_terminal_hessian_is_casadis_bit_for_bit(cache, problem):
    vm, _ = so._build_terminal(problem)
    entry = so._compile_terminal(vm.fn)
    if entry is None:
        pytest.skip("no C compiler")
    compiled = so._CompiledTerminal(entry, problem)
    rng = np.random.default_rng(1)
    n, k1, q = problem.system.n, problem.k1, problem.q
    for _ in range(50):
        args = [rng.normal(size=s) for s in (n, k1, q, n)]
        for w, g in zip(vm(*args), compiled(*args), strict=True):
            assert w.shape == g.shape and w.tobytes() == g.tobytes()


def test_terminal_functions_come_from_the_index(cache):
    """The first terminal function of a process is compiled and indexed; a process that
    needs it again loads it (its check function built only when called)."""
    problem = GivenDistance(sto.TwoLinkArm(), 2.25)
    term, check = so._indexed_terminal(problem, problem.symbolic_key())
    if not isinstance(term, so._CompiledTerminal):
        pytest.skip("no C compiler")
    again, lazy = so._indexed_terminal(problem, problem.symbolic_key())
    assert isinstance(again, so._CompiledTerminal) and isinstance(lazy, so._LazyCheck)
    args = [np.arange(4.0), np.ones(1), np.ones(3), np.ones(4)]
    assert all(a.tobytes() == b.tobytes() for a, b in zip(term(*args), again(*args), strict=True))
    assert all(
        np.array_equal(np.asarray(a), np.asarray(b))
        for a, b in zip(check(args[0], args[1]), lazy(args[0], args[1]), strict=True)
    )
    # the process's compile is spent: another key stays on CasADi's virtual machine
    other = GivenDistance(sto.TwoLinkArm(), 2.5)
    assert isinstance(so._indexed_terminal(other, other.symbolic_key())[0], so._Buffered)


def test_a_warm_solve_imports_neither_numba_scipy_nor_casadi():
    """A solve from a guess whose libraries are cached runs C kernels and indexed
    CasADi libraries: numba, scipy (which numba imports) and CasADi stay out."""
    code = (
        "import sys, sto\n"
        "problem = sto.GivenDistance(sto.TwoLinkArm(), 1.4)\n"
        "guess = sto.Guess(ts=[1.08], te=[0.56], tf=2.16, theta_e0=0.16, us0=-1, ue0=1)\n"
        "assert sto.solve(problem, guess).status == 'strict local minimum'\n"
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
