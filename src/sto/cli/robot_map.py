"""``sto robot map-part|map-merge|map-figure|map-report``: the regime map of a planar arm
(:mod:`sto.robots.regime_map`; config ``robots.map``, target ``robots_map``).

Examples::

    sto robot map-part --links 3 --payload 1 --d-start 0.3 --d-stop 5.5 --d-step 0.2 \\
        --anchor-every 5 --parts 4 --part 0 --out results/robots_map/part0.json
    sto robot map-merge --in results/robots_map/part*.json --out results/robots_map.parquet \\
        --boundaries-out results/robots_map_boundaries.parquet
    sto robot map-figure --table results/robots_map.parquet \\
        --boundaries results/robots_map_boundaries.parquet --out paper_figures/robots_map.png
    sto robot map-report --table results/robots_map.parquet \\
        --boundaries results/robots_map_boundaries.parquet --out paper_figures/ROBOTS_MAP.md

The parts are independent jobs (``--parts`` of them, :func:`sto.robots.regime_map.map_parts`);
the merge follows each part's edge solutions across the cuts, polishes the whole grid and
classifies the regime boundaries. Bad input raises :class:`sto.errors.InputError` (exit
status 2, one line naming the field).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from pathlib import Path

from sto.errors import InputError, check_number
from sto.io.records import read_json, write_json

__all__ = ["add_map_parsers", "MAP_STEPS", "robot_map_flags", "robot_map_part_files"]

_SPEC_KEYS = ("links", "payload", "gravity", "d_start", "d_stop", "d_step", "anchor_every")


def robot_map_part_files(entry: Mapping) -> list[str]:
    """``results/robots_map/part<k>.json`` for k < the number of parts of config entry
    ``robots.map`` (:func:`sto.robots.regime_map.map_parts`: fewer where the grid has
    fewer anchors than ``parts``)."""
    from sto.robots.regime_map import ANCHOR_EVERY, map_grid, map_parts

    Ds = map_grid(entry["d_start"], entry["d_stop"], entry["d_step"])
    n = len(map_parts(Ds, entry.get("anchor_every", ANCHOR_EVERY), entry.get("parts", 1)))
    return [f"results/robots_map/part{k}.json" for k in range(n)]


def robot_map_flags(entry: Mapping) -> str:
    """``sto robot map-part`` flags of config entry ``robots.map`` (all but ``--part``).

    ``{"links": 3, "payload": 1.0, "d_start": 0.3, ...}`` ->
    ``"--links 3 --payload 1.0 --d-start 0.3 ..."``.
    """
    keys = (*_SPEC_KEYS, "parts")
    return " ".join(f"--{k.replace('_', '-')} {entry[k]!r}" for k in keys if k in entry)


def _spec(a) -> dict:
    """The map's keys from the flags, checked."""
    links = int(check_number("links", a.links, lo=2, hi=6))
    d0 = check_number("d_start", a.d_start, lo=0.0, lo_open=True, hi=2.0 * links)
    return {
        "links": links,
        "payload": check_number("payload", a.payload, lo=0.0),
        "gravity": check_number("gravity", a.gravity, lo=0.0),
        "d_start": d0,
        "d_stop": check_number("d_stop", a.d_stop, lo=d0, hi=2.0 * links, hi_open=True),
        "d_step": check_number("d_step", a.d_step, lo=0.0, lo_open=True),
        "anchor_every": int(check_number("anchor_every", a.anchor_every, lo=1)),
    }


def _say(prefix: str):
    def say(msg: str) -> None:
        print(f"[sto robot {prefix}] {msg}", file=sys.stderr, flush=True)

    return say


def cmd_map_part(a) -> int:
    """``sto robot map-part``: one part of the map (:func:`regime_part`) -> JSON."""
    from sto.robots.regime_map import (
        map_anchors,
        map_grid,
        map_parts,
        planar_map_problems,
        regime_part,
    )

    spec = _spec(a)
    Ds = map_grid(spec["d_start"], spec["d_stop"], spec["d_step"])
    ranges = map_parts(Ds, spec["anchor_every"], int(check_number("parts", a.parts, lo=1)))
    k = int(check_number("part", a.part, lo=0, hi=len(ranges) - 1))
    lo, hi = ranges[k]
    anchors = [d for d in map_anchors(Ds, spec["anchor_every"]) if Ds[lo] <= d <= Ds[hi - 1]]
    say = None if a.quiet else _say(f"map part {k}")
    if say:
        say(f"D = {Ds[lo]:g} .. {Ds[hi - 1]:g} ({hi - lo} points), anchors {anchors}")
    part = regime_part(
        planar_map_problems(spec["links"], spec["payload"], spec["gravity"]),
        Ds[lo:hi],
        anchors,
        say,
    )
    if say:
        say(f"{part['solves']} solves, {part['seconds']:.1f} s")
    write_json(a.out, {"spec": spec, "part": k, **part})
    return 0


def _no_nan(row: dict) -> dict:
    return {k: None if isinstance(v, float) and math.isnan(v) else v for k, v in row.items()}


