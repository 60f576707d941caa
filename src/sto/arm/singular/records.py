"""The ``singular`` field of the arm's records: which bang-bang solutions are worth it,
and their singular form by the element or the direct fallback (see
:mod:`sto.arm.singular`)."""

from __future__ import annotations

from sto.arm.singular.direct import resolve_solution
from sto.arm.singular.element import indirect_record
from sto.core.status import Status, is_extremal

CHATTER = 3  # this many switches of one control inside its candidate: chattering


def worth_resolving(status: str, arcs, switches) -> bool:
    """Whether a bang-bang extremal's singular-arc candidate is worth the direct fallback:
    its status is "extremal, singular arc approximated" (Eq. (21) violated inside the
    candidate, :mod:`sto.core.status`), or at least :data:`CHATTER` switches of the
    candidate's control lie inside it (a chattering approximation, even one whose
    switch times are a strict local minimum of the switch-time problem)."""
    if not is_extremal(status) or not arcs:
        return False
    if Status.parse(status) is Status.SINGULAR_APPROXIMATED:
        return True
    names = ("u_s", "u_e")
    for name, a, b in arcs:
        sw = switches[names.index(name)] if name in names else []
        if sum(1 for t in sw if a <= float(t) <= b) >= CHATTER:
            return True
    return False


#: try the singular-arc element (costates on the arc, sto.core.singular_arc) before the
#: direct fallback; False: the direct fallback alone (for A/B comparisons)
INDIRECT = True


def singular_record(sol, direct: bool = True, **options) -> dict | None:
    """The ``singular`` field of a solution record: the singular-arc element
    (:func:`indirect_record`: costates on the arc, certificate passed) on the solution's
    longest singular-arc candidate, else :func:`resolve_solution` (the direct fallback;
    always when ``options`` are given, which are its options; never when ``direct`` is
    False: then None where the element does not pass), with the control on the
    arc (``t_grid`` (M + 1,), ``u_grid`` (M,)) and the bang-bang approximation it
    replaces (``bang_bang_tf``, ``bang_bang_switches`` per control). Only for a solution
    worth it (:func:`worth_resolving`); None otherwise, or where the candidate is no arc
    (:meth:`SingularResult.is_arc`): then the bang-bang record stands."""
    if not worth_resolving(sol.status, sol.certificate.singular_arcs, sol.switches):
        return None
    if INDIRECT and not options:
        rec = indirect_record(sol)
        if rec is not None or not direct:
            return rec
    r = resolve_solution(sol, **options)
    if r is None or not r.is_arc(float(sol.tf)):
        return None
    out = r.to_dict()
    out.update(
        # the NLP's first-order conditions hold and, on the arc, H_u vanishes and
        # Kelley's condition holds
        status=Status.SINGULAR_ARC.word(f"direct fallback, M = {r.M}"),
        t_grid=[float(v) for v in r.t_grid],
        u_grid=[float(v) for v in r.u_grid],
        bang_bang_tf=float(sol.tf),
        bang_bang_switches=[len(s) for s in sol.switches],
    )
    return out


def singular_from_record(rec: dict, direct: bool = True, **options) -> dict | None:
    """:func:`singular_record` for a JSON record of the arm (a sweep point or a case):
    the record's bang-bang solution is re-solved warm (``insert=False``, the record's own
    structure), then its longest singular-arc candidate resolved. None where the record
    has no candidate, is not an extremal, or the candidate is no arc."""
    from sto.arm.guess import ArmGuess
    from sto.arm.problems import problem_from_spec
    from sto.arm.spec import ProblemKind
    from sto.core.solve import solve

    cert = rec.get("certificate") or {}
    switches = [rec.get("ts") or [], rec.get("te") or []]
    if not worth_resolving(str(rec.get("status", "")), cert.get("singular_arcs"), switches):
        return None
    if rec.get("problem") not in tuple(ProblemKind):
        return None
    problem = problem_from_spec(rec, where=str(rec.get("_source", "record")))
    if problem.equivalents():  # D = 4: the record is a fixed-end-point solution
        return None
    sol = solve(problem, ArmGuess.from_record(rec), insert=False)
    return singular_record(sol, direct=direct, **options) if sol.converged else None


def singular_forms(name: str, recs: list[dict], say=None, direct: bool = True) -> int:
    """The singular form (:func:`singular_from_record`; ``direct`` passed on) of every
    record with a singular-arc candidate, as its ``singular`` field (None where there is
    none); the number resolved. ``say``: a callable taking one progress line, or None."""
    n = 0
    for rec in recs:
        s = singular_from_record(rec, direct=direct)
        rec["singular"] = s
        if s is not None:
            n += 1
            if say:
                D, tf = float(rec["D"]), float(rec["tf"])
                say(f"{name} D = {D:g}: singular arc, tf {tf:.6f} -> {s['tf']:.6f}")
    return n
