"""The robots section of the report (Markdown): one row per move of the robots table,
every status word as it is, the moves without a certified status listed by name.

Certified means STO's status is ``strict local minimum`` or ``extremal, singular arc
(...)`` (:data:`sto.robots.moves.CERTIFIED`); a move with any other status is reported,
not hidden. "At or below the collocation" compares tf with the collocation's tf on N
intervals warm from STO's answer, allowing its integration error (the collocation's tf is
an upper bound of its local minimum only up to it, :mod:`sto.core.collocation`).
"""

from __future__ import annotations

import pandas as pd

from sto.core.status import residual_text

__all__ = ["robots_section", "BELOW_COLLOCATION_TOL"]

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
