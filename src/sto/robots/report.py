"""The robots sections of the report (Markdown): one row per move of the robots table,
every status word as it is, the moves without a certified status listed by name
(:func:`robots_section`); the regime map of a planar arm, its regimes' D ranges, its
boundaries and every point with its status (:func:`regime_map_section`).

Certified means STO's status is ``strict local minimum`` or ``extremal, singular arc
(...)`` (:data:`sto.robots.moves.CERTIFIED`); a move with any other status is reported,
not hidden. "At or below the collocation" compares tf with the collocation's tf on N
intervals warm from STO's answer, allowing its integration error (the collocation's tf is
an upper bound of its local minimum only up to it, :mod:`sto.core.collocation`).
"""

from __future__ import annotations

import pandas as pd

from sto.core.status import residual_text

__all__ = ["robots_section", "regime_map_section", "BELOW_COLLOCATION_TOL"]

BELOW_COLLOCATION_TOL = 1e-6  # tf - tf_collocation at most this: "at or below" (time units)


def _switches(row) -> str:
    return ", ".join(
        f"{j}: {len(s)}" + (f" ({', '.join(f'{t:.4f}' for t in s)})" if len(s) <= 4 else "")
        for j, s in zip(row["joints"], row["switches"], strict=True)
    )


def _singular(row) -> str:
    arcs = zip(row["singular_joints"], row["singular_start"], row["singular_end"], strict=True)
    return ", ".join(f"{j} [{a:.3f}, {b:.3f}]" for j, a, b in arcs) or "-"


def _vs_collocation(row) -> str:
    if not row["collocation_success"]:
        return f"collocation failed ({row['collocation_status']})"
    d = row["tf_collocation_minus_sto"]
    word = "at or below" if d >= -BELOW_COLLOCATION_TOL else "**above**"
    return f"{word} ({d:+.1e})"


