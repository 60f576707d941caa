"""A regime map of an n-link arm: tf against the given tip distance D, the optimal
structure marked (the analogue of Fig. 4 of Meier & Bryson 1990 for any arm).

The problems are :func:`sto.robots.given_distance` (Eqs 33-36 for n links), one per D of
an ascending grid; the map is computed as the two-link arm's sweep
(:mod:`sto.arm.sweep`), with the generic no-guess search in place of the arm's starts:

1. **Anchors**: ``sto.solve(problem)`` without a guess at every ``anchor_every``-th
   point of the grid and at its last; each returns the distinct local minima it met.
2. **Continuation**: each anchor minimum is followed along the grid in both directions,
   each point warm-started from its neighbour, until a solve no longer converges or
   lands on a solution already held there.
3. **Polish**: passes up and down the grid warm-start every point from its neighbour's
   best until no point improves. (3b) Where the best tf steps between neighbours by
   much more than on either side (tf(D) of Figs 4, 10, 13 has no such steps but at
   branch ends), the higher point gets a no-guess search of its own, its minima are
   followed as an anchor's, and the polish reruns.
4. **Best per point**: the converged solution (an extremal: Eqs 15-21) with the lowest
   tf; global only as evidence.

Split into jobs as the two-link atlas is (:mod:`sto.arm.atlas`: rows, then a merge):
:func:`map_parts` cuts the grid into contiguous parts, each starting at an anchor;
:func:`regime_part` runs steps 1-3 on one part alone (no step search: a part's edges have
no neighbour; no search at a point no branch reached: the merge continues the neighbours
there first) and keeps every converged candidate of its two edge points;
:func:`merge_parts` re-solves the parts' best records, follows every edge candidate into
the neighbouring part (step 2 across the cut), and runs steps 3, 3b and 4 on the whole grid.

A **regime** (:func:`regime`) is the switch count of each joint's torque, with
``singular`` added where a singular arc is approximated (the status says so, or one
torque switches :data:`MANY_SWITCHES` times or more, a chattering approximation as in
Fig. 7). Where neighbouring grid points differ in regime, :func:`boundaries` continues
each side's solution to the other side (in substeps where one step fails) and calls
the change a ``kink`` (both branches exist on both sides and cross: tf continuous, its
slope jumps), ``continuous`` (a branch continued across reaches the other side's
solution: one family whose structure changes), a ``jump`` (the best branch ends inside
the interval and the other branch is slower there by more than :data:`JUMP_TOL`) or
``unresolved`` (a branch ends and no jump is measured).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np

from sto.core.constants import JUMP_TOL, MANY_SWITCHES, SAME_SOLUTION_TF
from sto.core.polish import polish
from sto.core.problem import Problem
from sto.core.solution import Guess, Solution
from sto.core.solve import solve
from sto.core.status import Status

__all__ = [
    "ANCHOR_EVERY",
    "ROUGH_TF_PER_SQRT_D",
    "regime",
    "record",
    "regime_sweep",
    "map_grid",
    "map_anchors",
    "map_parts",
    "planar_map_problems",
    "regime_part",
    "merge_parts",
    "boundaries",
    "continue_to",
]

ANCHOR_EVERY = 5  # a no-guess search at every this many grid points
ROUGH_TF_PER_SQRT_D = 1.5  # the search's time scale: 1.5 sqrt(D) (bang-bang travel ~ tf^2)
STEP_FACTOR = 2.0  # a tf step between neighbours this many times both adjacent ones ...
MAX_GAP_SEARCHES = 4  # ... gets a no-guess search (at most this many per map)
SUBSTEPS = 2  # a failed continuation step is retried in 2, then 4 steps
SINGULAR = (Status.SINGULAR_APPROXIMATED, Status.SINGULAR_ARC)


def regime(counts: Sequence[int], singular: bool) -> str:
    """The regime's name: switch counts per joint, e.g. ``"2-1-1"``, ``"3-7-1 singular"``."""
    name = "-".join(str(int(c)) for c in counts)
    return f"{name} singular" if singular else name


