"""Where the C kernels come from: the package's C files compiled with :data:`CFLAGS` into
``$STO_CACHE`` (:mod:`sto.core.ccache`) and loaded by ctypes, unless ``STO_KERNELS=numba``
asks for the numba twins (:mod:`sto.core.kernels`)."""

from __future__ import annotations

import ctypes
import functools
import os
from pathlib import Path

import numpy as np

from sto.core.ccache import cached_library

__all__ = [
    "CFLAGS",
    "BACKEND_ENV",
    "use_numba",
    "c_library",
    "c_library_of",
    "address",
    "bind",
    "f64",
]

# no -ffast-math, no contraction into FMA: every operation rounds as in the numba twin.
# -O3 (inlining, unrolling, vectorised element-wise loops) changes the speed only: gcc
# vectorises no floating-point reduction without -fassociative-math, which is not given
CFLAGS = "-O3 -ffp-contract=off -fno-fast-math"
BACKEND_ENV = "STO_KERNELS"  # "numba": the numba twins; unset or "c": C where it compiles


def use_numba() -> bool:
    """True where ``STO_KERNELS=numba`` asks for the numba twins."""
    return os.environ.get(BACKEND_ENV, "c").strip().lower() == "numba"


def address(a, _addressof=ctypes.addressof, _from_buffer=ctypes.c_char.from_buffer) -> int:
    """The address of the first element of the C-contiguous array ``a``, for a ctypes
    argument typed ``c_void_p``. ``ctypes.c_char.from_buffer`` reads it through the buffer
    protocol at a third of the cost of ``a.ctypes.data`` (which builds numpy's ctypes
    helper object at every call; a solve passes some 700 arrays: the two functions are
    bound as defaults, local names); read-only and empty arrays, which it refuses, take
    the helper."""
    try:
        return _addressof(_from_buffer(a))
    except (TypeError, ValueError, BufferError):  # read-only, or no byte to point at
        return a.ctypes.data


@functools.cache
def c_library(source: str) -> ctypes.CDLL | None:
    """The C file ``source`` (a path) compiled with :data:`CFLAGS` and loaded; None where
    ``STO_KERNELS=numba`` or no C compiler works."""
    return c_library_of(source)


@functools.cache
def c_library_of(*sources: str) -> ctypes.CDLL | None:
    """The C files ``sources`` (paths) compiled as one translation unit, in that order (a
    file may call the static functions of those before it), as :func:`c_library`."""
    if use_numba():
        return None
    src = "".join(Path(s).read_text() for s in sources) + f"/* {CFLAGS} */\n"
    try:
        return ctypes.CDLL(str(cached_library(src, "sto_kernels", CFLAGS)))
    except OSError:  # no compiler, or it failed (ccache.CompileError)
        return None


def bind(functions: dict, signatures: dict, *sources: str) -> bool:
    """Fill ``functions`` (once: a loader's module dict) with the functions of
    ``signatures`` (name -> (argtypes, restype)) of the library compiled from ``sources``
    (:func:`c_library_of`), typed for ctypes; True where they are there, False where
    ``STO_KERNELS=numba`` or no C compiler works."""
    if not functions:
        lib = c_library_of(*sources)
        if lib is None:
            return False
        for name, (args, res) in signatures.items():
            fn = getattr(lib, name)
            fn.argtypes, fn.restype = args, res
            functions[name] = fn
    return True


# ``a`` as a C-contiguous float64 array (no copy where it is one already); a partial, not
# a function: some 300 calls a solve, without a Python frame each
f64 = functools.partial(np.ascontiguousarray, dtype=np.float64)
