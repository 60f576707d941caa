"""Parquet tables of the pipeline: schemas, rows from JSON records, readers and writers.

Four tables, tidy, with the column names of ``shared/paper/published_values.csv`` where
they overlap (``figure``, ``problem``, ``mu``, ``us_max``, ``ue_max``, ``D``, ``ths_f_deg``,
``the_f_deg``, ``tf``, ``ts``, ``te``), switch times as ``list<double>`` columns:

- ``results/cases.parquet`` (:data:`CASES_SCHEMA`): one row per printed trajectory
  (``figure`` = ``"3a"``, ``"3b"``, ``"5"``, ..., ``"15opt"``, ``"15conv"``), with the
  printed values beside the reproduced ones (``tf_printed``, ``the0_printed``,
  ``ts_printed``, ``te_printed``; null where the paper prints nothing);
- ``results/sweeps.parquet`` (:data:`SWEEPS_SCHEMA`): one row per (mu, us_max, ue_max, D);
- ``results/histories/<case>.parquet`` (:data:`HISTORY_SCHEMA`): the time history of one
  case, sampled at the RK4 nodes of its certificate (states, controls, H_u and H);
- ``results/crosscheck.parquet`` (:data:`CROSSCHECK_SCHEMA`): every case and a subset of the
  sweep points solved again by direct collocation (:mod:`sto.paper.crosscheck`).

The input records are the JSON objects of :meth:`sto.Solution.to_dict` plus ``figure``,
``regime`` and ``local_minima`` where present. Every table carries the package version and
the config hash in its parquet file metadata (:data:`META_VERSION`, :data:`META_CONFIG`).
This module reads and writes the tables (:func:`write_table`, :func:`read_table`) and
reads the records (:func:`read_records`); :mod:`sto.io.records` writes them, and the
figures and animations are saved by :func:`sto.paper.figures.save_figure` and
:mod:`sto.paper.animations`. Problems and guesses are built where they are defined
(:func:`sto.arm.problems.problem_from_spec`, :meth:`sto.Guess.from_record`).

No table holds a run detail (:data:`sto.io.records.RUN_DETAIL_KEYS`: wall times, iteration
counts), and :func:`write_table` fixes every parquet writer option, so two runs on the same
inputs and library versions give byte-identical files (timings go to the job logs and to
``benchmarks/``).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from sto.arm.limits import ANGLE_MAX_DEG, D_MAX, TF_MAX
from sto.arm.regimes import REGIMES, regime
from sto.arm.spec import END_ANGLES, ProblemKind, problem_fields
from sto.core.status import Status, Verdict
from sto.errors import InputError, check_number
from sto.paper.catalog import case_id

__all__ = [
    "CASES_SCHEMA",
    "SWEEPS_SCHEMA",
    "HISTORY_SCHEMA",
    "CROSSCHECK_SCHEMA",
    "REGIMES",
    "regime",
    "config_hash",
    "case_id",
    "read_records",
    "validate_record",
    "validate_frame",
    "derive_status",
    "case_rows",
    "sweep_rows",
    "cases_table",
    "sweeps_table",
    "history_table",
    "crosscheck_table",
    "write_table",
    "read_table",
    "table_metadata",
]

META_VERSION = b"sto_version"
META_CONFIG = b"config_hash"
META_TABLE = b"table"


_SINGULAR_ARC = pa.struct(
    [("control", pa.string()), ("t_start", pa.float64()), ("t_end", pa.float64())]
)
_LOCAL_MIN = pa.struct(
    [
        ("tf", pa.float64()),
        ("ts", pa.list_(pa.float64())),
        ("te", pa.list_(pa.float64())),
        ("status", pa.string()),
    ]
)

# -- schemas -------------------------------------------------------------------------------
_SOLUTION_FIELDS = [
    pa.field("problem", pa.string(), nullable=False),
    pa.field("mu", pa.float64()),
    pa.field("us_max", pa.float64()),
    pa.field("ue_max", pa.float64()),
    pa.field("D", pa.float64()),
    pa.field("ths0_deg", pa.float64()),
    pa.field("the0_deg", pa.float64()),
    pa.field("ths_f_deg", pa.float64()),
    pa.field("the_f_deg", pa.float64()),
    pa.field("tf", pa.float64(), nullable=False),
    pa.field("theta_e0", pa.float64()),  # rad; the0_rad of published_values.csv
    pa.field("ts", pa.list_(pa.float64()), nullable=False),
    pa.field("te", pa.list_(pa.float64()), nullable=False),
    pa.field("us0", pa.int8()),
    pa.field("ue0", pa.int8()),
    pa.field("n_ts", pa.int32(), nullable=False),
    pa.field("n_te", pa.int32(), nullable=False),
    pa.field("regime", pa.string(), nullable=False),
    pa.field("status", pa.string(), nullable=False),
    pa.field("converged", pa.bool_(), nullable=False),
    pa.field("terminal_residual", pa.float64(), nullable=False),
    pa.field("switching_violation", pa.float64(), nullable=False),
    pa.field("hamiltonian_spread", pa.float64(), nullable=False),
    pa.field("hamiltonian_max_abs", pa.float64()),
    pa.field("transversality_residual", pa.float64()),
    pa.field("switch_gradient", pa.float64()),
    pa.field("singular_violation", pa.float64()),
    pa.field("singular_arcs", pa.list_(_SINGULAR_ARC)),
    pa.field("ssc", pa.string()),  # second-order sufficient conditions: holds/fails/undecided
    pa.field("ssc_min_eigenvalue", pa.float64()),  # smallest reduced Hessian eigenvalue, 1/time
    pa.field("failed", pa.list_(pa.string())),
    pa.field("method", pa.string()),
    pa.field("message", pa.string()),
    pa.field("n_local_minima", pa.int32(), nullable=False),
    pa.field("local_minima", pa.list_(_LOCAL_MIN)),
    # the singular arc resolved by the direct fallback (sto.arm.singular), null without one
    pa.field("tf_singular", pa.float64()),
    pa.field("singular_status", pa.string()),
    pa.field("singular_control", pa.string()),
    pa.field("singular_junctions", pa.list_(pa.float64())),  # where u leaves/returns to a bound
    pa.field("singular_M", pa.int32()),
    pa.field("singular_error", pa.float64()),  # |tf_M - tf_M/2|, time units
    pa.field("singular_t", pa.list_(pa.float64())),  # (M + 1,) grid on [a, b]
    pa.field("singular_u", pa.list_(pa.float64())),  # (M,) the control on it, torque units
]

_PRINTED_FIELDS = [
    pa.field("tf_printed", pa.float64()),
    pa.field("the0_printed", pa.float64()),  # rad
    pa.field("ts_printed", pa.list_(pa.float64())),  # null: not printed
    pa.field("te_printed", pa.list_(pa.float64())),
    pa.field("printed_note", pa.string()),
]

#: `sto case`: the search without the printed values (issue 9); null in older records
_NO_GUESS_FIELDS = [
    pa.field("tf_no_guess", pa.float64()),  # best certified tf without the printed start
    pa.field("found_without_printed", pa.bool_()),  # ... reaches the record's tf
]

CASES_SCHEMA = pa.schema(
    [
        pa.field("figure", pa.string(), nullable=False),
        *_SOLUTION_FIELDS,
        pa.field("chosen", pa.string()),  # `sto case`: which minimum the record is, and why
        *_PRINTED_FIELDS,
        *_NO_GUESS_FIELDS,
    ]
)
SWEEPS_SCHEMA = pa.schema(_SOLUTION_FIELDS)
HISTORY_SCHEMA = pa.schema(
    [
        pa.field(name, pa.float64(), nullable=False)
        for name in (
            "t",
            "omega_s",
            "omega_e",
            "theta_e",
            "theta_s",
            "u_s",
            "u_e",
            "H_us",
            "H_ue",
            "H",
        )
    ]
)

#: direct collocation against STO, one row per record (sto.paper.crosscheck.crosscheck_record)
CROSSCHECK_SCHEMA = pa.schema(
    [
        pa.field("figure", pa.string()),  # null for a sweep point
        pa.field("source", pa.string(), nullable=False),  # record file (and [index])
        pa.field("problem", pa.string(), nullable=False),
        pa.field("regime", pa.string(), nullable=False),  # of the STO record
        pa.field("sto_status", pa.string(), nullable=False),
        pa.field("sto_chosen", pa.string()),  # `sto case`: global optimum or local minimum
        pa.field("mu", pa.float64(), nullable=False),
        pa.field("us_max", pa.float64(), nullable=False),
        pa.field("ue_max", pa.float64(), nullable=False),
        pa.field("D", pa.float64()),
        pa.field("ths0_deg", pa.float64()),
        pa.field("the0_deg", pa.float64()),
        pa.field("ths_f_deg", pa.float64()),
        pa.field("the_f_deg", pa.float64()),
        pa.field("tf_sto", pa.float64(), nullable=False),
        pa.field("tf_colloc", pa.float64()),  # the better of the two starts (NaN: failed)
        pa.field("tf_colloc_warm", pa.float64()),  # NaN where that start failed
        pa.field("tf_colloc_multistart", pa.float64()),
        pa.field("colloc_start", pa.string()),  # "warm" or "multistart"
        pa.field("theta_e0_colloc", pa.float64()),  # rad
        pa.field("N", pa.int32(), nullable=False),
        pa.field("mesh_error", pa.float64()),  # |tf_N - tf_2N|, NaN if the 2N solve failed
        pa.field("colloc_success", pa.bool_(), nullable=False),
        pa.field("colloc_status", pa.string(), nullable=False),
        pa.field("u_s_colloc", pa.list_(pa.float64()), nullable=False),  # N interval values
        pa.field("u_e_colloc", pa.list_(pa.float64()), nullable=False),
        pa.field("diff", pa.float64()),  # tf_sto - tf_colloc
        pa.field("flag_lower", pa.bool_(), nullable=False),
    ]
)

_CERT_REQUIRED = ("terminal_residual", "switching_violation", "hamiltonian_spread")
_CERT_OPTIONAL = (
    "hamiltonian_max_abs",
    "transversality_residual",
    "switch_gradient",
    "singular_violation",
    "ssc_min_eigenvalue",
)


# -- small helpers ---------------------------------------------------------------------------
def config_hash(config: Mapping) -> str:
    """A short, order-independent hash of a (JSON-serialisable) config mapping."""
    text = json.dumps(config, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


# -- records -----------------------------------------------------------------------------------
def read_records(paths: Iterable[str | Path]) -> list[dict]:
    """JSON records from files holding one object or a list of objects.

    Each record gets ``_source`` (its file) for error messages; raises
    :class:`~sto.errors.InputError` naming the file on unreadable or non-JSON input.
    """
    out: list[dict] = []
    for path in paths:
        p = Path(path)
        try:
            data = json.loads(p.read_text())
        except OSError as err:
            raise InputError(str(p), f"cannot be read ({err.strerror})") from None
        except json.JSONDecodeError as err:
            raise InputError(str(p), f"is not valid JSON (line {err.lineno})") from None
        items = data if isinstance(data, list) else [data]
        for i, rec in enumerate(items):
            if not isinstance(rec, dict):
                raise InputError(f"{p}[{i}]", "must be a JSON object (a solution record)")
            rec = dict(rec)
            rec["_source"] = f"{p}[{i}]" if isinstance(data, list) else str(p)
            out.append(rec)
    return out


def _times(where: str, field: str, value, tf: float) -> list[float]:
    """Switch times: a list, each inside (0, tf), strictly increasing."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, list | tuple):
        raise InputError(f"{where}: {field}", "must be a list of switch times", value)
    out = [check_number(f"{where}: {field}[{j}]", v) for j, v in enumerate(value)]
    for j, v in enumerate(out):
        if not 0.0 < v < tf:
            raise InputError(f"{where}: {field}[{j}]", f"must lie inside (0, tf = {tf:g})", v)
    if any(b <= a for a, b in zip(out, out[1:], strict=False)):
        raise InputError(f"{where}: {field}", "switch times must be strictly increasing", out)
    return out


