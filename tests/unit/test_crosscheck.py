"""Cross-check by direct collocation (sto.paper.crosscheck, `sto crosscheck`, its figure and its
report section): two records solved by STO from the printed guesses (Fig. 5, given
distance; Fig. 3b, fixed end points) at N = 50, a fabricated record whose tf is too high,
and fabricated table rows for the flag, figure and report logic. About 15 s."""

from __future__ import annotations

import argparse
import json
import math

import matplotlib.pyplot as plt
import numpy as np
import pyarrow.parquet as pq
import pytest
from test_tables import record  # the synthetic record of the table tests

import sto
from sto.cli import pipeline as cli_pipeline
from sto.errors import InputError
from sto.io import tables
from sto.paper.crosscheck import (
    AGREE_TOL,
    FLAG_TOL,
    WARM_START_TIE,
    colloc_problem,
    crosscheck_record,
    crosscheck_records,
    flag_lower,
)
from sto.paper.figures import crosscheck_figure
from sto.paper.published import published_case
from sto.paper.report import crosscheck_section, explain_crosscheck, report_markdown

N_TEST = 50
UPPER_TOL = 1e-4  # tf_colloc - tf_sto at N = 50 (the collocation tf is an upper bound)
INTEGRATION_TOL = 1e-6  # collocation may undercut STO by its RK4 integration error only
TOO_HIGH = 1.03  # the fabricated record: STO's Fig. 5 solution stretched by 3%


@pytest.fixture(scope="module")
def records() -> dict[str, dict]:
    """JSON records of STO solutions: Fig. 5 (given distance) and Fig. 3b (fixed end
    points, the guess of benchmarks/bench_solve.py)."""
    c = published_case("5")
    s5 = sto.solve(c.build_problem(), c.guess())
    p3 = sto.FixedEndpoints(sto.TwoLinkArm(), (0.0, 0.0), (math.radians(135), math.radians(-360)))
    s3 = sto.solve(p3, sto.Guess(ts=[0.9, 1.5, 2.1], te=[1.5], tf=3.0, us0=1, ue0=-1))
    assert s5.converged and s3.converged
    return {"5": dict(s5.to_dict(), figure="5"), "3b": dict(s3.to_dict(), figure="3b")}


@pytest.fixture(scope="module")
def rows(records) -> dict[str, dict]:
    out, skipped = crosscheck_records(list(records.values()), N_TEST)
    assert not skipped
    return {r["figure"]: r for r in out}


@pytest.mark.parametrize("figure", ["5", "3b"])
def test_collocation_agrees_with_sto(rows, figure):
    r = rows[figure]
    assert r["colloc_success"] and r["N"] == N_TEST
    # an upper bound of the continuous minimum, close to STO's
    assert -INTEGRATION_TOL <= r["tf_colloc"] - r["tf_sto"] <= UPPER_TOL
    assert r["diff"] == pytest.approx(r["tf_sto"] - r["tf_colloc"])
    assert not r["flag_lower"]
    best = min(r["tf_colloc_warm"], r["tf_colloc_multistart"])
    assert r["tf_colloc"] == pytest.approx(best, abs=WARM_START_TIE)  # ties go to the warm start
    assert abs(r["tf_colloc_warm"] - r["tf_colloc_multistart"]) < UPPER_TOL  # same minimum
    assert 0.0 <= r["mesh_error"] < UPPER_TOL
    assert len(r["u_s_colloc"]) == len(r["u_e_colloc"]) == N_TEST
    assert np.max(np.abs(r["u_s_colloc"])) <= r["us_max"] * (1 + 1e-7)
    assert r["colloc_seconds"] == pytest.approx(
        r["colloc_seconds_warm"] + r["colloc_seconds_multistart"]
    )


def test_fixed_endpoints_row_keeps_the_angles(rows):
    r = rows["3b"]
    assert r["problem"] == "fixed_endpoints"
    assert (r["ths_f_deg"], r["the_f_deg"]) == (135.0, -360.0)
    assert r["regime"] == "symmetric"


