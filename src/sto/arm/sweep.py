"""tf against the given distance D (Figs 4, 10, 13): anchors, continuation, best per point.

The paper "made runs ... for the full range of distances in steps of D/L = 0.1". Here:

1. **Anchors**: the no-guess search of :mod:`sto.core.search` (starts of :mod:`sto.arm.search`)
   at every ``anchor_step`` in D (default 0.5) and at both ends of the grid; each returns every
   distinct certified local minimum it met.
2. **Continuation**: every anchor minimum is followed along the grid in both
   directions, each point warm-started from its neighbour (a few ms a point). A branch
   ends where its solve no longer certifies, or where it lands on a solution another
   branch already found at that point.
3. **Polish**: passes up and down the grid warm-start every point from its neighbour's
   best, until no point improves (this reaches minima that no anchor's branch met).
   A point whose tf stands above the mean of its neighbours (a bump: tf(D) has no
   such kinks in Figs 4, 10, 13) gets a global search of its own, then the polish reruns.
4. **Best per point**: the certified solution with the lowest tf at each D. A point with
   no certified solution keeps its best attempt, marked with its status.

D = 4 (fully stretched at both ends) is degenerate for the distance condition and is
solved as the equivalent fixed-end-point problems (:func:`sto.arm.problems.stretched_equivalents`);
its record says so in ``message``.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

import numpy as np

from sto.arm.guess import ArmGuess
from sto.arm.model import TwoLinkArm
from sto.arm.problems import GivenDistance
from sto.arm.regimes import regime
from sto.arm.spec import ProblemKind
from sto.core.constants import FLAG_TOL, SAME_SOLUTION_TF
from sto.core.polish import polish
from sto.core.search import global_search
from sto.core.solution import Solution
from sto.core.solve import solve

__all__ = [
    "sweep",
    "grid",
    "record",
    "link",
    "link_sets",
    "finish_set",
    "merge_summaries",
]

ANCHOR_STEP = 0.5
BUMP = 0.01  # relative excess over the neighbours' mean that triggers a point search
MAX_BUMP_SEARCHES = 6


def grid(d_start: float, d_stop: float, d_step: float) -> np.ndarray:
    """D values d_start, d_start + d_step, ... <= d_stop (rounded to 1e-9)."""
    n = int(np.floor((d_stop - d_start) / d_step + 1e-9)) + 1
    return np.round(d_start + d_step * np.arange(n), 9)


def record(sol: Solution, D: float, branch: str) -> dict:
    """The JSON record of one sweep point (``Solution.to_dict`` + the sweep's keys)."""
    d = sol.to_dict()
    if d.get("problem") != ProblemKind.GIVEN_DISTANCE:  # D = 4, solved as fixed end points
        d.update({"problem": ProblemKind.GIVEN_DISTANCE.value, "D": float(D), "theta_e0": 0.0})
    d["branch"] = branch
    d["regime"] = regime(d)
    return d


def _guess(sol: Solution) -> ArmGuess:
    return ArmGuess(
        ts=sol.ts, te=sol.te, tf=sol.tf, theta_e0=sol.theta_e0 or 0.0, us0=sol.us0, ue0=sol.ue0
    )


def sweep(
    mu: float,
    us_max: float,
    ue_max: float,
    Ds,
    anchor_step: float = ANCHOR_STEP,
    method: str = "newton",
    progress: Callable[[str], None] | None = None,
) -> list[dict]:
    """Best certified solution at every D of ``Ds`` (ascending), as JSON records."""
    t0 = time.perf_counter()
    Ds = [float(d) for d in Ds]
    run = _Sweep(TwoLinkArm(mu, us_max, ue_max), Ds, method, progress or (lambda msg: None), t0)
    anchors = sorted(
        {Ds[0], Ds[-1]} | {d for d in Ds if abs(d / anchor_step - round(d / anchor_step)) < 1e-9}
    )
    for ia, Da in enumerate(anchors):
        run.anchor(Da, f"anchor {ia + 1}/{len(anchors)}")
    run.polish()
    if run.search_gaps():
        run.polish()
    out = run.records()
    run.say(
        f"sweep mu = {mu:g}, us_max = {us_max:g}, ue_max = {ue_max:g}: {len(Ds)} points in "
        f"{time.perf_counter() - t0:.1f} s"
    )
    return out


class _Sweep:
    """The state of one :func:`sweep`: the arm, the D grid and every candidate per point."""

    def __init__(self, arm: TwoLinkArm, Ds: list[float], method: str, say, t0: float):
        self.arm = arm
        self.Ds = Ds
        self.method = method
        self.say = say
        self.t0 = t0
        self.results: dict[float, list[tuple[Solution, str]]] = {d: [] for d in Ds}

    def solve_at(self, D: float, guess: ArmGuess) -> Solution:
        """The STO solution at D from ``guess``."""
        return solve(GivenDistance(self.arm, D), guess, method=self.method)

    def search_at(self, D: float) -> Solution:
        """The no-guess search of :func:`sto.core.search.global_search` at D."""
        return global_search(GivenDistance(self.arm, D), method=self.method)

    def known(self, D: float, sol: Solution) -> bool:
        """Whether a certified candidate at D already has the tf of ``sol``."""
        return any(
            abs(s.tf - sol.tf) < SAME_SOLUTION_TF * sol.tf and s.converged
            for s, _ in self.results[D]
        )

    def best(self, D: float) -> tuple[Solution, str] | None:
        """The certified candidate with the lowest tf at D (None if there is none)."""
        ok = [c for c in self.results[D] if c[0].converged]
        return min(ok, key=lambda c: c[0].tf) if ok else None

    def anchor(self, Da: float, label: str) -> None:
        """Search at the anchor Da, then follow every minimum found along the grid."""
        found = self.search_at(Da)
        self.say(
            f"{label} D = {Da:g}: {len(found.local_minima)} minima, "
            f"best tf = {found.tf:.5f} ({time.perf_counter() - self.t0:.1f} s)"
        )
        guesses = [ArmGuess.from_record(m) for m in found.local_minima] or [_guess(found)]
        ka = self.Ds.index(Da)
        for j, g in enumerate(guesses):
            name = f"anchor D={Da:g} #{j + 1}"
            start = self.solve_at(Da, g)
            if not start.converged or self.known(Da, start):
                if not self.known(Da, start):
                    self.results[Da].append((start, name))
                continue
            self.results[Da].append((start, name))
            for direction in (+1, -1):
                self.follow(start, ka, direction, name)

    def follow(self, start: Solution, ka: int, direction: int, name: str) -> None:
        """Continuation of branch ``name`` from grid index ka, until it fails or is known."""
        prev = start
        k = ka + direction
        while 0 <= k < len(self.Ds):
            D = self.Ds[k]
            sol = self.solve_at(D, _guess(prev))
            if not sol.converged:
                self.results[D].append((sol, name))
                break
            if self.known(D, sol):
                break
            self.results[D].append((sol, name))
            prev = sol
            k += direction

    def polish(self) -> None:
        """Passes up and down the grid from the neighbours' best until no point improves
        (:func:`sto.core.polish.polish`)."""
        polish(self, _guess)

    def bumps(self) -> list[float]:
        """The D whose best tf is a bump above the mean of its neighbours' (see BUMP)."""
        # Bumps: a point whose tf lies above the mean of its neighbours by more than BUMP tf
        # gets a no-guess search of its own, then the polish runs again.
        out = []
        for k in range(1, len(self.Ds) - 1):
            b0, b1, b2 = self.best(self.Ds[k - 1]), self.best(self.Ds[k]), self.best(self.Ds[k + 1])
            if not (b0 and b1 and b2):
                continue
            d1, d2 = b1[0].tf - b0[0].tf, b2[0].tf - b1[0].tf
            kink = d1 > 2.0 * d2 if d2 > 0 else True  # not just the concavity of tf ~ sqrt(D)
            if kink and b1[0].tf > 0.5 * (b0[0].tf + b2[0].tf) + BUMP * b1[0].tf:
                out.append(self.Ds[k])
        return out

    def search_gaps(self) -> bool:
        """Search at the points with no certified solution and at the bumps; whether any."""
        bumps = self.bumps()
        missing = [D for D in self.Ds if self.best(D) is None]  # no certified solution yet
        for D in missing:
            found = self.search_at(D)
            self.say(
                f"no certified solution at D = {D:g}: search tf = {found.tf:.5f} ({found.status})"
            )
            self.results[D].append((found, f"search at D={D:g}"))
        for D in bumps[:MAX_BUMP_SEARCHES]:
            found = self.search_at(D)
            self.say(
                f"bump at D = {D:g}: search tf = {found.tf:.5f} (was {self.best(D)[0].tf:.5f})"
            )
            if found.converged:
                self.results[D].append((found, f"search at D={D:g}"))
        return bool(bumps or missing)

    def records(self) -> list[dict]:
        """The JSON record of the best candidate at every D (the best attempt if none certified)."""
        out = []
        for D in self.Ds:
            cands = self.results[D]
            ok = [c for c in cands if c[0].converged]
            if ok:
                sol, name = min(ok, key=lambda c: c[0].tf)
            elif cands:
                sol, name = min(cands, key=lambda c: c[0].certificate.terminal_residual)
            else:  # pragma: no cover - every point is reached from an anchor
                sol = global_search(GivenDistance(self.arm, D), method=self.method, seed=False)
                name = "search"
            rec = record(sol, D, name)
            # the distinct certified solutions found at D: the attempts that failed are
            # left out (where a far continuation step fails or lands on a known solution
            # can differ between CPUs; which solutions exist does not)
            rec["n_candidates"] = len(ok)
            out.append(rec)
            self.say(
                f"D = {D:g}: tf = {rec['tf']:.5f} {rec['regime']} ({rec['status']}), "
                f"{len(ok)} certified candidates, solved in {sol.seconds:.3f} s"
            )
        return out


def stderr_progress(prefix: str = "[sto sweep]") -> Callable[[str], None]:
    def say(msg: str) -> None:
        print(f"{prefix} {msg}", file=sys.stderr, flush=True)

    return say


# -- linking the sweep sets: continuation across parameters, cases, audit ------------------
HOMOTOPY_STEPS = 2  # parameter steps of a continuation from one sweep set to another
LINK_PASSES = 3  # polish passes along D after the linking
# IPOPT iterations per audit start: the starts that take more wander off (tf several
# times the point's), and every point's best collocation tf is the same as with IPOPT's
# 1000 (benchmarks/RESULTS.md, "Measurements behind the solver's rules")
AUDIT_MAX_ITER = 150


def certified(rec: dict) -> bool:
    """Whether a JSON record passed its certificate (``certificate.passed``; records
    without one: ``converged``)."""
    cert = rec.get("certificate") or {}
    return bool(cert.get("passed", rec.get("converged", False)))


def _params(rec: dict) -> tuple[float, float, float]:
    return (float(rec["mu"]), float(rec["us_max"]), float(rec["ue_max"]))


def _solve_rec(params, D: float, guess: ArmGuess, method: str = "newton") -> Solution | None:
    try:
        sol = solve(GivenDistance(TwoLinkArm(*params), D), guess, method=method)
    except (np.linalg.LinAlgError, ValueError, FloatingPointError):
        return None
    return sol if sol.converged else None


def homotopy(src: dict, params, steps: int = HOMOTOPY_STEPS) -> Solution | None:
    """Continuation of the sweep record ``src`` in the parameters (mu, us_max, ue_max) to
    ``params`` at the same D: first the direct warm start, and where it does not certify
    ``steps`` equal steps, each warm-started from the last; None if neither certifies."""
    p0 = np.array(_params(src))
    p1 = np.array(params, float)
    for n in (1, steps) if steps > 1 else (1,):  # the direct warm start first
        g = ArmGuess.from_record(src)
        sol = None
        for k in range(1, n + 1):
            p = tuple(float(v) for v in p0 + (p1 - p0) * k / n)
            sol = _solve_rec(p, float(src["D"]), g)
            if sol is None:
                break
            g = _guess(sol)
        if sol is not None:
            return sol
    return None


def _better(new: Solution | None, old: dict) -> bool:
    if new is None:
        return False
    return not certified(old) or new.tf < float(old["tf"]) * (1.0 - SAME_SOLUTION_TF)


def _polish_set(recs: list[dict], say) -> int:
    """Passes up and down the D grid of one set, each point warm-started from its
    neighbour; records replaced in place. Returns the number of improved points."""
    params = _params(recs[0])
    total = 0
    for _ in range(LINK_PASSES):
        improved = 0
        for order in (range(1, len(recs)), range(len(recs) - 2, -1, -1)):
            for k in order:
                nb = recs[k - 1] if order.step > 0 else recs[k + 1]
                if not certified(nb) or recs[k]["D"] >= 4.0 or nb["D"] >= 4.0:
                    continue
                sol = _solve_rec(params, float(recs[k]["D"]), ArmGuess.from_record(nb))
                if _better(sol, recs[k]):
                    recs[k] = _replace(recs[k], sol, f"{nb.get('branch', '')} (link polish)")
                    improved += 1
        total += improved
        if not improved:
            break
    say(f"set {params}: link polish improved {total} points")
    return total


def _replace(old: dict, sol: Solution, branch: str) -> dict:
    rec = record(sol, float(old["D"]), branch)
    rec["n_candidates"] = int(old.get("n_candidates", 1)) + 1
    return rec


def link(
    sets: dict[str, list[dict]],
    cases: list[dict] = (),
    audit: bool = False,
    audit_N: int = 50,
    progress: Callable[[str], None] | None = None,
) -> tuple[dict[str, list[dict]], dict]:
    """Sweeps that cannot lose a branch: every point of every set becomes the best of

    - its own sweep (search + continuation from both neighbours, :func:`sweep`);
    - the continuation (:func:`homotopy`) from every other set's point at the same D
      (mu = 1 <-> 2, us_max = 1 <-> 0.5: a homotopy in the parameters);
    - the case records (``sto case``) at the same parameters and D;
    - then polish passes along D (each point from both neighbours) until none improves;
    - the singular form of every point with a singular-arc candidate
      (:mod:`sto.arm.singular`: the direct fallback on the arc), as its ``singular`` field;
    - with ``audit``: a broad collocation multistart at every point
      (:func:`sto.arm.collocation.broad_multistart`, ``audit_N`` intervals, at most
      ``AUDIT_MAX_ITER`` IPOPT iterations per start); where it is
      lower than the point by more than its mesh error (|tf_N - tf_N/2|) + 1e-3, STO is
      restarted from its switching structure and the better certified result kept.

    The first three steps are :func:`link_sets` (all sets at once), the last two
    :func:`finish_set` (one set at a time: a workflow runs them as parallel jobs);
    :func:`merge_summaries` joins their summaries.

    Returns the new sets (same order of points) and a summary (counts of points
    improved by each step; the audit's flagged, improved and unexplained points).
    """
    out, summary = link_sets(sets, cases, progress)
    parts = [summary]
    for name in out:
        out[name], part = finish_set(name, out[name], audit, audit_N, progress)
        parts.append(part)
    return out, merge_summaries(parts)


def link_sets(
    sets: dict[str, list[dict]],
    cases: list[dict] = (),
    progress: Callable[[str], None] | None = None,
) -> tuple[dict[str, list[dict]], dict]:
    """The linking steps of :func:`link` (continuation across sets, cases, polish)."""
    say = progress or (lambda msg: None)
    out = {name: list(recs) for name, recs in sets.items()}
    summary = {"homotopy_improved": 0, "case_improved": 0, "polish_improved": 0}
    for name, recs in out.items():
        params = _params(recs[0])
        for k, rec in enumerate(recs):
            D = float(rec["D"])
            if D >= 4.0:
                continue
            for other, orecs in sets.items():
                if other == name:
                    continue
                src = next((r for r in orecs if abs(float(r["D"]) - D) < 1e-9), None)
                if src is None or not certified(src):
                    continue
                sol = homotopy(src, params)
                if _better(sol, recs[k]):
                    say(f"{name} D = {D:g}: {recs[k]['tf']:.6f} -> {sol.tf:.6f} from {other}")
                    recs[k] = _replace(recs[k], sol, f"continuation from {other}")
                    summary["homotopy_improved"] += 1
            summary["case_improved"] += _from_cases(recs, k, params, cases, name, say)
        if any(r is not s0 for r, s0 in zip(recs, sets[name], strict=True)):
            # a point changed: its neighbours may follow (the sweep's own polish
            # already made the unchanged set consistent along D)
            summary["polish_improved"] += _polish_set(recs, say)
    return out, summary


def _from_cases(recs: list[dict], k: int, params, cases, name: str, say) -> int:
    """Point ``k`` re-solved from every case (and its local minima) at its parameters and
    D; the record replaced where better. Returns the number of improvements."""
    D = float(recs[k]["D"])
    n = 0
    for case in cases:
        if case.get("problem") != ProblemKind.GIVEN_DISTANCE or case.get("D") is None:
            continue
        if _params(case) != params or abs(float(case["D"]) - D) > 1e-9:
            continue
        for m in [case, *(case.get("local_minima") or [])]:
            sol = _solve_rec(params, D, ArmGuess.from_record(m))
            if _better(sol, recs[k]):
                say(f"{name} D = {D:g}: {recs[k]['tf']:.6f} -> {sol.tf:.6f} from case")
                recs[k] = _replace(recs[k], sol, f"case {case.get('figure')}")
                n += 1
    return n


def finish_set(
    name: str,
    recs: list[dict],
    audit: bool = False,
    audit_N: int = 50,
    progress: Callable[[str], None] | None = None,
    compiled: str | None = None,
) -> tuple[list[dict], dict]:
    """The per-set steps of :func:`link`: with ``audit`` the every-point collocation audit
    (and a polish where it improved a point), then the singular forms. Returns the new
    records and the set's summary (``audit``, ``singular_resolved``). ``compiled``: a
    directory of compiled collocation solvers for the audit
    (:func:`sto.arm.collocation.broad_multistart`; the same results, faster)."""
    say = progress or (lambda msg: None)
    recs = list(recs)
    summary: dict = {}
    if audit:
        summary["audit"] = _audit(name, recs, audit_N, say, compiled)
    from sto.arm.singular import singular_forms

    summary["singular_resolved"] = singular_forms(name, recs, say)
    return recs, summary


def merge_summaries(parts: list[dict]) -> dict:
    """One summary of :func:`link` from the parts of :func:`link_sets` and of
    :func:`finish_set` (counts added, the audit's point lists joined)."""
    out: dict = {}
    for part in parts:
        for key, value in part.items():
            if key == "audit":
                acc = out.setdefault(
                    "audit", {"points": 0, "flagged": [], "improved": [], "unexplained": []}
                )
                acc["points"] += int(value["points"])
                for k in ("flagged", "improved", "unexplained"):
                    acc[k] += list(value[k])
            else:
                out[key] = out.get(key, 0) + int(value)
    return out


def _audit(name: str, recs: list[dict], N: int, say, compiled: str | None = None) -> dict:
    """The every-point collocation audit of :func:`link` on one set (records replaced in
    place)."""
    from sto.arm.collocation import broad_multistart, mesh_error_estimate, switching_structure
    from sto.core.search import Start

    flagged, improved, unexplained, n = [], [], [], 0
    params = _params(recs[0])
    for k, rec in enumerate(recs):
        D = float(rec["D"])
        if D >= 4.0:
            continue
        n += 1
        problem = GivenDistance(TwoLinkArm(*params), D)
        col = broad_multistart(problem, N=N, n=0, compiled=compiled, max_iter=AUDIT_MAX_ITER)
        if not col or col[0].tf >= float(rec["tf"]) - FLAG_TOL:
            continue  # the mesh error only widens the margin: not needed here
        err = mesh_error_estimate(col[0], "halving")
        err = 0.0 if not np.isfinite(err) else float(err)
        if col[0].tf >= float(rec["tf"]) - err - FLAG_TOL:
            continue
        point = {"set": name, "D": D, "tf": float(rec["tf"]), "tf_colloc": col[0].tf}
        flagged.append(point)
        sw, signs = switching_structure(col[0])
        start = Start("collocation audit", sw, col[0].tf, (col[0].theta_e0,), (signs,))
        sol = global_search(problem, starts=[start])
        if _better(sol if sol.converged else None, rec):
            recs[k] = _replace(rec, sol, "collocation audit")
            improved.append({**point, "tf_new": sol.tf})
            say(f"audit {name} D = {D:g}: {rec['tf']:.6f} -> {sol.tf:.6f}")
        else:
            unexplained.append(point)
            say(f"audit {name} D = {D:g}: collocation {col[0].tf:.6f} < {rec['tf']:.6f}")
    if improved:
        _polish_set(recs, say)
    say(f"audit {name}: {n} points, {len(flagged)} flagged, {len(improved)} improved")
    return {"points": n, "flagged": flagged, "improved": improved, "unexplained": unexplained}
