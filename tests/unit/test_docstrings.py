"""Every public name of the package is documented (as python-control's docstrings_test).

Public: the names in a module's ``__all__`` that are defined there, and the public
methods and properties of those classes (a method that overrides a documented one of a
base class inherits its docstring).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest

import sto


def public_modules() -> list[str]:
    names = [m.name for m in pkgutil.walk_packages(sto.__path__, "sto.")]
    return sorted(n for n in names if not n.endswith("__main__"))


def undocumented(module_name: str) -> list[str]:
    mod = importlib.import_module(module_name)
    out = []
    for name in getattr(mod, "__all__", ()):
        obj = getattr(mod, name, None)
        if not (inspect.isfunction(obj) or inspect.isclass(obj)):
            continue
        if obj.__module__ != module_name:  # re-exported: checked where it is defined
            continue
        if not inspect.getdoc(obj):
            out.append(name)
        if inspect.isclass(obj):
            for attr, raw in vars(obj).items():
                is_method = inspect.isfunction(raw) or isinstance(raw, property)
                if attr.startswith("_") or not is_method:
                    continue
                if not inspect.getdoc(getattr(obj, attr) if inspect.isfunction(raw) else raw):
                    if isinstance(raw, property) or not _inherited_doc(obj, attr):
                        out.append(f"{name}.{attr}")
    return out


def _inherited_doc(cls: type, attr: str) -> bool:
    return any(inspect.getdoc(getattr(base, attr, None)) for base in cls.__mro__[1:])


@pytest.mark.parametrize("module_name", public_modules())
def test_public_names_have_docstrings(module_name):
    assert not undocumented(module_name), f"{module_name}: no docstring on"


def test_every_module_has_a_docstring():
    missing = [n for n in public_modules() if not importlib.import_module(n).__doc__]
    assert not missing
