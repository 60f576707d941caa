"""The compiled loops of a solve: C by default, numba where no C compiler works.

Every loop that a solve runs at each evaluation (the arcs of a schedule, the sensitivity
recursions of the second derivatives, the switching conditions, the Seed's penalised
problem; and a model's own, such as the arm's :mod:`sto.arm.kernels`) exists twice: as
C code shipped in the package, and as its numba twin, the same operations in the same
order. Both give the same numbers bit for bit (neither allows floating-point contraction
or reassociation; both call the C library's sin, cos and sqrt, and the Seed's both call
scipy's LAPACK dgelsd), so which one runs changes only the start-up: the C library is
compiled once into ``$STO_CACHE`` (:mod:`sto.core.ccache`) and loaded by ctypes at a
few milliseconds, where importing numba and loading its cached kernels costs ~0.5 s of a
process (benchmarks/RESULTS.md, "What a warm `sto solve` pays at start-up (issue 34)").

``STO_KERNELS=numba`` forces the numba twins (the tests compare both); otherwise numba
is imported only where the C code does not compile.
"""

from __future__ import annotations

import functools

from sto.core.kernels.loader import BACKEND_ENV, CFLAGS, c_library, use_numba

__all__ = ["CFLAGS", "BACKEND_ENV", "use_numba", "c_library", "core", "seed_kernels"]


@functools.cache
def core():
    """The kernels of sto.core: :mod:`sto.core.kernels.core_c` where its C compiles,
    else :mod:`sto.core.kernels.core_numba` (the same functions, the same numbers)."""
    from sto.core.kernels import core_c

    if core_c.available():
        return core_c
    from sto.core.kernels import core_numba

    return core_numba


@functools.cache
def seed_kernels():
    """The loops of the Seed (:mod:`sto.core.seed`): :mod:`sto.core.kernels.seed_c` where
    its C compiles and LAPACK's dgelsd is found, else :mod:`sto.core.kernels.seed_numba`."""
    from sto.core.kernels import seed_c

    if seed_c.available():
        return seed_c
    from sto.core.kernels import seed_numba

    return seed_numba
