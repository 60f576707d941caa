"""CasADi's derivatives of one RK4 step and of the terminal conditions, as compiled code.

:mod:`sto.core.second_order` needs, at every step node, the Jacobian S_w and the second
derivative lam^T S_ww of one classical RK4 step S(x, h; u) of the system's symbolic
right-hand side, and the Hessians of the terminal conditions and of x0(p0). CasADi
differentiates them automatically; here its generated C code is compiled (one library per
function, cached under ``$STO_CACHE``: :mod:`sto.core.ccache`), looped over the steps, and
found again by a key computed without CasADi (:mod:`sto.core.libindex`), so that a warm
solve imports no CasADi. The derivatives at M independent step nodes are written as the
same operations on two nodes at once (:mod:`sto.core.lanes`). Without a C compiler,
CasADi's virtual machine evaluates the same expressions.
"""

from __future__ import annotations

import collections

import numpy as np

from sto.core import libindex
from sto.core.ccache import cache_dir, cached_library
from sto.core.kernels.loader import address as _ptr
from sto.core.lanes import pair_source
from sto.core.problem import Problem

__all__ = ["compiled_external"]


# -- the RK4 step and its derivatives, by CasADi ------------------------------------------
def _step_expressions(system):
    """CasADi functions of one RK4 step x_{j+1} = S(x, h; u) of ``system``.

    ``step_w(x (n), u (m), h) -> S_w`` (n (n + 1),): the Jacobian in w = (x, h), column
    by column; ``step_ww(x, u, h, lam (n)) -> d^2 (lam^T S) / dw^2`` ((n + 1)^2,).

    Both with their common subexpressions merged (``casadi.cse``, :data:`MERGE`).
    """
    import casadi as ca

    n, m = system.n, system.m
    x, u, h, lam = ca.SX.sym("x", n), ca.SX.sym("u", m), ca.SX.sym("h"), ca.SX.sym("lam", n)
    S = _rk4_step(system, x, u, h)
    w = ca.vertcat(x, h)
    Sw = _merged(ca.densify(ca.vec(ca.jacobian(S, w))))
    step_w = ca.Function("sto_step_w", [x, u, h], [Sw])
    Hw = _merged(ca.densify(ca.vec(ca.hessian(ca.dot(lam, S), w)[0])))
    step_ww = ca.Function("sto_step_ww", [x, u, h, lam], [Hw])
    return step_w, step_ww


# whether the step functions merge their common subexpressions (casadi.cse) before code
# generation: an operation on the same operands as an earlier one is that one's result,
# so the numbers are the same bit for bit, in fewer operations (CasADi's derivatives
# repeat many, of which gcc merges only some; benchmarks/RESULTS.md, 'The step kernels')
MERGE = True


def _merged(expr):
    """``expr`` (SX) with its common subexpressions merged where :data:`MERGE` says so."""
    import casadi as ca

    return ca.cse(expr) if MERGE else expr


def _step_function(system):
    """The RK4 step itself, ``sto_step(x (n), u (m), h) -> S`` (n,), for the sequential
    integration of :meth:`_Steps.flow`."""
    import casadi as ca

    x, u, h = ca.SX.sym("x", system.n), ca.SX.sym("u", system.m), ca.SX.sym("h")
    return ca.Function("sto_step", [x, u, h], [_merged(_rk4_step(system, x, u, h))])


def _rk4_step(system, x, u, h):
    """The RK4 step of :mod:`sto.core.system` for CasADi symbols: S(x, h; u)."""
    import casadi as ca

    def f(xx):
        return ca.vec(system.rhs_symbolic(xx, u))

    k1 = f(x)
    k2 = f(x + 0.5 * h * k1)
    k3 = f(x + 0.5 * h * k2)
    k4 = f(x + h * k3)
    return x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


# the sequential loop of a step function: out[j + 1] = S(out[j], U[j], H[j]), out[0] = X
_FLOW = """
int {name}_many(long M, const double* X, const double* U, const double* H,
                const double* L, double* out) {{
  const casadi_real* arg[{sz_arg}]; casadi_real* res[{sz_res}];
  casadi_int iw[{sz_iw}]; casadi_real w[{sz_w}];
  long j; int i;
  for (i = 0; i < {n}; ++i) out[i] = X[i];
  for (j = 0; j < M; ++j) {{
    arg[0] = out + j * {n}; arg[1] = U + j * {m}; arg[2] = H + j;
    res[0] = out + (j + 1) * {n};
    if ({name}(arg, res, iw, w, 0)) return 1;
  }}
  return 0;
}}
"""

