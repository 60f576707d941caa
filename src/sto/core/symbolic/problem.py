"""Boundary conditions written once, Eqs (7)-(8): x(t0) = x0(p0) and Psi(x(tf), p0) = 0.

:class:`SymbolicProblem` takes both as CasADi expressions of the k1 free initial values
p0 (Eq. 7) and the end state; their Jacobians are derived by CasADi, and the same
expressions serve the second derivatives of :mod:`sto.core.second_order`.
:func:`fixed_endpoints` builds the common shapes: every component fixed at both ends
(rest to rest), free final components, free initial components.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Mapping, Sequence
from types import SimpleNamespace

import numpy as np

from sto.core.codegen import _Buffered
from sto.core.problem import Problem
from sto.core.symbolic.kernels import load_points
from sto.core.symbolic.trace import Untraceable, trace_key
from sto.core.system import BangBangSystem
from sto.errors import InputError, check_number

__all__ = ["SymbolicProblem", "fixed_endpoints"]


def _column(value, size: int | None, what: str):
    """A CasADi column (of ``size``, if given) from an expression or a list of scalars."""
    import casadi as ca

    v = ca.vec(ca.vertcat(*value) if isinstance(value, list | tuple) else ca.SX(value))
    if size is not None and v.shape != (size, 1):
        raise ValueError(f"{what} must have {size} components, got shape {v.shape}")
    return v


class SymbolicProblem(Problem):
    """A minimum-time problem (Eqs 7-9) from symbolic boundary conditions.

    Parameters
    ----------
    system : the bang-bang system (a :class:`SymbolicSystem` or any system with
        ``rhs_symbolic``).
    x0 : callable ``x0(p0)`` of a CasADi symbol p0 (k1,) returning x(t0) (n,), Eq. (7);
        or the n numbers of a fixed initial state (k1 = 0).
    psi : callable ``psi(xf, p0)`` of CasADi symbols returning the q terminal
        conditions Psi = 0, Eq. (8).
    free_names : names of the k1 free initial values p0.
    psi_names : names of the q conditions (default ``psi[i]``).
    free0 : (k1,) default values of p0 (default zeros), the start of a guess without
        them and of the search.
    rough_tf : time scale of the no-guess search's starts (time units).
    kind : the problem's name in records.
    """

    def __init__(
        self,
        system: BangBangSystem,
        x0: Callable | Sequence[float],
        psi: Callable,
        free_names: Sequence[str] = (),
        psi_names: Sequence[str] | None = None,
        free0: Sequence[float] | None = None,
        rough_tf: float = 1.0,
        kind: str = "symbolic",
    ):
        self.system = system
        self.kind = str(kind)
        self.free_names = tuple(str(s) for s in free_names)
        n, k1 = system.n, self.k1
        if not callable(x0):
            values = list(x0)
            x0 = lambda p0: values  # noqa: E731
        self._user = (x0, psi)
        self._ca = None  # the CasADi functions, built where needed (_casadi)
        self._compiled = None  # x0, Psi and their Jacobians compiled (_points)
        try:  # keys without CasADi where x0 and psi are arithmetic (sto.core.symbolic.trace)
            kx, _, deps = trace_key(x0, {"p0": k1}, n, "x0(p0)")
            if k1 and "p0" not in deps:
                raise Untraceable("x0(p0) does not read p0")  # CasADi's build says so
            kp, q, _ = trace_key(psi, {"xf": n, "p0": k1}, None, "psi(xf, p0)")
            self._key = hashlib.sha1(f"{n} {k1} {kx} {kp}".encode()).hexdigest()
        except Untraceable:
            c = self._casadi()
            q, self._key = c.q, c.key
        self.psi_names = (
            tuple(f"psi[{i}]" for i in range(q)) if psi_names is None else tuple(psi_names)
        )
        if len(self.psi_names) != q:
            raise ValueError(f"psi_names: {q} names, one per terminal condition")
        # no free initial values: x(t0) is one point, evaluated once (every evaluation of
        # the trajectory asks for it)
        self._x0_fixed = None
        free = np.zeros(k1) if free0 is None else np.asarray(free0, float).reshape(-1)
        if free.shape != (k1,):
            raise ValueError(f"free0: {k1} numbers, one per free initial value")
        self._free0 = np.array(
            [check_number(nm, v) for nm, v in zip(self.free_names, free, strict=True)]
        )
        self._rough_tf = check_number("rough_tf", rough_tf, lo=0.0, lo_open=True)

    def _casadi(self) -> SimpleNamespace:
        """x0(p0) and Psi by CasADi (Eqs 7-8), built once: the functions ``x0``, ``psi``,
        the point functions ``points`` (values and Jacobians), ``q`` and the hash ``key``
        of the expressions."""
        if self._ca is None:
            import casadi as ca

            n, k1 = self.system.n, self.k1
            x0, psi = self._user
            p0, xf = ca.SX.sym("p0", k1), ca.SX.sym("xf", n)
            X0 = _column(x0(p0), n, "x0(p0)")
            if k1 and not ca.depends_on(X0, p0):
                raise ValueError("x0(p0) does not depend on the free initial values")
            PSI = _column(psi(xf, p0), None, "psi(xf, p0)")
            d0 = ca.Function("sto_x0_d", [p0], [ca.densify(X0), ca.densify(ca.jacobian(X0, p0))])
            d1 = ca.Function(
                "sto_psi_d",
                [xf, p0],
                [
                    ca.densify(PSI),
                    ca.densify(ca.jacobian(PSI, xf)),
                    ca.densify(ca.jacobian(PSI, p0)),
                ],
            )
            self._ca = SimpleNamespace(
                x0=ca.Function("sto_x0", [p0], [X0]),  # Eq. (7)
                psi=ca.Function("sto_psi", [xf, p0], [PSI]),  # Eq. (8)
                points=[d0, d1],
                q=PSI.shape[0],
                key=hashlib.sha1(f"{n} {k1} {X0} {PSI}".encode()).hexdigest(),
            )
        return self._ca

    def _points(self):
        """(x0, d x0 / d p0) and (Psi, Psi_x, Psi_p0) at one point: compiled where
        :func:`sto.core.symbolic.kernels.load_points` finds or builds them, else by
        CasADi's virtual machine (the same numbers)."""
        if self._compiled is None:
            n, k1, q = self.system.n, self.k1, self.q
            self._compiled = load_points(
                self, ("symbolic_problem", n, k1, q), lambda: self._casadi().points
            ) or [_Buffered(fn) for fn in self._casadi().points]
        return self._compiled

    def __repr__(self) -> str:
        return f"SymbolicProblem({self.system!r}, free={self.free_names}, psi={self.psi_names})"

    def initial_state(self, p0):
        """x(t0) and d x(t0) / d p0, (n,) and (n, k1): Eq. (7)."""
        if self._x0_fixed is None and not self.k1:
            self._x0_fixed = self._points()[0](np.zeros(0))
        if self._x0_fixed is not None:
            x0, dx0 = self._x0_fixed
            return x0.reshape(-1).copy(), dx0.copy()  # copies: the caller may write
        x0, dx0 = self._points()[0](p0)
        return x0.ravel(), dx0

    def terminal(self, xf, p0):
        """Psi (q,), Psi_x (q, n) and Psi_p0 (q, k1): Eq. (8)."""
        psi, Px, Pp = self._points()[1](xf, p0)
        return psi.ravel(), Px, Pp

    def initial_state_symbolic(self, p0):
        """x(t0) of Eq. (7) for a CasADi symbol p0."""
        return self._casadi().x0(p0)

    def terminal_symbolic(self, xf, p0):
        """Psi of Eq. (8) for CasADi symbols xf, p0."""
        return self._casadi().psi(xf, p0)

    def symbolic_key(self):
        """The hash of the x0 and Psi expressions: equal problems share their compiled
        terminal second derivatives."""
        return self._key

    def default_free(self):
        """The given defaults of the free initial values (``free0``)."""
        return self._free0.copy()

    def rough_tf(self):
        """The given time scale of the search (``rough_tf``)."""
        return self._rough_tf

    def describe(self):
        """The problem's name and its condition names, as record keys."""
        return {"problem": self.kind, "free": list(self.free_names), "psi": list(self.psi_names)}


