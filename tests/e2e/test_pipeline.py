"""End to end: the Snakemake workflow on config/smoke.yaml in a temporary copy of the repo.

Runs in CI (not marked slow): every rule and every figure, three distances per sweep set,
the cross-check by direct collocation on a coarse mesh (N = 40, one sweep point per set).
Its wall time is measured, not asserted (speed is for benchmarks, not timed tests). Also:
a bad config stops before any job, naming the key, and ``snakemake --lint`` says nothing
but the conda/container hint.
"""

from __future__ import annotations

from pathlib import Path

import pyarrow.parquet as pq
import pytest

from sto.io import tables
from sto.paper.catalog import CROSSCHECK_FIGURE, FIGURE_NAMES, case_id
from sto.paper.published import published_cases

REPO = Path(__file__).resolve().parents[2]

CONDA_HINT = "Specify a conda environment or container"


@pytest.fixture(scope="module")
def smoke(pipeline_run):
    """The smoke run: (work directory, wall time in s); tests/conftest.py runs it."""
    return pipeline_run("config/smoke.yaml")


@pytest.fixture
def snakemake(snakemake_runner):
    return snakemake_runner


@pytest.fixture
def copy_workflow(workflow_copier):
    return workflow_copier


def case_ids() -> list[str]:
    return [case_id(c.figure) for c in published_cases()]


def test_every_target_exists(smoke):
    work, _ = smoke
    targets = ["results/cases.parquet", "results/sweeps.parquet", "paper_figures/REPORT.md"]
    targets += [f"results/histories/{c}.parquet" for c in case_ids()]
    targets += [f"results/cases/{c}.json" for c in case_ids()]
    targets += [f"results/seeds/{c}.json" for c in case_ids()]
    targets += [f"results/sweeps/{s}.json" for s in ("mu1_us1", "mu2_us1", "mu1_us05")]
    targets += [f"paper_figures/{n}.{ext}" for n in FIGURE_NAMES for ext in ("png", "pdf")]
    targets += [f"paper_figures/animations/{c}.gif" for c in case_ids()]
    targets += ["results/crosscheck.parquet"]
    targets += [f"paper_figures/{CROSSCHECK_FIGURE}.{ext}" for ext in ("png", "pdf")]
    missing = [t for t in targets if not (work / t).is_file() or (work / t).stat().st_size == 0]
    assert not missing


def test_table_schemas_and_metadata(smoke):
    work, _ = smoke
    hashes = set()
    for name, schema in (("cases", tables.CASES_SCHEMA), ("sweeps", tables.SWEEPS_SCHEMA)):
        path = work / "results" / f"{name}.parquet"
        assert pq.read_schema(path).remove_metadata().equals(schema), name
        meta = tables.table_metadata(path)
        assert meta["table"] == name and meta["sto_version"]
        hashes.add(meta["config_hash"])
    (h,) = hashes
    assert len(h) == 16
    cases = tables.read_table(work / "results" / "cases.parquet", tables.CASES_SCHEMA)
    assert sorted(cases["figure"]) == sorted(c.figure for c in published_cases())
    assert cases["tf_printed"].notna().all()
    sweeps = tables.read_table(work / "results" / "sweeps.parquet", tables.SWEEPS_SCHEMA)
    sets = sweeps.groupby(["mu", "us_max", "ue_max"]).size().to_dict()
    assert sets == {(1.0, 0.5, 1.0): 3, (1.0, 1.0, 1.0): 3, (2.0, 1.0, 1.0): 3}
    assert sorted(set(sweeps["D"].round(6))) == [1.4, 2.6, 3.8]
    path = work / "results" / "crosscheck.parquet"
    assert pq.read_schema(path).remove_metadata().equals(tables.CROSSCHECK_SCHEMA)
    meta = tables.table_metadata(path)
    assert meta["table"] == "crosscheck" and meta["config_hash"] == h and meta["sto_version"]
    assert (meta["N"], meta["sweep_every"], meta["mesh_error_method"]) == ("40", "3", "doubling")
    # config/smoke.yaml: the cases warm only (crosscheck.case_multistart: false); the
    # sweep points also from the multistart (no every-point audit in this config)
    assert meta["case_multistart"] == "false" and meta["sweep_multistart"] == "true"


def test_crosscheck_covers_every_case(smoke):
    """Every printed case with a standard problem is cross-checked (Fig. 15's are skipped
    and named while its case is unstated), plus the first point of each sweep set."""
    work, _ = smoke
    path = work / "results" / "crosscheck.parquet"
    cc = tables.read_table(path, tables.CROSSCHECK_SCHEMA)
    skipped = tables.table_metadata(path)["skipped"]
    for c in published_cases():
        assert c.figure in set(cc["figure"].dropna()) or f"{c.figure}: " in skipped
    sweep_rows = cc[cc["figure"].isna()]
    assert sorted(sweep_rows["D"].round(6)) == [1.4, 1.4, 1.4]
    assert cc["colloc_success"].all()
    assert (cc["N"] == 40).all()
    # the cases warm only (config crosscheck.case_multistart: false), the sweep points
    # also from the multistart (no every-point audit in this config)
    assert cc[cc["figure"].notna()]["tf_colloc_multistart"].isna().all()
    assert sweep_rows["tf_colloc_multistart"].notna().all()


