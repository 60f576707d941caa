"""The package's layers: imports point down only, and no module imports itself back.

Every import of the package is read from the source (AST), function-level imports
included, so an import hidden inside a function cannot close a cycle. The layers, from the
bottom: ``errors`` -> ``core`` -> ``arm`` / ``examples`` / ``robots`` -> ``api`` -> ``paper``
-> ``io`` -> ``cli``. A module may import its own layer or any lower one; ``arm``,
``examples`` and ``robots`` stand side by side and do not import each other.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

import sto

PACKAGE = Path(sto.__file__).parent

RANK = {
    "errors": 0,
    "core": 1,
    "arm": 2,
    "examples": 2,
    "robots": 2,
    "api": 3,
    "paper": 4,
    "io": 5,
    "cli": 6,
}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None  # None: the package root (lazy names only)


def imports_of(module: str) -> set[str]:
    """Modules of the package that ``module`` imports, anywhere in its source."""
    tree = ast.parse(MODULES[module].read_text())
    pkg = module if MODULES[module].name == "__init__.py" else module.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = ".".join(pkg.split(".")[: len(pkg.split(".")) - node.level + 1])
                target = f"{base}.{node.module}" if node.module else base
            else:
                target = node.module or ""
            names = [target] + [f"{target}.{a.name}" for a in node.names]
        else:
            continue
        for name in names:
            if name in MODULES and name != module:
                out.add(name)
    return out


GRAPH = {m: imports_of(m) for m in MODULES}


def test_every_module_has_a_layer():
    unknown = {m for m in MODULES if layer(m) is not None and layer(m) not in RANK}
    unknown -= {"sto.__main__"}
    assert not unknown, f"modules outside the layers {sorted(RANK)}: {sorted(unknown)}"


@pytest.mark.parametrize("module", sorted(m for m in MODULES if layer(m) in RANK))
def test_imports_point_down(module):
    here = layer(module)
    bad = []
    for target in sorted(GRAPH[module]):
        there = layer(target)
        if there is None:  # `from sto import __version__`: the root holds no logic
            continue
        if RANK[there] > RANK[here] or (RANK[there] == RANK[here] and there != here):
            bad.append(target)
    assert not bad, f"{module} imports upward or sideways: {bad}"


def test_core_imports_only_itself_and_errors():
    for module in (m for m in MODULES if layer(m) == "core"):
        assert {layer(t) for t in GRAPH[module]} <= {"core", "errors"}, module


def test_no_import_cycles():
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for t in sorted(GRAPH[m]):
            if state.get(t) == 1:
                cycle = stack[stack.index(t) :] + [t]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if t not in state:
                visit(t)
        stack.pop()
        state[m] = 2

    for m in sorted(GRAPH):
        if m not in state:
            visit(m)


def test_the_checker_sees_function_level_imports(tmp_path):
    """A known answer for the walker itself: an import inside a function is an edge."""
    assert "sto.arm.collocation" in GRAPH["sto.paper.crosscheck"]  # imported in _solve only


def numeric_constants(source: str) -> dict[str, float]:
    """Module-level ``NAME = <number>`` (upper-case names, literal or signed literal)."""
    out = {}
    for node in ast.parse(source).body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            target, value = node.targets[0], node.value
        elif isinstance(node, ast.AnnAssign) and node.value is not None:
            target, value = node.target, node.value
        else:
            continue
        if isinstance(value, ast.UnaryOp) and isinstance(value.op, ast.USub):
            value = value.operand
        if (
            isinstance(target, ast.Name)
            and target.id.lstrip("_").isupper()
            and isinstance(value, ast.Constant)
            and type(value.value) in (int, float)
        ):
            out[target.id.lstrip("_")] = value.value
    return out


def test_no_numeric_constant_is_defined_twice():
    """One home per fact (issue 32): a numeric constant is defined in one module and
    imported everywhere else; the same name defined in two modules (often with two values:
    SAME_TF was 1e-6 in one and 1e-7 in two others) fails here."""
    homes: dict[str, list[str]] = {}
    for name, path in MODULES.items():
        for const in numeric_constants(path.read_text()):
            homes.setdefault(const, []).append(name)
    twice = {c: m for c, m in homes.items() if len(m) > 1}
    assert not twice, twice


def test_the_constant_checker_sees_a_second_definition():
    a = numeric_constants("H_MAX = 0.01\n_TOL: float = -1e-3\nname = 2\nX = 'a'\n")
    assert a == {"H_MAX": 0.01, "TOL": 1e-3}


MAX_FUNCTION_LINES = 80  # from ``def`` to the last line, docstring included (issue 32)


def long_functions(source: str) -> dict[str, int]:
    """The functions and methods of ``source`` longer than :data:`MAX_FUNCTION_LINES`."""
    return {
        node.name: node.end_lineno - node.lineno + 1
        for node in ast.walk(ast.parse(source))
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
        and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES
    }


def test_no_function_is_longer_than_80_lines():
    """One concern per function: a longer one is split into named steps."""
    long = {name: n for name, path in MODULES.items() if (n := long_functions(path.read_text()))}
    assert not long, long


def test_the_length_checker_sees_a_long_function():
    body = "".join(f"    x{i} = {i}\n" for i in range(MAX_FUNCTION_LINES))
    assert long_functions(f"def f():\n{body}\ndef g():\n    pass\n") == {"f": 81}


# The arm's vocabulary (issue 33): its switch lists and signs (ts, te, us0, ue0), its free
# initial elbow angle, its links and its degenerate distance. core/ serves any bang-bang
# system, so none of them appears there, in code, docstrings or messages; the arm names
# its own things in sto.arm (``sto.arm.guess``, the hooks of ``sto.arm.problems``).
ARM_WORDS = re.compile(
    r"\b(?:ts|te)\s*=|theta_e0|\bus0\b|\bue0\b|shoulder|elbow|D = 4", re.IGNORECASE
)


def arm_words(source: str) -> list[str]:
    """The lines of ``source`` with a word of :data:`ARM_WORDS`, as ``lineno: line``."""
    return [
        f"{n}: {line.strip()}"
        for n, line in enumerate(source.splitlines(), 1)
        if ARM_WORDS.search(line)
    ]


def test_core_speaks_of_no_arm():
    found = {
        name: hits
        for name, path in MODULES.items()
        if layer(name) == "core" and (hits := arm_words(path.read_text()))
    }
    assert not found, found


def test_the_arm_word_checker_sees_the_arm():
    source = 'g = Guess(ts=[1.0])\nfor ts in switches:\n"the elbow"\nstarts=None\nrec["ue0"]\n'
    assert [hit.split(":")[0] for hit in arm_words(source)] == ["1", "3", "5"]
    assert arm_words("constraints=cons, write=False, sets = 2\n") == []
