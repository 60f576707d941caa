"""The reproduction report: every printed number beside the reproduced one.

:func:`report_markdown` turns the cases and sweeps tables (:mod:`sto.io.tables`) into a
Markdown report: the printed values of every figure against the reproduced ones with their
differences, the qualitative claims of Figs 4, 10 and 13 checked on the sweeps, the errata
of the printed text, and what is not reproduced and why, with the certificate values; with
the cross-check table (:mod:`sto.paper.crosscheck`) also every case against direct collocation,
each discrepancy explained from the data or said to be unexplained. DataFrames in, text
out; the one computation is the sqrt(2) identity of time scaling (:func:`sqrt2_ratios`,
two warm solves per case), so that no verdict is written by hand.

Printed numbers are judged at two precisions (:data:`ROUNDS_TOL`, :data:`LAST_DIGIT_TOL`);
fixed inputs are not counted, and Fig. 15, whose case was identified by fitting its printed
values (:func:`identified_figures`), has its own section outside the reproduced total.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from sto.core.status import RESIDUAL_FLOOR, residual_text

__all__ = [
    "report_markdown",
    "compare_case",
    "check_claims",
    "crosscheck_section",
    "no_guess_section",
    "singular_section",
    "sweep_link_section",
    "explain_crosscheck",
    "sqrt2_ratios",
    "identified_figures",
    "ROUNDS_TOL",
    "LAST_DIGIT_TOL",
    "ERRATA",
    "CLAIMED_REGIMES",
]

#: Known errata of the printed text (shared/paper/README.md, "Known errata")
ERRATA = (
    (
        "mu",
        "The text says mu = m/M; Eqs (1)-(2) are a Lagrangian derivation only with mu = M/m "
        "(tip mass over link mass): their denominator 7/36 + 2/3 mu + (mu + 1/2)^2 "
        "sin^2(theta_e) is the determinant of the mass matrix [[4/3 + mu, (1/2 + mu) cos], "
        "[(1/2 + mu) cos, 1/3 + mu]]. This also fits 'larger tip mass (mu = 2)' and "
        "'20% slower'.",
        "`sto.arm.model` (module docstring; `mass_matrix`)",
    ),
    (
        "Eq. (5)",
        "Printed with cos(theta_e(tf)) and sin(theta_e(tf)); the geometric distance and the "
        "worked example D/L = 3.6955 (theta_s(tf) = 135 deg, theta_e(tf) = 0) need the "
        "absolute angle of the outer link, theta_s(tf) + theta_e(tf).",
        "`sto.arm.geometry.tip_offset` (used by `distance` and "
        "`sto.arm.problems.GivenDistance.terminal`)",
    ),
    (
        "Eq. (33)",
        "The printed end points (0, 0) and (-0.707, 0.707) do not give D/L = 3.6955; the "
        "joint angles of Eq. (35) do (tip from (2, 0) to (-1.414, 1.414) link lengths).",
        "the config: cases fig03a and fig03b are posed by the joint angles of Eqs (35)-(36)",
    ),
)

#: The four regimes of Fig. 4 as the text states them (mu = 1, us = ue = 1): (lo, hi) D/L
CLAIMED_REGIMES = (
    ("one_switch", 0.0, 1.4, "elbow near tf/3, shoulder near tf/2"),
    ("two_shoulder", 1.5, 2.0, "elbow as before, two shoulder switches"),
    ("singular", 2.1, 2.6, "singular shoulder arcs, ~1% tf spread"),
    ("symmetric", 2.7, 4.0, "controls symmetric about tf/2, tf decreasing with D"),
)
MU2_RATIO = 1.20  # "about 20% higher" (Fig. 10)
US05_RATIO = 1.05  # "only about 5% higher ... up to D = 3.8" (Fig. 13)
RATIO_SLACK = 0.05  # a ratio within this of the text's counts as consistent
FIG3_SAVING = 0.26  # "26%": 1 - 2.95 / 3.99 (Fig. 3)
FIG3_SAVING_SLACK = 0.02
SQRT2_TOL = 1e-6  # tf is exact to ~1e-9 (RK4 grid); the identity is exact
ROUNDS_TOL = 0.005  # half a unit of the second printed decimal: rounds to the printed value
LAST_DIGIT_TOL = 0.01  # one unit of the second printed decimal
_EPS = 1e-12  # printed decimals are not exact binary numbers
D_KEY_DECIMALS = 6

SATURATED = 1.0 - 1e-3  # |u| / bound above this: a bang-bang interval of the collocation
SINGULAR_RUN = 3  # this many consecutive unsaturated intervals: an intermediate-control arc

_CERT_COLUMNS = (
    "terminal_residual",
    "switching_violation",
    "hamiltonian_spread",
    "hamiltonian_max_abs",
)


def _present(v) -> bool:
    if v is None:
        return False
    try:
        return not bool(pd.isna(v))
    except (TypeError, ValueError):
        return True


def _num(v, fmt: str = ".4f") -> str:
    return format(float(v), fmt) if _present(v) else "-"


def _signed(v: float) -> str:
    """A signed difference at the precision it carries (rounding-level: a bound)."""
    return residual_text(v) if abs(v) < RESIDUAL_FLOOR else f"{v:+.1e}"


def _sci(v) -> str:
    """A residual or an error, at the precision it carries (:func:`residual_text`)."""
    return residual_text(float(v)) if _present(v) else "-"


def _figure_key(fig: str) -> tuple:
    digits = "".join(ch for ch in fig if ch.isdigit())
    return (int(digits) if digits else 999, fig[len(digits) :])


def _cell(v) -> str:
    return str(v).replace("|", "\\|").replace("\n", " ")


def _table(header: Sequence[str], rows: Sequence[Sequence]) -> str:
    """A Markdown table; '|' inside a cell is escaped."""
    out = ["| " + " | ".join(_cell(h) for h in header) + " |"]
    out.append("|" + "|".join("---" for _ in header) + "|")
    out += ["| " + " | ".join(_cell(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


# -- printed values ----------------------------------------------------------------------------
def compare_case(row: Mapping, tolerance: float | None = None) -> list[dict]:
    """Printed against reproduced values of one case row.

    Parameters
    ----------
    row : mapping
        One row of the cases table (:data:`sto.io.tables.CASES_SCHEMA`).
    tolerance : float, optional
        Ignored; kept for callers of the old single-column form. The two precision
        columns are fixed by the printed digits (:data:`ROUNDS_TOL`, :data:`LAST_DIGIT_TOL`).

    Returns
    -------
    list of dict
        One dict per quantity (``tf``, ``theta_e0``, ``ts[j]``, ``te[j]``) with ``printed``,
        ``reproduced``, ``difference`` (reproduced - printed), ``rounds`` (|difference| <=
        0.005: the reproduced value rounds to the printed one), ``last_digit`` (|difference|
        <= 0.01: within one unit of the last printed digit; both None where nothing is
        compared), ``counted`` (False for fixed inputs and values not printed) and ``note``.
        Where the printed and reproduced switch counts differ there is one ``n_ts`` /
        ``n_te`` row (counted, never reproduced) instead of per-switch rows. Fixed end
        points (Figs 3a, 3b) make theta_e0 an input of the problem, not a result: its row is
        shown and not counted.
    """
    out: list[dict] = []

    def add(q, printed, reproduced, counted=True, note=""):
        diff = rounds = last = None
        if counted and _present(printed) and _present(reproduced):
            diff = float(reproduced) - float(printed)
            rounds = abs(diff) <= ROUNDS_TOL + _EPS
            last = abs(diff) <= LAST_DIGIT_TOL + _EPS
        out.append(
            {
                "quantity": q,
                "printed": printed,
                "reproduced": reproduced,
                "difference": diff,
                "rounds": rounds,
                "last_digit": last,
                "counted": bool(counted and diff is not None),
                "note": note,
            }
        )

    add("tf", row.get("tf_printed"), row.get("tf"), note=_selection_note(row))
    if _present(row.get("the0_printed")):
        if row.get("problem") == "fixed_endpoints":  # Eqs (35)-(36): given, not solved for
            the0 = math.radians(float(row["the0_deg"])) if _present(row.get("the0_deg")) else None
            add("theta_e0 (rad)", row.get("the0_printed"), the0, False, "fixed input")
        else:
            add("theta_e0 (rad)", row.get("the0_printed"), row.get("theta_e0"))
    for key in ("ts", "te"):
        _compare_switches(add, out, key, row.get(f"{key}_printed"), row.get(key))
    return out


def _compare_switches(add, out: list, key: str, printed, reproduced) -> None:
    repro = [float(v) for v in reproduced]
    if not _present(printed):
        add(key, None, repro, False, "not printed")
        return
    printed = [float(v) for v in printed]
    if len(printed) != len(repro):
        out.append(
            {
                "quantity": f"n_{key}",
                "printed": len(printed),
                "reproduced": len(repro),
                "difference": len(repro) - len(printed),
                "rounds": False,
                "last_digit": False,
                "counted": True,
                "note": "switch counts differ",
            }
        )
        return
    for j, (p, r) in enumerate(zip(printed, repro, strict=True)):
        add(f"{key}[{j + 1}]", p, r)


def _selection_note(row: Mapping) -> str:
    """How the record was chosen among the minima found, where it is not the best one."""
    from sto.paper.catalog import BEST_FOUND

    chosen = row.get("chosen")
    if _present(chosen) and str(chosen) not in ("global optimum", BEST_FOUND):
        return f"selection: {chosen}"
    return ""


def _fmt_value(v) -> str:
    if isinstance(v, list | tuple | np.ndarray):
        return "[" + ", ".join(f"{float(x):.3f}" for x in v) + "]" if len(v) else "[]"
    if isinstance(v, int | np.integer):
        return str(int(v))
    return _num(v, ".4f") if _present(v) else "not printed"


def _verdict(ok) -> str:
    return "-" if ok is None else ("yes" if ok else "**no**")


def identified_figures() -> frozenset[str]:
    """Figures whose case the paper does not state (Fig. 15): identified by fitting their
    printed values (:mod:`sto.paper.fig15`), so those values cannot count as reproduced.

    Returns
    -------
    frozenset of str
        Figure labels of the packaged printed table with problem ``unstated``.
    """
    from sto.paper.published import published_cases

    return frozenset(c.figure for c in published_cases() if c.problem == "unstated")


# -- claims on the sweeps ----------------------------------------------------------------------
def _set(sweeps: pd.DataFrame, mu: float, us: float, ue: float = 1.0) -> pd.DataFrame:
    if sweeps.empty:
        return sweeps
    sel = sweeps[
        np.isclose(sweeps["mu"].astype(float), mu)
        & np.isclose(sweeps["us_max"].astype(float), us)
        & np.isclose(sweeps["ue_max"].astype(float), ue)
    ]
    return sel.sort_values("D")


def _ranges(D: Sequence[float], step: float) -> str:
    """Contiguous runs of sorted D values, e.g. '0.1-1.4, 2.0'."""
    D = sorted(float(d) for d in D)
    if not D:
        return "none"
    runs, start, prev = [], D[0], D[0]
    for d in D[1:]:
        if d - prev > 1.5 * step:
            runs.append((start, prev))
            start = d
        prev = d
    runs.append((start, prev))
    return ", ".join(f"{a:.1f}" if a == b else f"{a:.1f}-{b:.1f}" for a, b in runs)


def _ratio(a: pd.DataFrame, b: pd.DataFrame) -> pd.DataFrame:
    ka = a.assign(key=a["D"].round(D_KEY_DECIMALS))[["key", "D", "tf"]]
    kb = b.assign(key=b["D"].round(D_KEY_DECIMALS))[["key", "tf"]]
    m = ka.merge(kb, on="key", suffixes=("_a", "_b"))
    return m.assign(ratio=m["tf_b"] / m["tf_a"]).sort_values("D")


def _tf_at(s: pd.DataFrame, D: float):
    sel = s[np.isclose(s["D"].astype(float), D)]
    return float(sel["tf"].iloc[0]) if len(sel) else None


def _claim(claim: str, text: str, reproduced: str, verdict) -> dict:
    """One claim; ``verdict`` True/False -> consistent/inconsistent, a str is kept."""
    if isinstance(verdict, bool | np.bool_):
        verdict = "consistent" if verdict else "**inconsistent**"
    return {"claim": claim, "text": text, "reproduced": reproduced, "verdict": verdict}


def _regime_claims(s1: pd.DataFrame) -> list[dict]:
    step = float(np.min(np.diff(s1["D"]))) if len(s1) > 1 else 0.1
    out = []
    for reg, lo, hi, text in CLAIMED_REGIMES:
        inside = s1[(s1["D"] >= lo - 1e-9) & (s1["D"] <= hi + 1e-9)]
        found = s1[s1["regime"] == reg]["D"]
        claim = f"Fig. 4 regime '{reg}' for D/L {lo:.1f}-{hi:.1f}"
        if inside.empty:
            out.append(
                _claim(
                    claim,
                    text,
                    f"found at D/L {_ranges(found, step)}; -",
                    "not computed (no sweep point in this range)",
                )
            )
            continue
        k = int((inside["regime"] == reg).sum())
        agree = f"{k} of {len(inside)} points in range"
        out.append(
            _claim(claim, text, f"found at D/L {_ranges(found, step)}; {agree}", k == len(inside))
        )
    return out


def _symmetric_decrease_claim(s1: pd.DataFrame) -> dict:
    claim, text = (
        "Fig. 4: tf decreases along the symmetric regime",
        "3.09 at D/L = 2.7 down to 2.91 at 3.9",
    )
    t27, t39 = _tf_at(s1, 2.7), _tf_at(s1, 3.9)
    if t27 is None or t39 is None:
        return _claim(claim, text, "-", "not computed (D/L = 2.7 or 3.9 not in the sweep)")
    return _claim(claim, text, f"{t27:.4f} at 2.7, {t39:.4f} at 3.9", t39 < t27)


def _ratio_claims(s1: pd.DataFrame, s2: pd.DataFrame, s3: pd.DataFrame) -> list[dict]:
    out = []
    for label, sb, target, text, dmax in (
        ("Fig. 10: tf(mu = 2) / tf(mu = 1)", s2, MU2_RATIO, "about 20% higher", None),
        (
            "Fig. 13: tf(us = 0.5) / tf(us = 1), D/L <= 3.8",
            s3,
            US05_RATIO,
            "only about 5% higher up to D/L = 3.8",
            3.8,
        ),
    ):
        r = _ratio(s1, sb) if len(s1) and len(sb) else pd.DataFrame()
        if dmax is not None and len(r):
            r = r[r["D"] <= dmax + 1e-9]
        if r.empty:
            out.append(_claim(label, text, "-", "not computed (no common D/L)"))
            continue
        mean = float(r["ratio"].mean())
        rep = (
            f"mean {mean:.3f} (min {r['ratio'].min():.3f}, max {r['ratio'].max():.3f}) "
            f"over {len(r)} D/L values"
        )
        out.append(_claim(label, text, rep, abs(mean - target) <= RATIO_SLACK))
    r = _ratio(s1, s3) if len(s1) and len(s3) else pd.DataFrame()
    above = r[r["D"] > 3.8 + 1e-9] if len(r) else r
    below = r[r["D"] <= 3.8 + 1e-9] if len(r) else r
    claim = "Fig. 13: us = 0.5 considerably slower above D/L = 3.8"
    text = "final times increase considerably above 3.8"
    if above.empty or below.empty:
        out.append(_claim(claim, text, "-", "not computed (no D/L on both sides of 3.8)"))
    else:
        rep = (
            f"ratio {above['ratio'].max():.3f} above 3.8 against mean "
            f"{below['ratio'].mean():.3f} below"
        )
        out.append(
            _claim(claim, text, rep, above["ratio"].max() > below["ratio"].mean() + RATIO_SLACK)
        )
    return out


def _case_claims(cases: pd.DataFrame) -> list[dict]:
    out = []
    by = {r["figure"]: r for _, r in cases.iterrows()}
    if "3a" in by and "3b" in by:
        t3a, t3b = float(by["3a"]["tf"]), float(by["3b"]["tf"])
        save = 1.0 - t3b / t3a
        out.append(
            _claim(
                "Fig. 3: saving of 3b over 3a",
                "26% (3.99 against 2.95); about 30% in the summary",
                f"{100 * save:.1f}% ({t3a:.4f} against {t3b:.4f})",
                abs(save - FIG3_SAVING) <= FIG3_SAVING_SLACK,
            )
        )
    if "11" in by and "12" in by:
        t11, t12 = float(by["11"]["tf"]), float(by["12"]["tf"])
        out.append(
            _claim(
                "Figs 11-12: two local minima at mu = 2, D/L = 3.8",
                "Fig. 12 (3.57) slightly faster than Fig. 11 (3.58)",
                f"Fig. 12 {t12:.4f}, Fig. 11 {t11:.4f}",
                t12 < t11,
            )
        )
    return out


def sqrt2_ratios(cases: pd.DataFrame) -> list[tuple[str, float | None]]:
    """tf with both torque bounds halved over tf with the full bounds, solved here.

    Parameters
    ----------
    cases : pandas.DataFrame
        The cases table; its converged given-distance rows outside the singular regime
        (whose tf depends on the number of switches) are used.

    Returns
    -------
    list of (figure, ratio)
        For each such case: both problems (bounds (us_max, ue_max) and half of them) solved
        by STO, the first from the record's switch times, the second from them stretched by
        sqrt(2) (the time scaling applied to the guess; the solver finds both minima), and
        tf_half / tf_full; None where either solve is not certified.
    """
    from sto.api import solve
    from sto.arm.model import TwoLinkArm
    from sto.arm.problems import GivenDistance
    from sto.core.solution import Guess

    out = []
    for _, r in cases.iterrows():
        if r["problem"] != "given_distance" or r["regime"] == "singular":
            continue
        if not bool(r["converged"]) or not _present(r.get("D")):
            continue
        g = Guess.from_record(r)
        tf = []
        for scale in (1.0, 0.5):
            k = 1.0 / math.sqrt(scale)  # t -> t / sqrt(scale) maps the guess, not the answer
            guess = Guess(
                ts=[k * t for t in g.ts],
                te=[k * t for t in g.te],
                tf=k * g.tf,
                theta_e0=g.theta_e0,
                us0=g.us0,
                ue0=g.ue0,
            )
            arm = TwoLinkArm(float(r["mu"]), scale * float(r["us_max"]), scale * float(r["ue_max"]))
            sol = solve(GivenDistance(arm, float(r["D"])), guess)
            tf.append(sol.tf if sol.converged else None)
        ratio = tf[1] / tf[0] if None not in tf else None
        out.append((str(r["figure"]), ratio))
    return out


def _sqrt2_claim(cases: pd.DataFrame) -> dict:
    claim, text = "Halving both bounds raises tf by sqrt(2)", "a factor of sqrt(2) (41%)"
    ratios = sqrt2_ratios(cases)
    done = [(f, q) for f, q in ratios if q is not None]
    if not done:
        return _claim(claim, text, "-", "not computed (no pair of certified solves)")
    dev = max(abs(q - math.sqrt(2.0)) for _, q in done)
    rep = (
        f"tf(bounds / 2) / tf(bounds), both solved here, for Figs "
        f"{', '.join(f for f, _ in done)}: max |ratio - sqrt(2)| = {dev:.1e}"
    )
    failed = [f for f, q in ratios if q is None]
    if failed:
        rep += f" (Figs {', '.join(failed)}: a solve not certified, left out)"
    return _claim(claim, text, rep, dev <= SQRT2_TOL)


def check_claims(sweeps: pd.DataFrame, cases: pd.DataFrame) -> list[dict]:
    """The qualitative claims of the text checked on the certified sweep points and cases.

    Parameters
    ----------
    sweeps, cases : pandas.DataFrame
        The sweeps and cases tables (:mod:`sto.io.tables`).

    Returns
    -------
    list of dict
        One dict per claim: ``claim``, ``text`` (what the paper says), ``reproduced`` and
        ``verdict`` ("consistent", "**inconsistent**" or "not computed (...)"); every
        verdict is computed, the sqrt(2) identity by solving (:func:`sqrt2_ratios`).
    """
    certified = sweeps[sweeps["converged"].astype(bool)] if len(sweeps) else sweeps
    s1 = _set(certified, 1.0, 1.0)
    s2 = _set(certified, 2.0, 1.0)
    s3 = _set(certified, 1.0, 0.5)
    out = _regime_claims(s1)
    out.append(_symmetric_decrease_claim(s1))
    out += _ratio_claims(s1, s2, s3)
    out += _case_claims(cases)
    out.append(_sqrt2_claim(cases))
    return out


# -- the cross-check by direct collocation -------------------------------------------------
def _intermediate_arc(row: Mapping, control: str = "u_s") -> tuple[int, float, float] | None:
    """Longest run of unsaturated collocation intervals of ``control``: (count, t_start,
    t_end), or None if shorter than :data:`SINGULAR_RUN` (a switch inside one interval
    leaves one intermediate value, a singular arc many)."""
    u = np.abs(np.asarray(row[f"{control}_colloc"], float))
    if not len(u):
        return None
    u = u / float(row["us_max"] if control == "u_s" else row["ue_max"])
    free = np.concatenate([[False], u < SATURATED, [False]]).astype(int)
    edges = np.diff(free)
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)  # runs [k0, k1)
    if not len(starts):
        return None
    j = int(np.argmax(ends - starts))
    n, k0 = int(ends[j] - starts[j]), int(starts[j])
    if n < SINGULAR_RUN:
        return None
    h = float(row["tf_colloc"]) / len(u)
    return n, k0 * h, (k0 + n) * h


def explain_crosscheck(row: Mapping, others: pd.DataFrame | None = None) -> str:
    """Why a cross-check row disagrees (failed, flagged, or |diff| > AGREE_TOL), from the
    row's own data; "unexplained" where the data give no reason.

    ``others``: the other rows of the table, searched for a case whose STO tf is the lower
    minimum the multistart found (Fig. 12 beside Fig. 11).
    """
    from sto.paper.crosscheck import AGREE_TOL

    if not bool(row["colloc_success"]):
        return f"collocation did not converge from either start ({row['colloc_status']})"
    diff = float(row["diff"])
    warm = float(row["tf_colloc_warm"]) if _present(row.get("tf_colloc_warm")) else math.nan
    chosen = str(row.get("sto_chosen") or "")
    if diff > 0 and "local minimum" in chosen and abs(row["tf_sto"] - warm) <= AGREE_TOL:
        txt = (
            f"by design, the record is the {chosen}; collocation started from it stays in it"
            f" (tf = {warm:.5f}, tf_sto - tf_colloc_warm = "
            f"{row['tf_sto'] - warm:+.1e}), and the multistart finds the lower minimum "
            f"tf = {float(row['tf_colloc']):.5f}"
        )
        if others is not None and len(others):
            same = others[
                others["figure"].notna()
                & (others["figure"] != row["figure"])
                & np.isclose(others["mu"].astype(float), float(row["mu"]))
                & np.isclose(others["us_max"].astype(float), float(row["us_max"]))
                & np.isclose(others["ue_max"].astype(float), float(row["ue_max"]))
                & np.isclose(others["D"].astype(float).fillna(-1.0), float(row["D"] or -2.0))
                & (np.abs(others["tf_sto"].astype(float) - float(row["tf_colloc"])) <= AGREE_TOL)
            ]
            if len(same):
                o = same.iloc[0]
                txt += f", STO's Fig. {o['figure']} (tf_sto = {float(o['tf_sto']):.5f})"
        return txt
    if diff > 0:
        arc = _intermediate_arc(row, "u_s")
        if arc is not None and (row["regime"] == "singular" or arc[0] >= 2 * SINGULAR_RUN):
            n, a, b = arc
            return (
                f"singular shoulder arc: collocation holds u_s at intermediate values on {n} "
                f"consecutive intervals (t = {a:.2f} to {b:.2f}), where STO's regime is "
                f"'{row['regime']}'; bang-bang control with finitely many switches approaches "
                f"the singular-arc tf only from above, so STO's tf is higher by {diff:.1e} "
                "(the paper: the number of switches is not unique, a ~1% effect on tf)"
            )
        if row["colloc_start"] == "multistart" and warm - float(row["tf_colloc"]) > AGREE_TOL:
            return (
                f"unexplained: the multistart found a lower minimum ({row['tf_colloc']:.5f}) "
                f"than STO's record; STO may have missed it"
            )
        return "unexplained: collocation is lower than STO on the same minimum"
    return (
        f"collocation is higher by {-diff:.1e}: both of its starts converged to a worse "
        "minimum or its mesh is too coarse for this trajectory (an upper bound, not a "
        "contradiction)"
    )


def _every(k) -> str:
    """'every', 'every 2nd', 'every 3rd', 'every 5th' (of the sweep points)."""
    try:
        k = int(k)
    except (TypeError, ValueError):
        return "a subset of every"
    if k <= 1:
        return "every"
    suffix = "th" if 10 <= k % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"every {k}{suffix}"


def _cc_row(r: Mapping) -> list[str]:
    return [
        _num(r["tf_sto"], ".5f"),
        _num(r["tf_colloc"], ".5f"),
        _num(r.get("tf_colloc_warm"), ".5f"),
        _num(r.get("tf_colloc_multistart"), ".5f"),
        str(r.get("colloc_start") or "-"),
        f"{float(r['diff']):+.1e}" if _present(r.get("diff")) else "-",
        _sci(r.get("mesh_error")),
        "yes" if bool(r["colloc_success"]) else "**no**",
        "**yes**" if bool(r["flag_lower"]) else "no",
    ]


_CC_HEADER = [
    "tf STO",
    "tf colloc",
    "warm",
    "multistart",
    "kept",
    "tf_sto - tf_colloc",
    "mesh error",
    "converged",
    "flag",
]


def _bad_rows(df: pd.DataFrame, agree_tol: float) -> pd.DataFrame:
    return df[
        ~df["colloc_success"].astype(bool)
        | df["flag_lower"].astype(bool)
        | (df["diff"].abs() > agree_tol)
    ]


def _crosscheck_intro(
    N_txt: str, meta: Mapping[str, str], warm_only: bool = False, cases_warm_only: bool = False
) -> list[str]:
    """The section's method paragraph; ``warm_only`` / ``cases_warm_only``: the sweep
    points / the cases were solved from the STO record only (no multistart in any row)."""
    from sto.paper.crosscheck import FLAG_TOL

    if not warm_only and not cases_warm_only:
        starts = "from the STO record (warm) and from the default multistart; the better is kept. "
    elif warm_only and not cases_warm_only:
        starts = (
            "from the STO record (warm) and, for the cases, from the default multistart; the "
            "better is kept. The sweep points are solved warm only: the collocation audit "
            '(section "Sweeps linked and audited") runs the default multistart at every '
            "sweep point, on its own mesh. "
        )
    else:
        sweeps = "and the sweep points " if warm_only else ""
        starts = (
            f"from the STO record (warm) only for the cases {sweeps}(this run's config: "
            "`crosscheck: case_multistart: false`, the smoke runs), so a lower minimum "
            "elsewhere (Fig. 12 beside Fig. 11) is not looked for here"
            + ("" if warm_only else "; the sweep points also from the default multistart")
            + ". "
        )

    return [
        "## Cross-check by direct collocation",
        "",
        f"Every case and {_every(meta.get('sweep_every'))} sweep point solved again by direct "
        "transcription (`sto.arm.collocation`: the arm re-implemented in CasADi, multiple "
        f"shooting with RK4, piecewise constant controls on N = {N_txt} intervals, IPOPT), "
        + starts
        + "Its mesh error is |tf_N - tf_2N| (mesh "
        f"{meta.get('mesh_error_method', 'doubling')}). A converged transcription is a "
        "feasible control up to its integration error, so its tf bounds the continuous "
        "minimum of its local minimum from above; a row is flagged where collocation is "
        f"lower than STO by more than its mesh error + {FLAG_TOL:g}. No row is left out. "
        "Figure: [crosscheck.png](crosscheck.png) ([PDF](crosscheck.pdf)).",
        "",
    ]


def _crosscheck_cases(cases: pd.DataFrame, crosscheck: pd.DataFrame, N_txt: str) -> list[str]:
    from sto.paper.crosscheck import AGREE_TOL, FLAG_TOL

    rows = [
        [r["figure"], _num(r["D"], ".4g"), r["regime"], *_cc_row(r)] for _, r in cases.iterrows()
    ]
    lines = [_table(["Fig.", "D/L", "regime", *_CC_HEADER], rows), ""]
    ok = cases[cases["colloc_success"].astype(bool)]
    bad = _bad_rows(cases, AGREE_TOL)
    worst_txt = ""
    if len(ok):
        worst = ok.loc[ok["diff"].abs().idxmax()]
        worst_txt = (
            f" The largest |tf_sto - tf_colloc| is {abs(float(worst['diff'])):.1e} "
            f"(Fig. {worst['figure']})."
        )
    if bad.empty:
        return lines + [
            f"**Agreement.** Every printed case agrees: |tf_sto - tf_colloc| <= {AGREE_TOL:g} "
            f"at N = {N_txt}, and collocation is never lower than STO by more than "
            f"{FLAG_TOL:g}.{worst_txt}",
            "",
        ]
    lines += [
        f"**Agreement.** {len(cases) - len(bad)} of {len(cases)} printed cases agree "
        f"(|tf_sto - tf_colloc| <= {AGREE_TOL:g} at N = {N_txt}, collocation never "
        f"lower by more than its mesh error + {FLAG_TOL:g}).{worst_txt} The others:",
        "",
    ]
    lines += [
        f"- Fig. {r['figure']} (tf_sto - tf_colloc = {float(r['diff']):+.1e}"
        f"{', flagged' if bool(r['flag_lower']) else ''}): "
        f"{explain_crosscheck(r, crosscheck)}."
        for _, r in bad.iterrows()
    ]
    return lines + [""]


def _crosscheck_sweeps(sweeps: pd.DataFrame) -> list[str]:
    from sto.paper.crosscheck import AGREE_TOL

    ok = sweeps[sweeps["colloc_success"].astype(bool)]
    n_agree = int((ok["diff"].abs() <= AGREE_TOL).sum())
    n_flag = int(sweeps["flag_lower"].astype(bool).sum())
    largest = f"; largest |tf_sto - tf_colloc| = {ok['diff'].abs().max():.1e}" if len(ok) else ""
    rows = [
        [
            f"{r['mu']:g}",
            f"{r['us_max']:g}",
            f"{r['ue_max']:g}",
            _num(r["D"], ".2f"),
            r["regime"],
            *_cc_row(r),
        ]
        for _, r in sweeps.iterrows()
    ]
    lines = [
        f"Sweep points: {len(sweeps)} checked; {n_agree} agree within {AGREE_TOL:g}, "
        f"{n_flag} flagged, {len(sweeps) - len(ok)} without a converged collocation{largest}.",
        "",
        _table(["mu", "us_max", "ue_max", "D/L", "regime", *_CC_HEADER], rows),
        "",
    ]
    bad = _bad_rows(sweeps, AGREE_TOL)
    lines += [
        f"- D/L = {float(r['D']):.2f}, mu = {r['mu']:g}, us_max = {r['us_max']:g} "
        f"(tf_sto - tf_colloc = {float(r['diff']):+.1e}): {explain_crosscheck(r)}."
        for _, r in bad.iterrows()
    ]
    return lines + ([""] if len(bad) else [])


def crosscheck_section(crosscheck: pd.DataFrame, meta: Mapping[str, str] | None = None) -> list:
    """Lines of the report's "Cross-check by direct collocation" section.

    Parameters
    ----------
    crosscheck : pandas.DataFrame
        The table of ``sto crosscheck`` (:data:`sto.io.tables.CROSSCHECK_SCHEMA`).
    meta : mapping, optional
        Its file metadata (``N``, ``sweep_every``, ``mesh_error_method``, ``skipped``).

    Returns
    -------
    list of str
        Markdown lines: the method, the cases' table with every disagreement explained
        (:func:`explain_crosscheck`), the sweep points' table, the records skipped.
    """
    meta = dict(meta or {})
    Ns = sorted({int(n) for n in crosscheck["N"]}) if len(crosscheck) else []
    N_txt = ", ".join(map(str, Ns)) or meta.get("N", "?")
    sweep_rows = crosscheck[crosscheck["figure"].isna()] if len(crosscheck) else crosscheck
    if "sweep_multistart" in meta:  # --no-sweep-multistart, recorded by sto crosscheck
        warm_only = bool(len(sweep_rows)) and meta["sweep_multistart"] == "false"
    else:  # a table written before the key: no multistart tf in any sweep row
        warm_only = bool(len(sweep_rows)) and bool(sweep_rows["tf_colloc_multistart"].isna().all())
    cases_warm_only = meta.get("case_multistart") == "false"  # --no-case-multistart
    lines = _crosscheck_intro(N_txt, meta, warm_only, cases_warm_only)
    cases = _by_figure(crosscheck[crosscheck["figure"].notna()])
    sweeps = crosscheck[crosscheck["figure"].isna()].sort_values(["mu", "us_max", "ue_max", "D"])
    if len(cases):
        lines += _crosscheck_cases(cases, crosscheck, N_txt)
    if len(sweeps):
        lines += _crosscheck_sweeps(sweeps)
    if meta.get("skipped"):
        lines += [f"Not cross-checked (no standard problem): {meta['skipped']}.", ""]
    return lines


# -- the report, one function per section --------------------------------------------------
def _by_figure(df: pd.DataFrame) -> pd.DataFrame:
    """Rows in the paper's order of figures (3a, 3b, 5, ..., 15opt)."""
    order = sorted(range(len(df)), key=lambda i: _figure_key(df["figure"].iloc[i]))
    return df.iloc[order]


