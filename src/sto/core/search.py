"""Search for one problem from many starts: STO on each, distinct minima merged.

The generic part of the no-guess search, for any bang-bang system:

1. **Starts** come from ``problem.search_starts()`` (a hook; without its own starts a
   problem gets those of the continuous relaxation, the Seed of Eqs 31-32 from a few
   starts, :func:`sto.core.relaxation.relaxation_starts`, whose number does not grow with
   the number of controls; the enumeration :func:`structure_starts` of initial sign
   patterns x switch counts per control with evenly spread switches, (MAX_ENUM_SWITCHES
   + 1)^m x 2^m solves, runs after phase 2 only if they certify nothing, or alone with
   ``generic_starts="enumeration"``). The hook returns a list whose items are
   :class:`Start` objects (the cheap first tier, all run) and *tiers*: callables
   ``tier(found) -> iterable of Start`` (``found``: the certified results so far), run in
   order, each only while :func:`saturated` says more minima may exist.
2. **Phase 1**: STO on every start and initial sign pattern, no switch insertion;
   a start that is an image of one already solved under an exact symmetry of the
   problem (``problem.start_images``; the arm: reversal + mirror of symmetric fixed end
   points) is skipped, as is an exact repeat, and a generated start that cannot be
   restored onto Psi = 0 is dropped (:data:`PHASE1_UNRESTORED`).
3. **Phase 2**: the fastest results that fail only Eq. (21) (and at most the checks that
   a finer RK4 grid passes, :data:`sto.core.pontryagin.GRID_CHECKS`) get switch pairs
   inserted where H_ui has the wrong sign (how singular arcs are approximated).
4. **Phase 3**: where the best minimum has a singular-arc candidate, a switch pair inside
   it may still lower tf.

Stopping rule. After n local searches (phase-1 solves that certified) have found w
distinct minima, the Bayesian estimate of the number of minima of Boender & Rinnooy Kan
(Math. Programming 37, 1987) is w (n - 1) / (n - w - 2); the expensive tiers stop when it
is below w + 0.5, i.e. when further starts are unlikely to find a new minimum. The
estimate assumes that starts fall into basins at random; a narrow basin that no start
reaches is not found (the paper: narrow minima are "not easy to find").

Certified results equal up to the problem's symmetries (compared in its canonical form,
``problem.canonical``) are merged, and the fastest is returned with the list of distinct
local minima. This is a local method run from many starts: its result is a certified
local minimum (it passes the necessary conditions of Eqs 10-21), global only as far as
the starts reach.
"""

from __future__ import annotations

import itertools
import math
import sys
import time

import numpy as np

from sto.core.blas import one_blas_thread
from sto.core.constants import SAME_MINIMUM_TF
from sto.core.optimize import (
    DEFAULT_METHOD,
    StructureResult,
    insert_pairs,
    solve_structure,
)
from sto.core.pontryagin import GRID_CHECKS, Tolerances, certify
from sto.core.problem import Problem, sign_patterns
from sto.core.second_order import attach_ssc
from sto.core.simulate import H_MAX, Structure, evaluate, grid_count
from sto.core.solution import Solution, status_of
from sto.core.start import RELAXATION_PREFIX, Start

__all__ = [
    "global_search",
    "structure_starts",
    "spread_fractions",
    "SPREADS",
    "saturated",
    "Start",
    "best_result",
    "to_solution",
]

SAME_SINGULAR_TF = 1e-3
SINGULAR_REFINE = 2  # rounds of phase 3
REFINE = 3  # candidates (Eq. 21 violated) refined by switch insertion, at most
REFINE_MARGIN = 0.03  # ... and only those within 3% of the best certified tf: inserting
# switches lowers tf by about 1% in the singular cases (the paper: "~1% change in tf")


