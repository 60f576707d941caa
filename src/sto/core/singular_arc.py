"""A singular arc as an element of the switch-time problem, solved with exact Hessians.

The paper stops at "the number of switches is not unique" (Sec. "Singular Regions"): on a
singular arc of control u_i the switching function H_ui = lambda . g_i(x) vanishes on an
interval and a finite set of switches only approaches the optimum from above. Here the arc
is a structure element of its own (issue 11, item 1).

**The singular control.** The dynamics are control affine, x' = F(x) + g_i(x) u_i (F the
drift plus the other controls' bang-bang columns, Eqs 1-2 for the arm). With
lambda' = -f_x^T lambda (Eq. 10) and the Lie bracket [a, b] = b_x a - a_x b::

    H_ui          = lambda . g_i                                   (Eq. 19's H_u)
    d/dt H_ui     = lambda . [F, g_i]                              (u_i drops out)
    d2/dt2 H_ui   = lambda . [F, [F, g_i]] + u_i lambda . [g_i, [F, g_i]]

so on an arc of order 1 u_i = u_sing(x, lambda) = -lambda . [F, [F, g_i]] /
lambda . [g_i, [F, g_i]] (:func:`singular_feedback`, derived by CasADi's automatic
differentiation of the model, not typed by hand), and the generalized Legendre-Clebsch
(Kelley) condition for a minimum of H is -lambda . [g_i, [F, g_i]] >= 0.

**The element** (:func:`solve_arc`). On [a, b] the state is augmented by the costate,
y = (x, lambda), integrated with y' = (f(x, u), -f_x(x, u)^T lambda) at u_i = u_sing(x,
lambda); outside [a, b] the controls are bang-bang with their switch times. The unknowns
are z = (switch times, a, b, the free initial state p0, lambda(a), tf); the constraints
are the terminal conditions Psi = 0 (Eq. 8), the junction conditions H_ui = 0 and
d/dt H_ui = 0 at a (then u_sing keeps H_ui = 0 on the whole arc) and |lambda(a)| = 1
(u_sing is homogeneous of degree 0 in lambda). Every control of this family is
admissible while u_sing stays in its bounds, and the optimal control is in the family
(its own costate satisfies the junction conditions), so min tf over the family is the
optimum of the control problem near it.

The discrete map is RK4 on the step nodes of :func:`sto.core.system.substeps` (a
uniform grid and every event time), as in :mod:`sto.core.second_order`, and so are its
exact first and second derivatives: the step Jacobians and Hessians of the bang-bang
steps and of the augmented arc steps are CasADi's, compiled once per model; the chain
rule through the steps is that module's. Newton's method on the KKT conditions (with a
shift where the reduced Hessian is not positive definite, a trust region, the event
ordering, and an l1 merit line search) solves the problem in a few iterations from a
bang-bang approximation of the arc.

**The certificate** (:func:`arc_certificate`). The costate of the control problem is
integrated backward from lambda(tf) = Psi_x^T nu (Eq. 15). On the arc it must be a positive
multiple of the arc's own costate (then H_ui = 0 and d/dt H_ui = 0 hold there), Kelley's
condition must hold with it, u_sing must stay inside its bound; outside, every control
must minimise H (Eq. 21: u_j = -sign(H_uj) bound_j), H must be constant (= 0 at the
free tf) and the free initial state must satisfy its transversality condition.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from sto.core.constants import H_MAX
from sto.core.second_order import _backward_w, _Buffered, _forward_w, _steps

__all__ = [
    "HybridProblem",
    "ArcLayout",
    "ArcSolution",
    "singular_feedback",
    "solve_arc",
    "arc_certificate",
]

TOL_PSI = 1e-12  # constraints satisfied to this
TOL_KKT = 1e-9  # |dL/dz| at convergence
MAX_STEP = 0.1  # trust region: |dz| <= MAX_STEP tf (inf-norm)
#: pass mark of the certificate's residuals (proportionality of the costates, Eq. 21,
#: the spread of H, transversality). They are the RK4 error of the discrete adjoint,
#: fourth order in h, far below this at H_MAX and far above it for a start that
#: converged to the wrong arc (benchmarks/RESULTS.md, "Measurements behind the solver's
#: rules")
CERT_TOL = 1e-4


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


# -- the compiled steps -------------------------------------------------------------------
class _StepModel:
    """What :func:`sto.core.second_order._steps` needs of a model: n, m, rhs_symbolic."""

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
        # the arc's Hessian step is ~74k lines of C: gcc -O1 28-40 s, -O0 2-3 s, for a
        # function evaluated once per Newton iteration (the arc element took 63 ms with
        # it at -O1, 131 ms at -O0 on Fig. 7's arc); its step and Jacobian (2k and 21k
        # lines) stay at -O1. The paper run resolves a few arcs, on a machine without the
        # cache (CI, a new user) the compile was most of the case jobs of Figs 7 and 14.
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


# -- the discrete map and its derivatives ---------------------------------------------------
@dataclass
class _Trajectory:
    """Step nodes of one z: times T (M + 1,), node derivatives dT (M + 1, nz), states
    (a list per group: before a, on [a, b], after b), the control values per step."""

    T: np.ndarray
    dT: np.ndarray
    groups: list  # [(first node, last node, "base" | "arc")]
    X: list  # per group: (nodes, dim) states
    U: list  # per group: (steps, nu) control values
    p0: np.ndarray
    lam_a: np.ndarray


def _nodes(layout: ArcLayout, z: np.ndarray, n_grid: int, bounds: np.ndarray):
    """Step nodes, their dz-derivatives, the group of each step and the controls."""
    sw, a, b, p0, lam_a, tf = layout.split(z)
    nz = layout.nz
    events = []  # (time, z index, control or -1 for a / -2 for b)
    k = 0
    for j, c in enumerate(layout.counts):
        for q in range(c):
            events.append((float(sw[j][q]), k + q, j))
        k += c
    events.append((a, layout.ia, -1))
    if not layout.to_end:
        events.append((b, layout.ib, -2))
    events.sort(key=lambda e: e[0])
    # the nodes of sto.core.system.substeps: every event, and the grid nodes m tf / N
    # that are not within rounding of one (vectorised: this runs on every evaluation)
    ev_t, t = [], 0.0
    for te, _, _ in events:
        t = min(max(te, t), tf)
        ev_t.append(t)
    E = np.array(ev_t + [tf])
    hg = tf / n_grid
    m = np.arange(1, n_grid)
    G = m * hg
    k = np.searchsorted(E, G, side="right")
    prev = np.where(k > 0, E[np.maximum(k - 1, 0)], 0.0)
    nxt = E[np.minimum(k, len(E) - 1)]
    keep = (G - prev >= 1e-9 * hg) & (G < nxt - 1e-12 * tf)
    G, m = G[keep], m[keep]
    times = np.concatenate([E, G])
    order = np.argsort(times, kind="stable")
    T = np.concatenate([[0.0], times[order]])
    rows = np.zeros((len(times), nz))
    iz_ev = [iz for _, iz, _ in events] + [nz - 1]
    rows[np.arange(len(E)), iz_ev] = 1.0
    rows[len(E) + np.arange(len(G)), nz - 1] = m / n_grid
    dT = np.vstack([np.zeros((1, nz)), rows[order]])
    who_all = [w for _, _, w in events] + [None] + [None] * len(G)
    kind = [None] + [who_all[q] for q in order]
    return T, dT, kind, sw, a, b, p0, lam_a, tf


def _simulate(model: _Model, layout: ArcLayout, z, n_grid: int, bounds):
    """The trajectory of z: states at every step node (x, or (x, lambda) on the arc)."""
    T, dT, kind, sw, a, b, p0, lam_a, tf = _nodes(layout, z, n_grid, bounds)
    nx, i = layout.nx, layout.control
    signs = np.array(layout.signs0, float)
    U = np.empty((len(T) - 1, len(signs)))
    groups, mode, start = [], "base", 0
    for j in range(1, len(T)):
        U[j - 1] = signs * bounds
        who = kind[j]
        if who is None:
            continue
        if who >= 0:
            signs[who] = -signs[who]
        elif who == -1:  # a: the arc begins, lambda(a) joins the state
            groups.append((start, j, mode))
            mode, start = "arc", j
        else:  # b: the arc ends, u_i is bang-bang again with sign_after
            groups.append((start, j, mode))
            mode, start = "base", j
            signs[i] = layout.sign_after
    groups.append((start, len(T) - 1, mode))
    x = np.asarray(model.initial(p0, np.zeros(nx))[0], float).ravel()
    Xg, Ug = [], []
    H = np.diff(T)
    for s0, s1, md in groups:
        steps = model.base_steps if md == "base" else model.arc_steps
        y0 = np.ascontiguousarray(x if md == "base" else np.concatenate([x[:nx], lam_a]))
        Uc = U[s0:s1]
        X = steps.flow(y0, model.ext(Uc), np.ascontiguousarray(H[s0:s1]))
        Xg.append(X)
        Ug.append(Uc)
        x = X[-1][:nx]
    return _Trajectory(T, dT, groups, Xg, Ug, p0, lam_a)


def _xf(tr: _Trajectory, nx: int) -> np.ndarray:
    return tr.X[-1][-1][:nx]


def _arc_entry(tr: _Trajectory):
    """(group index of the arc, x(a), controls on its first step)."""
    for g, (_, _, mode) in enumerate(tr.groups):
        if mode == "arc":
            return g
    raise ValueError("no arc in the trajectory")


def _constraints(model: _Model, layout: ArcLayout, tr: _Trajectory) -> np.ndarray:
    """(Psi, H_ui(a), d/dt H_ui(a), |lambda(a)|^2 - 1)."""
    nx = layout.nx
    psi = model.terminal(_xf(tr, nx), tr.p0, np.zeros(model.q))[0].ravel()
    g = _arc_entry(tr)
    ya, ua = tr.X[g][0], tr.U[g][0]
    c = model.junction(ya[:nx], ya[nx:], ua, np.zeros(2))[0].ravel()
    return np.concatenate([psi, c, [float(tr.lam_a @ tr.lam_a) - 1.0]])


@dataclass
class _Derivs:
    g: np.ndarray  # (q + 3,) constraints
    G: np.ndarray  # (q + 3, nz) their Jacobian
    mu: np.ndarray  # multipliers
    grad: np.ndarray  # dL/dz
    hess: np.ndarray  # d2L/dz2
    lam_end: np.ndarray  # adjoint of x(tf) (Psi_x^T nu)
    tr: _Trajectory


def _derivatives(model: _Model, layout: ArcLayout, z, n_grid, bounds, mu=None) -> _Derivs:
    """Exact Jacobian of the constraints and Hessian of L = tf + mu^T g (the discrete map)."""
    tr = _simulate(model, layout, z, n_grid, bounds)
    nx, nz, k1, q = layout.nx, layout.nz, layout.k1, model.q
    dh_all = np.diff(tr.dT, axis=0)
    Lz = np.zeros((nx, nz))
    Lz[:, layout.ilam : layout.ilam + nx] = np.eye(nx)
    dp = np.zeros((k1, nz))
    dp[:, layout.ip0 : layout.ip0 + k1] = np.eye(k1)
    x0, dx0, _ = model.initial(tr.p0, np.zeros(nx))
    D = dx0.reshape(nx, k1, order="F") @ dp if k1 else np.zeros((nx, nz))
    per = []  # per group: Xs, Us, Hs, Sx, D nodes, dh
    ga = _arc_entry(tr)
    for gi, (s0, s1, mode) in enumerate(tr.groups):
        steps = model.base_steps if mode == "base" else model.arc_steps
        X = tr.X[gi]
        n = X.shape[1]
        if gi == ga:
            D = np.vstack([D[:nx], Lz])
        elif mode == "base" and D.shape[0] != nx:
            D = D[:nx]
        Hs = np.ascontiguousarray(np.diff(tr.T[s0 : s1 + 1]))
        dh = np.ascontiguousarray(dh_all[s0:s1])
        Xs = np.ascontiguousarray(X[:-1])
        Us = model.ext(tr.U[gi])
        if len(Hs):
            Sw = steps.jacobians(Xs, Us, Hs)
            W, DM = _forward_w(np.ascontiguousarray(D), Sw, dh)  # W_j = d(x_j, h_j)/dz
            Dn = np.concatenate([W[:, :n, :], DM[None]])  # the nodes' D_j, then D_M
        else:
            Sw, W = np.zeros((0, n + 1, n)), None
            Dn = D[None]
        per.append((steps, Xs, Us, Hs, Sw, Dn, W, n))
        D = Dn[-1]
    xf = _xf(tr, nx)
    Dxf = D[:nx]
    ya, ua = tr.X[ga][0], tr.U[ga][0]
    Dxa = per[ga][5][0][:nx]
    e = np.zeros(nz)
    e[-1] = 1.0
    if not (np.all(np.isfinite(xf)) and all(np.all(np.isfinite(p[5])) for p in per)):
        raise FloatingPointError("the singular-arc trajectory diverged")
    psi, Px, Pp, _ = model.terminal(xf, tr.p0, np.zeros(q))
    psi = psi.ravel()
    Px, Pp = Px.reshape(q, nx, order="F"), Pp.reshape(q, k1, order="F")
    c, Cw, _ = model.junction(ya[:nx], ya[nx:], ua, np.zeros(2))
    c = c.ravel()
    Cw = Cw.reshape(2, 2 * nx, order="F")
    G = np.vstack(
        [
            Px @ Dxf + Pp @ dp,  # Eq. (8) through the steps (Eq. 23 for the discrete map)
            Cw[:, :nx] @ Dxa + Cw[:, nx:] @ Lz,
            2.0 * tr.lam_a @ Lz,
        ]
    )
    g = np.concatenate([psi, c, [float(tr.lam_a @ tr.lam_a) - 1.0]])
    if mu is None:
        mu = np.linalg.lstsq(G.T, -e, rcond=None)[0]
    nu, kap, rho = mu[:q], mu[q : q + 2], float(mu[q + 2])
    # adjoints, backward through the groups (Eqs 10 and 15 for the discrete map)
    lam_end = Px.T @ nu  # Eq. (15): Lambda(tf) = Psi_x^T nu
    lam_next = lam_end
    lams = [None] * len(per)
    for gi in range(len(per) - 1, -1, -1):
        steps, Xs, Us, Hs, Sw, Dn, _, n = per[gi]
        if len(lam_next) < n:  # leaving the arc backward at b: lambda's adjoint is 0
            lam_next = np.concatenate([lam_next, np.zeros(n - len(lam_next))])
        lam = _backward_w(np.ascontiguousarray(lam_next), Sw) if len(Hs) else lam_next[None]
        lams[gi] = lam
        lam_next = lam[0]
        if gi == ga:  # the junction conditions act on x(a)
            lam_next = lam_next[:nx] + Cw[:, :nx].T @ kap
    hess = np.zeros((nz, nz))
    for gi, (steps, Xs, Us, Hs, _, _, W, _) in enumerate(per):
        if not len(Hs):
            continue
        Hw = steps.hessians(Xs, Us, Hs, np.ascontiguousarray(lams[gi][1:]))
        hess += W.reshape(-1, nz).T @ np.matmul(Hw, W).reshape(-1, nz)
    Hv = model.terminal(xf, tr.p0, nu)[3].reshape(nx + k1, nx + k1, order="F")
    V = np.vstack([Dxf, dp])
    hess += V.T @ Hv @ V
    Hc = model.junction(ya[:nx], ya[nx:], ua, kap)[2].reshape(2 * nx, 2 * nx, order="F")
    Vj = np.vstack([Dxa, Lz])
    hess += Vj.T @ Hc @ Vj
    hess += 2.0 * rho * Lz.T @ Lz
    if k1:
        H0 = model.initial(tr.p0, lam_next)[2].reshape(k1, k1, order="F")
        hess += dp.T @ H0 @ dp
    hess = 0.5 * (hess + hess.T)
    return _Derivs(g, G, mu, e + G.T @ mu, hess, lam_end, tr)


# -- Newton-KKT --------------------------------------------------------------------------
@dataclass
class ArcSolution:
    """A solution with one singular arc (:func:`solve_arc`).

    ``z`` the unknowns of ``layout``; ``tf``, ``a``, ``b`` (time units); ``switches`` per
    control; ``p0``; ``lam_a`` the arc's costate at a; ``converged`` and ``message``;
    ``iterations``; ``n_grid``; ``mu`` the multipliers of (Psi, junction, norm);
    ``reduced_min_eig`` the smallest eigenvalue of the Hessian of the Lagrangian on the
    tangent space of the constraints (> 0: a strict local minimum within the family of
    singular-feedback controls of this layout, not a sufficient condition for the control
    problem); ``certificate`` (:func:`arc_certificate`); ``t_arc``, ``u_arc`` the step
    nodes on the arc and the singular control there.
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