def _header(meta: Mapping[str, str]) -> list[str]:
    return [
        "# Reproduction report: Meier & Bryson (1990)",
        "",
        'E.-B. Meier and A. E. Bryson Jr., "Efficient Algorithm for Time-Optimal Control of a '
        'Two-Link Manipulator", J. Guidance, Control, and Dynamics, 1990.',
        "",
        f"Generated by `sto report` (sto {meta.get('sto_version', '?')}, config hash "
        f"`{meta.get('config_hash', '') or '-'}`); do not edit. Times in "
        "1/sqrt(Tmax/(m L^2)), D in link lengths, theta_e0 in rad. The paper prints two "
        "decimals, so every printed number is judged twice: it *rounds to the printed "
        f"value* when |reproduced - printed| <= {ROUNDS_TOL:g} (half a unit of the last "
        f"printed digit), and it is *within one unit of the last printed digit* when "
        f"|reproduced - printed| <= {LAST_DIGIT_TOL:g}. Fixed inputs (theta_e0 = 0 of the "
        "fixed end points of Figs 3a and 3b) are shown and not counted; Fig. 15 has its own "
        "section and is not counted either.",
        "",
    ]


def _count(comparisons: Mapping[str, list[dict]]) -> tuple[int, int, int]:
    """(compared, rounding, within one unit) over the counted rows."""
    rows = [c for comp in comparisons.values() for c in comp if c["counted"]]
    return len(rows), sum(bool(c["rounds"]) for c in rows), sum(bool(c["last_digit"]) for c in rows)