GENERIC_STARTS = ("relaxation", "enumeration")  # global_search's generic_starts
#: an enumeration of at most this many solves (starts x sign patterns) runs after the
#: relaxation while the stopping rule is open; a larger one only if nothing certified
SMALL_ENUMERATION = 16
MAX_ENUM_SWITCHES = 3  # structure_starts: switches per control, at most
ENUM_TF_SCALES = (1.0,)  # ... tried at these multiples of the time scale
SPREADS = ("even", "cosine")  # ... and these placements of the switches (see spread_fractions)
# Phase 1 gives up a generated start (``starts=None``) that cannot be restored onto Psi = 0
# (Newton-KKT's "restoration failed") instead of handing it to SLSQP: such starts reach no
# minimum that other starts miss, and cost time (benchmarks/RESULTS.md, 'Measurements
# behind the solver's rules'). Given starts (``starts=...``: the printed guesses of ``sto
# case``, the audit's collocation structures) and a solve from a user's guess still fall
# back to SLSQP.
PHASE1_UNRESTORED = False
PHASE1_MAXITER = 50  # SLSQP iterations of a phase-1 fallback (Newton-KKT keeps its own 30):
# most failing fallbacks ran to the default 150 (the arm at mu = 2, D = 3.8: 47 of 83,
# 85% of the SLSQP time); one that stops beside a minimum is polished by Newton-KKT
# (:func:`sto.core.optimize.newton_with_fallback`), so the cap loses none of the 120
# sweep points' minima (benchmarks/RESULTS.md)


def spread_fractions(c: int, spread: str) -> tuple[float, ...]:
    """Where the c switches of one control sit, as fractions of tf.

    ``"even"``: (k + 1) / (c + 1), k = 0..c-1. ``"cosine"``: the interior
    Chebyshev-Gauss-Lobatto points (1 - cos(pi (k + 1) / (c + 1))) / 2 of [0, 1], denser
    near both ends (for c = 2: 1/4 and 3/4). A rest-to-rest motion starts and stops with
    short arcs of the control that brakes the other link, and the SQP does not always
    walk there from the even spread (the arm at mu = 2, D = 2.2: its (1, 2) minimum
    3.52922 is reached from the cosine spread, not from the even one). Neither spread is taken from
    any solution.
    """
    if spread == "even":
        return tuple((k + 1) / (c + 1) for k in range(c))
    if spread == "cosine":
        return tuple(0.5 * (1.0 - math.cos(math.pi * (k + 1) / (c + 1))) for k in range(c))
    raise ValueError(f"spread: must be 'even' or 'cosine' (got {spread!r})")


def structure_starts(
    problem: Problem,
    max_switches: int = MAX_ENUM_SWITCHES,
    tf_scales=ENUM_TF_SCALES,
    min_switches: int = 0,
    tf: float | None = None,
    free0=None,
    signs=None,
    spreads=("even",),
) -> list[Start]:
    """Systematic enumeration of bang-bang structures.

    Every switch count per control from ``min_switches`` to ``max_switches`` (not all
    zero), fewest switches first; the c switches of a control placed by each of
    ``spreads`` (:func:`spread_fractions`: evenly, or at the cosine points; no fractions taken
    from any solution); at ``tf_scales`` times the time scale ``tf`` (default
    ``problem.rough_tf()``).

    Parameters
    ----------
    problem : the problem (its ``system.m`` controls).
    max_switches, min_switches : bounds of the switch count per control.
    tf_scales : multiples of ``tf`` tried.
    tf : time scale, time units (default ``problem.rough_tf()``).
    free0 : (k1,) free initial states of every start (default ``problem.default_free()``).
    signs : initial sign patterns (tuples of +-1 per control), default every pattern.
    spreads : placements of the switches, ``"even"`` and/or ``"cosine"``.

    Returns
    -------
    list of :class:`Start`
    """
    m = problem.system.m
    tf = problem.rough_tf() if tf is None else float(tf)
    free = tuple(problem.default_free() if free0 is None else free0)
    counts_all = [
        c for c in itertools.product(range(min_switches, max_switches + 1), repeat=m) if any(c)
    ]
    counts_all.sort(key=lambda c: (sum(c), c))
    out = []
    for scale in tf_scales:
        t = scale * tf
        for spread in spreads:
            for counts in counts_all:
                if spread != "even" and max(counts) < 2:
                    continue  # one switch: every spread puts it at tf / 2
                sw = tuple(tuple(t * f for f in spread_fractions(c, spread)) for c in counts)
                name = f"structure {counts} {spread} at tf {t:.3g}"
                out.append(Start(name, sw, t, free, tuple(signs) if signs else None))
    return out


