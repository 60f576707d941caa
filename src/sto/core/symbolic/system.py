"""A bang-bang system from its symbolic right-hand side, with compiled arc kernels.

The user writes f(x, u) of Eq. (6) once, for CasADi symbols; f_x and f_u follow by
automatic differentiation, and the arc integrators of
:class:`sto.core.system.BangBangSystem` are generated from them and compiled to C with
the machinery of :mod:`sto.core.codegen` (CasADi code generation, the system's C
compiler, one library per function cached on disk under ``$STO_CACHE``).

Each kernel is one CasADi RK4 step chained over the steps of the whole trajectory by the
C loops of :mod:`sto.core.symbolic.kernels` (``arcs.c``: the step nodes of
:func:`sto.core.system.substeps` and the steps over them in one call; with
``STO_KERNELS=numba`` the nodes come from their numba twin, the same numbers). The steps
are the operations of the numpy defaults: :meth:`BangBangSystem._rk4`,
:meth:`BangBangSystem._rk4_stm` with the state transition matrix restarted at the
identity on each arc's first step, and the backward RK4 of (x, Lambda) of
:meth:`BangBangSystem.costate_arcs` (Eq. 10). Where no C compiler
works the numpy defaults run instead (the same numbers, slower).
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Sequence
from types import SimpleNamespace

import numpy as np

from sto.core.codegen import _Buffered, _merged, _step_function
from sto.core.symbolic.kernels import Kernels, load_kernels
from sto.core.symbolic.trace import Untraceable, trace_key
from sto.core.system import BangBangSystem

__all__ = ["SymbolicSystem"]


class SymbolicSystem(BangBangSystem):
    """x' = f(x, u), |u_i| <= bounds[i] (Eq. 6), from one CasADi expression.

    Parameters
    ----------
    f : callable ``f(x, u)`` of CasADi symbols x (n,) and u (m,) returning x' (an
        n-vector expression, or a list of n scalar expressions); u holds the control
        values (signs times bounds), as everywhere in :mod:`sto.core`.
    state_names, control_names : the n state and m control names.
    bounds : (m,) positive control bounds.

    The Jacobians f_x and f_u are derived by CasADi. Every ``*_arcs`` kernel,
    :meth:`rhs_many` and :meth:`jac_u_many` run compiled C (built on first use, once per
    model, cached on disk); :meth:`rhs`, :meth:`jac_x`, :meth:`jac_u` of one point run
    CasADi's virtual machine through buffers.
    """

    def __init__(
        self,
        f: Callable,
        state_names: Sequence[str],
        control_names: Sequence[str],
        bounds: Sequence[float],
    ):
        self.state_names = tuple(str(s) for s in state_names)
        self.control_names = tuple(str(s) for s in control_names)
        n, m = self.n, self.m
        self.bounds = np.array(bounds, dtype=float).reshape(-1)
        if self.bounds.shape != (m,) or not np.all(np.isfinite(self.bounds)):
            raise ValueError(f"bounds: {m} finite numbers, one per control")
        if np.any(self.bounds <= 0):
            raise ValueError("bounds: each control bound must be positive")
        self._user_f = f
        self._ca = None  # the CasADi functions, built where needed (_casadi)
        self._kernels = None  # the compiled functions, loaded or built on first use
        try:  # a key without CasADi where f is arithmetic (sto.core.symbolic.trace)
            key, _, deps = trace_key(f, {"x": n, "u": m}, n, "f(x, u)")
            if n and "x" not in deps:
                raise Untraceable("f(x, u) does not read x")  # CasADi's build says so
            self._key = key
        except Untraceable:
            self._key = self._casadi().key

    def _casadi(self) -> SimpleNamespace:
        """f, f_x and f_u by CasADi (Eq. 6), built once: the functions ``f``, ``fx``,
        ``rhs``, ``fu`` of (x, u), the point functions ``point`` and the expression's
        hash ``key``."""
        if self._ca is None:
            import casadi as ca

            n, m = self.n, self.m
            x, u = ca.SX.sym("x", n), ca.SX.sym("u", m)
            fx = self._user_f(x, u)
            fx = ca.vec(ca.vertcat(*fx) if isinstance(fx, list | tuple) else ca.SX(fx))
            if fx.shape != (n, 1):
                raise ValueError(f"f(x, u) must return {n} components, got shape {fx.shape}")
            if not ca.depends_on(fx, x) and n:
                raise ValueError("f(x, u) does not depend on x")
            J, Ju = ca.jacobian(fx, x), ca.jacobian(fx, u)
            self._ca = SimpleNamespace(
                f=ca.Function("sto_f", [x, u], [fx]),  # Eq. (6)
                fx=ca.Function("sto_fx", [x, u], [J]),
                rhs=ca.Function("sto_rhs", [x, u], [ca.densify(fx)]),
                fu=ca.Function("sto_fu", [x, u], [ca.densify(ca.vec(Ju.T))]),  # row-major
                point=[
                    ca.Function(nm, [x, u], [ca.densify(e)])
                    for nm, e in (("sto_pf", fx), ("sto_pfx", J), ("sto_pfu", Ju))
                ],
                key=hashlib.sha1(f"{n} {m} {fx}".encode()).hexdigest(),
            )
        return self._ca

    def __repr__(self) -> str:
        return f"SymbolicSystem(states={self.state_names}, controls={self.control_names})"

    # -- the model, Eq. (6) --------------------------------------------------------------
    def _points(self):
        """f, f_x, f_u at one point: compiled (:class:`~sto.core.symbolic.kernels.Point`)
        where the kernels are, else CasADi's virtual machine (the same numbers)."""
        ker = self.kernels()
        if ker is not None:
            return ker.points
        ca_ = self._casadi()
        if "buffered" not in ca_.__dict__:
            ca_.buffered = [_Buffered(fn) for fn in ca_.point]
        return ca_.buffered

    def rhs(self, x, u):
        """x' = f(x, u), Eq. (6): (n,)."""
        return self._points()[0](x, u)[0].ravel()

    def jac_x(self, x, u):
        """f_x (n, n), by CasADi."""
        return self._points()[1](x, u)[0]

    def jac_u(self, x, u):
        """f_u (n, m), by CasADi."""
        return self._points()[2](x, u)[0]

    def rhs_symbolic(self, x, u):
        """f(x, u) for CasADi symbols: the user's expression (second derivatives)."""
        return self._casadi().f(x, u)

    def rhs_symbolic_key(self):
        """The hash of f's expression (its trace, else CasADi's form of it): systems with
        the same f share compiled kernels."""
        return self._key

    # -- the compiled kernels --------------------------------------------------------------
    def _step_stm(self):
        """``sto_step_stm(y, (u, reset), h) -> y'``: one RK4 step of the state and its
        transition matrix, y = (x, P row by row), the operations of ``_rk4_stm``; on
        ``reset`` = 1 the step starts from P = I (an arc's first step)."""
        import casadi as ca

        n, m = self.n, self.m
        y, ur, h = ca.SX.sym("y", n + n * n), ca.SX.sym("ur", m + 1), ca.SX.sym("h")
        x, u = y[:n], ur[:m]
        P = ca.if_else(ur[m], ca.SX.eye(n), ca.reshape(y[n:], n, n).T)  # exact selection
        c = self._casadi()
        f, J = (lambda z: c.f(z, u)), (lambda z: c.fx(z, u))
        x1 = x
        k1, K1 = f(x1), ca.mtimes(J(x1), P)  # Phi' = f_x Phi (variational equation)
        x2 = x + 0.5 * h * k1
        k2, K2 = f(x2), ca.mtimes(J(x2), P + 0.5 * h * K1)
        x3 = x + 0.5 * h * k2
        k3, K3 = f(x3), ca.mtimes(J(x3), P + 0.5 * h * K2)
        x4 = x + h * k3
        k4, K4 = f(x4), ca.mtimes(J(x4), P + h * K3)
        xn = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        Pn = P + h / 6.0 * (K1 + 2 * K2 + 2 * K3 + K4)
        return ca.Function("sto_step_stm", [y, ur, h], [_merged(ca.vertcat(xn, ca.vec(Pn.T)))])

    def _step_costate(self):
        """``sto_step_costate(y, u, h) -> y'``: one RK4 step of y = (x, Lambda) with
        x' = f(x, u), Lambda' = -f_x^T Lambda (Eq. 10), as in ``costate_arcs``."""
        import casadi as ca

        n, m, c = self.n, self.m, self._casadi()
        y, u, h = ca.SX.sym("y", 2 * n), ca.SX.sym("u", m), ca.SX.sym("h")

        def F(yy):
            x, lam = yy[:n], yy[n:]
            return ca.vertcat(c.f(x, u), ca.mtimes(-c.fx(x, u).T, lam))  # Eq. (10)

        k1 = F(y)
        k2 = F(y + 0.5 * h * k1)
        k3 = F(y + 0.5 * h * k2)
        k4 = F(y + h * k3)
        return ca.Function(
            "sto_step_costate", [y, u, h], [_merged(y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4))]
        )

    def kernels(self) -> Kernels | None:
        """The compiled functions (:class:`sto.core.symbolic.kernels.Kernels`), found in
        :mod:`sto.core.libindex` (no CasADi) or built on first use; None where no C
        compiler works."""
        if self._kernels is None:
            self._kernels = load_kernels(self, self._casadi_functions) or False
        return self._kernels or None

    def _casadi_functions(self) -> list:
        """The CasADi functions of :func:`sto.core.symbolic.kernels.load_kernels`."""
        c = self._casadi()
        return [_step_function(self), c.rhs, c.fu, self._step_stm(), self._step_costate()], c.point

    def flow_arcs(self, x0, times, U, hgrid):
        """States at the arc boundaries and each arc's transition matrix (compiled; the
        steps of :meth:`BangBangSystem.flow_arcs`)."""
        ker = self.kernels()
        if ker is None:
            return super().flow_arcs(x0, times, U, hgrid)
        return ker.flow(x0, times, U, hgrid)

    def states_arcs(self, x0, times, U, hgrid):
        """The states (K + 1, n) of :meth:`flow_arcs`, without transition matrices."""
        ker = self.kernels()
        if ker is None:
            return super().states_arcs(x0, times, U, hgrid)
        return ker.states(x0, times, U, hgrid)

    def nodes_arcs(self, x0, times, U, hgrid):
        """States at every step node: times (M,), states (M, n), arc index (M,)."""
        ker = self.kernels()
        if ker is None:
            return super().nodes_arcs(x0, times, U, hgrid)
        return ker.nodes(x0, times, U, hgrid)

    def costate_arcs(self, xf, lamf, times, U, hgrid):
        """Backward RK4 of state and costate from tf (Eq. 10) on the forward step nodes:
        node times (ascending), states, costates."""
        ker = self.kernels()
        if ker is None:
            return super().costate_arcs(xf, lamf, times, U, hgrid)
        return ker.costate(xf, lamf, times, U, hgrid)

    def rhs_many(self, X, U):
        """f at many points: X (M, n), U (M, m) -> (M, n) (compiled)."""
        ker = self.kernels()
        if ker is None:
            return super().rhs_many(X, U)
        return ker.map("sto_rhs", X, U, self.n)

    def jac_u_many(self, X, U):
        """f_u at many points: (M, n, m) (compiled)."""
        ker = self.kernels()
        if ker is None:
            return super().jac_u_many(X, U)
        return ker.map("sto_fu", X, U, self.n * self.m).reshape(-1, self.n, self.m)
