"""``sto robot solve|table|figure|animate|report``: the robots workflow (config/robots.yaml).

Examples::

    sto robot solve --config config/robots.yaml --move planar3_a \\
        --out results/robots/planar3_a.json --history results/robots/histories/planar3_a.parquet
    sto robot solve --name my_move --robot ur5 --joints shoulder_pan_joint \\
        shoulder_lift_joint elbow_joint --locked-deg wrist_1_joint=-90 wrist_2_joint=90 \\
        --q0-deg 0 -90 0 --qf-deg 90 -45 90 --time-unit-s 0.1 --rough-tf 5 --out m.json
    sto robot table --in results/robots/*.json --out results/robots.parquet
    sto robot figure --record results/robots/planar3_a.json \\
        --history results/robots/histories/planar3_a.parquet \\
        --out paper_figures/robots/planar3_a.png
    sto robot animate --record ... --history ... --out paper_figures/robots/planar3_a.gif
    sto robot report --table results/robots.parquet --out paper_figures/ROBOTS.md

The regime map's steps (``map-part``, ``map-merge``, ``map-figure``, ``map-report``):
:mod:`sto.cli.robot_map`.

Bad input raises :class:`sto.errors.InputError` (exit status 2, one line naming the field).
"""

from __future__ import annotations

import shlex
import sys
from collections.abc import Mapping
from pathlib import Path

from sto.cli.robot_map import MAP_STEPS, add_map_parsers
from sto.errors import InputError, check_number
from sto.io.records import read_json, write_json

__all__ = ["add_parser", "HANDLERS", "robot_flags"]

_FLAG_KEYS = ("robot", "links", "payload", "gravity", "time_unit_s", "rough_tf")


def robot_flags(name: str, entry: Mapping) -> str:
    """``sto robot solve`` flags of config entry ``robots.moves.<name>``.

    ``"planar3_a", {"robot": "planar", "links": 3, "q0_deg": [0, 0, 0], ...}`` ->
    ``"--name planar3_a --robot planar --links 3 --q0-deg 0 0 0 ..."``.
    """
    parts = [f"--name {shlex.quote(name)}"]
    for key in _FLAG_KEYS:
        if key in entry:
            parts.append(f"--{key.replace('_', '-')} {shlex.quote(str(entry[key]))}")
    for key in ("q0_deg", "qf_deg", "joints"):
        if entry.get(key):
            vals = " ".join(shlex.quote(str(v)) for v in entry[key])
            parts.append(f"--{key.replace('_', '-')} {vals}")
    if entry.get("locked_deg"):
        pairs = " ".join(shlex.quote(f"{k}={v}") for k, v in entry["locked_deg"].items())
        parts.append(f"--locked-deg {pairs}")
    return " ".join(parts)


def _entry_from_flags(a) -> dict:
    """The config entry the flags of ``sto robot solve`` describe."""
    entry = {k: getattr(a, k) for k in _FLAG_KEYS if getattr(a, k) is not None}
    if "links" in entry:
        entry["links"] = int(check_number("links", entry["links"], lo=1))
    entry["q0_deg"], entry["qf_deg"] = a.q0_deg, a.qf_deg
    if a.joints:
        entry["joints"] = a.joints
    locked = {}
    for pair in a.locked_deg or []:
        joint, sep, value = pair.partition("=")
        if not sep:
            raise InputError("--locked-deg", "JOINT=DEG pairs", pair)
        locked[joint] = value
    if locked:
        entry["locked_deg"] = locked
    return entry


def _entry_from_config(path: str, move: str) -> dict:
    import yaml

    try:
        config = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as err:
        raise InputError("--config", f"a readable YAML file ({err})", path) from None
    moves = ((config or {}).get("robots") or {}).get("moves") or {}
    if move not in moves:
        raise InputError("--move", f"one of the moves of {path}: {sorted(moves)}", move)
    return dict(moves[move])


def cmd_solve(a) -> int:
    """``sto robot solve``: one move -> its JSON record (and its history table)."""
    from sto.io.robot_tables import robot_history_table
    from sto.io.tables import write_table
    from sto.robots.moves import move_spec, solve_move
    from sto.robots.records import move_history, move_record

    if a.config:
        if not a.move:
            raise InputError("--move", "is required with --config")
        name, entry = a.move, _entry_from_config(a.config, a.move)
    else:
        if not (a.name and a.robot and a.q0_deg and a.qf_deg):
            raise InputError("--name/--robot/--q0-deg/--qf-deg", "are required without --config")
        name, entry = a.name, _entry_from_flags(a)
    spec = move_spec(name, entry)
    N = int(check_number("N", a.N, lo=2, hi=4000))

    def say(msg: str) -> None:
        print(f"[sto robot {name}] {msg}", file=sys.stderr, flush=True)

    result = solve_move(spec, N, None if a.quiet else say)
    write_json(a.out, move_record(result))
    if a.history:
        write_table(robot_history_table(move_history(result), name, a.config_hash), a.history)
    return 0


def cmd_table(a) -> int:
    """``sto robot table``: move records -> ``results/robots.parquet``."""
    from sto.io.robot_tables import robots_table
    from sto.io.tables import write_table

    records = [read_json("--in", p) for p in a.inputs]
    write_table(robots_table(records, a.config_hash), a.out)
    return 0


def _record_and_history(a):
    from sto.io.robot_tables import ROBOT_HISTORY_SCHEMA, robot_row
    from sto.io.tables import read_table

    record = read_json("--record", a.record)
    robot_row(record)  # checked as the table checks it
    return record, read_table(a.history, ROBOT_HISTORY_SCHEMA)


