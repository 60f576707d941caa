"""Exact first and second derivatives of the discrete switch-time map, and the SSC.

The solver's map z -> Psi(z) (:func:`sto.core.simulate.evaluate`) is a composition of
classical RK4 steps x_{j+1} = S(x_j, h_j; u_j) on the step nodes of
:func:`sto.core.system.substeps`: arc boundaries (the switch times, Eq. 6) and the nodes
m tf / N of the uniform grid. Every step length h_j is an affine function of z (a
switch time, tf, or a grid node m tf / N), so with the grid count N fixed the map is
smooth and its derivatives follow by the chain rule through the steps:

    D_{j+1} = S_x D_j + S_h dh_j / dz                         (Eq. 23 for the discrete map)
    lambda_j = S_x^T lambda_{j+1},  lambda_N = Psi_x^T nu      (Eqs 10 and 15, discrete)
    d^2 L / dz^2 = sum_j W_j^T [lambda_{j+1}^T S_ww] W_j + terminal and initial terms

with L = tf + nu^T Psi the Lagrangian of the switch-time problem (Eq. 27), D_j = dx_j/dz,
W_j = d(x_j, h_j)/dz and S_ww the second derivative of one RK4 step in (x, h). The step
derivatives S_x, S_h, S_ww come from CasADi's automatic differentiation of the RK4 step of
the system's symbolic right-hand side (:meth:`BangBangSystem.rhs_symbolic`), so they are
exact for the discrete map (no finite differences, no hand-typed second derivatives).

:func:`ssc` checks the second-order sufficient conditions of the induced optimization
problem (Agrachev, Stefani & Zezza 2002; Maurer & Osmolovskii 2004): the Hessian of L
restricted to the tangent space {dz : A dz = 0} of the terminal conditions is positive
definite, at distinct (non-coalescing) switches. Together with the first-order
conditions and the strict bang-bang property of the switching functions this makes the
bang-bang extremal a strict (strong) local minimum.
"""

from __future__ import annotations

import collections
import subprocess
from dataclasses import asdict, dataclass

import numpy as np

from sto.core import kernels, libindex
from sto.core.ccache import cache_dir, cached_library
from sto.core.constants import MERGE_TOL
from sto.core.linalg import lstsq
from sto.core.problem import Problem
from sto.core.simulate import Structure, schedule
from sto.core.status import Verdict

__all__ = ["SecondOrder", "SSC", "derivatives", "ssc", "attach_ssc", "SSC_TOL"]

SSC_TOL = 1e-7  # smallest reduced eigenvalue counted as positive, relative to max |eig|


# -- the RK4 step and its derivatives, by CasADi ------------------------------------------
def _step_expressions(system):
    """CasADi functions of one RK4 step x_{j+1} = S(x, h; u) of ``system``.

    ``step_w(x (n), u (m), h) -> S_w`` (n (n + 1),): the Jacobian in w = (x, h), column
    by column; ``step_ww(x, u, h, lam (n)) -> d^2 (lam^T S) / dw^2`` ((n + 1)^2,).
    """
    import casadi as ca

    n, m = system.n, system.m
    x, u, h, lam = ca.SX.sym("x", n), ca.SX.sym("u", m), ca.SX.sym("h"), ca.SX.sym("lam", n)
    S = _rk4_step(system, x, u, h)
    w = ca.vertcat(x, h)
    step_w = ca.Function("sto_step_w", [x, u, h], [ca.densify(ca.vec(ca.jacobian(S, w)))])
    Hw = ca.hessian(ca.dot(lam, S), w)[0]
    step_ww = ca.Function("sto_step_ww", [x, u, h, lam], [ca.densify(ca.vec(Hw))])
    return step_w, step_ww