def record(sol: Solution, D: float, branch: str) -> dict:
    """The table row of one map point: D, tf, status, switches and the regime.

    ``singular`` is True where the status says a singular arc is approximated (or
    resolved) or one torque switches at least :data:`MANY_SWITCHES` times. The record
    is the solution or its mirror image (``mirrored``), whichever starts with
    u_1(0) = -1 (the arm's canonical form, :mod:`sto.arm.symmetry`)."""
    counts = [len(s) for s in sol.switches]
    singular = sol.verdict in SINGULAR or max(counts, default=0) >= MANY_SWITCHES
    # the mirror image q -> -q, u -> -u (sto.robots.distance) in the form u_1(0) = -1
    mirror = -1 if sol.signs0[0] > 0 else 1
    return {
        "D": float(D),
        "tf": float(sol.tf),
        "status": sol.status,
        "converged": bool(sol.converged),
        "switches": [[float(t) for t in s] for s in sol.switches],
        "switch_counts": counts,
        "signs0": [mirror * int(s) for s in sol.signs0],
        "free0": [mirror * float(v) for v in sol.free0],
        "mirrored": mirror < 0,
        "singular": bool(singular),
        "regime": regime(counts, singular),
        "terminal_residual": float(sol.certificate.terminal_residual),
        "branch": branch,
    }


def _guess(sol: Solution) -> Guess:
    return Guess(
        switches=[list(s) for s in sol.switches],
        tf=sol.tf,
        signs0=list(sol.signs0),
        free0=list(sol.free0),
    )


class _Map:
    """The state of one :func:`regime_sweep`: the grid and every candidate per point."""

    def __init__(self, build: Callable[[float], Problem], Ds: list[float], say):
        self.build, self.Ds, self.say = build, Ds, say
        self.results: dict[float, list[tuple[Solution, str]]] = {d: [] for d in Ds}
        self.solves = 0
        self.anchors: list[float] = []

    def solve_at(self, D: float, guess: Guess | None) -> Solution:
        self.solves += 1
        return solve(self.build(D), guess)

    def known(self, D: float, sol: Solution) -> bool:
        """Whether a converged candidate at D already has the tf of ``sol``."""
        return any(
            s.converged and abs(s.tf - sol.tf) < SAME_SOLUTION_TF * sol.tf
            for s, _ in self.results[D]
        )

    def best(self, D: float) -> tuple[Solution, str] | None:
        ok = [c for c in self.results[D] if c[0].converged]
        return min(ok, key=lambda c: c[0].tf) if ok else None

    def anchor(self, Da: float, label: str) -> None:
        """No-guess search at Da, then every minimum it met followed along the grid."""
        t0 = time.perf_counter()
        found = self.solve_at(Da, None)
        self.say(
            f"{label} D = {Da:g}: {len(found.local_minima)} minima, best tf = {found.tf:.5f} "
            f"({found.status}, {time.perf_counter() - t0:.1f} s)"
        )
        minima = [Guess.from_record(m) for m in found.local_minima] or [_guess(found)]
        if not found.converged:  # kept, so that :meth:`records` need not search again
            self.results[Da].append((found, f"search at D={Da:g}"))
        ka = self.Ds.index(Da)
        for j, g in enumerate(minima):
            name = f"anchor D={Da:g} #{j + 1}"
            start = self.solve_at(Da, g)
            if not start.converged or self.known(Da, start):
                continue
            self.results[Da].append((start, name))
            for direction in (+1, -1):
                self.follow(start, ka, direction, name)

    def follow(self, start: Solution, ka: int, direction: int, name: str) -> None:
        """Continuation of branch ``name`` from grid index ka until it fails or is known."""
        prev, k = start, ka + direction
        while 0 <= k < len(self.Ds):
            D = self.Ds[k]
            sol, _, solves = continue_to(self.build, prev, self.Ds[k - direction], D)
            self.solves += solves
            if not sol.converged or self.known(D, sol):
                break
            self.results[D].append((sol, name))
            prev, k = sol, k + direction

    def polish(self) -> None:
        """Passes up and down the grid from the neighbours' best until no point improves
        (:func:`sto.core.polish.polish`)."""
        polish(self, _guess)

    def steps(self) -> list[float]:
        """The D to search again: of each step of the best tf between neighbours that is
        more than :data:`STEP_FACTOR` times both adjacent steps, the point with the
        higher tf (a faster solution may exist there that no branch reached); at most
        :data:`MAX_GAP_SEARCHES`, largest steps first, anchors excluded."""
        best = [self.best(D) for D in self.Ds]
        tf = [np.nan if b is None else b[0].tf for b in best]
        d = np.abs(np.diff(tf))
        out = []
        for k in range(len(d)):
            nb = [d[j] for j in (k - 1, k + 1) if 0 <= j < len(d) and np.isfinite(d[j])]
            if np.isfinite(d[k]) and nb and d[k] > STEP_FACTOR * max(nb):
                hi = k + 1 if tf[k + 1] > tf[k] else k
                out.append((d[k], self.Ds[hi]))
        found = [D for _, D in sorted(out, reverse=True) if D not in self.anchors]
        return list(dict.fromkeys(found))[:MAX_GAP_SEARCHES]

    def records(self, search_missing: bool = True) -> list[dict]:
        """The best candidate's record at every D (the best attempt where none converged);
        a point without any attempt gets a no-guess search, or, ``search_missing`` False
        (a part of a map: the merge continues its neighbours there first), no record."""
        out = []
        for D in self.Ds:
            best = self.best(D)
            if best is None:
                if not self.results[D] and not search_missing:
                    continue
                if not self.results[D]:
                    self.results[D].append((self.solve_at(D, None), f"search at D={D:g}"))
                best = min(self.results[D], key=lambda c: c[0].certificate.terminal_residual)
            rec = record(best[0], D, best[1])
            rec["n_candidates"] = sum(1 for s, _ in self.results[D] if s.converged)
            out.append(rec)
        return out

    def candidates(self, D: float) -> list[dict]:
        """The records of every converged candidate at D, fastest first."""
        ok = sorted((c for c in self.results[D] if c[0].converged), key=lambda c: c[0].tf)
        return [record(sol, D, name) for sol, name in ok]


