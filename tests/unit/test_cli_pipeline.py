"""The pipeline subcommands (sto.cli.pipeline), the figures and the report, on synthetic
tables: no global search, one warm-started solve."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib.pyplot as plt
import pytest
from test_tables import record  # the synthetic record of the table tests

from sto.cli import pipeline as cli_pipeline
from sto.errors import InputError
from sto.io import tables
from sto.paper import figures as plots
from sto.paper.catalog import FIGURE_NAMES, case_id
from sto.paper.published import published_cases
from sto.paper.report import check_claims, compare_case, report_markdown

REPO = Path(__file__).resolve().parents[2]


def parse(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="sto")
    sub = p.add_subparsers(dest="command")
    cli_pipeline.add_parsers(sub)
    return p.parse_args(argv)


def run(argv: list[str]) -> int:
    a = parse(argv)
    return cli_pipeline.HANDLERS[a.command](a)


def printed_records() -> list[dict]:
    """One record per printed case, at the printed numbers (Fig. 15 as a given distance)."""
    out = []
    for c in published_cases():
        ts = list(c.ts) or [0.9, 1.5, 2.1]
        te = list(c.te) or [1.5]
        kw = {"figure": c.figure, "tf": c.tf, "ts": ts, "te": te}
        if c.problem == "given_distance":
            kw.update(mu=c.mu, us_max=c.us_max, ue_max=c.ue_max, D=c.D, theta_e0=c.the0_rad)
        elif c.problem == "fixed_endpoints":
            kw.update(
                problem="fixed_endpoints",
                D=c.D,
                theta_e0=None,
                ths0_deg=0.0,
                the0_deg=0.0,
                ths_f_deg=c.ths_f_deg,
                the_f_deg=c.the_f_deg,
            )
        out.append(record(**kw))
    return out


def sweep_records() -> list[dict]:
    out = []
    for mu, us, scale in ((1.0, 1.0, 1.0), (2.0, 1.0, 1.2), (1.0, 0.5, 1.05)):
        for D, tf, ts in (
            (1.4, 2.16, [1.08]),
            (2.7, 3.09, [0.545, 1.545, 2.545]),
            (3.9, 2.91, [1.13, 1.455, 1.78]),
        ):
            out.append(
                record(
                    mu=mu,
                    us_max=us,
                    D=D,
                    tf=tf * scale,
                    ts=[t * scale for t in ts],
                    te=[tf * scale / 2],
                )
            )
    return out


@pytest.fixture(scope="module")
def pipeline_tables(tmp_path_factory):
    """cases.parquet, sweeps.parquet and the histories of every case (Fig. 5's, reused)."""
    d = tmp_path_factory.mktemp("pipeline")
    for rec in printed_records():
        (d / f"{case_id(rec['figure'])}.json").write_text(json.dumps(rec))
    (d / "sweep.json").write_text(json.dumps(sweep_records()))
    cases = sorted(str(p) for p in d.glob("fig*.json"))
    assert (
        run(
            [
                "table",
                "cases",
                "--in",
                *cases,
                "--config-hash",
                "h1",
                "--out",
                str(d / "cases.parquet"),
                "-q",
            ]
        )
        == 0
    )
    assert (
        run(
            [
                "table",
                "sweeps",
                "--in",
                str(d / "sweep.json"),
                "--out",
                str(d / "sweeps.parquet"),
                "-q",
            ]
        )
        == 0
    )
    hd = d / "histories"
    assert (
        run(["history", "--case", str(d / "fig05.json"), "--out", str(hd / "fig05.parquet"), "-q"])
        == 0
    )
    for rec in printed_records():
        target = hd / f"{case_id(rec['figure'])}.parquet"
        if not target.exists():
            target.write_bytes((hd / "fig05.parquet").read_bytes())
    return d


def test_tables_written_with_metadata(pipeline_tables):
    meta = tables.table_metadata(pipeline_tables / "cases.parquet")
    assert meta["config_hash"] == "h1"
    cases = tables.read_table(pipeline_tables / "cases.parquet", tables.CASES_SCHEMA)
    assert sorted(cases["figure"]) == sorted(c.figure for c in published_cases())
    sweeps = tables.read_table(pipeline_tables / "sweeps.parquet", tables.SWEEPS_SCHEMA)
    assert len(sweeps) == 9


@pytest.mark.parametrize("name", FIGURE_NAMES)
def test_every_paper_figure_draws(pipeline_tables, name):
    cases = tables.read_table(pipeline_tables / "cases.parquet")
    if name in plots.SWEEP_FIGURES:
        fig = plots.SWEEP_FIGURES[name](
            tables.read_table(pipeline_tables / "sweeps.parquet"), cases
        )
    else:
        fig = plots.TRAJECTORY_FIGURES[name](
            cases, cli_pipeline._Histories(str(pipeline_tables / "histories"))
        )
    n_axes = len(fig.axes) + sum(len(ax.child_axes) for ax in fig.axes)  # fig04: insets
    assert n_axes >= 2
    assert fig.get_layout_engine() is not None  # constrained layout
    plt.close(fig)


def test_figure_command_writes_png_and_pdf(pipeline_tables, tmp_path):
    out = tmp_path / "fig05.png"
    assert (
        run(
            [
                "figure",
                "fig05",
                "--cases",
                str(pipeline_tables / "cases.parquet"),
                "--histories-dir",
                str(pipeline_tables / "histories"),
                "--out",
                str(out),
                "--dpi",
                "40",
                "-q",
            ]
        )
        == 0
    )
    assert out.stat().st_size > 0 and out.with_suffix(".pdf").stat().st_size > 0


def test_figure_several_in_one_call_gives_the_bytes_of_one_call_each(pipeline_tables, tmp_path):
    """`sto figure A B --out-dir DIR` (the pipeline's two figure jobs) writes, figure for
    figure, the bytes of `sto figure A --out ...`."""
    argv = ["figure", "--cases", str(pipeline_tables / "cases.parquet"), "--dpi", "30", "-q"]
    argv += ["--histories-dir", str(pipeline_tables / "histories")]
    argv += ["--sweeps", str(pipeline_tables / "sweeps.parquet")]
    both = tmp_path / "both"
    assert run([*argv[:1], "fig05", "fig04", *argv[1:], "--out-dir", str(both)]) == 0
    for name in ("fig05", "fig04"):
        assert run([*argv[:1], name, *argv[1:], "--out", str(tmp_path / f"{name}.png")]) == 0
        for ext in (".png", ".pdf"):
            one = (tmp_path / name).with_suffix(ext)
            assert (both / name).with_suffix(ext).read_bytes() == one.read_bytes()
    with pytest.raises(InputError, match="--out-dir"):
        run([*argv[:1], "fig05", "fig04", *argv[1:], "--out", str(tmp_path / "x.png")])


def test_figure_command_input_errors(pipeline_tables, tmp_path):
    base = ["figure", "fig04", "--cases", str(pipeline_tables / "cases.parquet")]
    with pytest.raises(InputError, match="--sweeps"):
        run([*base, "--out", str(tmp_path / "f.png")])
    with pytest.raises(InputError, match="--out"):
        run([*base, "--sweeps", str(pipeline_tables / "sweeps.parquet"), "--out", "f.svg"])
    with pytest.raises(InputError, match="fig05.parquet"):
        run(
            [
                "figure",
                "fig05",
                "--cases",
                str(pipeline_tables / "cases.parquet"),
                "--histories-dir",
                str(tmp_path),
                "--out",
                str(tmp_path / "f.png"),
            ]
        )
    with pytest.raises(InputError, match="column is missing"):
        run(
            [
                "figure",
                "fig04",
                "--cases",
                str(pipeline_tables / "sweeps.parquet"),
                "--sweeps",
                str(pipeline_tables / "sweeps.parquet"),
                "--out",
                str(tmp_path / "f.png"),
            ]
        )


def test_table_command_names_the_bad_field(tmp_path):
    bad = tmp_path / "fig05.json"
    bad.write_text(json.dumps(record(figure="5", tf="fast")))
    with pytest.raises(InputError) as err:
        run(["table", "cases", "--in", str(bad), "--out", str(tmp_path / "c.parquet")])
    assert str(err.value).startswith(f"{bad}: tf:")
    assert not (tmp_path / "c.parquet").exists()


def test_report_has_every_printed_number(pipeline_tables, tmp_path):
    out = tmp_path / "REPORT.md"
    assert (
        run(
            [
                "report",
                "--cases",
                str(pipeline_tables / "cases.parquet"),
                "--sweeps",
                str(pipeline_tables / "sweeps.parquet"),
                "--out",
                str(out),
                "-q",
            ]
        )
        == 0
    )
    text = out.read_text()
    for c in published_cases():
        assert f"{c.tf:.4f}" in text
        for t in (*c.ts, *c.te):
            assert f"{t:.4f}" in text
    for heading in ("Printed against reproduced", "Errata", "Not reproduced", "claims"):
        assert heading in text
    assert "shared/paper/README.md" in text
    assert "`h1`" in text


def test_compare_case_two_precisions_and_fixed_inputs():
    row = {
        "problem": "given_distance",
        "tf": 3.101,
        "tf_printed": 3.10,
        "theta_e0": 0.0375,
        "the0_printed": 0.03,
        "ts": [1.1, 2.0, 2.2, 2.4, 2.6, 2.8, 2.9],
        "ts_printed": [1.13, 2.12, 2.32, 2.6, 2.81],
        "te": [0.806],
        "te_printed": [0.81],
    }
    comp = {c["quantity"]: c for c in compare_case(row)}
    assert comp["tf"]["rounds"] and comp["tf"]["last_digit"] and comp["tf"]["counted"]
    assert comp["tf"]["difference"] == pytest.approx(0.001)
    # 0.0075 off: within one unit of the last printed digit, but it does not round to it
    the0 = comp["theta_e0 (rad)"]
    assert the0["last_digit"] and not the0["rounds"] and the0["counted"]
    assert comp["n_ts"]["rounds"] is False and comp["n_ts"]["difference"] == 2
    assert comp["te[1]"]["rounds"]
    # a fixed end point: theta_e0 is an input, shown and not counted
    fixed = {**row, "problem": "fixed_endpoints", "the0_deg": 0.0, "the0_printed": 0.0}
    the0 = {c["quantity"]: c for c in compare_case(fixed)}["theta_e0 (rad)"]
    assert not the0["counted"] and the0["rounds"] is None and the0["note"] == "fixed input"


def test_report_counts_neither_fixed_inputs_nor_fig15(pipeline_tables):
    cases = tables.read_table(pipeline_tables / "cases.parquet")
    sweeps = tables.read_table(pipeline_tables / "sweeps.parquet")
    text = report_markdown(cases, sweeps)
    counted = 0
    for _, r in cases.iterrows():
        if r["figure"] in ("15opt", "15conv"):
            continue
        counted += sum(c["counted"] for c in compare_case(r))
    assert f"printed numbers compared (Figs 3a, 3b, 5, 6, 7, 8, 9, 11, 12, 14): {counted};" in text
    assert "## Fig. 15: an identified case" in text
    assert "Case identified by fitting these printed values" in text
    fig15 = text.split("## Fig. 15: an identified case")[1].split("## ")[0]
    assert "| 15opt | tf |" in fig15 and "| 15conv | tf |" in fig15
    printed = text.split("## Printed against reproduced values")[1].split("Certificates")[0]
    assert "| 15opt |" not in printed
    assert "| 3a | theta_e0 (rad) | 0.0000 | 0.0000 | - | - | - | fixed input |" in printed


def test_claims_on_synthetic_sweeps(pipeline_tables):
    cases = tables.read_table(pipeline_tables / "cases.parquet")
    sweeps = tables.read_table(pipeline_tables / "sweeps.parquet")
    claims = {c["claim"]: c for c in check_claims(sweeps, cases)}
    assert claims["Fig. 10: tf(mu = 2) / tf(mu = 1)"]["verdict"] == "consistent"
    assert claims["Fig. 4: tf decreases along the symmetric regime"]["verdict"] == "consistent"
    # recomputed by solving both bound pairs from the records' switch times, not written
    sqrt2 = claims["Halving both bounds raises tf by sqrt(2)"]
    assert sqrt2["verdict"] == "consistent", sqrt2
    assert "max |ratio - sqrt(2)|" in sqrt2["reproduced"]
    text = report_markdown(cases, sweeps)
    assert "| 5 | tf | 2.1600 | 2.1600 | +0.0000 | yes | yes |  |" in text


def test_sqrt2_claim_fails_when_the_identity_fails(pipeline_tables, monkeypatch):
    from sto.paper.report import claims as report_claims

    cases = tables.read_table(pipeline_tables / "cases.parquet")
    sweeps = tables.read_table(pipeline_tables / "sweeps.parquet")
    monkeypatch.setattr(report_claims, "sqrt2_ratios", lambda c: [("5", 1.5), ("9", 2.0**0.5)])
    claims = {c["claim"]: c for c in report_claims.check_claims(sweeps, cases)}
    assert claims["Halving both bounds raises tf by sqrt(2)"]["verdict"] == "**inconsistent**"


def test_seed_flags():
    assert cli_pipeline.seed_flags({"distance": 1.4, "mu": 1, "us_max": 0.5, "ue_max": 1}) == (
        "--distance 1.4 --mu 1 --us-max 0.5 --ue-max 1"
    )
    fe = {"theta_s0_deg": 0, "theta_e0_deg": 0, "theta_s_f_deg": 135, "theta_e_f_deg": -360}
    assert cli_pipeline.seed_flags({"fixed_endpoints": fe, "mu": 1.0}) == (
        "--fixed-endpoints --theta-s0-deg 0 --theta-e0-deg 0 --theta-s-f-deg 135 "
        "--theta-e-f-deg -360 --mu 1"
    )


def test_check_config_names_the_key():
    fig05 = {"figure": "5", "distance": 1.4, "mu": 1, "us_max": 1, "ue_max": 1}
    ok = {"sweeps": {"a": {"d_start": 0.1, "d_stop": 4.0}}, "cases": {"fig05": fig05}}
    cli_pipeline.check_config(ok)
    with pytest.raises(InputError, match=r"sweeps\.a\.d_stop"):
        cli_pipeline.check_config({"sweeps": {"a": {"d_start": 3.0, "d_stop": 2.0}}})
    with pytest.raises(InputError, match=r"cases\.fig5: must be named fig05"):
        cli_pipeline.check_config({"cases": {"fig5": {"figure": "5"}}})


@pytest.mark.parametrize(
    ("case", "field"),
    [
        ({"figure": "5", "distance": 1.5}, "cases.fig05.distance"),
        ({"figure": "5", "distance": 1.4, "mu": 2}, "cases.fig05.mu"),
        ({"figure": "5", "distance": 1.4, "us_max": 0.5}, "cases.fig05.us_max"),
        (
            {"figure": "5", "fixed_endpoints": {"theta_s_f_deg": 135, "theta_e_f_deg": 0}},
            "cases.fig05.fixed_endpoints",
        ),
        (
            {"figure": "3b", "fixed_endpoints": {"theta_s_f_deg": 135, "theta_e_f_deg": 0}},
            "cases.fig03b.fixed_endpoints.theta_e_f_deg",
        ),
        (
            {"figure": "15opt", "fixed_endpoints": {"theta_s_f_deg": 50, "theta_e_f_deg": -360}},
            "cases.fig15opt.fixed_endpoints.theta_s_f_deg",
        ),
    ],
)
def test_config_case_must_be_the_problem_sto_case_solves(case, field):
    """The config's case parameters feed only the Seed; `sto case` solves the packaged
    case, so a config that differs is refused, naming the key (issue 12)."""
    with pytest.raises(InputError) as err:
        cli_pipeline.check_config({"cases": {case_id(case["figure"]): case}})
    assert str(err.value).startswith(f"{field}:")


def test_the_shipped_configs_pose_the_packaged_cases():
    import yaml

    for name in ("config.yaml",):
        config = yaml.safe_load((REPO / "config" / name).read_text())
        cli_pipeline.check_config(config)


def test_config_check_compares_with_the_problem_sto_case_solves():
    """check_config compares the config with case_spec; sto case solves
    problem_from_spec(case_spec): the same problem, for every printed figure."""
    from sto.arm.problems import problem_from_spec
    from sto.paper.cases import case_problem
    from sto.paper.fig15 import fig15_problems
    from sto.paper.published import case_spec

    opt, conv = fig15_problems()
    for c in published_cases():
        want = {"15opt": opt, "15conv": conv}.get(c.figure) or c.build_problem()
        assert case_problem(c.figure).describe() == want.describe(), c.figure
        assert problem_from_spec(case_spec(c.figure)).describe() == want.describe(), c.figure


def test_reading_the_snakefile_config_check_imports_no_solver():
    """The Snakefile runs check_config at every start of Snakemake (on a cluster: twice per
    job); it must not import the solvers (scipy.optimize, CasADi, numba: about 1 s)."""
    import subprocess
    import sys

    code = (
        "import sys, yaml\n"
        "from sto.cli.pipeline import check_config\n"
        "check_config(yaml.safe_load(open('config/config.yaml')))\n"
        "heavy = [m for m in ('scipy.optimize', 'casadi', 'numba') if m in sys.modules]\n"
        "assert not heavy, heavy\n"
    )
    res = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr[-2000:]


def test_wired_into_sto_main(capsys):
    from sto.cli import app as cli

    sub = next(a for a in cli.build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    assert set(cli_pipeline.HANDLERS) <= set(sub.choices)
    assert cli.main(["table", "cases", "--in", "/nonexistent.json", "--out", "x.parquet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "/nonexistent.json" in err[0]


def test_every_boundary_revalidates_its_input(pipeline_tables, tmp_path):
    """`sto figure`, `sto report` re-validate the tables they read and `sto crosscheck` its
    records (issue 12): a tampered row stops the command, naming the field."""
    import pyarrow.parquet as pq

    table = pq.read_table(pipeline_tables / "cases.parquet")
    i = table.schema.get_field_index("figure")
    figs = table.column("figure").to_pylist()
    bad = tmp_path / "cases.parquet"
    pq.write_table(table.set_column(i, "figure", pa_array(["99", *figs[1:]])), bad)
    sweeps = str(pipeline_tables / "sweeps.parquet")
    for argv in (
        [
            "figure",
            "fig04",
            "--cases",
            str(bad),
            "--sweeps",
            sweeps,
            "--out",
            str(tmp_path / "f.png"),
        ],
        ["report", "--cases", str(bad), "--sweeps", sweeps, "--out", str(tmp_path / "R.md")],
    ):
        with pytest.raises(InputError, match=r"\[0\] \(figure 99\): figure: must be a printed"):
            run(argv)
    rec = tmp_path / "fig05.json"
    rec.write_text(json.dumps(record(figure="5", ts=[1.5, 1.08])))
    with pytest.raises(InputError, match=r"fig05.json: ts: switch times must be strictly"):
        run(["crosscheck", "--cases", str(rec), "--out", str(tmp_path / "cc.parquet"), "--N", "10"])
    assert not (tmp_path / "cc.parquet").exists()


def pa_array(values):
    import pyarrow as pa

    return pa.array(values, pa.string())


def test_report_writes_a_caption_per_figure(pipeline_tables, tmp_path):
    """`sto report --captions-dir`: one reStructuredText caption per figure (Snakemake's HTML
    report), with the printed numbers beside ours."""
    from docutils.core import publish_parts

    d = tmp_path / "captions"
    argv = ["report", "--cases", str(pipeline_tables / "cases.parquet")]
    argv += ["--sweeps", str(pipeline_tables / "sweeps.parquet"), "--out", str(tmp_path / "R.md")]
    assert run([*argv, "--captions-dir", str(d), "-q"]) == 0
    assert sorted(p.stem for p in d.glob("*.rst")) == sorted((*FIGURE_NAMES, "crosscheck"))
    fig05 = (d / "fig05.rst").read_text()
    assert "Fig. 5" in fig05 and "2.1600" in fig05 and "1.0800" in fig05  # printed and ours
    assert "identified by fitting" in (d / "fig15.rst").read_text()
    assert "Fig. 10: tf(mu = 2) / tf(mu = 1)" in (d / "fig10.rst").read_text()
    for p in d.glob("*.rst"):  # valid reStructuredText: docutils renders it without errors
        html = publish_parts(p.read_text(), writer="html", settings_overrides={"halt_level": 2})[
            "body"
        ]
        assert "<table" in html or p.stem == "crosscheck"


def test_animate_writes_the_same_gif_twice(pipeline_tables, tmp_path):
    """`sto animate`: a GIF of one printed case (Pillow writer), deterministic bytes."""
    from PIL import Image

    argv = ["animate", "fig05", "--cases", str(pipeline_tables / "cases.parquet")]
    argv += ["--histories-dir", str(pipeline_tables / "histories"), "--frames", "6", "-q"]
    for name in ("a.gif", "b.gif"):
        assert run([*argv, "--out", str(tmp_path / name)]) == 0
    assert (tmp_path / "a.gif").read_bytes() == (tmp_path / "b.gif").read_bytes()
    with Image.open(tmp_path / "a.gif") as im:
        assert im.n_frames == 6
    with pytest.raises(InputError, match="--out"):
        run([*argv, "--out", str(tmp_path / "a.mp4")])
    with pytest.raises(InputError, match="case"):
        run([*argv[:1], "fig99", *argv[2:], "--out", str(tmp_path / "c.gif")])


def test_animate_several_cases_in_one_call_gives_the_bytes_of_one_call_each(
    pipeline_tables, tmp_path
):
    """`sto animate A B --out-dir DIR` (the pipeline's one animations job) writes, case
    for case, the bytes of `sto animate A --out ...`; a bad call writes nothing."""
    argv = ["animate", "--cases", str(pipeline_tables / "cases.parquet")]
    argv += ["--histories-dir", str(pipeline_tables / "histories"), "--frames", "4", "-q"]
    both = tmp_path / "both"
    assert run([*argv[:1], "fig05", "fig06", *argv[1:], "--out-dir", str(both)]) == 0
    for c in ("fig05", "fig06"):
        assert run([*argv[:1], c, *argv[1:], "--out", str(tmp_path / f"{c}.gif")]) == 0
        assert (both / f"{c}.gif").read_bytes() == (tmp_path / f"{c}.gif").read_bytes()
    with pytest.raises(InputError, match="--out-dir"):
        run([*argv[:1], "fig05", "fig06", *argv[1:], "--out", str(tmp_path / "x.gif")])
    with pytest.raises(InputError, match="case"):
        run([*argv[:1], "fig05", "fig99", *argv[1:], "--out-dir", str(tmp_path / "bad")])
    assert not (tmp_path / "bad").exists()


def test_case_writes_the_history_of_its_record(tmp_path, capsys):
    """`sto case --history` (the pipeline's rule case) writes the bytes that
    `sto history --case` writes from the same record: one job instead of two; its
    messages are the case command's."""
    from sto.cli.app import main

    rec, hist = tmp_path / "fig06.json", tmp_path / "a.parquet"
    assert main(["case", "6", "--out", str(rec), "--history", str(hist)]) == 0
    err = capsys.readouterr().err
    assert "sto case: 6 time history: tf = " in err and "sto history" not in err
    assert run(["history", "--case", str(rec), "--out", str(tmp_path / "b.parquet"), "-q"]) == 0
    assert hist.read_bytes() == (tmp_path / "b.parquet").read_bytes()
    assert len(tables.read_table(hist, tables.HISTORY_SCHEMA)) > 100  # the RK4 nodes


def test_an_output_path_that_cannot_be_made_is_an_input_error(pipeline_tables, capsys):
    """An output directory the system refuses (here under /proc) is exit 2 with the
    option named, not a traceback."""
    from sto.cli.app import main

    argv = ["history", "--case", str(pipeline_tables / "fig05.json")]
    assert main([*argv, "--out", "/proc/sto-no-such-dir/h.parquet", "-q"]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "/proc/sto-no-such-dir" in err and "Traceback" not in err


def test_crosscheck_mesh_study_input_errors(tmp_path):
    """`sto crosscheck --mesh-study`: the field and its range named; the table's --out
    is required without it."""
    with pytest.raises(InputError, match="--cases"):
        run(["crosscheck", "--mesh-study", str(tmp_path / "m.json")])
    with pytest.raises(InputError, match=r"--mesh-study-N.*\[10, 1000\]|--mesh-study-N"):
        run(["crosscheck", "--cases", "x.json", "--mesh-study", "m.json", "--mesh-study-N", "5"])
    with pytest.raises(InputError, match="--out"):
        run(["crosscheck", "--cases", "x.json"])
