"""The NLP of the generic direct transcription: multiple shooting with RK4 substeps, the
decision vector's layout, its bounds and the IPOPT solver (built once per model and size).

Time is scaled, ``t = tf * tau``; the decision vector is ``w = (tf, p0, X, U)``: the final
time, the k1 free initial values p0 (Eq. 7), the states at the N + 1 nodes and one
constant control vector per interval. The constraints are ``X_0 = x0(p0)`` (Eq. 7), the
continuity defects ``F(X_j, U_j, tf / N) - X_{j+1} = 0`` of the shooting intervals (Eq. 6
integrated by RK4) and ``Psi(X_N, p0) = 0`` (Eq. 8); the bounds are |u_i| <= bounds[i]
and the cost is J = tf (Eq. 9). The package docstring (:mod:`sto.core.collocation`)
describes the errors.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from sto.core.problem import Problem

__all__ = [
    "DEFAULT_SUBSTEPS",
    "TF_RANGE",
    "IPOPT_OPTIONS",
    "IPOPT_WARM_OPTIONS",
    "Layout",
    "interval_function",
    "simulator",
    "build_solver",
    "bounds",
]

DEFAULT_SUBSTEPS = 2  # RK4 steps per mesh interval (the two-link arm's collocation too)

TF_RANGE = (1e-3, 1e3)  # bounds of tf, as multiples of problem.rough_tf()

IPOPT_OPTIONS: dict[str, Any] = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "ipopt.max_iter": 1000,
    "ipopt.tol": 1e-10,  # as the arm's collocation (1e-9 leaves unsaturated intervals)
    "ipopt.acceptable_tol": 1e-6,
    # the unscaled constraint violation (IPOPT's default 1e-4 lets it stop 1e-8 off the
    # defects, and tf then 1e-8 below the feasible minimum): a feasible point to rounding
    "ipopt.constr_viol_tol": 1e-10,
    "print_time": False,
    "record_time": True,
    "show_eval_warnings": False,  # Inf/NaN of far-off trial points: IPOPT backtracks
}

# From a near-optimal point (a guess, a coarse solution refined, a mesh re-solve) a
# small barrier start keeps IPOPT in that point's local minimum, as in
# :mod:`sto.arm.collocation.nlp`; the broad starts keep IPOPT's defaults.
IPOPT_WARM_OPTIONS: dict[str, Any] = {
    **IPOPT_OPTIONS,
    "ipopt.mu_init": 1e-4,
    "ipopt.bound_push": 1e-6,
    "ipopt.bound_frac": 1e-6,
}

# A broad start that fails with the exact Hessian is solved once more with IPOPT's
# limited-memory quasi-Newton Hessian: from far-off starts the exact Newton steps of a
# strongly nonlinear f (a cubic damping term) can leave for infinity, and IPOPT then
# declares a feasible problem locally infeasible (benchmarks/RESULTS.md, "Generic
# collocation (issues 31, 33)").
QUASI_NEWTON: dict[str, Any] = {"ipopt.hessian_approximation": "limited-memory"}


def _column(value) -> ca.SX | ca.MX:
    """A CasADi column from an expression or a list of scalar expressions."""
    return ca.vec(ca.vertcat(*value) if isinstance(value, list | tuple) else value)


def interval_function(system, substeps: int) -> ca.Function:
    """``F(x, u, h) -> x(h)``: ``substeps`` classical RK4 steps of x' = f(x, u) (Eq. 6)
    with the control held constant over one mesh interval of length h."""
    n, m = system.n, system.m
    x, u, h = ca.SX.sym("x", n), ca.SX.sym("u", m), ca.SX.sym("h")

    def f(y):
        return _column(system.rhs_symbolic(y, u))  # Eq. (6)

    dt = h / substeps
    xk = x
    for _ in range(substeps):
        k1 = f(xk)
        k2 = f(xk + 0.5 * dt * k1)
        k3 = f(xk + 0.5 * dt * k2)
        k4 = f(xk + dt * k3)
        xk = xk + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return ca.Function("sto_interval", [x, u, h], [xk], ["x", "u", "h"], ["xf"])


def simulator(system, N: int, substeps: int) -> ca.Function:
    """``(x0, U (m, N), h) -> X (n, N + 1)``: the node states of piecewise constant
    controls, integrated by :func:`interval_function` (single shooting); built once per
    system and size (kept on the system)."""
    store = system.__dict__.setdefault("_sto_colloc_sim", {})
    if (N, substeps) not in store:
        store[N, substeps] = _simulator(system, N, substeps)
    return store[N, substeps]


def _simulator(system, N: int, substeps: int) -> ca.Function:
    acc = interval_function(system, substeps).mapaccum("sto_sim", N)
    x0 = ca.MX.sym("x0", system.n)
    U = ca.MX.sym("U", system.m, N)
    h = ca.MX.sym("h")
    return ca.Function("sto_simulate", [x0, U, h], [ca.horzcat(x0, acc(x0, U, h))])


@dataclass(frozen=True)
class Layout:
    """Positions of tf, p0, the node states and the controls in the NLP vector."""

    N: int
    n: int
    m: int
    k1: int

    @property
    def size(self) -> int:
        """Length of the decision vector."""
        return 1 + self.k1 + self.n * (self.N + 1) + self.m * self.N

    def pack(self, tf: float, p0, X, U) -> np.ndarray:
        """tf, p0 (k1,), X (N + 1, n) and U (N, m) -> the NLP vector."""
        parts = [[tf], np.ravel(p0), np.ravel(X), np.ravel(U)]
        return np.concatenate([np.asarray(v, float) for v in parts])

    def unpack(self, w) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """The NLP vector -> tf, p0 (k1,), X (N + 1, n), U (N, m)."""
        w = np.asarray(w, float).ravel()
        a = 1 + self.k1
        b = a + self.n * (self.N + 1)
        X = w[a:b].reshape(self.N + 1, self.n)
        return float(w[0]), w[1:a].copy(), X, w[b:].reshape(self.N, self.m)


def bounds(problem: Problem, N: int) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of the NLP vector: tf within ``TF_RANGE`` x rough_tf,
    |u_i| <= bounds[i] (Eq. 6), the rest free."""
    sys = problem.system
    lay = Layout(N, sys.n, sys.m, problem.k1)
    scale = float(problem.rough_tf())
    inf = np.full(sys.n * (N + 1) + problem.k1, np.inf)
    umax = np.tile(np.asarray(sys.bounds, float), N)
    lo = lay.pack(TF_RANGE[0] * scale, -inf[: problem.k1], -inf[problem.k1 :], -umax)
    hi = lay.pack(TF_RANGE[1] * scale, inf[: problem.k1], inf[problem.k1 :], umax)
    return lo, hi