def test_a_record_with_tf_too_high_is_flagged(records):
    rec = records["5"]
    bad = dict(
        rec,
        tf=rec["tf"] * TOO_HIGH,
        ts=[t * TOO_HIGH for t in rec["ts"]],
        te=[t * TOO_HIGH for t in rec["te"]],
    )
    r = crosscheck_record(bad, N_TEST, multistart=False)  # the warm start alone finds it
    assert r["colloc_success"]
    assert r["tf_colloc"] == pytest.approx(rec["tf"], abs=UPPER_TOL)  # back to the optimum
    assert r["diff"] > r["mesh_error"] + FLAG_TOL
    assert r["flag_lower"]


def test_flag_logic():
    assert flag_lower(3.0, 3.0 - 2 * FLAG_TOL, 0.0, True)
    assert not flag_lower(3.0, 3.0 - 0.5 * FLAG_TOL, 0.0, True)
    assert not flag_lower(3.0, 3.0 - 2 * FLAG_TOL, 1.5 * FLAG_TOL, True)  # within mesh error
    assert flag_lower(3.0, 3.0 - 2 * FLAG_TOL, math.nan, True)  # unknown error counts as 0
    assert not flag_lower(3.0, 2.0, 0.0, False)  # a failed solve is no feasible time
    assert not flag_lower(3.0, 3.5, 0.0, True)  # collocation higher: not flagged


def test_records_without_a_standard_problem_are_skipped():
    unstated = record(figure="15opt", problem="unstated")
    assert colloc_problem(unstated)[0] is None
    rows, skipped = crosscheck_records([unstated, record(figure="5", mu=None)])
    assert rows == []
    assert skipped[0].startswith("15opt: problem 'unstated'")
    assert "mu" in skipped[1]
    fixed = record(figure="3a", problem="fixed_endpoints", ths_f_deg=135.0)
    assert "angles" in colloc_problem(fixed)[1]


def run(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="sto")
    sub = p.add_subparsers(dest="command")
    cli_pipeline.add_parsers(sub)
    a = p.parse_args(argv)
    return cli_pipeline.HANDLERS[a.command](a)


def test_cli_writes_the_table_with_metadata(tmp_path, records):
    rec = records["5"]
    (tmp_path / "fig05.json").write_text(json.dumps(rec))
    (tmp_path / "fig15opt.json").write_text(json.dumps(record(figure="15opt", problem="x")))
    sweep = [{k: v for k, v in rec.items() if k != "figure"}] * 3
    (tmp_path / "set.json").write_text(json.dumps(sweep))
    out = tmp_path / "crosscheck.parquet"
    # records are validated as `sto table` does (issue 12): an unknown problem stops the run
    bad = ["crosscheck", "--cases", str(tmp_path / "fig15opt.json"), "--out", str(out)]
    with pytest.raises(InputError, match=r"fig15opt.json: problem: must be one of"):
        run(bad)
    assert not out.exists()
    argv = ["crosscheck", "--cases", str(tmp_path / "fig05.json")]
    argv += ["--sweeps", str(tmp_path / "set.json"), "--sweep-every", "2", "--N", str(N_TEST)]
    # the multistarts are the rows fixture's (test_collocation_agrees_with_sto): here the
    # command, its table and the metadata that says they were left out (~40 s less)
    argv += ["--no-case-multistart", "--no-sweep-multistart"]
    assert run([*argv, "--config-hash", "h1", "--out", str(out), "-q"]) == 0
    assert pq.read_schema(out).remove_metadata().equals(tables.CROSSCHECK_SCHEMA)
    meta = tables.table_metadata(out)
    assert meta["table"] == "crosscheck" and meta["config_hash"] == "h1" and meta["sto_version"]
    assert meta["N"] == str(N_TEST) and meta["mesh_error_method"] == "doubling"
    assert meta["skipped"] == "" and meta["case_multistart"] == "false"
    assert meta["sweep_multistart"] == "false"
    df = tables.read_table(out, tables.CROSSCHECK_SCHEMA)
    assert list(df["figure"].fillna("-")) == ["5", "-", "-"]
    assert [s[-3:] for s in df["source"][1:]] == ["[0]", "[2]"]  # every 2nd sweep point
    assert not df["flag_lower"].any() and df["colloc_success"].all()
    assert df["tf_colloc_multistart"].isna().all()


