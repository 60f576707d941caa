"""One BLAS thread inside a solve, whatever the environment says.

The matrices of a solve are tiny (tens of rows), so threads buy no speed; they only make
the rounding of a matrix product or a factorisation depend on how OpenBLAS splits the
work, and with it a solver's path (issue 30: one solve ended "not converged" with two
threads and "strict local minimum" with one). :func:`one_blas_thread` limits every BLAS
the process has loaded (numpy's and scipy's OpenBLAS) to one thread for the duration of
the outermost decorated call, through threadpoolctl, and restores the previous limits
after it. The choice of OpenBLAS kernel (``OPENBLAS_CORETYPE``) cannot be undone this
way; the solver's decisions are made robust to it instead (:mod:`sto.core.optimize`).
"""

from __future__ import annotations

import functools
import threading

__all__ = ["one_blas_thread"]

_state = threading.local()
_controller = None  # threadpoolctl.ThreadpoolController, made at the first solve


def _blas_controller():
    """The controller of the BLAS libraries loaded now (made once: by the first solve the
    solver's modules have loaded numpy's and scipy's)."""
    global _controller
    if _controller is None:
        from threadpoolctl import ThreadpoolController

        _controller = ThreadpoolController()
    return _controller


def one_blas_thread(fn):
    """Decorator: run ``fn`` with every loaded BLAS limited to one thread (nested calls
    pay nothing: only the outermost sets and restores the limit)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        if getattr(_state, "depth", 0):
            return fn(*args, **kwargs)
        _state.depth = 1
        try:
            with _blas_controller().limit(limits=1, user_api="blas"):
                return fn(*args, **kwargs)
        finally:
            _state.depth = 0

    return wrapper
