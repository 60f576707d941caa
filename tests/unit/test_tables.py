"""Parquet schemas of sto.io.tables, on synthetic records (no solver) and one real solve."""

from __future__ import annotations

import json
import math

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import sto
from sto.arm.problems import problem_from_spec
from sto.arm.regimes import regime
from sto.errors import InputError
from sto.io import tables
from sto.paper.catalog import case_id


def record(**kw) -> dict:
    """A synthetic record in the shape of Solution.to_dict() (Fig. 5's printed numbers)."""
    rec = {
        "problem": "given_distance",
        "mu": 1.0,
        "us_max": 1.0,
        "ue_max": 1.0,
        "D": 1.4,
        "tf": 2.16,
        "theta_e0": 0.16,
        "ts": [1.08],
        "te": [0.56],
        "us0": -1,
        "ue0": 1,
        "status": "strict local minimum",
        "iterations": 9,
        "seconds": 0.01,
        "method": "newton",
        "message": "converged",
        "canonical_transform": "identity",
        "certificate": {
            "terminal_residual": 1e-14,
            "switching_violation": 0.0,
            "hamiltonian_spread": 5e-8,
            "hamiltonian_max_abs": 3e-8,
            "transversality_residual": 1e-8,
            "switch_gradient": 1e-10,
            "singular_arcs": [],
            "singular_violation": 0.0,
            "nu": [-1.0, 1.0, -1.0],
            "ssc": "holds",
            "ssc_min_eigenvalue": 0.6,
            "failed": [],
            "passed": True,
        },
    }
    rec.update(kw)
    return rec


def not_converged(**kw) -> dict:
    """A synthetic record whose certificate failed the switching check (Eq. 21)."""
    cert = dict(record()["certificate"], failed=["switching"], passed=False)
    return record(status="not converged: switching", certificate=cert, **kw)


def fixed(**kw) -> dict:
    rec = record(
        problem="fixed_endpoints",
        D=3.6955,
        ths0_deg=0.0,
        the0_deg=0.0,
        ths_f_deg=135.0,
        the_f_deg=-360.0,
        theta_e0=None,
        tf=2.95,
        ts=[0.887, 1.475, 2.063],
        te=[1.475],
        us0=1,
        ue0=-1,
    )
    rec.update(kw)
    return rec


# -- regime --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kw", "expected"),
    [
        ({"ts": [1.08], "te": [0.56], "tf": 2.16}, "one_switch"),  # Fig. 5
        ({"ts": [0.47, 1.59], "te": [0.68], "tf": 2.24}, "two_shoulder"),  # Fig. 6
        ({"ts": [1.13, 2.12, 2.32, 2.60, 2.81], "te": [0.81], "tf": 3.10}, "singular"),  # Fig. 7
        ({"ts": [0.545, 1.545, 2.545], "te": [1.545], "tf": 3.09}, "symmetric"),  # Fig. 8
        ({"ts": [1.0, 2.2], "te": [0.5, 1.5, 2.5], "tf": 3.0}, "other"),
    ],
)
def test_regime_of_the_paper_structures(kw, expected):
    assert regime(record(**kw)) == expected


def test_regime_singular_needs_arcs_or_many_switches():
    four = {"ts": [0.5, 1.0, 1.2, 2.0], "te": [0.7], "tf": 2.5}
    assert regime(record(**four)) == "other"
    cert = dict(record()["certificate"], singular_arcs=[["u_s", 0.9, 2.1]])
    assert regime(record(**four, certificate=cert)) == "singular"


def test_regime_symmetry_tolerance():
    tf = 3.0
    assert regime(record(ts=[1.0, 1.5, 2.0 + 0.9e-3], te=[1.5], tf=tf)) == "symmetric"
    assert regime(record(ts=[1.0, 1.5, 2.0 + 2e-3], te=[1.5], tf=tf)) == "other"


def test_case_id():
    assert case_id("5") == "fig05"
    assert case_id("3a") == "fig03a"
    assert case_id("15opt") == "fig15opt"
    with pytest.raises(InputError, match="figure"):
        case_id("opt15")