_WRAPPER = """
int {name}_many(long M, const double* X, const double* U, const double* H,
                const double* L, double* out) {{
  const casadi_real* arg[{sz_arg}]; casadi_real* res[{sz_res}];
  casadi_int iw[{sz_iw}]; casadi_real w[{sz_w}];
  long j;
  for (j = 0; j < M; ++j) {{
    arg[0] = X + j * {n}; arg[1] = U + j * {m}; arg[2] = H + j; arg[3] = L + j * {n};
    res[0] = out + j * {nout};
    if ({name}(arg, res, iw, w, 0)) return 1;
  }}
  return 0;
}}
"""


# the flags after the optimisation level of every step library: each operation rounds
# as in CasADi's virtual machine and the numba twins (no contraction into fused
# multiply-adds, no reassociation; sto.core.kernels.CFLAGS)
FLAGS = "-ffp-contract=off -fno-fast-math"
# whether the loops over M independent points evaluate two points at once
# (:mod:`sto.core.lanes`: the same numbers, about half the instructions)
LANES = True
# a function whose two-lane code is longer than this (lines of C) and is compiled with
# optimisation keeps CasADi's code: gcc's register allocation on long functions of
# vectors costs more time and memory than on scalars (the UR5's three-joint step
# Hessian, 86k lines at -O2: 92 s and 1.1 GB of gcc for CasADi's code, 159 s and
# 2.2 GB for the lanes); at -O0 the lanes compile as fast (benchmarks/RESULTS.md,
# 'The step kernels')
LANES_MAX_LINES = 30_000

# a generated function longer than this (lines of C) is compiled at -O0 unless its model
# names its level: gcc -O2 on the six-joint UR5's RK4-step Hessian (sto_step_ww, 535k
# lines, 12 MB) had not finished after 20 min of CPU; -O0 changes the speed only (no
# flag here allows contraction or reassociation, so the numbers are the same)
LARGE_C_LINES = 200_000


def _compile(functions, n: int, m: int, opt: dict | str = "-O2", sequential=("sto_step",)):
    """C code of each CasADi function of ``functions`` plus a loop over the steps,
    compiled once and cached on disk, one library per function (keyed by the hash of its
    code and its optimisation level); None where no C compiler works.

    The loop of a function named in ``sequential`` chains the steps,
    out[j + 1] = S(out[j], U[j], H[j]) (a trajectory); any other is mapped over M
    independent points (X[j], U[j], H[j], L[j]) -> out[j] (n and m: the strides of X and U).

    ``opt``: the gcc optimisation level, or a dict from function name to level (default
    -O2 for a name it does not give). One library per function lets a model compile its
    largest function at a lower level: the singular-arc Hessian (``sto_step_ww``, ~74k
    lines) takes gcc 28-40 s at -O1 and 2-3 s at -O0 (register allocation is most of it),
    while its step and Jacobian stay at -O1 (sto.core.singular_arc). A function the model
    does not name that is longer than :data:`LARGE_C_LINES` is compiled at -O0. The level
    changes the speed only: no flag here allows floating-point contraction or
    reassociation."""
    libs = _compile_libraries(functions, n, m, opt, sequential)
    return None if libs is None else [_bind_steps(lib, name) for name, lib in libs]


def _compile_libraries(functions, n: int, m: int, opt, sequential=("sto_step",)):
    """The libraries of :func:`_compile`: [(function name, library path)], or None."""
    out = []
    for fn in functions:
        given = isinstance(opt, dict) and fn.name() in opt
        level = opt.get(fn.name(), "-O2") if isinstance(opt, dict) else opt
        src = _source(fn, n, m, level, fn.name() in sequential)
        if not given and level != "-O0" and src.count("\n") > LARGE_C_LINES:
            level = "-O0"  # a model's huge function: compiled in minutes, not hours
        flags = f"{level} {FLAGS}"
        src += f"/* {flags} */\n"
        try:
            out.append((fn.name(), cached_library(src, "sto_steps", flags)))
        except OSError:  # no compiler, or it failed (ccache.CompileError)
            return None
    return out


