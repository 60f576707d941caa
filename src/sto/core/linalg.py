"""The dense linear algebra of a solve: numpy.linalg's LAPACK calls without their wrappers.

A solve makes some hundred calls on matrices of tens of rows, where the Python of
:mod:`numpy.linalg` (type checks, an ``errstate`` built per call, result wrapping) costs
about what LAPACK does. The functions here call the same gufuncs of
``numpy.linalg._umath_linalg`` (the same LAPACK routines of numpy's own OpenBLAS, with
the same arguments, so the same numbers bit for bit) for float64 input of the shapes a
solve has, under one error state made once, and hand anything else to numpy.linalg;
tests/unit/test_linalg.py compares them. Where numpy's private names are not there,
everything is numpy.linalg.

LAPACK's least-squares drivers print ``On entry to DLASCL parameter number 4 had an
illegal value`` to the terminal (not as a Python warning) when a matrix holds NaN or inf:
a start whose state overflowed. :func:`lstsq` raises ``LinAlgError`` instead, which the
callers already handle as a failed step or a rejected start, so nothing reaches the user's
terminal; for finite input it is :func:`numpy.linalg.lstsq` with ``rcond=None``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["lstsq", "solve", "qr_complete", "qr_complete_diagonal", "eigh", "eigvalsh", "norm"]

_EPS = float(np.finfo(float).eps)
_F64 = np.dtype(np.float64)
_all, _isfinite = np.logical_and.reduce, np.isfinite

try:  # numpy >= 2: the gufuncs and the context variable of the error state
    from numpy._core._ufunc_config import _extobj_contextvar
    from numpy._core.umath import _make_extobj
    from numpy.linalg import _linalg as _np_linalg
    from numpy.linalg import _umath_linalg as _ul

    def _state(callback):
        # what ``np.errstate(call=callback, invalid="call", over="ignore",
        # divide="ignore", under="ignore")`` sets: the state numpy.linalg's wrappers use
        return _make_extobj(
            call=callback, invalid="call", over="ignore", divide="ignore", under="ignore"
        )

    _LSTSQ = _state(_np_linalg._raise_linalgerror_lstsq)
    _SINGULAR = _state(_np_linalg._raise_linalgerror_singular)
    _QR = _state(_np_linalg._raise_linalgerror_qr)
    _EIG = _state(_np_linalg._raise_linalgerror_eigenvalues_nonconvergence)
    _set, _reset = _extobj_contextvar.set, _extobj_contextvar.reset
    _triu = np.triu
except (ImportError, AttributeError):  # pragma: no cover - another numpy
    _ul = None


def _plain(a) -> bool:
    """Whether the fast path applies to ``a``: a numpy float64 array."""
    return type(a) is np.ndarray and a.dtype == _F64 and _ul is not None


def lstsq(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The minimum-norm least-squares solution x of A x = b (:func:`numpy.linalg.lstsq`,
    ``rcond=None``: LAPACK's dgelsd).

    Raises
    ------
    numpy.linalg.LinAlgError
        Where A or b holds NaN or inf.
    """
    if not (_all(_isfinite(A), axis=None) and _all(_isfinite(b), axis=None)):
        raise np.linalg.LinAlgError("least squares of non-finite numbers (the state overflowed)")
    if not (
        _plain(A) and _plain(b) and A.ndim == 2 and b.ndim == 1 and A.shape[0] == b.shape[0] > 0
    ):
        return np.linalg.lstsq(A, b, rcond=None)[0]
    m, n = A.shape
    token = _set(_LSTSQ)
    try:
        x = _ul.lstsq(A, b[:, None], _EPS * max(n, m), signature="ddd->ddid")[0]
    finally:
        _reset(token)
    return x[:, 0]


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x of a x = b for one square ``a`` (n, n) and ``b`` (n,) (:func:`numpy.linalg.solve`:
    LAPACK's dgesv). Raises ``LinAlgError("Singular matrix")`` as it does."""
    if not (_plain(a) and _plain(b) and a.ndim == 2 and b.ndim == 1 and a.shape[0] == a.shape[1]):
        return np.linalg.solve(a, b)
    token = _set(_SINGULAR)
    try:
        return _ul.solve1(a, b, signature="dd->d")
    finally:
        _reset(token)


def qr_complete(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Q, R) of :func:`numpy.linalg.qr` with ``mode="complete"`` for ``a`` (m, n):
    LAPACK's dgeqrf, then dorgqr."""
    q, r, mc = _qr(a)
    return q, (r if mc is None else _triu(r[:mc, :]))


def qr_complete_diagonal(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Q and the diagonal of R of :func:`qr_complete` (without forming R)."""
    q, r, mc = _qr(a)
    return q, np.diagonal(r if mc is None else r[:mc, :])


def _qr(a):
    """(Q, R, None) of numpy.linalg.qr, or (Q, the factored copy of ``a``, the rows of R
    in it) of the same LAPACK calls."""
    if not (_plain(a) and a.ndim == 2):
        return (*np.linalg.qr(a, mode="complete"), None)
    m, n = a.shape
    a = a.astype(_F64, copy=True)  # numpy.linalg.qr's copy, factored in place
    token = _set(_QR)
    try:
        tau = _ul.qr_r_raw(a, signature="d->d")
        if m > n:
            q = _ul.qr_complete(a, tau, signature="dd->d")
            mc = m
        else:
            q = _ul.qr_reduced(a, tau, signature="dd->d")
            mc = min(m, n)
    finally:
        _reset(token)
    return q, a, mc


def eigh(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(eigenvalues ascending, eigenvectors) of the symmetric ``a`` from its lower
    triangle (:func:`numpy.linalg.eigh`: LAPACK's dsyevd)."""
    if not (_plain(a) and a.ndim == 2):
        return tuple(np.linalg.eigh(a))
    token = _set(_EIG)
    try:
        return _ul.eigh_lo(a, signature="d->dd")
    finally:
        _reset(token)


def eigvalsh(a: np.ndarray) -> np.ndarray:
    """The eigenvalues, ascending, of the symmetric ``a`` from its lower triangle
    (:func:`numpy.linalg.eigvalsh`: LAPACK's dsyevd)."""
    if not (_plain(a) and a.ndim == 2):
        return np.linalg.eigvalsh(a)
    token = _set(_EIG)
    try:
        return _ul.eigvalsh_lo(a, signature="d->d")
    finally:
        _reset(token)


def norm(x: np.ndarray) -> float:
    """The 2-norm of the vector ``x`` (n,): sqrt(x . x), :func:`numpy.linalg.norm`'s
    operations; another input goes to it."""
    if type(x) is not np.ndarray or x.ndim != 1 or x.dtype != _F64:
        return float(np.linalg.norm(x))
    return math.sqrt(x.dot(x))