def regime_sweep(
    build: Callable[[float], Problem],
    Ds: Sequence[float],
    anchor_every: int = ANCHOR_EVERY,
    progress: Callable[[str], None] | None = None,
) -> tuple[list[dict], dict]:
    """The best solution found at every D of ``Ds`` (steps 1-4 of the module).

    Parameters
    ----------
    build : ``build(D)`` -> the problem at D (e.g. :func:`sto.robots.given_distance`).
    Ds : (n,) ascending distances.
    anchor_every : a no-guess search at grid points 0, anchor_every, ... and the last.
    progress : receives one line per step.

    Returns
    -------
    records : list of dict, length n
        :func:`record` rows plus ``n_candidates`` (the distinct converged solutions met).
    stats : dict
        ``anchors``, ``step_searches`` (the D of step 3b), ``solves`` (every call of
        ``sto.solve``) and ``seconds``.
    """
    t0 = time.perf_counter()
    Ds = [float(d) for d in Ds]
    run = _Map(build, Ds, progress or (lambda msg: None))
    anchors = map_anchors(Ds, anchor_every)
    run.anchors = anchors
    for i, Da in enumerate(anchors):
        run.anchor(Da, f"anchor {i + 1}/{len(anchors)}")
    run.polish()
    gaps = run.steps()
    for i, D in enumerate(gaps):
        run.anchor(D, f"step search {i + 1}/{len(gaps)}")
    if gaps:
        run.polish()
    recs = run.records()
    stats = {
        "anchors": anchors,
        "step_searches": gaps,
        "solves": run.solves,
        "seconds": time.perf_counter() - t0,
    }
    return recs, stats


def map_grid(d_start: float, d_stop: float, d_step: float) -> list[float]:
    """The ascending grid d_start, d_start + d_step, ... (rounded to 1e-9), d_stop on it."""
    n = int(round((d_stop - d_start) / d_step)) + 1
    return [float(d) for d in np.round(d_start + d_step * np.arange(n), 9)]