def _step_function(system):
    """The RK4 step itself, ``sto_step(x (n), u (m), h) -> S`` (n,), for the sequential
    integration of :meth:`_Steps.flow`."""
    import casadi as ca

    x, u, h = ca.SX.sym("x", system.n), ca.SX.sym("u", system.m), ca.SX.sym("h")
    return ca.Function("sto_step", [x, u, h], [_rk4_step(system, x, u, h)])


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
    while its step and Jacobian stay at -O1 (sto.core.singular_arc). The level changes the
    speed only: no flag here allows floating-point contraction or reassociation."""
    libs = _compile_libraries(functions, n, m, opt, sequential)
    return None if libs is None else [_bind_steps(lib, name) for name, lib in libs]


def _compile_libraries(functions, n: int, m: int, opt, sequential=("sto_step",)):
    """The libraries of :func:`_compile`: [(function name, library path)], or None."""
    import casadi as ca

    out = []
    for fn in functions:
        level = opt.get(fn.name(), "-O2") if isinstance(opt, dict) else opt
        cg = ca.CodeGenerator("sto_steps.c", {"with_header": False})
        cg.add(fn)
        src = cg.dump() + (_FLOW if fn.name() in sequential else _WRAPPER).format(
            name=fn.name(),
            sz_arg=max(fn.sz_arg(), 4),
            sz_res=max(fn.sz_res(), 1),
            sz_iw=fn.sz_iw() + 1,
            sz_w=fn.sz_w() + 1,
            n=n,
            m=m,
            nout=fn.size1_out(0),
        )
        src += f"/* {level} */\n"
        try:
            out.append((fn.name(), cached_library(src, "sto_steps", level)))
        except (OSError, subprocess.CalledProcessError):
            return None
    return out


def _bind_steps(lib, name: str):
    """The loop ``{name}_many`` of the library ``lib`` (a path), typed for ctypes."""
    import ctypes

    ptr = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
    c = getattr(ctypes.CDLL(str(lib)), f"{name}_many")
    c.argtypes = [ctypes.c_long, ptr, ptr, ptr, ptr, ptr]
    c.restype = ctypes.c_int
    return c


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
    except (OSError, RuntimeError, subprocess.CalledProcessError):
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
        self.compiled = [_bind_steps(cache_dir() / lib, nm) for nm, lib in pairs]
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
            out = np.empty((M, nout))
            if self.compiled[k](M, X, U, H, L, out):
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
            out = np.empty((M + 1, self.n))
            if self.compiled[2](M, x0, U, H, x0, out):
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
    except (OSError, subprocess.CalledProcessError):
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


# -- recursions through the steps (compiled: a few hundred small products) -------------
def _forward_w(D0, Sw, dh):
    """D_{j+1} = S_x D_j + S_h dh_j through the steps: (W, D_M), W_j = d(x_j, h_j)/dz
    (M, n + 1, nz) (:func:`sto.core.kernels.core_numba.forward_w`, or its C twin)."""
    return kernels.core().forward_w(D0, Sw, dh)


def _backward_w(lamN, Sw):
    """lambda_j = S_x^T lambda_{j+1}: (M + 1, n) adjoints of the step nodes
    (:func:`sto.core.kernels.core_numba.backward_w`, or its C twin)."""
    return kernels.core().backward_w(lamN, Sw)


@dataclass
class SecondOrder:
    """Exact derivatives of the discrete map at one z (all times in time units).

    ``psi`` (q,), ``A`` (q, nz) dPsi/dz, ``nu`` (q,) the multipliers used, ``grad``
    (nz,) dL/dz and ``hess`` (nz, nz) d^2 L/dz^2 of L = tf + nu^T Psi, ``dxf`` (n, nz)
    dx(tf)/dz, ``n_steps`` the number of RK4 steps M; on the M + 1 step nodes:
    ``nodes`` their times, ``states`` x_j, ``adjoints`` lambda_j (the costates of the
    discrete map for this nu, Eq. 10 discrete) and ``node_arc`` the arc of the step
    ending there (node 0: arc 0).
    """

    z: np.ndarray
    psi: np.ndarray
    A: np.ndarray
    nu: np.ndarray
    grad: np.ndarray
    hess: np.ndarray
    dxf: np.ndarray
    n_steps: int
    nodes: np.ndarray | None = None
    states: np.ndarray | None = None
    adjoints: np.ndarray | None = None
    node_arc: np.ndarray | None = None


def _node_derivatives(structure: Structure, sched, T, arc, tf: float, nz: int):
    """dh_j/dz (M, nz) of the step lengths: each node is a switch time, tf or m tf / N."""
    K = len(sched.times) - 1
    # dtimes[k]: d(arc boundary k)/dz as the index of the z entry it equals (-1: none,
    # t = 0); boundary K is tf, the last entry
    dtimes = np.full(K + 1, -1, dtype=np.int64)
    dtimes[K] = nz - 1
    dtimes[1:K] = sched.event_z
    times = np.asarray(sched.times, float)
    return kernels.core().node_derivatives_kernel(dtimes, times, T, arc, tf, nz)


def derivatives(
    problem: Problem,
    structure: Structure,
    z: np.ndarray,
    n_grid: int,
    nu: np.ndarray | None = None,
) -> SecondOrder:
    """Exact Jacobian of Psi and Hessian of L = tf + nu^T Psi for the discrete map.

    Parameters
    ----------
    problem, structure : the switch-time problem (:mod:`sto.core.simulate`).
    z : (nz,) switch times, free initial states, tf.
    n_grid : number N of grid steps over [0, tf] (held fixed, as in the solve).
    nu : (q,) multipliers of Psi; default the least-squares solution of
        e_tf + A^T nu = 0 (Eq. 27).

    Returns
    -------
    SecondOrder
    """
    system = problem.system
    z = np.asarray(z, float)
    nz, n, k1 = structure.nz, system.n, structure.k1
    nsw = structure.n_switch
    sched = schedule(structure, z)
    _, p0, tf = structure.split(z)
    x0, dx0 = problem.initial_state(p0)
    U = sched.signs * system.bounds
    T, X, arc = system.nodes_arcs(x0, sched.times, U, tf / n_grid)
    M = len(T) - 1
    a = arc[1:]
    dh = _node_derivatives(structure, sched, T, arc, tf, nz)
    steps = _steps(system)
    Xs = np.ascontiguousarray(X[:-1])
    Us = np.ascontiguousarray(U[a], dtype=float)
    Hs = np.ascontiguousarray(np.diff(T))
    Sw = steps.jacobians(Xs, Us, Hs)  # [j, a, i] = dS_i / dw_a
    D0 = np.zeros((n, nz))
    D0[:, nsw : nsw + k1] = dx0
    W, DM = _forward_w(D0, Sw, dh)  # W_j = d(x_j, h_j)/dz, D_M = dx_M/dz
    dp = np.zeros((k1, nz))
    dp[:, nsw : nsw + k1] = np.eye(k1)
    term, _ = _terminal_function(problem)
    psi, Px, Pp = problem.terminal(X[-1], p0)  # Eq. (8)
    A = Px @ DM + Pp @ dp
    e = np.zeros(nz)
    e[-1] = 1.0
    if nu is None:
        nu = lstsq(A.T, -e)
    nu = np.asarray(nu, float)
    lam = _backward_w(np.ascontiguousarray(Px.T @ nu), Sw)
    Hv, H0 = term(X[-1], p0, nu, lam[0])
    Hw = steps.hessians(Xs, Us, Hs, np.ascontiguousarray(lam[1:]))  # lambda_{j+1}^T S_ww
    HW = np.matmul(Hw, W)  # (M, n + 1, nz)
    hess = W.reshape(-1, nz).T @ HW.reshape(-1, nz)  # sum_j W_j^T Hw_j W_j
    V = np.concatenate([DM, dp])
    hess += V.T @ Hv @ V
    if k1:
        hess += dp.T @ H0 @ dp
    hess = 0.5 * (hess + hess.T)
    return SecondOrder(z, psi, A, nu, e + A.T @ nu, hess, DM, M, T, X, lam, arc)


@dataclass
class SSC:
    """Second-order sufficient conditions of the switch-time problem at one z.

    ``min_eigenvalue``: smallest eigenvalue of Z^T (d^2 L/dz^2) Z, Z an orthonormal basis
    of the tangent space {A dz = 0} (dimension ``tangent_dim``), in units of 1/time;
    ``verdict``: "holds", "fails" (an eigenvalue <= -tol: a direction of negative
    curvature, a saddle or maximum of the switch-time problem) or "undecided" (with the
    ``reason``); ``kkt_residual``: |dL/dz| with the exact derivatives.
    """

    min_eigenvalue: float
    max_eigenvalue: float
    tangent_dim: int
    verdict: Verdict
    reason: str
    kkt_residual: float
    min_switch_gap: float

    @property
    def holds(self) -> bool:
        """True when the second-order sufficient conditions hold."""
        return self.verdict == Verdict.HOLDS

    def to_dict(self) -> dict:
        """The verdict and its numbers as a JSON-ready dict."""
        return dict(asdict(self), verdict=str(self.verdict))


def reduced_hessian(A: np.ndarray, hess: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hessian restricted to the kernel of the constraint Jacobian.

    Parameters
    ----------
    A : (q, nz) dPsi/dz.
    hess : (nz, nz) Hessian of the Lagrangian.

    Returns
    -------
    Z : (nz, nz - rank A) orthonormal basis of {A dz = 0} (QR of A^T; SVD if A is
        rank-deficient).
    R : (nz - rank A, nz - rank A) Z^T hess Z.
    """
    nz = hess.shape[0]
    if not A.size:
        return np.eye(nz), hess
    Q, Rq = np.linalg.qr(A.T, mode="complete")
    d = np.abs(np.diag(Rq))
    rank = int(np.count_nonzero(d > 1e-12 * max(float(d.max()), 1e-300)))  # d: not empty
    if rank < min(A.shape):  # rank-deficient Jacobian: the SVD decides the kernel
        from scipy.linalg import null_space  # rare: not imported by every solve (~0.3 s)

        Z = null_space(A)
    else:
        Z = Q[:, rank:]
    return Z, Z.T @ hess @ Z