# -- cases table -----------------------------------------------------------------------------
def test_cases_table_schema_metadata_and_printed_values(tmp_path):
    recs = [record(figure="5"), fixed(figure="3b")]
    table = tables.cases_table(tables.case_rows(recs), config="abc123")
    assert table.schema.remove_metadata().equals(tables.CASES_SCHEMA)
    path = tmp_path / "cases.parquet"
    tables.write_table(table, path)
    back = pq.read_table(path)
    assert back.schema.remove_metadata().equals(tables.CASES_SCHEMA)
    meta = tables.table_metadata(path)
    assert meta["sto_version"] == sto.__version__
    assert meta["config_hash"] == "abc123"
    assert meta["table"] == "cases"
    df = tables.read_table(path, tables.CASES_SCHEMA).set_index("figure")
    assert df.loc["5", "tf_printed"] == pytest.approx(2.16)
    assert list(df.loc["5", "ts_printed"]) == [1.08]
    assert df.loc["5", "the0_printed"] == pytest.approx(0.16)
    assert df.loc["5", "regime"] == "one_switch"
    assert df.loc["3b", "ts_printed"] is None  # not printed: null, not an empty list
    assert df.loc["3b", "tf_printed"] == pytest.approx(2.95)
    assert df.loc["3b", "the_f_deg"] == -360.0
    assert df.loc["3b", "regime"] == "symmetric"
    assert df.loc["5", "n_ts"] == 1 and df.loc["3b", "n_ts"] == 3


def test_case_columns_match_published_values_names():
    header = "figure,problem,mu,us_max,ue_max,D,ths_f_deg,the_f_deg,tf,the0_rad,ts,te,note"
    shared = [c for c in header.split(",") if c in tables.CASES_SCHEMA.names]
    assert shared == [
        "figure",
        "problem",
        "mu",
        "us_max",
        "ue_max",
        "D",
        "ths_f_deg",
        "the_f_deg",
        "tf",
        "ts",
        "te",
    ]
    assert tables.CASES_SCHEMA.field("ts").type == pa.list_(pa.float64())


def test_local_minima_and_singular_arcs_are_nested_columns():
    cert = dict(record()["certificate"], singular_arcs=[["u_s", 1.9, 3.1]])
    rec = record(
        figure="7",
        tf=3.5,
        certificate=cert,
        local_minima=[{"tf": 3.2, "ts": [1.0], "te": [0.5], "status": "converged"}],
    )
    df = tables.cases_table(tables.case_rows([rec])).to_pandas()
    assert df.loc[0, "n_local_minima"] == 1
    assert df.loc[0, "local_minima"][0]["tf"] == 3.2
    assert df.loc[0, "singular_arcs"][0]["control"] == "u_s"


def test_duplicate_and_missing_figure_are_input_errors():
    with pytest.raises(InputError, match="figure"):
        tables.case_rows([record()])
    with pytest.raises(InputError, match="duplicates"):
        tables.case_rows([record(figure="5"), record(figure="5")])


@pytest.mark.parametrize(
    ("kw", "field"),
    [
        ({"tf": -1.0}, "tf"),
        ({"tf": float("nan")}, "tf"),
        ({"ts": "1.08"}, "ts"),
        ({"ts": [1.08, 9.0]}, "ts[1]"),
        ({"us0": 0}, "us0"),
        ({"status": 3}, "status"),
        ({"regime": "chaotic"}, "regime"),
        # issue 12: sorted switch times inside (0, tf), ranges, the status re-derived
        ({"ts": [1.5, 1.08]}, "ts"),
        ({"te": [0.0]}, "te[0]"),
        ({"ts": [2.16]}, "ts[0]"),
        ({"D": -1.0}, "D"),
        ({"D": 4.5}, "D"),
        ({"mu": 1e300}, "mu"),
        ({"mu": -0.5}, "mu"),
        ({"us_max": 1e6}, "us_max"),
        ({"ue_max": -1.0}, "ue_max"),
        ({"tf": 1e300}, "tf"),
        ({"problem": "unstated"}, "problem"),
        ({"status": "not converged: switching"}, "status"),
        ({"status": "certified optimal"}, "status"),
        (
            {"certificate": dict(record()["certificate"], failed=["terminal"], passed=False)},
            "status",
        ),
        ({"certificate": dict(record()["certificate"], passed=False)}, "certificate.passed"),
        (
            {"certificate": {"switching_violation": 0.0, "hamiltonian_spread": 0.0}},
            "certificate.terminal_residual",
        ),
    ],
)
def test_bad_records_name_the_field(kw, field):
    with pytest.raises(InputError) as err:
        tables.validate_record(record(**kw))
    assert field in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    "status",
    ["strict local minimum", "extremal", "extremal, singular arc approximated"],
)
def test_first_order_status_words(status):
    assert tables.validate_record(record(status=status))["converged"]