def _status_counts(df: pd.DataFrame) -> str:
    """'strict local minimum: 9, extremal: 1, ...' (the status words of sto.core.status)."""
    if not len(df):
        return "none"
    counts = df["status"].value_counts()
    return ", ".join(f"{k}: {int(v)}" for k, v in counts.items())


def _summary(cases, sweeps, reproduced, identified, crosscheck) -> list[str]:
    n_cmp, n_round, n_digit = _count(reproduced)
    f_cmp, f_round, f_digit = _count(identified)
    n_conv = int(cases["converged"].sum()) if len(cases) else 0
    s_conv = int(sweeps["converged"].sum()) if len(sweeps) else 0
    lines = [
        "## Summary",
        "",
        f"- printed trajectories: {len(cases)}; first-order conditions hold: {n_conv} "
        f"({_status_counts(cases)})",
        f"- printed numbers compared (Figs {_fig_list(reproduced)}): {n_cmp}; rounding to the "
        f"printed value (<= {ROUNDS_TOL:g}): {n_round}; within one unit of the last printed "
        f"digit (<= {LAST_DIGIT_TOL:g}): {n_digit}",
    ]
    if identified:
        lines.append(
            f"- Fig. 15 (case identified by fitting its printed values, not counted above): "
            f"{f_cmp} numbers; rounding: {f_round}; within one unit: {f_digit}"
        )
    lines.append(
        f"- sweep points: {len(sweeps)}; first-order conditions hold: {s_conv} "
        f"({_status_counts(sweeps)})"
    )
    lines.append(
        "- status words: strict local minimum = first-order conditions and the second-order "
        "sufficient conditions (reduced Hessian of the switch-time Lagrangian positive "
        "definite, strict bang-bang) hold; extremal = first-order conditions only; "
        "extremal, singular arc approximated = Eq. (21) violated inside an interval where "
        "|H_u| stays near zero. None of them is a claim of global optimality."
    )
    if crosscheck is not None:
        n_flag = int(crosscheck["flag_lower"].astype(bool).sum()) if len(crosscheck) else 0
        n_ok = int(crosscheck["colloc_success"].astype(bool).sum()) if len(crosscheck) else 0
        lines.append(
            f"- cross-checked by direct collocation: {len(crosscheck)} records, {n_ok} "
            f"converged, {n_flag} flagged (collocation lower than STO; see below)"
        )
    return lines + [""]


