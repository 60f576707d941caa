"""End to end: the robots workflow on config/robots_smoke.yaml in a temporary copy of the
repo (a planar two-link move and a UR5 two-joint move, collocation on N = 40), with the
targets ``robots`` and ``robots_map`` (four points of the three-link regime map, two parts).

Checks every target, the table's schema and metadata, that each move's tf is at or below
its collocation's up to the collocation's mesh error, that the report names every move
with its status word, that a bad move entry stops the run before any job, and that the
regime map, computed in two parts and merged, holds the unsplit map's answers
(benchmarks/robots_map, bench_robots_map.py) with its boundary and report section.
"""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from sto.io import tables
from sto.io.robot_tables import (
    ROBOT_HISTORY_SCHEMA,
    ROBOT_MAP_BOUNDARY_SCHEMA,
    ROBOT_MAP_SCHEMA,
    ROBOTS_SCHEMA,
)

CONFIG = "config/robots_smoke.yaml"
REPO_MAP = Path(__file__).resolve().parents[2] / "benchmarks/robots_map/three_link_map.parquet"
MOVES = ("planar2_a", "ur5_two")
TARGETS = ("robots", "robots_map")
# the unsplit map (bench_robots_map.py, benchmarks/robots_map) at the smoke grid's D: the
# same solutions up to the solver's stopping tolerance (measured differences < 1e-7)
SAME_MAP_TF = 1e-6


@pytest.fixture(scope="module")
def robots(pipeline_run):
    """The robots smoke run: (work directory, wall time in s); tests/conftest.py runs it."""
    return pipeline_run(CONFIG, TARGETS)


def test_every_target_exists(robots):
    work, _ = robots
    targets = ["results/robots.parquet", "paper_figures/ROBOTS.md"]
    for m in MOVES:
        targets += [f"results/robots/{m}.json", f"results/robots/histories/{m}.parquet"]
        targets += [f"paper_figures/robots/{m}.{ext}" for ext in ("png", "pdf", "gif")]
    missing = [t for t in targets if not (work / t).is_file() or (work / t).stat().st_size == 0]
    assert not missing
    # the robots targets only: the paper's run is not made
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


def test_the_default_target_leaves_the_map_out(snakemake_runner, workflow_copier, tmp_path):
    """`robots` (the default with a robots section) stays the moves' run; the map is
    its own target."""
    work = workflow_copier(tmp_path)
    res = snakemake_runner(work, "-n", "--configfile", CONFIG)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "robot_solve" in res.stdout and "robot_map" not in res.stdout + res.stderr


def test_the_regime_map_in_parts_is_the_unsplit_map(robots):
    work, _ = robots
    for name in ("part0", "part1"):
        assert (work / "results" / "robots_map" / f"{name}.json").is_file()
    path = work / "results" / "robots_map.parquet"
    assert pq.read_schema(path).remove_metadata().equals(ROBOT_MAP_SCHEMA)
    assert tables.table_metadata(path)["table"] == "robots_map"
    df = tables.read_table(path)
    assert list(df["D"]) == [0.5, 0.7, 0.9, 1.1]
    assert df["converged"].all() and df["certified"].all()
    assert list(df["regime"]) == ["1-1-1", "1-1-1", "2-1-1", "2-1-1"]
    assert list(df["no_guess_search"]) == [True, False, False, True]
    ref = tables.read_table(REPO_MAP).set_index("D")
    for _, r in df.iterrows():
        assert abs(r["tf"] - ref.loc[r["D"], "tf"]) < SAME_MAP_TF
        assert r["regime"] == ref.loc[r["D"], "regime"]
    bpath = work / "results" / "robots_map_boundaries.parquet"
    assert pq.read_schema(bpath).remove_metadata().equals(ROBOT_MAP_BOUNDARY_SCHEMA)
    b = tables.read_table(bpath)
    # a second shoulder switch is born between 0.7 and 0.9: one family, continuous
    assert list(b["kind"]) == ["continuous"] and b["D"].iloc[0] == pytest.approx(0.8)
    for ext in ("png", "pdf"):
        assert (work / "paper_figures" / f"robots_map.{ext}").stat().st_size > 0
    text = (work / "paper_figures" / "ROBOTS_MAP.md").read_text()
    assert "![regime map](robots_map.png)" in text and "| 1-1-1 -> 2-1-1 | continuous |" in text
    assert "Every point (4) converged." in text
