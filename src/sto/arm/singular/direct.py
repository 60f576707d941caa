"""The direct fallback on a singular arc: a hybrid transcription, the singular interval
with a fine piecewise-constant control between bang-bang arcs with exact switch times,
solved by IPOPT with M doubled until tf settles (see :mod:`sto.arm.singular`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from sto.arm.singular.hybrid import arm_hybrid_problem
from sto.core.constants import H_MAX
from sto.core.singular_arc import HybridProblem, singular_feedback
from sto.core.singular_arc.follow import TF_TOL, arc_candidate

M_START = 25  # piecewise-constant values on the singular interval, first refinement level
M_MAX = 1600  # ... at most
REFINE_TOL = TF_TOL  # stop when tf changes by less than this (time units) from M/2 to M
COLLAPSED = 1e-6  # an interval [a, b] shorter than this (time units) has vanished: no arc
_IPOPT = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    # each solver serves one solve: building the expanded SX graph does not pay; see
    # benchmarks/RESULTS.md, 'Measurements behind the solver's rules'
    "expand": False,
    "ipopt.max_iter": 500,
    "ipopt.max_cpu_time": 60.0,  # a level that does not converge in a minute is reported
    "ipopt.tol": 1e-12,
    "ipopt.acceptable_tol": 1e-9,
    "ipopt.mu_init": 1e-6,
    "ipopt.bound_push": 1e-8,
    "ipopt.bound_frac": 1e-8,
}


# -- the hybrid transcription -----------------------------------------------------------------
@dataclass
class SingularResult:
    """A solution with a singular arc resolved by :func:`resolve_singular`.

    ``tf`` final time; ``control`` the singular control's index; ``a``, ``b`` the junction
    times; ``t_grid`` (M + 1,) and ``u_grid`` (M,) the piecewise-constant singular control
    on [a, b] (torque units); ``switches`` the bang-bang switch times outside it, per
    control; ``signs0`` the initial signs; ``p0`` the free initial state; ``M`` values;
    ``bound`` the singular control's bound;
    ``levels`` the refinement history [(M, tf)]; ``error`` the estimate |tf_M - tf_M/2|;
    ``order`` the observed order of convergence; ``success`` IPOPT's verdict at every
    level; ``checks`` the conditions on the arc (max |H_u|, max |u - u_sing| on the
    unsaturated intervals, min of the Kelley condition, bound violations); ``collapsed``
    the interval [a, b] vanished (the candidate is no arc).
    """

    tf: float
    control: int
    a: float
    b: float
    t_grid: np.ndarray
    u_grid: np.ndarray
    switches: list
    signs0: tuple
    p0: np.ndarray
    M: int
    bound: float = 1.0
    levels: list = field(default_factory=list)
    error: float = math.nan
    order: float = math.nan
    success: bool = False
    collapsed: bool = False
    checks: dict = field(default_factory=dict)

    def is_arc(self, bang_bang_tf: float) -> bool:
        """Whether the candidate is a singular arc: the interval did not vanish, the
        control leaves its bounds on it, Kelley's condition holds there, and tf is lower
        than the bang-bang ``bang_bang_tf`` by more than the error estimate."""
        c = self.checks
        return (
            self.success
            and not self.collapsed
            and c.get("saturated", 1.0) < 1.0
            and c.get("glc_min", -1.0) >= 0.0
            and self.tf < bang_bang_tf - max(self.error, REFINE_TOL)
        )

    @property
    def junctions(self) -> tuple[float, float]:
        """Where the singular control leaves its bounds and where it returns to them: the
        first and last unsaturated piece of [a, b] (to the grid spacing; time units)."""
        unsat = np.flatnonzero(np.abs(self.u_grid) < self.bound * (1.0 - 1e-6))
        if unsat.size == 0:
            return math.nan, math.nan
        return float(self.t_grid[unsat[0]]), float(self.t_grid[unsat[-1] + 1])

    def to_dict(self) -> dict:
        """A JSON-ready summary (the ``singular`` field of a record)."""
        return {
            "tf": self.tf,
            "control": self.control,
            "a": self.a,
            "b": self.b,
            "M": self.M,
            "junctions": list(self.junctions),
            "error": self.error,
            "order": self.order,
            "success": self.success,
            "collapsed": self.collapsed,
            "levels": [[int(m), float(t)] for m, t in self.levels],
            "switches": [[float(v) for v in s] for s in self.switches],
            "signs0": [int(s) for s in self.signs0],
            "checks": {k: float(v) for k, v in self.checks.items()},
        }


@dataclass
class _Layout:
    """The fixed order of events and the segments between them, from a warm start."""

    events: list  # (kind, control, warm value); kind in {"switch", "a", "b"}
    segments: list  # (event index of start or -1, end or -2 for tf, controls, free slot)
    substeps: list  # RK4 steps of each segment
    free: list  # for segments inside [a, b]: index into the free values, else -1


def _layout(switches, signs0, tf, i, a, b, M, h_max, sign_after=None) -> _Layout:
    """Events: the switches of every control outside [a, b] (those of the other controls
    inside it too), a and b; the singular interval cut between them into ~M pieces.
    The sign of u_i after b is ``sign_after``, or the parity of the dropped switches."""
    ev = [("a", i, a)] + ([("b", i, b)] if b < tf else [])
    for j, sw in enumerate(switches):
        for t in sw:
            if j != i or t < a or t > b:
                ev.append(("switch", j, float(t)))
    ev.sort(key=lambda e: e[2])
    times = [0.0] + [e[2] for e in ev] + [tf]
    n_drop = sum(1 for t in switches[i] if a <= t <= b)  # switches replaced by the values
    b_eff = b if b < tf else tf
    n_sw = np.zeros(len(signs0), int)
    segs, subs, free = [], [], []
    slot = 0
    for k in range(len(times) - 1):
        if k > 0:
            kind, j, _ = ev[k - 1]
            if kind == "switch":
                n_sw[j] += 1
            elif kind == "b":  # the bang-bang sign of u_i after the arc
                if sign_after is None:
                    n_sw[i] += n_drop
                elif signs0[i] * (-1) ** n_sw[i] != sign_after:
                    n_sw[i] += 1
        signs = [int(signs0[j] * (-1) ** n_sw[j]) for j in range(len(signs0))]
        inside = times[k] >= a - 1e-12 and times[k + 1] <= b_eff + 1e-12
        dur = times[k + 1] - times[k]
        if inside:
            pieces = max(1, round(M * dur / (b_eff - a)))
            for q in range(pieces):
                segs.append((k, q, pieces, signs))
                subs.append(max(1, math.ceil(dur / pieces / h_max - 1e-9)))
                free.append(slot)
                slot += 1
        else:
            segs.append((k, 0, 1, signs))
            subs.append(max(1, math.ceil(dur / h_max - 1e-9)))
            free.append(-1)
    return _Layout(ev, segs, subs, free)


_STEP_CACHE: dict = {}


def _segment_function(problem: HybridProblem, n: int) -> ca.Function:
    """``n`` RK4 steps of length dur / n with constant control (one step, mapped)."""
    key = (problem.key or id(problem.rhs), problem.nx, problem.nu, n)
    if key not in _STEP_CACHE:
        x = ca.SX.sym("x", problem.nx)
        u = ca.SX.sym("u", problem.nu)
        h = ca.SX.sym("h")
        k1 = problem.rhs(x, u)
        k2 = problem.rhs(x + 0.5 * h * k1, u)
        k3 = problem.rhs(x + 0.5 * h * k2, u)
        k4 = problem.rhs(x + h * k3, u)
        step = ca.Function("rk4", [x, u, h], [x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)])
        xm, um, dur = ca.MX.sym("x", problem.nx), ca.MX.sym("u", problem.nu), ca.MX.sym("dur")
        steps = step.mapaccum(n)
        X = steps(xm, ca.repmat(um, 1, n), ca.repmat(dur / n, 1, n))
        _STEP_CACHE[key] = ca.Function("segment", [xm, um, dur], [X[:, -1]])
    return _STEP_CACHE[key]


def _times(lay: _Layout, E: ca.MX, tf: ca.MX):
    """Start and duration of every segment (symbolic)."""
    ev_t = [0.0] + [E[k] for k in range(len(lay.events))] + [tf]
    starts, durs = [], []
    for k, q, pieces, _ in lay.segments:
        t0, t1 = ev_t[k], ev_t[k + 1]
        d = (t1 - t0) / pieces
        starts.append(t0 + q * d)
        durs.append(d)
    return starts, durs


def solve_hybrid(problem: HybridProblem, warm: dict, i: int, M: int, h_max: float = H_MAX):
    """One level of the direct fallback: the NLP with M free values on [a, b].

    ``warm``: ``switches`` (per control), ``signs0``, ``tf``, ``p0``, ``a``, ``b`` and
    optionally ``u_values`` (callable t -> warm value of u_i on [a, b]; default: the
    average of the bang-bang control). Returns a dict with the solution, the layout and
    the multipliers.
    """
    lay = _layout(
        warm["switches"],
        warm["signs0"],
        warm["tf"],
        i,
        warm["a"],
        warm["b"],
        M,
        h_max,
        warm.get("sign_after"),
    )
    nE, nS, nx, nu = len(lay.events), len(lay.segments), problem.nx, problem.nu
    nV = sum(1 for f in lay.free if f >= 0)
    E, tf = ca.MX.sym("E", nE), ca.MX.sym("tf")
    p0 = ca.MX.sym("p0", problem.k1)
    X = ca.MX.sym("X", nx, nS + 1)
    V = ca.MX.sym("V", nV)
    _, durs = _times(lay, E, tf)
    defects = []
    for s, (seg, n) in enumerate(zip(lay.segments, lay.substeps, strict=True)):
        signs = seg[3]
        u = [signs[j] * float(problem.bounds[j]) for j in range(nu)]
        if lay.free[s] >= 0:
            u[i] = V[lay.free[s]]
        step = _segment_function(problem, n)
        defects.append(step(X[:, s], ca.vertcat(*u), durs[s]) - X[:, s + 1])
    ev_t = ca.vertcat(0.0, E, tf)
    order = ev_t[1:] - ev_t[:-1]
    g = [
        ca.vertcat(*defects),
        X[:, 0] - problem.initial(p0),
        problem.terminal(X[:, 0], X[:, -1], p0),
        order,
    ]
    ng_eq = nx * nS + nx + int(g[2].shape[0])
    w = ca.vertcat(E, tf, p0, ca.reshape(X, -1, 1), V)
    solver = ca.nlpsol("hybrid", "ipopt", {"x": w, "f": tf, "g": ca.vertcat(*g)}, _IPOPT)
    lbw = np.full(w.shape[0], -np.inf)
    ubw = np.full(w.shape[0], np.inf)
    lbw[: nE + 1] = 0.0
    for k, (lo, hi) in enumerate(problem.p0_bounds):
        lbw[nE + 1 + k], ubw[nE + 1 + k] = lo, hi
    lbw[-nV:], ubw[-nV:] = -problem.bounds[i], problem.bounds[i]
    w0 = _warm_point(problem, lay, warm, i, nV)
    lbg = np.concatenate([np.zeros(ng_eq), np.zeros(nE + 1)])
    ubg = np.concatenate([np.zeros(ng_eq), np.full(nE + 1, np.inf)])
    sol = solver(x0=w0, lbx=lbw, ubx=ubw, lbg=lbg, ubg=ubg)
    wopt = np.asarray(sol["x"]).ravel()
    lam = np.asarray(sol["lam_g"]).ravel()[: nx * nS].reshape(nS, nx)
    return {
        "success": bool(solver.stats()["success"]),
        "w": wopt,
        "layout": lay,
        "nE": nE,
        "nV": nV,
        "lam": lam,
        "problem": problem,
        "i": i,
    }


def _warm_point(problem: HybridProblem, lay: _Layout, warm: dict, i: int, nV: int) -> np.ndarray:
    """The initial NLP point: the warm events, the values (default: bang-bang averages)
    and the states simulated through the segments."""
    E0 = np.array([e[2] for e in lay.events])
    tf0 = float(warm["tf"])
    p00 = np.asarray(warm.get("p0", np.zeros(problem.k1)), float)
    ev_t = np.concatenate([[0.0], E0, [tf0]])
    vals = np.zeros(nV)
    avg = warm.get("u_values") or _bang_bang_average(warm, i, problem.bounds[i])
    x = np.asarray(ca.DM(problem.initial(ca.DM(p00)))).ravel()
    Xs = [x]
    for s, (k, q, pieces, signs) in enumerate(lay.segments):
        d = (ev_t[k + 1] - ev_t[k]) / pieces
        t0 = ev_t[k] + q * d
        u = [signs[j] * float(problem.bounds[j]) for j in range(problem.nu)]
        if lay.free[s] >= 0:
            vals[lay.free[s]] = avg(t0, t0 + d)
            u[i] = vals[lay.free[s]]
        x = np.asarray(_segment_function(problem, lay.substeps[s])(x, u, d)).ravel()
        Xs.append(x)
    X0 = np.array(Xs).T
    return np.concatenate([E0, [tf0], p00, X0.ravel(order="F"), vals])


def _bang_bang_average(warm: dict, i: int, bound: float) -> Callable:
    """t0, t1 -> the average over [t0, t1] of the warm bang-bang control u_i."""
    sw = np.asarray(warm["switches"][i], float)
    tf = float(warm["tf"])
    breaks = np.concatenate([[0.0], sw, [tf]])
    vals = warm["signs0"][i] * bound * (-1.0) ** np.arange(len(breaks) - 1)
    cum = np.concatenate([[0.0], np.cumsum(np.diff(breaks) * vals)])

    def average(t0: float, t1: float) -> float:
        c0, c1 = np.interp([t0, t1], breaks, cum)
        return float((c1 - c0) / (t1 - t0)) if t1 > t0 else float(vals[0])

    return average


def _unpack(level: dict) -> dict:
    """Events, tf, p0, states, values and the segment times of one solved level."""
    lay, w, nE, nV = level["layout"], level["w"], level["nE"], level["nV"]
    problem = level["problem"]
    nx, nS = problem.nx, len(lay.segments)
    E, tf = w[:nE], float(w[nE])
    p0 = w[nE + 1 : nE + 1 + problem.k1]
    off = nE + 1 + problem.k1
    X = w[off : off + nx * (nS + 1)].reshape(nS + 1, nx)
    V = w[-nV:] if nV else np.zeros(0)
    ev_t = np.concatenate([[0.0], E, [tf]])
    starts, durs = [], []
    for k, q, pieces, _ in lay.segments:
        d = (ev_t[k + 1] - ev_t[k]) / pieces
        starts.append(ev_t[k] + q * d)
        durs.append(d)
    return {
        "E": E,
        "tf": tf,
        "p0": p0,
        "X": X,
        "V": V,
        "starts": np.array(starts),
        "durs": np.array(durs),
    }


def _event_times(lay: _Layout, u: dict, nu: int) -> tuple[list, float, float]:
    """The solved event times: switches per control, the junctions a and b (b = tf where
    the arc reaches the end)."""
    switches = [[] for _ in range(nu)]
    a, b = math.nan, u["tf"]
    for (kind, j, _), t in zip(lay.events, u["E"], strict=True):
        if kind == "switch":
            switches[j].append(float(t))
        elif kind == "a":
            a = float(t)
        else:
            b = float(t)
    return switches, a, b


def _result(level: dict, levels: list, collapsed: bool = False) -> SingularResult:
    """A :class:`SingularResult` from the finest level solved."""
    lay, i, problem = level["layout"], level["i"], level["problem"]
    u = _unpack(level)
    inside = [s for s, f in enumerate(lay.free) if f >= 0]
    if not inside:  # cannot happen for a layout of _layout; kept for safety
        raise ValueError("no piece of the singular interval in the layout")
    t_grid = np.concatenate(
        [u["starts"][inside], [u["starts"][inside[-1]] + u["durs"][inside[-1]]]]
    )
    switches, a, b = _event_times(lay, u, problem.nu)
    signs0 = tuple(lay.segments[0][3])
    errs = [abs(levels[k][1] - levels[k - 1][1]) for k in range(1, len(levels))]
    order = math.log2(errs[-2] / errs[-1]) if len(errs) >= 2 and errs[-1] > 0 else math.nan
    return SingularResult(
        tf=u["tf"],
        control=i,
        a=a,
        b=b,
        t_grid=t_grid,
        u_grid=u["V"],
        switches=switches,
        signs0=signs0,
        p0=u["p0"],
        M=len(inside),
        bound=float(problem.bounds[i]),
        levels=list(levels),
        error=errs[-1] if errs else math.nan,
        order=order,
        success=level["success"],
        collapsed=collapsed,
        checks=arc_checks(level),
    )


def arc_checks(level: dict) -> dict:
    """The conditions on the singular arc from the NLP's discrete costates.

    The multipliers of the continuity constraints x_s+1 - Phi_s(x_s) = 0 are (up to one
    sign for all) the costates at the segment ends; the sign is the one for which the
    bang-bang arcs outside minimise H (u_i = -sign(H_ui) bound). Returned: ``H_u_max``
    (max |H_ui| on the arc over max |H_ui| outside), ``feedback_max`` (max |u - u_sing| on
    the unsaturated intervals, torque units), ``glc_min`` (min of the Kelley condition on
    the arc, scaled like H_u_max), ``saturated`` (fraction of the arc's values at a bound).
    """
    lay, i, problem = level["layout"], level["i"], level["problem"]
    u = _unpack(level)
    fn = singular_feedback(problem.rhs, problem.nx, problem.nu, i)
    lam = level["lam"]
    rows = []
    for s, seg in enumerate(lay.segments):
        uu = [seg[3][j] * float(problem.bounds[j]) for j in range(problem.nu)]
        if lay.free[s] >= 0:
            uu[i] = u["V"][lay.free[s]]
        out = fn(u["X"][s + 1], lam[s], uu)
        rows.append([float(v) for v in out] + [uu[i], lay.free[s] >= 0])
    R = np.array(rows, dtype=object)
    Hu = R[:, 0].astype(float)
    on = R[:, 6].astype(bool)
    off = ~on
    sign = 1.0
    if off.any():  # outside: u_i = -sign(H_ui) bound
        agree = np.sign(Hu[off]) == -np.sign(R[off, 5].astype(float))
        sign = 1.0 if agree.mean() >= 0.5 else -1.0
    scale = float(np.max(np.abs(Hu[off]))) if off.any() else 1.0
    bound = float(problem.bounds[i])
    vals = R[:, 5].astype(float)
    arc = on & (np.abs(vals) < bound * (1.0 - 1e-6))  # the unsaturated values: the arc
    if not arc.any():
        nan = math.nan
        return {"H_u_max": nan, "feedback_max": nan, "glc_min": nan, "saturated": 1.0}
    return {
        "H_u_max": float(np.max(np.abs(Hu[arc]))) / scale,
        "feedback_max": float(np.max(np.abs(vals[arc] - R[arc, 2].astype(float)))),
        "glc_min": float(np.min(sign * R[arc, 3].astype(float))) / scale,
        "saturated": float(1.0 - arc.sum() / on.sum()),
    }


def _refine_warm(level: dict) -> dict:
    """The warm start of the next level (2M values): this level's solution, each value
    used on both halves of its interval."""
    lay, i = level["layout"], level["i"]
    u = _unpack(level)
    switches, a, b = _event_times(lay, u, level["problem"].nu)
    inside = [s for s, f in enumerate(lay.free) if f >= 0]
    ends = u["starts"][inside] + u["durs"][inside]
    vals = u["V"]

    def values(t0: float, t1: float) -> float:
        k = int(np.clip(np.searchsorted(ends, 0.5 * (t0 + t1)), 0, len(vals) - 1))
        return float(vals[k])

    after = [seg[3][i] for seg, f in zip(lay.segments, lay.free, strict=True) if f < 0]
    past_b = [
        seg[3][i]
        for k, (seg, f) in enumerate(zip(lay.segments, lay.free, strict=True))
        if f < 0 and k > max(inside)
    ]
    return {
        "switches": switches,
        "signs0": tuple(lay.segments[0][3]),
        "tf": u["tf"],
        "p0": u["p0"],
        "a": a,
        "b": max(b, a),
        "u_values": values,
        "sign_after": past_b[0] if past_b else (after[-1] if after else None),
    }


def resolve_singular(
    problem: HybridProblem,
    warm: dict,
    i: int,
    tol: float = REFINE_TOL,
    m_start: int = M_START,
    m_max: int = M_MAX,
    h_max: float = H_MAX,
) -> SingularResult:
    """The direct fallback on a singular arc, refined until tf changes by < ``tol``.

    Parameters
    ----------
    problem : HybridProblem
    warm : dict
        The bang-bang solution to start from: ``switches`` (per control, time units),
        ``signs0``, ``tf``, ``p0`` (k1,), and the singular-arc candidate ``a``, ``b``.
    i : int
        The singular control.
    tol : float
        Stop when |tf_M - tf_M/2| < tol (time units).

    Returns
    -------
    SingularResult
    """
    levels: list = []
    M, w = m_start, dict(warm)
    while True:
        level = solve_hybrid(problem, w, i, M, h_max)
        tf = _unpack(level)["tf"]
        levels.append((M, tf))
        done = len(levels) >= 2 and abs(levels[-1][1] - levels[-2][1]) < tol
        w = _refine_warm(level)
        collapsed = w["b"] - w["a"] < COLLAPSED
        if done or collapsed or 2 * M > m_max or not level["success"]:
            return _result(level, levels, collapsed)
        M *= 2


def resolve_solution(sol, arc: tuple | None = None, **options) -> SingularResult | None:
    """:func:`resolve_singular` from a bang-bang :class:`~sto.Solution` of the arm and
    its singular-arc candidate (``arc`` = (control name, t_start, t_end); default: the
    longest of ``sol.certificate.singular_arcs``). None where there is none."""
    cand = arc_candidate(sol, arc)
    if cand is None:
        return None
    i, a, b = cand
    warm = {
        "switches": [list(map(float, s)) for s in sol.switches],
        "signs0": tuple(int(v) for v in sol.structure.signs0),
        "tf": float(sol.tf),
        "p0": np.array(sol.structure.split(sol.z)[1], float),
        "a": float(a),
        "b": float(min(b, sol.tf)),
    }
    return resolve_singular(arm_hybrid_problem(sol.problem), warm, i, **options)
