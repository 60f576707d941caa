"""The Seed's step map on the arm, ``seed.c`` compiled after ``arm.c`` (whose formulas it
calls) and called through ctypes, with the signature and results of its numba twin in
:mod:`sto.arm.kernels.seed_numba` (the same numbers bit for bit;
tests/unit/test_kernels.py compares them)."""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from sto.core.kernels.loader import c_library_of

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
    if not _FN:
        lib = c_library_of(*SOURCES)
        if lib is None:
            return False
        for name, (args, res) in _SIGNATURES.items():
            fn = getattr(lib, name)
            fn.argtypes, fn.restype = args, res
            _FN[name] = fn
    return True


def _arm_forward(x0, V, tf, mu, bs, be, jac):
    """:func:`sto.arm.kernels.seed_numba._arm_forward` in C."""
    x0 = np.ascontiguousarray(x0, dtype=np.float64)
    V = np.ascontiguousarray(V, dtype=np.float64)
    N = V.shape[0]
    X = np.empty((N + 1, 4))
    A = np.zeros((N, 4, 4))
    Bv = np.zeros((N, 4, 2))
    C = np.zeros((N, 4))
    _FN["sto_seed_arm_forward"](
        N, x0.ctypes.data, V.ctypes.data, float(tf), float(mu), float(bs), float(be),
        int(bool(jac)), X.ctypes.data, A.ctypes.data, Bv.ctypes.data, C.ctypes.data,
    )  # fmt: skip
    return X, A, Bv, C
