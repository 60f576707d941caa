"""The compiled kernels of a :class:`~sto.core.symbolic.SymbolicSystem`: CasADi's C code of
its RK4 steps and of f and f_u, with the arcs of ``arcs.c`` around the steps.

One library per function (CasADi code generation, the system's C compiler, cached under
``$STO_CACHE``: :mod:`sto.core.ccache`), as :func:`sto.core.codegen._compile` builds
them; a step function's library also holds the loops of ``arcs.c``, which walk the step
nodes and chain the steps over every arc in one call. The node walk has a numba twin
(:mod:`sto.core.symbolic.nodes_numba`, the same operations in the same order) that runs,
with the library's sequential loop ``{name}_many`` over its steps, where
``STO_KERNELS=numba`` asks for the numba twins: both give the same bytes
(tests/unit/test_kernels.py). The arrays passed to C are buffers of this module, bound
once (an address read by ``ndarray.ctypes`` costs more than most of these calls), so
the results are copies.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from sto.core import libindex
from sto.core.ccache import cache_dir, cached_library
from sto.core.codegen import _CALL, _FLOW, _WRAPPER, FLAGS, LARGE_C_LINES
from sto.core.constants import NODE_TOL
from sto.core.kernels.loader import use_numba

__all__ = ["Kernels", "Point", "compile_kernels", "compile_points", "load_kernels", "FUNCTIONS"]

ARCS = Path(__file__).with_name("arcs.c")
# the functions of a system, in the order of :func:`compile_kernels`; the step functions
# name their kind of arcs.c (1: states, 2: states and transition matrices, 3: costates)
FUNCTIONS = ("sto_step", "sto_rhs", "sto_fu", "sto_step_stm", "sto_step_costate")
KINDS = {"sto_step": 1, "sto_step_stm": 2, "sto_step_costate": 3}

NODES = 512  # steps the node buffers first hold (grown on demand)

_i64, _f64, _p, _int = ctypes.c_int64, ctypes.c_double, ctypes.c_void_p, ctypes.c_int
_ARCS = {
    "sto_sym_states": ([_i64, _p, _p, _p, _f64, _f64, _p], _int),
    "sto_sym_nodes": ([_i64, _p, _p, _p, _f64, _f64, _i64, _p, _p, _p], _i64),
    "sto_sym_flow": ([_i64, _p, _p, _p, _f64, _f64, _p, _p], _int),
    "sto_sym_costate": ([_i64, _p, _p, _p, _p, _f64, _f64, _i64, _p, _p, _p, _p], _i64),
}
_MANY = ([ctypes.c_long] + [_p] * 5, _int)  # the loops of sto.core.codegen


def _source(fn, n: int, m: int) -> tuple[str, str]:
    """The C code of the CasADi function ``fn`` of a system of n states and m controls,
    with its loop over M steps or points and, for a step function, the arcs; and its
    compiler flags (:data:`LARGE_C_LINES` as in :func:`sto.core.codegen._compile`)."""
    import casadi as ca

    name = fn.name()
    kind = KINDS.get(name)
    width, controls = {2: (n + n * n, m + 1), 3: (2 * n, m)}.get(kind, (n, m))
    cg = ca.CodeGenerator("sto_sym.c", {"with_header": False})
    cg.add(fn)
    sizes = dict(
        sz_arg=max(fn.sz_arg(), 4), sz_res=max(fn.sz_res(), 1), sz_iw=fn.sz_iw() + 1,
        sz_w=fn.sz_w() + 1,
    )  # fmt: skip
    loop = _FLOW if kind else _WRAPPER
    src = cg.dump() + loop.format(name=name, n=width, m=controls, nout=fn.size1_out(0), **sizes)
    if kind:
        macros = dict(STO_STEP=name, STO_KIND=kind, STO_N=n, STO_M=m)
        macros.update({f"STO_{k.upper()}": v for k, v in sizes.items()})
        src += "".join(f"#define {k} {v}\n" for k, v in macros.items()) + ARCS.read_text()
    level = "-O0" if src.count("\n") > LARGE_C_LINES else "-O2"
    flags = f"{level} {FLAGS}"
    return src + f"/* {flags} */\n", flags


def compile_kernels(functions, n: int, m: int) -> list[str] | None:
    """The library file names (under ``$STO_CACHE``) of the CasADi ``functions`` (those
    of :data:`FUNCTIONS`, in that order), compiled where missing; None where no C
    compiler works."""
    out = []
    for fn in functions:
        src, flags = _source(fn, n, m)
        try:
            out.append(cached_library(src, "sto_sym", flags).name)
        except OSError:  # no compiler, or it failed (ccache.CompileError)
            return None
    return out


def compile_points(functions) -> dict | None:
    """One library of the CasADi ``functions`` of dense arguments, each called once on
    buffers through ``{name}_eval`` (the wrapper of :mod:`sto.core.codegen`'s compiled
    terminal functions): the index entry of :class:`Point` (the library's file name
    and each function's name, argument sizes and result shapes), or None where no C
    compiler works."""
    import casadi as ca

    cg = ca.CodeGenerator("sto_point.c", {"with_header": False})
    for fn in functions:
        cg.add(fn)
    src = cg.dump()
    for fn in functions:
        src += _CALL.format(
            name=fn.name(), sz_arg=max(fn.sz_arg(), 1), sz_res=max(fn.sz_res(), 1),
            sz_iw=fn.sz_iw() + 1, sz_w=fn.sz_w() + 1, n_in=fn.n_in(), n_out=fn.n_out(),
        )  # fmt: skip
    level = "-O0" if src.count("\n") > LARGE_C_LINES else "-O2"
    flags = f"{level} {FLAGS}"
    try:
        lib = cached_library(src + f"/* {flags} */\n", "sto_point", flags)
    except OSError:  # no compiler, or it failed (ccache.CompileError)
        return None
    specs = [
        {
            "name": fn.name(),
            "numel_in": [fn.numel_in(i) for i in range(fn.n_in())],
            "shapes_out": [list(fn.size_out(i)) for i in range(fn.n_out())],
        }
        for fn in functions
    ]
    return {"library": lib.name, "points": specs}


class Point:
    """A function of :func:`compile_points` called on buffers bound once: the interface
    and the numbers of :class:`sto.core.codegen._Buffered` (CasADi's code of the same
    expressions, the operations of its virtual machine in the same order)."""

    def __init__(self, lib: ctypes.CDLL, spec: dict):
        self.args = [np.zeros(k) for k in spec["numel_in"]]
        shapes = [tuple(s) for s in spec["shapes_out"]]
        res = [np.zeros(r * c) for r, c in shapes]
        # each result as its column-major view, copied (row-major) by every call
        self.views = [r.reshape(s, order="F") for r, s in zip(res, shapes, strict=True)]
        self._arg = (_p * max(len(self.args), 1))(*(a.ctypes.data for a in self.args))
        self._res = (_p * max(len(res), 1))(*(r.ctypes.data for r in res))
        self._call = _bind(lib, spec["name"] + "_eval", ([_p, _p], _int))

    def __call__(self, *args) -> list[np.ndarray]:
        for a, v in zip(self.args, args, strict=True):
            try:
                a[:] = v
            except ValueError:  # not of a's shape: its entries in order
                a[:] = np.ravel(v)
        if self._call(self._arg, self._res):
            raise FloatingPointError("compiled point function failed")
        return [r.copy() for r in self.views]


def load_kernels(system, functions) -> Kernels | None:
    """The :class:`Kernels` of ``system`` (a SymbolicSystem): shared in this process by
    the systems of the same model, else loaded from the libraries that
    :mod:`sto.core.libindex` records under its key (no CasADi), else compiled from
    ``functions()`` (the CasADi functions of :data:`FUNCTIONS` and those of f, f_x, f_u
    at one point) and recorded; None where no C compiler works."""
    own, n, m = system.rhs_symbolic_key(), system.n, system.m
    key = (str(cache_dir()), type(system).__module__, type(system).__qualname__, own, n, m)
    if key in _LOADED:
        return _LOADED[key]
    ikey = libindex.index_key("symbolic_kernels", type(system), own, n, m)
    entry = libindex.lookup(ikey)
    ker = None
    if entry is not None:
        try:
            ker = Kernels(entry, n, m)
        except (OSError, AttributeError):  # a library that does not load: built again
            ker = None
    if ker is None:
        fns, point_fns = functions()
        libs = compile_kernels(fns, n, m)
        points = None if libs is None else compile_points(point_fns)
        if points is None:
            return None
        entry = {"libraries": [*libs, points["library"]], "points": points["points"]}
        ker = Kernels(entry, n, m)
        libindex.record(ikey, entry)
    _LOADED[key] = ker
    return ker


_LOADED: dict = {}  # the kernels of this process, by cache directory and model


class _Buffer:
    """A float64 (or int64) array reused from call to call, and its address."""

    __slots__ = ("a", "addr")

    def __init__(self, dtype=np.float64, size: int = 64):
        self.a = np.empty(size, dtype)
        self.addr = self.a.ctypes.data

    def need(self, size: int) -> np.ndarray:
        if size > self.a.shape[0]:
            self.a = np.empty(max(size, 2 * self.a.shape[0]), self.a.dtype)
            self.addr = self.a.ctypes.data
        return self.a


def _bind(lib: ctypes.CDLL, name: str, signature):
    fn = getattr(lib, name)
    fn.argtypes, fn.restype = signature
    return fn


class Kernels:
    """The compiled functions of one system (n states, m controls) from the libraries of
    its index ``entry`` (:func:`load_kernels`): the arcs of ``arcs.c``, or with
    ``STO_KERNELS=numba`` the numba node walk and the libraries' step loops; f and f_u at
    many points; f, f_x, f_u at one (``points``). One call at a time (the buffers are
    shared)."""

    def __init__(self, entry: dict, n: int, m: int):
        self.n, self.m = n, m
        paths = [str(cache_dir() / lib) for lib in entry["libraries"]]
        libs = dict(zip(FUNCTIONS, (ctypes.CDLL(p) for p in paths[:-1]), strict=True))
        point = ctypes.CDLL(paths[-1])
        self.points = [Point(point, spec) for spec in entry["points"]]
        self.many = {nm: _bind(lib, f"{nm}_many", _MANY) for nm, lib in libs.items()}
        arcs = ("sto_sym_states", "sto_sym_nodes"), ("sto_sym_flow",), ("sto_sym_costate",)
        self.arcs = {}
        for lib, names in zip(("sto_step", "sto_step_stm", "sto_step_costate"), arcs, strict=True):
            self.arcs.update({nm: _bind(libs[lib], nm, _ARCS[nm]) for nm in names})
        self.reference = use_numba()
        self._in, self._out, self._out2 = _Buffer(), _Buffer(), _Buffer()
        self._cap = NODES  # the node buffers: times, states, costates, arcs
        self._T, self._A = _Buffer(size=NODES + 1), _Buffer(np.int64, NODES + 1)
        self._X, self._L = _Buffer(size=(NODES + 1) * n), _Buffer(size=(NODES + 1) * n)

    def _inputs(self, head, times, U) -> tuple[int, int, int, int]:
        """times and U (and the vectors ``head``) copied into the input buffer: K and the
        addresses of the first head vector, times and U."""
        K = len(times) - 1
        U = np.asarray(U, dtype=float).reshape(-1)
        if U.shape[0] != K * self.m:
            raise ValueError(f"U: {K} arcs of {self.m} controls")
        n = self.n
        a = self._in.need(len(head) * n + K + 1 + K * self.m)
        for i, v in enumerate(head):
            a[i * n : (i + 1) * n] = v
        j = len(head) * n
        a[j : j + K + 1] = times
        a[j + K + 1 : j + K + 1 + K * self.m] = U
        addr = self._in.addr
        return K, addr, addr + 8 * j, addr + 8 * (j + K + 1)

    def flow(self, x0, times, U, hgrid):
        """States (K + 1, n) at the arc boundaries and transition matrices (K, n, n)."""
        if self.reference:
            return self._flow_reference(x0, times, U, hgrid)
        n = self.n
        K, x, t, u = self._inputs((x0,), times, U)
        self._out.need((K + 1) * n)
        self._out2.need(K * n * n)
        if self.arcs["sto_sym_flow"](K, x, t, u, hgrid, NODE_TOL, self._out.addr, self._out2.addr):
            raise FloatingPointError("compiled RK4 steps failed")
        X = self._out.a[: (K + 1) * n].reshape(K + 1, n).copy()
        return X, self._out2.a[: K * n * n].reshape(K, n, n).copy()

    def states(self, x0, times, U, hgrid):
        """States (K + 1, n) at the arc boundaries."""
        if self.reference:
            _, H, Ur, _, ends = self._nodes_reference(times, U, hgrid)
            return self._steps("sto_step", x0, Ur[:, : self.m], H, self.n)[ends]
        n = self.n
        K, x, t, u = self._inputs((x0,), times, U)
        self._out.need((K + 1) * n)
        if self.arcs["sto_sym_states"](K, x, t, u, hgrid, NODE_TOL, self._out.addr):
            raise FloatingPointError("compiled RK4 steps failed")
        return self._out.a[: (K + 1) * n].reshape(K + 1, n).copy()

    def nodes(self, x0, times, U, hgrid):
        """Node times (M + 1,) from 0, states there (M + 1, n), the arc of each (M + 1,)."""
        if self.reference:
            T, H, Ur, arc, _ = self._nodes_reference(times, U, hgrid)
            T[0] = 0.0  # as the numpy default
            X = self._steps("sto_step", x0, Ur[:, : self.m], H, self.n)
            return T, X, np.concatenate([np.zeros(1, np.int64), arc])
        K, x, t, u = self._inputs((x0,), times, U)
        M = self._walk(
            lambda cap: self.arcs["sto_sym_nodes"](
                K, x, t, u, hgrid, NODE_TOL, cap, self._T.addr, self._X.addr, self._A.addr
            )
        )
        n = self.n
        X = self._X.a[: (M + 1) * n].reshape(M + 1, n).copy()
        return self._T.a[: M + 1].copy(), X, self._A.a[: M + 1].copy()

    def costate(self, xf, lamf, times, U, hgrid):
        """Backward RK4 of (x, Lambda) from tf on the forward nodes (Eq. 10): node times
        (ascending, M + 1), states and costates (M + 1, n)."""
        n = self.n
        if self.reference:
            T, H, Ur, _, _ = self._nodes_reference(times, U, hgrid)
            T[-1] = times[-1]
            y0 = np.concatenate([np.asarray(xf, float), np.asarray(lamf, float)])
            out = self._steps("sto_step_costate", y0, Ur[::-1, : self.m], -H[::-1], 2 * n)
            out = out[::-1]  # h < 0: backward from tf
            return T, np.ascontiguousarray(out[:, :n]), np.ascontiguousarray(out[:, n:])
        K, x, t, u = self._inputs((xf, lamf), times, U)
        M = self._walk(
            lambda cap: self.arcs["sto_sym_costate"](
                K, x, x + 8 * n, t, u, hgrid, NODE_TOL, cap, self._T.addr, self._X.addr,
                self._L.addr, self._A.addr,
            )
        )  # fmt: skip
        X = self._X.a[: (M + 1) * n].reshape(M + 1, n).copy()
        return self._T.a[: M + 1].copy(), X, self._L.a[: (M + 1) * n].reshape(M + 1, n).copy()

    def _walk(self, call) -> int:
        """M, the steps of ``call(cap)`` (a node walk of ``arcs.c`` that writes its
        results where M <= cap), with the node buffers grown where they were short."""
        M = call(self._cap)
        if M > self._cap:
            self._cap = M
            for b, width in ((self._T, 1), (self._X, self.n), (self._L, self.n), (self._A, 1)):
                b.need((M + 1) * width)
            M = call(self._cap)
        if M < 0:
            raise FloatingPointError("compiled RK4 steps failed")
        return M

    def map(self, name: str, X, U, width: int) -> np.ndarray:
        """``name`` (sto_rhs, sto_fu) at the points X (M, n), U (M, m): (M, width)."""
        X = np.asarray(X, dtype=float).reshape(-1, self.n)
        M = X.shape[0]
        a = self._in.need(M * (self.n + self.m))
        a[: M * self.n] = X.reshape(-1)
        a[M * self.n : M * (self.n + self.m)] = np.asarray(U, dtype=float).reshape(-1)
        x, out = self._in.addr, self._out
        out.need(M * width)
        if self.many[name](M, x, x + 8 * M * self.n, x, x, out.addr):
            raise FloatingPointError(f"compiled {name} failed")
        return out.a[: M * width].reshape(M, width).copy()

    # -- the reference: the numba node walk and the libraries' step loops -----------------
    def _nodes_reference(self, times, U, hgrid):
        from sto.core.symbolic.nodes_numba import step_nodes

        U = np.asarray(U, dtype=float).reshape(len(times) - 1, self.m)
        return step_nodes(np.asarray(times, float), U, float(hgrid))

    def _steps(self, name, y0, U, H, width) -> np.ndarray:
        """The trajectory (M + 1, width) of the step loop of ``name`` from y0."""
        y0 = np.ascontiguousarray(y0, dtype=float)
        U, H = np.ascontiguousarray(U, dtype=float), np.ascontiguousarray(H, dtype=float)
        out = np.empty((len(H) + 1, width))
        y = y0.ctypes.data
        if self.many[name](len(H), y, U.ctypes.data, H.ctypes.data, y, out.ctypes.data):
            raise FloatingPointError("compiled RK4 steps failed")
        return out

    def _flow_reference(self, x0, times, U, hgrid):
        n = self.n
        _, H, Ur, _, ends = self._nodes_reference(times, U, hgrid)
        y0 = np.concatenate([np.asarray(x0, float), np.eye(n).ravel()])
        out = self._steps("sto_step_stm", y0, Ur, H, n + n * n)
        X = out[ends, :n]
        PHI = out[ends[1:], n:].reshape(-1, n, n)
        PHI[ends[1:] == ends[:-1]] = np.eye(n)  # an arc without steps: Phi = I
        return X, PHI


# point libraries a process compiles for problems not in the index: the first it needs
# (the one the next warm solve of the same problem loads without CasADi), as
# sto.core.codegen.TERMINAL_COMPILES; a sweep's further problems, each its own key, stay
# on CasADi's virtual machine rather than pay a compile each
POINT_COMPILES = 1
_point_compiles = [0]


def load_points(owner, parts: tuple, functions) -> list[Point] | None:
    """The compiled point functions of ``owner`` (a SymbolicProblem, with its
    ``symbolic_key``): shared in this process by the owners of the same key and
    ``parts`` (a kind, then shapes), else loaded from :mod:`sto.core.libindex`, else
    compiled from ``functions()`` (CasADi functions, at most :data:`POINT_COMPILES` a
    process) and recorded; None where they are not (then CasADi's virtual machine)."""
    own = owner.symbolic_key()
    key = (str(cache_dir()), type(owner).__module__, type(owner).__qualname__, own, parts)
    if key in _POINTS:
        return _POINTS[key]
    ikey = libindex.index_key(parts[0], type(owner), own, *parts[1:])
    entry = libindex.lookup(ikey)
    if entry is not None:
        try:
            _POINTS[key] = _points(entry)
            return _POINTS[key]
        except (OSError, AttributeError):  # a library that does not load: built again
            pass
    if ikey is None or _point_compiles[0] >= POINT_COMPILES:
        return None
    _point_compiles[0] += 1
    built = compile_points(functions())
    if built is None:
        return None
    entry = {"libraries": [built["library"]], "points": built["points"]}
    libindex.record(ikey, entry)
    _POINTS[key] = _points(entry)
    return _POINTS[key]


def _points(entry: dict) -> list[Point]:
    lib = ctypes.CDLL(str(cache_dir() / entry["libraries"][0]))
    return [Point(lib, spec) for spec in entry["points"]]


_POINTS: dict = {}  # the point functions of this process, by cache directory and owner
