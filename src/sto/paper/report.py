"""The reproduction report: every printed number beside the reproduced one.

:func:`report_markdown` turns the cases and sweeps tables (:mod:`sto.io.tables`) into a
Markdown report: the printed values of every figure against the reproduced ones with their
differences, the qualitative claims of Figs 4, 10 and 13 checked on the sweeps, the errata
of the printed text, and what is not reproduced and why, with the certificate values; with
the cross-check table (:mod:`sto.paper.crosscheck`) also every case against direct collocation,
each discrepancy explained from the data or said to be unexplained. Pure: DataFrames in,
text out.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

__all__ = [
    "report_markdown",
    "compare_case",
    "check_claims",
    "crosscheck_section",
    "no_guess_section",
    "sweep_link_section",
    "explain_crosscheck",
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
        "`sto.arm.model.distance`, `sto.arm.problems.GivenDistance.terminal`",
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


def _sci(v) -> str:
    return f"{float(v):.1e}" if _present(v) else "-"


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
def compare_case(row: Mapping, tolerance: float) -> list[dict]:
    """Printed against reproduced values of one case row.

    One dict per quantity (``tf``, ``theta_e0``, ``ts[j]``, ``te[j]``) with ``printed``,
    ``reproduced``, ``difference`` (reproduced - printed) and ``ok`` (|difference| <=
    ``tolerance``; None where nothing is printed). Where the printed and reproduced switch
    counts differ there is one ``n_ts`` / ``n_te`` row instead of per-switch rows.
    """
    out = []

    def add(q, printed, reproduced):
        diff = None
        ok = None
        if _present(printed) and _present(reproduced):
            diff = float(reproduced) - float(printed)
            ok = abs(diff) <= tolerance
        out.append(
            {
                "quantity": q,
                "printed": printed,
                "reproduced": reproduced,
                "difference": diff,
                "ok": ok,
            }
        )

    add("tf", row.get("tf_printed"), row.get("tf"))
    if _present(row.get("the0_printed")):
        the0 = row.get("theta_e0")
        if not _present(the0) and _present(row.get("the0_deg")):  # fixed end points: given
            the0 = math.radians(float(row["the0_deg"]))
        add("theta_e0 (rad)", row.get("the0_printed"), the0)
    for key in ("ts", "te"):
        printed = row.get(f"{key}_printed")
        repro = [float(v) for v in row.get(key)]
        if not _present(printed):
            out.append(
                {
                    "quantity": key,
                    "printed": None,
                    "reproduced": repro,
                    "difference": None,
                    "ok": None,
                }
            )
            continue
        printed = [float(v) for v in printed]
        if len(printed) != len(repro):
            out.append(
                {
                    "quantity": f"n_{key}",
                    "printed": len(printed),
                    "reproduced": len(repro),
                    "difference": len(repro) - len(printed),
                    "ok": False,
                }
            )
            continue
        for j, (p, r) in enumerate(zip(printed, repro, strict=True)):
            add(f"{key}[{j + 1}]", p, r)
    return out


def _fmt_value(v) -> str:
    if isinstance(v, list | tuple | np.ndarray):
        return "[" + ", ".join(f"{float(x):.3f}" for x in v) + "]" if len(v) else "[]"
    if isinstance(v, int | np.integer):
        return str(int(v))
    return _num(v, ".4f") if _present(v) else "not printed"


def _verdict(ok) -> str:
    return "-" if ok is None else ("yes" if ok else "**no**")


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


def check_claims(sweeps: pd.DataFrame, cases: pd.DataFrame) -> list[dict]:
    """The qualitative claims of the text checked on the certified sweep points and cases.

    One dict per claim: ``claim``, ``text`` (what the paper says), ``reproduced`` and
    ``verdict`` ("consistent", "**inconsistent**" or "not computed (...)").
    """
    out = []
    certified = sweeps[sweeps["converged"].astype(bool)] if len(sweeps) else sweeps
    s1 = _set(certified, 1.0, 1.0)
    s2 = _set(certified, 2.0, 1.0)
    s3 = _set(certified, 1.0, 0.5)
    step = float(np.min(np.diff(s1["D"]))) if len(s1) > 1 else 0.1

    for reg, lo, hi, text in CLAIMED_REGIMES:
        inside = s1[(s1["D"] >= lo - 1e-9) & (s1["D"] <= hi + 1e-9)]
        found = s1[s1["regime"] == reg]["D"]
        if inside.empty:
            verdict = "not computed (no sweep point in this range)"
            agree = "-"
        else:
            k = int((inside["regime"] == reg).sum())
            agree = f"{k} of {len(inside)} points in range"
            verdict = "consistent" if k == len(inside) else "**inconsistent**"
        out.append(
            {
                "claim": f"Fig. 4 regime '{reg}' for D/L {lo:.1f}-{hi:.1f}",
                "text": text,
                "reproduced": f"found at D/L {_ranges(found, step)}; {agree}",
                "verdict": verdict,
            }
        )

    t27, t39 = _tf_at(s1, 2.7), _tf_at(s1, 3.9)
    if t27 is None or t39 is None:
        out.append(
            {
                "claim": "Fig. 4: tf decreases along the symmetric regime",
                "text": "3.09 at D/L = 2.7 down to 2.91 at 3.9",
                "reproduced": "-",
                "verdict": "not computed (D/L = 2.7 or 3.9 not in the sweep)",
            }
        )
    else:
        out.append(
            {
                "claim": "Fig. 4: tf decreases along the symmetric regime",
                "text": "3.09 at D/L = 2.7 down to 2.91 at 3.9",
                "reproduced": f"{t27:.4f} at 2.7, {t39:.4f} at 3.9",
                "verdict": "consistent" if t39 < t27 else "**inconsistent**",
            }
        )

    for label, sa, sb, target, text, dmax in (
        ("Fig. 10: tf(mu = 2) / tf(mu = 1)", s1, s2, MU2_RATIO, "about 20% higher", None),
        (
            "Fig. 13: tf(us = 0.5) / tf(us = 1), D/L <= 3.8",
            s1,
            s3,
            US05_RATIO,
            "only about 5% higher up to D/L = 3.8",
            3.8,
        ),
    ):
        r = _ratio(sa, sb) if len(sa) and len(sb) else pd.DataFrame()
        if dmax is not None and len(r):
            r = r[r["D"] <= dmax + 1e-9]
        if r.empty:
            out.append(
                {
                    "claim": label,
                    "text": text,
                    "reproduced": "-",
                    "verdict": "not computed (no common D/L)",
                }
            )
            continue
        mean = float(r["ratio"].mean())
        out.append(
            {
                "claim": label,
                "text": text,
                "reproduced": f"mean {mean:.3f} (min {r['ratio'].min():.3f}, max "
                f"{r['ratio'].max():.3f}) over {len(r)} D/L values",
                "verdict": "consistent"
                if abs(mean - target) <= RATIO_SLACK
                else "**inconsistent**",
            }
        )

    r = _ratio(s1, s3) if len(s1) and len(s3) else pd.DataFrame()
    above = r[r["D"] > 3.8 + 1e-9] if len(r) else r
    below = r[r["D"] <= 3.8 + 1e-9] if len(r) else r
    if above.empty or below.empty:
        out.append(
            {
                "claim": "Fig. 13: us = 0.5 considerably slower above D/L = 3.8",
                "text": "final times increase considerably above 3.8",
                "reproduced": "-",
                "verdict": "not computed (no D/L on both sides of 3.8)",
            }
        )
    else:
        out.append(
            {
                "claim": "Fig. 13: us = 0.5 considerably slower above D/L = 3.8",
                "text": "final times increase considerably above 3.8",
                "reproduced": f"ratio {above['ratio'].max():.3f} above 3.8 against mean "
                f"{below['ratio'].mean():.3f} below",
                "verdict": "consistent"
                if above["ratio"].max() > below["ratio"].mean() + RATIO_SLACK
                else "**inconsistent**",
            }
        )

    by = {r["figure"]: r for _, r in cases.iterrows()}
    if "3a" in by and "3b" in by:
        save = 1.0 - by["3b"]["tf"] / by["3a"]["tf"]
        out.append(
            {
                "claim": "Fig. 3: saving of 3b over 3a",
                "text": "26% (3.99 against 2.95); about 30% in the summary",
                "reproduced": f"{100 * save:.1f}% ({by['3a']['tf']:.4f} against "
                f"{by['3b']['tf']:.4f})",
                "verdict": "consistent" if abs(save - 0.26) <= 0.02 else "**inconsistent**",
            }
        )
    if "11" in by and "12" in by:
        t11, t12 = float(by["11"]["tf"]), float(by["12"]["tf"])
        out.append(
            {
                "claim": "Figs 11-12: two local minima at mu = 2, D/L = 3.8",
                "text": "Fig. 12 (3.57) slightly faster than Fig. 11 (3.58)",
                "reproduced": f"Fig. 12 {t12:.4f}, Fig. 11 {t11:.4f}",
                "verdict": "consistent" if t12 < t11 else "**inconsistent**",
            }
        )
    out.append(
        {
            "claim": "Halving both bounds raises tf by sqrt(2)",
            "text": "a factor of sqrt(2) (41%)",
            "reproduced": "exact identity of time scaling (t -> sqrt(2) t); not recomputed",
            "verdict": "consistent",
        }
    )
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
    if diff > 0 and chosen.startswith("local minimum") and abs(row["tf_sto"] - warm) <= AGREE_TOL:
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


def crosscheck_section(crosscheck: pd.DataFrame, meta: Mapping[str, str] | None = None) -> list:
    """Lines of the report's "Cross-check by direct collocation" section."""
    from sto.paper.crosscheck import AGREE_TOL, FLAG_TOL

    meta = dict(meta or {})
    Ns = sorted({int(n) for n in crosscheck["N"]}) if len(crosscheck) else []
    N_txt = ", ".join(map(str, Ns)) or meta.get("N", "?")
    lines = [
        "## Cross-check by direct collocation",
        "",
        f"Every case and {_every(meta.get('sweep_every'))} sweep point solved again by direct "
        "transcription (`sto.arm.collocation`: the arm re-implemented in CasADi, multiple "
        f"shooting with RK4, piecewise constant controls on N = {N_txt} intervals, IPOPT), "
        "from the STO record (warm) and from the default multistart; the better is kept. "
        "Its mesh error is |tf_N - tf_2N| (mesh "
        f"{meta.get('mesh_error_method', 'doubling')}). A converged transcription is a "
        "feasible control up to its integration error, so its tf bounds the continuous "
        "minimum of its local minimum from above; a row is flagged where collocation is "
        f"lower than STO by more than its mesh error + {FLAG_TOL:g}. No row is left out. "
        "Figure: [crosscheck.png](crosscheck.png) ([PDF](crosscheck.pdf)).",
        "",
    ]
    cases = crosscheck[crosscheck["figure"].notna()].copy()
    cases = cases.iloc[
        sorted(range(len(cases)), key=lambda i: _figure_key(cases["figure"].iloc[i]))
    ]
    sweeps = crosscheck[crosscheck["figure"].isna()].sort_values(["mu", "us_max", "ue_max", "D"])
    if len(cases):
        lines += [
            _table(
                ["Fig.", "D/L", "regime", *_CC_HEADER],
                [
                    [r["figure"], _num(r["D"], ".4g"), r["regime"], *_cc_row(r)]
                    for _, r in cases.iterrows()
                ],
            ),
            "",
        ]
        ok = cases[cases["colloc_success"].astype(bool)]
        bad = cases[
            ~cases["colloc_success"].astype(bool)
            | cases["flag_lower"].astype(bool)
            | (cases["diff"].abs() > AGREE_TOL)
        ]
        worst = ok.loc[ok["diff"].abs().idxmax()] if len(ok) else None
        worst_txt = (
            f" The largest |tf_sto - tf_colloc| is {abs(float(worst['diff'])):.1e} (Fig. "
            f"{worst['figure']})."
            if worst is not None
            else ""
        )
        if bad.empty:
            lines += [
                f"**Agreement.** Every printed case agrees: |tf_sto - tf_colloc| <= "
                f"{AGREE_TOL:g} at N = {N_txt}, and collocation is never lower than STO by "
                f"more than {FLAG_TOL:g}.{worst_txt}",
                "",
            ]
        else:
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
            lines.append("")
    if len(sweeps):
        ok = sweeps[sweeps["colloc_success"].astype(bool)]
        n_agree = int((ok["diff"].abs() <= AGREE_TOL).sum())
        n_flag = int(sweeps["flag_lower"].astype(bool).sum())
        n_fail = len(sweeps) - len(ok)
        lines += [
            f"Sweep points: {len(sweeps)} checked; {n_agree} agree within {AGREE_TOL:g}, "
            f"{n_flag} flagged, {n_fail} without a converged collocation"
            + (f"; largest |tf_sto - tf_colloc| = {ok['diff'].abs().max():.1e}" if len(ok) else "")
            + ".",
            "",
            _table(
                ["mu", "us_max", "ue_max", "D/L", "regime", *_CC_HEADER],
                [
                    [
                        f"{r['mu']:g}",
                        f"{r['us_max']:g}",
                        f"{r['ue_max']:g}",
                        _num(r["D"], ".2f"),
                        r["regime"],
                        *_cc_row(r),
                    ]
                    for _, r in sweeps.iterrows()
                ],
            ),
            "",
        ]
        bad = sweeps[
            ~sweeps["colloc_success"].astype(bool)
            | sweeps["flag_lower"].astype(bool)
            | (sweeps["diff"].abs() > AGREE_TOL)
        ]
        lines += [
            f"- D/L = {float(r['D']):.2f}, mu = {r['mu']:g}, us_max = {r['us_max']:g} "
            f"(tf_sto - tf_colloc = {float(r['diff']):+.1e}): {explain_crosscheck(r)}."
            for _, r in bad.iterrows()
        ]
        if len(bad):
            lines.append("")
    if meta.get("skipped"):
        lines += [f"Not cross-checked (no standard problem): {meta['skipped']}.", ""]
    return lines