def map_anchors(Ds: Sequence[float], anchor_every: int = ANCHOR_EVERY) -> list[float]:
    """The no-guess points of a grid: every ``anchor_every``-th and the last."""
    Ds = [float(d) for d in Ds]
    return sorted({Ds[-1], *Ds[:: max(1, int(anchor_every))]})


def map_parts(Ds: Sequence[float], anchor_every: int, parts: int) -> list[tuple[int, int]]:
    """The grid cut into at most ``parts`` contiguous index ranges [lo, hi), each starting
    at an anchor (:func:`map_anchors`), the anchors shared out as evenly as they go.

    ``Ds`` of 27 points, ``anchor_every`` 5 (anchors 0, 5, ..., 25, 26), ``parts`` 4 ->
    ``[(0, 10), (10, 20), (20, 26), (26, 27)]``.
    """
    Ds = [float(d) for d in Ds]
    idx = [Ds.index(a) for a in map_anchors(Ds, anchor_every)]
    groups = [g for g in np.array_split(np.array(idx), max(1, int(parts))) if len(g)]
    starts = [int(g[0]) for g in groups]
    return list(zip(starts, [*starts[1:], len(Ds)], strict=True))


def planar_map_problems(
    links: int, payload: float, gravity: float = 0.0
) -> Callable[[float], Problem]:
    """``build(D)``: the given-distance problems (:func:`sto.robots.given_distance`) of
    an n-link planar arm (:func:`sto.robots.planar_urdf`: unit rods, |tau_i| <= 1), one
    system compiled once, the search's time scale :data:`ROUGH_TF_PER_SQRT_D` sqrt(D)."""
    from sto.robots.distance import frame_position, given_distance
    from sto.robots.dynamics import urdf_dynamics
    from sto.robots.system import robot_system
    from sto.robots.urdf import planar_urdf

    urdf = planar_urdf(int(links), payload=float(payload))
    dyn = urdf_dynamics(urdf, gravity=float(gravity))
    system, tip = robot_system(dyn), frame_position(urdf, dyn)

    def build(D: float) -> Problem:
        return given_distance(system, D, tip, rough_tf=ROUGH_TF_PER_SQRT_D * float(np.sqrt(D)))

    return build