def _opt_number(where: str, field: str, value, **limits) -> float | None:
    if value is None or (isinstance(value, float) and math.isnan(value) and not limits):
        return None
    return check_number(f"{where}: {field}", value, **limits)


def _sign(where: str, field: str, value) -> int | None:
    if value is None:
        return None
    v = check_number(f"{where}: {field}", value)
    if v not in (-1.0, 1.0):
        raise InputError(f"{where}: {field}", "must be +1 or -1", value)
    return int(v)


def derive_status(where: str, status, failed, passed=None) -> bool:
    """Whether the first-order conditions hold, re-derived from the certificate.

    Parameters
    ----------
    where : str
        The record's source, for error messages.
    status : str
        The record's status word.
    failed : list of str
        The certificate's failed checks (``certificate.failed``); empty: every check of
        Eqs 15-21 and the optimizer passed.
    passed : bool, optional
        ``certificate.passed`` where present; it must agree with ``failed``.

    Returns
    -------
    bool
        True when ``failed`` is empty. The status word (:meth:`Status.parse`) must
        agree: an extremal's then, ``"not converged: ..."`` otherwise; a disagreement
        raises :class:`~sto.errors.InputError` naming ``status`` (or
        ``certificate.passed``).
    """
    if not isinstance(status, str):
        raise InputError(f"{where}: status", "must be a string", status)
    ok = not list(failed)
    if passed is not None and bool(passed) != ok:
        raise InputError(
            f"{where}: certificate.passed", f"contradicts certificate.failed {list(failed)}", passed
        )
    try:
        word = Status.parse(status)
    except ValueError:
        raise InputError(f"{where}: status", f"must be one of {Status.allowed()}", status) from None
    if ok and not word.first_order:
        raise InputError(
            f"{where}: status", "must be an extremal's: the certificate has no failed check", status
        )
    if not ok and word.first_order:
        raise InputError(
            f"{where}: status",
            f"must be '{Status.NOT_CONVERGED.word(failed)}': the certificate failed",
            status,
        )
    return ok


