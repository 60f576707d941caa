"""The kernels of ``arm.c`` called through ctypes, with the signatures and results of
their numba twins in :mod:`sto.arm.kernels.arm_numba` (the same numbers bit for bit;
tests/unit/test_kernels.py compares them)."""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from sto.core.constants import NODE_TOL
from sto.core.kernels.loader import address as _ptr
from sto.core.kernels.loader import bind
from sto.core.kernels.loader import f64 as _f

__all__ = [
    "available",
    "rhs_kernel",
    "jac_kernel",
    "fu_kernel",
    "_rhs_many",
    "_fu_many",
    "_flow_arcs",
    "_flow_jumps",
    "_nodes_arcs",
    "_nodes_states_arcs",
    "_costate_arcs",
]

SOURCE = Path(__file__).with_name("arm.c")

_i64, _f64, _p, _int = ctypes.c_int64, ctypes.c_double, ctypes.c_void_p, ctypes.c_int
_SIGNATURES = {
    "sto_arm_rhs": ([_p, _f64, _f64, _f64, _p], None),
    "sto_arm_jac": ([_p, _f64, _f64, _f64, _p], None),
    "sto_arm_fu": ([_p, _f64, _p], None),
    "sto_arm_rhs_many": ([_i64, _p, _p, _f64, _p], None),
    "sto_arm_fu_many": ([_i64, _p, _f64, _p], None),
    "sto_arm_flow_arcs": ([_i64, _p, _p, _p, _f64, _f64, _int, _f64, _p, _p], None),
    "sto_arm_flow_jumps": ([_i64, _p, _p, _p, _f64, _f64, _f64, _p, _p, _p], None),
    "sto_arm_count_nodes": ([_i64, _p, _f64, _f64], _i64),
    "sto_arm_nodes_arcs": ([_i64, _p, _p, _p, _f64, _f64, _f64, _p, _p, _p, _p], None),
    "sto_arm_costate_arcs": (
        [_i64, _i64, _p, _p, _p, _p, _f64, _f64, _f64, _p, _p, _p, _p],
        None,
    ),
}
_FN: dict = {}


def available() -> bool:
    """True where ``arm.c`` compiled and loaded (and ``STO_KERNELS`` is not numba)."""
    return bind(_FN, _SIGNATURES, str(SOURCE))


def rhs_kernel(x, us, ue, mu):
    """Eqs (1)-(4): x' = f(x, u) for one state (4,)."""
    x, out = _f(x), np.empty(4)
    _FN["sto_arm_rhs"](_ptr(x), float(us), float(ue), float(mu), _ptr(out))
    return out


def jac_kernel(x, us, ue, mu):
    """f_x (4, 4) of Eqs (1)-(4)."""
    x, out = _f(x), np.empty((4, 4))
    _FN["sto_arm_jac"](_ptr(x), float(us), float(ue), float(mu), _ptr(out))
    return out


def fu_kernel(x, mu):
    """f_u (4, 2) of Eqs (1)-(2)."""
    x, out = _f(x), np.empty((4, 2))
    _FN["sto_arm_fu"](_ptr(x), float(mu), _ptr(out))
    return out


def _rhs_many(X, U, mu):
    """f at many points: X (M, 4), U (M, 2) -> (M, 4)."""
    X, U = _f(X), _f(U)
    out = np.empty_like(X)
    _FN["sto_arm_rhs_many"](X.shape[0], _ptr(X), _ptr(U), float(mu), _ptr(out))
    return out


def _fu_many(X, mu):
    """f_u at many points: X (M, 4) -> (M, 4, 2)."""
    X = _f(X)
    out = np.empty((X.shape[0], 4, 2))
    _FN["sto_arm_fu_many"](X.shape[0], _ptr(X), float(mu), _ptr(out))
    return out


def _flow_arcs(x0, times, U, hgrid, mu, stm=True):
    """States at the arc boundaries (K + 1, 4) and, with ``stm``, the arcs' transition
    matrices (K, 4, 4) (else (0, 4, 4))."""
    x0, times, U = _f(x0), _f(times), _f(U)
    K = times.shape[0] - 1
    X = np.empty((K + 1, 4))
    PHI = np.empty((K if stm else 0, 4, 4))
    _FN["sto_arm_flow_arcs"](
        K, _ptr(x0), _ptr(times), _ptr(U), float(hgrid), float(mu), int(bool(stm)),
        NODE_TOL, _ptr(X), _ptr(PHI),
    )  # fmt: skip
    return X, PHI


def _flow_jumps(x0, times, U, hgrid, mu):
    """:func:`_flow_arcs` with the transition matrices, and f on both sides of each
    interior arc boundary and at tf from the same call: X (K + 1, 4), PHI (K, 4, 4), the
    jumps f(X_k, U_{k-1}) - f(X_k, U_k) (K - 1, 4) and f(X_K, U_{K-1}) (4,)."""
    x0, times, U = _f(x0), _f(times), _f(U)
    K = times.shape[0] - 1
    X, PHI, F = np.empty((K + 1, 4)), np.empty((K, 4, 4)), np.empty((K, 4))
    _FN["sto_arm_flow_jumps"](
        K, _ptr(x0), _ptr(times), _ptr(U), float(hgrid), float(mu), NODE_TOL, _ptr(X),
        _ptr(PHI), _ptr(F),
    )  # fmt: skip
    return X, PHI, F[: K - 1], F[K - 1]


def _nodes_arcs(x0, times, U, hgrid, mu):
    """Step nodes T (M,), states there (M, 4) and the arc of each (M,)."""
    return _nodes(x0, times, U, hgrid, mu, False)


def _nodes_states_arcs(x0, times, U, hgrid, mu):
    """:func:`_nodes_arcs` and the states at the arc boundaries (K + 1, 4) of the same
    pass (those of :func:`_flow_arcs` without ``stm``, bit for bit)."""
    return _nodes(x0, times, U, hgrid, mu, True)


def _nodes(x0, times, U, hgrid, mu, bounds: bool):
    x0, times, U = _f(x0), _f(times), _f(U)
    K = times.shape[0] - 1
    M = _FN["sto_arm_count_nodes"](K, _ptr(times), float(hgrid), NODE_TOL)
    T, X, A = np.empty(M), np.empty((M, 4)), np.zeros(M, dtype=np.int64)
    XB = np.empty((K + 1, 4)) if bounds else None
    _FN["sto_arm_nodes_arcs"](
        K, _ptr(x0), _ptr(times), _ptr(U), float(hgrid), float(mu), NODE_TOL, _ptr(T),
        _ptr(X), _ptr(A), None if XB is None else _ptr(XB),
    )  # fmt: skip
    return (T, X, A) if XB is None else (T, X, A, XB)


def _costate_arcs(xf, lamf, times, U, hgrid, mu):
    """Backward states and costates on the step nodes: T (M,), X (M, 4), L (M, 4)."""
    xf, lamf, times, U = _f(xf), _f(lamf), _f(times), _f(U)
    K = times.shape[0] - 1
    M = _FN["sto_arm_count_nodes"](K, _ptr(times), float(hgrid), NODE_TOL)
    T, X, L, nodes = np.empty(M), np.empty((M, 4)), np.empty((M, 4)), np.empty(M)
    _FN["sto_arm_costate_arcs"](
        K, M, _ptr(xf), _ptr(lamf), _ptr(times), _ptr(U), float(hgrid), float(mu),
        NODE_TOL, _ptr(T), _ptr(X), _ptr(L), _ptr(nodes),
    )  # fmt: skip
    return T, X, L