def saturated(n: int, w: int) -> bool:
    """The stopping rule of the search (module docstring): True when w distinct minima
    from n successful local searches leave less than half a minimum unfound by the
    Boender-Rinnooy Kan estimate w (n - 1) / (n - w - 2)."""
    return w >= 1 and n > w + 2 and w * (n - 1) / (n - w - 2) < w + 0.5


def best_result(results: list[StructureResult]) -> StructureResult:
    """The certified result with the lowest tf; without one, the least failed."""
    ok = [r for r in results if r.certificate.passed]
    if ok:
        return min(ok, key=lambda r: r.tf)
    return min(
        results, key=lambda r: (len(r.certificate.failed), r.certificate.terminal_residual, r.tf)
    )


def to_solution(
    result: StructureResult,
    seconds: float,
    tol: Tolerances,
    h_max: float = H_MAX,
    use_canonical: bool = True,
) -> Solution:
    """Wrap a structure result as a :class:`Solution`, in the problem's canonical form
    (:meth:`Problem.canonical`; the identity unless the problem has symmetries)."""
    problem, st, z = result.problem, result.structure, result.z
    ev, cert, hist = result.evaluation, result.certificate, result.history
    second = result.second
    name = "identity"
    if use_canonical:
        name, st2, z2 = problem.canonical(st, z, ev.xf)
        if name != "identity":
            # the image is exact, its RK4 grid is not: polish it on its own grid (one or
            # two SQP iterations), keeping the structure
            polished = solve_structure(
                problem, st2, z2, method="newton", tol=tol, h_max=h_max, insert=False
            )
            st, z = polished.structure, polished.z
            ev, hist = polished.evaluation, polished.history
            second = polished.second
            cert = polished.certificate
            if "optimizer" in result.certificate.failed and "optimizer" not in cert.failed:
                cert.failed.append("optimizer")
    if cert.passed:
        attach_ssc(problem, st, ev, cert, hist, second=second)
    return Solution(
        problem=problem,
        structure=st,
        z=np.asarray(z, float),
        status=status_of(cert),
        certificate=cert,
        iterations=result.iterations,
        evaluations=result.evaluations,
        method=result.method,
        seconds=seconds,
        message=result.message,
        history=hist,
        log=result.log,
        n_grid=ev.extra["n_grid"],
        transform=name,
    )


def _key(result: StructureResult):
    name, st, z = result.problem.canonical(result.structure, result.z, result.evaluation.xf)
    sw, _, tf = st.split(z)
    singular = tuple(
        sorted({a[0] for a in result.certificate.singular_arcs if max(len(v) for v in sw) > 3})
    )
    return st, sw, tf, singular


def _same(a, b) -> bool:
    """Equal canonical forms; or two bang-bang approximations of one singular arc (the
    switch count there is not unique: within 0.1% of tf, both flagged singular)."""
    (sa, _, ta, sing_a), (sb, _, tb, sing_b) = a, b
    if sing_a and sing_b and sing_a == sing_b and abs(ta - tb) < SAME_SINGULAR_TF * ta:
        return True
    if abs(ta - tb) > SAME_MINIMUM_TF * max(1.0, ta):
        return False
    if sorted(sa.counts) == sorted(sb.counts):
        # the same tf to 1e-6 and as many switches: one minimum seen through a symmetry
        # the canonical form does not cover
        return True
    return False