def _problem_columns(where: str, record: Mapping, tf: float) -> dict:
    """problem, mu, bounds, D and end angles of a record, each in its range
    (:func:`sto.arm.spec.problem_fields`); D of a fixed-end-point problem and the angles
    of a given distance where present."""
    fields = problem_fields(record, where)
    kind = fields["problem"]
    row: dict = {"problem": kind.value, "mu": fields["mu"]}
    row.update(us_max=fields["us_max"], ue_max=fields["ue_max"])
    if kind is ProblemKind.GIVEN_DISTANCE:
        row["D"] = fields["D"]
    else:
        row["D"] = _opt_number(where, "D", record.get("D"), lo=0.0, hi=D_MAX)
    for key in END_ANGLES:
        v = record.get(key)
        if kind is ProblemKind.FIXED_ENDPOINTS or not _missing(v):
            v = check_number(f"{where}: {key}", v, lo=-ANGLE_MAX_DEG, hi=ANGLE_MAX_DEG)
        row[key] = None if _missing(v) else float(v)
    return row


def _missing(v) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


def _certificate_columns(where: str, cert, tf: float) -> dict:
    if not isinstance(cert, dict):
        raise InputError(f"{where}: certificate", "must be an object", cert)
    row: dict = {}
    for key in _CERT_REQUIRED:
        if key not in cert:
            raise InputError(f"{where}: certificate.{key}", "is required")
        row[key] = check_number(f"{where}: certificate.{key}", cert[key], lo=0.0)
    for key in _CERT_OPTIONAL:
        row[key] = _opt_number(where, f"certificate.{key}", cert.get(key))
    arcs = []
    for j, arc in enumerate(cert.get("singular_arcs") or []):
        w = f"{where}: certificate.singular_arcs[{j}]"
        if not isinstance(arc, list | tuple) or len(arc) != 3:
            raise InputError(w, "must be [control, t_start, t_end]")
        a = check_number(w, arc[1], lo=0.0, hi=tf)
        arcs.append(
            {"control": str(arc[0]), "t_start": a, "t_end": check_number(w, arc[2], lo=a, hi=tf)}
        )
    row["singular_arcs"] = arcs
    failed = cert.get("failed") or []
    if not isinstance(failed, list):
        raise InputError(f"{where}: certificate.failed", "must be a list of check names", failed)
    row["failed"] = [str(v) for v in failed]
    return row


