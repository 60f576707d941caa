"""``sto atlas row|merge|figure|report``: the regime atlas of :mod:`sto.arm.atlas`.

Examples::

    sto atlas row --atlas mu --axis mu --value 1.2 --d-start 0.1 --d-stop 3.95 \\
        --d-step 0.1 --out results/atlas/mu/row_1.2.json
    sto atlas merge --in results/atlas/mu/row_*.json --config-hash H \\
        --out results/atlas_mu.parquet --boundaries-out results/atlas_mu_boundaries.parquet
    sto atlas figure --table results/atlas_mu.parquet \\
        --boundaries results/atlas_mu_boundaries.parquet --out paper_figures/atlas_mu.png
    sto atlas report --tables results/atlas_mu.parquet results/atlas_bounds.parquet \\
        --out paper_figures/ATLAS.md

Bad input raises :class:`sto.errors.InputError` (exit status 2, one line naming the field).
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

from sto.errors import InputError, check_number
from sto.io.records import write_json

__all__ = ["add_parser", "HANDLERS", "atlas_row_flags", "atlas_row_files"]


def atlas_row_files(atlas: dict, name: str) -> list[str]:
    """The row JSON files of atlas ``name`` of the config's ``atlas`` section.

    Parameters
    ----------
    atlas : dict
        The ``atlas`` config section (``maps.<name>.values``: the row parameters).
    name : str
        A key of ``atlas["maps"]``.

    Returns
    -------
    list of str
        ``results/atlas/<name>/row<NN>.json``, one per row value, in config order.
    """
    values = atlas["maps"][name]["values"]
    return [f"results/atlas/{name}/row{i:02d}.json" for i in range(len(values))]


def atlas_row_flags(atlas: dict, name: str, index: int) -> str:
    """``sto atlas row`` flags of row ``index`` of atlas ``name`` (config ``atlas``).

    ``{"d_start": 0.1, ..., "maps": {"mu": {"axis": "mu", "values": [0, 0.2]}}}``,
    ``"mu"``, ``1`` -> ``"--atlas mu --axis mu --value 0.2 --d-start 0.1 ..."``.
    """
    m = atlas["maps"][name]
    parts = [f"--atlas {name}", f"--axis {m['axis']}", f"--value {m['values'][index]!r}"]
    parts += [f"--mu {m.get('mu', 1.0)!r}", f"--ue-max {m.get('ue_max', 1.0)!r}"]
    for key in ("d_start", "d_stop", "d_step", "anchor_step"):
        if key in atlas:
            parts.append(f"--{key.replace('_', '-')} {atlas[key]!r}")
    return " ".join(parts)


def _say(prefix: str):
    def say(msg: str) -> None:
        print(f"[sto atlas {prefix}] {msg}", file=sys.stderr, flush=True)

    return say


def cmd_row(a) -> int:
    """``sto atlas row``: one row of an atlas (:func:`sto.arm.atlas.solve_row`) -> JSON."""
    from sto.arm.atlas import d_grid, solve_row

    lo = 0.0 if a.axis == "mu" else None  # mu = 0: no tip mass; a torque ratio must be > 0
    value = check_number("value", a.value, lo=lo if lo is not None else 0.0, lo_open=lo is None)
    mu = check_number("mu", a.mu, lo=0.0)
    ue = check_number("ue_max", a.ue_max, lo=0.0, lo_open=True)
    d0 = check_number("d_start", a.d_start, lo=0.0, hi=4.0, lo_open=True)
    d1 = check_number("d_stop", a.d_stop, lo=d0, hi=4.0)
    step = check_number("d_step", a.d_step, lo=0.0, lo_open=True)
    anchor = check_number("anchor_step", a.anchor_step, lo=0.0, lo_open=True)
    say = None if a.quiet else _say(f"{a.atlas} {a.axis}={value:g}")
    recs = solve_row(a.atlas, a.axis, value, d_grid(d0, d1, step), mu, ue, anchor, say)
    write_json(a.out, recs)
    return 0


def _boundary_rows(grid: list[list[dict]], tol: float) -> list[dict]:
    from sto.arm.atlas import row_boundaries

    out = []
    for row in grid:
        for b in row_boundaries(row, tol):
            d = dataclasses.asdict(b)
            d["D"] = b.D
            r0 = row[0]
            d.update({k: r0[k] for k in ("atlas", "axis", "row_value", "mu", "us_max", "ue_max")})
            out.append(d)
    return out


def cmd_merge(a) -> int:
    """``sto atlas merge``: rows -> continuation across rows -> singular arcs resolved ->
    boundaries -> two tables."""
    from sto.arm.atlas import cross_rows
    from sto.io import atlas_tables, tables

    tol = check_number("bisect_tol", a.bisect_tol, lo=1e-6, hi=0.1)
    rows = [tables.read_records([p]) for p in a.inputs]
    for path, row in zip(a.inputs, rows, strict=True):
        if not row:
            raise InputError(str(path), "holds no atlas records")
    rows.sort(key=lambda r: r[0].get("row_value", 0.0))
    grids = {tuple(round(r["D"], 9) for r in row) for row in rows}
    if len(grids) != 1:
        raise InputError("--in", "every row of an atlas needs the same D grid")
    name = rows[0][0].get("atlas", "atlas")
    say = None if a.quiet else _say(f"merge {name}")
    grid, _ = cross_rows(rows, progress=say)
    # the singular form of every point with a singular-arc candidate: the bang-bang
    # approximations of one arc differ by path, its optimum not. The element with the
    # costates on the arc only: the sweeps' direct fallback costs seconds per candidate,
    # mostly on candidates that are no arc (benchmarks/RESULTS.md, "Measurements behind
    # the solver's rules"); such points keep their bang-bang tf
    from sto.arm.singular import singular_forms

    n_sing = singular_forms(name, [r for row in grid for r in row], say, direct=False)
    if say:
        say(f"{n_sing} singular arcs resolved (costates on the arc)")
    bounds = _boundary_rows(grid, tol)
    if say:
        say(f"{len(bounds)} boundaries located")
    points = atlas_tables.atlas_rows([r for row in grid for r in row])
    tables.write_table(atlas_tables.atlas_table(points, a.config_hash, f"atlas_{name}"), a.out)
    btable = atlas_tables.boundary_table(bounds, a.config_hash, f"atlas_{name}")
    tables.write_table(btable, a.boundaries_out)
    return 0


def cmd_figure(a) -> int:
    """``sto atlas figure``: heat map, regions, boundaries, the paper's lines, glyphs."""
    from sto.io import atlas_tables, tables
    from sto.paper.atlas_figures import atlas_figure
    from sto.paper.figures import save_figure

    df = tables.read_table(a.table, atlas_tables.ATLAS_SCHEMA)
    bd = tables.read_table(a.boundaries, atlas_tables.BOUNDARY_SCHEMA)
    dpi = int(check_number("dpi", a.dpi, lo=30, hi=1200))
    fig = atlas_figure(df, bd)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, out, dpi)  # deterministic bytes: no creation date in the PDF
    save_figure(fig, out.with_suffix(".pdf"), dpi)
    return 0


