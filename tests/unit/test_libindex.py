"""The second derivatives' libraries found without CasADi (sto.core.libindex).

A warm solve loads the compiled RK4-step derivatives and the terminal Hessian by an index
key of the model (class, ``rhs_symbolic_key`` / ``symbolic_key``, shapes, CasADi's
version, the source that writes the code), so CasADi is not imported; the libraries it
finds are the ones CasADi's code would name, and the compiled terminal Hessian gives the
numbers of CasADi's virtual machine bit for bit.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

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


def test_the_key_hashes_the_model_and_the_generators_with_their_imports():
    """The source in the key is the model's module, the generators and what they import
    (at any depth, lazy imports too), not the rest of the package."""
    found = libindex._sources(("sto.arm.model", *libindex.GENERATORS))
    files = {Path(f).relative_to(libindex.ROOT).as_posix() for f in found}
    # the model, its symbolic expressions (imported by the model), the generators, the
    # compiler flags (sto.core.ccache, imported by the generator)
    assert {"arm/model.py", "arm/symbolic.py", "core/codegen.py"} <= files
    assert {"core/symbolic/kernels.py", "core/ccache.py"} <= files
    # the search, the command line and the figures write no generated code
    assert not files & {"core/optimize.py", "core/search.py", "cli/app.py", "paper/figures.py"}


@pytest.mark.parametrize(("edited", "new_key"), [("arm/symbolic.py", True), ("cli/app.py", False)])
def test_an_edit_of_the_generating_code_is_a_new_key(copied_package, edited, new_key):
    """In a copy of the package: editing a file the generated code depends on changes the
    key; editing one it does not keeps it (the libraries stay found after the edit)."""

    def key():
        libindex._sources.cache_clear()
        libindex._sources_hash.cache_clear()
        return libindex._sources_hash(("sto.arm.model", *libindex.GENERATORS))

    before = key()
    with open(copied_package / edited, "a") as f:
        f.write("\n# an edit\n")
    assert (key() != before) is new_key


@pytest.fixture
def copied_package(tmp_path, monkeypatch):
    """A copy of the sto package as :data:`sto.core.libindex.ROOT`; the caches of the
    source hash cleared before and after."""
    import shutil

    root = tmp_path / "sto"
    shutil.copytree(libindex.ROOT, root, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(libindex, "ROOT", root)
    yield root
    libindex._sources.cache_clear()
    libindex._sources_hash.cache_clear()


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
