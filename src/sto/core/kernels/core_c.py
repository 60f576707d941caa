"""The loops of ``core.c`` called through ctypes, with the signatures and results of
their numba twins in :mod:`sto.core.kernels.core_numba` (the same numbers bit for bit;
tests/unit/test_kernels.py compares them)."""

from __future__ import annotations

import ctypes
import functools
from pathlib import Path

import numpy as np

from sto.core.kernels.loader import address as _ptr
from sto.core.kernels.loader import bind
from sto.core.kernels.loader import f64 as _f

__all__ = [
    "available",
    "schedule_kernel",
    "switching_kernel",
    "forward_w",
    "backward_w",
    "node_derivatives_kernel",
]

SOURCE = Path(__file__).with_name("core.c")

_i64, _f64, _p = ctypes.c_int64, ctypes.c_double, ctypes.c_void_p
_SIGNATURES = {
    "sto_schedule": ([_i64, _p, _f64, _p, _i64, _p, _p, _p], ctypes.c_int),
    "sto_switching": (
        [_i64, _i64, _p, _p, _p, _p, _i64, _p, _p, _f64, _f64, _f64, _f64, _p, _p, _p, _p],
        None,
    ),
    "sto_forward_w": ([_i64, _i64, _i64, _p, _p, _p, _p, _p], ctypes.c_int),
    "sto_backward_w": ([_i64, _i64, _p, _p, _p], None),
    "sto_node_derivatives": ([_i64, _p, _p, _p, _p, _f64, _i64, _p], None),
}
_FN: dict = {}


def available() -> bool:
    """True where ``core.c`` compiled and loaded (and ``STO_KERNELS`` is not numba)."""
    return bind(_FN, _SIGNATURES, str(SOURCE))


_i = functools.partial(np.ascontiguousarray, dtype=np.int64)  # f64's, for int64


def schedule_kernel(zs, tf, ev_c, signs0):
    """:func:`sto.core.kernels.core_numba.schedule_kernel` in C (the results are views of
    one float and one integer buffer: two addresses to pass instead of five)."""
    zs, ev_c, signs0 = _f(zs), _i(ev_c), _f(signs0)
    nsw, m = zs.shape[0], signs0.shape[0]
    fout = np.empty(2 * nsw + 2 + (nsw + 1) * m)
    iout = np.empty(2 * nsw + 1, np.int64)  # + 1: never empty (an address to take)
    if _FN["sto_schedule"](
        nsw, _ptr(zs), float(tf), _ptr(ev_c), m, _ptr(signs0), _ptr(fout), _ptr(iout)
    ):
        return np.empty(0), np.empty((0, m)), np.empty(0, np.int64), np.empty(0, np.int64)
    signs = fout[nsw + 2 : nsw + 2 + (nsw + 1) * m].reshape(nsw + 1, m)
    return fout[: nsw + 2], signs, iout[:nsw], iout[nsw : 2 * nsw]


def switching_kernel(T, Hu, signs, scale, sw_t, sw_c, tf, margin, tol_singular, min_length):
    """:func:`sto.core.kernels.core_numba.switching_kernel` in C."""
    T, Hu, signs, scale, sw_t, sw_c = _f(T), _f(Hu), _f(signs), _f(scale), _f(sw_t), _i(sw_c)
    M, m = Hu.shape
    cand = np.empty((M * m + 1, 3))
    nc, viol, sing = ctypes.c_int64(), ctypes.c_double(), ctypes.c_double()
    _FN["sto_switching"](
        M, m, _ptr(T), _ptr(Hu), _ptr(signs), _ptr(scale), sw_t.shape[0], _ptr(sw_t),
        _ptr(sw_c), float(tf), float(margin), float(tol_singular), float(min_length),
        _ptr(cand), ctypes.byref(nc), ctypes.byref(viol), ctypes.byref(sing),
    )  # fmt: skip
    return cand, nc.value, viol.value, sing.value


def forward_w(D0, Sw, dh):
    """:func:`sto.core.kernels.core_numba.forward_w` in C."""
    D0, Sw, dh = _f(D0), _f(Sw), _f(dh)
    M, n1, n = Sw.shape
    nz = D0.shape[1]
    W = np.empty((M, n1, nz))
    D = np.empty((n, nz))
    if _FN["sto_forward_w"](M, n, nz, _ptr(D0), _ptr(Sw), _ptr(dh), _ptr(W), _ptr(D)):
        raise MemoryError("sto_forward_w")
    return W, D


def backward_w(lamN, Sw):
    """:func:`sto.core.kernels.core_numba.backward_w` in C."""
    lamN, Sw = _f(lamN), _f(Sw)
    M, n = Sw.shape[0], Sw.shape[2]
    lam = np.empty((M + 1, n))
    _FN["sto_backward_w"](M, n, _ptr(lamN), _ptr(Sw), _ptr(lam))
    return lam


def node_derivatives_kernel(dtimes, times, T, arc, tf, nz):
    """:func:`sto.core.kernels.core_numba.node_derivatives_kernel` in C."""
    dtimes, times, T, arc = _i(dtimes), _f(times), _f(T), _i(arc)
    M = T.shape[0] - 1
    dh = np.zeros((M, nz))
    _FN["sto_node_derivatives"](
        M, _ptr(dtimes), _ptr(times), _ptr(T), _ptr(arc), float(tf), int(nz), _ptr(dh)
    )
    return dh
