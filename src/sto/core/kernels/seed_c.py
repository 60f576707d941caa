"""The loops of the Seed's ``seed.c`` called through ctypes, with the signatures and results
of their numba twins in :mod:`sto.core.kernels.seed_numba` (the same numbers bit for bit;
tests/unit/test_kernels.py compares them).

The dual Newton step of the Seed's QP solves a small least-squares problem with LAPACK's
dgelsd, as numba's ``np.linalg.lstsq`` does; to give its bytes the C code calls the same
function, scipy's ``scipy.linalg.cython_lapack.dgelsd`` (numba's source of LAPACK). The
extension module is loaded from its file where ``scipy.linalg`` is not imported yet: its
own import costs ~0.2 s, which would be most of what this module saves.
"""

from __future__ import annotations

import ctypes
import importlib.machinery
import importlib.util
import sys
from pathlib import Path

import numpy as np

from sto.core.kernels.loader import address as _ptr
from sto.core.kernels.loader import bind, c_library
from sto.core.kernels.loader import f64 as _f

__all__ = ["available", "_influence", "_penalty", "_trust_factor", "_qp_dual"]

SOURCE = Path(__file__).with_name("seed.c")
LAPACK_MODULE = "scipy.linalg.cython_lapack"

_i64, _f64, _p = ctypes.c_int64, ctypes.c_double, ctypes.c_void_p
_SIGNATURES = {
    "sto_seed_influence": ([_i64, _i64, _i64, _i64, _p, _p, _p, _p, _p, _p, _p], None),
    "sto_seed_penalty": ([_i64, _i64, _p, _f64, _f64, _f64, _p, _p], None),
    "sto_seed_trust_factor": ([_i64, _p, _f64, _i64, _f64, _f64, _f64, _f64], _f64),
    "sto_seed_qp_dual": (
        [_i64, _i64, _p, _p, _p, _p, _p, _p, _p, _f64, _p, _p, _p],
        ctypes.c_int,
    ),
}
_FN: dict = {}
_DGELSD: list[int] = []  # the address of scipy's dgelsd, once found
# the status codes of sto_seed_qp_dual: the exceptions numba's np.linalg.lstsq raises
_ERRORS = {
    1: (np.linalg.LinAlgError, "Array must not contain infs or NaNs."),
    2: (ValueError, "Internal algorithm failed to converge."),
    3: (MemoryError, "sto_seed_qp_dual"),
    4: (RuntimeError, "dgelsd: an illegal argument"),
}


def _lapack_module():
    """scipy.linalg.cython_lapack: imported as usual where scipy.linalg is, else loaded
    from its file (the module then imports only scipy's top level). It is then taken out
    of ``sys.modules`` again, so that a later ``import scipy.linalg`` imports it as usual
    (Cython hands out the same module object, with the same functions)."""
    if "scipy.linalg" in sys.modules or LAPACK_MODULE in sys.modules:
        return importlib.import_module(LAPACK_MODULE)
    spec = importlib.util.find_spec("scipy")  # finds the package, does not import it
    if spec is None or not spec.submodule_search_locations:
        raise ImportError("scipy")
    base = Path(next(iter(spec.submodule_search_locations))) / "linalg"
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = base / f"cython_lapack{suffix}"
        if path.exists():
            mod_spec = importlib.util.spec_from_file_location(LAPACK_MODULE, path)
            module = importlib.util.module_from_spec(mod_spec)
            try:
                mod_spec.loader.exec_module(module)
            finally:
                sys.modules.pop(LAPACK_MODULE, None)
            return module
    raise ImportError(LAPACK_MODULE)


def _dgelsd_address() -> int:
    """The address of dgelsd in scipy.linalg.cython_lapack (the capsule numba reads)."""
    capsule = _lapack_module().__pyx_capi__["dgelsd"]
    api = ctypes.pythonapi
    api.PyCapsule_GetName.argtypes, api.PyCapsule_GetName.restype = [ctypes.py_object], _p
    api.PyCapsule_GetPointer.argtypes = [ctypes.py_object, _p]
    api.PyCapsule_GetPointer.restype = _p
    return api.PyCapsule_GetPointer(capsule, api.PyCapsule_GetName(capsule))


def available() -> bool:
    """True where ``seed.c`` compiled and loaded (and ``STO_KERNELS`` is not numba) and
    scipy's dgelsd was found."""
    if not _FN:
        if c_library(str(SOURCE)) is None:
            return False
        try:
            _DGELSD[:] = [_dgelsd_address()]
        except (ImportError, OSError, KeyError, AttributeError):
            return False
    return bind(_FN, _SIGNATURES, str(SOURCE))


def _influence(A, Bv, C, lamN):
    """:func:`sto.core.kernels.seed_numba._influence` in C (the results are views of one
    buffer: one address to take)."""
    A, Bv, C, lamN = _f(A), _f(Bv), _f(C), _f(lamN)
    N, n, m = Bv.shape
    q = lamN.shape[1]
    o_gt, o_lam = N * m * q, N * m * q + q
    out = np.empty(o_lam + 2 * n * q)  # Gv (N, m, q) | Gt (q,) | Lambda (n, q) | work (n, q)
    lam = out[o_lam : o_lam + n * q].reshape(n, q)
    lam[:] = lamN  # overwritten by Lambda_0
    base = _ptr(out)
    _FN["sto_seed_influence"](
        N, n, m, q, _ptr(A), _ptr(Bv), _ptr(C), base + 8 * o_lam, base, base + 8 * o_gt,
        base + 8 * (o_lam + n * q),
    )  # fmt: skip
    return out[:o_gt].reshape(N, m, q), out[o_gt:o_lam], lam


def _penalty(V, tf, h, B):
    """:func:`sto.core.kernels.seed_numba._penalty` in C (L and g: views of one buffer)."""
    V = _f(V)
    N, m = V.shape
    out = np.empty(N + N * m)
    base = _ptr(out)
    _FN["sto_seed_penalty"](N, m, _ptr(V), float(tf), float(h), float(B), base, base + 8 * N)
    return out[:N], out[N:]


def _trust_factor(step, tfz, nv, radius, dv_max, dtf_max, dp_max):
    """:func:`sto.core.kernels.seed_numba._trust_factor` in C."""
    step = _f(step)
    return _FN["sto_seed_trust_factor"](
        step.shape[0], _ptr(step), float(tfz), int(nv), float(radius),
        float(dv_max), float(dtf_max), float(dp_max),
    )  # fmt: skip


def _qp_dual(G, psi, g, winv, dlo, dhi, mu, lam):
    """:func:`sto.core.kernels.seed_numba._qp_dual` in C (``mu`` is updated in place and
    returned, as there)."""
    G, psi, g, winv, dlo, dhi = _f(G), _f(psi), _f(g), _f(winv), _f(dlo), _f(dhi)
    work = _f(mu)
    nz, q = g.shape[0], psi.shape[0]
    dz = np.empty(nz)
    F = np.empty(nz, dtype=np.bool_)
    status = _FN["sto_seed_qp_dual"](
        nz, q, _ptr(G), _ptr(psi), _ptr(g), _ptr(winv), _ptr(dlo), _ptr(dhi), _ptr(work),
        float(lam), _ptr(dz), _ptr(F), _DGELSD[0],
    )  # fmt: skip
    if status:
        exc, message = _ERRORS[status]
        raise exc(message)
    if work is not mu:
        mu[:] = work
    return dz, mu, F
