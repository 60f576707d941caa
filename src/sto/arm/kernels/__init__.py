"""The arm's compiled kernels: Eqs (1)-(4) and their RK4 arcs, in C (``arm.c``, loaded by
:mod:`sto.arm.kernels.arm_c`) where a C compiler works, else their numba twins
(:mod:`sto.arm.kernels.arm_numba`), which give the same numbers bit for bit
(:mod:`sto.core.kernels` says how, and what ``STO_KERNELS=numba`` does)."""

from __future__ import annotations

import functools

__all__ = ["arm"]


@functools.cache
def arm():
    """:mod:`sto.arm.kernels.arm_c` where its C compiles, else
    :mod:`sto.arm.kernels.arm_numba` (the same functions, the same numbers)."""
    from sto.arm.kernels import arm_c

    if arm_c.available():
        return arm_c
    from sto.arm.kernels import arm_numba

    return arm_numba
