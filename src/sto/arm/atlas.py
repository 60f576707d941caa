"""A regime atlas: tf and the optimal switching structure over (D, mu) or (D, us_max/ue_max).

The paper shows tf(D) for mu = 1 and 2 and one reduced shoulder bound (Figs 4, 10, 13).
The atlas asks how the minimum time and the shape of the optimal motion change with the
payload mu = M/m (erratum 1) and with the torque ratio us_max/ue_max. It is built from the
same machinery as the sweeps, in three steps that a workflow can scatter and gather:

1. **Rows** (:func:`solve_row`, one job each): at one mu (or one torque ratio), the D sweep
   of :func:`sto.arm.sweep.sweep` (global searches at anchors, continuation along the row,
   polish passes): the best certified solution at every D of the row.
2. **Across rows** (:func:`cross_rows`, one job per atlas): every point is re-solved warm
   from its neighbours in the other direction (the rows above and below, at the same D);
   a point that improves re-seeds its four neighbours, until nothing improves. So every
   point is no worse than its neighbours' continuation, along and across rows; two
   bang-bang approximations of one singular arc (tf within :data:`SINGULAR_SAME_TF`) are
   no improvement of one over the other (their singular form is the optimum of both).
3. **Boundaries** (:func:`row_boundaries`): where the regime (:func:`sto.arm.regimes.regime`,
   the four structures of Fig. 4) changes between neighbouring grid points of a row, the
   boundary is bisected in D to :data:`BISECT_TOL`, following both branches (the solution
   on each side, continued to the other side). Its type is decided from the tf of both
   branches on both sides of the final interval (:func:`classify`): a **kink** (both
   branches exist on both sides and cross: tf continuous, its slope jumps), a **jump**
   (the best tf changes across the bracket by more than :data:`JUMP_TOL` and the change
   does not shrink with the bracket: one branch ends), or a **continuous** change (one
   family whose switch structure changes, e.g. a switch pair born or a switch reaching
   t = 0 or tf).

Every number comes from a solve; nothing here depends on a printed value. Each point is a
certified extremal (Pontryagin's necessary conditions, Eqs 15-21) where its status is one
of the extremal words of :mod:`sto.core.status`; "best" means the lowest tf among the
extremals found, global only as evidence.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from sto.arm.guess import ArmGuess
from sto.arm.model import TwoLinkArm
from sto.arm.problems import GivenDistance
from sto.arm.sweep import ANCHOR_STEP, SAME_SOLUTION_TF, record, sweep
from sto.core.constants import JUMP_TOL
from sto.core.solve import solve
from sto.core.status import is_extremal

__all__ = [
    "AXES",
    "BISECT_TOL",
    "JUMP_TOL",
    "d_grid",
    "row_arm",
    "solve_row",
    "cross_rows",
    "row_boundaries",
    "bisect_boundary",
    "classify",
    "Boundary",
]

AXES = ("mu", "torque_ratio")  # the row parameter: payload, or us_max / ue_max
BISECT_TOL = 1e-3  # boundary located to this width in D (link lengths)
# JUMP_TOL (sto.core.constants): a best-tf change across the final bracket above it ...
SHRINK = 0.75  # ... and not below this fraction of the change one bisection step before: a jump
MAX_CROSS_SOLVES = 20  # cross_rows: at most this many solves per grid point
MAX_BISECT_STEPS = 12  # 0.1 / 2**12 = 2.4e-5: ample for BISECT_TOL
# two singular-regime records at one point whose tf agree to this (relative) approximate
# one singular arc with different numbers of switches: their tf differ by the path that
# found them, their singular form not; cross_rows keeps the one it holds
SINGULAR_SAME_TF = 1e-3
# a singular arc's approximation against a regular extremal at one point: the
# approximation's tf depends on the path that found it by up to 4e-6 (relative; mu = 1,
# D = 2.2: 8 or 12 shoulder switches on two CPUs, issue 30), so cross_rows lets one
# replace the other only where it is faster by more than this (a tie: the point keeps
# what it holds, on every machine)
APPROXIMATION_TIE_TF = 1e-5


def d_grid(d_start: float, d_stop: float, d_step: float) -> np.ndarray:
    """D values ``d_start, d_start + d_step, ...`` below ``d_stop``, then ``d_stop`` itself.

    Parameters
    ----------
    d_start, d_stop, d_step : float
        First and last D (link lengths, 0 < D <= 4) and the step.

    Returns
    -------
    numpy.ndarray, shape (n,)
        Ascending, rounded to 1e-9; the steps share the points of a sweep grid with the
        same start and step (e.g. 0.1, 0.2, ..., 3.9, 3.95 for 0.1, 3.95, 0.1).
    """
    n = int(np.floor((d_stop - d_start) / d_step + 1e-9)) + 1
    Ds = np.round(d_start + d_step * np.arange(n), 9)
    if d_stop - Ds[-1] > 1e-9:
        Ds = np.append(Ds, round(d_stop, 9))
    return Ds


def row_arm(axis: str, value: float, mu: float = 1.0, ue_max: float = 1.0) -> TwoLinkArm:
    """The arm of one atlas row.

    Parameters
    ----------
    axis : {"mu", "torque_ratio"}
        ``"mu"``: ``value`` is the tip mass over the link mass, both torque bounds
        ``ue_max``; ``"torque_ratio"``: ``value`` is us_max / ue_max, the payload ``mu``.
    value : float
        The row's parameter (mu >= 0, or the ratio > 0).
    mu, ue_max : float
        The fixed payload (torque-ratio rows) and the elbow bound (both kinds).
    """
    if axis == "mu":
        return TwoLinkArm(value, ue_max, ue_max)
    if axis == "torque_ratio":
        return TwoLinkArm(mu, value * ue_max, ue_max)
    raise ValueError(f"axis must be one of {AXES}, got {axis!r}")


def _atlas_keys(rec: dict, atlas: str, axis: str, value: float) -> dict:
    rec.update({"atlas": atlas, "axis": axis, "row_value": float(value)})
    rec["torque_ratio"] = rec["us_max"] / rec["ue_max"]
    # the second-order verdict of the certificate (holds / fails / undecided)
    rec.setdefault("second_order", (rec.get("certificate") or {}).get("ssc"))
    rec.setdefault("origin", "row")
    return rec


def solve_row(
    atlas: str,
    axis: str,
    value: float,
    Ds: Sequence[float],
    mu: float = 1.0,
    ue_max: float = 1.0,
    anchor_step: float = ANCHOR_STEP,
    progress: Callable[[str], None] | None = None,
) -> list[dict]:
    """Best certified solution at every D of one atlas row (step 1 of the module).

    Parameters
    ----------
    atlas : str
        Name of the atlas (``"mu"``, ``"bounds"``), stored in every record.
    axis, value, mu, ue_max
        The row's arm (:func:`row_arm`).
    Ds : sequence of float, shape (n,)
        Ascending distances (link lengths).
    anchor_step : float
        Global searches every this in D (:func:`sto.arm.sweep.sweep`).
    progress : callable, optional
        Receives one line per step.

    Returns
    -------
    list of dict, length n
        Sweep records (:func:`sto.arm.sweep.record`) plus ``atlas``, ``axis``,
        ``row_value``, ``torque_ratio``, ``second_order`` (the SSC verdict) and ``origin``
        (``row``). The wall time of the row goes to ``progress`` (the job log), not
        into the records.
    """
    arm = row_arm(axis, value, mu, ue_max)
    recs = sweep(arm.mu, arm.us_max, arm.ue_max, Ds, anchor_step=anchor_step, progress=progress)
    for rec in recs:
        _atlas_keys(rec, atlas, axis, value)
    return recs


def _problem(rec: dict) -> GivenDistance:
    return GivenDistance(TwoLinkArm(rec["mu"], rec["us_max"], rec["ue_max"]), rec["D"])


def _resolve(target: dict, source: dict, origin: str) -> dict | None:
    """``target``'s problem solved warm from ``source``'s solution; its record, or None."""
    sol = solve(_problem(target), ArmGuess.from_record(source))
    if not sol.converged:
        return None
    rec = record(sol, target["D"], f"{source.get('branch', '')} -> {origin}")
    for key in ("atlas", "axis", "row_value"):
        if key in target:
            rec[key] = target[key]
    rec["origin"] = origin
    return _atlas_keys(rec, target["atlas"], target["axis"], target["row_value"])


def _better(new: dict, old: dict) -> bool:
    """Whether ``new`` replaces ``old`` at one point of :func:`cross_rows`.

    A certified ``new`` replaces an uncertified ``old``; otherwise it must be faster by
    more than :data:`SAME_SOLUTION_TF`, and where both approximate a singular arc (regime
    ``singular``) by more than :data:`SINGULAR_SAME_TF`: one arc's approximations get
    faster with every switch pair added, so their order is the continuation's path, not
    a better extremal (the singular form, resolved after, is the optimum of both). An
    approximation against a regular extremal: by more than :data:`APPROXIMATION_TIE_TF`
    (the approximation's path-dependence).
    """
    if not is_extremal(old["status"]):
        return True
    same = SAME_SOLUTION_TF
    if new["regime"] == old["regime"] == "singular":
        same = SINGULAR_SAME_TF
    elif "singular" in (new["regime"], old["regime"]):
        same = APPROXIMATION_TIE_TF
    return new["tf"] < old["tf"] - same * old["tf"]


def cross_rows(
    rows: list[list[dict]], progress: Callable[[str], None] | None = None
) -> tuple[list[list[dict]], dict]:
    """Continuation across rows, then wherever a point improved (step 2 of the module).

    Parameters
    ----------
    rows : list of list of dict, shape (n_rows, n_D)
        Row records of :func:`solve_row`, rows in ascending parameter, the same D grid.
    progress : callable, optional
        Receives a summary line.

    Returns
    -------
    rows : list of list of dict, shape (n_rows, n_D)
        Each point the best of its own record and its neighbours' continuations.
    stats : dict
        ``solves``, ``improved`` (points), ``seconds``.
    """
    t0 = time.perf_counter()
    n_rows, n_d = len(rows), len(rows[0])
    grid = [list(r) for r in rows]
    work = [(i, k, (-1, 1), ()) for i in range(n_rows) for k in range(n_d)]
    solves, improved, budget = 0, set(), MAX_CROSS_SOLVES * n_rows * n_d
    while work and solves < budget:
        i, k, drow, dcol = work.pop()
        src = grid[i][k]
        if not is_extremal(src["status"]):
            continue
        targets = [(i + d, k) for d in drow] + [(i, k + d) for d in dcol]
        for ti, tk in targets:
            if not (0 <= ti < n_rows and 0 <= tk < n_d):
                continue
            new = _resolve(grid[ti][tk], src, f"from {src['axis']} = {src['row_value']:g}")
            solves += 1
            if new is not None and _better(new, grid[ti][tk]):
                grid[ti][tk] = new
                improved.add((ti, tk))
                work.append((ti, tk, (-1, 1), (-1, 1)))
    stats = {"solves": solves, "improved": len(improved), "seconds": time.perf_counter() - t0}
    if progress:
        progress(
            f"across rows: {solves} warm solves, {len(improved)} points improved "
            f"({stats['seconds']:.1f} s)"
        )
    return grid, stats


@dataclass
class Boundary:
    """A regime boundary in one row, located by bisection in D.

    ``D_lo < D_hi`` bracket it (``D_hi - D_lo <= BISECT_TOL`` when ``located``);
    ``tf_lo_at_lo`` is the tf of the low side's solution at ``D_lo`` (the fastest found
    there, :func:`bisect_boundary`), ``tf_lo_at_hi`` the same branch continued to
    ``D_hi`` (NaN: it does not converge there), and so on;
    ``kind`` is ``"kink"``, ``"jump"``, ``"continuous"`` or ``"unresolved"``
    (:func:`classify`); ``jump`` = best tf at ``D_hi`` - best tf at ``D_lo``,
    ``jump_prev`` the same one bisection step before (bracket twice as wide);
    ``slope`` the tf slope of the grid interval (per link length).
    """

    regime_lo: str
    regime_hi: str
    D_lo: float
    D_hi: float
    tf_lo_at_lo: float
    tf_lo_at_hi: float
    tf_hi_at_lo: float
    tf_hi_at_hi: float
    jump: float
    jump_prev: float
    slope: float
    kind: str
    steps: int
    located: bool

    @property
    def D(self) -> float:
        """Mid-point of the final bracket (link lengths)."""
        return 0.5 * (self.D_lo + self.D_hi)


def _at(rec: dict, D: float) -> dict:
    out = dict(rec)
    out["D"] = float(D)
    return out


def _tf(rec: dict | None) -> float:
    return math.nan if rec is None else float(rec["tf"])


def classify(b: Boundary) -> str:
    """The type of a located boundary from both branches' tf on both sides.

    ``"kink"``: both branches converge on both sides of the bracket, to distinct
    solutions, and cross (low branch faster at ``D_lo``, high branch at ``D_hi``);
    ``"jump"``: otherwise, the best tf changes across the bracket by more than
    :data:`JUMP_TOL` and by more than :data:`SHRINK` times its change one bisection step
    before (a continuous tf changes in proportion to the bracket width, a jump does not);
    ``"continuous"``: otherwise.
    """
    both = not any(
        math.isnan(v) for v in (b.tf_lo_at_lo, b.tf_lo_at_hi, b.tf_hi_at_lo, b.tf_hi_at_hi)
    )
    if both:
        distinct = (
            abs(b.tf_lo_at_hi - b.tf_hi_at_hi) > SAME_SOLUTION_TF * b.tf_hi_at_hi
            and abs(b.tf_hi_at_lo - b.tf_lo_at_lo) > SAME_SOLUTION_TF * b.tf_lo_at_lo
        )
        crossing = b.tf_lo_at_lo <= b.tf_hi_at_lo and b.tf_hi_at_hi <= b.tf_lo_at_hi
        if distinct and crossing:
            return "kink"
    if abs(b.jump) > JUMP_TOL and not abs(b.jump) < SHRINK * abs(b.jump_prev):
        return "jump"
    return "continuous"


def _gap(L_lo, R_lo, L_hi, R_hi) -> float:
    """Best tf on the high side minus best tf on the low side of a bracket."""
    best_lo = min(_tf(r) for r in (L_lo, R_lo) if r is not None)
    best_hi = min(_tf(r) for r in (L_hi, R_hi) if r is not None)
    return float(best_hi - best_lo)


def _n_switches(rec: dict) -> int:
    return len(rec.get("ts") or ()) + len(rec.get("te") or ())


def _fastest(L_m: dict | None, R_m: dict | None) -> dict:
    """The faster of the two branches' solutions at one D (at least one converged).

    Within :data:`SAME_SOLUTION_TF` they are one solution reached from both sides, and
    the tf difference is rounding: the tie goes to fewer switches, then to the low
    branch's, never to the last bits of tf.
    """
    if L_m is None or R_m is None:
        return R_m if L_m is None else L_m
    if abs(L_m["tf"] - R_m["tf"]) <= SAME_SOLUTION_TF * R_m["tf"]:
        return R_m if _n_switches(R_m) < _n_switches(L_m) else L_m
    return L_m if L_m["tf"] < R_m["tf"] else R_m


def _branch_at(target: dict, D: float, near: dict, far: dict | None) -> dict | None:
    """One branch continued to ``D``: from its solution ``near`` (the bracket end on its
    own side), and where that solve fails, from ``far`` (the same branch continued to the
    other end; D lies between them). A continuation of a singular arc's approximation
    (many switches) a bisection step away fails on one CPU and converges on another
    (mu = 1.4, D = 2.12: the boundary at 2.1160 or 2.1254, issue 30); the second start
    makes the branch's record at D not hang on that one solve."""
    rec = _resolve(_at(target, D), near, "bisection")
    if rec is None and far is not None:
        rec = _resolve(_at(target, D), far, "bisection")
    return rec