def robots_section(df: pd.DataFrame) -> str:
    """The section: a table of the moves and a sentence on the uncertified ones."""
    lines = [
        "## Robots: time-optimal rest-to-rest moves (issue 31)",
        "",
        "Each move solved by `sto.solve(problem)` without a guess, then by direct "
        "collocation warm from STO's answer; mesh error |tf_N - tf_2N|. tf in units T "
        "(`time_unit_s` seconds each).",
        "",
        "| move | robot | joints | tf (T) | tf (s) | status | switches per joint | "
        "singular-arc candidates | collocation tf (N) | STO vs collocation | mesh error | "
        "terminal residual |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in df.sort_values("move").iterrows():
        col = "-" if pd.isna(r["tf_collocation"]) else f"{r['tf_collocation']:.6f}"
        err = "-" if pd.isna(r["mesh_error"]) else f"{r['mesh_error']:.1e}"
        status = r["status"] if r["certified"] else f"{r['status']} (not certified)"
        lines.append(
            f"| {r['move']} | {r['robot']} | {len(r['joints'])} | {r['tf']:.6f} | "
            f"{r['tf_s']:.6f} | {status} | {_switches(r)} | {_singular(r)} | "
            f"{col} ({r['collocation_N']}) | "
            f"{_vs_collocation(r)} | {err} | {residual_text(r['terminal_residual'])} |"
        )
    lines += [
        "",
        "A singular-arc candidate is an interval where the switching function stays near "
        "zero (the certificate's); its switches approximate an arc there, and the status "
        "says whether Eq. (21) still holds between them.",
    ]
    open_ = sorted(df.loc[~df["certified"], "move"])
    lines.append("")
    if open_:
        lines.append(
            f"Not certified ({len(open_)} of {len(df)}): {', '.join(open_)}; their status words "
            "above say what failed or what is only approximated (a singular arc approximated "
            "by switches is not yet resolved for robots)."
        )
    else:
        lines.append(f"Every move ({len(df)}) has a certified status.")
    return "\n".join(lines) + "\n"


_NUMBER_WORDS = {2: "two", 3: "three", 4: "four", 5: "five", 6: "six"}


def _tf(v) -> str:
    return "-" if pd.isna(v) else f"{v:.5f}"


def _regime_runs(pts: pd.DataFrame) -> list[list]:
    """Runs of one regime along the D grid: [regime, D from, D to, points] each."""
    runs: list[list] = []
    for _, r in pts.iterrows():
        g = r["regime"] if r["converged"] else "not converged"
        if runs and runs[-1][0] == g:
            runs[-1][2], runs[-1][3] = r["D"], runs[-1][3] + 1
        else:
            runs.append([g, r["D"], r["D"], 1])
    return runs


def regime_map_section(points: pd.DataFrame, bounds: pd.DataFrame, figure: str) -> str:
    """The regime map's section: the figure, the regimes' D ranges (runs of one regime
    along the grid), the boundaries with their kind, and tf, regime and status per D.

    Parameters
    ----------
    points : the map's table (:data:`sto.io.robot_tables.ROBOT_MAP_SCHEMA`).
    bounds : its boundaries (:data:`sto.io.robot_tables.ROBOT_MAP_BOUNDARY_SCHEMA`).
    figure : the figure's file name, relative to the report.
    """
    pts = points.sort_values("D").reset_index(drop=True)
    links, payload = int(pts["links"].iloc[0]), float(pts["payload"].iloc[0])
    arm = f"{_NUMBER_WORDS.get(links, links)}-link planar arm"
    lines = [
        f"## Robots: the regime map of a {arm} (issue 31)",
        "",
        f"Unit rods, tip mass {payload:g}, |tau_i| <= 1, gravity off; the given tip distance "
        "D (link lengths), q1(0) = 0 and the other initial angles free "
        "(`sto.robots.regime_map`: no-guess searches at the marked points, continuation, "
        "polish; the best tf found per point, global only as evidence). A regime is the "
        "number of switches of each joint's torque, shoulder first; `singular` where a "
        "singular arc is approximated by switches.",
        "",
        f"![regime map]({figure})",
        "",
        "| regime | D from | D to | points |",
        "|---|---|---|---|",
    ]
    lines += [f"| {g} | {a:g} | {b:g} | {n} |" for g, a, b, n in _regime_runs(pts)]
    lines += [
        "",
        "Boundaries (each side's solution continued to the other side): `continuous`, a "
        "continuation lands on the other side's solution; `kink`, both branches on both "
        "sides, D where their chords cross; `jump`, the best branch ends at D_end and the "
        "other is slower there by `jump`; `unresolved`, a branch ends and no jump is measured.",
        "",
        "| between | regimes | kind | D | tf low branch at D_hi | tf high branch at D_lo "
        "| D_end | jump |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for _, b in bounds.sort_values("D_lo").iterrows():
        jump = "-" if pd.isna(b["jump"]) else f"{b['jump']:.3g}"
        end = "-" if pd.isna(b["D_end"]) else f"{b['D_end']:g}"
        lines.append(
            f"| {b['D_lo']:g}-{b['D_hi']:g} | {b['regime_lo']} -> {b['regime_hi']} | "
            f"{b['kind']} | {b['D']:.3f} | {_tf(b['tf_lo_at_hi'])} | {_tf(b['tf_hi_at_lo'])} "
            f"| {end} | {jump} |"
        )
    if bounds.empty:
        lines.append("| - | - | no regime changes | - | - | - | - | - |")
    lines += [
        "",
        "| D | tf | regime | status | no-guess search | terminal residual |",
        "|---|---|---|---|---|---|",
    ]
    for _, r in pts.iterrows():
        regime = r["regime"] if r["converged"] else f"({r['regime']})"
        status = r["status"] if r["certified"] else f"{r['status']} (not certified)"
        lines.append(
            f"| {r['D']:g} | {r['tf']:.5f} | {regime} | {status} | "
            f"{'yes' if r['no_guess_search'] else '-'} | "
            f"{residual_text(r['terminal_residual'])} |"
        )
    open_ = pts.loc[~pts["converged"], "D"]
    lines.append("")
    if len(open_):
        lines.append(
            f"Not converged ({len(open_)} of {len(pts)} points): D = "
            f"{', '.join(f'{d:g}' for d in open_)}; their regime (in brackets) is the "
            "attempt's with the smallest terminal residual."
        )
    else:
        lines.append(f"Every point ({len(pts)}) converged.")
    return "\n".join(lines) + "\n"