def cmd_map_merge(a) -> int:
    """``sto robot map-merge``: the parts -> the map and its boundaries (two tables)."""
    import time

    from sto.io.robot_tables import robot_map_boundary_table, robot_map_table
    from sto.io.tables import write_table
    from sto.robots.regime_map import boundaries, merge_parts, planar_map_problems

    parts = sorted((read_json("--in", p) for p in a.inputs), key=lambda p: p.get("part", 0))
    specs = {tuple(sorted(p.get("spec", {}).items())) for p in parts}
    if len(specs) != 1 or not parts[0].get("spec"):
        raise InputError("--in", "parts of one map (the same spec in every file)")
    if [p["part"] for p in parts] != list(range(len(parts))):
        raise InputError("--in", "every part of the map, once", [p["part"] for p in parts])
    spec = parts[0]["spec"]
    say = None if a.quiet else _say("map merge")
    build = planar_map_problems(spec["links"], spec["payload"], spec["gravity"])
    recs, stats = merge_parts(build, parts, say)
    t0 = time.perf_counter()
    bounds = boundaries(build, recs)
    if say:
        say(
            f"{len(recs)} points, {stats['solves']} solves in all, step searches "
            f"{stats['step_searches']}; merge {stats['seconds']:.1f} s, "
            f"{len(bounds)} boundaries {time.perf_counter() - t0:.1f} s"
        )
    table = robot_map_table(recs, spec["links"], spec["payload"], a.config_hash)
    write_table(table, a.out)
    write_table(
        robot_map_boundary_table([_no_nan(b) for b in bounds], a.config_hash), a.boundaries_out
    )
    return 0


def _tables(a):
    from sto.io.robot_tables import ROBOT_MAP_BOUNDARY_SCHEMA, ROBOT_MAP_SCHEMA
    from sto.io.tables import read_table

    return read_table(a.table, ROBOT_MAP_SCHEMA), read_table(
        a.boundaries, ROBOT_MAP_BOUNDARY_SCHEMA
    )


def cmd_map_figure(a) -> int:
    """``sto robot map-figure``: tf against D, the regimes marked (the analogue of Fig. 4)."""
    import pyarrow.parquet as pq

    from sto.paper.figures import save_figure
    from sto.robots.map_figure import regime_map_figure
    from sto.robots.report import _NUMBER_WORDS

    points, _ = _tables(a)  # checked
    recs = pq.read_table(a.table).to_pylist()
    bounds = pq.read_table(a.boundaries).to_pylist()
    dpi = int(check_number("dpi", a.dpi, lo=30, hi=1200))
    links, payload = int(points["links"].iloc[0]), float(points["payload"].iloc[0])
    title = (
        f"{_NUMBER_WORDS.get(links, links)}-link planar arm: unit rods, tip mass "
        f"{payload:g}, $|\\tau_i| \\leq 1$"
    )
    fig = regime_map_figure(recs, bounds, title)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, out, dpi)
    save_figure(fig, out.with_suffix(".pdf"), dpi)
    return 0


def cmd_map_report(a) -> int:
    """``sto robot map-report``: the regime map's section of the robots report."""
    from sto.robots.report import regime_map_section

    points, bounds = _tables(a)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    figure = a.figure or f"{Path(a.table).stem}.png"
    out.write_text("# Robots: regime map\n\n" + regime_map_section(points, bounds, figure))
    return 0


def add_map_parsers(s) -> None:
    """Add the ``map-*`` steps to the subparsers ``s`` of ``sto robot``."""
    p = s.add_parser("map-part", help="regime map: one part of the D grid (no-guess anchors)")
    p.add_argument("--links", default="3", help="planar arm: number of unit links, 2-6")
    p.add_argument("--payload", default="1", help="tip mass (units of the link mass), >= 0")
    p.add_argument("--gravity", default="0", help="m/s^2 along -z (the planar arm: no work)")
    p.add_argument("--d-start", default="0.3", help="first D (link lengths), > 0")
    p.add_argument("--d-stop", default="5.5", help="last D, below the reach 2 x links")
    p.add_argument("--d-step", default="0.2", help="step in D, > 0")
    p.add_argument("--anchor-every", default="5", help="no-guess search every this many points")
    p.add_argument("--parts", default="1", help="the grid's number of parts (jobs)")
    p.add_argument("--part", required=True, help="this part, 0 .. parts - 1")
    p.add_argument("--out", required=True, metavar="JSON")
    p.add_argument("--quiet", "-q", action="store_true")
    m = s.add_parser("map-merge", help="regime map: the parts across their cuts, boundaries")
    m.add_argument("--in", dest="inputs", nargs="+", required=True, metavar="JSON")
    m.add_argument("--config-hash", default="", help="stored in the tables' metadata")
    m.add_argument("--out", required=True, metavar="PARQUET", help="points table")
    m.add_argument("--boundaries-out", required=True, metavar="PARQUET")
    m.add_argument("--quiet", "-q", action="store_true")
    f = s.add_parser("map-figure", help="regime map: tf against D, regimes marked")
    f.add_argument("--table", required=True, metavar="PARQUET")
    f.add_argument("--boundaries", required=True, metavar="PARQUET")
    f.add_argument("--dpi", default="200")
    f.add_argument("--out", required=True, metavar="PNG", help="also writes the .pdf")
    r = s.add_parser("map-report", help="regime map: its section of the report (Markdown)")
    r.add_argument("--table", required=True, metavar="PARQUET")
    r.add_argument("--boundaries", required=True, metavar="PARQUET")
    r.add_argument(
        "--figure", help="the figure's file name in the report (default: the table's stem .png)"
    )
    r.add_argument("--out", required=True, metavar="MD")


MAP_STEPS = {
    "map-part": cmd_map_part,
    "map-merge": cmd_map_merge,
    "map-figure": cmd_map_figure,
    "map-report": cmd_map_report,
}