def _reduced(G: np.ndarray, H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Z, eigenvalues of Z^T H Z) with Z an orthonormal basis of {dz : G dz = 0}."""
    from scipy.linalg import null_space

    Z = null_space(G) if G.size else np.eye(H.shape[0])
    if Z.shape[1] == 0:
        return Z, np.zeros(0)
    return Z, np.linalg.eigvalsh(Z.T @ H @ Z)


def _kkt_step(d: _Derivs) -> tuple[np.ndarray, np.ndarray]:
    """The Newton step of the KKT system, the Hessian shifted on the tangent space where
    it is not positive definite (a descent direction of the merit function)."""
    nz = d.hess.shape[0]
    nc = d.G.shape[0]
    Z, ev = _reduced(d.G, d.hess)
    H = d.hess
    if ev.size and ev.min() <= 1e-8 * max(1.0, np.abs(ev).max()):
        shift = -ev.min() + 1e-4 * max(1.0, np.abs(ev).max())
        H = H + shift * (Z @ Z.T)
    K = np.zeros((nz + nc, nz + nc))
    K[:nz, :nz] = H
    K[:nz, nz:] = d.G.T
    K[nz:, :nz] = d.G
    e = np.zeros(nz)
    e[-1] = 1.0
    rhs = -np.concatenate([e, d.g])
    sol = np.linalg.lstsq(K, rhs, rcond=None)[0]
    return sol[:nz], sol[nz:]


def _arc_solution(
    layout: ArcLayout, z, it: int, n_grid: int, message: str, converged: bool = False, **extra
):
    """An :class:`ArcSolution` of z (``extra``: mu, reduced_min_eig, t_arc, u_arc)."""
    sw, a, b, p0, lam_a, tf = layout.split(z)
    fields = {"mu": np.zeros(0), "reduced_min_eig": math.nan, **extra}
    return ArcSolution(
        layout=layout,
        z=np.array(z, float),
        tf=tf,
        a=a,
        b=b,
        switches=[np.array(s, float) for s in sw],
        p0=np.array(p0, float),
        lam_a=np.array(lam_a, float),
        converged=converged,
        message=message,
        iterations=it,
        n_grid=n_grid,
        **fields,
    )


def _project_costate(model: _Model, layout: ArcLayout, z, n_grid: int, bounds) -> np.ndarray:
    """The start's lambda(a) projected onto the junction conditions: H_ui and d/dt H_ui
    are linear in lambda (lambda . g_i, lambda . [F, g_i]), so the nearest costate that
    satisfies both at the start's x(a) is the orthogonal projection onto their null
    space, normalised. A costate taken from a bang-bang approximation of the arc (whose
    switching function only oscillates about zero) satisfies them only roughly."""
    nx = layout.nx
    tr = _simulate(model, layout, z, n_grid, bounds)
    ga = _arc_entry(tr)
    ya, ua = tr.X[ga][0], tr.U[ga][0]
    if not np.all(np.isfinite(ya)):
        return z
    Cw = model.junction(ya[:nx], ya[nx:], ua, np.zeros(2))[1].reshape(2, 2 * nx, order="F")
    C = Cw[:, nx:]
    lam = z[layout.ilam : layout.ilam + nx]
    lam_p = lam - C.T @ np.linalg.lstsq(C @ C.T, C @ lam, rcond=None)[0]
    norm = float(np.linalg.norm(lam_p))
    if norm < 1e-12:
        return z
    out = np.array(z, float)
    out[layout.ilam : layout.ilam + nx] = lam_p / norm
    return out


def solve_arc(
    problem: HybridProblem,
    layout: ArcLayout,
    z0: np.ndarray,
    h_max: float = H_MAX,
    maxiter: int = 25,
    certify: bool = True,
    stall: int = 0,
) -> ArcSolution:
    """Newton-KKT on min tf over the singular-arc family of ``layout`` (see the module).

    Parameters
    ----------
    problem : HybridProblem
    layout : ArcLayout
    z0 : (layout.nz,) the start: switch times, a, b, p0, lambda(a) (any scale), tf.
    h_max : largest RK4 step; the uniform grid count N = ceil(tf / h_max) is held fixed.
    maxiter : Newton iterations at most.
    certify : run :func:`arc_certificate` on the result.
    stall : if > 0, give up ("stalled") where the constraint violation max |g| has not
        fallen below half its value ``stall`` iterations earlier (0: never).

    Returns
    -------
    ArcSolution
    """
    model = _model(problem, layout.control)
    bounds = np.asarray(problem.bounds, float)
    z = np.array(z0, float)
    lam = z[layout.ilam : layout.ilam + layout.nx]
    z[layout.ilam : layout.ilam + layout.nx] = lam / np.linalg.norm(lam)
    n_grid = max(1, math.ceil(z[-1] / h_max - 1e-9))
    z = _project_costate(model, layout, z, n_grid, bounds)
    G_ord = layout.ordering()
    message, it, d, converged = "iteration limit", 0, None, False
    viols: list[float] = []
    for it in range(1, maxiter + 1):  # noqa: B007 (it is reported)
        try:
            d = _derivatives(model, layout, z, n_grid, bounds)
        except (FloatingPointError, np.linalg.LinAlgError):
            d = None
        if d is None or not (np.all(np.isfinite(d.hess)) and np.all(np.isfinite(d.G))):
            return _arc_solution(
                layout,
                z,
                it,
                n_grid,
                "diverged (the singular control left the region where it is defined)",
            )
        viol = float(np.max(np.abs(d.g)))
        kkt = float(np.max(np.abs(d.grad)))
        if viol < TOL_PSI * max(1.0, z[-1]) * 1e2 and kkt < TOL_KKT:
            message, converged = "converged", True
            break
        viols.append(viol)
        if stall and len(viols) > stall and viol > 0.5 * viols[-1 - stall]:
            message = "stalled"
            break
        dz, mu_new = _kkt_step(d)
        size = float(np.max(np.abs(dz))) / (MAX_STEP * z[-1])
        step = 1.0 / size if size > 1.0 else 1.0
        slack, rate = G_ord @ z, G_ord @ dz
        shrink = rate < 0
        if shrink.any():  # at most half way to a coalescence of two events
            step = min(step, 0.5 * float(np.min(slack[shrink] / -rate[shrink])))
        sigma = 2.0 * float(np.max(np.abs(mu_new))) + 1.0

        def merit(zz, sigma=sigma):
            tr = _simulate(model, layout, zz, n_grid, bounds)
            v = zz[-1] + sigma * float(np.sum(np.abs(_constraints(model, layout, tr))))
            return v if math.isfinite(v) else math.inf

        m0 = merit(z)
        for _ in range(30):
            z1 = z + step * dz
            if (
                np.min(G_ord @ z1, initial=np.inf) >= 0
                and merit(z1)
                <= m0
                - 1e-4 * step * max(0.0, -float(dz[-1]) + sigma * float(np.sum(np.abs(d.g))))
                + 1e-14 * z[-1]
            ):
                break
            step *= 0.5
        else:
            message = "line search failed"
            break
        if np.max(np.abs(step * dz)) < 1e-15 * z[-1]:
            message = "step below rounding"
            break
        z = z1
    else:
        try:
            d = _derivatives(model, layout, z, n_grid, bounds)
        except (FloatingPointError, np.linalg.LinAlgError):
            return _arc_solution(layout, z, it, n_grid, "diverged")
    sw, a, b, p0, lam_a, tf = layout.split(z)
    _, ev = _reduced(d.G, d.hess)
    g_arc = _arc_entry(d.tr)
    Y, Ua = d.tr.X[g_arc], d.tr.U[g_arc]
    s0, s1, _ = d.tr.groups[g_arc]
    u_arc = np.array(
        [
            float(model.on_arc(y[: layout.nx], y[layout.nx :], u)[0].ravel()[2])
            for y, u in zip(Y[:-1], Ua, strict=True)
        ]
    )
    out = _arc_solution(
        layout,
        z,
        it,
        n_grid,
        message,
        converged,
        mu=d.mu,
        reduced_min_eig=float(ev.min()) if ev.size else math.nan,
        t_arc=d.tr.T[s0 : s1 + 1].copy(),
        u_arc=u_arc,
    )
    if certify:
        out.certificate = arc_certificate(problem, out, d)
    return out


def arc_certificate(problem: HybridProblem, sol: ArcSolution, d: _Derivs | None = None) -> dict:
    """The first-order conditions of the control problem on ``sol`` (see the module).

    The costate of the control problem is the discrete adjoint of the bang-bang steps
    from lambda(tf) = Psi_x^T nu backward to b; on the arc it is c lambda_arc(t) (the same
    linear equation), c fitted at b; before a, the adjoint again from c lambda_arc(a).

    Returns a dict: ``proportional`` (|lambda(b) - c lambda_arc(b)| / |lambda(b)|),
    ``c`` (either sign: u_sing is the same for lambda and -lambda; Kelley's condition is
    evaluated with c lambda_arc, the costate of the control problem),
    ``H_u_arc`` (max |H_ui| on the arc over max |H_ui| outside), ``glc_min`` (min of
    Kelley's condition on the arc, same scale), ``u_max`` (max |u_sing| / bound on the
    arc, <= 1 required), ``eq21`` (max violation of u_j = -sign(H_uj) bound_j on the
    bang-bang steps, relative), ``H_spread`` (max - min of H = 1 + lambda . f over the
    nodes), ``transversality`` (|lambda(0) . dx0/dp0 + nu . Psi_p0|), ``passed``.
    """
    model = _model(problem, sol.layout.control)
    lay = sol.layout
    nx, i = lay.nx, lay.control
    bounds = np.asarray(problem.bounds, float)
    if d is None:
        d = _derivatives(model, lay, sol.z, sol.n_grid, bounds)
    tr = d.tr
    q = model.q
    nu = d.mu[:q]
    ga = _arc_entry(tr)
    # the costate of the control problem at every node, group by group, backward
    lam_next = d.lam_end
    lam_nodes = [None] * len(tr.groups)
    c = math.nan
    prop = math.nan
    for gi in range(len(tr.groups) - 1, -1, -1):
        X = tr.X[gi]
        if gi == ga:
            la = X[:, nx:]
            lb = la[-1]
            c = float(lam_next @ lb / (lb @ lb))
            prop = float(np.linalg.norm(lam_next - c * lb) / max(np.linalg.norm(lam_next), 1e-300))
            lam_nodes[gi] = c * la
            lam_next = c * la[0]
            continue
        Hs = np.ascontiguousarray(np.diff(tr.T[tr.groups[gi][0] : tr.groups[gi][1] + 1]))
        if len(Hs):
            Sw = model.base_steps.jacobians(np.ascontiguousarray(X[:-1]), model.ext(tr.U[gi]), Hs)
            lam = _backward_w(np.ascontiguousarray(lam_next), Sw)
        else:
            lam = lam_next[None]
        lam_nodes[gi] = lam
        lam_next = lam[0]
    # switching functions, H, Kelley on the nodes
    Hu_out, viol, Hs_all, arc_Hu, glc, uabs = [], [], [], [], [], []
    for gi, X in enumerate(tr.X):
        L = lam_nodes[gi]
        U = tr.U[gi]
        for k in range(len(U)):
            for node in (k, k + 1):  # both ends of each step, with the step's control
                x, lam, u = X[node][:nx], L[node], U[k].copy()
                if gi == ga:
                    out = model.on_arc(x, lam, u)[0].ravel()
                    u[i] = float(model.on_arc(x, X[node][nx:], u)[0].ravel()[2])
                    arc_Hu.append(abs(out[0]))
                    glc.append(out[3])
                    uabs.append(abs(u[i]) / bounds[i])
                    Hu = model.h_parts(x, lam, u)[0].ravel()
                    for j in range(len(u)):
                        if j != i:
                            Hu_out.append(abs(Hu[j]))
                            viol.append(max(0.0, Hu[j] * u[j] / bounds[j]))
                else:
                    Hu = model.h_parts(x, lam, u)[0].ravel()
                    for j in range(len(u)):  # Eq. (21): u_j = -sign(H_uj) bound_j
                        Hu_out.append(abs(Hu[j]))
                        viol.append(max(0.0, Hu[j] * u[j] / bounds[j]))
                # Eq. (11) with the time state of Eq. (9): H = 1 + Lambda . f, Eq. (20)
                Hs_all.append(1.0 + float(lam @ model.f(x, u)[0].ravel()))
    scale = max(max(Hu_out, default=1.0), 1e-300)
    x0, dx0, _ = model.initial(sol.p0, np.zeros(nx))
    _, _, Pp, _ = model.terminal(_xf(tr, nx), sol.p0, np.zeros(q))
    k1 = lay.k1
    trans = 0.0
    if k1:
        # Eq. (16): the free initial state's transversality condition
        tv = lam_nodes[0][0] @ dx0.reshape(nx, k1, order="F") + nu @ Pp.reshape(q, k1, order="F")
        trans = float(np.max(np.abs(tv)))
    out = {
        "proportional": prop,
        "c": c,
        "H_u_arc": float(max(arc_Hu, default=0.0)) / scale,
        "glc_min": float(min(glc, default=math.nan)) / scale,
        "u_max": float(max(uabs, default=0.0)),
        "eq21": float(max(viol, default=0.0)) / scale,
        "H_spread": float(max(Hs_all) - min(Hs_all)),
        "transversality": trans,
    }
    out["passed"] = bool(
        sol.converged
        and prop < CERT_TOL
        and out["glc_min"] >= 0.0
        and out["u_max"] <= 1.0 + 1e-9
        and out["eq21"] < CERT_TOL
        and out["H_spread"] < CERT_TOL
        and trans < CERT_TOL
    )
    return out