def test_cli_runs_both_multistarts_by_default():
    p = argparse.ArgumentParser(prog="sto")
    cli_pipeline.add_parsers(p.add_subparsers(dest="command"))
    a = p.parse_args(["crosscheck", "--cases", "x.json", "--out", "o.parquet"])
    assert not a.no_case_multistart and not a.no_sweep_multistart


@pytest.mark.parametrize(("flag", "value"), [("--N", "1"), ("--N", "2.5"), ("--sweep-every", "0")])
def test_cli_bad_numbers(tmp_path, flag, value):
    argv = ["crosscheck", "--cases", "x.json", "--out", str(tmp_path / "o.parquet"), flag, value]
    with pytest.raises(InputError, match=flag):
        run(argv)


# -- fabricated rows: the figure and the report ------------------------------------------------
def fake_row(figure, tf_sto, tf_colloc, **kw) -> dict:
    N = 40
    t = (np.arange(N) + 0.5) / N * tf_colloc
    row = {
        "figure": figure,
        "source": f"fig{figure}.json",
        "problem": "given_distance",
        "regime": "symmetric",
        "sto_status": "converged",
        "sto_chosen": "global optimum",
        "mu": 1.0,
        "us_max": 1.0,
        "ue_max": 1.0,
        "D": 2.6,
        "ths0_deg": None,
        "the0_deg": None,
        "ths_f_deg": None,
        "the_f_deg": None,
        "tf_sto": tf_sto,
        "tf_colloc": tf_colloc,
        "tf_colloc_warm": tf_colloc,
        "tf_colloc_multistart": tf_colloc,
        "colloc_start": "warm",
        "theta_e0_colloc": 0.0,
        "N": N,
        "mesh_error": 1e-6,
        "colloc_seconds": 1.0,
        "colloc_seconds_warm": 0.4,
        "colloc_seconds_multistart": 0.6,
        "colloc_success": True,
        "colloc_status": "Solve_Succeeded",
        "u_s_colloc": list(np.where(t < tf_colloc / 2, -1.0, 1.0)),
        "u_e_colloc": list(np.where(t < tf_colloc / 2, 1.0, -1.0)),
        "diff": tf_sto - tf_colloc,
    }
    row.update(kw)
    row["flag_lower"] = flag_lower(row["tf_sto"], row["tf_colloc"], row["mesh_error"], True)
    return row


def fake_table(rows):
    return tables.crosscheck_table(rows, "h", {"N": 40, "sweep_every": 5}).to_pandas()


def test_merge_keeps_what_the_parts_say_of_their_starts(tmp_path):
    """`sto crosscheck --merge` (the workflow's parts: the cases, one per sweep set) keeps
    the rows in order and the parts' ``case_multistart`` / ``sweep_multistart``; sweep
    parts that differ in ``sweep_multistart`` are refused, naming the part."""
    base = {"N": 40, "sweep_every": 5, "mesh_error_method": "doubling", "flag_tol": 1e-3}
    parts = {
        "cases": ([fake_row("5", 2.1589, 2.15891)], {"case_multistart": "false"}),
        "a": ([fake_row(None, 2.0, 2.00001)], {"sweep_multistart": "false"}),
        "b": ([fake_row(None, 3.0, 3.00001)], {"sweep_multistart": "false"}),
        "c": ([fake_row(None, 1.0, 1.00001)], {"sweep_multistart": "true"}),
    }
    for name, (rows, extra) in parts.items():
        table = tables.crosscheck_table(rows, "h", {**base, **extra, "skipped": ""})
        tables.write_table(table, tmp_path / f"{name}.parquet")
    out = tmp_path / "merged.parquet"
    merge = ["crosscheck", "--config-hash", "h", "--out", str(out), "-q", "--merge"]
    assert run([*merge, *(str(tmp_path / f"{n}.parquet") for n in ("cases", "a", "b"))]) == 0
    meta = tables.table_metadata(out)
    assert meta["case_multistart"] == "false" and meta["sweep_multistart"] == "false"
    df = tables.read_table(out, tables.CROSSCHECK_SCHEMA)
    assert list(df["tf_sto"]) == [2.1589, 2.0, 3.0]
    with pytest.raises(
        InputError, match=r"c\.parquet.*sweep_multistart|sweep_multistart.*c\.parquet"
    ):
        run([*merge, str(tmp_path / "a.parquet"), str(tmp_path / "c.parquet")])