def regime_part(
    build: Callable[[float], Problem],
    Ds: Sequence[float],
    anchors: Sequence[float],
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Steps 1-3 of the module on one part of a map's grid (:func:`map_parts`).

    Parameters
    ----------
    build : ``build(D)`` -> the problem at D.
    Ds : (k,) the part's ascending distances.
    anchors : the part's no-guess points (a subset of ``Ds``).
    progress : receives one line per step.

    Returns
    -------
    dict
        ``D`` (the part's grid), ``records`` (:func:`record` rows of the best per point,
        with ``n_candidates``; none where no branch reached and no search was made: the
        merge continues the neighbours there), ``edges`` (the records of every converged
        candidate at ``D[0]`` and ``D[-1]``, fastest first, for :func:`merge_parts` to
        follow across),
        ``anchors``, ``solves`` and ``seconds``.
    """
    t0 = time.perf_counter()
    Ds = [float(d) for d in Ds]
    run = _Map(build, Ds, progress or (lambda msg: None))
    run.anchors = sorted(float(a) for a in anchors)
    for i, Da in enumerate(run.anchors):
        run.anchor(Da, f"anchor {i + 1}/{len(run.anchors)}")
    run.polish()
    recs = run.records(search_missing=False)
    edges = {"lo": run.candidates(Ds[0]), "hi": run.candidates(Ds[-1])}
    return {
        "D": Ds,
        "records": recs,
        "edges": edges,
        "anchors": run.anchors,
        "solves": run.solves,
        "seconds": time.perf_counter() - t0,
    }


def merge_parts(
    build: Callable[[float], Problem],
    parts: Sequence[dict],
    progress: Callable[[str], None] | None = None,
) -> tuple[list[dict], dict]:
    """The map of the whole grid from its parts (:func:`regime_part`, in grid order).

    Each part's best records are solved again from themselves (the solutions the polish
    and the records need); every edge candidate is followed into the neighbouring part
    (step 2 across the cut: until a solve fails or lands on a solution held there); then
    the polish (which continues the neighbours to a point no part reached), the step
    searches (3b) over the whole grid, and the best per point (a no-guess search where
    there is still no attempt).

    Returns
    -------
    records, stats : as :func:`regime_sweep`; ``stats["solves"]`` counts the parts'
        solves too, ``stats["seconds"]`` the merge's alone.
    """
    t0 = time.perf_counter()
    say = progress or (lambda msg: None)
    Ds = [float(d) for p in parts for d in p["D"]]
    if Ds != sorted(set(Ds)):
        raise ValueError("the parts' grids must follow one another, ascending, disjoint")
    run = _Map(build, Ds, say)
    run.anchors = sorted(float(a) for p in parts for a in p["anchors"])
    for p in parts:
        for rec in p["records"]:
            sol = run.solve_at(rec["D"], Guess.from_record(rec))
            run.results[rec["D"]].append((sol, rec["branch"]))
    for k in range(len(parts) - 1):
        for side, direction in (("hi", +1), ("lo", -1)):
            part = parts[k] if direction > 0 else parts[k + 1]
            D = part["D"][-1] if direction > 0 else part["D"][0]
            ka = Ds.index(float(D))
            for rec in part["edges"][side]:
                start = run.solve_at(D, Guess.from_record(rec))
                if not start.converged:
                    continue
                if not run.known(D, start):
                    run.results[D].append((start, rec["branch"]))
                run.follow(start, ka, direction, rec["branch"])
        say(
            f"cut {k + 1}/{len(parts) - 1} (D = {parts[k]['D'][-1]:g} | "
            f"{parts[k + 1]['D'][0]:g}): edge candidates followed across"
        )
    run.polish()
    gaps = run.steps()
    for i, D in enumerate(gaps):
        run.anchor(D, f"step search {i + 1}/{len(gaps)}")
    if gaps:
        run.polish()
    recs = run.records()
    for r in recs:
        r["no_guess_search"] = r["D"] in run.anchors or r["D"] in gaps
    stats = {
        "anchors": run.anchors,
        "step_searches": gaps,
        "solves": run.solves + sum(int(p["solves"]) for p in parts),
        "seconds": time.perf_counter() - t0,
    }
    return recs, stats


def continue_to(
    build: Callable[[float], Problem], sol: Solution, D_from: float, D_to: float
) -> tuple[Solution, float, int]:
    """``sol`` (at D_from) continued to D_to: in one step, else in 2, 4, ... equal steps
    (:data:`SUBSTEPS` halvings), each warm from the last.

    Returns
    -------
    last : the solve at D_to (converged), or the first failed solve of the finest try.
    reached : the farthest D towards D_to with a converged solve (D_from if none).
    solves : the number of solves.
    """
    last, reached, solves = sol, D_from, 0
    for level in range(SUBSTEPS + 1):
        cur, k = sol, 2**level
        for i in range(1, k + 1):
            D = D_from + (D_to - D_from) * i / k
            last = solve(build(D), _guess(cur))
            solves += 1
            if not last.converged:
                break
            cur = last
            if abs(D - D_from) > abs(reached - D_from):
                reached = D
        if last.converged:
            return last, D_to, solves
    return last, reached, solves


def _branch(build, rec: dict, D: float) -> tuple[Solution, float]:
    """``rec``'s solution (re-solved at its own D) continued to D; and the D reached."""
    own = solve(build(rec["D"]), Guess.from_record(rec))
    if not own.converged:
        return own, rec["D"]
    sol, reached, _ = continue_to(build, own, rec["D"], D)
    return sol, reached


