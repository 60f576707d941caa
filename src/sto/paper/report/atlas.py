"""The report of the regime atlas (:mod:`sto.arm.atlas`; ``sto atlas report``): one section
per atlas, and the points two atlases share."""

from __future__ import annotations

from collections.abc import Mapping

import pandas as pd

from sto.arm.atlas import SINGULAR_SAME_TF
from sto.core.constants import SAME_SOLUTION_TF
from sto.paper.report.format import (
    _table,
)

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


def _path_text(v: float) -> str:
    """A tf difference between two solves of one point reached on different paths (other
    starts, other RK4 grids): below :data:`SAME_SOLUTION_TF` it is the solves' own
    precision (their grids and convergence: ~1e-9, other on another machine), printed as
    the bound ``< 1e-07``."""
    if v != v:
        return "-"
    return f"< {SAME_SOLUTION_TF:.0e}" if abs(v) < SAME_SOLUTION_TF else f"{v:+.1e}"


def _atlas_vs_sweeps(df: pd.DataFrame, sweeps: pd.DataFrame) -> list[list[str]]:
    """Per shared row: the points, how many agree to ATLAS_SWEEP_TOL in the optimum's tf
    (the singular form's where resolved), the largest difference, the lowest atlas -
    sweep, and the largest difference of the bang-bang tf where neither side resolved a
    singular arc (where one did, the bang-bang tf is one of an arc's approximations, which
    the path that found it chooses: issue 30). Differences below SAME_SOLUTION_TF are
    bounds (:func:`_path_text`)."""
    keys = ["mu", "us_max", "ue_max", "D"]
    a = df.assign(best=_optimum(df), **{k: df[k].round(9) for k in keys})
    s = sweeps.assign(best=_optimum(sweeps), **{k: sweeps[k].round(9) for k in keys})
    m = a.merge(s[keys + ["tf", "best"]], on=keys, suffixes=("", "_sweep"))
    out = []
    for (mu, us, ue), g in m.groupby(["mu", "us_max", "ue_max"]):
        diff = (g["best"] - g["best_sweep"]).abs()
        n_ok = int((diff <= ATLAS_SWEEP_TOL).sum())
        worst = g.loc[diff.idxmax()]
        regular = (g["best"] == g["tf"]) & (g["best_sweep"] == g["tf_sweep"])
        bb = (g["tf"] - g["tf_sweep"]).abs()[regular]
        out.append(
            [
                f"mu = {mu:g}, us_max = {us:g}, ue_max = {ue:g}",
                str(len(g)),
                f"{n_ok}/{len(g)}",
                # where the largest difference is the solves' precision, so is its
                # place: not shown
                _path_text(diff.max()).lstrip("+")
                + ("" if diff.max() < SAME_SOLUTION_TF else f" (D = {worst['D']:g})"),
                _path_text(float((g["best"] - g["best_sweep"]).min())),
                _path_text(float(bb.max())).lstrip("+") if len(bb) else "-",
            ]
        )
    return out


_SHARED_HEAD = [
    "shared D",
    "agree",
    "max abs diff",
    "min {}",
    "bang-bang tf, no singular arc: max abs diff",
]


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
        boundaries with their type and evidence, the rows shared with the sweeps, and
        where the solve times are (not here: reruns are byte-identical).
    """
    axis = str(df["axis"].iloc[0])
    name = str(df["atlas"].iloc[0])
    lines = _atlas_intro(df, axis, name, figure)
    lines += ["", "### Regions", ""]
    lines.append(_regions_table(df, axis))
    lines += ["", "### Boundaries (bisection in D to 1e-3, both branches followed)", ""]
    lines += _boundary_lines(boundaries, axis)
    if sweeps is not None and not sweeps.empty:
        lines += _shared_with_sweeps_lines(df, sweeps)
    lines += [
        "",
        "Solve times are not part of this report (reruns are byte-identical); they are in "
        "the job logs and in benchmarks/RESULTS.md.",
        "",
    ]
    return "\n".join(lines)


def _atlas_intro(df: pd.DataFrame, axis: str, name: str, figure: str | None) -> list[str]:
    """The section's title and its paragraph on the grid, the certified extremals and the
    singular arcs resolved, with the link to the figure."""
    from sto.core.status import is_extremal

    conv = df["status"].map(is_extremal)
    lines = [f"## Atlas `{name}`: D x {axis}", ""]
    lines.append(
        f"{df['row_value'].nunique()} rows ({axis} = {df['row_value'].min():g} to "
        f"{df['row_value'].max():g}) x {df['D'].nunique()} distances (D = {df['D'].min():g} "
        f"to {df['D'].max():g}): {len(df)} points, {int(conv.sum())} certified extremals "
        f"(Eqs 15-21), {int((df['origin'] != 'row').sum())} improved by continuation from a "
        f"neighbouring row. Each point is the fastest extremal found (global only as "
        f"evidence; of two bang-bang approximations of one singular arc, within "
        f"{SINGULAR_SAME_TF:g} in tf, the one its row found); the status column carries the "
        f"second-order verdict where the table has it."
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
    return lines


def _regions_table(df: pd.DataFrame, axis: str) -> str:
    """One row per regime: points, ranges of the row value, D and tf, what the arm does."""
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
    return _table(["regime", "points", axis, "D", "tf", "what the arm does"], rows)


def _boundary_lines(boundaries: pd.DataFrame, axis: str) -> list[str]:
    """The located boundaries: their types, what each type means, and one row each."""
    if boundaries.empty:
        return ["No regime changes between neighbouring grid points."]
    counts = boundaries["kind"].value_counts().to_dict()
    lines = [
        "Types: "
        + ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
        + ". kink: both branches exist on both sides and cross (tf continuous, slope "
        "jumps); jump: the best tf changes across the bracket by more than 5e-4 and "
        "does not shrink with it; continuous: one family whose structure changes. "
        "tf columns: low-D branch / high-D branch, at D_lo and at D_hi; each side's own "
        "is the fastest solution found there (nan: the branch does not converge there)."
    ]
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
    lines.append(_table([axis, "regimes", "D", "type", "tf at D_lo", "tf at D_hi", "jump"], brows))
    return lines


def _shared_with_sweeps_lines(df: pd.DataFrame, sweeps: pd.DataFrame) -> list[str]:
    """The rows the atlas shares with the sweeps, compared (:func:`_atlas_vs_sweeps`);
    empty where they share none."""
    comp = _atlas_vs_sweeps(df, sweeps)
    if not comp:
        return []
    lines = ["", f"### Rows shared with the sweeps (tf to {ATLAS_SWEEP_TOL:g})", ""]
    lines.append(
        "Compared: the optimum's tf, the singular form's where a singular arc was "
        'resolved on either side (Section "Singular arcs, resolved" of REPORT.md), '
        "else the bang-bang tf. The last column compares the bang-bang tf alone where "
        "neither side resolved a singular arc (where one did, the bang-bang tf is one "
        "of the arc's approximations, chosen by the path that found it). Differences "
        f"below {SAME_SOLUTION_TF:.0e} are the solves' own precision (other starts, "
        "other grids) and are printed as that bound."
    )
    lines.append("")
    head = ["row"] + [h.format("atlas - sweep") for h in _SHARED_HEAD]
    lines.append(_table(head, comp))
    return lines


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