@one_blas_thread
def global_search(
    problem: Problem,
    method: str = DEFAULT_METHOD,
    tol: Tolerances = Tolerances(),
    h_max: float = H_MAX,
    starts: list[Start] | None = None,
    progress: bool = False,
    generic_starts: str = "relaxation",
    **start_options,
) -> Solution:
    """Search the minimum-time solution of ``problem`` from many starts.

    ``generic_starts`` chooses the starts of a problem whose ``search_starts`` hook gives
    none (module docstring, item 1): ``"relaxation"`` (default) -- the Seed's starts of
    :func:`sto.core.relaxation.relaxation_starts`, with the enumeration
    :func:`structure_starts` run only if they certify nothing; ``"enumeration"`` -- the
    enumeration alone.

    Returns the best certified solution; ``solution.local_minima`` lists every distinct
    certified minimum found (dicts with ``tf``, the problem's names of the switch structure,
    :meth:`Problem.solution_fields`, ``status`` and ``start``), fastest first.
    """
    t0 = time.perf_counter()
    if generic_starts not in GENERIC_STARTS:
        raise ValueError(f"generic_starts: one of {GENERIC_STARTS} (got {generic_starts!r})")
    equivalents = problem.equivalents()
    if equivalents:
        return _search_equivalents(
            problem, equivalents, t0, method, tol, h_max, starts, progress, start_options
        )
    # generated starts that cannot be restored are dropped; given ones (a printed guess,
    # the audit's collocation structure) keep the SLSQP fallback, as a solve from a guess
    unrestored = PHASE1_UNRESTORED if starts is None else True
    search = _Search(problem, method, tol, h_max, progress, unrestored, generic_starts)
    # a generated start may blow up (a user's system with finite escape times): its solve
    # ends unconverged or raises, and it is counted as rejected (sol.log, the progress
    # line) instead of printing numpy's overflow warnings
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        first, tiers = search.starts(starts, start_options)
        search.phase1(first, tiers)
        search.phase2()
        search.fall_back()
        search.phase3()
    return search.solution(t0)


def _search_equivalents(
    problem: Problem,
    equivalents: list[Problem],
    t0: float,
    method,
    tol,
    h_max,
    starts,
    progress,
    start_options,
) -> Solution:
    """:func:`global_search` on each equivalent problem; the fastest converged solution,
    with the local minima of all of them."""
    sols = [
        global_search(p, method, tol, h_max, starts, progress, **start_options) for p in equivalents
    ]
    best = min((s for s in sols if s.converged), key=lambda s: s.tf, default=sols[0])
    best.local_minima = sorted([m for s in sols for m in s.local_minima], key=lambda m: m["tf"])
    best.message += "; " + problem.equivalents_note(merged=True)
    best.seconds = time.perf_counter() - t0
    return best


