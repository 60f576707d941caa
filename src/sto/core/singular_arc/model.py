"""The singular-arc element's model: the singular feedback of a control-affine system,
the hybrid problem and the layout of the unknowns, and the compiled CasADi steps (see
:mod:`sto.core.singular_arc`)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from sto.core.codegen import _Buffered, _steps


def _bracket(a, b, x):
    """Lie bracket [a, b] = b_x a - a_x b of two vector fields of x."""
    import casadi as ca

    return ca.jacobian(b, x) @ a - ca.jacobian(a, x) @ b


def singular_feedback(rhs: Callable, nx: int, nu: int, i: int):
    """The singular control of u_i and the conditions on its arc, derived symbolically.

    Parameters
    ----------
    rhs : callable
        ``rhs(x, u)`` -> x' for CasADi SX arguments, affine in ``u``.
    nx, nu : int
        Numbers of states and controls.
    i : int
        The singular control.

    Returns
    -------
    casadi.Function
        ``(x (nx,), lam (nx,), u (nu,))`` -> ``H_u`` (lambda . g_i), ``dH_u`` (its time
        derivative, lambda . [F, g_i]), ``u_sing`` (the control that keeps
        d2/dt2 H_ui = 0; ``u[i]`` is not used), ``glc`` (-lambda . [g_i, [F, g_i]], >= 0 for
        a minimum of H on an arc of order 1) and ``d2H_u`` (d2/dt2 H_ui at the given u).
        The other controls u_j, j != i, enter the drift F.
    """
    import casadi as ca

    x = ca.SX.sym("x", nx)
    lam = ca.SX.sym("lam", nx)
    u = ca.SX.sym("u", nu)
    f = rhs(x, u)
    g = ca.jacobian(f, u[i])
    F = ca.substitute(f, u[i], 0.0)
    Fg = _bracket(F, g, x)
    FFg = _bracket(F, Fg, x)
    gFg = _bracket(g, Fg, x)
    a, b = ca.dot(lam, FFg), ca.dot(lam, gFg)
    return ca.Function(
        "singular",
        [x, lam, u],
        [ca.dot(lam, g), ca.dot(lam, Fg), -a / b, -b, a + u[i] * b],
        ["x", "lam", "u"],
        ["H_u", "dH_u", "u_sing", "glc", "d2H_u"],
    )


@dataclass
class HybridProblem:
    """A minimum-time problem in CasADi terms (for :func:`solve_arc` and the direct
    fallback of :mod:`sto.arm.singular`).

    ``rhs(x, u)`` (affine in u), ``bounds`` (nu,), ``initial(p0)`` -> x(0) and
    ``terminal(x0, xf, p0)`` -> the terminal conditions (= 0) for a vector p0 of ``k1``
    free initial quantities; ``p0_bounds`` (lo, hi) for each.
    """

    rhs: Callable
    nx: int
    bounds: np.ndarray
    initial: Callable
    terminal: Callable
    k1: int = 0
    p0_bounds: Sequence[tuple[float, float]] = ()
    key: tuple | None = None  # equal keys: the same rhs (its integrators are reused)
    #: optional: ``rhs_params(x, u, p)``, the same right-hand side with its parameters p
    #: symbolic, and their values ``params``: the compiled steps of :func:`solve_arc`
    #: then serve every parameter value (one compile per ``param_key``, not per value)
    rhs_params: Callable | None = None
    params: tuple = ()
    param_key: tuple | None = None

    @property
    def nu(self) -> int:
        """Number of controls."""
        return len(self.bounds)


def hybrid_problem(problem) -> HybridProblem:
    """The :class:`HybridProblem` of a problem written in CasADi terms: a
    :class:`sto.core.symbolic.SymbolicProblem` (or any :class:`sto.core.problem.Problem`
    whose system has ``rhs_symbolic`` and ``rhs_symbolic_key`` and which has
    ``initial_state_symbolic`` and ``terminal_symbolic``).

    The right-hand side is the system's f(x, u) of Eq. (6) (affine in u, as the singular
    feedback requires), x(0) = x0(p0) of Eq. (7) and Psi(x(tf), p0) = 0 of Eq. (8); the
    free initial values are unbounded. The key is the hash of f's expression
    (``rhs_symbolic_key``): problems of the same system share the compiled steps of
    :func:`solve_arc`, built once per model and cached on disk like the bang-bang
    kernels (:func:`sto.core.codegen._steps`).
    """
    system = problem.system
    own = system.rhs_symbolic_key()
    return HybridProblem(
        rhs=system.rhs_symbolic,
        nx=int(system.n),
        bounds=np.asarray(system.bounds, float),
        initial=problem.initial_state_symbolic,  # Eq. (7)
        terminal=lambda x0, xf, p0: problem.terminal_symbolic(xf, p0),  # Eq. (8)
        k1=int(problem.k1),
        p0_bounds=[(-math.inf, math.inf)] * int(problem.k1),
        key=None if own is None else ("symbolic", type(system).__qualname__, own),
    )


# -- the layout: which unknown is which ----------------------------------------------------
@dataclass(frozen=True)
class ArcLayout:
    """The structure of a solution with one singular arc of control ``control``.

    ``signs0`` (nu,) the initial signs; ``counts`` (nu,) the numbers of bang-bang switches
    per control, where control i's first ``before`` switches lie before a and the others
    after b; ``sign_after`` the sign of u_i just after b; ``to_end`` the arc ends at tf
    (no b, no switch of u_i after it). The unknowns, in this order:
    z = (switches of control 0, 1, ..., a, [b], p0 (k1), lambda(a) (nx), tf).
    """

    signs0: tuple
    counts: tuple
    control: int
    before: int
    sign_after: int
    to_end: bool
    k1: int
    nx: int

    @property
    def n_switch(self) -> int:
        """Number of bang-bang switch times in z."""
        return int(sum(self.counts))

    @property
    def ia(self) -> int:
        """Index of a in z."""
        return self.n_switch

    @property
    def ib(self) -> int | None:
        """Index of b in z (None: the arc ends at tf)."""
        return None if self.to_end else self.n_switch + 1

    @property
    def ip0(self) -> int:
        """Index of the free initial state p0 in z."""
        return self.n_switch + (1 if self.to_end else 2)

    @property
    def ilam(self) -> int:
        """Index of lambda(a) in z."""
        return self.ip0 + self.k1

    @property
    def nz(self) -> int:
        """Number of unknowns."""
        return self.ilam + self.nx + 1

    def split(self, z: np.ndarray):
        """(switches per control, a, b, p0, lambda_a, tf); b = tf when the arc ends there."""
        z = np.asarray(z, float)
        sw, k = [], 0
        for c in self.counts:
            sw.append(z[k : k + c])
            k += c
        tf = float(z[-1])
        a = float(z[self.ia])
        b = tf if self.to_end else float(z[self.ib])
        return sw, a, b, z[self.ip0 : self.ilam], z[self.ilam : self.ilam + self.nx], tf

    def ordering(self) -> np.ndarray:
        """G with G z >= 0: each control's switches in order within [0, tf], and those of
        the singular control before a <= a <= b <= its switches after b."""
        rows = []
        nz = self.nz

        def row(pos, neg):
            r = np.zeros(nz)
            if pos is not None:
                r[pos] += 1.0
            if neg is not None:
                r[neg] -= 1.0
            rows.append(r)

        k = 0
        for j, c in enumerate(self.counts):
            idx = list(range(k, k + c))
            if j == self.control:
                chain = idx[: self.before] + [self.ia]
                chain += ([] if self.to_end else [self.ib]) + idx[self.before :]
            else:
                chain = idx
            prev = None
            for q in chain:
                row(q, prev)
                prev = q
            if prev is not None:
                row(nz - 1, prev)
            k += c
        return np.array(rows) if rows else np.zeros((0, nz))


@dataclass
class ArcSolution:
    """A solution with one singular arc (:func:`sto.core.singular_arc.solve_arc`).

    ``z`` the unknowns of ``layout``; ``tf``, ``a``, ``b`` (time units); ``switches`` per
    control; ``p0``; ``lam_a`` the arc's costate at a; ``converged`` and ``message``;
    ``iterations``; ``n_grid``; ``mu`` the multipliers of (Psi, junction, norm);
    ``reduced_min_eig`` the smallest eigenvalue of the Hessian of the Lagrangian on the
    tangent space of the constraints (> 0: a strict local minimum within the family of
    singular-feedback controls of this layout, not a sufficient condition for the control
    problem); ``certificate`` (:func:`sto.core.singular_arc.arc_certificate`);
    ``t_arc``, ``u_arc`` the step nodes on the arc and the singular control there.
    """

    layout: ArcLayout
    z: np.ndarray
    tf: float
    a: float
    b: float
    switches: list
    p0: np.ndarray
    lam_a: np.ndarray
    converged: bool
    message: str
    iterations: int
    n_grid: int
    mu: np.ndarray
    reduced_min_eig: float
    certificate: dict = field(default_factory=dict)
    t_arc: np.ndarray = field(default_factory=lambda: np.zeros(0))
    u_arc: np.ndarray = field(default_factory=lambda: np.zeros(0))


# -- the compiled steps -------------------------------------------------------------------
class _StepModel:
    """What :func:`sto.core.codegen._steps` needs of a model: n, m, rhs_symbolic."""

    def __init__(self, n: int, m: int, rhs: Callable, key):
        self.n, self.m = n, m
        self._rhs, self._key = rhs, key

    def rhs_symbolic(self, x, u):
        return self._rhs(x, u)

    def rhs_symbolic_key(self):
        return self._key


class _Model:
    """The bang-bang steps (x) and the arc steps (x, lambda) of a HybridProblem, with their
    compiled derivatives and a fast one-step function each."""

    def __init__(self, problem: HybridProblem, i: int):
        import casadi as ca

        nx, nu = problem.nx, problem.nu
        self.nx, self.nu, self.i = nx, nu, i
        fb = singular_feedback(problem.rhs, nx, nu, i)  # the junction and on-arc functions

        # the compiled steps take the parameters (the arm's mu) as extra controls, so one
        # compile serves every value; without parameters the same code with none
        if problem.rhs_params is not None:
            rhs_p, self.params, key = (
                problem.rhs_params,
                np.asarray(problem.params, float),
                problem.param_key,
            )
        else:
            rhs_p, self.params, key = (lambda x, u, p: problem.rhs(x, u)), np.zeros(0), problem.key
        m = nu + len(self.params)
        # the steps' feedback, with the parameters as controls (fb itself where there are none)
        fbp = (
            singular_feedback(lambda xx, uu: rhs_p(xx, uu[:nu], uu[nu:]), nx, m, i)
            if len(self.params)
            else fb
        )

        def rb(x, up):
            return rhs_p(x, up[:nu], up[nu:])

        def ra(y, up):
            x, lam = y[:nx], y[nx:]
            us = fbp(x, lam, up)[2]
            ue = ca.vertcat(*[us if j == i else up[j] for j in range(nu)])
            xs = ca.SX.sym("xs", nx)
            fx = ca.substitute(ca.jacobian(rhs_p(xs, ue, up[nu:]), xs), xs, x)
            return ca.vertcat(rhs_p(x, ue, up[nu:]), -fx.T @ lam)

        self.base = _StepModel(nx, m, rb, None if key is None else ("base", key))
        self.arc = _StepModel(2 * nx, m, ra, None if key is None else ("arc", key, i))
        # the arc's Hessian step is a large C function evaluated once per Newton
        # iteration: compiled at -O0, which costs a fraction of -O1's compile time and
        # little of its run time; its step and Jacobian stay at -O1
        # (benchmarks/RESULTS.md, 'Measurements behind the solver's rules')
        self.arc.compile_opt = {"sto_step": "-O1", "sto_step_w": "-O1", "sto_step_ww": "-O0"}
        self.base.compile_flow = self.arc.compile_flow = True
        self.base_steps = _steps(self.base)
        self.arc_steps = _steps(self.arc)
        x, lam, u = ca.SX.sym("x", nx), ca.SX.sym("lam", nx), ca.SX.sym("u", nu)
        H_u, dH_u, u_sing, glc, _ = fb(x, lam, u)
        c = ca.vertcat(H_u, dH_u)
        kap = ca.SX.sym("kap", 2)
        w = ca.vertcat(x, lam)
        self.junction = _Buffered(
            ca.Function(
                "junction",
                [x, lam, u, kap],
                [c, ca.densify(ca.jacobian(c, w)), ca.densify(ca.hessian(ca.dot(kap, c), w)[0])],
            )
        )
        self.on_arc = _Buffered(
            ca.Function("on_arc", [x, lam, u], [ca.vertcat(H_u, dH_u, u_sing, glc)])
        )
        g = ca.jacobian(problem.rhs(x, u), u)
        self.h_parts = _Buffered(ca.Function("h_parts", [x, lam, u], [ca.mtimes(lam.T, g).T]))
        self.f = _Buffered(ca.Function("f", [x, u], [problem.rhs(x, u)]))

    def ext(self, U: np.ndarray) -> np.ndarray:
        """Control rows (M, nu) with the parameters appended: the steps' inputs."""
        U = np.asarray(U, float).reshape(len(U), self.nu)
        if not self.params.size:
            return np.ascontiguousarray(U)
        return np.ascontiguousarray(np.hstack([U, np.tile(self.params, (len(U), 1))]))