def _nlp(problem: Problem, N: int, substeps: int) -> dict:
    """The NLP dict of ``ca.nlpsol``: x = w, f = tf (Eq. 9), g = (X_0 - x0(p0), defects,
    Psi(X_N, p0))."""
    sys, k1 = problem.system, problem.k1
    tf, p0 = ca.MX.sym("tf"), ca.MX.sym("p0", k1)
    X = ca.MX.sym("X", sys.n, N + 1)  # column j: the state at node j
    U = ca.MX.sym("U", sys.m, N)  # column j: the control on interval j
    F = interval_function(sys, substeps).map(N)
    defects = F(X[:, :-1], U, tf / N) - X[:, 1:]  # continuity of the shooting intervals
    g = [
        X[:, 0] - _column(problem.initial_state_symbolic(p0)),  # Eq. (7)
        ca.vec(defects),
        _column(problem.terminal_symbolic(X[:, N], p0)),  # Eq. (8)
    ]
    # column-major vec of X and U: the rows of X.T and U.T, the order of Layout.pack
    w = ca.vertcat(tf, p0, ca.vec(X), ca.vec(U))
    return {"x": w, "f": tf, "g": ca.vertcat(*g)}


_SOLVERS: dict = {}
SOLVERS_KEPT = 16  # solvers kept across problems of the same model (oldest dropped)


def _key(problem: Problem):
    """What the NLP depends on, or None where the model gives no symbolic keys."""
    sys = problem.system
    own = getattr(sys, "rhs_symbolic_key", lambda: None)(), problem.symbolic_key()
    if None in own:
        return None
    return (type(sys).__qualname__, type(problem).__qualname__, *own, sys.n, sys.m, problem.k1)


def build_solver(
    problem: Problem,
    N: int,
    substeps: int = DEFAULT_SUBSTEPS,
    warm: bool = False,
    expand: bool = False,
    max_iter: int | None = None,
    quasi_newton: bool = False,
) -> ca.Function:
    """The IPOPT solver of :func:`_nlp` (``ca.nlpsol``), built once per model and size.

    ``warm``: the options for a near-optimal start (``IPOPT_WARM_OPTIONS``); ``expand``:
    CasADi inlines the mapped interval function into one SX graph (slower to build, faster
    per iteration); ``max_iter``: IPOPT's iteration limit, if not 1000; ``quasi_newton``:
    the limited-memory Hessian of ``QUASI_NEWTON`` instead of the exact one. Problems whose
    system and boundary conditions have symbolic keys share solvers; others keep their own.
    """
    key = _key(problem)
    store = _SOLVERS if key is not None else problem.__dict__.setdefault("_sto_colloc", {})
    full = (key, N, substeps, warm, expand, max_iter, quasi_newton)
    if full not in store:
        options = dict(IPOPT_WARM_OPTIONS if warm else IPOPT_OPTIONS, expand=bool(expand))
        options.update(QUASI_NEWTON if quasi_newton else {})
        if max_iter is not None:
            options["ipopt.max_iter"] = int(max_iter)
        if store is _SOLVERS and len(store) >= SOLVERS_KEPT:
            store.pop(next(iter(store)))
        store[full] = ca.nlpsol(f"sto_colloc_{N}", "ipopt", _nlp(problem, N, substeps), options)
    return store[full]