_CONTROLS = ("u_s", "u_e")


def _singular_columns(where: str, sing, tf: float) -> dict:
    """The ``singular`` field of a record (:func:`sto.arm.singular.singular_record`) as
    the table's ``*singular*`` columns, validated; nulls without one."""
    keys = ("tf_singular", "singular_status", "singular_control", "singular_junctions")
    keys += ("singular_M", "singular_error", "singular_t", "singular_u")
    if sing is None:
        return dict.fromkeys(keys)
    w = f"{where}: singular"
    if not isinstance(sing, dict):
        raise InputError(w, "must be an object (sto.arm.singular.singular_record) or null", sing)
    ts = check_number(f"{w}.tf", sing.get("tf"), lo=0.0, hi=tf * (1.0 + 1e-9), lo_open=True)
    control = sing.get("control")
    if control not in (0, 1):
        raise InputError(f"{w}.control", "must be 0 (u_s) or 1 (u_e)", control)
    grid = [check_number(f"{w}.t_grid", v, lo=0.0, hi=ts) for v in sing.get("t_grid") or []]
    u = [check_number(f"{w}.u_grid", v) for v in sing.get("u_grid") or []]
    if len(grid) != len(u) + 1 or any(b < a for a, b in zip(grid, grid[1:], strict=False)):
        raise InputError(f"{w}.t_grid", "must be ascending, one longer than u_grid")
    junctions = [float(v) for v in sing.get("junctions") or []]
    return {
        "tf_singular": ts,
        "singular_status": str(sing.get("status", "")),
        "singular_control": _CONTROLS[control],
        "singular_junctions": junctions,
        "singular_M": int(check_number(f"{w}.M", sing.get("M"), lo=1)),
        "singular_error": _opt_number(w, "error", sing.get("error")),
        "singular_t": grid,
        "singular_u": u,
    }


