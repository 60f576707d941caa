"""Captions of the figures in Snakemake's HTML report (``snakemake --report report.html``).

One reStructuredText caption per figure of :data:`sto.paper.catalog.FIGURES` and for the
cross-check figure: what the paper's figure shows, what is reproduced and from what, and
the printed numbers beside ours (:func:`sto.paper.report.compare_case` for the cases, the
computed claims of :func:`sto.paper.report.check_claims` for the sweeps). ``sto report
--captions-dir`` writes them; the workflow's figure rules point their ``report(...)``
captions at them. DataFrames in, text out.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import pandas as pd

from sto.paper.catalog import CROSSCHECK_FIGURE, FIGURES, Figure, case_id
from sto.paper.report import LAST_DIGIT_TOL, ROUNDS_TOL, compare_case, identified_figures

__all__ = ["figure_captions", "rst_table"]

#: which claims of check_claims belong to each sweep figure (by the claim's first words)
_CLAIM_PREFIX = {"fig04": "Fig. 4", "fig10": "Fig. 10", "fig13": "Fig. 13"}


def rst_table(header: Sequence[str], rows: Sequence[Sequence]) -> list[str]:
    """A reStructuredText ``list-table`` (no column widths to keep in step).

    Parameters
    ----------
    header : sequence of str
        Column names.
    rows : sequence of sequences
        Cell values, one sequence per row, as many cells as ``header``.

    Returns
    -------
    list of str
        The directive's lines.
    """
    out = [".. list-table::", "   :header-rows: 1", ""]
    for row in (header, *rows):
        out += [f"   {'*' if j == 0 else ' '} - {_cell(c)}" for j, c in enumerate(row)]
    return out + [""]


def _cell(v) -> str:
    text = str(v).replace("\n", " ").replace("*", r"\*").replace("|", r"\|")
    return text or "-"


def _number(v, fmt: str = ".4f") -> str:
    if isinstance(v, list | tuple):
        return ", ".join(format(float(x), ".3f") for x in v) or "none"
    if isinstance(v, int):
        return str(v)
    try:
        return format(float(v), fmt)
    except (TypeError, ValueError):
        return "not printed"


def _yes(v) -> str:
    return "-" if v is None else ("yes" if v else "no")


def _case_rows(cases: pd.DataFrame, figures: Sequence[str]) -> list[list[str]]:
    by = {case_id(str(r["figure"])): r for _, r in cases.iterrows()}
    rows = []
    for stem in figures:
        r = by.get(stem)
        if r is None:
            rows.append([stem, "-", "-", "not in the cases table", "-", "-"])
            continue
        for c in compare_case(r):
            diff = c["difference"]
            rows.append(
                [
                    r["figure"],
                    c["quantity"],
                    _number(c["printed"]),
                    _number(c["reproduced"]),
                    "-"
                    if diff is None
                    else (f"{diff:+d}" if isinstance(diff, int) else f"{diff:+.4f}"),
                    f"{_yes(c['rounds'])} / {_yes(c['last_digit'])}"
                    + (f" ({c['note']})" if c["note"] else ""),
                ]
            )
    return rows


def _trajectory_caption(fig: Figure, cases: pd.DataFrame) -> list[str]:
    fitted = identified_figures()
    lines = [
        f"**{fig.title}** (Meier & Bryson 1990).",
        "",
        "The paper's figure shows the time-optimal controls u_s, u_e (bang-bang) and the arm's "
        "motion of this printed case. Reproduced here: the same case solved by Switch Time "
        "Optimization from a Seed guess plus the global search (``sto case``), drawn from "
        "``results/cases.parquet`` and the case's time history (``sto history``); the "
        "status and Pontryagin certificate are in REPORT.md.",
        "",
    ]
    if {case_id(f) for f in fitted} & set(fig.cases):
        lines += [
            "The paper does not state this case: it was identified by fitting these printed "
            "values (``sto.paper.fig15``), so the numbers below are consistent with the "
            "identification, not an independent reproduction.",
            "",
        ]
    header = [
        "Fig.",
        "quantity",
        "printed",
        "ours",
        "ours - printed",
        f"rounds (<= {ROUNDS_TOL:g}) / within one unit (<= {LAST_DIGIT_TOL:g})",
    ]
    return lines + rst_table(header, _case_rows(cases, fig.cases))


def _sweep_caption(fig: Figure, claims: Sequence[Mapping]) -> list[str]:
    prefix = _CLAIM_PREFIX.get(fig.name, fig.title.split(":")[0])
    mine = [c for c in claims if str(c["claim"]).startswith(prefix)]
    lines = [
        f"**{fig.title}** (Meier & Bryson 1990).",
        "",
        "The paper's figure plots the minimum time tf against the given distance D/L. "
        "Reproduced here: every sweep point solved by STO (anchors by the global search, "
        "continuation along every minimum found; ``sto sweep``), drawn from "
        "``results/sweeps.parquet``, with the printed cases marked. The paper's claims on "
        "this figure, checked on the certified points:",
        "",
    ]
    rows = [[c["claim"], c["text"], c["reproduced"], str(c["verdict"]).strip("*")] for c in mine]
    return lines + rst_table(["claim", "the paper", "ours", "verdict"], rows or [["-"] * 4])


def _crosscheck_caption(crosscheck: pd.DataFrame | None) -> list[str]:
    lines = [
        "**Cross-check: STO against direct collocation** (not a figure of the paper).",
        "",
        "Left: the bang-bang controls of Figs 7 and 9 found by STO with the piecewise "
        "constant controls of an independent direct collocation (CasADi + IPOPT) overlaid. "
        "Right: tf of both methods for every cross-checked record, and their difference with "
        "the collocation's mesh error.",
        "",
    ]
    if crosscheck is not None and len(crosscheck):
        ok = crosscheck[crosscheck["colloc_success"].astype(bool)]
        largest = f"{ok['diff'].abs().max():.1e}" if len(ok) else "-"
        rows = [
            [len(crosscheck), len(ok), int(crosscheck["flag_lower"].astype(bool).sum()), largest]
        ]
        lines += rst_table(
            ["records", "collocation converged", "flagged", "largest |tf_sto - tf_colloc|"], rows
        )
    return lines


def figure_captions(
    cases: pd.DataFrame, claims: Sequence[Mapping], crosscheck: pd.DataFrame | None = None
) -> dict[str, str]:
    """The caption of every figure, by file stem (``fig05``, ..., ``crosscheck``).

    Parameters
    ----------
    cases : pandas.DataFrame
        The cases table (:data:`sto.io.tables.CASES_SCHEMA`).
    claims : sequence of mapping
        The computed claims (:func:`sto.paper.report.check_claims`).
    crosscheck : pandas.DataFrame, optional
        The cross-check table, for the numbers of its caption.

    Returns
    -------
    dict of str to str
        reStructuredText per figure: what the paper shows, what is reproduced, the printed
        numbers beside ours.
    """
    out = {}
    for fig in FIGURES:
        lines = _sweep_caption(fig, claims) if fig.sweeps else _trajectory_caption(fig, cases)
        out[fig.name] = "\n".join(lines)
    out[CROSSCHECK_FIGURE] = "\n".join(_crosscheck_caption(crosscheck))
    return out
