"""Least squares that refuses non-finite input.

LAPACK's least-squares drivers print ``On entry to DLASCL parameter number 4 had an
illegal value`` to the terminal (not as a Python warning) when a matrix holds NaN or inf:
a start whose state overflowed. :func:`lstsq` raises ``LinAlgError`` instead, which the
callers already handle as a failed step or a rejected start, so nothing reaches the user's
terminal; for finite input it is :func:`numpy.linalg.lstsq` with ``rcond=None``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["lstsq"]


def lstsq(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The minimum-norm least-squares solution x of A x = b.

    Raises
    ------
    numpy.linalg.LinAlgError
        Where A or b holds NaN or inf.
    """
    if not (np.isfinite(A).all() and np.isfinite(b).all()):
        raise np.linalg.LinAlgError("least squares of non-finite numbers (the state overflowed)")
    return np.linalg.lstsq(A, b, rcond=None)[0]