def cmd_figure(a) -> int:
    """``sto robot figure``: a move's torques beside the collocation's, joint paths."""
    from sto.paper.figures import save_figure
    from sto.robots.draw import move_figure

    record, history = _record_and_history(a)
    dpi = int(check_number("dpi", a.dpi, lo=30, hi=1200))
    fig = move_figure(record, history)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, out, dpi)
    save_figure(fig, out.with_suffix(".pdf"), dpi)
    return 0


def cmd_animate(a) -> int:
    """``sto robot animate``: the arm in 3-D along STO's trajectory (GIF)."""
    import math

    import numpy as np

    from sto.robots.animation import ARM_GIF_FRAMES, arm_gif
    from sto.robots.kinematics import link_points
    from sto.robots.moves import move_spec, move_urdf

    record, history = _record_and_history(a)
    spec = move_spec(record["move"], {k: v for k, v in record["spec"].items() if k != "name"})
    joints = record["joints"]
    t = np.linspace(0.0, record["tf"], ARM_GIF_FRAMES)
    sto = history[history["source"] == "sto"]
    Q = np.column_stack(
        [
            np.interp(t, sto.loc[sto["joint"] == j, "t"], sto.loc[sto["joint"] == j, "q"])
            for j in joints
        ]
    )
    locked = {j: v * math.pi / 180.0 for j, v in spec.locked_deg.items()}
    points = link_points(move_urdf(spec), joints, locked, Q)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    title = f"{record['move']}: tf = {record['tf_s']:.4f} s, {record['status']}"
    arm_gif(title, t, points, out)
    return 0


def cmd_report(a) -> int:
    """``sto robot report``: the robots section of the report (Markdown)."""
    from sto.io.robot_tables import ROBOTS_SCHEMA
    from sto.io.tables import read_table
    from sto.robots.report import robots_section

    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("# Robots\n\n" + robots_section(read_table(a.table, ROBOTS_SCHEMA)))
    return 0


def _add_solve(s) -> None:
    p = s.add_parser("solve", help="solve one move: STO (no guess), then collocation from it")
    g = p.add_argument_group("the move from a config file")
    g.add_argument("--config", metavar="YAML", help="a config with robots.moves (robots.yaml)")
    g.add_argument("--move", help="the move's key in robots.moves")
    g = p.add_argument_group("or the move by its keys (config/README.md, robots.moves)")
    g.add_argument("--name", help="the move's name")
    g.add_argument("--robot", help="planar, ur5 or panda")
    g.add_argument("--links", help="planar: number of unit links")
    g.add_argument("--payload", help="planar: tip mass")
    g.add_argument("--joints", nargs="+", metavar="JOINT", help="URDF robots: the free joints")
    g.add_argument("--locked-deg", nargs="+", metavar="JOINT=DEG", help="joints held still")
    g.add_argument("--gravity", help="m/s^2 along -z (default 9.80665)")
    g.add_argument("--time-unit-s", help="the unit of time T, seconds (default 1)")
    g.add_argument("--q0-deg", nargs="+", metavar="DEG", help="rest configuration at t0")
    g.add_argument("--qf-deg", nargs="+", metavar="DEG", help="rest configuration at tf")
    g.add_argument("--rough-tf", help="a rough tf (units T) for the search's starts")
    g = p.add_argument_group("solver and output")
    g.add_argument("--N", default="200", help="collocation intervals (default 200)")
    g.add_argument("--out", required=True, metavar="JSON", help="the move's record")
    g.add_argument("--history", metavar="PARQUET", help="also its time history table")
    g.add_argument("--config-hash", default="", help="stored in the history's metadata")
    g.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")


def add_parser(sub) -> None:
    """Add ``sto robot`` and its subcommands to the ``sto`` subparsers ``sub``."""
    p = sub.add_parser(
        "robot",
        help="rest-to-rest moves of robot arms (planar, URDF): solve, table, figure, ...",
        description=__doc__.split("\n\n")[0],
    )
    s = p.add_subparsers(dest="robot_command", metavar="STEP", required=True)
    _add_solve(s)
    t = s.add_parser("table", help="move records -> one parquet table")
    t.add_argument("--in", dest="inputs", nargs="+", required=True, metavar="JSON")
    t.add_argument("--config-hash", default="", help="stored in the table's metadata")
    t.add_argument("--out", required=True, metavar="PARQUET")
    for step, what, suffix in (
        ("figure", "torques beside the collocation's, joint paths", "PNG (also writes .pdf)"),
        ("animate", "the arm in 3-D along STO's trajectory", "GIF"),
    ):
        f = s.add_parser(step, help=f"one move: {what}")
        f.add_argument("--record", required=True, metavar="JSON")
        f.add_argument("--history", required=True, metavar="PARQUET")
        f.add_argument("--out", required=True, metavar=suffix.split()[0])
        if step == "figure":
            f.add_argument("--dpi", default="200")
    r = s.add_parser("report", help="the robots section of the report (Markdown)")
    r.add_argument("--table", required=True, metavar="PARQUET")
    r.add_argument("--out", required=True, metavar="MD")
    add_map_parsers(s)


def cmd_robot(a) -> int:
    """Dispatch ``sto robot STEP``."""
    steps = {
        "solve": cmd_solve,
        "table": cmd_table,
        "figure": cmd_figure,
        "animate": cmd_animate,
        "report": cmd_report,
        **MAP_STEPS,
    }
    return steps[a.robot_command](a)


HANDLERS = {"robot": cmd_robot}
