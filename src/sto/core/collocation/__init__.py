"""Direct transcription of any minimum-time problem, CasADi + IPOPT (issues 31 and 33).

The two-link arm's collocation (:mod:`sto.arm.collocation`) made generic: an independent
cross-check of STO for every problem whose system gives f(x, u) of Eq. (6) as a CasADi
expression (``rhs_symbolic``; :class:`sto.SymbolicSystem`) and whose boundary conditions
give x(t0) = x0(p0) (Eq. 7) and Psi(x(tf), p0) = 0 (Eq. 8) symbolically
(:class:`sto.SymbolicProblem`, :func:`sto.fixed_endpoints`). The controls are *not*
assumed bang-bang, and the minimum time is found by a general NLP solver.

Transcription (:mod:`~sto.core.collocation.nlp`)
------------------------------------------------
Multiple shooting with RK4 substeps, as the arm's: time is scaled, t = tf * tau, the
horizon cut into N equal intervals; the decision variables are tf, the k1 free initial
values p0, the states at the N + 1 nodes and one constant control vector per interval,
|u_i| <= bounds[i]. On each interval the state equations (Eq. 6) are integrated by
``substeps`` classical RK4 steps and the end state matched to the next node; X_0 =
x0(p0) (Eq. 7) and Psi(X_N, p0) = 0 (Eq. 8) are equality constraints; IPOPT minimises
J = tf (Eq. 9) with the exact Hessian of the Lagrangian from CasADi.

Errors. The integration error is O(h^4) globally (h = tf / N / substeps), so a converged
point is, to that accuracy, a feasible piecewise constant control of the continuous
problem, and its tf an upper bound of the continuous minimum time of the same local
minimum: STO's tf (bang-bang, switch times free) may not exceed it by more than that
integration error. The dominant error is the control parametrisation: a switch inside an
interval becomes an intermediate control value there, which costs O(h^2) in the state;
singular arcs come out as intermediate controls over many intervals.
:func:`~sto.core.collocation.solve.mesh_error` gives |tf_N - tf_2N|.

Starts (:mod:`~sto.core.collocation.starts`)
--------------------------------------------
A guess (an STO :class:`~sto.core.solution.Guess` or :class:`~sto.core.solution.Solution`:
its bang-bang controls averaged exactly onto the mesh, the states integrated from
x0(p0)), solved with a small barrier start so that IPOPT stays in its local minimum; or
the broad starts: zero controls and random bang-bang controls from a fixed seed. Several
starts are solved on ``N_COARSE`` intervals first and the best refined on N.

Back to STO: :func:`~sto.core.collocation.solve.guess_from` reads the switch structure
(zero crossings of each control, initial signs, p0) off a result, so that
``sto.solve(problem, guess_from(result))`` starts from it.
"""

from sto.core.collocation.nlp import DEFAULT_SUBSTEPS, IPOPT_OPTIONS, IPOPT_WARM_OPTIONS
from sto.core.collocation.solve import (
    DEFAULT_INTERVALS,
    N_COARSE,
    CollocationResult,
    collocate,
    guess_from,
    mesh_error,
    resolve,
)
from sto.core.collocation.starts import CollocationStart, broad_starts

__all__ = [
    "CollocationResult",
    "CollocationStart",
    "collocate",
    "resolve",
    "mesh_error",
    "guess_from",
    "broad_starts",
    "DEFAULT_INTERVALS",
    "DEFAULT_SUBSTEPS",
    "N_COARSE",
    "IPOPT_OPTIONS",
    "IPOPT_WARM_OPTIONS",
]