def boundaries(build: Callable[[float], Problem], recs: Sequence[dict]) -> list[dict]:
    """The regime changes between neighbouring points of a map, classified.

    Parameters
    ----------
    build : the map's problems, ``build(D)``.
    recs : :func:`regime_sweep`'s records, ascending in D.

    Returns
    -------
    list of dict
        One per change: ``D_lo``, ``D_hi``, ``regime_lo``, ``regime_hi``, the tf of
        both branches on both sides (NaN where a branch does not reach), ``kind`` and
        ``D`` (:func:`_classify`), and where a branch ends inside the interval
        ``D_end`` (its last converged D) and ``jump`` (the other branch's tf there minus
        the ending one's; NaN otherwise).
    """
    out = []
    for lo, hi in zip(recs[:-1], recs[1:], strict=True):
        if lo["regime"] == hi["regime"] or not (lo["converged"] and hi["converged"]):
            continue
        lo_at_hi, lo_end = _branch(build, lo, hi["D"])
        hi_at_lo, hi_end = _branch(build, hi, lo["D"])
        row = {
            "D_lo": lo["D"],
            "D_hi": hi["D"],
            "regime_lo": lo["regime"],
            "regime_hi": hi["regime"],
            "tf_lo_at_lo": lo["tf"],
            "tf_hi_at_hi": hi["tf"],
            "tf_lo_at_hi": lo_at_hi.tf if lo_at_hi.converged else np.nan,
            "tf_hi_at_lo": hi_at_lo.tf if hi_at_lo.converged else np.nan,
            "D_end": np.nan,
            "jump": np.nan,
        }
        row.update(_classify(row))
        if row["kind"] == "unresolved":
            row.update(_branch_end(build, lo, hi, lo_end, hi_end))
        out.append(row)
    return out


def _branch_end(build, lo: dict, hi: dict, lo_end: float, hi_end: float) -> dict:
    """Where the best branch of the low side ends (the high side's where the low one
    reaches across): the other branch's tf there minus the ending one's; a ``jump`` of
    the best tf where it exceeds :data:`JUMP_TOL`, else ``unresolved``."""
    ending, other, end = (lo, hi, lo_end) if lo_end != hi["D"] else (hi, lo, hi_end)
    if end == ending["D"]:
        return {"D_end": end}
    at_end, _ = _branch(build, ending, end)
    there, reached = _branch(build, other, end)
    if not (at_end.converged and there.converged and reached == end):
        return {"D_end": end}
    jump = float(there.tf - at_end.tf)
    kind = "jump" if jump > JUMP_TOL else "unresolved"
    return {"D_end": end, "jump": jump, "kind": kind, "D": end}


def _classify(b: dict) -> dict:
    """``kind`` and ``D`` of one boundary row (:func:`boundaries`).

    ``continuous``: a branch continued across lands on the other side's solution
    (``D`` the mid-point); ``kink``: both branches reach both sides, distinct (``D``
    where their chords cross); ``unresolved`` otherwise (a branch ends inside;
    :func:`_branch_end` then looks for a jump).
    """
    same_hi = abs(b["tf_lo_at_hi"] - b["tf_hi_at_hi"]) <= SAME_SOLUTION_TF * b["tf_hi_at_hi"]
    same_lo = abs(b["tf_hi_at_lo"] - b["tf_lo_at_lo"]) <= SAME_SOLUTION_TF * b["tf_lo_at_lo"]
    mid = 0.5 * (b["D_lo"] + b["D_hi"])
    if same_hi or same_lo:
        return {"kind": "continuous", "D": mid}
    if np.isnan(b["tf_lo_at_hi"]) or np.isnan(b["tf_hi_at_lo"]):
        return {"kind": "unresolved", "D": mid}
    # each side's best is its own branch: the low one faster at D_lo, the high one at
    # D_hi; their chords cross inside the interval
    a = max(b["tf_hi_at_lo"] - b["tf_lo_at_lo"], 0.0)
    c = max(b["tf_lo_at_hi"] - b["tf_hi_at_hi"], 0.0)
    w = a / (a + c) if a + c > 0 else 0.5
    return {"kind": "kink", "D": b["D_lo"] + w * (b["D_hi"] - b["D_lo"])}
