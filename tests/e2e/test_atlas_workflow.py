"""End to end: the atlas target on config/atlas_smoke.yaml (two rows per atlas, three
distances), run in a copy of the smoke run's work directory so that its sweeps are reused.

Checks every atlas target, the table schemas, that every regime change between neighbouring
grid points was bisected to 1e-3 with both branches' evidence, that no atlas point is worse
than the sweep at the same (mu, bounds, D) (the atlas starts from the same searches and
adds continuation across rows), and the report's atlas section.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from sto.io import atlas_tables, tables

ATLAS_TIMEOUT_S = 1200
CONFIGS = ("config/smoke.yaml", "config/atlas_smoke.yaml")


@pytest.fixture(scope="module")
def atlas_run(pipeline_run, tmp_path_factory):
    smoke, _ = pipeline_run("config/smoke.yaml")
    work = tmp_path_factory.mktemp("atlas") / "work"
    shutil.copytree(smoke, work, symlinks=True)
    env = dict(os.environ, MPLBACKEND="Agg")
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    res = subprocess.run(
        [sys.executable, "-m", "snakemake", "-j2", "--configfile", *CONFIGS, "--quiet"]
        + ["--", "atlas"],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=ATLAS_TIMEOUT_S,
    )
    logs = "\n".join(f"== {p}\n{p.read_text()[-1500:]}" for p in (work / "logs").rglob("*.log"))
    assert res.returncode == 0, f"{res.stderr[-3000:]}\n{logs[-4000:]}"
    return work


def test_atlas_targets_and_schemas(atlas_run):
    for name in ("mu", "bounds"):
        path = atlas_run / "results" / f"atlas_{name}.parquet"
        assert pq.read_schema(path).remove_metadata().equals(atlas_tables.ATLAS_SCHEMA)
        assert tables.table_metadata(path)["table"] == f"atlas_{name}"
        df = tables.read_table(path)
        assert len(df) == 6 and sorted(set(df["D"].round(9))) == [1.4, 2.0, 2.6]
        # the certificate's second-order verdict of each point (issue 13)
        assert set(df["second_order"].dropna()) <= {"holds", "fails", "undecided"}
        assert df["second_order"].notna().any()
        bpath = atlas_run / "results" / f"atlas_{name}_boundaries.parquet"
        assert pq.read_schema(bpath).remove_metadata().equals(atlas_tables.BOUNDARY_SCHEMA)
        for ext in ("png", "pdf"):
            assert (atlas_run / "paper_figures" / f"atlas_{name}.{ext}").stat().st_size > 0


def test_every_regime_change_is_bisected(atlas_run):
    for name in ("mu", "bounds"):
        df = tables.read_table(atlas_run / "results" / f"atlas_{name}.parquet")
        bd = tables.read_table(atlas_run / "results" / f"atlas_{name}_boundaries.parquet")
        changes = 0
        for _, row in df.sort_values("D").groupby("row_value"):
            regs = row["regime"].tolist()
            changes += sum(a != b for a, b in zip(regs[:-1], regs[1:], strict=True))
        assert len(bd) == changes > 0
        assert bd["located"].all()
        assert ((bd["D_hi"] - bd["D_lo"]) <= 1e-3 * (1 + 1e-9)).all()
        assert set(bd["kind"]) <= {"kink", "jump", "continuous"}
        assert bd["tf_lo_at_lo"].notna().all() and bd["tf_hi_at_hi"].notna().all()


def test_no_atlas_point_worse_than_the_sweep(atlas_run):
    keys = ["mu", "us_max", "ue_max", "D"]
    sweeps = tables.read_table(atlas_run / "results" / "sweeps.parquet")
    shared = 0
    for name in ("mu", "bounds"):
        df = tables.read_table(atlas_run / "results" / f"atlas_{name}.parquet")
        a = df.assign(**{k: df[k].round(9) for k in keys})
        s = sweeps.assign(**{k: sweeps[k].round(9) for k in keys})
        m = a.merge(s[keys + ["tf"]], on=keys, suffixes=("", "_sweep"))
        shared += len(m)
        assert (m["tf"] <= m["tf_sweep"] + 1e-6).all(), m[["D", "mu", "us_max", "tf", "tf_sweep"]]
    assert shared == 6  # mu = 1 in both atlases and us_max = 0.5, at D = 1.4 and 2.6


def test_report_atlas_section(atlas_run):
    text = (atlas_run / "paper_figures" / "ATLAS.md").read_text()
    for name in ("mu", "bounds"):
        assert f"## Atlas `{name}`" in text and f"![atlas {name}](atlas_{name}.png)" in text
    assert text.count("### Regions") == 2 and text.count("### Boundaries") == 2
    assert "### Rows shared with the sweeps" in text