def ssc(
    problem: Problem,
    structure: Structure,
    z: np.ndarray,
    n_grid: int,
    tol: float = SSC_TOL,
    second: SecondOrder | None = None,
) -> SSC:
    """Check the SSC of the induced optimization problem (Maurer-Osmolovskii form).

    The Hessian of L = tf + nu^T Psi (exact for the discrete map, :func:`derivatives`) is
    restricted to the tangent space of the terminal conditions; positive definite there,
    with distinct switches, is "holds". An eigenvalue below -tol max|eig| is "fails";
    between the two, or at coalescing switches, "undecided".

    Parameters
    ----------
    problem, structure : the switch-time problem.
    z : (nz,) switch times, free initial states, tf (time units).
    n_grid : number N of RK4 grid steps over [0, tf].
    tol : relative tolerance of the eigenvalue test (:data:`SSC_TOL`).
    second : the :class:`SecondOrder` at ``z`` if already computed (Newton-KKT's last).

    Returns
    -------
    SSC
        Verdict, reason, smallest and largest reduced eigenvalue (1/time), tangent
        dimension nz - q, the KKT residual and the smallest gap between switches.
    """
    so = second if second is not None else derivatives(problem, structure, z, n_grid)
    gaps = [np.diff(s) for s in structure.split(np.asarray(z, float))[0] if len(s) > 1]
    gap = float(min((float(np.min(g)) for g in gaps), default=np.inf))
    _, R = reduced_hessian(so.A, so.hess)
    eig = np.linalg.eigvalsh(R) if R.size else np.array([np.inf])
    lo, hi = float(eig[0]), float(eig[-1])
    scale = max(float(np.max(np.abs(eig))) if R.size else 1.0, 1e-300)
    kkt = float(np.max(np.abs(so.grad)))
    if not R.size:
        verdict, reason = Verdict.HOLDS, "tangent space is {0}: isolated feasible point"
    elif lo > tol * scale:
        verdict, reason = Verdict.HOLDS, "reduced Hessian positive definite"
    elif lo < -tol * scale:
        verdict, reason = Verdict.FAILS, "reduced Hessian has a negative eigenvalue"
    else:
        verdict, reason = Verdict.UNDECIDED, "smallest reduced eigenvalue within tolerance of 0"
    if gap <= MERGE_TOL and verdict == Verdict.HOLDS:
        verdict, reason = Verdict.UNDECIDED, f"switches coalesce (gap {gap:.1e})"
    return SSC(lo, hi, int(R.shape[0]), verdict, reason, kkt, gap)


