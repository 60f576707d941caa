"""A singular arc as an element of the switch-time problem, solved with exact Hessians.

The paper stops at "the number of switches is not unique" (Sec. "Singular Regions"): on a
singular arc of control u_i the switching function H_ui = lambda . g_i(x) vanishes on an
interval and a finite set of switches only approaches the optimum from above. Here the arc
is a structure element of its own (issue 11, item 1).

**The singular control.** The dynamics are control affine, x' = F(x) + g_i(x) u_i (F the
drift plus the other controls' bang-bang columns, Eqs 1-2 for the arm). With
lambda' = -f_x^T lambda (Eq. 10) and the Lie bracket [a, b] = b_x a - a_x b::

    H_ui          = lambda . g_i                                   (Eq. 19's H_u)
    d/dt H_ui     = lambda . [F, g_i]                              (u_i drops out)
    d2/dt2 H_ui   = lambda . [F, [F, g_i]] + u_i lambda . [g_i, [F, g_i]]

so on an arc of order 1 u_i = u_sing(x, lambda) = -lambda . [F, [F, g_i]] /
lambda . [g_i, [F, g_i]] (:func:`singular_feedback`, derived by CasADi's automatic
differentiation of the model, not typed by hand), and the generalized Legendre-Clebsch
(Kelley) condition for a minimum of H is -lambda . [g_i, [F, g_i]] >= 0.

**The element** (:func:`solve_arc`). On [a, b] the state is augmented by the costate,
y = (x, lambda), integrated with y' = (f(x, u), -f_x(x, u)^T lambda) at u_i = u_sing(x,
lambda); outside [a, b] the controls are bang-bang with their switch times. The unknowns
are z = (switch times, a, b, the free initial state p0, lambda(a), tf); the constraints
are the terminal conditions Psi = 0 (Eq. 8), the junction conditions H_ui = 0 and
d/dt H_ui = 0 at a (then u_sing keeps H_ui = 0 on the whole arc) and |lambda(a)| = 1
(u_sing is homogeneous of degree 0 in lambda). Every control of this family is
admissible while u_sing stays in its bounds, and the optimal control is in the family
(its own costate satisfies the junction conditions), so min tf over the family is the
optimum of the control problem near it.

The discrete map is RK4 on the step nodes of :func:`sto.core.system.substeps` (a
uniform grid and every event time), as in :mod:`sto.core.second_order`, and so are its
exact first and second derivatives: the step Jacobians and Hessians of the bang-bang
steps and of the augmented arc steps are CasADi's, compiled once per model; the chain
rule through the steps is that module's. Newton's method on the KKT conditions (with a
shift where the reduced Hessian is not positive definite, a trust region, the event
ordering, and an l1 merit line search) solves the problem in a few iterations from a
bang-bang approximation of the arc.

**The certificate** (:func:`arc_certificate`). The costate of the control problem is
integrated backward from lambda(tf) = Psi_x^T nu (Eq. 15). On the arc it must be a positive
multiple of the arc's own costate (then H_ui = 0 and d/dt H_ui = 0 hold there), Kelley's
condition must hold with it, u_sing must stay inside its bound; outside, every control
must minimise H (Eq. 21: u_j = -sign(H_uj) bound_j), H must be constant (= 0 at the
free tf) and the free initial state must satisfy its transversality condition.

**From a bang-bang solution** (:func:`follow_arc`, :mod:`sto.core.singular_arc.follow`):
the chattering switches inside the solution's singular-arc candidate are replaced by
the arc, lambda(a) is read off the bang-bang costate, several starts are tried, and the
arc is kept where its certificate passes below the bang-bang tf. Any problem written in
CasADi terms serves: :func:`hybrid_problem` of a :class:`sto.core.symbolic.SymbolicProblem`
(the library's Dubins car, :mod:`sto.examples.library`), the arm's own hybrid problem
(:func:`sto.arm.singular.arm_hybrid_problem`).
"""

from __future__ import annotations

from sto.core.singular_arc.certificate import CERT_TOL, arc_certificate
from sto.core.singular_arc.follow import (
    INDIRECT_STATUS,
    FollowedArc,
    arc_candidate,
    arc_start,
    follow_arc,
)
from sto.core.singular_arc.model import (
    ArcLayout,
    HybridProblem,
    hybrid_problem,
    singular_feedback,
)
from sto.core.singular_arc.newton import ArcSolution, solve_arc

__all__ = [
    "HybridProblem",
    "hybrid_problem",
    "ArcLayout",
    "ArcSolution",
    "singular_feedback",
    "solve_arc",
    "arc_certificate",
    "CERT_TOL",
    "follow_arc",
    "FollowedArc",
    "arc_candidate",
    "arc_start",
    "INDIRECT_STATUS",
]