def cmd_report(a) -> int:
    """``sto atlas report``: the atlas section of the report (Markdown)."""
    from sto.io import atlas_tables, tables
    from sto.paper.report import atlas_overlap_section, atlas_section

    parts, frames = [], {}
    for path in a.tables:
        p = Path(path)
        df = tables.read_table(p, atlas_tables.ATLAS_SCHEMA)
        bpath = p.with_name(p.stem + "_boundaries.parquet")
        bd = tables.read_table(bpath, atlas_tables.BOUNDARY_SCHEMA)
        sweeps = tables.read_table(a.sweeps, tables.SWEEPS_SCHEMA) if a.sweeps else None
        parts.append(atlas_section(df, bd, sweeps=sweeps, figure=f"{p.stem}.png"))
        frames[p.stem] = df
    parts.append(atlas_overlap_section(frames))
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("# Regime atlas\n\n" + "\n".join(parts))
    return 0


def add_parser(sub) -> None:
    """Add ``sto atlas`` and its subcommands to the ``sto`` subparsers ``sub``."""
    p = sub.add_parser(
        "atlas",
        help="regime atlas over (D, mu) or (D, us_max/ue_max)",
        description=__doc__.split("\n\n")[0],
    )
    s = p.add_subparsers(dest="atlas_command", metavar="STEP", required=True)
    r = s.add_parser("row", help="one row: the D sweep at one mu or torque ratio")
    r.add_argument("--atlas", required=True, help="atlas name (mu, bounds)")
    r.add_argument("--axis", required=True, choices=("mu", "torque_ratio"))
    r.add_argument("--value", required=True, help="mu >= 0, or us_max/ue_max > 0")
    r.add_argument("--mu", default="1", help="payload of torque-ratio rows, >= 0")
    r.add_argument("--ue-max", default="1", help="elbow torque bound, > 0")
    r.add_argument("--d-start", default="0.1", help="first D, 0 < D <= 4")
    r.add_argument("--d-stop", default="3.95", help="last D, d_start <= D <= 4")
    r.add_argument("--d-step", default="0.1", help="step in D, > 0")
    r.add_argument("--anchor-step", default="0.5", help="global searches every this in D")
    r.add_argument("--out", required=True, metavar="FILE", help="JSON list of records")
    r.add_argument("--quiet", "-q", action="store_true")
    m = s.add_parser("merge", help="continuation across rows, boundaries, tables")
    m.add_argument("--in", dest="inputs", nargs="+", required=True, metavar="JSON")
    m.add_argument("--bisect-tol", default="1e-3", help="boundary bracket width in D")
    m.add_argument("--config-hash", default="", help="stored in the tables' metadata")
    m.add_argument("--out", required=True, metavar="PARQUET", help="points table")
    m.add_argument("--boundaries-out", required=True, metavar="PARQUET")
    m.add_argument("--quiet", "-q", action="store_true")
    f = s.add_parser("figure", help="heat map of tf with regimes and boundaries")
    f.add_argument("--table", required=True, metavar="PARQUET")
    f.add_argument("--boundaries", required=True, metavar="PARQUET")
    f.add_argument("--dpi", default="200")
    f.add_argument("--out", required=True, metavar="PNG", help="also writes the .pdf")
    t = s.add_parser("report", help="the atlas section of the report")
    t.add_argument("--tables", nargs="+", required=True, metavar="PARQUET")
    t.add_argument("--sweeps", metavar="PARQUET", help="compare shared rows with the sweeps")
    t.add_argument("--out", required=True, metavar="MD")


def cmd_atlas(a) -> int:
    """Dispatch ``sto atlas STEP``."""
    steps = {"row": cmd_row, "merge": cmd_merge, "figure": cmd_figure, "report": cmd_report}
    return steps[a.atlas_command](a)


HANDLERS = {"atlas": cmd_atlas}
