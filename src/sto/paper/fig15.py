"""Fig. 15 of Meier & Bryson (1990): identifying the unstated case.

The paper prints two trajectories for Fig. 15 ("Comparison of time-optimal and
'conventional' trajectories") but not the case they solve (mu, control bounds, D or end
points)::

    optimal:       ts = 0.35, 1.70, 3.04   te = 1.69         tf = 3.40
    conventional:  ts = 1.73               te = 0.35, 2.44   tf = 3.45

and the Summary says "Figure 15 illustrates that it may be desirable to build a robot with
joints that have more than 360-deg relative rotation". :func:`identify_fig15` re-runs
(in about 8 s) the final confirmation of the identification below.

Result
------
**mu = 1, us_max = ue_max = 1, fixed end points, arm stretched at the start:
(theta_s, theta_e) = (0, 0) -> (45 deg, -360 deg) for the optimum and
(0, 0) -> (45 deg, 0 deg) for the "conventional" trajectory** -- the same physical end
pose (the tip travels D = 4 sin 22.5 deg = 1.531 link lengths), reached once with one full
elbow turn and once without. This is the situation of Fig. 3 (stretched start, elbow
-360 deg or 0 deg at the end; Eqs 35-36) with theta_s(tf) = 45 deg instead of 135 deg.

Comparison (sto: :func:`identify_fig15`)::

    trajectory             tf      ts                      te              max abs diff
    optimal, printed       3.40    0.35, 1.70, 3.04        1.69
    optimal, sto           3.3961  0.3524, 1.6981, 3.0437  1.6981          0.0081 (te1)
    conventional, printed  3.45    1.73                    0.35, 2.44
    conventional, sto      3.4533  1.7266                  0.3500, 2.4431  0.0034 (ts1)

The optimum is certified (Pontryagin's conditions, :mod:`sto.core.pontryagin`) and is the
fastest minimum the global search finds for the -360 deg end point; it beats every other
way to reach the same pose that was checked: elbow 0 deg (3.4513), elbow +360 deg
(4.1223), shoulder the long way round to -315 deg (elbow +360 deg: 4.0049; no certified
minimum found for elbow 0 or -360 deg). The largest residual, te1, is structural: the
certified solution is symmetric about tf/2, so t_e1 = t_s2 = tf/2 = 1.698, while the paper
prints t_s2 = 1.70 and t_e1 = 1.69 -- two values that no symmetric solution can both round
to (the same kind of 0.01-0.02 offset of a middle switch that
tests/unit/test_paper_cases.py documents for Figs 9 and 14). Without te1 the optimal row
matches to 0.0039.

**The conventional restriction.** "Conventional" is taken to mean that the elbow does not
turn through 360 deg: the end point is theta_e(tf) = theta_e(0) = 0 (no net elbow
rotation; max |theta_e(t) - theta_e(0)| = 102 deg), with the printed switch structure
(one shoulder switch, two elbow switches) held fixed, i.e. solved without switch
insertion. That stationary point reproduces the printed row to 0.0034, but it violates
Eq. (21) near the end: the certified local minimum of the same problem (the fastest the
global search finds without elbow winding) adds a 0.04-long shoulder pulse before tf
(ts = 1.6856, 3.4113; te = 0.3595, 2.4824; tf = 3.4513). Its tf also rounds to 3.45, but
its switch times differ from the printed ones by 0.04, so the printed row is the
three-switch stationary point (the paper's STO run without the end pulse).

Identification procedure
------------------------
1. Given distance, (mu, us_max) in {1, 2} x {1, 0.5}, ue_max = 1: the symmetric "spread"
   branch (three shoulder switches symmetric about tf/2, the middle one with the single
   elbow switch: the printed optimal structure, Fig. 8 type) followed by continuation in D
   (step 0.05 over the whole range where it exists, then 0.005 near the best point);
   each point compared with the printed optimal row. At the best D: the global search of
   :mod:`sto.core.search` (is the branch optimal?) and the minima without elbow winding
   (compared with the printed conventional row).
2. Fixed end points, stretched start (0, 0) -> (theta_sf, -360 deg) and (theta_sf, 0 deg),
   theta_sf = 15 to 180 deg in steps of 15 deg, every (mu, us_max): global search of both,
   compared with the optimal and the conventional row; then continuation in theta_sf
   (step 0.5 deg, 0.25 deg) near the best point.
3. The best case's neighbourhood of symmetric end points (0, e0) -> (theta_sf,
   -e0 - 360 deg) / (theta_sf, -e0) (symmetric ends give controls symmetric about tf/2,
   as printed), e0 = -30 to 30 deg, theta_sf fitted.

A mismatch is the maximum absolute difference of tf and of every switch time, for the
solution and its time-reversed image (t -> tf - t; an exact symmetry of the given-distance
problem, and of these symmetric fixed-end-point problems together with the mirror image),
whichever is smaller. Where the switch structure differs from the printed one, the table
gives |tf - printed tf| and marks it with ``*``.

Scan 1: given distance, spread branch (insert=False: the printed structure kept)::

    mu us   D range     tf on branch    best D   tf     opt mm  global opt  conv mm
    1  1    1.00-3.95   3.509-2.914     1.46     3.391  0.0086  2.21        1.24* (a)
    1  0.5  2.20-3.70   3.409-3.106     2.245    3.393  0.0073  2.98        0.32  (b)
    2  1    3.45-3.95   3.648-3.551     3.45     3.648  0.45    --          --
    2  0.5  2.70-3.95   4.068-3.788     3.35     3.875  0.48    --          --

    (a) no minimum with the conventional structure found (starts: the printed row, both
        images, theta_e0 = -1.5 to 1.5, every sign pattern); the fastest minima (one
        switch each, tf 2.21; two shoulder switches, 2.22) do not wind the elbow.
    (b) below D = 2.27 the branch violates Eq. (21) (it needs an elbow pulse in the
        middle); the conventional-structure minimum found nearest the printed row has
        tf = 3.769 (theta_e0 = 2.63).
    mu = 2: the branch is lost below D = 3.45 (us_max = 1); us_max = 0.5 was reached by
    continuation in us_max at D = 3.0. Optimality was not checked (tf is far off).

Along every branch tf falls as D grows (up to D ~ 3.9); mu = 2 never comes below 3.55
(|dtf| >= 0.15). For mu = 1 the branch meets tf = 3.40 at D ~ 1.46 (us_max = 1) and
D ~ 2.245 (us_max = 0.5), but there it is a slow local minimum (the optimum is 35% / 12% faster),
so it cannot be the "time-optimal" trajectory of Fig. 15, and no conventional trajectory
of the same problem has tf near 3.45.

Scan 2: fixed end points (0, 0) -> (theta_sf, -360 deg) ["wind"] and (theta_sf, 0) ["no
wind"], global optimum of each, tf and mismatch with the optimal / conventional row::

    theta_sf   mu=1, us_max=1                     mu=1, us_max=0.5
    deg        wind            no wind            wind            no wind
     15        3.642  0.340    2.379  1.071       3.997  0.597*   3.025  0.425
     30        3.516  0.173    3.061  0.389       3.813  0.413*   3.716  0.485
     45        3.396  0.008    3.451  0.001*      3.658  0.258*   4.077  0.757
     60        3.284  0.167    3.670  0.220*      3.505  0.105*   4.289  0.897
     75        3.185  0.335    3.792  0.342*      3.364  0.074    4.422  0.972
     90        3.102  0.500    3.864  0.414*      3.256  0.347    4.515  1.065
    105        3.036  0.661    3.913  0.463*      3.184  0.616    4.593  1.143
    120        2.989  0.817    3.955  0.505*      3.145  0.890    4.672  1.222
    135        2.959  0.968    4.000  0.550*      3.134  1.209    4.760  1.310
    150        2.946  1.119    4.051  0.601*      3.297  0.103*   4.859  1.409
    165        2.947  1.279    4.110  0.660*      3.563  0.163*   4.966  1.516
    180        2.966  0.434*   4.175  0.725*      3.808  0.408*   5.080  1.630

    theta_sf   mu=2, us_max=1                     mu=2, us_max=0.5
    deg        wind            no wind            wind            no wind
     15        4.384  0.989    2.951  0.499       4.899  1.499*   3.726  0.517
     30        4.267  0.867    3.778  0.328       4.704  1.304*   4.553  1.187
     45        4.153  0.753    4.222  0.772*      4.538  1.138*   4.974  1.524
     60        4.045  0.645    4.447  0.997*      4.375  0.975*   5.206  1.756
     75        3.946  0.546    4.557  1.107*      4.220  0.820    5.332  1.882*
     90        3.857  0.457    4.603  1.153*      4.091  0.691    5.397  1.947*
    105        3.782  0.382    4.616  1.166*      3.992  0.592    5.436  1.986*
    120        3.720  0.439    4.620  1.170*      3.921  0.530    5.467  2.017
    135        3.672  0.538    4.629  1.179*      3.875  0.738    5.506  2.056
    150        3.639  0.645    4.650  1.200*      3.852  0.973    5.558  2.108
    165        3.620  0.761    4.683  1.233*      3.847  1.262    5.625  2.175
    180        3.613  0.884    4.728  1.278*      3.954  0.554*   5.703  2.253

(mu = 1, us = 1, theta_sf = 135: 2.959 and 4.000 are Figs 3b and 3a, printed 2.95 and
3.99. The global search's no-wind minimum at 45 deg is the certified four-switch one,
3.4513; with the printed structure it is 3.4533, mismatch 0.0034.) For mu = 1, us = 1
winding the elbow becomes the faster way from theta_sf ~ 43 deg on: Fig. 15 sits just
past this cross-over, which is why the optimum saves only 1.6%.

Fine scans (continuation, printed structures held fixed)::

    mu=1 us=1, theta_sf  44.0   44.5   45.0   45.5   46.0     (0.5 deg steps, 40-50)
      opt mm             0.015  0.010  0.008  0.008  0.012
      conv mm            0.017  0.009  0.003  0.013  0.023
    mu=1 us=0.5, theta_sf = 71 deg: opt tf 3.3988, mm 0.0094 (best of 65-75 deg);
      conv (71, 0): tf 4.3915 (one shoulder, two elbow switches), mm 0.95

    start elbow e0 (deg)    -2.5    0      2.5    5      7.5    10     (theta_sf fitted)
      theta_sf (deg)        43.25   45.0   46.75  48.5   50.75  53.25
      max(opt, conv) mm     0.012   0.008  0.008  0.011  0.011  0.011
    and >= 0.024 for e0 >= 15 deg or e0 <= -10 deg (1 deg grid in theta_sf).

Reasoning and certainty
-----------------------
The optimal row alone does not discriminate: its symmetric 3+1 structure at tf = 3.40 is
met to ~0.008 by four candidates (the mu = 1 given-distance branches at D = 1.46 and
2.245, the fixed end points at 45 deg for us_max = 1 and at 71 deg for us_max = 0.5), the
limit being the printed te1 = 1.69 != tf/2. The conventional row and optimality decide:

- mu = 1, us = 1, (0, 0) -> (45 deg, -360 / 0 deg): both rows to <= 0.0081, the optimum is
  the global one and the conventional trajectory does not wind the elbow -- the claim of
  the Summary;
- runner-up, mu = 1, us_max = 0.5, given distance D = 2.245: optimal row 0.0073, but that
  trajectory is not optimal (2.98 is) nor extremal (Eq. 21 fails), and the conventional
  row is missed by 0.32;
- mu = 1, us_max = 0.5, fixed (0, 0) -> (71 deg, ...): conventional row missed by 0.95;
- mu = 1, us_max = 1, given distance D = 1.46: no conventional trajectory (>= 1.24);
- mu = 2: the optimal tf is missed by >= 0.15.

So (mu, us_max, ue_max) = (1, 1, 1) and the kind of maneuver (stretched start, fixed end
points, elbow -360 vs 0 deg, theta_sf ~ 45 deg) are identified with high confidence. The
end angles are pinned less sharply: symmetric starts with e0 within about 0-10 deg (and
theta_sf ~ 45 + 0.8 e0) fit both rows to ~0.011, within the paper's two decimals and its
own convergence, so (0, 45 deg) is the natural round-number reading (the stretched start
of Fig. 3), not a unique fit. Outside that scan (other starts, ue_max != 1, other mu) the
identification rests on these numbers' fit, not on a proof.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from sto.arm.model import TwoLinkArm
from sto.arm.problems import FixedEndpoints, GivenDistance
from sto.core.search import global_search
from sto.core.solution import Guess, Solution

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

#: The identified case: arm parameters and joint-angle end points (degrees).
CASE = {
    "mu": 1.0,
    "us_max": 1.0,
    "ue_max": 1.0,
    "problem": "fixed_endpoints",
    "theta0_deg": (0.0, 0.0),
    "thetaf_opt_deg": (45.0, -360.0),
    "thetaf_conv_deg": (45.0, 0.0),
}

FULL_TURN = 2.0 * math.pi
_SAMPLES = 801  # time samples for the elbow-travel check

# Warm starts (from the scans of the module docstring; all are re-solved).
_GUESS_OPT = Guess(ts=PRINTED_OPT["ts"], te=PRINTED_OPT["te"], tf=3.40, us0=1, ue0=-1)
_GUESS_CONV = Guess(ts=PRINTED_CONV["ts"], te=PRINTED_CONV["te"], tf=3.45, us0=1, ue0=-1)
_RUNNERS = (
    {
        "name": "mu=1, us_max=0.5, given distance D=2.245 (spread branch)",
        "mu": 1.0,
        "us_max": 0.5,
        "D": 2.245,
        "opt": Guess(
            ts=(0.3464, 1.6964, 3.0463), te=(1.6964,), tf=3.3927, theta_e0=-0.208, us0=-1, ue0=1
        ),
        "conv": Guess(ts=(1.8845,), te=(0.6727, 2.5806), tf=3.769, theta_e0=2.631, us0=-1, ue0=1),
    },
    {
        "name": "mu=1, us_max=0.5, fixed (0,0)->(71 deg, -360 / 0 deg)",
        "mu": 1.0,
        "us_max": 0.5,
        "thetaf_deg": 71.0,
        "opt": Guess(ts=(0.3583, 1.6994, 3.0405), te=(1.6994,), tf=3.3988, us0=1, ue0=-1),
        "conv": Guess(ts=(2.1958,), te=(0.5988, 3.3919), tf=4.3915, us0=1, ue0=-1),
    },
    {
        "name": "mu=1, us_max=1, given distance D=1.46 (spread branch)",
        "mu": 1.0,
        "us_max": 1.0,
        "D": 1.46,
        "opt": Guess(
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
    arm = TwoLinkArm(case["mu"], case["us_max"], case["ue_max"])
    th0 = tuple(math.radians(v) for v in case["theta0_deg"])
    opt = FixedEndpoints(arm, th0, tuple(math.radians(v) for v in case["thetaf_opt_deg"]))
    conv = FixedEndpoints(arm, th0, tuple(math.radians(v) for v in case["thetaf_conv_deg"]))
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
            sol = solve(problem, Guess.from_record(fastest), insert=False)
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
    them with the printed rows, and re-solves the alternative candidates of the scan in
    the module docstring (warm starts, plus the global search of the given-distance ones).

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
    from sto.api import solve

    t0 = time.perf_counter()

    def say(msg: str) -> None:
        if progress:
            sys.stderr.write(f"[fig15] {msg}\n")
            sys.stderr.flush()

    p_opt, p_conv = fig15_problems()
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

    candidates = []
    for spec in _RUNNERS:
        say(f"alternative: {spec['name']}")
        candidates.append(_runner(spec, progress))
    candidates.sort(key=lambda c: c["mismatch"])
    runner = candidates[0]

    arm = p_opt.arm
    case = dict(CASE)
    case["D"] = p_opt.D
    case["note"] = (
        "same physical end poses: the optimum turns the elbow once (-360 deg), the "
        "conventional trajectory does not"
    )
    certainty = (
        f"High for mu = {arm.mu:g}, us_max = ue_max = {arm.us_max:g} and the maneuver type "
        "(stretched start, fixed end points, shoulder 0 -> ~45 deg, elbow -360 vs 0 deg): "
        f"both printed rows are reproduced to {match['max']:.3f}, while the runner-up "
        f"({runner['name']}) misses by {runner['mismatch']:.2f} and mu = 2 misses tf by "
        ">= 0.15; the exact end angles are less certain: symmetric starts with the elbow "
        "at 0-10 deg (shoulder end ~45 + 0.8 e0 deg) fit both rows to ~0.011, so "
        "(0, 45 deg) is the round-number best fit, not a unique one."
    )
    out = {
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
        "runner_up": runner,
        "candidates": candidates,
        "certainty": certainty,
    }
    out["seconds"] = time.perf_counter() - t0
    say(f"done in {out['seconds']:.1f} s")
    return out