# -- the report --------------------------------------------------------------------------------
def _not_reproduced(cases: pd.DataFrame, tolerance: float) -> list[list[str]]:
    rows = []
    for _, r in cases.iterrows():
        reasons = []
        if not bool(r["converged"]):
            reasons.append(f"not certified ({r['status']})")
        if _present(r.get("tf_printed")) and abs(r["tf"] - r["tf_printed"]) > tolerance:
            reasons.append(f"tf off by {r['tf'] - r['tf_printed']:+.4f}")
        for key in ("ts", "te"):
            p = r.get(f"{key}_printed")
            if _present(p) and len(p) != len(r[key]):
                reasons.append(f"{len(r[key])} {key} switches, {len(p)} printed")
            elif _present(p):
                off = float(np.max(np.abs(np.asarray(r[key], float) - np.asarray(p, float))))
                if off > tolerance:
                    reasons.append(f"{key} off by up to {off:.3f}")
        if not _present(r.get("tf_printed")) or r["problem"] not in (
            "given_distance",
            "fixed_endpoints",
        ):
            reasons.append("no printed case to compare")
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
        "among the search's distinct minima). These are certified local minima (the "
        "necessary conditions of Eqs 10-21 pass); global only as far as the starts reach.",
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


def report_markdown(
    cases: pd.DataFrame,
    sweeps: pd.DataFrame,
    meta: Mapping[str, str] | None = None,
    tolerance: float = 0.01,
    crosscheck: pd.DataFrame | None = None,
    crosscheck_meta: Mapping[str, str] | None = None,
) -> str:
    """The Markdown report of the cases and sweeps tables.

    ``meta`` is the file metadata of the cases table (package version, config hash);
    ``tolerance`` the largest |reproduced - printed| counted as reproduced (the printed
    values have two decimals); ``crosscheck`` (optional) the table of ``sto crosscheck``
    (:data:`sto.io.tables.CROSSCHECK_SCHEMA`) with its file metadata ``crosscheck_meta``: adds
    the section "Cross-check by direct collocation".
    """
    meta = dict(meta or {})
    cases = cases.copy()
    cases = cases.iloc[
        sorted(range(len(cases)), key=lambda i: _figure_key(cases["figure"].iloc[i]))
    ]
    lines = [
        "# Reproduction report: Meier & Bryson (1990)",
        "",
        'E.-B. Meier and A. E. Bryson Jr., "Efficient Algorithm for Time-Optimal Control of a '
        'Two-Link Manipulator", J. Guidance, Control, and Dynamics, 1990.',
        "",
        f"Generated by `sto report` (sto {meta.get('sto_version', '?')}, config hash "
        f"`{meta.get('config_hash', '') or '-'}`); do not edit. Times in "
        "1/sqrt(Tmax/(m L^2)), D in link lengths, theta_e0 in rad. A printed value counts as "
        f"reproduced when |reproduced - printed| <= {tolerance:g} (the paper prints two "
        "decimals).",
        "",
    ]

    # summary
    n_ok = n_cmp = 0
    per_case = {}
    for _, r in cases.iterrows():
        comp = compare_case(r, tolerance)
        per_case[r["figure"]] = comp
        for c in comp:
            if c["ok"] is not None:
                n_cmp += 1
                n_ok += bool(c["ok"])
    n_conv = int(cases["converged"].sum()) if len(cases) else 0
    s_conv = int(sweeps["converged"].sum()) if len(sweeps) else 0
    lines += [
        "## Summary",
        "",
        f"- printed trajectories: {len(cases)}; certified optimal (Pontryagin certificate "
        f"passed): {n_conv}",
        f"- printed numbers compared: {n_cmp}; reproduced within {tolerance:g}: {n_ok}",
        f"- sweep points: {len(sweeps)}; certified: {s_conv}",
    ]
    if crosscheck is not None:
        n_flag = int(crosscheck["flag_lower"].astype(bool).sum()) if len(crosscheck) else 0
        n_ok = int(crosscheck["colloc_success"].astype(bool).sum()) if len(crosscheck) else 0
        lines.append(
            f"- cross-checked by direct collocation: {len(crosscheck)} records, {n_ok} "
            f"converged, {n_flag} flagged (collocation lower than STO; see below)"
        )
    lines += [
        "",
    ]

    # printed values
    lines += ["## Printed against reproduced values", ""]
    rows = []
    for fig, comp in per_case.items():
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
                    _verdict(c["ok"]),
                ]
            )
    lines += [
        _table(["Fig.", "quantity", "printed", "reproduced", "difference", "reproduced?"], rows),
        "",
    ]
    lines += no_guess_section(cases, tolerance)
    rows = [
        [
            r["figure"],
            r["problem"],
            r["regime"],
            r["status"],
            *(_sci(r.get(c)) for c in _CERT_COLUMNS),
            int(r["iterations"]),
            f"{float(r['seconds']):.2f}",
        ]
        for _, r in cases.iterrows()
    ]
    lines += [
        "Certificates of the cases (Eqs 15-21):",
        "",
        _table(
            [
                "Fig.",
                "problem",
                "regime",
                "status",
                "|Psi|",
                "Eq. (21) violation",
                "H spread",
                "max |H|",
                "iterations",
                "seconds",
            ],
            rows,
        ),
        "",
    ]

    # claims
    lines += ["## Qualitative claims (Figs 3, 4, 10-13)", ""]
    claims = check_claims(sweeps, cases)
    lines += [
        _table(
            ["claim", "the paper", "reproduced", "verdict"],
            [[c["claim"], c["text"], c["reproduced"], c["verdict"]] for c in claims],
        ),
        "",
    ]

    # errata
    lines += [
        "## Errata of the printed text",
        "",
        'From the list in `shared/paper/README.md` ("Known errata of the printed text"); the '
        "reproduction uses the corrected forms.",
        "",
    ]
    for k, (what, text, where) in enumerate(ERRATA, start=1):
        lines.append(f"{k}. **{what}.** {text} Where: {where}.")
    lines.append("")

    # not reproduced
    lines += ["## Not reproduced, and why", ""]
    rows = _not_reproduced(cases, tolerance)
    if rows:
        lines += [
            _table(
                [
                    "Fig.",
                    "why",
                    "|Psi|",
                    "Eq. (21) violation",
                    "H spread",
                    "max |H|",
                    "singular-arc candidates",
                    "the paper's note",
                ],
                rows,
            ),
            "",
        ]
    else:
        lines += ["Every printed case is reproduced and certified.", ""]
    bad = sweeps[~sweeps["converged"].astype(bool)] if len(sweeps) else sweeps
    if len(bad):
        lines += [
            "Sweep points without a passed certificate:",
            "",
            _table(
                [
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
                ],
                [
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
                ],
            ),
            "",
        ]
    else:
        lines += ["Every sweep point is certified.", ""]

    if crosscheck is not None:
        lines += crosscheck_section(crosscheck, crosscheck_meta)

    # figures
    lines += ["## Figures", ""]
    from sto.paper.catalog import FIGURE_NAMES

    lines += [f"- [{n}]({n}.png) ([PDF]({n}.pdf))" for n in FIGURE_NAMES]
    lines.append("")
    return "\n".join(lines)
