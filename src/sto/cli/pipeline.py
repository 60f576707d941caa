"""Pipeline subcommands of the ``sto`` command line: ``table``, ``history``,
``crosscheck``, ``figure``, ``animate``, ``report``.

``cli.py`` wires them in with :func:`add_parsers` (on its subparsers) and :data:`HANDLERS`
(command name -> handler taking the parsed arguments and returning the exit status). Bad
input raises :class:`sto.errors.InputError`, which ``cli.main`` turns into exit status 2 and
one line naming the field. For the workflow, :func:`seed_flags` builds the ``sto seed``
flags of one config case (``workflow/rules/cases.smk``) and :func:`check_config` checks
what the config schema cannot (``Snakefile``).

Examples::

    sto table cases --in results/cases/*.json --config-hash H --out results/cases.parquet
    sto table sweeps --in results/sweeps/*.json --config-hash H --out results/sweeps.parquet
    sto history --case results/cases/fig05.json --out results/histories/fig05.parquet
    sto crosscheck --cases results/cases/*.json --sweeps results/sweeps/*.json \\
        --sweep-every 5 --N 200 --config-hash H --out results/crosscheck.parquet
    sto figure fig05 --cases results/cases.parquet --histories-dir results/histories \\
        --out paper_figures/fig05.png
    sto figure fig04 --cases results/cases.parquet --sweeps results/sweeps.parquet \\
        --out paper_figures/fig04.png
    sto figure crosscheck --cases results/cases.parquet \\
        --crosscheck results/crosscheck.parquet --out paper_figures/crosscheck.png
    sto animate fig05 --cases results/cases.parquet --histories-dir results/histories \\
        --out paper_figures/animations/fig05.gif
    sto report --cases results/cases.parquet --sweeps results/sweeps.parquet \\
        --crosscheck results/crosscheck.parquet --out paper_figures/REPORT.md \\
        --captions-dir results/captions

Every command re-validates what it reads (:func:`sto.io.tables.validate_record`,
:func:`sto.io.tables.validate_frame`) before any work.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

from sto.errors import InputError, check_number
from sto.paper.catalog import CROSSCHECK_FIGURE, FIGURE_NAMES, case_id

__all__ = [
    "add_parsers",
    "HANDLERS",
    "seed_flags",
    "check_config",
    "check_case_config",
    "FIGURE_NAMES",
    "CROSSCHECK_FIGURE",
]

HISTORY_TF_TOL = 1e-6  # re-solved tf must equal the recorded tf within this
DEFAULT_DPI = 200
DEFAULT_COLLOC_N = 200
DEFAULT_SWEEP_EVERY = 5
MAX_FRAMES = 500.0  # frames of an animation
_SEED_FLAGS = (("mu", "--mu"), ("us_max", "--us-max"), ("ue_max", "--ue-max"))
_FIXED_FLAGS = (
    ("theta_s0_deg", "--theta-s0-deg"),
    ("theta_e0_deg", "--theta-e0-deg"),
    ("theta_s_f_deg", "--theta-s-f-deg"),
    ("theta_e_f_deg", "--theta-e-f-deg"),
)


def seed_flags(case: Mapping) -> str:
    """``sto seed`` flags of one entry of the config's ``cases`` section.

    ``{"distance": 1.4, "mu": 1, ...}`` -> ``"--distance 1.4 --mu 1 ..."``;
    ``{"fixed_endpoints": {"theta_s0_deg": 0, ...}, "mu": 1, ...}`` ->
    ``"--fixed-endpoints --theta-s0-deg 0 ... --mu 1 ..."``.
    """
    if "fixed_endpoints" in case:
        fe = case["fixed_endpoints"]
        parts = ["--fixed-endpoints"] + [f"{flag} {fe[key]:g}" for key, flag in _FIXED_FLAGS]
    elif "distance" in case:
        parts = [f"--distance {case['distance']:g}"]
    else:
        raise InputError("cases", "each case needs distance or fixed_endpoints", case)
    parts += [f"{flag} {case[key]:g}" for key, flag in _SEED_FLAGS if key in case]
    return " ".join(parts)


def check_config(config: Mapping) -> None:
    """Checks of a schema-validated workflow config that JSON-Schema cannot express.

    Raises :class:`InputError` naming the key: a sweep's ``d_stop`` below its ``d_start``,
    a case key that is not the file stem of its figure (:func:`sto.io.tables.case_id`), two
    cases of one figure, or a case whose parameters differ from the problem ``sto case``
    solves (:func:`check_case_config`).
    """

    for name, s in config.get("sweeps", {}).items():
        if s["d_stop"] < s["d_start"]:
            raise InputError(f"sweeps.{name}.d_stop", "must be >= d_start", s["d_stop"])
    seen: dict[str, str] = {}
    for key, case in config.get("cases", {}).items():
        fig = str(case["figure"])
        if case_id(fig) != key:
            raise InputError(f"cases.{key}", f"must be named {case_id(fig)} (figure {fig})")
        if fig in seen:
            raise InputError(f"cases.{key}.figure", f"duplicates cases.{seen[fig]}", fig)
        seen[fig] = key
        check_case_config(key, case)


#: config key of a case -> key of ``Problem.describe()``; a fixed end point's keys are nested
_ARM_KEYS = ("mu", "us_max", "ue_max")
_FIXED_KEYS = (
    ("theta_s0_deg", "ths0_deg"),
    ("theta_e0_deg", "the0_deg"),
    ("theta_s_f_deg", "ths_f_deg"),
    ("theta_e_f_deg", "the_f_deg"),
)
CONFIG_MATCH_TOL = 1e-9  # config numbers against the packaged case (exact decimals)


def check_case_config(key: str, case: Mapping) -> None:
    """The config's case must pose the problem ``sto case`` solves.

    ``sto case FIGURE`` solves the packaged printed case (:func:`sto.paper.cases.case_problem`,
    built from :func:`sto.paper.published.case_spec`, which is compared here: no solver is
    imported); the config's parameters feed the Seed guess. A config that differs would silently
    change nothing but the guess, so it stops the run before any job.

    Parameters
    ----------
    key : str
        The case's key in the config (``fig05``).
    case : mapping
        Its entry: ``figure``, ``distance`` or ``fixed_endpoints``, ``mu``, ``us_max``,
        ``ue_max`` (the schema's defaults filled in).

    Raises
    ------
    InputError
        Naming ``cases.<key>.<field>`` and the packaged value.
    """
    from sto.arm.spec import ProblemKind
    from sto.paper.published import case_spec

    want = case_spec(str(case["figure"]))
    fixed = "fixed_endpoints" in case  # the config's key (or "distance")
    kind = ProblemKind.FIXED_ENDPOINTS if fixed else ProblemKind.GIVEN_DISTANCE
    if kind != want["problem"]:
        field = "fixed_endpoints" if fixed else "distance"
        raise InputError(
            f"cases.{key}.{field}",
            f"figure {case['figure']} is a {want['problem']} problem in the packaged table",
        )
    pairs = [(f"cases.{key}.{c}", case.get(c, 1.0), want[c]) for c in _ARM_KEYS]
    if kind == ProblemKind.GIVEN_DISTANCE:
        if "distance" not in case:
            raise InputError(f"cases.{key}", "needs distance or fixed_endpoints")
        pairs.append((f"cases.{key}.distance", case["distance"], want["D"]))
    else:
        fe = case["fixed_endpoints"]
        pairs += [
            (f"cases.{key}.fixed_endpoints.{c}", fe.get(c, 0.0), want[d]) for c, d in _FIXED_KEYS
        ]
    for field, got, expected in pairs:
        if abs(float(got) - float(expected)) > CONFIG_MATCH_TOL:
            raise InputError(
                field,
                f"must be {expected:g}, the packaged case that `sto case` solves "
                f"(figure {case['figure']})",
                got,
            )


# -- handlers --------------------------------------------------------------------------------
def cmd_table(a) -> int:
    """``sto table cases|sweeps``: JSON records -> one parquet table."""
    from sto.io import tables

    records = tables.read_records(a.inputs)
    if a.kind == "cases":
        table = tables.cases_table(tables.case_rows(records), a.config_hash)
    else:
        table = tables.sweeps_table(tables.sweep_rows(records), a.config_hash)
    tables.write_table(table, a.out)
    if not a.quiet:
        print(f"sto table {a.kind}: {table.num_rows} rows -> {a.out}", file=sys.stderr)
    return 0


def cmd_history(a) -> int:
    """``sto history``: re-solve one case from its record (warm start) and sample it."""
    write_history(a.case, a.out, a.config_hash, a.quiet)
    return 0


def write_history(
    case: str, out: str, config_hash: str = "", quiet: bool = False, prog: str = "sto history"
) -> None:
    """Re-solve the case record in the JSON file ``case`` (warm start from its switch
    times, no switch insertion) and write its time history to ``out`` (parquet); what
    ``sto history`` and ``sto case --history`` do (``prog`` begins their messages)."""
    from sto.api import solve
    from sto.arm.guess import ArmGuess
    from sto.arm.problems import problem_from_spec
    from sto.io import tables

    records = tables.read_records([case])
    if len(records) != 1:
        raise InputError(case, "must hold exactly one case record", f"{len(records)} records")
    record = records[0]
    problem = problem_from_spec(record, where=record.get("_source", "record"))
    guess = ArmGuess.from_record(tables.validate_record(record))
    sol = solve(problem, guess, insert=False)
    dtf = abs(sol.tf - float(record["tf"]))
    if dtf > HISTORY_TF_TOL:
        print(
            f"{prog}: warning: re-solved tf = {sol.tf:.6f} differs from the recorded "
            f"{float(record['tf']):.6f} of {case} by {dtf:.1e}",
            file=sys.stderr,
        )
    table = tables.history_table(sol, figure=str(record.get("figure", "")), config=config_hash)
    tables.write_table(table, out)
    if not quiet:
        print(
            f"{prog}: {record.get('figure', '')} time history: tf = {sol.tf:.6f} ({sol.status}, "
            f"{sol.seconds * 1e3:.1f} ms), {table.num_rows} nodes -> {out}",
            file=sys.stderr,
        )


def _mesh_study(a) -> int:
    """``sto crosscheck --cases ... --mesh-study OUT``: every case with a resolved singular
    arc against collocation on 200, 400 and 800 intervals, Richardson-extrapolated."""
    from sto.io import tables
    from sto.io.records import write_json
    from sto.paper.crosscheck import mesh_study

    if not a.cases:
        raise InputError("--cases", "--mesh-study needs case records")
    N = check_number("--mesh-study-N", a.mesh_study_N, lo=10.0, hi=1000.0)
    if N != int(N):
        raise InputError("--mesh-study-N", "must be an integer in [10, 1000]", a.mesh_study_N)
    records = tables.read_records(a.cases)
    tables.case_rows(records)  # validated as `sto table` does
    out = []
    for rec in records:
        row = mesh_study(rec, Ns=(int(N), 2 * int(N), 4 * int(N)))
        if row is not None:
            out.append(row)
            if not a.quiet:
                print(
                    f"[sto crosscheck] mesh study Fig. {row['figure']}: collocation "
                    f"{row['tf_colloc']} -> {row['tf_extrapolated']:.8f} +- {row['error']:.1e}, "
                    f"singular {row['tf_singular']:.8f} ({row['diff']:+.1e})",
                    file=sys.stderr,
                )
    write_json(a.mesh_study, out)
    return 0


def cmd_crosscheck(a) -> int:
    """``sto crosscheck``: every case and every K-th sweep point by direct collocation."""
    from sto.io import tables
    from sto.paper.crosscheck import FLAG_TOL, MESH_ERROR_METHOD, crosscheck_records

    N = check_number("--N", a.N, lo=2.0)
    every = check_number("--sweep-every", a.sweep_every, lo=1.0)
    if N != int(N):
        raise InputError("--N", "must be an integer >= 2", a.N)
    if every != int(every):
        raise InputError("--sweep-every", "must be an integer >= 1", a.sweep_every)
    if a.mesh_study:
        return _mesh_study(a)
    if not a.out:
        raise InputError("--out", "required (the cross-check table to write)")
    if a.merge:
        return _merge_crosscheck(a)
    if not a.cases and not a.sweeps:
        raise InputError("--cases", "give case records, sweep records (--sweeps) or --merge")
    records = tables.read_records(a.cases) if a.cases else []
    tables.case_rows(records)  # validated as `sto table` does: bad input stops here
    points = []
    for path in a.sweeps or []:
        sweep = tables.read_records([path])
        for rec in sweep:
            tables.validate_record(rec)
        points += sweep[:: int(every)]
    say = None
    if not a.quiet:

        def say(msg: str) -> None:
            print(f"[sto crosscheck] {msg}", file=sys.stderr, flush=True)

    compiled = a.compiled_solvers
    rows, skipped = crosscheck_records(
        records, int(N), progress=say, multistart=not a.no_case_multistart, compiled=compiled
    )
    more, skip2 = crosscheck_records(
        points, int(N), progress=say, multistart=not a.no_sweep_multistart, compiled=compiled
    )
    rows, skipped = rows + more, skipped + skip2
    extra = {
        "N": int(N),
        "sweep_every": int(every),
        "mesh_error_method": MESH_ERROR_METHOD,
        "flag_tol": FLAG_TOL,
        "skipped": "; ".join(skipped),
    }
    # the report says whether the cases / the sweep points had the multistart (not
    # inferred from the rows: a point whose multistart failed has NaN there too)
    if records:
        extra["case_multistart"] = "false" if a.no_case_multistart else "true"
    if points:
        extra["sweep_multistart"] = "false" if a.no_sweep_multistart else "true"
    table = tables.crosscheck_table(rows, a.config_hash, extra)
    tables.write_table(table, a.out)
    if not a.quiet:
        n_flag = sum(r["flag_lower"] for r in rows)
        n_fail = sum(not r["colloc_success"] for r in rows)
        print(
            f"sto crosscheck: {len(rows)} rows ({len(skipped)} skipped, {n_flag} flagged, "
            f"{n_fail} failed) -> {a.out}",
            file=sys.stderr,
        )
    return 0


def _merge_crosscheck(a) -> int:
    """``sto crosscheck --merge``: cross-check tables joined, rows in the given order; the
    parts must agree on N and sweep_every; their skipped records are joined."""
    import pyarrow.parquet as pq

    from sto.io import tables

    rows, extra = [], {}
    for path in a.merge:
        tables.read_table(path, tables.CROSSCHECK_SCHEMA)  # readable, the right columns
        meta = tables.table_metadata(path)
        for key in ("N", "sweep_every", "mesh_error_method", "flag_tol"):
            if key in extra and meta.get(key) != extra[key]:
                raise InputError("--merge", f"parts differ in {key}", path)
            extra[key] = meta.get(key)
        if "case_multistart" in meta:  # from the part with the cases
            extra["case_multistart"] = meta["case_multistart"]
        sweep_ms = meta.get("sweep_multistart")  # from the parts with sweep points
        if sweep_ms is not None:
            if extra.get("sweep_multistart", sweep_ms) != sweep_ms:
                raise InputError("--merge", "parts differ in sweep_multistart", path)
            extra["sweep_multistart"] = sweep_ms
        skipped = meta.get("skipped", "")
        extra["skipped"] = "; ".join(x for x in (extra.get("skipped", ""), skipped) if x)
        rows += pq.read_table(path).to_pylist()
    tables.write_table(tables.crosscheck_table(rows, a.config_hash, extra), a.out)
    if not a.quiet:
        print(f"sto crosscheck: {len(rows)} rows merged -> {a.out}", file=sys.stderr)
    return 0


def _read_checked(path: str, kind: str):
    """The cases or sweeps table at ``path``, every row re-validated
    (:func:`sto.io.tables.validate_frame`)."""
    from sto.io import tables

    schema = tables.CASES_SCHEMA if kind == "cases" else tables.SWEEPS_SCHEMA
    df = tables.read_table(path, schema)
    tables.validate_frame(df, kind, str(path))
    return df


class _Histories(Mapping):
    """Time histories of the cases, read on demand from ``<dir>/<case_id>.parquet``."""

    def __init__(self, directory: str | None):
        self.directory = directory
        self._cache: dict = {}

    def __getitem__(self, figure: str):
        from sto.io import tables

        if self.directory is None:
            raise InputError("--histories-dir", f"is needed to draw the case of figure {figure}")
        if figure not in self._cache:
            path = Path(self.directory) / f"{case_id(figure)}.parquet"
            if not path.exists():
                raise InputError(str(path), f"missing (time history of figure {figure})")
            self._cache[figure] = tables.read_table(path, tables.HISTORY_SCHEMA)
        return self._cache[figure]

    def __iter__(self) -> Iterator[str]:
        return iter(self._cache)

    def __len__(self) -> int:
        return len(self._cache)


def cmd_figure(a) -> int:
    """``sto figure NAME [NAME ...]``: paper figures as PNG and PDF; several in one
    process (the pipeline's two figure jobs: each process pays ~1.1 s of start-up,
    matplotlib and pandas, against ~1.1 s of drawing a figure)."""
    from sto.io import tables

    if (a.out is None) == (a.out_dir is None):
        raise InputError("--out/--out-dir", "give one: --out PNG (one figure) or --out-dir DIR")
    if a.out is not None and len(a.name) != 1:
        raise InputError("--out", "names one figure: several need --out-dir", a.out)
    if a.out is not None and Path(a.out).suffix.lower() not in (".png", ".pdf"):
        raise InputError("--out", "must end in .png or .pdf (both are written)", a.out)
    dpi = check_number("--dpi", a.dpi, lo=10.0, hi=2000.0)
    cases = _read_checked(a.cases, "cases")
    need = {n: _figure_input(a, n) for n in a.name}  # every option checked before drawing
    sweeps = _read_checked(a.sweeps, "sweeps") if "sweeps" in need.values() else None
    crosscheck = None
    if "crosscheck" in need.values():
        crosscheck = tables.read_table(a.crosscheck, tables.CROSSCHECK_SCHEMA)
    histories = _Histories(a.histories_dir)  # each read once, for every figure
    for name in a.name:
        out = Path(a.out) if a.out is not None else Path(a.out_dir) / f"{name}.png"
        _draw_figure(name, cases, sweeps, crosscheck, histories, out, dpi)
        if not a.quiet:
            print(f"sto figure: {name} -> {out.with_suffix('.png')} (+ .pdf)", file=sys.stderr)
    return 0


def _figure_input(a, name: str) -> str:
    """The table ``name`` draws from beside the cases ("crosscheck", "sweeps" or
    "histories"); InputError where its option is missing."""
    from sto.paper import figures as plots

    if name == CROSSCHECK_FIGURE:
        if a.crosscheck is None:
            raise InputError("--crosscheck", f"is needed for {name}")
        return "crosscheck"
    if name in plots.SWEEP_FIGURES:
        if a.sweeps is None:
            raise InputError("--sweeps", f"is needed for {name}")
        return "sweeps"
    if a.histories_dir is None:
        raise InputError("--histories-dir", f"is needed for {name}")
    return "histories"


def _draw_figure(name, cases, sweeps, crosscheck, histories, out: Path, dpi) -> None:
    """Figure ``name`` written to ``out`` (.png) and beside it (.pdf)."""
    from sto.paper import figures as plots

    if name == CROSSCHECK_FIGURE:
        fig = plots.crosscheck_figure(crosscheck, cases)
    elif name in plots.SWEEP_FIGURES:
        fig = plots.SWEEP_FIGURES[name](sweeps, cases)
    else:
        fig = plots.TRAJECTORY_FIGURES[name](cases, histories)
    out.parent.mkdir(parents=True, exist_ok=True)
    plots.save_figure(fig, out.with_suffix(".png"), dpi)
    # the constrained layout of the PNG's draw, kept: the PDF does not run it again (it
    # is in figure fractions, the same at any resolution; ~0.6 s of each figure job)
    fig.set_layout_engine("none")
    plots.save_figure(fig, out.with_suffix(".pdf"), dpi)
    import matplotlib.pyplot as plt

    plt.close(fig)


def cmd_animate(a) -> int:
    """``sto animate CASE [CASE ...]``: printed cases as GIFs (arm, tip path, control
    cursor); several in one process (the pipeline's one job: each process pays ~1.1 s of
    start-up, matplotlib and pandas, against ~1.2 s of drawing a case)."""
    from sto.paper.animations import case_gif

    if (a.out is None) == (a.out_dir is None):
        raise InputError("--out/--out-dir", "give one: --out GIF (one case) or --out-dir DIR")
    if a.out is not None and len(a.case) != 1:
        raise InputError("--out", "names one GIF: several cases need --out-dir", a.out)
    if a.out is not None and Path(a.out).suffix.lower() != ".gif":
        raise InputError("--out", "must end in .gif", a.out)
    frames = check_number("--frames", a.frames, lo=2.0, hi=MAX_FRAMES)
    fps = check_number("--fps", a.fps, lo=1.0, hi=50.0)
    dpi = check_number("--dpi", a.dpi, lo=10.0, hi=300.0)
    if frames != int(frames) or fps != int(fps):
        raise InputError("--frames/--fps", "must be integers", f"{a.frames}/{a.fps}")
    cases = _read_checked(a.cases, "cases")
    by_id = {case_id(str(r["figure"])): r for _, r in cases.iterrows()}
    missing = [c for c in a.case if c not in by_id]
    if missing:
        raise InputError("case", f"not in {a.cases} (e.g. fig05)", " ".join(missing))
    histories = _Histories(a.histories_dir)
    for c in a.case:  # every input checked above: no GIF is written from a bad call
        out = Path(a.out) if a.out is not None else Path(a.out_dir) / f"{c}.gif"
        out.parent.mkdir(parents=True, exist_ok=True)
        case_gif(by_id[c], histories[str(by_id[c]["figure"])], out, int(frames), int(fps), dpi)
        if not a.quiet:
            print(f"sto animate: {c} -> {out}", file=sys.stderr)
    return 0


def cmd_report(a) -> int:
    """``sto report``: the Markdown reproduction report."""
    from sto.io import tables
    from sto.paper.captions import figure_captions
    from sto.paper.report import check_claims, report_markdown

    cases = _read_checked(a.cases, "cases")
    sweeps = _read_checked(a.sweeps, "sweeps")
    crosscheck = crosscheck_meta = None
    if a.crosscheck is not None:
        crosscheck = tables.read_table(a.crosscheck, tables.CROSSCHECK_SCHEMA)
        crosscheck_meta = tables.table_metadata(a.crosscheck)
    claims = check_claims(sweeps, cases)
    study = None
    if getattr(a, "mesh_study", None):
        from sto.io.records import read_json

        study = read_json("--mesh-study", a.mesh_study)
        if not isinstance(study, list):
            raise InputError("--mesh-study", "must be a JSON list (sto crosscheck --mesh-study)")
    text = report_markdown(
        cases,
        sweeps,
        tables.table_metadata(a.cases),
        crosscheck=crosscheck,
        crosscheck_meta=crosscheck_meta,
        claims=claims,
        mesh_study=study,
    )
    if getattr(a, "sweep_link", None):
        from sto.arm.sweep import merge_summaries
        from sto.io.records import read_json
        from sto.paper.report import sweep_link_section

        parts = []
        for path in a.sweep_link:
            parts.append(read_json("--sweep-link", path))
            if not isinstance(parts[-1], dict):
                raise InputError("--sweep-link", "must be a JSON object (a summary)", path)
        summary = merge_summaries(parts)
        text = text.rstrip("\n") + "\n\n" + "\n".join(sweep_link_section(summary)) + "\n"
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    if a.captions_dir is not None:
        d = Path(a.captions_dir)
        d.mkdir(parents=True, exist_ok=True)
        for name, caption in figure_captions(cases, claims, crosscheck).items():
            (d / f"{name}.rst").write_text(caption + "\n")
    if not a.quiet:
        print(f"sto report: -> {out}", file=sys.stderr)
    return 0


HANDLERS: dict[str, Callable[[argparse.Namespace], int]] = {
    "table": cmd_table,
    "history": cmd_history,
    "crosscheck": cmd_crosscheck,
    "figure": cmd_figure,
    "animate": cmd_animate,
    "report": cmd_report,
}


# -- parsers ---------------------------------------------------------------------------------
def _add_table(sub, fmt) -> None:
    """The ``sto table`` parser."""
    p = sub.add_parser(
        "table",
        help="collect JSON solution records into a parquet table",
        description="Collect the JSON records of `sto case` (cases) or `sto sweep` (sweeps) "
        "into one parquet table (schemas: sto.io.tables).",
        epilog="example:\n  sto table cases --in results/cases/*.json --config-hash H "
        "--out results/cases.parquet",
        formatter_class=fmt,
    )
    p.add_argument("kind", choices=("cases", "sweeps"), help="which table")
    p.add_argument("--in", dest="inputs", nargs="+", required=True, metavar="JSON")
    p.add_argument("--config-hash", default="", metavar="H", help="stored in the file metadata")
    p.add_argument("--out", required=True, metavar="PARQUET")
    p.add_argument("--quiet", "-q", action="store_true", help="no summary on stderr")


def _add_history(sub, fmt) -> None:
    """The ``sto history`` parser."""
    p = sub.add_parser(
        "history",
        help="time history of one solved case (parquet)",
        description="Re-solve one case from its JSON record (warm start, no switch "
        "insertion) and write its states, controls, H_u and H at the RK4 nodes.",
        epilog="example:\n  sto history --case results/cases/fig05.json "
        "--out results/histories/fig05.parquet",
        formatter_class=fmt,
    )
    p.add_argument("--case", required=True, metavar="JSON", help="record of `sto case`")
    p.add_argument("--out", required=True, metavar="PARQUET")
    p.add_argument("--config-hash", default="", metavar="H", help="stored in the file metadata")
    p.add_argument("--quiet", "-q", action="store_true", help="no summary on stderr")


def _add_crosscheck(sub, fmt) -> None:
    """The ``sto crosscheck`` parser."""
    p = sub.add_parser(
        "crosscheck",
        help="solve the cases again by direct collocation (CasADi + IPOPT), parquet",
        description="Solve every case record and every K-th point of each sweep record file "
        "again by direct collocation (multiple shooting, piecewise constant controls on N "
        "intervals), warm-started from the record and from the default multistart; keep the "
        "better, estimate its mesh error by doubling N, and flag records where collocation "
        "is lower than STO by more than the mesh error + 1e-3 (schema: "
        "sto.io.tables.CROSSCHECK_SCHEMA). Records of other problems (Fig. 15 while its case "
        "is unstated) are skipped and named in the file metadata.",
        epilog="example:\n  sto crosscheck --cases results/cases/*.json --sweeps "
        "results/sweeps/*.json --sweep-every 5 --N 200 --out results/crosscheck.parquet",
        formatter_class=fmt,
    )
    p.add_argument("--cases", nargs="*", default=[], metavar="JSON", help="`sto case` records")
    p.add_argument("--sweeps", nargs="*", default=[], metavar="JSON", help="`sto sweep` records")
    p.add_argument(
        "--merge",
        nargs="+",
        metavar="PARQUET",
        help="instead of solving: join cross-check tables (e.g. a cases part and a sweeps "
        "part run as two jobs) into one, rows in the given order",
    )
    p.add_argument(
        "--mesh-study",
        metavar="JSON",
        help="instead of the table: every case (--cases) with a resolved singular arc "
        "against collocation on N, 2N and 4N intervals (warm; --mesh-study-N), "
        "Richardson-extrapolated, "
        "written to JSON (the report's mesh-converged value of Fig. 7)",
    )
    p.add_argument(
        "--mesh-study-N",
        default="200",
        metavar="N",
        help="the mesh study's coarsest mesh: N, 2N and 4N intervals (200)",
    )
    p.add_argument(
        "--no-sweep-multistart",
        action="store_true",
        help="sweep points: collocation from the STO record (warm) only, no default "
        "multistart (for points where `sto sweep-audit` already ran the default multistart, "
        "on its own mesh: the pipeline's every-point audit); the printed cases keep both",
    )
    p.add_argument(
        "--no-case-multistart",
        action="store_true",
        help="cases: collocation from the STO record (warm) only, no default multistart "
        "(the pipeline's smoke runs, config crosscheck.case_multistart: false; a "
        "lower minimum elsewhere, Fig. 12 beside Fig. 11, is then not looked for)",
    )
    p.add_argument(
        "--sweep-every",
        default=str(DEFAULT_SWEEP_EVERY),
        metavar="K",
        help=f"check every K-th point of each sweep file, from the first ({DEFAULT_SWEEP_EVERY})",
    )
    p.add_argument(
        "--N",
        default=str(DEFAULT_COLLOC_N),
        metavar="N",
        help=f"collocation mesh intervals ({DEFAULT_COLLOC_N}; mesh error: a solve on 2N)",
    )
    p.add_argument(
        "--compiled-solvers",
        metavar="DIR",
        help="solve with IPOPT solvers compiled to machine code (CasADi JIT, the system C "
        "compiler), each compiled once and kept in DIR for later runs: the same tf to "
        "rounding, faster cross-checks (benchmarks/RESULTS.md); default: uncompiled",
    )
    p.add_argument("--config-hash", default="", metavar="H", help="stored in the file metadata")
    p.add_argument("--out", metavar="PARQUET", help="the table (required but with --mesh-study)")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")


def _add_figure(sub, fmt) -> None:
    """The ``sto figure`` parser."""
    p = sub.add_parser(
        "figure",
        help="draw figures of the paper (PNG and PDF)",
        description="Draw figures of the paper from the pipeline's tables; the PNG and "
        "the PDF of each are written side by side. Several figures in one call share the "
        "start-up (DIR/<name>.png and .pdf each).",
        epilog="examples:\n  sto figure fig05 --cases results/cases.parquet "
        "--histories-dir results/histories --out paper_figures/fig05.png\n"
        "  sto figure fig04 --cases results/cases.parquet --sweeps results/sweeps.parquet "
        "--out paper_figures/fig04.png\n"
        "  sto figure fig05 fig06 --cases results/cases.parquet "
        "--histories-dir results/histories --out-dir paper_figures",
        formatter_class=fmt,
    )
    p.add_argument(
        "name", nargs="+", choices=(*FIGURE_NAMES, CROSSCHECK_FIGURE), help="figures to draw"
    )
    p.add_argument("--cases", required=True, metavar="PARQUET", help="the cases table")
    p.add_argument("--sweeps", metavar="PARQUET", help="the sweeps table (figs 4, 10, 13)")
    p.add_argument("--histories-dir", metavar="DIR", help="time histories (trajectory figures)")
    p.add_argument("--crosscheck", metavar="PARQUET", help="`sto crosscheck` table (crosscheck)")
    p.add_argument("--out", metavar="PNG", help="output of one figure; .pdf written beside")
    p.add_argument("--out-dir", metavar="DIR", help="DIR/<name>.png and .pdf for each figure")
    p.add_argument("--dpi", default=str(DEFAULT_DPI), help=f"PNG resolution ({DEFAULT_DPI})")
    p.add_argument("--quiet", "-q", action="store_true", help="no summary on stderr")


def _add_report(sub, fmt) -> None:
    """The ``sto report`` parser."""
    p = sub.add_parser(
        "report",
        help="write the reproduction report (Markdown)",
        description="Every printed number beside the reproduced one, the errata of the "
        "printed text, and what is not reproduced and why (certificate values).",
        epilog="example:\n  sto report --cases results/cases.parquet "
        "--sweeps results/sweeps.parquet --out paper_figures/REPORT.md",
        formatter_class=fmt,
    )
    p.add_argument("--cases", required=True, metavar="PARQUET")
    p.add_argument("--sweeps", required=True, metavar="PARQUET")
    p.add_argument(
        "--crosscheck", metavar="PARQUET", help="`sto crosscheck` table: adds its section"
    )
    p.add_argument(
        "--mesh-study",
        metavar="JSON",
        help="`sto crosscheck --mesh-study` output: the singular optimum of each case "
        "against a Richardson-extrapolated collocation, in the singular-arc section",
    )
    p.add_argument(
        "--sweep-link",
        metavar="JSON",
        nargs="+",
        help="summaries of `sto sweep-link` (and of `sto sweep-audit`, one per set): adds "
        "their section",
    )
    p.add_argument("--out", required=True, metavar="MD")
    p.add_argument(
        "--captions-dir",
        metavar="DIR",
        help="also write DIR/<figure>.rst, the captions of Snakemake's HTML report",
    )
    p.add_argument("--quiet", "-q", action="store_true", help="no summary on stderr")


def _add_animate(sub, fmt) -> None:
    """The ``sto animate`` parser."""
    from sto.paper.catalog import ANIMATION_FPS as DEFAULT_FPS
    from sto.paper.catalog import ANIMATION_FRAMES as DEFAULT_FRAMES

    p = sub.add_parser(
        "animate",
        help="animate printed cases (GIF)",
        description="The arm of a printed case moving along its time-optimal trajectory, "
        "its tip path traced, and a cursor running along both controls; a GIF (Pillow). "
        "Several cases in one call share the start-up (DIR/<case>.gif each).",
        epilog="examples:\n  sto animate fig05 --cases results/cases.parquet "
        "--histories-dir results/histories --out paper_figures/animations/fig05.gif\n"
        "  sto animate fig05 fig06 --cases results/cases.parquet "
        "--histories-dir results/histories --out-dir paper_figures/animations",
        formatter_class=fmt,
    )
    p.add_argument("case", nargs="+", help="file stem of each case: fig03a, fig05, ..., fig15opt")
    p.add_argument("--cases", required=True, metavar="PARQUET", help="the cases table")
    p.add_argument("--histories-dir", required=True, metavar="DIR", help="time histories")
    p.add_argument("--out", metavar="GIF", help="the GIF of one case")
    p.add_argument("--out-dir", metavar="DIR", help="DIR/<case>.gif for each case")
    p.add_argument("--frames", default=str(DEFAULT_FRAMES), help=f"({DEFAULT_FRAMES})")
    p.add_argument("--fps", default=str(DEFAULT_FPS), help=f"frames per second ({DEFAULT_FPS})")
    p.add_argument("--dpi", default="60", help="frame resolution (60)")
    p.add_argument("--quiet", "-q", action="store_true", help="no summary on stderr")


def add_parsers(sub) -> None:
    """Add ``table``, ``history``, ``crosscheck``, ``figure`` and ``report`` to argparse
    subparsers (one function per command).

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``sto`` parser's subparsers.
    """
    fmt = argparse.RawDescriptionHelpFormatter
    _add_table(sub, fmt)
    _add_history(sub, fmt)
    _add_crosscheck(sub, fmt)
    _add_figure(sub, fmt)
    _add_animate(sub, fmt)
    _add_report(sub, fmt)