def bisect_boundary(lo: dict, hi: dict, tol: float = BISECT_TOL) -> Boundary:
    """Bisect the regime change between two neighbouring records of one row.

    Parameters
    ----------
    lo, hi : dict
        Converged records at ``D_lo < D_hi`` with different regimes.
    tol : float
        Final bracket width in D.

    Returns
    -------
    Boundary
        At each mid-point both branches are continued (warm starts from the nearest
        solution of each side, else from that branch's solution on the other side,
        :func:`_branch_at`); the regime of the faster solution (:func:`_fastest`)
        decides the side: ``hi``'s regime goes high, any other low, and that solution
        holds its side. The final bracket carries both branches' tf on both sides.
    """
    slope = (hi["tf"] - lo["tf"]) / (hi["D"] - lo["D"])
    L_lo, R_hi = lo, hi
    L_hi = _resolve(_at(lo, hi["D"]), lo, "bisection")
    R_lo = _resolve(_at(hi, lo["D"]), hi, "bisection")
    steps, gaps = 0, [_gap(L_lo, R_lo, L_hi, R_hi)]
    while R_hi["D"] - L_lo["D"] > tol * (1 + 1e-9) and steps < MAX_BISECT_STEPS:
        steps += 1
        m = 0.5 * (L_lo["D"] + R_hi["D"])
        L_m = _branch_at(lo, m, L_lo, L_hi)
        R_m = _branch_at(hi, m, R_hi, R_lo)
        if L_m is None and R_m is None:
            break
        # the side is decided by the regime of the fastest solution at m, not by which
        # branch reached it: from a bracket end a bisection step away the two
        # continuations may land on different extremals (a Newton path: the CPU's
        # rounding decides which, both certified). A third regime between the two counts
        # to the left: the boundary located is where the high regime begins
        best = _fastest(L_m, R_m)
        if best["regime"] == hi["regime"]:
            R_hi, L_hi = best, L_m
        else:
            L_lo, R_lo = best, R_m
        gaps.append(_gap(L_lo, R_lo, L_hi, R_hi))
    b = Boundary(
        regime_lo=lo["regime"],
        regime_hi=hi["regime"],
        D_lo=float(L_lo["D"]),
        D_hi=float(R_hi["D"]),
        tf_lo_at_lo=_tf(L_lo),
        tf_lo_at_hi=_tf(L_hi),
        tf_hi_at_lo=_tf(R_lo),
        tf_hi_at_hi=_tf(R_hi),
        jump=gaps[-1],
        jump_prev=gaps[-2] if len(gaps) > 1 else math.nan,
        slope=float(slope),
        kind="unresolved",
        steps=steps,
        located=R_hi["D"] - L_lo["D"] <= tol * (1 + 1e-9),
    )
    if b.located:
        b.kind = classify(b)
    return b


def row_boundaries(row: list[dict], tol: float = BISECT_TOL) -> list[Boundary]:
    """Every regime boundary of one row (records ascending in D), bisected (step 3).

    Parameters
    ----------
    row : list of dict, shape (n_D,)
        One row of :func:`cross_rows`.
    tol : float
        Final bracket width in D.

    Returns
    -------
    list of Boundary
        One per neighbouring pair of converged points with different regimes.
    """
    out = []
    for lo, hi in zip(row[:-1], row[1:], strict=True):
        if lo["regime"] == hi["regime"]:
            continue
        if not (is_extremal(lo["status"]) and is_extremal(hi["status"])):
            continue
        out.append(bisect_boundary(lo, hi, tol))
    return out
