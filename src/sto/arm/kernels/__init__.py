"""The arm's compiled kernels: Eqs (1)-(4) and their RK4 arcs, in C (``arm.c``, loaded by
:mod:`sto.arm.kernels.arm_c`) where a C compiler works, else their numba twins
(:mod:`sto.arm.kernels.arm_numba`), which give the same numbers bit for bit
(:mod:`sto.core.kernels` says how, and what ``STO_KERNELS=numba`` does)."""

from __future__ import annotations

import functools

__all__ = ["arm", "seed_kernels"]


@functools.cache
def arm():
    """:mod:`sto.arm.kernels.arm_c` where its C compiles, else
    :mod:`sto.arm.kernels.arm_numba` (the same functions, the same numbers)."""
    from sto.arm.kernels import arm_c

    if arm_c.available():
        return arm_c
    from sto.arm.kernels import arm_numba

    return arm_numba


@functools.cache
def seed_kernels():
    """The Seed's step map on the arm (:mod:`sto.arm.seed`): :mod:`sto.arm.kernels.seed_c`
    where its C compiles, else :mod:`sto.arm.kernels.seed_numba` (the same numbers)."""
    from sto.arm.kernels import seed_c

    if seed_c.available():
        return seed_c
    from sto.arm.kernels import seed_numba

    return seed_numba