def fixed_endpoints(
    system: BangBangSystem,
    x0: Sequence[float | None],
    xf: Sequence[float | None],
    free_initial: Mapping[str, float] | Sequence[str] = (),
    free_final: Sequence[bool] | None = None,
    rough_tf: float = 1.0,
    kind: str = "fixed_endpoints",
) -> SymbolicProblem:
    """The common end-point problem in one call: x(t0) given, x(tf) given where fixed.

    Parameters
    ----------
    system : the bang-bang system (n states).
    x0 : (n,) initial state; an entry of a free initial component is its default (or
        None: the default then comes from ``free_initial``, else 0).
    xf : (n,) final state; None entries are free (no terminal condition).
    free_initial : names of the free initial components (Eq. 7), or a mapping name ->
        default value; they become the free values p0, named ``<state>0``.
    free_final : optional (n,) mask, True where the final component is free (the
        alternative to None entries of ``xf``).
    rough_tf : time scale of the no-guess search.

    Returns
    -------
    SymbolicProblem
        Psi = x_i(tf) - xf_i for every fixed final component i (Eq. 8).
    """
    names = system.state_names
    n = system.n
    if len(x0) != n or len(xf) != n:
        raise InputError("x0/xf", f"give {n} values each, one per state {names}")
    free_final = [v is None for v in xf] if free_final is None else list(map(bool, free_final))
    if len(free_final) != n:
        raise InputError("free_final", f"{n} flags, one per state")
    defaults = dict(free_initial) if isinstance(free_initial, Mapping) else {}
    free = list(free_initial)
    unknown = [s for s in free if s not in names]
    if unknown:
        raise InputError("free_initial", f"not a state of {names}", unknown)
    idx = [names.index(s) for s in free]
    start = []
    for i, v in enumerate(x0):
        if v is None and i not in idx:
            raise InputError("x0", f"{names[i]}(0) is neither given nor free")
        start.append(None if v is None else check_number(f"x0[{i}]", v))
    free0 = [
        defaults.get(s, start[i] if start[i] is not None else 0.0)
        for s, i in zip(free, idx, strict=True)
    ]
    fixed = [i for i in range(n) if not free_final[i]]
    target = {i: check_number(f"xf[{i}]", xf[i]) for i in fixed}
    if not fixed:
        raise InputError("xf", "no final component is fixed: nothing to reach")

    def initial(p0):  # Eq. (7): the free components are p0, the rest fixed
        out = [0.0 if v is None else v for v in start]
        for j, i in enumerate(idx):
            out[i] = p0[j]
        return out

    def terminal(x, p0):  # Eq. (8)
        return [x[i] - target[i] for i in fixed]

    def label(i):
        return f"{names[i]}(tf)" if target[i] == 0 else f"{names[i]}(tf) - {target[i]:g}"

    return SymbolicProblem(
        system,
        initial,
        terminal,
        free_names=[f"{s}0" for s in free],
        psi_names=[label(i) for i in fixed],
        free0=free0,
        rough_tf=rough_tf,
        kind=kind,
    )