def _local_minima(where: str, minima) -> list[dict]:
    out = []
    for j, m in enumerate(minima or []):
        w = f"{where}: local_minima[{j}]"
        if not isinstance(m, dict) or "tf" not in m:
            raise InputError(w, "must be an object with tf, ts, te, status")
        mtf = check_number(f"{w}.tf", m["tf"], lo=0.0, hi=TF_MAX, lo_open=True)
        out.append(
            {
                "tf": mtf,
                "ts": _times(w, "ts", m.get("ts", []), mtf),
                "te": _times(w, "te", m.get("te", []), mtf),
                "status": str(m.get("status", "")),
            }
        )
    return out


def validate_record(record: Mapping) -> dict:
    """One table row's solution columns from a JSON record, every field re-validated.

    Parameters
    ----------
    record : mapping
        A record of ``sto case`` / ``sto sweep`` (:meth:`sto.Solution.to_dict` + extras);
        ``_source`` (its file) prefixes error messages.

    Returns
    -------
    dict
        The columns of :data:`SWEEPS_SCHEMA`. Switch times sorted and inside (0, tf); mu,
        the torque bounds and D in the ranges of :mod:`sto.arm.limits`; ``converged``
        re-derived from the certificate (:func:`derive_status`), never trusted.

    Raises
    ------
    InputError
        Naming the first bad field, prefixed by the record's source.
    """
    where = record.get("_source", "record")
    for key in ("problem", "tf", "ts", "te", "status", "certificate"):
        if key not in record:
            raise InputError(f"{where}: {key}", "is required in a solution record")
    tf = check_number(f"{where}: tf", record["tf"], lo=0.0, hi=TF_MAX, lo_open=True)
    row = _problem_columns(where, record, tf)
    row["tf"] = tf
    row["ts"] = _times(where, "ts", record["ts"], tf)
    row["te"] = _times(where, "te", record["te"], tf)
    row["theta_e0"] = _opt_number(where, "theta_e0", record.get("theta_e0"))
    row["us0"] = _sign(where, "us0", record.get("us0"))
    row["ue0"] = _sign(where, "ue0", record.get("ue0"))
    cert = record["certificate"]
    row.update(_certificate_columns(where, cert, tf))
    row["converged"] = derive_status(where, record["status"], row["failed"], cert.get("passed"))
    row["status"] = record["status"]
    row["ssc"] = str(cert["ssc"]) if cert.get("ssc") is not None else None
    strict = Status.parse(record["status"]) is Status.STRICT_LOCAL_MINIMUM
    if strict and row["ssc"] != Verdict.HOLDS:
        raise InputError(
            f"{where}: status", "is 'strict local minimum' but certificate.ssc is not 'holds'"
        )
    row["n_ts"], row["n_te"] = len(row["ts"]), len(row["te"])
    row.update(_singular_columns(where, record.get("singular"), tf))
    reg = record.get("regime")
    if reg is None:
        reg = regime(record)
    elif reg not in REGIMES:
        raise InputError(f"{where}: regime", f"must be one of {', '.join(REGIMES)}", reg)
    row["regime"] = reg
    for key in ("method", "message"):
        row[key] = None if record.get(key) is None else str(record[key])
    row["local_minima"] = _local_minima(where, record.get("local_minima"))
    row["n_local_minima"] = len(row["local_minima"])
    return row