def _fig_list(comparisons: Mapping[str, list[dict]]) -> str:
    return ", ".join(comparisons) or "none"


def _comparison_table(comparisons: Mapping[str, list[dict]]) -> str:
    rows = []
    for fig, comp in comparisons.items():
        for c in comp:
            diff = c["difference"]
            rows.append(
                [
                    fig,
                    c["quantity"],
                    _fmt_value(c["printed"]),
                    _fmt_value(c["reproduced"]),
                    "-"
                    if diff is None
                    else (f"{diff:+d}" if isinstance(diff, int) else f"{diff:+.4f}"),
                    _verdict(c["rounds"]),
                    _verdict(c["last_digit"]),
                    c["note"] or ("" if c["counted"] else "not counted"),
                ]
            )
    header = [
        "Fig.",
        "quantity",
        "printed",
        "reproduced",
        "difference",
        f"rounds to printed (<= {ROUNDS_TOL:g})",
        f"within one unit (<= {LAST_DIGIT_TOL:g})",
        "note",
    ]
    return _table(header, rows)


def _printed_section(reproduced: Mapping[str, list[dict]]) -> list[str]:
    return ["## Printed against reproduced values", "", _comparison_table(reproduced), ""]


def _identified_section(identified: Mapping[str, list[dict]]) -> list[str]:
    if not identified:
        return []
    return [
        "## Fig. 15: an identified case",
        "",
        "The paper does not state Fig. 15's case; `sto.paper.fig15` identified it by fitting "
        "these printed values. Case identified by fitting these printed values; numbers "
        "consistent with the identification, not an independent reproduction, so they are "
        "not counted in the summary's reproduced total.",
        "",
        _comparison_table(identified),
        "",
    ]


