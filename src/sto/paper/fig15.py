"""Fig. 15 of Meier & Bryson (1990): the unstated case, identified and solved.

The paper prints two trajectories for Fig. 15 ("Comparison of time-optimal and
'conventional' trajectories") but not the case they solve (mu, control bounds, D or end
points)::

    optimal:       ts = 0.35, 1.70, 3.04   te = 1.69         tf = 3.40
    conventional:  ts = 1.73               te = 0.35, 2.44   tf = 3.45

The case used here, :data:`CASE`, was **identified by fitting these printed values**: mu = 1,
us_max = ue_max = 1, fixed end points with the arm stretched at the start,
(theta_s, theta_e) = (0, 0) -> (45 deg, -360 deg) for the optimum and -> (45 deg, 0 deg)
for the "conventional" trajectory (no net elbow turn). How it was found -- the scans of
given-distance branches and fixed end points, the runners-up and the certainty of the
fit -- is the exploration record ``docs/fig15-identification.md``; it is not regenerated.
:func:`identify_fig15` re-runs the final confirmation (the identified case and the
runners-up, by the global search of :mod:`sto.core.search`); the pipeline's REPORT shows
the resulting numbers. Because the case was chosen by its fit, the printed Fig. 15
numbers are consistent with the identification, not an independent reproduction.

A mismatch (:func:`mismatch`) is the maximum absolute difference of tf and of every
switch time, for the solution and its time-reversed image, whichever is smaller.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from sto.arm.guess import ArmGuess
from sto.arm.model import TwoLinkArm
from sto.arm.problems import FixedEndpoints, GivenDistance, problem_from_spec
from sto.core.search import global_search
from sto.core.solution import Solution
from sto.paper.published import FIG15_CASE, fig15_spec

__all__ = [
    "PRINTED_OPT",
    "PRINTED_CONV",
    "CASE",
    "identify_fig15",
    "mismatch",
    "elbow_travel",
    "fig15_problems",
]

PRINTED_OPT = {"tf": 3.40, "ts": (0.35, 1.70, 3.04), "te": (1.69,)}
PRINTED_CONV = {"tf": 3.45, "ts": (1.73,), "te": (0.35, 2.44)}

#: The identified case: arm parameters and joint-angle end points (degrees), kept in
#: :mod:`sto.paper.published` so that reading it imports no solver.
CASE = FIG15_CASE

FULL_TURN = 2.0 * math.pi
_SAMPLES = 801  # time samples for the elbow-travel check

# Warm starts (labelled: the printed rows and the scans of docs/fig15-identification.md;
# all are re-solved).
_GUESS_OPT = ArmGuess(ts=PRINTED_OPT["ts"], te=PRINTED_OPT["te"], tf=3.40, us0=1, ue0=-1)
_GUESS_CONV = ArmGuess(ts=PRINTED_CONV["ts"], te=PRINTED_CONV["te"], tf=3.45, us0=1, ue0=-1)
_RUNNERS = (
    {
        "name": "mu=1, us_max=0.5, given distance D=2.245 (spread branch)",
        "mu": 1.0,
        "us_max": 0.5,
        "D": 2.245,
        "opt": ArmGuess(
            ts=(0.3464, 1.6964, 3.0463), te=(1.6964,), tf=3.3927, theta_e0=-0.208, us0=-1, ue0=1
        ),
        "conv": ArmGuess(
            ts=(1.8845,), te=(0.6727, 2.5806), tf=3.769, theta_e0=2.631, us0=-1, ue0=1
        ),
    },
    {
        "name": "mu=1, us_max=0.5, fixed (0,0)->(71 deg, -360 / 0 deg)",
        "mu": 1.0,
        "us_max": 0.5,
        "thetaf_deg": 71.0,
        "opt": ArmGuess(ts=(0.3583, 1.6994, 3.0405), te=(1.6994,), tf=3.3988, us0=1, ue0=-1),
        "conv": ArmGuess(ts=(2.1958,), te=(0.5988, 3.3919), tf=4.3915, us0=1, ue0=-1),
    },
    {
        "name": "mu=1, us_max=1, given distance D=1.46 (spread branch)",
        "mu": 1.0,
        "us_max": 1.0,
        "D": 1.46,
        "opt": ArmGuess(
            ts=(0.3447, 1.6957, 3.0468), te=(1.6957,), tf=3.3914, theta_e0=-0.1636, us0=-1, ue0=1
        ),
        "conv": None,  # no conventional-structure minimum: the fastest non-winding one is used
    },
)


def fig15_problems(case: dict = CASE) -> tuple[FixedEndpoints, FixedEndpoints]:
    """The optimal (elbow winds once) and conventional (no net elbow turn) problems.

    Parameters
    ----------
    case : dict
        Arm parameters and end points in degrees, as :data:`CASE`.

    Returns
    -------
    tuple of FixedEndpoints
        ``(optimal, conventional)``: the same physical end poses, elbow end angle
        ``thetaf_opt_deg[1]`` and ``thetaf_conv_deg[1]``.
    """
    opt = problem_from_spec(fig15_spec("thetaf_opt_deg", case), where="fig15 case")
    conv = problem_from_spec(fig15_spec("thetaf_conv_deg", case), where="fig15 case")
    return opt, conv


def mismatch(tf: float, ts, te, printed: dict) -> dict:
    """Largest absolute difference between a solution and a printed row.

    The solution and its time-reversed image (switch times t -> tf - t) are compared, and
    the better one is kept.

    Parameters
    ----------
    tf : float
        Final time of the solution.
    ts, te : sequence of float
        Shoulder and elbow switch times.
    printed : dict
        ``{"tf": ..., "ts": (...), "te": (...)}``, e.g. :data:`PRINTED_OPT`.

    Returns
    -------
    dict
        ``max`` (max abs difference of tf and every switch time; |tf - printed tf| when
        the switch counts differ), ``tf`` (|tf - printed tf|), ``structure_matches``,
        ``image`` (``"identity"`` or ``"reversal"``) and ``worst`` (the entry of the
        largest difference).
    """
    images = (
        ("identity", list(ts), list(te)),
        ("reversal", sorted(tf - v for v in ts), sorted(tf - v for v in te)),
    )
    dtf = abs(tf - printed["tf"])
    same = len(ts) == len(printed["ts"]) and len(te) == len(printed["te"])
    if not same:
        return {"max": dtf, "tf": dtf, "structure_matches": False, "image": None, "worst": "tf"}
    best = None
    for name, a, b in images:
        diffs = {"tf": dtf}
        for key, ours, theirs in (("ts", a, printed["ts"]), ("te", b, printed["te"])):
            for j, (x, y) in enumerate(zip(ours, theirs, strict=True)):
                diffs[f"{key}{j + 1}"] = abs(x - y)
        worst = max(diffs, key=diffs.get)
        rec = {
            "max": diffs[worst],
            "tf": dtf,
            "structure_matches": True,
            "image": name,
            "worst": worst,
        }
        if best is None or rec["max"] < best["max"] - 1e-9:  # ties: identity
            best = rec
    return best


def elbow_travel(sol: Solution) -> float:
    """Largest elbow excursion max_t |theta_e(t) - theta_e(0)| of a solution, radians.

    Parameters
    ----------
    sol : Solution
        A two-link-arm solution.

    Returns
    -------
    float
        The excursion, sampled at 801 points of [0, tf]; >= 2 pi means a full elbow turn.
    """
    x = sol.trajectory(np.linspace(0.0, sol.tf, _SAMPLES))
    return float(np.max(np.abs(x[:, 2] - x[0, 2])))


def _record(sol: Solution, printed: dict | None = None, theta_e0: float | None = None) -> dict:
    th = sol.theta_e0 if sol.theta_e0 is not None else theta_e0
    rec = {
        "tf": sol.tf,
        "ts": sol.ts,
        "te": sol.te,
        "theta_e0": th,
        "us0": sol.us0,
        "ue0": sol.ue0,
        "status": sol.status,
        "elbow_travel_deg": math.degrees(elbow_travel(sol)),
    }
    if printed is not None:
        rec["mismatch"] = mismatch(sol.tf, sol.ts, sol.te, printed)
    return rec


def _runner(spec: dict, progress: bool) -> dict:
    """Re-solve one alternative candidate: both rows, and its optimum where cheap."""
    from sto.api import solve

    arm = TwoLinkArm(spec["mu"], spec["us_max"], 1.0)
    out = {"name": spec["name"], "mu": spec["mu"], "us_max": spec["us_max"], "ue_max": 1.0}
    if "D" in spec:
        problem = GivenDistance(arm, spec["D"])
        out["D"] = spec["D"]
        opt = solve(problem, spec["opt"], insert=False)
        out["opt"] = _record(opt, PRINTED_OPT)
        search = global_search(problem, progress=progress)
        out["global_optimum_tf"] = search.tf
        if spec["conv"] is not None:
            out["conv"] = _record(solve(problem, spec["conv"], insert=False), PRINTED_CONV)
            out["conv"]["restriction"] = (
                "local minimum of the same given-distance problem with the printed "
                "conventional structure, nearest the printed row"
            )
        else:
            fastest = min(search.local_minima, key=lambda m: m["tf"])
            sol = solve(problem, ArmGuess.from_record(fastest), insert=False)
            out["conv"] = _record(sol, PRINTED_CONV)
            out["conv"]["restriction"] = (
                "no minimum with the conventional structure; fastest minimum of the "
                "global search (it does not wind the elbow)"
            )
    else:
        sf = math.radians(spec["thetaf_deg"])
        out["thetaf_deg"] = (spec["thetaf_deg"], -360.0, spec["thetaf_deg"], 0.0)
        p_opt = FixedEndpoints(arm, (0.0, 0.0), (sf, -FULL_TURN))
        p_conv = FixedEndpoints(arm, (0.0, 0.0), (sf, 0.0))
        opt = solve(p_opt, spec["opt"])
        out["opt"] = _record(opt, PRINTED_OPT, theta_e0=0.0)
        out["global_optimum_tf"] = opt.tf  # certified; the scan's global search agrees
        out["conv"] = _record(solve(p_conv, spec["conv"]), PRINTED_CONV, theta_e0=0.0)
        out["conv"]["restriction"] = "fixed end point theta_e(tf) = theta_e(0) (no elbow turn)"
    out["mismatch"] = max(out["opt"]["mismatch"]["max"], out["conv"]["mismatch"]["max"])
    return out


def identify_fig15(progress: bool = False) -> dict:
    """Re-run the final confirmation of the Fig. 15 identification (about 8 s).

    Solves the identified case (:data:`CASE`: mu = 1, us_max = ue_max = 1, stretched start,
    (0, 0) -> (45 deg, -360 deg) and (45 deg, 0 deg)) for both trajectories -- by the global
    search of :mod:`sto.core.search` and warm-started from the printed switch times -- compares
    them with the printed rows, and re-solves the alternative candidates of the scan
    (``docs/fig15-identification.md``; warm starts, plus the global search of the
    given-distance ones).

    Parameters
    ----------
    progress : bool
        Report the steps (and the searches' progress) on stderr.

    Returns
    -------
    dict
        ``case``: the arm parameters, the end points (degrees) and the tip travel D;
        ``opt`` and ``conv``: tf, ts, te, theta_e0 (fixed, radians), us0, ue0, status,
        elbow_travel_deg, mismatch, and for ``conv`` the ``restriction`` imposed;
        ``conv_certified``: the certified minimum without elbow winding (global search);
        ``search``: the global-search optima of both end points; ``match``: max abs
        differences vs the printed rows (``opt``, ``conv``, ``max``, ``opt_without_te1``);
        ``runner_up``: the next best candidate with its mismatch; ``candidates``: every
        re-solved alternative, best first; ``certainty``: a short statement;
        ``seconds``: the run time.
    """
    t0 = time.perf_counter()

    def say(msg: str) -> None:
        if progress:
            sys.stderr.write(f"[fig15] {msg}\n")
            sys.stderr.flush()

    p_opt, p_conv = fig15_problems()
    out = _identified_case(p_opt, p_conv, progress, say)
    candidates = []
    for spec in _RUNNERS:
        say(f"alternative: {spec['name']}")
        candidates.append(_runner(spec, progress))
    candidates.sort(key=lambda c: c["mismatch"])
    out["runner_up"] = candidates[0]
    out["candidates"] = candidates
    out["certainty"] = _certainty(p_opt.arm, out["match"], candidates[0])
    out["seconds"] = time.perf_counter() - t0
    say(f"done in {out['seconds']:.1f} s")
    return out


def _identified_case(p_opt: FixedEndpoints, p_conv: FixedEndpoints, progress: bool, say) -> dict:
    """Both trajectories of :data:`CASE`: searched, warm-started from the printed switch
    times, and compared with the printed rows."""
    from sto.api import solve

    say(f"optimal problem {p_opt!r}")
    search_opt = global_search(p_opt, progress=progress)
    opt = solve(p_opt, _GUESS_OPT)
    say(f"optimal: tf = {opt.tf:.4f} ({opt.status}); search: {search_opt.tf:.4f}")
    say(f"conventional problem {p_conv!r}")
    search_conv = global_search(p_conv, progress=progress)
    conv = solve(p_conv, _GUESS_CONV, insert=False)
    say(f"conventional: tf = {conv.tf:.4f} ({conv.status}); search: {search_conv.tf:.4f}")

    opt_rec = _record(opt, PRINTED_OPT, theta_e0=p_opt.theta0[1])
    opt_rec["restriction"] = "none: fixed end point theta_e(tf) = theta_e(0) - 360 deg"
    conv_rec = _record(conv, PRINTED_CONV, theta_e0=p_conv.theta0[1])
    conv_rec["restriction"] = (
        "fixed end point theta_e(tf) = theta_e(0) (no net elbow rotation, the same physical "
        "pose as the optimum); printed structure (1 shoulder, 2 elbow switches) held fixed "
        "(no switch insertion); max |theta_e(t) - theta_e(0)| < 360 deg checked"
    )
    conv_cert = _record(search_conv, PRINTED_CONV, theta_e0=p_conv.theta0[1])
    conv_cert["note"] = (
        "the fastest certified minimum without elbow winding: the printed structure plus a "
        "short shoulder pulse before tf (Eq. 21); same tf to 0.002"
    )
    # te1 left out: its residual is structural (te1 = ts2 = tf/2 by symmetry)
    m_opt_wo = max(
        abs(opt.tf - PRINTED_OPT["tf"]),
        *(abs(a - b) for a, b in zip(opt.ts, PRINTED_OPT["ts"], strict=True)),
    )
    match = {
        "opt": opt_rec["mismatch"]["max"],
        "conv": conv_rec["mismatch"]["max"],
        "max": max(opt_rec["mismatch"]["max"], conv_rec["mismatch"]["max"]),
        "opt_without_te1": m_opt_wo,
        "conv_certified_tf": abs(search_conv.tf - PRINTED_CONV["tf"]),
    }
    case = dict(CASE)
    case["D"] = p_opt.D
    case["note"] = (
        "same physical end poses: the optimum turns the elbow once (-360 deg), the "
        "conventional trajectory does not"
    )
    return {
        "case": case,
        "opt": opt_rec,
        "conv": conv_rec,
        "conv_certified": conv_cert,
        "search": {
            "opt_tf": search_opt.tf,
            "opt_status": search_opt.status,
            "conv_tf": search_conv.tf,
            "conv_status": search_conv.status,
        },
        "match": match,
    }


def _certainty(arm: TwoLinkArm, match: dict, runner: dict) -> str:
    """The certainty statement: the numbers computed here, and the scan's findings (the
    exploration record ``docs/fig15-identification.md``), labelled as such."""
    return (
        f"High for mu = {arm.mu:g}, us_max = ue_max = {arm.us_max:g} and the maneuver type "
        "(stretched start, fixed end points, shoulder 0 -> ~45 deg, elbow -360 vs 0 deg): "
        f"both printed rows are reproduced to {match['max']:.3f}, while the runner-up "
        f"({runner['name']}) misses by {runner['mismatch']:.2f}. From the exploration "
        "record (not recomputed here): mu = 2 misses tf by >= 0.15, and symmetric starts "
        "with the elbow at 0-10 deg (shoulder end ~45 + 0.8 e0 deg) fit both rows to ~0.011, "
        "so (0, 45 deg) is the round-number best fit, not a unique one."
    )
