"""The public entry points: ``sto.solve`` and the names users build problems from.

No logic lives here: :func:`solve` is :func:`sto.core.solve.solve`, which works for any
:class:`~sto.core.problem.Problem` through its hooks (canonical form, equivalent problems,
search starts), so the two-link arm of :mod:`sto.arm` needs no special case.
"""

from __future__ import annotations

from sto.core.search import best_result, to_solution
from sto.core.solve import solve

__all__ = ["solve", "best_result", "to_solution"]