@pytest.mark.parametrize("status", ["converged", "extremal (SSC undecided)", "extremal;"])
def test_words_no_status_is_written_with_are_refused_naming_the_allowed(status):
    with pytest.raises(InputError, match="status: must be one of 'strict local minimum'"):
        tables.validate_record(record(status=status))


def test_status_is_derived_from_the_certificate_not_trusted():
    row = tables.validate_record(not_converged())
    assert row["converged"] is False and row["failed"] == ["switching"]


def test_unknown_figure_is_refused():
    with pytest.raises(InputError, match=r"figure: must be a printed figure"):
        tables.case_rows([record(figure="99")])


def test_tables_read_back_are_revalidated(tmp_path):
    rows = tables.case_rows([record(figure="5")])
    path = tmp_path / "cases.parquet"
    tables.write_table(tables.cases_table(rows), path)
    tables.validate_frame(tables.read_table(path), "cases", str(path))
    for column, value, field in (
        ("ts", [[1.5, 1.0]], "ts"),
        ("D", [-1.0], "D"),
        ("figure", ["99"], "figure"),
        ("converged", [False], "converged"),
        ("status", ["not converged"], "status"),
    ):
        table = tables.cases_table(rows)
        i = table.schema.get_field_index(column)
        table = table.set_column(
            i, table.schema.field(column), pa.array(value, table.schema.field(column).type)
        )
        bad = tmp_path / f"bad_{column}.parquet"
        tables.write_table(table, bad)
        with pytest.raises(InputError) as err:
            tables.validate_frame(tables.read_table(bad), "cases", str(bad))
        assert str(err.value).startswith(f"{bad}[0] (figure ") and f": {field}" in str(err.value)


def test_same_table_same_bytes(tmp_path):
    rows = tables.case_rows([record(figure="5"), record(figure="9", D=3.9)])
    for name in ("a", "b"):
        tables.write_table(tables.cases_table(rows, "h"), tmp_path / f"{name}.parquet")
    assert (tmp_path / "a.parquet").read_bytes() == (tmp_path / "b.parquet").read_bytes()


def test_missing_key_names_the_field():
    rec = record()
    del rec["te"]
    with pytest.raises(InputError, match="te: is required"):
        tables.validate_record(rec)


def test_read_records_objects_and_lists(tmp_path):
    (tmp_path / "a.json").write_text(json.dumps(record(figure="5")))
    (tmp_path / "b.json").write_text(json.dumps([record(D=1.0), record(D=2.0)]))
    (tmp_path / "bad.json").write_text("{not json")
    recs = tables.read_records([tmp_path / "a.json", tmp_path / "b.json"])
    assert len(recs) == 3 and recs[1]["_source"].endswith("b.json[0]")
    with pytest.raises(InputError, match="bad.json"):
        tables.read_records([tmp_path / "bad.json"])
    with pytest.raises(InputError, match="missing.json"):
        tables.read_records([tmp_path / "missing.json"])


# -- sweeps table ----------------------------------------------------------------------------
def test_sweeps_table_one_row_per_key_sorted_best_kept():
    recs = [
        record(D=2.0, tf=2.5),
        record(D=1.0, tf=1.8),
        not_converged(D=2.0, tf=2.4),
        record(D=2.0, tf=2.45),
        record(mu=2.0, D=1.0, tf=2.2),
    ]
    rows = tables.sweep_rows(recs)
    table = tables.sweeps_table(rows, config="h")
    assert table.schema.remove_metadata().equals(tables.SWEEPS_SCHEMA)
    df = table.to_pandas()
    assert list(zip(df["mu"], df["D"], strict=True)) == [(1.0, 1.0), (1.0, 2.0), (2.0, 1.0)]
    assert df.loc[1, "tf"] == 2.45  # the converged one with the lowest tf
    assert "figure" not in df.columns