class _Search:
    """The state of one :func:`global_search`: the distinct minima, every solve, the
    phase-2 candidates and the counts of the stopping rule."""

    def __init__(
        self,
        problem: Problem,
        method: str,
        tol: Tolerances,
        h_max,
        progress,
        unrestored=True,
        generic_starts: str = "relaxation",
    ):
        self.problem, self.method, self.tol, self.h_max = problem, method, tol, h_max
        self.progress = progress
        self.generic_starts = generic_starts
        self.relaxation = None  # what the relaxation ran (sto.core.relaxation.Relaxation)
        self.fallback: list[Start] = []  # the enumeration, if the relaxation certifies nothing
        self.fallback_ran = False
        self.minima: list[tuple] = []  # (key, result, start name)
        self.tried: list[StructureResult] = []
        # bang-bang optimal but for Eq. (21): switch pairs may be missing
        self.candidates: list[tuple] = []
        self.n_ok = 0  # phase-1 solves that certified (the n of the stopping rule)
        self.n_rejected = 0  # phase-1 solves that raised or left finite numbers (overflow)
        self.all_starts: list[Start] = []
        self.options = (
            {"maxiter": PHASE1_MAXITER, "unrestored": unrestored} if method == "newton" else None
        )
        self.solved: set = set()  # starts solved and their images (problem.start_images)

    def say(self, msg: str) -> None:
        """A progress line on stderr, if asked for."""
        if self.progress:
            print(f"[sto search] {msg}", file=sys.stderr, flush=True)

    def starts(self, starts: list[Start] | None, start_options: dict) -> tuple[list, list]:
        """The cheap first-tier starts and the tiers (module docstring, item 1)."""
        problem = self.problem
        if starts is None:
            say = self.say if self.progress else None
            items = problem.search_starts(progress=say, **start_options)
            if items is None:
                items = self.generic(say)
        else:
            items = list(starts)
        first = [s for s in items if isinstance(s, Start)]
        tiers = [s for s in items if not isinstance(s, Start)]
        self.say(f"{problem!r}: {len(first)} starts and {len(tiers)} tiers")
        return first, tiers

    def generic(self, say) -> list[Start]:
        """The starts of a problem without its own (``generic_starts``, see
        :func:`global_search`): the relaxation's, the enumeration kept as the fallback."""
        if self.generic_starts == "enumeration":
            return structure_starts(self.problem)
        from sto.core.relaxation import relaxation_starts  # CasADi: only where it runs

        self.relaxation = relaxation_starts(self.problem, progress=say)
        self.say(self.relaxation.summary())
        self.fallback = structure_starts(self.problem)
        return list(self.relaxation.starts)

    def fall_back(self) -> None:
        """Phases 1 and 2 on the enumeration after the relaxation's starts: as a tier,
        drawn while the stopping rule (:func:`saturated`) asks for more minima, where it is
        small (at most :data:`SMALL_ENUMERATION` solves: one control); where it is large
        (several controls: it grows combinatorially) only if the relaxation certified
        nothing. A relaxation can converge to one local minimum from all its starts (the
        F-8 aircraft of sto.examples.library: 5.7286 from every Seed start, 3.7809 from
        the enumeration)."""
        if not self.fallback or (self.minima and self.saturated()):
            return
        solves = len(self.fallback) * len(sign_patterns(self.problem.system.m))
        if self.minima and solves > SMALL_ENUMERATION:
            return
        self.say(f"the enumeration after the relaxation: {len(self.fallback)} starts")
        self.fallback_ran = True
        fallback = self.fallback
        self.phase1([], [lambda minima: iter(fallback)])
        self.phase2()

    def record(self, r: StructureResult, name: str) -> None:
        """Count a solve; a certified one is a new minimum or merged with an equal one."""
        self.tried.append(r)
        if not r.certificate.passed:
            return
        k = _key(r)
        minima = self.minima
        for i, m in enumerate(minima):
            if _same(k, m[0]):
                if r.tf < m[1].tf - SAME_MINIMUM_TF * m[1].tf:
                    # one minimum (e.g. two approximations of a singular arc): keep the faster
                    minima[i] = (k, r, name)
                    self.say(f"{name}: minimum improved to tf = {r.tf:.6f} {r.structure.counts}")
                return
        minima.append((k, r, name))
        self.say(f"{name}: new minimum tf = {r.tf:.5f} {r.structure.counts}")

    def saturated(self) -> bool:
        """The stopping rule (:func:`saturated`) on the phase-1 results so far."""
        return saturated(self.n_ok, len(self.minima))

    def phase1(self, first: list[Start], tiers: list) -> None:
        """Phase 1 on every start and the tiers, with the stopping rule."""
        # Phase 1: the cheap starts, then the tiers while more minima may exist.
        for s in first:
            self.solve_start(s)
        for tier in tiers:
            required = getattr(tier, "required", False)
            if not required and self.saturated():
                continue
            it = iter(tier([m[1] for m in self.minima]))  # lazy: a start costs only when drawn
            while required or not self.saturated():
                s = next(it, None)
                if s is None:
                    break
                self.solve_start(s)
        self.say(
            f"phase 1: {len(self.all_starts)} starts, {self.n_ok} certified, "
            f"{len(self.minima)} minima"
        )

    def solve_start(self, s: Start) -> None:
        """STO on one start from each of its initial sign patterns, no switch insertion."""
        problem = self.problem
        self.all_starts.append(s)
        for sg in s.signs or sign_patterns(problem.system.m):
            st = Structure(sg, tuple(len(v) for v in s.switches), problem.k1)
            z0 = Structure.pack(s.switches, s.free0 or problem.default_free(), s.tf)
            key = _start_key(st, z0)
            if key in self.solved:
                continue  # an image of a start already solved: the image of its minimum
            self.solved.add(key)
            self.solved.update(_start_key(*im) for im in problem.start_images(st, z0))
            try:
                r = solve_structure(
                    problem,
                    st,
                    z0,
                    method=self.method,
                    tol=self.tol,
                    h_max=self.h_max,
                    insert=False,
                    options=self.options,
                )
            except (np.linalg.LinAlgError, ValueError, FloatingPointError):
                self.n_rejected += 1
                continue
            if not (np.isfinite(r.tf) and np.all(np.isfinite(r.evaluation.psi))):
                self.n_rejected += 1
            self.record(r, s.name)
            self.n_ok += r.certificate.passed
            if _insertion_candidate(r.certificate):
                self.candidates.append((r, s.name))

    def phase2(self) -> None:
        """Phase 2: switch insertion on the chosen candidates."""
        # Phase 2: the fastest candidates get switch pairs inserted where H_ui has the wrong
        # sign (this is how singular arcs are approximated).
        for r, name in self.chosen_candidates():
            try:
                r2 = solve_structure(
                    self.problem,
                    r.structure,
                    r.z,
                    method=self.method,
                    tol=self.tol,
                    h_max=self.h_max,
                    insert=True,
                )
            except (np.linalg.LinAlgError, ValueError, FloatingPointError):
                continue
            self.record(r2, f"{name} + inserted switches")
        self.candidates = []  # refined once (a fallback's phase 2 refines its own)

    def chosen_candidates(self) -> list:
        """At most REFINE candidates of distinct tf, the fastest, within REFINE_MARGIN of
        the best certified tf."""
        best_tf = min((m[1].tf for m in self.minima), default=np.inf)
        chosen: list = []
        for r, name in sorted(self.candidates, key=lambda c: c[0].tf):
            if len(chosen) == REFINE or r.tf > (1.0 + REFINE_MARGIN) * best_tf:
                break
            if all(abs(r.tf - c[0].tf) > SAME_MINIMUM_TF * r.tf for c in chosen):
                chosen.append((r, name))
        return chosen

    def phase3(self) -> None:
        """Phase 3: switch pairs inserted in the best minimum's singular-arc candidate."""
        # Phase 3: where the best minimum has a singular-arc candidate (|H_ui| ~ 0 on a long
        # interval, excluded from the Eq. (21) check), a switch pair inside it may still
        # lower tf (more switches approximate the singular arc more closely).
        for _ in range(SINGULAR_REFINE):
            if not self.minima:
                break
            r = min((m[1] for m in self.minima), key=lambda r: r.tf)
            if not r.certificate.singular_arcs:
                break
            tried_here = _singular_pairs(
                self.problem, r, self.method, self.tol, self.h_max, self.say
            )
            better = [r2 for r2 in tried_here if r2.tf < r.tf - SAME_MINIMUM_TF * r.tf]
            if not better:
                break
            self.record(
                min(better, key=lambda x: x.tf), "switch pair inserted in a singular-arc candidate"
            )

    def solution(self, t0: float) -> Solution:
        """The fastest minimum (or the least failed solve) as a :class:`Solution`, with
        the distinct local minima, fastest first."""
        minima = self.minima
        if minima:
            best = min((m[1] for m in minima), key=lambda r: r.tf)
        else:
            best = best_result(self.tried)
        sol = to_solution(best, time.perf_counter() - t0, self.tol, self.h_max)
        sol.local_minima = [
            _minimum_record(st, sw, tf, r, name)
            for (st, sw, tf, _), r, name in sorted(minima, key=lambda m: m[0][2])
        ]
        # what was found; how many starts and solves it took depends on the path (a
        # start whose minimum is met first in another image is skipped), so it goes to
        # the log and the progress line, not into the record
        sol.message = f"global search: {len(minima)} distinct extremals"
        runs = f"{len(self.all_starts)} starts, {len(self.tried)} solves"
        if self.n_rejected:
            runs += f", {self.n_rejected} rejected (the state overflowed or the solve failed)"
        sol.log = [*sol.log, f"global search: {runs}"]
        if self.relaxation is not None:  # the relaxation's line first
            sol.log.insert(len(sol.log) - 1, self.relaxation_line())
            runs = f"{sol.log[-2]}; global search: {runs}"
        sol.seconds = time.perf_counter() - t0
        self.say(f"done in {sol.seconds:.2f} s, {runs}: tf = {sol.tf:.5f} ({sol.status})")
        return sol

    def relaxation_line(self) -> str:
        """What the relaxation ran and found: Seed starts, distinct structures, the
        distinct extremals reached from them, and whether the enumeration ran."""
        found = sum(1 for m in self.minima if m[2].startswith(RELAXATION_PREFIX))
        line = f"{self.relaxation.summary()}, {found} distinct extremals from them"
        if self.fallback_ran:
            line += f"; the enumeration ran ({len(self.fallback)} starts)"
        return line


