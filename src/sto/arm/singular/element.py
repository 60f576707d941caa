"""The singular-arc element started from a bang-bang solution of the arm: its start, and
the record of an arc followed with its costates (see :mod:`sto.arm.singular`). The
start and the tries are :mod:`sto.core.singular_arc.follow`'s, with the arm's hybrid
problem (:func:`sto.arm.singular.hybrid.arm_hybrid_problem`, Eqs 1-5)."""

from __future__ import annotations

from sto.arm.singular.hybrid import arm_hybrid_problem
from sto.core.constants import H_MAX
from sto.core.singular_arc import follow
from sto.core.singular_arc.follow import INDIRECT_STATUS, TRY_ITERATIONS, TRY_STALL

__all__ = ["INDIRECT_STATUS", "TRY_ITERATIONS", "TRY_STALL", "arc_start", "indirect_record"]


def arc_start(sol, arc: tuple | None = None, end: bool = False, skip: int = 0):
    """:func:`sto.core.singular_arc.follow.arc_start` for a bang-bang
    :class:`~sto.Solution` of the arm, with its hybrid problem
    (:func:`arm_hybrid_problem`): (HybridProblem, ArcLayout, z0), or None where the
    solution has no singular-arc candidate (``arc``, ``end``, ``skip`` as there)."""
    if follow.arc_candidate(sol, arc) is None:
        return None
    return follow.arc_start(sol, arm_hybrid_problem(sol.problem), arc, end=end, skip=skip)


def indirect_record(sol, arc: tuple | None = None, h_max: float = H_MAX) -> dict | None:
    """The ``singular`` field of a record from the singular-arc element
    (:func:`sto.core.singular_arc.follow_arc` with the arm's hybrid problem): None where
    it does not converge, its certificate fails, or it is not below the bang-bang tf.

    ``error`` is |tf(h_max) - tf(h_max / 2)| (the RK4 error of the arc, re-solved on the
    halved step); ``t_grid``, ``u_grid`` the singular control at the step nodes of the
    arc (for plotting; ``M`` is their number)."""
    if follow.arc_candidate(sol, arc) is None:
        return None
    hybrid = arm_hybrid_problem(sol.problem)
    return follow.follow_arc(sol, arc, h_max=h_max, hybrid=hybrid).record()