def test_report_agreement_sentence():
    df = fake_table([fake_row("5", 2.1589, 2.15891), fake_row("9", 2.9139, 2.91391)])
    text = "\n".join(crosscheck_section(df, {"sweep_every": "5"}))
    assert "## Cross-check by direct collocation" in text
    assert f"Every printed case agrees: |tf_sto - tf_colloc| <= {AGREE_TOL:g}" in text
    assert "every 5th sweep point" in text


def test_report_says_when_the_cases_were_solved_warm_only():
    """config crosscheck.case_multistart: false (the CI-sized runs; `sto crosscheck
    --no-case-multistart` records it in the table's metadata): the method paragraph says
    the cases were solved warm only and that a lower minimum elsewhere is then not looked
    for; with the multistart it does not."""
    warm = dict(tf_colloc_multistart=math.nan, colloc_seconds_multistart=0.0)
    df = fake_table(
        [fake_row("5", 2.1589, 2.15891, **warm), fake_row("11", 3.5778, 3.57781, **warm)]
    )
    text = "\n".join(crosscheck_section(df, {"sweep_every": "5", "case_multistart": "false"}))
    assert "from the STO record (warm) only" in text and "case_multistart: false" in text
    assert "is not looked for here" in text
    one = fake_table([fake_row("5", 2.1589, 2.15891)])
    both = "\n".join(crosscheck_section(one, {"case_multistart": "true"}))
    assert "and from the default multistart; the better is kept" in both
    assert "warm) only" not in both


def test_report_reads_the_sweep_multistart_from_the_metadata():
    """`sto crosscheck` records whether the sweep points had the multistart
    (``sweep_multistart``): a set whose every multistart failed (NaN in every row) is not
    described as solved warm only, and a warm-only set is, whatever its rows hold."""
    failed = dict(tf_colloc_multistart=math.nan, colloc_seconds_multistart=3.0)
    df = fake_table([fake_row("5", 2.1589, 2.15891), fake_row(None, 2.0, 2.00001, **failed)])
    ran = "\n".join(crosscheck_section(df, {"sweep_multistart": "true"}))
    assert "The sweep points are solved warm only" not in ran
    warm = "\n".join(crosscheck_section(df, {"sweep_multistart": "false"}))
    assert "The sweep points are solved warm only" in warm
    older = "\n".join(crosscheck_section(df, {}))  # a table from before the key
    assert "The sweep points are solved warm only" in older


def test_report_never_hides_a_flagged_row():
    us = [-1.0] * 5 + list(np.linspace(-0.6, 0.4, 20)) + [1.0] * 15  # an intermediate arc
    singular = fake_row("7", 3.1014, 3.1003, regime="singular", u_s_colloc=us)
    sub = fake_row("11", 3.5778, 3.5675, tf_colloc_warm=3.57781, colloc_start="multistart")
    sub["sto_chosen"] = "local minimum nearest the printed tf (printed: suboptimal)"
    sub["D"] = 3.8
    opt = fake_row("12", 3.5678, 3.5675, D=3.8)
    lost = fake_row(None, 3.9084, 3.8430, mu=2.0, tf_colloc_warm=3.9067)
    lost["colloc_start"] = "multistart"
    failed = fake_row(None, 2.0, math.nan, colloc_success=False, colloc_status="Infeasible")
    failed["flag_lower"] = False
    df = fake_table([singular, sub, opt, lost, failed])
    assert df["flag_lower"].sum() == 3
    text = "\n".join(crosscheck_section(df, {}))
    assert text.count("| **yes** |") == 3  # every flagged row is in a table
    assert "1 of 3 printed cases agree" in text
    assert "- Fig. 7 " in text and "singular shoulder arc" in text and "20 consecutive" in text
    assert "- Fig. 11 " in text and "by design" in text and "STO's Fig. 12" in text
    assert "unexplained: the multistart found a lower minimum" in text
    assert "did not converge" in text and "Infeasible" in text
    assert explain_crosscheck(fake_row("9", 2.90, 2.95)).startswith("collocation is higher")