def _boundary(problem: HybridProblem):
    """(terminal, initial, q): CasADi functions of Psi (with its first and second
    derivatives) and of x0(p0), for one problem (its D, its end points); cached on it."""
    import casadi as ca

    if "_sto_arc_boundary" in problem.__dict__:
        return problem.__dict__["_sto_arc_boundary"]
    nx = problem.nx
    p0, xf = ca.SX.sym("p0", problem.k1), ca.SX.sym("xf", nx)
    x0 = ca.vec(problem.initial(p0))
    psi = ca.vec(problem.terminal(x0, xf, p0))
    q = int(psi.shape[0])
    nuq = ca.SX.sym("nu", q)
    lam0 = ca.SX.sym("lam0", nx)
    v = ca.vertcat(xf, p0)
    terminal = _Buffered(
        ca.Function(
            "terminal",
            [xf, p0, nuq],
            [
                psi,
                ca.densify(ca.jacobian(psi, xf)),
                ca.densify(ca.jacobian(psi, p0)),
                ca.densify(ca.hessian(ca.dot(nuq, psi), v)[0]),
            ],
        )
    )
    initial = _Buffered(
        ca.Function(
            "initial",
            [p0, lam0],
            [
                x0,
                ca.densify(ca.jacobian(x0, p0)),
                ca.densify(ca.hessian(ca.dot(lam0, x0), p0)[0]) if problem.k1 else ca.SX(0, 0),
            ],
        )
    )
    problem.__dict__["_sto_arc_boundary"] = (terminal, initial, q)
    return terminal, initial, q


_MODELS: dict = {}


def _model(problem: HybridProblem, i: int) -> _Model:
    """The model of ``problem``'s right-hand side (shared by equal ``key``) with the
    problem's own boundary conditions bound to it."""
    import copy

    key = (problem.key, i) if problem.key is not None else (id(problem), i)
    if key not in _MODELS:
        _MODELS[key] = _Model(problem, i)
    model = copy.copy(_MODELS[key])
    model.terminal, model.initial, model.q = _boundary(problem)
    return model