def validate_frame(df, kind: str, where: str = "table") -> None:
    """Re-validate the rows of a cases or sweeps table read back from parquet.

    Parameters
    ----------
    df : pandas.DataFrame
        The table (:func:`read_table`).
    kind : {"cases", "sweeps"}
        Which table; the cases table's ``figure`` must be a printed figure.
    where : str
        The file, for error messages.

    Raises
    ------
    InputError
        Naming ``<where>[row]: <column>``: the same checks as :func:`validate_record`
        (switch times, ranges, ``converged`` and ``status`` against ``failed``).
    """
    known = _published_by_figure() if kind == "cases" else {}
    for i, r in enumerate(df.to_dict("records")):
        w = f"{where}[{i}]" + (f" (figure {r.get('figure')})" if kind == "cases" else "")
        if kind == "cases" and r.get("figure") not in known:
            raise InputError(
                f"{w}: figure", f"must be a printed figure ({', '.join(known)})", r.get("figure")
            )
        tf = check_number(f"{w}: tf", r["tf"], lo=0.0, hi=TF_MAX, lo_open=True)
        _problem_columns(w, r, tf)
        _times(w, "ts", r["ts"], tf)
        _times(w, "te", r["te"], tf)
        failed = list(r["failed"]) if r.get("failed") is not None else []
        ok = derive_status(w, r["status"], failed)
        if bool(r["converged"]) != ok:
            raise InputError(f"{w}: converged", f"contradicts failed {failed}", r["converged"])


def _printed_columns(figure: str, published: Mapping) -> dict:
    """The printed values of ``figure`` (a :class:`sto.paper.published.PublishedCase` mapping)."""
    case = published.get(figure)
    if case is None:
        return {
            "tf_printed": None,
            "the0_printed": None,
            "ts_printed": None,
            "te_printed": None,
            "printed_note": None,
        }
    return {
        "tf_printed": case.tf,
        "the0_printed": case.the0_rad,
        "ts_printed": list(case.ts) if case.ts else None,
        "te_printed": list(case.te) if case.te else None,
        "printed_note": case.note,
    }