def _insertion_candidate(cert) -> bool:
    """A phase-1 result that phase 2 refines: converged, Eq. (21) violated, and no other
    failed check but those of the RK4 grid (:data:`sto.core.pontryagin.GRID_CHECKS`: the
    solve after the insertion refines the grid where they still fail)."""
    failed = set(cert.failed)
    return "switching" in failed and failed - {"switching"} <= set(GRID_CHECKS)


def _start_key(structure: Structure, z0: np.ndarray) -> tuple:
    """A start (structure, z0) as a set key (z0 rounded: images are computed)."""
    return structure.signs0, structure.counts, tuple(np.round(np.asarray(z0, float), 9))


def _singular_pairs(problem, r: StructureResult, method, tol, h_max, say) -> list:
    """Phase 3 on one result: a switch pair inserted where H_ui has the wrong sign inside
    its singular-arc candidate, from the result and from its canonical image (the SQP
    paths differ); the certified results."""
    out = []
    _, st_c, z_c = problem.canonical(r.structure, r.z, r.evaluation.xf)
    for st0, z0 in ((r.structure, r.z), (st_c, z_c)):
        hist = r.history
        if st0 is not r.structure:
            ev0 = evaluate(problem, st0, z0, grid_count(z0[-1], h_max))
            hist = certify(problem, st0, ev0, tol)[1]
        st2, z2, added = insert_pairs(st0, z0, hist, tol.switching, whole_interior=True)
        if not added:
            continue
        try:
            r2 = solve_structure(problem, st2, z2, method=method, tol=tol, h_max=h_max)
        except (np.linalg.LinAlgError, ValueError, FloatingPointError):
            continue
        say(
            f"pair inserted in a singular-arc candidate: tf {r.tf:.6f} -> {r2.tf:.6f} "
            f"({'certified' if r2.certificate.passed else r2.certificate.failed})"
        )
        if r2.certificate.passed:
            out.append(r2)
    return out


def _minimum_record(st: Structure, sw, tf: float, r: StructureResult, start: str) -> dict:
    """One distinct local minimum, in canonical form, as a record that
    :meth:`Guess.from_record` (or the system's own guess form) turns back into a warm
    start."""
    _, st_c, z_c = r.problem.canonical(r.structure, r.z, r.evaluation.xf)
    free0 = [float(v) for v in st_c.split(z_c)[1]]
    rec = {"tf": float(tf), **r.problem.solution_fields(sw, st.signs0, free0)}
    if r.certificate.passed and r.certificate.ssc_reason == "not checked":
        attach_ssc(r.problem, r.structure, r.evaluation, r.certificate, r.history, r.second)
    rec.update(status=status_of(r.certificate), start=start)
    return rec
