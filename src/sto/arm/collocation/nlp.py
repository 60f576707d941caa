"""The NLP of the direct transcription: multiple shooting with RK4, the decision vector's
layout, its bounds, and the IPOPT solver (built once per size, :func:`_build_solver`).

Time is scaled, ``t = tf * tau``; the decision variables are ``tf``, the states at the
``N + 1`` nodes and one constant control pair per interval (the package docstring,
:mod:`sto.arm.collocation`, describes the transcription and its errors).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from sto.arm.collocation.jit import _compiled_solver, _solver_name
from sto.arm.spec import ProblemKind
from sto.arm.symbolic import distance_sq as _distance_sq
from sto.arm.symbolic import rhs
from sto.core.collocation.nlp import DEFAULT_SUBSTEPS  # one home: the generic collocation's

__all__ = ["DEFAULT_N", "DEFAULT_SUBSTEPS", "TF_BOUNDS"]

NX, NU = 4, 2


OMEGA_S, OMEGA_E, THETA_E, THETA_S = 0, 1, 2, 3


DEFAULT_N = 100


TF_BOUNDS = (0.05, 50.0)


_IPOPT_OPTIONS: dict[str, Any] = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "ipopt.max_iter": 1000,
    "ipopt.tol": 1e-10,  # 1e-9 leaves a few unsaturated intervals away from the switches
    "ipopt.acceptable_tol": 1e-6,
    "print_time": False,
    "record_time": True,
}


# From a near-optimal point (a ``guess``, a coarse solution refined, the re-solve of
# :func:`mesh_error_estimate`) IPOPT's default barrier start (mu_init = 0.1, bound_push =
# bound_frac = 0.01) pushes the saturated controls into the interior and can carry the
# iterates into another local minimum (benchmarks/RESULTS.md, "Measurements behind the
# solver's rules"). A small barrier start keeps the start's minimum (and takes fewer
# iterations); the bang-bang default starts keep the defaults.
_IPOPT_WARM_OPTIONS: dict[str, Any] = {
    **_IPOPT_OPTIONS,
    "ipopt.mu_init": 1e-4,
    "ipopt.bound_push": 1e-6,
    "ipopt.bound_frac": 1e-6,
}


@lru_cache(maxsize=8)
def _interval(substeps: int) -> ca.Function:
    """One mesh interval: ``substeps`` RK4 steps of Eqs (1)-(4) with constant control."""
    x = ca.SX.sym("x", NX)
    u = ca.SX.sym("u", NU)
    h = ca.SX.sym("h")
    mu = ca.SX.sym("mu")
    dt = h / substeps
    xk = x
    for _ in range(substeps):
        k1 = rhs(xk, u, mu)
        k2 = rhs(xk + 0.5 * dt * k1, u, mu)
        k3 = rhs(xk + 0.5 * dt * k2, u, mu)
        k4 = rhs(xk + dt * k3, u, mu)
        xk = xk + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return ca.Function("interval", [x, u, h, mu], [xk], ["x", "u", "h", "mu"], ["xf"])


@lru_cache(maxsize=32)
def _simulator(N: int, substeps: int) -> ca.Function:
    """(x0, U (2 x N), h, mu) -> states at the N + 1 nodes (4 x (N + 1))."""
    acc = _interval(substeps).mapaccum("sim", N, [0], [0])
    x0 = ca.MX.sym("x0", NX)
    U = ca.MX.sym("U", NU, N)
    h = ca.MX.sym("h")
    mu = ca.MX.sym("mu")
    X = acc(x0, U, h, mu)
    return ca.Function("simulate", [x0, U, h, mu], [ca.horzcat(x0, X)])


@dataclass(frozen=True)
class _Layout:
    """Positions of tf, the node states and the controls in the NLP vector."""

    N: int

    @property
    def n_w(self) -> int:
        return 1 + NX * (self.N + 1) + NU * self.N

    def pack(self, tf: float, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        """tf, X (N+1, 4) and U (N, 2) -> NLP vector (column-major blocks)."""
        return np.concatenate([[tf], np.asarray(X, float).ravel(), np.asarray(U, float).ravel()])

    def unpack(self, w: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        w = np.asarray(w, float).ravel()
        nxs = NX * (self.N + 1)
        X = w[1 : 1 + nxs].reshape(self.N + 1, NX)
        U = w[1 + nxs :].reshape(self.N, NU)
        return float(w[0]), X, U


def _bounds(problem: dict[str, Any], N: int) -> tuple[np.ndarray, np.ndarray]:
    lay = _Layout(N)
    inf = np.inf
    Xlo = np.full((N + 1, NX), -inf)
    Xhi = np.full((N + 1, NX), inf)
    for j in (0, N):  # rest to rest
        Xlo[j, [OMEGA_S, OMEGA_E]] = Xhi[j, [OMEGA_S, OMEGA_E]] = 0.0
    if problem["kind"] == ProblemKind.GIVEN_DISTANCE:
        Xlo[0, THETA_S] = Xhi[0, THETA_S] = 0.0  # theta_s(0) = 0; theta_e(0) free
    else:
        th0, thf = problem["theta0"], problem["thetaf"]
        Xlo[0, THETA_S] = Xhi[0, THETA_S] = th0[0]
        Xlo[0, THETA_E] = Xhi[0, THETA_E] = th0[1]
        Xlo[N, THETA_S] = Xhi[N, THETA_S] = thf[0]
        Xlo[N, THETA_E] = Xhi[N, THETA_E] = thf[1]
    umax = np.array([problem["us_max"], problem["ue_max"]])
    Ulo = np.tile(-umax, (N, 1))
    Uhi = np.tile(umax, (N, 1))
    return lay.pack(TF_BOUNDS[0], Xlo, Ulo), lay.pack(TF_BOUNDS[1], Xhi, Uhi)


@lru_cache(maxsize=32)
def _build_solver(
    kind: str,
    N: int,
    substeps: int,
    warm: bool = False,
    expand: bool = False,
    compiled: str | os.PathLike | None = None,
    max_iter: int | None = None,
) -> ca.Function:
    """IPOPT solver for ``kind`` (a :class:`sto.arm.spec.ProblemKind`); parameters p = (mu, D).

    ``warm``: the options for a near-optimal initial point (``_IPOPT_WARM_OPTIONS``).
    ``max_iter``: IPOPT's iteration limit, if not its 1000 of ``_IPOPT_OPTIONS``.

    The interval integrator is an SX function mapped over the N intervals inside an MX
    graph: the solver is built in a fraction of a second. ``expand``: CasADi's
    ``expand`` option inlines it into one SX graph, which takes 1-2 s more to build and
    then solves faster: worth it only where one solver is reused for many solves
    (:func:`broad_multistart`: the sweep audit, the random check; benchmarks/RESULTS.md,
    "Measurements behind the solver's rules").
    ``compiled``: a directory; the solver compiled to machine code and kept there
    (:func:`_compiled_solver`: the MX graph, not expanded).
    """
    tf = ca.MX.sym("tf")
    X = ca.MX.sym("X", NX, N + 1)  # column j = state at node j
    U = ca.MX.sym("U", NU, N)  # column j = control on interval j
    p = ca.MX.sym("p", 2)
    mu, D = p[0], p[1]
    F = _interval(substeps).map(N)
    defects = F(X[:, :-1], U, tf / N, mu) - X[:, 1:]  # continuity of the shooting arcs
    g = [ca.reshape(defects, -1, 1)]
    if kind == ProblemKind.GIVEN_DISTANCE:
        # corrected Eq. (5) (erratum 2), squared: smooth, and regular for 0 < D < 4
        g.append(_distance_sq(X[THETA_E, 0], X[THETA_S, N], X[THETA_E, N]) - D**2)
    # column-major reshape: the layout of _Layout.pack (rows of X.T and U.T)
    w = ca.vertcat(tf, ca.reshape(X, -1, 1), ca.reshape(U, -1, 1))
    nlp = {"x": w, "f": tf, "g": ca.vertcat(*g), "p": p}
    options = dict(_IPOPT_WARM_OPTIONS if warm else _IPOPT_OPTIONS, expand=bool(expand))
    if max_iter is not None:
        options["ipopt.max_iter"] = int(max_iter)
    if compiled is not None:
        name = _solver_name(kind, N, substeps, warm, max_iter)
        return _compiled_solver(name, nlp, options, Path(compiled))
    return ca.nlpsol(f"sto_{kind}_{N}", "ipopt", nlp, options)