def _source(fn, n: int, m: int, level: str, sequential: bool) -> str:
    """The C code of ``fn`` and its loop: written by :func:`sto.core.lanes.pair_source`
    for a mapped function where it can be (:data:`LANES`, :data:`LANES_MAX_LINES` at
    ``level``), else by CasADi."""
    if LANES and not sequential:
        src = pair_source(fn, n, m)
        if src is not None and (level == "-O0" or src.count("\n") <= LANES_MAX_LINES):
            return src
    return _casadi_source(fn, n, m, _FLOW if sequential else _WRAPPER)


def _casadi_source(fn, n: int, m: int, loop: str) -> str:
    """CasADi's C code of ``fn`` with the loop ``loop`` (:data:`_FLOW` or :data:`_WRAPPER`)."""
    import casadi as ca

    cg = ca.CodeGenerator("sto_steps.c", {"with_header": False})
    cg.add(fn)
    return cg.dump() + loop.format(
        name=fn.name(),
        sz_arg=max(fn.sz_arg(), 4),
        sz_res=max(fn.sz_res(), 1),
        sz_iw=fn.sz_iw() + 1,
        sz_w=fn.sz_w() + 1,
        n=n,
        m=m,
        nout=fn.size1_out(0),
    )


def _bind_steps(lib, name: str):
    """The loop ``{name}_many`` of the library ``lib`` (a path), typed for ctypes: the
    step count, then the addresses of five C-contiguous float64 arrays
    (:func:`sto.core.kernels.loader.address`; ``np.ctypeslib.ndpointer`` checks cost
    more than the loop over a short arc)."""
    import ctypes

    c = getattr(ctypes.CDLL(str(lib)), f"{name}_many")
    c.argtypes = [ctypes.c_long] + [ctypes.c_void_p] * 5
    c.restype = ctypes.c_int
    return c