def test_config_hash_is_order_independent():
    a = {"sweeps": {"x": {"mu": 1, "d_step": 0.1}}, "cases": {}}
    b = {"cases": {}, "sweeps": {"x": {"d_step": 0.1, "mu": 1}}}
    assert tables.config_hash(a) == tables.config_hash(b)
    assert len(tables.config_hash(a)) == 16
    assert tables.config_hash(a) != tables.config_hash({"cases": {}})


# -- histories -------------------------------------------------------------------------------
def test_history_table_from_a_warm_started_solve(tmp_path):
    rec = record(
        figure="5",
        tf=2.158858615504684,
        theta_e0=0.1596557227342553,
        ts=[1.0794293081185613],
        te=[0.5629689721210764],
    )
    sol = sto.solve(problem_from_spec(rec), sto.Guess.from_record(tables.validate_record(rec)))
    assert sol.converged and sol.tf == pytest.approx(rec["tf"], abs=1e-8)
    table = tables.history_table(sol, figure="5", config="h")
    assert table.schema.remove_metadata().equals(tables.HISTORY_SCHEMA)
    path = tmp_path / "fig05.parquet"
    tables.write_table(table, path)
    meta = tables.table_metadata(path)
    assert meta["figure"] == "5" and float(meta["tf"]) == pytest.approx(sol.tf)
    df = tables.read_table(path, tables.HISTORY_SCHEMA)
    assert df["t"].iloc[0] == 0.0 and df["t"].iloc[-1] == pytest.approx(sol.tf)
    assert df["t"].is_monotonic_increasing
    assert df["theta_e"].iloc[0] == pytest.approx(rec["theta_e0"], abs=1e-8)
    assert df["H"].abs().max() < 1e-5  # Eq. (20): H = 0 along the optimum
    assert set(df["u_s"].unique()) == {-1.0, 1.0}


def test_history_columns_are_pyarrows_own_arrays_without_pandas():
    """The history's columns, built from their buffers, are the arrays ``pa.array`` makes
    (which imports pandas: 0.4-1.2 s of each ``sto case`` job); non-contiguous columns
    (a state of the (N, 4) history) included."""
    import subprocess
    import sys

    import numpy as np

    x = np.random.default_rng(5).normal(size=(7, 4))
    for col in (x[:, 2], x[:, 0].tolist(), np.arange(3)):
        assert tables._float64_array(col).equals(pa.array(np.asarray(col, float)))
    code = "import sys, numpy; from sto.io import tables; tables._float64_array(numpy.ones(3))"
    code += "; print('pandas' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_problem_from_a_record_fixed_endpoints_and_errors():
    p = problem_from_spec(fixed())
    assert p.D == pytest.approx(3.6955, abs=1e-4)
    assert p.thetaf[1] == pytest.approx(math.radians(-360.0))
    with pytest.raises(InputError, match="problem"):
        problem_from_spec(record(problem="unstated"))
    with pytest.raises(InputError, match="mu"):
        problem_from_spec(record(mu=-1.0))


def test_strict_local_minimum_needs_the_ssc_in_its_certificate():
    """The status word is re-derived, not trusted: 'strict local minimum' with a
    certificate whose second-order conditions do not hold is refused, naming status."""
    cert = dict(record()["certificate"], ssc="fails")
    with pytest.raises(InputError, match="status"):
        tables.validate_record(record(certificate=cert))


def test_a_record_without_tip_mass_is_valid():
    """mu = 0 (no tip mass) is the first row of the payload atlas (issue 10: mu in
    [0, 3]); the records of that row pass the re-validation of `sto atlas merge`."""
    p = problem_from_spec(record(mu=0.0))
    assert p.arm.mu == 0.0