def _published_by_figure() -> dict:
    from sto.paper.published import published_cases

    return {c.figure: c for c in published_cases()}


def case_rows(records: Iterable[Mapping], published: Mapping | None = None) -> list[dict]:
    """Rows of :data:`CASES_SCHEMA`; each record needs ``figure``. Figures must be unique.

    ``published`` maps figure -> printed case (default: the packaged published values).
    """
    published = _published_by_figure() if published is None else published
    rows, seen = [], {}
    for rec in records:
        where = rec.get("_source", "record")
        fig = rec.get("figure")
        if not isinstance(fig, str) or not fig:
            raise InputError(f"{where}: figure", "is required in a case record (e.g. '5')", fig)
        if fig not in published:
            raise InputError(
                f"{where}: figure", f"must be a printed figure ({', '.join(published)})", fig
            )
        if fig in seen:
            raise InputError(f"{where}: figure", f"duplicates the case of {seen[fig]}", fig)
        seen[fig] = where
        chosen = rec.get("chosen")
        if chosen is not None and not isinstance(chosen, str):
            raise InputError(f"{where}: chosen", "must be a string", chosen)
        no_guess = {f.name: rec.get(f.name) for f in _NO_GUESS_FIELDS}
        row = {"figure": fig, **validate_record(rec), "chosen": chosen}
        rows.append({**row, **_printed_columns(fig, published), **no_guess})
    return rows


def _sweep_key(row: Mapping) -> tuple:
    return tuple(None if row[k] is None else round(row[k], 9) for k in ("mu", "us_max", "ue_max"))


def sweep_rows(records: Iterable[Mapping]) -> list[dict]:
    """Rows of :data:`SWEEPS_SCHEMA`, one per (mu, us_max, ue_max, D), sorted.

    Where several records share a key (overlapping sweep sets), the converged one with the
    lowest tf is kept (the non-converged one with the lowest tf if none converged).
    """
    best: dict[tuple, dict] = {}
    for rec in records:
        row = validate_record(rec)
        if row["D"] is None:
            where = rec.get("_source", "record")
            raise InputError(f"{where}: D", "is required in a sweep record")
        key = (*_sweep_key(row), round(row["D"], 9))
        old = best.get(key)
        if old is None or (not old["converged"], old["tf"]) > (not row["converged"], row["tf"]):
            best[key] = row

    def order(k):
        return tuple(math.inf if v is None else v for v in k)

    return [best[k] for k in sorted(best, key=order)]


def _metadata(table: str, config: str, extra: Mapping | None = None) -> dict[bytes, bytes]:
    from sto import __version__

    meta = {META_TABLE: table.encode(), META_VERSION: __version__.encode()}
    meta[META_CONFIG] = (config or "").encode()
    for k, v in (extra or {}).items():
        meta[str(k).encode()] = str(v).encode()
    return meta


def cases_table(rows: list[dict], config: str = "") -> pa.Table:
    """The cases table of ``rows`` (:func:`case_rows`) with file metadata."""
    schema = CASES_SCHEMA.with_metadata(_metadata("cases", config))
    return pa.Table.from_pylist(rows, schema=schema)


def sweeps_table(rows: list[dict], config: str = "") -> pa.Table:
    """The sweeps table of ``rows`` (:func:`sweep_rows`) with file metadata."""
    schema = SWEEPS_SCHEMA.with_metadata(_metadata("sweeps", config))
    return pa.Table.from_pylist(rows, schema=schema)


