"""End to end: the robots workflow on config/robots_smoke.yaml in a temporary copy of the
repo (a planar two-link move and a UR5 two-joint move, collocation on N = 40).

Checks every target, the table's schema and metadata, that each move's tf is at or below
its collocation's up to the collocation's mesh error, that the report names every move
with its status word, and that a bad move entry stops the run before any job.
"""

from __future__ import annotations

import json

import pyarrow.parquet as pq
import pytest

from sto.io import tables
from sto.io.robot_tables import ROBOT_HISTORY_SCHEMA, ROBOTS_SCHEMA

CONFIG = "config/robots_smoke.yaml"
MOVES = ("planar2_a", "ur5_two")


@pytest.fixture(scope="module")
def robots(pipeline_run):
    """The robots smoke run: (work directory, wall time in s); tests/conftest.py runs it."""
    return pipeline_run(CONFIG)


def test_every_target_exists(robots):
    work, _ = robots
    targets = ["results/robots.parquet", "paper_figures/ROBOTS.md"]
    for m in MOVES:
        targets += [f"results/robots/{m}.json", f"results/robots/histories/{m}.parquet"]
        targets += [f"paper_figures/robots/{m}.{ext}" for ext in ("png", "pdf", "gif")]
    missing = [t for t in targets if not (work / t).is_file() or (work / t).stat().st_size == 0]
    assert not missing
    # the robots target only: the paper's run is not made
    assert not (work / "results" / "cases.parquet").exists()


def test_table_and_histories(robots):
    work, _ = robots
    path = work / "results" / "robots.parquet"
    assert pq.read_schema(path).remove_metadata().equals(ROBOTS_SCHEMA)
    meta = tables.table_metadata(path)
    assert meta["table"] == "robots" and meta["sto_version"] and len(meta["config_hash"]) == 16
    df = tables.read_table(path, ROBOTS_SCHEMA)
    assert list(df["move"]) == list(MOVES)
    assert list(df["robot"]) == ["planar", "ur5"]
    for _, r in df.iterrows():
        assert len(r["switches"]) == len(r["joints"]) == len(r["signs0"])
        assert r["collocation_N"] == 40 and r["collocation_success"]
        # STO's bang-bang tf at or below the collocation's, up to its mesh error
        assert r["tf_collocation"] >= r["tf"] - r["mesh_error"]
        assert r["tf_s"] == pytest.approx(r["tf"] * r["time_unit_s"], rel=1e-15)
        record = json.loads((work / "results" / "robots" / f"{r['move']}.json").read_text())
        assert record["status"] == r["status"] and "seconds" not in record
    for m in MOVES:
        h = tables.read_table(work / "results" / "robots" / "histories" / f"{m}.parquet")
        assert list(h.columns) == ROBOT_HISTORY_SCHEMA.names
        assert set(h["source"]) == {"sto", "collocation"}
        assert h["u"].abs().max() <= 1.0 + 1e-12


def test_report_names_every_move_and_status(robots):
    work, _ = robots
    text = (work / "paper_figures" / "ROBOTS.md").read_text()
    df = tables.read_table(work / "results" / "robots.parquet")
    for _, r in df.iterrows():
        assert f"| {r['move']} |" in text and r["status"] in text


def test_a_bad_move_stops_before_any_job(snakemake_runner, workflow_copier, tmp_path):
    work = workflow_copier(tmp_path)
    bad = (work / CONFIG).read_text().replace("robot: ur5", "robot: ur6", 1)
    (work / "config" / "bad.yaml").write_text(bad)
    res = snakemake_runner(work, "-n", "--configfile", "config/bad.yaml")
    assert res.returncode != 0
    assert "ur6" in res.stdout + res.stderr and not (work / "results").exists()