def test_report_with_and_without_crosscheck():
    cases = tables.cases_table(tables.case_rows([record(figure="5")])).to_pandas()
    sweeps = tables.sweeps_table(tables.sweep_rows([record()])).to_pandas()
    plain = report_markdown(cases, sweeps)
    assert "Cross-check" not in plain
    df = fake_table([fake_row("5", 2.16, 2.16001)])
    text = report_markdown(cases, sweeps, crosscheck=df, crosscheck_meta={"skipped": "15opt: x"})
    assert "## Cross-check by direct collocation" in text
    assert "cross-checked by direct collocation: 1 records" in text
    assert "Not cross-checked (no standard problem): 15opt: x." in text


def test_crosscheck_figure_overlays_figs_7_and_9():
    cases = tables.cases_table(
        tables.case_rows(
            [
                record(figure="7", D=2.6, tf=3.1, ts=[1.55], te=[1.55]),
                record(figure="9", D=3.9, tf=2.91, ts=[1.455], te=[1.455]),
            ]
        )
    ).to_pandas()
    # the collocation of Fig. 9 comes out mirrored: the figure shows the twin of STO's
    df = fake_table(
        [
            fake_row("7", 3.1, 3.0995),
            fake_row(
                "9",
                2.91,
                2.91001,
                u_s_colloc=[1.0] * 20 + [-1.0] * 20,
                u_e_colloc=[-1.0] * 20 + [1.0] * 20,
            ),
            fake_row(None, 3.0, 3.0),
        ]
    )
    fig = crosscheck_figure(df, cases)
    try:
        labels = [
            t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()
        ]
        assert any(s.startswith("collocation, N = 40, ") for s in labels)  # Fig. 7: as is
        assert any("collocation, N = 40 (mirrored)" in s for s in labels)  # Fig. 9
        assert len(fig.axes) == 6
    finally:
        plt.close(fig)


def test_warm_only_skips_the_multistart(records, rows):
    """``multistart=False`` (the pipeline's sweep points, where the every-point audit
    runs the default multistart): the warm solve alone, the same kept tf where the
    multistart did not win, and no multistart time."""
    r = crosscheck_record(records["5"], N_TEST, multistart=False)
    assert math.isnan(r["tf_colloc_multistart"]) and r["colloc_start"] == "warm"
    assert r["colloc_seconds_multistart"] == 0.0
    assert r["tf_colloc"] == pytest.approx(rows["5"]["tf_colloc_warm"], abs=1e-12)


def test_compiled_solvers_give_the_same_row(records, tmp_path, monkeypatch):
    """``compiled`` (config crosscheck.compiled, ``--compiled-solvers``): every solve of a
    row, the mesh error's re-solve on 2N included, with solvers compiled into the
    directory; the same tf, mesh error and controls as uncompiled, to rounding."""
    from sto.arm import collocation as col

    monkeypatch.setitem(
        col.JIT_OPTIONS, "jit_options", {**col.JIT_OPTIONS["jit_options"], "flags": ["-O0"]}
    )
    monkeypatch.chdir(tmp_path)  # CasADi's JIT writes beside the working directory
    plain = crosscheck_record(records["5"], N_TEST, multistart=False)
    fast = crosscheck_record(records["5"], N_TEST, multistart=False, compiled=tmp_path / "s")
    assert fast["colloc_success"] and fast["colloc_start"] == "warm"
    assert fast["tf_colloc"] == pytest.approx(plain["tf_colloc"], rel=1e-12, abs=0)
    assert fast["mesh_error"] == pytest.approx(plain["mesh_error"], rel=1e-6, abs=1e-12)
    assert np.max(np.abs(np.subtract(fast["u_s_colloc"], plain["u_s_colloc"]))) < 1e-8
    solvers = sorted(p.name for p in (tmp_path / "s").glob("*.casadi"))
    assert solvers == [
        f"sto_given_distance_{2 * N_TEST}_s2_warm.casadi",
        f"sto_given_distance_{N_TEST}_s2_warm.casadi",
    ]
