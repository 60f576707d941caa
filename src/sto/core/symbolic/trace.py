"""The key of a model's expressions without CasADi: the user's function run once on
placeholder symbols that record its operations.

A :class:`~sto.core.symbolic.SymbolicSystem` or
:class:`~sto.core.symbolic.SymbolicProblem` finds its compiled libraries through
:mod:`sto.core.libindex` by a key of its expressions. Building those expressions imports
CasADi (~0.1 s of a process); a function written in arithmetic alone (``+ - * /``,
powers, negation and ``abs`` of the entries ``x[i]`` and of numbers, as the double
integrator's and Rayleigh's f and :func:`~sto.core.symbolic.fixed_endpoints`' conditions
are) is instead run on the symbols of this module, whose record of operations (a tape,
every number by its exact ``repr``) determines the CasADi expression the same function
builds. Anything else -- a CasADi function (``ca.sin``), a slice, a comparison, a branch
on a symbol -- raises :class:`Untraceable`, and the model is built through CasADi as
before. The function must be pure: it is run here and again for CasADi where a library
is missing.
"""

from __future__ import annotations

import hashlib
import operator

__all__ = ["Untraceable", "trace_key"]


class Untraceable(TypeError):
    """The function did something the tape does not record."""


class _Tape:
    """The operations recorded, one line each, in the order they ran."""

    def __init__(self):
        self.lines: list[str] = []

    def add(self, line: str, deps: frozenset) -> _Sym:
        self.lines.append(line)
        return _Sym(self, len(self.lines) - 1, deps)


def _operand(tape: _Tape, v) -> tuple[str, frozenset]:
    """The tape's name of ``v`` (a symbol of this tape, or a real number)."""
    if isinstance(v, _Sym):
        if v.tape is not tape:
            raise Untraceable("symbols of two traces")
        return f"%{v.i}", v.deps
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise Untraceable(f"an operand of type {type(v).__name__}")
    return repr(float(v)), frozenset()


class _Sym:
    """A scalar of the trace: the line ``i`` of its tape; ``deps`` the inputs it reads."""

    __slots__ = ("tape", "i", "deps")
    __array_ufunc__ = None  # numpy defers to the reflected operators below

    def __init__(self, tape: _Tape, i: int, deps: frozenset):
        self.tape, self.i, self.deps = tape, i, deps

    def _op(self, name: str, *args) -> _Sym:
        names, deps = zip(*(_operand(self.tape, a) for a in args), strict=True)
        return self.tape.add(f"{name} {' '.join(names)}", frozenset().union(*deps))

    def __add__(self, o):
        return self._op("add", self, o)

    def __radd__(self, o):
        return self._op("add", o, self)

    def __sub__(self, o):
        return self._op("sub", self, o)

    def __rsub__(self, o):
        return self._op("sub", o, self)

    def __mul__(self, o):
        return self._op("mul", self, o)

    def __rmul__(self, o):
        return self._op("mul", o, self)

    def __truediv__(self, o):
        return self._op("div", self, o)

    def __rtruediv__(self, o):
        return self._op("div", o, self)

    def __pow__(self, o):
        return self._op("pow", self, o)

    def __rpow__(self, o):
        return self._op("pow", o, self)

    def __neg__(self):
        return self._op("neg", self)

    def __pos__(self):
        return self

    def __abs__(self):
        return self._op("abs", self)

    def _refuse(self, *_):
        raise Untraceable("a comparison, truth value or conversion of a symbol")

    __bool__ = __float__ = __int__ = __index__ = __iter__ = _refuse
    __eq__ = __ne__ = __lt__ = __le__ = __gt__ = __ge__ = _refuse
    __hash__ = None


class _Vec:
    """An input vector of the trace: ``v[i]`` (an integer i, negative from the end) is
    its i-th entry."""

    __array_ufunc__ = None

    def __init__(self, tape: _Tape, name: str, size: int):
        self.tape, self.name, self.size = tape, name, size
        self.entries: dict[int, _Sym] = {}

    def __getitem__(self, i):
        if isinstance(i, bool):
            raise Untraceable("a boolean index")
        try:
            i = operator.index(i)
        except TypeError:
            raise Untraceable(f"an index of type {type(i).__name__}") from None
        if not -self.size <= i < self.size:
            raise Untraceable(f"index {i} of {self.name} ({self.size})")
        i %= self.size
        if i not in self.entries:
            self.entries[i] = self.tape.add(f"in {self.name} {i}", frozenset([self.name]))
        return self.entries[i]

    def _refuse(self, *_):
        raise Untraceable("an operation on a whole input vector")

    __bool__ = __iter__ = __len__ = __add__ = __radd__ = __mul__ = __rmul__ = _refuse
    __sub__ = __rsub__ = __truediv__ = __neg__ = __getattr__ = _refuse


def trace_key(fn, inputs: dict[str, int], size: int | None, what: str):
    """``fn`` run on symbol vectors of ``inputs`` (name -> size, in argument order):
    (the sha1 of its tape and outputs, the number of outputs, the inputs they read).

    The result is a list or tuple of scalars, or one scalar (one output); ``size``, if
    given, the number of outputs it must have. Raises :class:`Untraceable` where ``fn``
    leaves arithmetic or returns another number of outputs (CasADi's build then says
    what is wrong).
    """
    tape = _Tape()
    args = [_Vec(tape, name, k) for name, k in inputs.items()]
    try:
        out = fn(*args)
    except Untraceable:
        raise
    except Exception as exc:  # anything the tape cannot run: CasADi's build decides
        raise Untraceable(f"{type(exc).__name__}: {exc}") from exc
    out = list(out) if isinstance(out, list | tuple) else [out]
    names, deps = [], frozenset()
    for v in out:
        name, d = _operand(tape, v)
        names.append(name)
        deps |= d
    if size is not None and len(names) != size:
        raise Untraceable(f"{what}: {len(names)} components, not {size}")
    text = "\n".join([*tape.lines, "out " + " ".join(names), repr(inputs)])
    return hashlib.sha1(f"trace {text}".encode()).hexdigest(), len(names), deps