STRICT_SLOPE = 1e-3  # |dH_ui/dt| tf / max|H_ui| at a switch below this: not strict bang-bang


def switching_slopes(structure: Structure, z: np.ndarray, hist: dict) -> float | None:
    """min over switches of |dH_ui/dt| tf / max|H_ui| (dimensionless), from the backward
    costates of the certificate (``hist`` of :func:`sto.core.pontryagin.certify`).

    A simple switch of a strict bang-bang control has H_ui crossing zero with a nonzero
    slope (Maurer & Osmolovskii); None without switches.
    """
    T, Hu = hist["t"], hist["H_u"]
    tf = float(z[-1])
    out = None
    for i, s in enumerate(structure.split(np.asarray(z, float))[0]):
        scale = max(float(np.max(np.abs(Hu[:, i]))), 1e-300)
        for ts in s:
            k = int(np.clip(np.searchsorted(T, ts), 1, len(T) - 2))
            slope = abs(Hu[k + 1, i] - Hu[k - 1, i]) / max(T[k + 1] - T[k - 1], 1e-300)
            v = slope * tf / scale
            out = v if out is None else min(out, v)
    return out


def attach_ssc(problem: Problem, structure: Structure, ev, cert, hist, second=None) -> None:
    """Fill the second-order fields of ``cert`` (a :class:`sto.core.pontryagin.Certificate`)
    in place: ``ssc``, ``ssc_reason``, ``ssc_min_eigenvalue`` (1/time),
    ``ssc_tangent_dim``, ``switching_slope_min``.

    ``ev`` is the :class:`sto.core.simulate.Evaluation` of the solution, ``hist`` the
    histories of :func:`sto.core.pontryagin.certify`, ``second`` an already computed
    :class:`SecondOrder` at ``ev.z`` (or None).

    The SSC verdict of :func:`ssc` ("holds" / "fails" / "undecided") is downgraded to
    "undecided" where a switching function has (numerically) zero slope at a switch
    (the strict bang-bang property fails) or the system or problem has no symbolic form.
    """
    cert.switching_slope_min = switching_slopes(structure, ev.z, hist)
    try:
        res = ssc(problem, structure, ev.z, ev.extra["n_grid"], second=second)
    except NotImplementedError as exc:
        cert.ssc, cert.ssc_reason = Verdict.UNDECIDED, f"no second derivatives: {exc}"
        return
    cert.ssc, cert.ssc_reason = res.verdict, res.reason
    cert.ssc_min_eigenvalue = res.min_eigenvalue if res.tangent_dim else None
    cert.ssc_tangent_dim = res.tangent_dim
    slope = cert.switching_slope_min
    if res.verdict == Verdict.HOLDS and slope is not None and slope < STRICT_SLOPE:
        cert.ssc = Verdict.UNDECIDED
        cert.ssc_reason = (
            f"reduced Hessian positive definite, but a switching function has slope "
            f"{slope:.1e} at a switch (not strict bang-bang)"
        )
