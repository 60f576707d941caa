"""A singular arc followed with its costates from a bang-bang solution: the start of
:func:`sto.core.singular_arc.solve_arc` read off the bang-bang approximation, the starts
tried, and the result (see :mod:`sto.core.singular_arc`).

A bang-bang solution whose switching function H_ui = lambda . g_i vanishes on an interval
(``sol.certificate.singular_arcs``, status "extremal, singular arc approximated") only
approximates the arc from above by chattering switches of u_i. :func:`follow_arc`
replaces those switches by the arc [a, b], on which u_i is the singular feedback
u_sing(x, lambda) = -lambda . [F, [F, g_i]] / lambda . [g_i, [F, g_i]] and the state
carries the costate (lambda' = -f_x^T lambda, Eq. 10), and solves min tf over that
family with the junction conditions H_ui(a) = 0, d/dt H_ui(a) = 0 and the terminal
conditions Psi = 0 (Eq. 8). The result is kept where the certificate of the control
problem passes (:func:`sto.core.singular_arc.arc_certificate`: the costate integrated
backward from Eq. (15) is a multiple of the arc's, Kelley's condition holds, Eq. (21)
holds off the arc, H is constant and zero) and tf is below the bang-bang tf.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field, replace

import numpy as np

from sto.core.constants import H_MAX
from sto.core.singular_arc.discrete import _derivatives
from sto.core.singular_arc.model import (
    ArcLayout,
    ArcSolution,
    HybridProblem,
    _model,
    hybrid_problem,
)
from sto.core.singular_arc.newton import _kkt_step, solve_arc
from sto.core.status import Status

__all__ = [
    "INDIRECT_STATUS",
    "FollowedArc",
    "arc_candidate",
    "arc_start",
    "follow_arc",
]

#: the status of a singular arc followed with its costates whose certificate passed: the
#: first-order conditions of the control problem hold with the singular feedback on the
#: arc, Kelley's condition too
INDIRECT_STATUS = Status.SINGULAR_ARC.word("costates on the arc, certificate passed")
TRY_ITERATIONS = 20  # Newton iterations per start of the singular-arc element
# ... and a start whose constraint violation has not halved in this many iterations is
# given up as stalled: the starts that run to TRY_ITERATIONS sit on a plateau, a start
# that converges spends fewer on one (benchmarks/RESULTS.md, "Measurements behind the
# solver's rules")
TRY_STALL = 12
#: a tf change below this (time units) is no change: an arc is kept only where its tf is
#: below the bang-bang tf by more (the direct fallback's refinement stops at it too)
TF_TOL = 1e-7


def arc_candidate(sol, arc: tuple | None = None) -> tuple[int, float, float] | None:
    """(control index, t_start, t_end) of ``arc`` (control name, t_start, t_end), default
    the longest of ``sol.certificate.singular_arcs``; None where there is none."""
    arcs = list(sol.certificate.singular_arcs)
    if arc is None:
        if not arcs:
            return None
        arc = max(arcs, key=lambda r: r[2] - r[1])
    name, a, b = arc
    return list(sol.problem.system.control_names).index(name), float(a), float(b)


def arc_start(
    sol, hybrid: HybridProblem, arc: tuple | None = None, end: bool = False, skip: int = 0
):
    """The start of :func:`sto.core.singular_arc.solve_arc` from a bang-bang
    :class:`~sto.Solution` and its singular-arc candidate (``arc`` = (control name,
    t_start, t_end); default: the longest of ``sol.certificate.singular_arcs``), for the
    hybrid problem ``hybrid`` of ``sol.problem``.

    The chattering switches of the candidate's control inside the candidate are replaced
    by the arc: a and b are the first and the last of them, widened by half their mean
    spacing (without two of them, the candidate's ends); the sign after b is the sign the
    bang-bang control has after its last chattering switch; lambda(a) is the bang-bang
    solution's costate (Eq. 10) at a. Where that b passes tf, b is put half way between
    the last chattering switch and tf; ``end``: the arc runs to tf instead; ``skip``: the
    first ``skip`` switches inside the candidate are real switches before the arc. Returns
    (HybridProblem, ArcLayout, z0), or None where the solution has no candidate."""
    cand = arc_candidate(sol, arc)
    if cand is None:
        return None
    i, a0, b0 = cand
    tf = float(sol.tf)
    sw = [[float(t) for t in s] for s in sol.switches]
    signs0 = tuple(int(v) for v in sol.structure.signs0)
    inside = [t for t in sw[i] if a0 <= t <= b0][skip:]
    if len(inside) >= 2:
        half = 0.5 * (inside[-1] - inside[0]) / (len(inside) - 1)
        a, b = inside[0] - half, inside[-1] + half
    else:
        a, b = a0, b0
    a = max(a, 0.0)
    if b >= tf - 1e-9 and inside and not end:  # the arc may still end before tf
        b = 0.5 * (inside[-1] + tf)
    b = min(b, tf)
    to_end = end or b >= tf - 1e-9
    before = [t for t in sw[i] if t < a]
    after = [] if to_end else [t for t in sw[i] if t > b]
    n_in = len(sw[i]) - len(before) - len(after)
    sign_after = signs0[i] * (-1) ** (len(before) + n_in)
    sw[i] = before + after
    p0 = np.array(sol.structure.split(sol.z)[1], float)
    hist = sol.history
    nx = int(hybrid.nx)
    lam_a = np.array([np.interp(a, hist["t"], hist["lam"][:, k]) for k in range(nx)])
    layout = ArcLayout(
        signs0=signs0,
        counts=tuple(len(s) for s in sw),
        control=i,
        before=len(before),
        sign_after=int(sign_after),
        to_end=bool(to_end),
        k1=len(p0),
        nx=nx,
    )
    z0 = np.concatenate(
        [np.array([t for s in sw for t in s]), [a] + ([] if to_end else [b]), p0, lam_a, [tf]]
    )
    return hybrid, layout, z0


def _tries(sol, hybrid: HybridProblem, arc, first) -> Iterator[tuple[str, ArcLayout, np.ndarray]]:
    """The starts in turn, from ``first`` (:func:`arc_start`'s): the start, the other sign
    after the arc; the same with the first switch inside the candidate kept as a real
    switch before a; then both with the arc running to tf."""
    ends = []
    for skip in (0, 1):
        st = arc_start(sol, hybrid, arc, skip=skip) if skip else first
        if st is None:
            break
        _, lay, z = st
        yield f"skip {skip}", lay, z
        if not lay.to_end:
            yield f"skip {skip}, other sign after", replace(lay, sign_after=-lay.sign_after), z
            ends.append(
                (f"skip {skip}, to tf", *arc_start(sol, hybrid, arc, end=True, skip=skip)[1:])
            )
    yield from ends


@dataclass
class FollowedArc:
    """The result of :func:`follow_arc`.

    ``success`` whether an arc was followed and certified below the bang-bang tf;
    ``message`` why not (no candidate, or every start's outcome), else "certified".
    Where ``success`` (NaN, -1 or empty otherwise): ``tf`` the final time, ``control``
    the singular control's index and ``control_name`` its name, ``a``, ``b`` the
    junction times (b = tf where the arc runs to the end), ``switches`` the bang-bang
    switch times per control outside the arc, ``t_arc`` (M + 1,) the step nodes on
    [a, b] and ``u_arc`` (M,) the singular control u_sing on each step (at its first
    node), ``certificate`` the checks of :func:`sto.core.singular_arc.arc_certificate`
    (``passed`` among them), ``error`` the RK4 error estimate |tf(h_max) - tf(h_max / 2)|
    (time units; for a fourth-order method the error of tf(h_max) itself is about 16/15
    of it), ``tf_fine`` the final time on the halved step (:func:`_fine_tf`), ``fine`` that
    re-solve, ``arc`` the :class:`ArcSolution`, ``start`` which start converged,
    ``status`` :data:`INDIRECT_STATUS`. ``bang_bang_tf`` and ``bang_bang_switches`` (per
    control) are those of the approximation it replaces; ``tries`` (label, message,
    certified, tf) of every start run.
    """

    success: bool
    message: str
    bang_bang_tf: float
    bang_bang_switches: list
    tries: list = field(default_factory=list)
    arc: ArcSolution | None = None
    fine: ArcSolution | None = None
    control_name: str = ""
    start: str = ""
    status: str = ""
    tf_fine: float = math.nan

    @property
    def tf(self) -> float:
        """The final time of the followed arc (NaN without one)."""
        return float(self.arc.tf) if self.success else math.nan

    @property
    def a(self) -> float:
        """Where the arc begins (NaN without one)."""
        return float(self.arc.a) if self.success else math.nan

    @property
    def b(self) -> float:
        """Where the arc ends (NaN without one)."""
        return float(self.arc.b) if self.success else math.nan

    @property
    def control(self) -> int:
        """The singular control's index (-1 without an arc)."""
        return int(self.arc.layout.control) if self.success else -1

    @property
    def switches(self) -> list:
        """The bang-bang switch times per control outside the arc."""
        return self.arc.switches if self.success else []

    @property
    def t_arc(self) -> np.ndarray:
        """The step nodes on [a, b] (M + 1,)."""
        return self.arc.t_arc if self.success else np.zeros(0)

    @property
    def u_arc(self) -> np.ndarray:
        """The singular control on each step of [a, b] (M,)."""
        return self.arc.u_arc if self.success else np.zeros(0)

    @property
    def certificate(self) -> dict:
        """The checks of :func:`sto.core.singular_arc.arc_certificate`."""
        return self.arc.certificate if self.arc is not None else {}

    @property
    def error(self) -> float:
        """|tf(h_max) - tf(h_max / 2)|, NaN where the re-solve did not converge."""
        if not self.success or self.fine is None or not self.fine.converged:
            return math.nan
        return abs(self.tf_fine - float(self.arc.tf))

    def record(self) -> dict | None:
        """The JSON-ready ``singular`` field of a record (None without success)."""
        if not self.success:
            return None
        r, fine, layout = self.arc, self.fine, self.arc.layout
        return {
            "tf": float(r.tf),
            "control": int(layout.control),
            "a": float(r.a),
            "b": float(r.b),
            "M": int(len(r.u_arc)),
            "junctions": [float(r.a), float(r.b)],
            "error": float(self.error),
            "order": 4.0,
            "success": True,
            "collapsed": False,
            "levels": [[int(r.n_grid), float(r.tf)], [int(fine.n_grid), self.tf_fine]],
            "switches": [[float(v) for v in s] for s in r.switches],
            "signs0": [int(v) for v in layout.signs0],
            "checks": {k: float(v) for k, v in r.certificate.items()},
            "reduced_min_eig": float(r.reduced_min_eig),
            "iterations": int(r.iterations),
            "start": self.start,
            "status": self.status,
            "t_grid": [float(v) for v in r.t_arc],
            "u_grid": [float(v) for v in r.u_arc],
            "bang_bang_tf": float(self.bang_bang_tf),
            "bang_bang_switches": list(self.bang_bang_switches),
        }


def follow_arc(
    sol, arc: tuple | None = None, h_max: float = H_MAX, hybrid: HybridProblem | None = None
) -> FollowedArc:
    """Follow the singular arc of a bang-bang solution with its costates (see the module).

    The chattering switches of the candidate control inside the candidate interval
    (``arc`` = (control name, t_start, t_end); default: the longest of
    ``sol.certificate.singular_arcs``) are replaced by an arc [a, b] on which

        u_i = u_sing(x, lambda) = -lambda . [F, [F, g_i]] / lambda . [g_i, [F, g_i]]

    (F the drift and the other controls' bang-bang columns, [., .] the Lie bracket;
    d2/dt2 H_ui = 0 on an arc of order 1), with y = (x, lambda) integrated by RK4 with
    lambda' = -f_x^T lambda (Eq. 10). Unknowns: the other switch times, a, b, the free
    initial values p0 (Eq. 7), lambda(a) and tf; constraints: Psi = 0 (Eq. 8),
    H_ui(a) = lambda . g_i = 0 and d/dt H_ui(a) = lambda . [F, g_i] = 0 (the junction),
    |lambda(a)| = 1. min tf by Newton-KKT with exact Hessians
    (:func:`sto.core.singular_arc.solve_arc`), from the starts of :func:`arc_start`
    (the other sign after b, one switch kept before a, the arc to tf), each at most
    ``TRY_ITERATIONS`` iterations and given up when stalled (``TRY_STALL``). The first
    start that converges, whose certificate passes (Eq. 15's costate a multiple of the
    arc's, Kelley's condition -lambda . [g_i, [F, g_i]] >= 0, Eq. (21) off the arc, H
    constant and zero by Eq. (20), Eq. (16)'s transversality) and whose tf is below
    the bang-bang tf by more than ``TF_TOL`` is kept, then re-solved on the halved step
    for the RK4 error estimate.

    Parameters
    ----------
    sol : a bang-bang :class:`~sto.Solution` (its certificate names the candidates).
    arc : (control name, t_start, t_end), or None: the longest candidate.
    h_max : largest RK4 step (time units).
    hybrid : the problem in CasADi terms; default :func:`hybrid_problem` of
        ``sol.problem`` (a :class:`sto.core.symbolic.SymbolicProblem`).

    Returns
    -------
    FollowedArc
        ``success`` False with a ``message`` where the solution has no singular-arc
        candidate or no start is certified below the bang-bang tf. Its status word
        (``status``, :data:`INDIRECT_STATUS`) says what is proven: the first-order
        conditions of the control problem with the singular feedback on the arc, not
        second-order ones (``arc.reduced_min_eig`` > 0 is a strict local minimum
        within the family of the layout only).
    """
    bang = {
        "bang_bang_tf": float(sol.tf),
        "bang_bang_switches": [len(s) for s in sol.switches],
    }
    if arc is None and not list(sol.certificate.singular_arcs):
        return FollowedArc(False, "no singular-arc candidate (certificate.singular_arcs)", **bang)
    if hybrid is None:
        hybrid = hybrid_problem(sol.problem)
    label, r, tries = _first_certified(sol, hybrid, arc, h_max)
    if r is None:
        why = "; ".join(
            f"{lb}: {msg}, tf {tf:.6f}{', certified' if ok else ''}" for lb, msg, ok, tf in tries
        )
        return FollowedArc(
            False, f"no start certified below the bang-bang tf ({why})", **bang, tries=tries
        )
    layout = r.layout
    fine = solve_arc(hybrid, layout, r.z, h_max=0.5 * h_max, certify=False)
    i = layout.control
    return FollowedArc(
        True,
        "certified",
        **bang,
        tries=tries,
        arc=r,
        fine=fine,
        control_name=str(sol.problem.system.control_names[i]),
        start=label,
        status=INDIRECT_STATUS,
        tf_fine=_fine_tf(hybrid, fine),
    )


def _first_certified(sol, hybrid: HybridProblem, arc, h_max: float):
    """(label, ArcSolution, tries) of the first start of :func:`_tries` that converges,
    passes its certificate and is below the bang-bang tf by more than ``TF_TOL``; the
    ArcSolution None where none does. ``tries``: (label, message, certified, tf) each."""
    tries = []
    for label, layout, z0 in _tries(sol, hybrid, arc, arc_start(sol, hybrid, arc)):
        r = solve_arc(hybrid, layout, z0, h_max=h_max, maxiter=TRY_ITERATIONS, stall=TRY_STALL)
        passed = bool(r.certificate.get("passed"))
        tries.append((label, r.message, passed, float(r.tf)))
        if r.converged and passed and r.tf < float(sol.tf) - TF_TOL:
            return label, r, tries
    return "", None, tries


def _fine_tf(hybrid: HybridProblem, fine: ArcSolution) -> float:
    """The final time on the halved step: ``fine.tf``, or, where the re-solve stopped at
    its start (the RK4 error of the constraints below :func:`solve_arc`'s tolerances, so
    ``fine.tf`` would repeat tf), tf plus the tf component of one Newton-KKT step on the
    halved step's grid, the linearised change of tf, second order in that residual."""
    if not fine.converged or fine.iterations > 1:
        return float(fine.tf)
    model = _model(hybrid, fine.layout.control)
    d = _derivatives(model, fine.layout, fine.z, fine.n_grid, np.asarray(hybrid.bounds, float))
    return float(fine.tf + _kkt_step(d)[0][-1])