def no_guess_section(cases: pd.DataFrame, tolerance: float) -> list[str]:
    """Issue 9: every printed case, "found without the paper's guesses": the best tf of
    the search from the problem's own starts (``tf_no_guess``) against the printed tf.
    Empty where the cases table predates these columns."""
    if "tf_no_guess" not in cases or cases["tf_no_guess"].isna().all():
        return []
    rows, n_ok = [], 0
    for _, r in cases.iterrows():
        found = bool(r.get("found_without_printed"))
        printed = r.get("tf_printed")
        ok = found and _present(printed) and abs(float(r["tf"]) - float(printed)) <= tolerance
        n_ok += ok
        rows.append(
            [
                r["figure"],
                _num(printed, ".2f"),
                _num(r["tf_no_guess"], ".6f"),
                _num(r["tf"], ".6f"),
                "yes" if found else "**no**",
            ]
        )
    return [
        "## Found without the paper's guesses",
        "",
        "Each case solved again by the no-guess search alone (the problem's own starts: "
        "Seed, kinematic branches, structure enumeration; `sto.arm.search`), without the "
        f"printed switch times. {n_ok} of {len(rows)} records are reached within "
        f"{tolerance:g} of the printed tf this way (Fig. 11: the printed suboptimal minimum, "
        "among the search's distinct minima). Each is an extremal (the necessary conditions "
        "of Eqs 10-21 hold; the status column above gives the second-order verdict); global "
        "only as far as the starts reach.",
        "",
        _table(["Fig.", "printed tf", "tf no guess (best)", "tf record", "found?"], rows),
        "",
    ]


