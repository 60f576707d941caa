"""The pipeline subcommands (sto.cli.pipeline), the figures and the report, on synthetic
tables: no global search, one warm-started solve."""

from __future__ import annotations

import argparse
import json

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
    with pytest.raises(InputError, match="--tolerance"):
        run(
            [
                "report",
                "--cases",
                str(pipeline_tables / "cases.parquet"),
                "--sweeps",
                str(pipeline_tables / "sweeps.parquet"),
                "--out",
                str(out),
                "--tolerance",
                "0",
            ]
        )


def test_compare_case_counts_and_differences():
    row = {
        "tf": 3.101,
        "tf_printed": 3.10,
        "theta_e0": 0.03,
        "the0_printed": 0.03,
        "ts": [1.1, 2.0, 2.2, 2.4, 2.6, 2.8, 2.9],
        "ts_printed": [1.13, 2.12, 2.32, 2.6, 2.81],
        "te": [0.806],
        "te_printed": [0.81],
    }
    comp = {c["quantity"]: c for c in compare_case(row, 0.01)}
    assert comp["tf"]["ok"] and comp["tf"]["difference"] == pytest.approx(0.001)
    assert comp["n_ts"]["ok"] is False and comp["n_ts"]["difference"] == 2
    assert comp["te[1]"]["ok"]


def test_claims_on_synthetic_sweeps(pipeline_tables):
    cases = tables.read_table(pipeline_tables / "cases.parquet")
    sweeps = tables.read_table(pipeline_tables / "sweeps.parquet")
    claims = {c["claim"]: c for c in check_claims(sweeps, cases)}
    assert claims["Fig. 10: tf(mu = 2) / tf(mu = 1)"]["verdict"] == "consistent"
    assert claims["Fig. 4: tf decreases along the symmetric regime"]["verdict"] == "consistent"
    text = report_markdown(cases, sweeps)
    assert "| 5 | tf | 2.1600 | 2.1600 | +0.0000 | yes |" in text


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
    ok = {"sweeps": {"a": {"d_start": 0.1, "d_stop": 4.0}}, "cases": {"fig05": {"figure": "5"}}}
    cli_pipeline.check_config(ok)
    with pytest.raises(InputError, match=r"sweeps\.a\.d_stop"):
        cli_pipeline.check_config({"sweeps": {"a": {"d_start": 3.0, "d_stop": 2.0}}})
    with pytest.raises(InputError, match=r"cases\.fig5: must be named fig05"):
        cli_pipeline.check_config({"cases": {"fig5": {"figure": "5"}}})


def test_wired_into_sto_main(capsys):
    from sto.cli import app as cli

    sub = next(a for a in cli.build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    if "table" not in sub.choices:
        pytest.skip("sto.cli does not wire sto.cli.pipeline in yet")
    assert cli.main(["table", "cases", "--in", "/nonexistent.json", "--out", "x.parquet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "/nonexistent.json" in err[0]
