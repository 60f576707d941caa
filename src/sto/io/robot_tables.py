"""Parquet tables of the robots workflow (:mod:`sto.robots.moves`, config/robots.yaml).

- ``results/robots.parquet`` (:data:`ROBOTS_SCHEMA`): one row per move: the robot, its
  free joints, tf (time units T and seconds), the switch times of each joint (a list per
  joint, in the order of ``joints``) and its initial signs, STO's status word and whether
  it is a certified one (``strict local minimum``, ``extremal, singular arc (...)``), the
  singular-arc candidates of the certificate (``singular_joints``, ``singular_start``,
  ``singular_end``), the terminal residual, and the collocation on N intervals warm from
  STO's answer: its tf, IPOPT status, success, mesh error |tf_N - tf_2N| and
  ``tf_collocation - tf``;
- ``results/robots/histories/<move>.parquet`` (:data:`ROBOT_HISTORY_SCHEMA`): the long
  time history of :func:`sto.robots.records.move_history`;
- ``results/robots_map.parquet`` (:data:`ROBOT_MAP_SCHEMA`): the regime map of a planar
  arm (:mod:`sto.robots.regime_map`), one row per given distance D: the best tf found,
  its status, the regime (switch counts per joint), the record's switch times, initial
  signs and free initial angles (in the canonical form u_1(0) = -1), the branch it came
  from and whether the point had a no-guess search; ``results/robots_map_boundaries.parquet``
  (:data:`ROBOT_MAP_BOUNDARY_SCHEMA`): one row per regime change between neighbours.

File metadata as the other tables: package version, config hash, table name.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import pyarrow as pa

from sto.core.status import Status
from sto.errors import InputError
from sto.io.tables import _metadata
from sto.robots.moves import CERTIFIED

__all__ = [
    "ROBOTS_SCHEMA",
    "ROBOT_HISTORY_SCHEMA",
    "robot_row",
    "robots_table",
    "robot_history_table",
    "ROBOT_MAP_SCHEMA",
    "ROBOT_MAP_BOUNDARY_SCHEMA",
    "robot_map_table",
    "robot_map_boundary_table",
]

ROBOTS_SCHEMA = pa.schema(
    [
        pa.field("move", pa.string(), nullable=False),
        pa.field("robot", pa.string(), nullable=False),
        pa.field("joints", pa.list_(pa.string()), nullable=False),
        pa.field("time_unit_s", pa.float64(), nullable=False),
        pa.field("tf", pa.float64(), nullable=False),
        pa.field("tf_s", pa.float64(), nullable=False),
        pa.field("switches", pa.list_(pa.list_(pa.float64())), nullable=False),
        pa.field("switch_counts", pa.list_(pa.int64()), nullable=False),
        pa.field("signs0", pa.list_(pa.int8()), nullable=False),
        pa.field("status", pa.string(), nullable=False),
        pa.field("certified", pa.bool_(), nullable=False),
        pa.field("terminal_residual", pa.float64()),
        pa.field("singular_joints", pa.list_(pa.string())),
        pa.field("singular_start", pa.list_(pa.float64())),
        pa.field("singular_end", pa.list_(pa.float64())),
        pa.field("collocation_N", pa.int64(), nullable=False),
        pa.field("tf_collocation", pa.float64()),
        pa.field("collocation_status", pa.string(), nullable=False),
        pa.field("collocation_success", pa.bool_(), nullable=False),
        pa.field("mesh_error", pa.float64()),
        pa.field("tf_collocation_minus_sto", pa.float64()),
    ]
)

ROBOT_HISTORY_SCHEMA = pa.schema(
    [
        pa.field("source", pa.string(), nullable=False),
        pa.field("joint", pa.string(), nullable=False),
        pa.field("t", pa.float64(), nullable=False),
        pa.field("q", pa.float64(), nullable=False),
        pa.field("qd", pa.float64(), nullable=False),
        pa.field("u", pa.float64(), nullable=False),
    ]
)


def _finite(v) -> float | None:
    return None if v is None or not math.isfinite(float(v)) else float(v)


def robot_row(record: Mapping) -> dict:
    """The table row of a move record (:func:`sto.robots.records.move_record`), checked:
    the status word must be one, switch times sorted inside (0, tf), one list per joint."""
    where = f"{record.get('move', 'record')}"
    try:
        certified = Status.parse(record["status"]) in CERTIFIED
        tf, joints, switches = float(record["tf"]), list(record["joints"]), record["switches"]
        col = record["collocation"]
    except (KeyError, TypeError, ValueError) as err:
        raise InputError(where, f"is no robot move record ({err})") from None
    if len(switches) != len(joints) or len(record["signs0"]) != len(joints):
        raise InputError(f"{where}: switches", f"one list per joint {joints}")
    for j, s in zip(joints, switches, strict=True):
        if list(s) != sorted(s) or any(not 0.0 < t < tf for t in s):
            raise InputError(f"{where}: switches of {j}", f"sorted times inside (0, {tf})", s)
    if certified != bool(record["certified"]):
        raise InputError(f"{where}: certified", "must agree with the status word")
    cert = record.get("certificate", {})
    arcs = cert.get("singular_arcs", [])
    tf_col = _finite(col.get("tf")) if col.get("success") else None
    return {
        "move": record["move"],
        "robot": record["spec"]["robot"],
        "joints": joints,
        "time_unit_s": float(record["time_unit_s"]),
        "tf": tf,
        "tf_s": tf * float(record["time_unit_s"]),
        "switches": [[float(t) for t in s] for s in switches],
        "switch_counts": [len(s) for s in switches],
        "signs0": [int(v) for v in record["signs0"]],
        "status": record["status"],
        "certified": certified,
        "terminal_residual": _finite(cert.get("terminal_residual")),
        "singular_joints": [str(a[0]).removeprefix("u_") for a in arcs],
        "singular_start": [float(a[1]) for a in arcs],
        "singular_end": [float(a[2]) for a in arcs],
        "collocation_N": int(col["N"]),
        "tf_collocation": tf_col,
        "collocation_status": str(col["status"]),
        "collocation_success": bool(col["success"]),
        "mesh_error": _finite(col.get("mesh_error")),
        "tf_collocation_minus_sto": None if tf_col is None else tf_col - tf,
    }


def robots_table(records: Iterable[Mapping], config: str = "") -> pa.Table:
    """The robots table: one row per move record, ordered by move name."""
    rows = sorted((robot_row(r) for r in records), key=lambda r: r["move"])
    schema = ROBOTS_SCHEMA.with_metadata(_metadata("robots", config))
    return pa.Table.from_pylist(rows, schema=schema)


def robot_history_table(history, move: str, config: str = "") -> pa.Table:
    """The history table of one move (a DataFrame of :func:`sto.robots.records.move_history`)."""
    schema = ROBOT_HISTORY_SCHEMA.with_metadata(_metadata("robot_history", config, {"move": move}))
    return pa.Table.from_pandas(
        history[list(ROBOT_HISTORY_SCHEMA.names)], schema=schema, preserve_index=False
    )


ROBOT_MAP_SCHEMA = pa.schema(
    [
        pa.field("links", pa.int64(), nullable=False),
        pa.field("payload", pa.float64(), nullable=False),
        pa.field("D", pa.float64(), nullable=False),
        pa.field("tf", pa.float64(), nullable=False),
        pa.field("status", pa.string(), nullable=False),
        pa.field("converged", pa.bool_(), nullable=False),
        pa.field("certified", pa.bool_(), nullable=False),
        pa.field("regime", pa.string(), nullable=False),
        pa.field("singular", pa.bool_(), nullable=False),
        pa.field("switch_counts", pa.list_(pa.int64()), nullable=False),
        pa.field("switches", pa.list_(pa.list_(pa.float64())), nullable=False),
        pa.field("signs0", pa.list_(pa.int8()), nullable=False),
        pa.field("free0", pa.list_(pa.float64()), nullable=False),
        pa.field("mirrored", pa.bool_(), nullable=False),
        pa.field("terminal_residual", pa.float64()),
        pa.field("branch", pa.string(), nullable=False),
        pa.field("n_candidates", pa.int64(), nullable=False),
        pa.field("no_guess_search", pa.bool_(), nullable=False),
    ]
)

ROBOT_MAP_BOUNDARY_SCHEMA = pa.schema(
    [
        pa.field("D_lo", pa.float64(), nullable=False),
        pa.field("D_hi", pa.float64(), nullable=False),
        pa.field("regime_lo", pa.string(), nullable=False),
        pa.field("regime_hi", pa.string(), nullable=False),
        pa.field("kind", pa.string(), nullable=False),
        pa.field("D", pa.float64(), nullable=False),
        pa.field("tf_lo_at_lo", pa.float64(), nullable=False),
        pa.field("tf_hi_at_hi", pa.float64(), nullable=False),
        pa.field("tf_lo_at_hi", pa.float64()),
        pa.field("tf_hi_at_lo", pa.float64()),
        pa.field("D_end", pa.float64()),
        pa.field("jump", pa.float64()),
    ]
)


def robot_map_table(
    records: Iterable[Mapping], links: int, payload: float, config: str = ""
) -> pa.Table:
    """The regime map's table: one row per :func:`sto.robots.regime_map.record` (with
    ``n_candidates`` and ``no_guess_search``), ascending D."""
    rows = []
    for r in sorted(records, key=lambda r: r["D"]):
        row = {k: r[k] for k in ROBOT_MAP_SCHEMA.names if k in r}
        row["certified"] = Status.parse(r["status"]) in CERTIFIED
        row["terminal_residual"] = _finite(r.get("terminal_residual"))
        rows.append({**row, "links": int(links), "payload": float(payload)})
    meta = _metadata("robots_map", config, {"links": links, "payload": payload})
    return pa.Table.from_pylist(rows, schema=ROBOT_MAP_SCHEMA.with_metadata(meta))


def robot_map_boundary_table(bounds: Iterable[Mapping], config: str = "") -> pa.Table:
    """The regime map's boundaries (:func:`sto.robots.regime_map.boundaries`), NaN as null."""
    rows = [
        {
            k: (
                _finite(b.get(k))
                if ROBOT_MAP_BOUNDARY_SCHEMA.field(k).type == pa.float64()
                else b[k]
            )
            for k in ROBOT_MAP_BOUNDARY_SCHEMA.names
        }
        for b in sorted(bounds, key=lambda b: b["D_lo"])
    ]
    schema = ROBOT_MAP_BOUNDARY_SCHEMA.with_metadata(_metadata("robots_map_boundaries", config))
    return pa.Table.from_pylist(rows, schema=schema)