# -- histories ---------------------------------------------------------------------------------
def history_table(sol, figure: str = "", config: str = "") -> pa.Table:
    """Time history of a solved two-link problem at the RK4 nodes of its certificate.

    Columns of :data:`HISTORY_SCHEMA`: ``t``; the state (Eqs 1-4) ``omega_s``, ``omega_e``,
    ``theta_e``, ``theta_s`` (rad, rad per time unit); the controls ``u_s``, ``u_e`` (of the
    arc ending at each node); the switching functions ``H_us``, ``H_ue`` (Eq. 21) and the
    Hamiltonian ``H`` (Eq. 20). Switch times appear twice (end of one arc, start of the next
    node). File metadata: figure, tf, status, package version, config hash.
    """
    from sto.arm.model import OMEGA_E, OMEGA_S, THETA_E, THETA_S

    h = sol.history
    cols = {
        "t": h["t"],
        "omega_s": h["x"][:, OMEGA_S],
        "omega_e": h["x"][:, OMEGA_E],
        "theta_e": h["x"][:, THETA_E],
        "theta_s": h["x"][:, THETA_S],
        "u_s": h["u"][:, 0],
        "u_e": h["u"][:, 1],
        "H_us": h["H_u"][:, 0],
        "H_ue": h["H_u"][:, 1],
        "H": h["H"],
    }
    extra = {"figure": figure, "tf": repr(sol.tf), "status": sol.status}
    schema = HISTORY_SCHEMA.with_metadata(_metadata("history", config, extra))
    arrays = [_float64_array(cols[f.name]) for f in HISTORY_SCHEMA]
    return pa.Table.from_arrays(arrays, schema=schema)


def _float64_array(values) -> pa.Array:
    """``values`` as an arrow float64 array without nulls, from its buffer: the same
    array as ``pa.array``, which imports pandas to ask whether ``values`` is one of its
    objects (0.4-1.2 s of each ``sto case`` job)."""
    a = np.ascontiguousarray(values, dtype=np.float64)
    return pa.Array.from_buffers(pa.float64(), len(a), [None, pa.py_buffer(a)])


def crosscheck_table(rows: list[dict], config: str = "", extra: Mapping | None = None) -> pa.Table:
    """The cross-check table of ``rows`` (:func:`sto.paper.crosscheck.crosscheck_records`).

    ``extra`` goes into the file metadata beside the package version and the config hash
    (the cross-check stores ``N``, ``mesh_error_method``, ``flag_tol`` and ``skipped``).
    """
    schema = CROSSCHECK_SCHEMA.with_metadata(_metadata("crosscheck", config, extra))
    return pa.Table.from_pylist(rows, schema=schema)


# -- I/O ---------------------------------------------------------------------------------------
#: parquet writer options, fixed so that the bytes depend on the table only
PARQUET_OPTIONS = {
    "version": "2.6",
    "compression": "zstd",
    "compression_level": 9,
    "use_dictionary": True,
    "write_statistics": True,
    "data_page_version": "1.0",
}


def write_table(table: pa.Table, path: str | Path) -> None:
    """Write ``table`` as parquet to ``path``, creating the parent directory.

    Parameters
    ----------
    table : pyarrow.Table
        A table of this module (schema and file metadata included).
    path : str or pathlib.Path
        Output file.

    The writer options are :data:`PARQUET_OPTIONS`; the same table gives the same bytes.
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(table, p, **PARQUET_OPTIONS)


def read_table(path: str | Path, schema: pa.Schema | None = None):
    """A parquet table as a pandas DataFrame; checks the columns of ``schema`` exist."""
    p = Path(path)
    try:
        table = pq.read_table(p)
    except (OSError, pa.ArrowInvalid) as err:
        raise InputError(str(p), f"is not a readable parquet table ({err})") from None
    if schema is not None:
        missing = [n for n in schema.names if n not in table.column_names]
        if missing:
            raise InputError(f"{p}: {missing[0]}", "column is missing (wrong table?)")
    return table.to_pandas()


def table_metadata(path: str | Path) -> dict[str, str]:
    """The key/value file metadata of a parquet table (pandas' own entry left out)."""
    meta = pq.read_schema(path).metadata or {}
    return {k.decode(): v.decode() for k, v in meta.items() if k != b"pandas"}
