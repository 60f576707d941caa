"""The reproduction report: every printed number beside the reproduced one.

:func:`report_markdown` turns the cases and sweeps tables (:mod:`sto.tables`) into a
Markdown report: the printed values of every figure against the reproduced ones with their
differences, the qualitative claims of Figs 4, 10 and 13 checked on the sweeps, the errata
of the printed text, and what is not reproduced and why, with the certificate values. Pure:
DataFrames in, text out.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

__all__ = ["report_markdown", "compare_case", "check_claims", "ERRATA", "CLAIMED_REGIMES"]

#: Known errata of the printed text (shared/paper/README.md, "Known errata")
ERRATA = (
    (
        "mu",
        "The text says mu = m/M; Eqs (1)-(2) are a Lagrangian derivation only with mu = M/m "
        "(tip mass over link mass): their denominator 7/36 + 2/3 mu + (mu + 1/2)^2 "
        "sin^2(theta_e) is the determinant of the mass matrix [[4/3 + mu, (1/2 + mu) cos], "
        "[(1/2 + mu) cos, 1/3 + mu]]. This also fits 'larger tip mass (mu = 2)' and "
        "'20% slower'.",
        "`sto.model` (module docstring; `mass_matrix`)",
    ),
    (
        "Eq. (5)",
        "Printed with cos(theta_e(tf)) and sin(theta_e(tf)); the geometric distance and the "
        "worked example D/L = 3.6955 (theta_s(tf) = 135 deg, theta_e(tf) = 0) need the "
        "absolute angle of the outer link, theta_s(tf) + theta_e(tf).",
        "`sto.model.distance`, `sto.problems.GivenDistance.terminal`",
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


def report_markdown(
    cases: pd.DataFrame,
    sweeps: pd.DataFrame,
    meta: Mapping[str, str] | None = None,
    tolerance: float = 0.01,
) -> str:
    """The Markdown report of the cases and sweeps tables.

    ``meta`` is the file metadata of the cases table (package version, config hash);
    ``tolerance`` the largest |reproduced - printed| counted as reproduced (the printed
    values have two decimals).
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

    # figures
    lines += ["## Figures", ""]
    from .cli_pipeline import FIGURE_NAMES

    lines += [f"- [{n}]({n}.png) ([PDF]({n}.pdf))" for n in FIGURE_NAMES]
    lines.append("")
    return "\n".join(lines)