def sweep_link_section(summary: Mapping) -> list[str]:
    """Issue 9: what ``sto sweep-link`` changed (its JSON summary): points improved by the
    continuation across sweep sets, by the cases and by the polish, and the every-point
    collocation audit (points flagged, improved, and those it still cannot explain)."""
    lines = [
        "## Sweeps linked and audited",
        "",
        "Every sweep point is the best of its own sweep, the continuation from the other "
        "sweep sets at the same D (a homotopy in mu, us_max), the cases at its parameters "
        "and polish passes along D (`sto sweep-link`). Points improved: "
        f"{summary.get('homotopy_improved', 0)} by the continuation across sets, "
        f"{summary.get('case_improved', 0)} by the cases, "
        f"{summary.get('polish_improved', 0)} by the polish.",
        "",
    ]
    audit = summary.get("audit")
    if not audit:
        return lines + ["No collocation audit in this run (`sweep_link.audit_N: 0`).", ""]
    lines += [
        f"Collocation audit of {audit['points']} points (a broad multistart at each): "
        f"{len(audit['flagged'])} flagged (collocation lower by more than its mesh error + "
        f"1e-3), {len(audit['improved'])} improved by STO restarted from the collocation "
        f"structure (the goal is zero: the search should already find them), "
        f"{len(audit['unexplained'])} still unexplained.",
        "",
    ]
    rows = [
        [p["set"], f"{p['D']:g}", f"{p['tf']:.6f}", f"{p['tf_colloc']:.6f}", kind]
        for kind, key in (("improved", "improved"), ("**unexplained**", "unexplained"))
        for p in audit[key]
    ]
    if rows:
        lines += [_table(["set", "D", "tf before", "tf collocation", "outcome"], rows), ""]
    return lines


def _mesh_study_lines(study: Sequence[Mapping]) -> list[str]:
    """The singular optimum of each case against the collocation on N, 2N, 4N intervals
    and its Richardson extrapolation (issue 11's acceptance: within 1e-5)."""
    rows = []
    for r in study:
        cols = ", ".join(f"{t:.7f}" for t in r["tf_colloc"])
        rows.append(
            [
                str(r["figure"]),
                f"{float(r['tf_singular']):.7f}",
                f"{cols} (N = {', '.join(str(n) for n in r['N'])})",
                f"{float(r['tf_extrapolated']):.7f} +- {float(r['error']):.1e}",
                f"{float(r['order']):.2f}",
                f"{float(r['diff']):+.1e}",
            ]
        )
    if not rows:
        return []
    head = ["Fig.", "singular tf", "collocation tf", "extrapolated", "order", "difference"]
    return [
        "Against a mesh-converged collocation (`sto crosscheck --mesh-study`: the project's "
        "collocation warm from the STO record on N, 2N and 4N intervals, Richardson "
        "extrapolation with the observed order; the error estimate is the extrapolation's "
        "change from 4N):",
        "",
        _table(head, rows),
        "",
    ]


def singular_section(
    cases: pd.DataFrame, sweeps: pd.DataFrame, mesh_study: Sequence[Mapping] | None = None
) -> list[str]:
    """Issue 11: the singular arcs resolved (sto.core.singular_arc, else the direct
    fallback of sto.arm.singular).

    Per case with a resolved arc: the paper's tf, the best bang-bang approximation (STO's
    switches) with its number of switches, and the singular optimum with its refinement
    and error; the ``mesh_study`` rows (:func:`sto.paper.crosscheck.mesh_study`) where
    given; then the sweep points resolved. Empty where no table has the columns.
    """
    rows = []
    for _, r in cases.iterrows():
        if not _present(r.get("tf_singular")):
            continue
        n_sw = len(r["ts"]) if r.get("singular_control") == "u_s" else len(r["te"])
        junc = r.get("singular_junctions")
        junc = ", ".join(f"{float(v):.3f}" for v in junc) if _present(junc) else "-"
        rows.append(
            [
                r["figure"],
                _num(r.get("tf_printed"), ".2f"),
                f"{float(r['tf']):.6f} ({n_sw} {r['singular_control']} switches)",
                f"{float(r['tf_singular']):.7f}",
                f"{int(r['singular_M'])}",
                _sci(r.get("singular_error")),
                junc,
                str(r["singular_status"]),
            ]
        )
    srows = []
    if "tf_singular" in sweeps:
        for _, r in sweeps[sweeps["tf_singular"].notna()].iterrows():
            srows.append(
                [
                    f"{r['mu']:g}",
                    f"{r['us_max']:g}",
                    f"{float(r['D']):.2f}",
                    f"{float(r['tf']):.6f}",
                    f"{float(r['tf_singular']):.7f}",
                    f"{float(r['tf_singular']) - float(r['tf']):+.1e}",
                ]
            )
    if not rows and not srows:
        return []
    lines = [
        "## Singular arcs, resolved",
        "",
        "Where the search finds a singular-arc candidate, it is resolved first by the "
        "singular-arc element (`sto.core.singular_arc`): the costates integrated with the "
        "state on the arc, the torque there the singular feedback u_sing(x, lambda), the "
        "junction times and lambda(a) unknowns beside the switch times; its certificate "
        "(costate of the control problem proportional to the arc's, Kelley's condition, "
        "u_sing within its bound, Eq. (21) outside) must pass; the error is the change of tf "
        "when the RK4 step is halved; M is then the number of RK4 steps on the arc. Where it "
        "does not pass, the direct fallback of `sto.arm.singular`: a piecewise-constant "
        "torque on the interval only (M values, doubled until tf changes by less than 1e-7; "
        "that change is the error estimate), bang-bang with exact switch times outside. A "
        "candidate counts as an arc only where the torque leaves its bounds, Kelley's "
        "condition holds on it and tf drops by more than the error; the status names the "
        "method. The bang-bang tf is STO's best approximation with finitely many switches.",
        "",
    ]
    if rows:
        header = ["Fig.", "printed tf", "bang-bang (STO)", "singular tf", "M", "error"]
        header += ["junctions", "status"]
        lines += [_table(header, rows), ""]
    lines += _mesh_study_lines(mesh_study or [])
    if srows:
        header = ["mu", "us_max", "D/L", "bang-bang tf", "singular tf", "difference"]
        lines += [f"Sweep points with a resolved arc: {len(srows)}.", "", _table(header, srows)]
        lines.append("")
    return lines


def _certificates_section(cases: pd.DataFrame) -> list[str]:
    rows = [
        [
            r["figure"],
            r["problem"],
            r["regime"],
            r["status"],
            *(_sci(r.get(c)) for c in _CERT_COLUMNS),
            _sci(r.get("singular_violation")),
            _sci(r.get("ssc_min_eigenvalue")),
            int(r["iterations"]),
        ]
        for _, r in cases.iterrows()
    ]
    header = [
        "Fig.",
        "problem",
        "regime",
        "status",
        "|Psi|",
        "Eq. (21) violation",
        "H spread",
        "max |H|",
        "Eq. (21) in singular candidate",
        "SSC min eig.",
        "iterations",
    ]
    title = (
        "Certificates of the cases (Eqs 15-21; Eq. (21) inside the singular-arc candidates; "
        "smallest eigenvalue of the reduced Hessian of the switch-time Lagrangian):"
    )
    return [title, "", _table(header, rows), ""]


