"""An index of the CasADi-generated libraries under ``$STO_CACHE``, by keys computed
without CasADi.

A compiled library of generated C (:mod:`sto.core.ccache`) is named by the hash of its
code, which only CasADi can write: finding a cached one that way imports CasADi (~0.1 s
of a process) and generates the code again. The index names the same libraries by what
determines the code instead: the model's class and its own key (``rhs_symbolic_key``,
``symbolic_key``), the shapes and flags, CasADi's version and the hash of the source that
writes the code: the model's module, the generators (:data:`GENERATORS`) and every module
of sto they import, at any depth and wherever in the file (:func:`_sources`). A change of
any of them is a new key, so a library built for another model, another generator or
another CasADi is never found; an edit elsewhere (the search, the command line, the
figures) keeps the libraries, which the first processes after it would otherwise build
again. Only classes of the package are indexed (a user's class may import code outside
the hash; :class:`sto.SymbolicSystem`, whose key hashes its expressions, is one of the
package's).
A key that is missing is built through CasADi and recorded. One JSON file per key,
written atomically.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import re
import sys
from pathlib import Path

from sto.core.ccache import cache_dir

__all__ = ["index_key", "lookup", "record"]

INDEX_DIR = "sto_index"  # under the cache directory


#: the modules that write the generated code (the RK4 steps and terminal functions, the
#: symbolic kernels); with what they import, they are in every key
GENERATORS = ("sto.core.codegen", "sto.core.symbolic.kernels")

ROOT = Path(__file__).resolve().parents[1]  # the sto package

# `from sto.a.b import c, d` (c, d: names or submodules) and `import sto.a.b`, anywhere
# in a file (lazy imports in functions, TYPE_CHECKING blocks: sto/__init__.py's lazy names)
_IMPORT = re.compile(
    rb"^[ \t]*(?:from[ \t]+(sto(?:\.\w+)*)[ \t]+import[ \t]+(?:\(([^)]*)\)|([\w \t,]+))"
    rb"|import[ \t]+(sto(?:\.\w+)*))",
    re.M,
)


@functools.cache
def _module_files(root: Path) -> dict[str, str]:
    """Every module of the sto package at ``root`` (``sto.a.b``) -> its source file (a
    package's ``__init__.py``)."""
    out = {}
    for folder, dirs, names in os.walk(root):  # os.walk: a third of rglob's cost
        dirs[:] = [d for d in dirs if d != "__pycache__"]
        rel = os.path.relpath(folder, root)
        pkg = "sto" if rel == "." else "sto." + rel.replace(os.sep, ".")
        for f in names:
            if f.endswith(".py"):
                mod = pkg if f == "__init__.py" else f"{pkg}.{f[:-3]}"
                out[mod] = os.path.join(folder, f)
    return out


@functools.cache
def _sources(modules: tuple[str, ...]) -> tuple[str, ...]:
    """The files of ``modules`` and of every sto module they import, transitively: each
    ``from sto.x import y`` brings ``sto.x`` and, where ``y`` is a submodule, ``sto.x.y``.
    Static imports only: a module reached through ``importlib`` alone is not found (sto's
    own lazy names are also imported under TYPE_CHECKING, so they are)."""
    files = _module_files(ROOT)
    todo, seen = list(modules), set()
    while todo:
        name = todo.pop()
        if name in seen or name not in files:
            continue
        seen.add(name)
        with open(files[name], "rb") as fh:
            text = fh.read()
        for frm, group, line, imp in _IMPORT.findall(text):
            if imp:
                todo.append(imp.decode())
                continue
            names = re.findall(rb"\w+", group + line)
            todo += [frm.decode(), *(f"{frm.decode()}.{w.decode()}" for w in names)]
    return tuple(sorted(files[m] for m in seen))


@functools.cache
def _sources_hash(modules: tuple[str, ...]) -> str:
    """sha1 of the files of :func:`_sources` (paths relative to sto, and contents)."""
    h = hashlib.sha1()
    for f in _sources(modules):
        with open(f, "rb") as fh:
            h.update(os.path.relpath(f, ROOT).encode() + b"\0" + fh.read() + b"\0")
    return h.hexdigest()


@functools.cache
def _casadi_version() -> str | None:
    """The installed CasADi's distribution name and version (its ``dist-info`` folder),
    read without importing it; None where it cannot be found (then nothing is indexed)."""
    from importlib.util import find_spec

    spec = find_spec("casadi")
    if spec is None or not spec.origin:
        return None
    site = Path(spec.origin).resolve().parents[1]
    infos = sorted(p.name for p in site.glob("casadi-*.dist-info"))
    return infos[0] if len(infos) == 1 else None


def index_key(kind: str, cls: type, own, *parts) -> str | None:
    """The index key of a library of ``kind`` for a model of class ``cls`` with its own
    key ``own`` (None: not indexed) and further ``parts`` (shapes, flags; their reprs)."""
    version = _casadi_version()
    if own is None or version is None:
        return None
    src = getattr(sys.modules.get(cls.__module__), "__file__", None)
    if src is None or ROOT not in Path(src).resolve().parents:
        # a class outside sto (or typed at a prompt): its code, and what it imports, is
        # not in the hash, so its libraries are found through CasADi as before
        return None
    fields = [kind, cls.__module__, cls.__qualname__, repr(own), [repr(p) for p in parts]]
    fields += [version, _sources_hash((cls.__module__, *GENERATORS))]
    return hashlib.sha1(json.dumps(fields).encode()).hexdigest()[:24]


def _path(key: str) -> Path:
    return cache_dir() / INDEX_DIR / f"{key}.json"


def lookup(key: str | None) -> dict | None:
    """The entry recorded under ``key``, where every library it names exists; else None."""
    if key is None:
        return None
    try:
        entry = json.loads(_path(key).read_text())
    except (OSError, ValueError):
        return None
    libs = entry.get("libraries", [])
    if not libs or not all((cache_dir() / lib).is_file() for lib in libs):
        return None
    return entry


def record(key: str | None, entry: dict) -> None:
    """Record ``entry`` (JSON; ``libraries``: file names under the cache directory) under
    ``key``; a cache that cannot be written is skipped (the next process builds again)."""
    if key is None:
        return
    import tempfile  # here: a warm process records nothing

    path = _path(key)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
        with os.fdopen(fd, "w") as f:
            json.dump(entry, f)
        os.replace(tmp, path)  # atomic: a reader never sees a partial entry
    except OSError:
        pass