def _f(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def compiled_external(fn, opt: str = "-O1"):
    """``fn`` (a CasADi Function) compiled to C and loaded back as a CasADi Function
    (``casadi.external``): the same operations in the same order as CasADi's virtual
    machine, at machine speed. Compiled once and cached on disk under ``$STO_CACHE``
    (keyed by the hash of the code and the level); ``fn`` itself where no C compiler
    works."""
    import casadi as ca

    cg = ca.CodeGenerator(f"{fn.name()}.c", {"with_header": False})
    cg.add(fn)
    src = cg.dump() + f"/* {opt} */\n"
    try:
        return ca.external(fn.name(), str(cached_library(src, "sto_fn", opt)))
    except (OSError, RuntimeError):
        return fn


class _Steps:
    """Step derivatives of one system, evaluated for M steps at once.

    Compiled C (CasADi code generation, one compile per system model, cached on disk)
    where a C compiler is available, else CasADi's virtual machine (same numbers, slower).
    A model with a ``rhs_symbolic_key`` finds its cached libraries through
    :mod:`sto.core.libindex` without CasADi (:meth:`load`).
    """

    def __init__(self, system, index_key: str | None = None):
        self.n, self.m = system.n, system.m
        self.fw, self.fww = _step_expressions(system)
        # a model may ask for cheaper optimisation levels, per function: the singular-arc
        # Hessian step (sto.core.singular_arc) is ~74k lines of C
        opt = getattr(system, "compile_opt", "-O2")
        fns = [self.fw, self.fww]
        self.fstep = _step_function(system) if getattr(system, "compile_flow", False) else None
        if self.fstep is not None:
            fns.append(self.fstep)
        libs = _compile_libraries(fns, self.n, self.m, opt)
        self.compiled = None if libs is None else [_bind_steps(lib, nm) for nm, lib in libs]
        if libs is not None:
            entry = {
                "functions": [nm for nm, _ in libs],
                "libraries": [lib.name for _, lib in libs],
            }
            libindex.record(index_key, entry)

    @staticmethod
    def index_key(system) -> str | None:
        """The :mod:`sto.core.libindex` key of the step libraries of ``system`` (None
        without a ``rhs_symbolic_key``)."""
        flags = (getattr(system, "compile_opt", "-O2"), getattr(system, "compile_flow", False))
        flags += (MERGE, LANES, LANES_MAX_LINES, FLAGS)
        own = system.rhs_symbolic_key()
        return libindex.index_key("steps", type(system), own, system.n, system.m, *flags)

    @classmethod
    def load(cls, system) -> _Steps:
        """The steps of ``system`` from the libraries indexed under its key, else built
        (through CasADi, and indexed)."""
        key = cls.index_key(system)
        entry = libindex.lookup(key)
        if entry is None:
            return cls(system, key)
        self = cls.__new__(cls)
        self.n, self.m = system.n, system.m
        pairs = zip(entry["functions"], entry["libraries"], strict=True)
        try:
            self.compiled = [_bind_steps(cache_dir() / lib, nm) for nm, lib in pairs]
        except (OSError, AttributeError):  # a library that does not load: built again
            return cls(system, key)
        self._system = system  # the CasADi functions, built only if asked for
        return self

    def __getattr__(self, name):
        # fw, fww, fstep of a _Steps loaded from the index: CasADi builds them on demand
        if name in ("fw", "fww", "fstep") and "_system" in self.__dict__:
            system = self.__dict__["_system"]
            self.fw, self.fww = _step_expressions(system)
            flow = getattr(system, "compile_flow", False)
            self.fstep = _step_function(system) if flow else None
            return self.__dict__[name]
        raise AttributeError(name)

    def _run(self, k, X, U, H, L, nout):
        M = len(H)
        if self.compiled is not None:
            X, U, H, L = _f(X), _f(U), _f(H), _f(L)
            out = np.empty((M, nout))
            if self.compiled[k](M, _ptr(X), _ptr(U), _ptr(H), _ptr(L), _ptr(out)):
                raise FloatingPointError("RK4 step derivatives failed")
            return out
        fn = self.fww if k else self.fw  # CasADi's virtual machine
        args = (X.T, U.T, H[None, :]) + ((L.T,) if k else ())
        return np.asarray(fn.map(M)(*args)).T

    def flow(self, x0, U, H) -> np.ndarray:
        """States (M + 1, n) of M consecutive RK4 steps from x0, controls U (M, m), step
        lengths H (M,) (for models built with ``compile_flow``)."""
        M = len(H)
        if self.compiled is not None:
            x0, U, H = _f(x0), _f(U), _f(H)
            out = np.empty((M + 1, self.n))
            if self.compiled[2](M, _ptr(x0), _ptr(U), _ptr(H), _ptr(x0), _ptr(out)):
                raise FloatingPointError("RK4 steps failed")
            return out
        out = [np.asarray(x0, float)]
        for j in range(M):
            out.append(np.asarray(self.fstep(out[-1], U[j], H[j])).ravel())
        return np.array(out)

    def jacobians(self, X, U, H):
        """(M, n + 1, n): [j, a, i] = d S_i / d w_a at step j."""
        n = self.n
        out = self._run(0, X, U, H, X, n * (n + 1))
        return out.reshape(len(H), n + 1, n)

    def hessians(self, X, U, H, L):
        """(M, n + 1, n + 1): d^2 (lam_{j+1}^T S) / dw^2 at step j."""
        n1 = self.n + 1
        return self._run(1, X, U, H, L, n1 * n1).reshape(len(H), n1, n1)


def _steps(system) -> _Steps:
    """The :class:`_Steps` of ``system``, built once per model (cached on the instance
    and, by ``symbolic_key``, across instances of the same model)."""
    own = system.rhs_symbolic_key()
    if own is None:
        if "_sto_steps" not in system.__dict__:
            system.__dict__["_sto_steps"] = _Steps(system)
        return system.__dict__["_sto_steps"]
    key = (type(system).__module__, type(system).__qualname__, repr(own))
    if key not in _STEPS:
        _STEPS[key] = _Steps.load(system)
    return _STEPS[key]


_STEPS: dict = {}


def _terminal_function(problem: Problem):
    """The function (xf, p0, nu, lam0) -> (Hessian of nu^T Psi in (xf, p0), Hessian of
    lam0^T x0(p0) in p0), and the symbolic (Psi, Psi_x, Psi_p0) for checks; cached on
    the problem and, by its ``symbolic_key``, across problems of the same class (a sweep
    or an atlas builds a new problem for every solve: building these costs more than a
    Newton iteration). The first is compiled C where a process finds it in
    :mod:`sto.core.libindex` (no CasADi in a warm solve), else CasADi's virtual machine
    (:class:`_Buffered`), the same numbers."""
    cache = problem.__dict__.setdefault("_sto_second_order", {})
    if "terminal" in cache:
        return cache["terminal"]
    own = problem.symbolic_key()
    key = None if own is None else (type(problem).__module__, type(problem).__qualname__, own)
    if key is not None and key in _TERMINALS:
        _TERMINALS.move_to_end(key)
        cache["terminal"] = _TERMINALS[key]
        return cache["terminal"]
    cache["terminal"] = _indexed_terminal(problem, own)
    if key is not None:
        _TERMINALS[key] = cache["terminal"]
        if len(_TERMINALS) > TERMINALS_KEPT:
            _TERMINALS.popitem(last=False)  # the least recently used
    return cache["terminal"]


TERMINALS_KEPT = 256  # terminal functions shared across problems (a bisection makes many D)
_TERMINALS: collections.OrderedDict = collections.OrderedDict()
# terminal libraries a process compiles and indexes: the first it needs (the one the next
# warm solve of the same problem loads without CasADi); a sweep's further problems, each
# its own key, stay on CasADi's virtual machine rather than pay a compile each
TERMINAL_COMPILES = 1
_terminal_compiles = [0]


def _indexed_terminal(problem: Problem, own):
    """:func:`_terminal_function`'s pair for a problem not cached in this process."""
    n, k1, q = problem.system.n, problem.k1, problem.q
    ikey = libindex.index_key("terminal", type(problem), own, n, k1, q)
    entry = libindex.lookup(ikey)
    if entry is not None:
        try:
            return _CompiledTerminal(entry, problem), _LazyCheck(problem)
        except (OSError, AttributeError):
            pass  # a library that does not load: built again below
    term, check = _build_terminal(problem)
    if ikey is None or _terminal_compiles[0] >= TERMINAL_COMPILES:
        return term, check
    _terminal_compiles[0] += 1
    entry = _compile_terminal(term.fn)
    if entry is None:
        return term, check
    libindex.record(ikey, entry)
    return _CompiledTerminal(entry, problem, term.fn), check


# a CasADi function called once on dense arrays: arg[i], res[i] as its buffers
_CALL = """
int {name}_eval(const double** arg, double** res) {{
  const casadi_real* a[{sz_arg}]; casadi_real* r[{sz_res}];
  casadi_int iw[{sz_iw}]; casadi_real w[{sz_w}];
  int i;
  for (i = 0; i < {n_in}; ++i) a[i] = arg[i];
  for (i = 0; i < {n_out}; ++i) r[i] = res[i];
  return {name}(a, r, iw, w, 0);
}}
"""


def _compile_terminal(fn, opt: str = "-O2") -> dict | None:
    """The index entry of ``fn`` compiled to C (the library, the sizes of its arguments
    and the shapes of its results), or None where no C compiler works."""
    import casadi as ca

    cg = ca.CodeGenerator("sto_terminal.c", {"with_header": False})
    cg.add(fn)
    src = cg.dump() + _CALL.format(
        name=fn.name(),
        sz_arg=max(fn.sz_arg(), 1),
        sz_res=max(fn.sz_res(), 1),
        sz_iw=fn.sz_iw() + 1,
        sz_w=fn.sz_w() + 1,
        n_in=fn.n_in(),
        n_out=fn.n_out(),
    )
    src += f"/* {opt} */\n"
    try:
        lib = cached_library(src, "sto_terminal", opt)
    except OSError:  # no compiler, or it failed (ccache.CompileError)
        return None
    return {
        "libraries": [lib.name],
        "name": fn.name(),
        "numel_in": [fn.numel_in(i) for i in range(fn.n_in())],
        "shapes_out": [list(fn.size_out(i)) for i in range(fn.n_out())],
    }


class _CompiledTerminal:
    """A terminal function of :func:`_terminal_function` compiled to C (CasADi's code of
    the same expressions, the operations of its virtual machine in the same order) and
    called through ctypes on buffers bound once: the interface and the numbers of
    :class:`_Buffered`. ``fn`` (the CasADi function) is built only if asked for."""

    def __init__(self, entry: dict, problem: Problem, fn=None):
        import ctypes

        self._problem, self._fn = problem, fn
        self.args = [np.zeros(k) for k in entry["numel_in"]]
        self.shapes = [tuple(s) for s in entry["shapes_out"]]
        self.res = [np.zeros(r * c) for r, c in self.shapes]
        self._arg = (ctypes.c_void_p * max(len(self.args), 1))(*(a.ctypes.data for a in self.args))
        self._res = (ctypes.c_void_p * max(len(self.res), 1))(*(r.ctypes.data for r in self.res))
        call = getattr(
            ctypes.CDLL(str(cache_dir() / entry["libraries"][0])), entry["name"] + "_eval"
        )
        call.argtypes, call.restype = [ctypes.c_void_p, ctypes.c_void_p], ctypes.c_int
        self._call = call

    @property
    def fn(self):
        """The CasADi function compiled here (built from the problem on first use)."""
        if self._fn is None:
            self._fn = _build_terminal(self._problem)[0].fn
        return self._fn

    def __call__(self, *args) -> list[np.ndarray]:
        for a, v in zip(self.args, args, strict=True):
            a[:] = np.ravel(v)
        if self._call(self._arg, self._res):
            raise FloatingPointError("terminal second derivatives failed")
        return [r.reshape(s, order="F").copy() for r, s in zip(self.res, self.shapes, strict=True)]


class _LazyCheck:
    """The check function of :func:`_build_terminal`, built (through CasADi) on first call."""

    def __init__(self, problem: Problem):
        self._problem, self._check = problem, None

    def __call__(self, *args):
        if self._check is None:
            self._check = _build_terminal(self._problem)[1]
        return self._check(*args)


def _build_terminal(problem: Problem):
    """The functions of :func:`_terminal_function`, built from the symbolic Psi and x0."""
    import casadi as ca

    n, k1, q = problem.system.n, problem.k1, problem.q
    xf, p0 = ca.SX.sym("xf", n), ca.SX.sym("p0", k1)
    nu, lam0 = ca.SX.sym("nu", q), ca.SX.sym("lam0", n)
    psi = ca.vec(problem.terminal_symbolic(xf, p0))
    x0 = ca.vec(problem.initial_state_symbolic(p0))
    v = ca.vertcat(xf, p0)
    Hv = ca.hessian(ca.dot(nu, psi), v)[0]
    H0 = ca.hessian(ca.dot(lam0, x0), p0)[0] if k1 else ca.SX(0, 0)
    fn = ca.Function("terminal_d2", [xf, p0, nu, lam0], [ca.densify(Hv), ca.densify(H0)])
    check = ca.Function("terminal_d1", [xf, p0], [psi, ca.jacobian(psi, xf), ca.jacobian(psi, p0)])
    return _Buffered(fn), check


class _Buffered:
    """A CasADi function of dense vectors called through its buffer interface
    (``Function.buffer``): the arguments and results stay NumPy arrays bound once, so a
    call costs a small fraction of ``fn(...)``, which converts every argument and result
    (the terminal Hessian is evaluated once per Newton iteration; benchmarks/RESULTS.md,
    'Measurements behind the solver's rules').
    The numbers are those of ``fn(...)``: the same evaluation of the same expressions."""

    def __init__(self, fn):
        self.fn = fn
        self.buf, self.eval = fn.buffer()
        self.args = [np.zeros(fn.numel_in(i)) for i in range(fn.n_in())]
        self.res = [np.zeros(fn.numel_out(i)) for i in range(fn.n_out())]
        for i, a in enumerate(self.args):
            self.buf.set_arg(i, memoryview(a))
        for i, r in enumerate(self.res):
            self.buf.set_res(i, memoryview(r))
        self.shapes = [fn.size_out(i) for i in range(fn.n_out())]

    def __call__(self, *args) -> list[np.ndarray]:
        for a, v in zip(self.args, args, strict=True):
            a[:] = np.ravel(v)
        self.eval()
        return [r.reshape(s, order="F").copy() for r, s in zip(self.res, self.shapes, strict=True)]