def _claims_section(claims: Sequence[Mapping]) -> list[str]:
    rows = [[c["claim"], c["text"], c["reproduced"], c["verdict"]] for c in claims]
    return [
        "## Qualitative claims (Figs 3, 4, 10-13)",
        "",
        _table(["claim", "the paper", "reproduced", "verdict"], rows),
        "",
    ]


def _errata_section() -> list[str]:
    lines = [
        "## Errata of the printed text",
        "",
        'From the list in `shared/paper/README.md` ("Known errata of the printed text"); the '
        "reproduction uses the corrected forms.",
        "",
    ]
    lines += [
        f"{k}. **{what}.** {text} Where: {where}."
        for k, (what, text, where) in enumerate(ERRATA, start=1)
    ]
    return lines + [""]


def _not_reproduced(cases: pd.DataFrame, comparisons: Mapping[str, list[dict]]) -> list[list[str]]:
    rows = []
    for _, r in cases.iterrows():
        reasons = [] if bool(r["converged"]) else [f"first-order conditions fail ({r['status']})"]
        for c in comparisons.get(r["figure"], []):
            if c["counted"] and not c["last_digit"]:
                d = c["difference"]
                reasons.append(
                    f"{c['quantity']} off by {d:+d}"
                    if isinstance(d, int)
                    else f"{c['quantity']} off by {d:+.4f}"
                )
        if not reasons:
            continue
        arcs = r.get("singular_arcs")
        arcs = list(arcs) if _present(arcs) else []
        arc_txt = (
            "; ".join(f"{a['control']} [{a['t_start']:.2f}, {a['t_end']:.2f}]" for a in arcs)
            or "none"
        )
        rows.append(
            [
                r["figure"],
                "; ".join(reasons),
                *(_sci(r.get(c)) for c in _CERT_COLUMNS),
                arc_txt,
                str(r.get("printed_note") or ""),
            ]
        )
    return rows


def _not_reproduced_section(cases, sweeps, comparisons) -> list[str]:
    lines = [
        "## Not reproduced, and why",
        "",
        f"Printed numbers more than one unit of the last printed digit ({LAST_DIGIT_TOL:g}) "
        "away, switch counts that differ, and cases without a passed certificate.",
        "",
    ]
    rows = _not_reproduced(cases, comparisons)
    if rows:
        header = [
            "Fig.",
            "why",
            "|Psi|",
            "Eq. (21) violation",
            "H spread",
            "max |H|",
            "singular-arc candidates",
            "the paper's note",
        ]
        lines += [_table(header, rows), ""]
    else:
        lines += [
            "Every printed case is reproduced, and is an extremal (first-order conditions hold).",
            "",
        ]
    bad = sweeps[~sweeps["converged"].astype(bool)] if len(sweeps) else sweeps
    if not len(bad):
        return lines + ["Every sweep point is an extremal (first-order conditions hold).", ""]
    rows = [
        [
            f"{r['mu']:g}",
            f"{r['us_max']:g}",
            f"{r['ue_max']:g}",
            f"{r['D']:.2f}",
            f"{r['tf']:.4f}",
            r["regime"],
            r["status"],
            _sci(r["terminal_residual"]),
            _sci(r["switching_violation"]),
            _sci(r.get("hamiltonian_max_abs")),
        ]
        for _, r in bad.iterrows()
    ]
    header = [
        "mu",
        "us_max",
        "ue_max",
        "D/L",
        "tf",
        "regime",
        "status",
        "|Psi|",
        "Eq. (21) violation",
        "max |H|",
    ]
    return lines + ["Sweep points without a passed certificate:", "", _table(header, rows), ""]


def _figures_section(cases: pd.DataFrame) -> list[str]:
    from sto.paper.catalog import FIGURE_NAMES, case_id

    lines = ["## Figures", ""]
    lines += [f"- [{n}]({n}.png) ([PDF]({n}.pdf))" for n in FIGURE_NAMES]
    stems = [case_id(str(f)) for f in cases["figure"]]
    if stems:
        links = ", ".join(f"[{s}](animations/{s}.gif)" for s in stems)
        lines += ["", f"Animations of the printed cases (arm, tip path, control cursor): {links}."]
    return lines + [""]


def report_markdown(
    cases: pd.DataFrame,
    sweeps: pd.DataFrame,
    meta: Mapping[str, str] | None = None,
    tolerance: float | None = None,
    crosscheck: pd.DataFrame | None = None,
    crosscheck_meta: Mapping[str, str] | None = None,
    claims: Sequence[Mapping] | None = None,
    mesh_study: Sequence[Mapping] | None = None,
) -> str:
    """The Markdown report of the cases and sweeps tables.

    Parameters
    ----------
    cases, sweeps : pandas.DataFrame
        The cases and sweeps tables (:mod:`sto.io.tables`).
    meta : mapping, optional
        File metadata of the cases table (package version, config hash).
    tolerance : float, optional
        Ignored (the two precision columns are fixed by the printed digits); kept so old
        callers keep working.
    crosscheck : pandas.DataFrame, optional
        The table of ``sto crosscheck`` (:data:`sto.io.tables.CROSSCHECK_SCHEMA`): adds the
        section "Cross-check by direct collocation".
    crosscheck_meta : mapping, optional
        Its file metadata.
    claims : sequence of mapping, optional
        The claims of :func:`check_claims`, where the caller has computed them already.
    mesh_study : sequence of mapping, optional
        The rows of :func:`sto.paper.crosscheck.mesh_study` (a singular optimum against a
        Richardson-extrapolated collocation): added to "Singular arcs, resolved".

    Returns
    -------
    str
        The report; one function per section. Solves only for the sqrt(2) claim
        (:func:`sqrt2_ratios`).
    """
    cases = _by_figure(cases.copy())
    fitted = identified_figures()
    comparisons = {r["figure"]: compare_case(r) for _, r in cases.iterrows()}
    reproduced = {f: c for f, c in comparisons.items() if f not in fitted}
    identified = {f: c for f, c in comparisons.items() if f in fitted}
    lines = _header(dict(meta or {}))
    lines += _summary(cases, sweeps, reproduced, identified, crosscheck)
    lines += _printed_section(reproduced)
    lines += no_guess_section(cases, LAST_DIGIT_TOL)
    lines += _certificates_section(cases)
    lines += singular_section(cases, sweeps, mesh_study)
    lines += _identified_section(identified)
    lines += _claims_section(check_claims(sweeps, cases) if claims is None else claims)
    lines += _errata_section()
    lines += _not_reproduced_section(cases[~cases["figure"].isin(fitted)], sweeps, reproduced)
    if crosscheck is not None:
        lines += crosscheck_section(crosscheck, crosscheck_meta)
    lines += _figures_section(cases)
    return "\n".join(lines)


# -- the regime atlas (sto.arm.atlas; sto atlas report) ----------------------------------------
#: what the arm does in each region, after the paper's account of Figs 4-9, 13 and 14
ATLAS_REGION_TEXT = {
    "one_switch": "each motor switches once (the elbow near tf/3, the shoulder near tf/2): "
    "the arm accelerates the whole way out and brakes the whole way in, a short swing.",
    "two_shoulder": "the elbow switches as in a short swing but the shoulder switches twice: "
    "it brakes briefly early on so that the elbow can swing the forearm round.",
    "singular": "the shoulder has to slow down and wait for the elbow: a singular shoulder "
    "arc, approximated by many shoulder switches toward the end (the paper: about 1% in tf "
    "for any number of them).",
    "symmetric": "controls symmetric about tf/2: the two motors mostly push in opposite "
    "directions and help each other while the elbow swings round by up to 360 deg; here a "
    "longer move can take less time.",
    "other": "a structure outside the four of Fig. 4 (e.g. an extra elbow switch pair that "
    "slows the forearm while a weak shoulder catches up, as in Fig. 14).",
}
ATLAS_SWEEP_TOL = 1e-6  # atlas rows shared with the sweeps must agree to this in tf