def test_history_schemas(smoke):
    work, _ = smoke
    cases = tables.read_table(work / "results" / "cases.parquet").set_index("figure")
    for c in published_cases():
        path = work / "results" / "histories" / f"{case_id(c.figure)}.parquet"
        assert pq.read_schema(path).remove_metadata().equals(tables.HISTORY_SCHEMA)
        meta = tables.table_metadata(path)
        assert meta["figure"] == c.figure
        assert float(meta["tf"]) == pytest.approx(cases.loc[c.figure, "tf"], abs=1e-6)


def test_report_lists_every_printed_case(smoke):
    work, _ = smoke
    text = (work / "paper_figures" / "REPORT.md").read_text()
    for c in published_cases():
        assert f"| {c.figure} | tf | {c.tf:.4f} |" in text
    assert "## Cross-check by direct collocation" in text
    assert "[crosscheck.png](crosscheck.png)" in text


BAD_CONFIGS = [
    ("sweeps:\n  mu1_us1: {d_step: 0}\n", "d_step"),
    ("sweeps:\n  mu1_us1: {d_step: -0.1}\n", "d_step"),
    ("sweeps:\n  mu2_us1: {mu: 0}\n", "mu"),
    ("cases:\n  fig05: {figure: '5', distance: 1.4, mu: -1}\n", "mu"),
    ("sweeps:\n  mu1_us1: {colour: red}\n", "colour"),
    ("figurez: {dpi: 100}\n", "figurez"),
    ("crosscheck: {sweep_every: 0}\n", "sweep_every"),
    ("crosscheck: {N: 2.5}\n", "N"),
    ("sweeps:\n  mu1_us1: {d_start: 3.0, d_stop: 2.0}\n", "d_stop"),
    # the config's case must be the problem `sto case` solves (issue 12)
    ("cases:\n  fig05: {figure: '5', distance: 1.5}\n", "cases.fig05.distance"),
    ("report: {tolerance: 0.01}\n", "report"),
]


@pytest.mark.parametrize(("yaml", "key"), BAD_CONFIGS)
def test_bad_config_is_refused_naming_the_key(yaml, key):
    """The Snakefile's two checks, in process: Snakemake's schema validation and
    :func:`sto.cli.pipeline.check_config`, on config/config.yaml with ``yaml`` merged over
    it as ``--configfile`` does (key by key)."""
    import copy

    import yaml as pyyaml
    from snakemake.exceptions import WorkflowError
    from snakemake.utils import update_config, validate

    from sto.cli.pipeline import check_config
    from sto.errors import InputError

    config = copy.deepcopy(pyyaml.safe_load((REPO / "config" / "config.yaml").read_text()))
    update_config(config, pyyaml.safe_load(yaml))
    with pytest.raises((WorkflowError, InputError)) as err:
        validate(config, str(REPO / "workflow" / "schemas" / "config.schema.yaml"))
        check_config(config)
    assert key in str(err.value)


# through Snakemake: one config the schema refuses, one that check_config refuses (the
# others in process above: each Snakemake run costs 4-13 s)
@pytest.mark.parametrize(("yaml", "key"), [BAD_CONFIGS[0], BAD_CONFIGS[9]])
def test_bad_config_stops_before_any_job(tmp_path, yaml, key, snakemake, copy_workflow):
    work = copy_workflow(tmp_path)
    (work / "bad.yaml").write_text(yaml)
    res = snakemake(work, "-j2", "--configfile", "bad.yaml")
    assert res.returncode != 0
    assert key in res.stderr
    assert "validating config" in res.stderr or "InputError" in res.stderr
    assert not (work / "results").exists() and not (work / "logs").exists()


def test_lint_clean_but_for_the_conda_hint(tmp_path, snakemake, copy_workflow):
    work = copy_workflow(tmp_path)
    res = snakemake(work, "--lint", "--configfile", "config/smoke.yaml")
    out = res.stdout + res.stderr
    lints = [line.strip() for line in out.splitlines() if line.strip().startswith("* ")]
    assert lints, out[-2000:]  # the linter ran
    assert all(line.startswith(f"* {CONDA_HINT}") for line in lints), lints


def test_snakemake_html_report_has_every_figure_with_its_caption(smoke, snakemake):
    """`snakemake --report report.html` after the smoke run: Snakemake's self-contained HTML
    report holds every figure (and the tables and REPORT.md), each with its caption."""
    work, _ = smoke
    res = snakemake(
        work, "--report", "report.html", "--configfile", "config/smoke.yaml", timeout=300
    )
    assert res.returncode == 0, res.stderr[-3000:]
    html = (work / "report.html").read_text()
    for name in (*FIGURE_NAMES, CROSSCHECK_FIGURE):
        assert f"{name}.png" in html, name
    for name in ("cases.parquet", "sweeps.parquet", "crosscheck.parquet", "REPORT.md"):
        assert name in html, name
    for c in case_ids():  # one animation per printed case, embedded and linked
        assert f"{c}.gif" in html, c
        assert f"(animations/{c}.gif)" in (work / "paper_figures" / "REPORT.md").read_text()
    captions = work / "results" / "captions"
    for name in (*FIGURE_NAMES, CROSSCHECK_FIGURE):
        assert (captions / f"{name}.rst").stat().st_size > 200, name
    for c in published_cases():  # the printed tf of every case sits in some caption
        assert any(f"{c.tf:.4f}" in (captions / f"{n}.rst").read_text() for n in FIGURE_NAMES)
    for category in ("cases", "sweeps", "cross-check", "tables", "animations"):
        assert category in html
