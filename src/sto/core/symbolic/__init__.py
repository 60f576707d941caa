"""Any bang-bang system from one symbolic model: f(x, u) and the boundary conditions,
written once in CasADi terms, with derivatives and compiled trajectory kernels derived.

:class:`SymbolicSystem` (Eq. 6) derives f_x and f_u and compiles the arc integrators of
:class:`sto.core.system.BangBangSystem` to C; :class:`SymbolicProblem` (Eqs 7-8) derives
the Jacobians of x(t0) and Psi; :func:`fixed_endpoints` poses the common end-point
problems in one call. Both carry their symbolic forms, so the second-order conditions of
:mod:`sto.core.second_order` and ``method="newton"`` work for them unchanged.

Importing this package imports neither CasADi nor numba. A model written in arithmetic
alone is keyed by the trace of its expressions (:mod:`sto.core.symbolic.trace`), so a
warm solve finds its compiled libraries through :mod:`sto.core.libindex` without
CasADi; any other model is built through CasADi when it is made.
"""

from sto.core.symbolic.problem import SymbolicProblem, fixed_endpoints
from sto.core.symbolic.system import SymbolicSystem

__all__ = ["SymbolicSystem", "SymbolicProblem", "fixed_endpoints"]