def _optimum(df: pd.DataFrame) -> pd.Series:
    """tf of the optimum found: the singular form's where a singular arc was resolved
    (issue 11), else the bang-bang tf."""
    if "tf_singular" not in df:
        return df["tf"]
    return df["tf_singular"].where(df["tf_singular"].notna(), df["tf"])


def _atlas_vs_sweeps(df: pd.DataFrame, sweeps: pd.DataFrame) -> list[list[str]]:
    """Per shared row: the points, how many agree to ATLAS_SWEEP_TOL in the optimum's tf
    (the singular form's where resolved), the largest difference, the lowest atlas -
    sweep, and the largest difference of the bang-bang tf (path dependent near a
    singular arc: a finite number of switches only approximates it)."""
    keys = ["mu", "us_max", "ue_max", "D"]
    a = df.assign(best=_optimum(df), **{k: df[k].round(9) for k in keys})
    s = sweeps.assign(best=_optimum(sweeps), **{k: sweeps[k].round(9) for k in keys})
    m = a.merge(s[keys + ["tf", "best"]], on=keys, suffixes=("", "_sweep"))
    out = []
    for (mu, us, ue), g in m.groupby(["mu", "us_max", "ue_max"]):
        diff = (g["best"] - g["best_sweep"]).abs()
        n_ok = int((diff <= ATLAS_SWEEP_TOL).sum())
        worst = g.loc[diff.idxmax()]
        out.append(
            [
                f"mu = {mu:g}, us_max = {us:g}, ue_max = {ue:g}",
                str(len(g)),
                f"{n_ok}/{len(g)}",
                # where the largest difference is rounding, so is its place: not shown
                residual_text(diff.max())
                + ("" if diff.max() < RESIDUAL_FLOOR else f" (D = {worst['D']:g})"),
                _signed(float((g["best"] - g["best_sweep"]).min())),
                residual_text(float((g["tf"] - g["tf_sweep"]).abs().max())),
            ]
        )
    return out


_SHARED_HEAD = ["shared D", "agree", "max abs diff", "min {}", "bang-bang tf: max abs diff"]


def atlas_section(
    df: pd.DataFrame,
    boundaries: pd.DataFrame,
    sweeps: pd.DataFrame | None = None,
    figure: str | None = None,
) -> str:
    """The report's section on one regime atlas (Markdown).

    Parameters
    ----------
    df : pandas.DataFrame
        An atlas table (:data:`sto.io.atlas_tables.ATLAS_SCHEMA`).
    boundaries : pandas.DataFrame
        Its located boundaries (:data:`sto.io.atlas_tables.BOUNDARY_SCHEMA`).
    sweeps : pandas.DataFrame, optional
        The sweeps table: rows the two share are compared point by point.
    figure : str, optional
        File name of the atlas figure, linked from the section.

    Returns
    -------
    str
        The regions (points, ranges, one sentence each on what the arm does), the
        boundaries with their type and evidence, and the per-point solve times.
    """
    axis = str(df["axis"].iloc[0])
    name = str(df["atlas"].iloc[0])
    from sto.core.status import is_extremal

    conv = df["status"].map(is_extremal)
    lines = [f"## Atlas `{name}`: D x {axis}", ""]
    lines.append(
        f"{df['row_value'].nunique()} rows ({axis} = {df['row_value'].min():g} to "
        f"{df['row_value'].max():g}) x {df['D'].nunique()} distances (D = {df['D'].min():g} "
        f"to {df['D'].max():g}): {len(df)} points, {int(conv.sum())} certified extremals "
        f"(Eqs 15-21), {int((df['origin'] != 'row').sum())} improved by continuation from a "
        f"neighbouring row. Each point is the fastest extremal found (global only as "
        f"evidence); the status column carries the second-order verdict where the table has it."
    )
    if "tf_singular" in df:
        n_sing = int(df["tf_singular"].notna().sum())
        lines[-1] += (
            f" {n_sing} points have a singular arc resolved by the singular-arc element "
            "(costates on the arc, certificate passed; the atlas does not run the direct "
            "fallback of the sweeps): their tf_singular is the optimum compared below."
        )
    if figure:
        lines += ["", f"![atlas {name}]({figure})"]
    rows = []
    for reg, g in df.groupby("regime"):
        rows.append(
            [
                reg,
                str(len(g)),
                f"{g['row_value'].min():g}-{g['row_value'].max():g}",
                f"{g['D'].min():g}-{g['D'].max():g}",
                f"{g['tf'].min():.3f}-{g['tf'].max():.3f}",
                ATLAS_REGION_TEXT.get(reg, ""),
            ]
        )
    lines += ["", "### Regions", ""]
    lines.append(_table(["regime", "points", axis, "D", "tf", "what the arm does"], rows))
    lines += ["", "### Boundaries (bisection in D to 1e-3, both branches followed)", ""]
    if boundaries.empty:
        lines.append("No regime changes between neighbouring grid points.")
    else:
        counts = boundaries["kind"].value_counts().to_dict()
        lines.append(
            "Types: "
            + ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
            + ". kink: both branches exist on both sides and cross (tf continuous, slope "
            "jumps); jump: the best tf changes across the bracket by more than 5e-4 and "
            "does not shrink with it; continuous: one family whose structure changes. "
            "tf columns: low-D branch / high-D branch, at D_lo and at D_hi (nan: the branch "
            "does not converge there)."
        )
        brows = []
        for _, b in boundaries.sort_values(["row_value", "D"]).iterrows():
            brows.append(
                [
                    f"{b['row_value']:g}",
                    f"{b['regime_lo']} -> {b['regime_hi']}",
                    f"{b['D']:.4f}",
                    b["kind"],
                    f"{b['tf_lo_at_lo']:.5f} / {b['tf_hi_at_lo']:.5f}",
                    f"{b['tf_lo_at_hi']:.5f} / {b['tf_hi_at_hi']:.5f}",
                    f"{b['jump']:+.1e}",
                ]
            )
        lines.append("")
        lines.append(
            _table([axis, "regimes", "D", "type", "tf at D_lo", "tf at D_hi", "jump"], brows)
        )
    if sweeps is not None and not sweeps.empty:
        comp = _atlas_vs_sweeps(df, sweeps)
        if comp:
            lines += ["", f"### Rows shared with the sweeps (tf to {ATLAS_SWEEP_TOL:g})", ""]
            lines.append(
                "Compared: the optimum's tf, the singular form's where a singular arc was "
                'resolved on either side (Section "Singular arcs, resolved" of REPORT.md), '
                "else the bang-bang tf. The last column compares the bang-bang tf alone, "
                "which near a singular arc depends on the path that found it."
            )
            lines.append("")
            head = ["row"] + [h.format("atlas - sweep") for h in _SHARED_HEAD]
            lines.append(_table(head, comp))
    lines += [
        "",
        "Solve times are not part of this report (reruns are byte-identical); they are in "
        "the job logs and in benchmarks/RESULTS.md.",
        "",
    ]
    return "\n".join(lines)


def atlas_overlap_section(tables: Mapping[str, pd.DataFrame]) -> str:
    """Points that two atlases share (same mu, bounds and D), compared (Markdown).

    Parameters
    ----------
    tables : mapping of str to pandas.DataFrame
        Atlas tables by name. The mu atlas's mu = 1 row and the torque-ratio atlas's
        ratio-1 row are the same problems, solved from different neighbours.

    Returns
    -------
    str
        Empty when no two atlases share a point.
    """
    names = sorted(tables)
    rows = []
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            for r in _atlas_vs_sweeps(tables[a], tables[b]):
                rows.append([f"{a} against {b}", *r])
    if not rows:
        return ""
    head = ["atlases", "row"] + [h.format("first - second") for h in _SHARED_HEAD]
    return "\n".join(
        [
            f"## Points two atlases share (tf to {ATLAS_SWEEP_TOL:g})",
            "",
            "Each atlas continues from its own neighbouring rows, so a shared point may end "
            "on different extremals; the lower tf is the better one found.",
            "",
            _table(head, rows),
            "",
        ]
    )
