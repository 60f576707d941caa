"""The Seed's step map on the arm, ``seed.c`` compiled after ``arm.c`` (whose formulas it
calls) and called through ctypes, with the signature and results of its numba twin in
:mod:`sto.arm.kernels.seed_numba` (the same numbers bit for bit;
tests/unit/test_kernels.py compares them)."""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from sto.core.kernels.loader import address as _ptr
from sto.core.kernels.loader import bind

__all__ = ["available", "_arm_forward"]

SOURCES = (str(Path(__file__).with_name("arm.c")), str(Path(__file__).with_name("seed.c")))

_i64, _f64, _p = ctypes.c_int64, ctypes.c_double, ctypes.c_void_p
_SIGNATURES = {
    "sto_seed_arm_forward": (
        [_i64, _p, _p, _f64, _f64, _f64, _f64, ctypes.c_int, _p, _p, _p, _p],
        None,
    ),
}
_FN: dict = {}


def available() -> bool:
    """True where ``arm.c`` + ``seed.c`` compiled and loaded (and ``STO_KERNELS`` is not
    numba)."""
    return bind(_FN, _SIGNATURES, *SOURCES)


def _arm_forward(x0, V, tf, mu, bs, be, jac):
    """:func:`sto.arm.kernels.seed_numba._arm_forward` in C (X, A, Bv, C: views of one
    buffer, one address to take)."""
    x0 = np.ascontiguousarray(x0, dtype=np.float64)
    V = np.ascontiguousarray(V, dtype=np.float64)
    N = V.shape[0]
    o_a, o_b, o_c = 4 * (N + 1), 4 * (N + 1) + 16 * N, 4 * (N + 1) + 24 * N
    out = np.zeros(o_c + 4 * N)  # X (N+1, 4) | A (N, 4, 4) | Bv (N, 4, 2) | C (N, 4)
    base = _ptr(out)
    _FN["sto_seed_arm_forward"](
        N, _ptr(x0), _ptr(V), float(tf), float(mu), float(bs), float(be), int(bool(jac)),
        base, base + 8 * o_a, base + 8 * o_b, base + 8 * o_c,
    )  # fmt: skip
    return (
        out[:o_a].reshape(N + 1, 4),
        out[o_a:o_b].reshape(N, 4, 4),
        out[o_b:o_c].reshape(N, 4, 2),
        out[o_c:].reshape(N, 4),
    )
