"""Byte-identical reruns: two clean smoke runs (config/smoke.yaml) in two temporary
directories give the same bytes in every file of ``results/**`` and ``paper_figures/**``.

The first run is the session's smoke run (tests/conftest.py ``pipeline_run``); the second
is a fresh copy of the workflow run here. Nothing is excluded: no wall time, creation date
or absolute path may reach an output.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

OUTPUT_DIRS = ("results", "paper_figures")
PIPELINE_TIMEOUT_S = 2400  # as tests/conftest.py


def checksums(work: Path) -> dict[str, str]:
    """sha256 of every file under the output directories of a run, by relative path."""
    out = {}
    for d in OUTPUT_DIRS:
        for p in sorted((work / d).rglob("*")):
            if p.is_file():
                out[str(p.relative_to(work))] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def test_two_clean_smoke_runs_are_byte_identical(
    pipeline_run, tmp_path, snakemake_runner, workflow_copier
):
    first, _ = pipeline_run("config/smoke.yaml")
    second = workflow_copier(tmp_path)
    res = snakemake_runner(
        second, "-j2", "--configfile", "config/smoke.yaml", "--quiet", timeout=PIPELINE_TIMEOUT_S
    )
    assert res.returncode == 0, res.stderr[-3000:]
    a, b = checksums(first), checksums(second)
    assert len(a) > 50  # every case, sweep, table and figure
    assert sorted(a) == sorted(b)
    differ = [path for path in a if a[path] != b[path]]
    assert not differ, f"{len(differ)} of {len(a)} outputs differ: {differ[:10]}"
