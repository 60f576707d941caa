"""The paper's qualitative claims (Figs 3, 4, 10-13), checked on the sweeps and cases.

Every verdict is computed; the one computation is the sqrt(2) identity of time scaling
(:func:`sqrt2_ratios`, two warm solves per case), so that no verdict is written by hand.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from sto.arm.spec import ProblemKind
from sto.paper.report.format import (
    _present,
    _table,
)

# -- what the paper claims, and the tolerance each claim is judged at ---------------------------
# One home for both the report's verdicts (check_claims) and tests/regression/test_claims.py.

#: The four regimes of Fig. 4 as the text states them (mu = 1, us = ue = 1): (lo, hi) D/L
CLAIMED_REGIMES = (
    ("one_switch", 0.0, 1.4, "elbow near tf/3, shoulder near tf/2"),
    ("two_shoulder", 1.5, 2.0, "elbow as before, two shoulder switches"),
    ("singular", 2.1, 2.6, "singular shoulder arcs, ~1% tf spread"),
    ("symmetric", 2.7, 4.0, "controls symmetric about tf/2, tf decreasing with D"),
)
#: Fig. 4: "the final times actually decrease" along the symmetric regime, from tf at the
#: first D/L (3.09 at 2.7) to tf at the second (2.91 at 3.9)
SYMMETRIC_DECREASE = (2.7, 3.9)
RATIO_SLACK = 0.05  # a ratio within this of the text's counts as consistent
US05_D_MAX = 3.8  # Fig. 13: "up to D = 3.8"; above it the weak shoulder is considerably slower
FIG3_SAVING = 0.26  # "26%": 1 - 2.95 / 3.99 (Fig. 3)
FIG3_SAVING_SLACK = 0.02
SQRT2_TOL = 2e-8  # the identity is exact; the two solves' RK4 grids differ (~1e-8)


@dataclass(frozen=True)
class RatioClaim:
    """A claim that tf of one sweep set is about ``target`` times tf of the reference set
    (mu = 1, us_max = ue_max = 1), on the D/L the two share up to ``d_max``.

    It holds where the mean ratio is within ``slack`` of ``target`` (:meth:`holds`).
    """

    claim: str
    text: str
    mu: float
    us_max: float
    target: float
    slack: float = RATIO_SLACK
    d_max: float | None = None

    def holds(self, mean_ratio: float) -> bool:
        """Whether a mean ratio tf(set) / tf(reference) is consistent with the text."""
        return abs(mean_ratio - self.target) <= self.slack


#: Fig. 10: the larger tip mass is "about 20% higher"
MU2_SLOWER = RatioClaim("Fig. 10: tf(mu = 2) / tf(mu = 1)", "about 20% higher", 2.0, 1.0, 1.20)
#: Fig. 13: half the shoulder torque is "only about 5% higher ... up to D = 3.8"
US05_SLOWER = RatioClaim(
    "Fig. 13: tf(us = 0.5) / tf(us = 1), D/L <= 3.8",
    "only about 5% higher up to D/L = 3.8",
    1.0,
    0.5,
    1.05,
    d_max=US05_D_MAX,
)


def considerably_slower(above_max: float, below_mean: float) -> bool:
    """Fig. 13 above :data:`US05_D_MAX`: the largest ratio tf(us = 0.5) / tf(us = 1) there
    exceeds the mean ratio up to it by more than :data:`RATIO_SLACK`."""
    return above_max > below_mean + RATIO_SLACK


def sqrt2_holds(ratio: float) -> bool:
    """Whether tf(bounds / 2) / tf(bounds) is sqrt(2) to :data:`SQRT2_TOL` (time scaling)."""
    return abs(ratio - math.sqrt(2.0)) <= SQRT2_TOL


D_KEY_DECIMALS = 6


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
    d_from, d_to = SYMMETRIC_DECREASE
    t_from, t_to = _tf_at(s1, d_from), _tf_at(s1, d_to)
    if t_from is None or t_to is None:
        why = f"not computed (D/L = {d_from:g} or {d_to:g} not in the sweep)"
        return _claim(claim, text, "-", why)
    rep = f"{t_from:.4f} at {d_from:g}, {t_to:.4f} at {d_to:g}"
    return _claim(claim, text, rep, t_to < t_from)


def _ratio_claim(s1: pd.DataFrame, sb: pd.DataFrame, c: RatioClaim) -> dict:
    """The mean of tf(sb) / tf(s1) over their common D/L (up to ``c.d_max``) against ``c``."""
    r = _ratio(s1, sb) if len(s1) and len(sb) else pd.DataFrame()
    if c.d_max is not None and len(r):
        r = r[r["D"] <= c.d_max + 1e-9]
    if r.empty:
        return _claim(c.claim, c.text, "-", "not computed (no common D/L)")
    mean = float(r["ratio"].mean())
    rep = (
        f"mean {mean:.3f} (min {r['ratio'].min():.3f}, max {r['ratio'].max():.3f}) "
        f"over {len(r)} D/L values"
    )
    return _claim(c.claim, c.text, rep, c.holds(mean))


def _considerably_slower_claim(s1: pd.DataFrame, s3: pd.DataFrame) -> dict:
    """Fig. 13: tf(us = 0.5) / tf(us = 1) above :data:`US05_D_MAX` against below it."""
    d = f"{US05_D_MAX:g}"
    r = _ratio(s1, s3) if len(s1) and len(s3) else pd.DataFrame()
    above = r[r["D"] > US05_D_MAX + 1e-9] if len(r) else r
    below = r[r["D"] <= US05_D_MAX + 1e-9] if len(r) else r
    claim = f"Fig. 13: us = 0.5 considerably slower above D/L = {d}"
    text = f"final times increase considerably above {d}"
    if above.empty or below.empty:
        return _claim(claim, text, "-", f"not computed (no D/L on both sides of {d})")
    above_max, below_mean = above["ratio"].max(), below["ratio"].mean()
    rep = f"ratio {above_max:.3f} above {d} against mean {below_mean:.3f} below"
    return _claim(claim, text, rep, considerably_slower(above_max, below_mean))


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
    from sto.arm.guess import ArmGuess
    from sto.arm.model import TwoLinkArm
    from sto.arm.problems import GivenDistance

    out = []
    for _, r in cases.iterrows():
        if r["problem"] != ProblemKind.GIVEN_DISTANCE or r["regime"] == "singular":
            continue
        if not bool(r["converged"]) or not _present(r.get("D")):
            continue
        g = ArmGuess.from_record(r)
        tf = []
        for scale in (1.0, 0.5):
            k = 1.0 / math.sqrt(scale)  # t -> t / sqrt(scale) maps the guess, not the answer
            guess = ArmGuess(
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
    s2 = _set(certified, MU2_SLOWER.mu, MU2_SLOWER.us_max)
    s3 = _set(certified, US05_SLOWER.mu, US05_SLOWER.us_max)
    out = _regime_claims(s1)
    out.append(_symmetric_decrease_claim(s1))
    out.append(_ratio_claim(s1, s2, MU2_SLOWER))
    out.append(_ratio_claim(s1, s3, US05_SLOWER))
    out.append(_considerably_slower_claim(s1, s3))
    out += _case_claims(cases)
    out.append(_sqrt2_claim(cases))
    return out


def _claims_section(claims: Sequence[Mapping]) -> list[str]:
    rows = [[c["claim"], c["text"], c["reproduced"], c["verdict"]] for c in claims]
    return [
        "## Qualitative claims (Figs 3, 4, 10-13)",
        "",
        _table(["claim", "the paper", "reproduced", "verdict"], rows),
        "",
    ]
