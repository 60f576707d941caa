"""Reruns and other CPUs: two clean smoke runs (config/smoke.yaml) in two temporary
directories, the second under an emulated other CPU, give the same figures and report to
the byte and the same tables to the precision they carry.

The first run is the session's local smoke run (tests/conftest.py ``pipeline_run``). The
second is the session's run of the same config on the single-node SLURM cluster
(``slurm_smoke_run``, also checked by tests/e2e/test_slurm.py) where SLURM can run here:
a clean copy of the workflow in another directory, every job a separate SLURM job.
Elsewhere (not root), or if that run failed, the second run is a local ``snakemake -j2``
in a fresh copy. Either second run emulates another CPU (tests/conftest.py
``OTHER_CPU_ENV``: OpenBLAS's Prescott kernel, one BLAS thread, numba's generic target;
issue 30).

- ``paper_figures/**`` (every PNG, PDF, GIF and REPORT.md: what a reader compares) must be
  byte-identical: no wall time, creation date, absolute path, executor or CPU reaches
  them (figures draw their data rounded to a millionth of each axis,
  :mod:`sto.paper.precision`; residuals print as bounds below 1e-12).
- ``results/**`` must hold the same files, and the cases, sweeps and cross-check tables
  the same rows, every word equal and every number within 1e-9
  (tests/slurm/compare_tables.py). Their last digits are not the same bytes: another
  BLAS kernel or numba target rounds each trajectory differently by ~1e-15, and the
  records keep the numbers at full precision.
"""

from __future__ import annotations

import hashlib
import sys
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


def second_run(request, slurm_reason, tmp_path, snakemake_runner, workflow_copier, env):
    """(work dir, how it was made) of the second clean smoke run."""
    if slurm_reason is None:
        work, res = request.getfixturevalue("slurm_smoke_run")
        if res.returncode == 0:
            return work, "SLURM"
    second = workflow_copier(tmp_path)
    res = snakemake_runner(
        second,
        *("-j2", "--configfile", "config/smoke.yaml", "--quiet"),
        timeout=PIPELINE_TIMEOUT_S,
        env_extra=env,
    )
    assert res.returncode == 0, res.stderr[-3000:]
    return second, "local"


def test_a_clean_smoke_run_on_another_cpu_gives_the_same_figures_and_tables(
    request, slurm_reason, pipeline_run, tmp_path, snakemake_runner, workflow_copier, other_cpu
):
    first, _ = pipeline_run("config/smoke.yaml")
    second, how = second_run(
        request, slurm_reason, tmp_path, snakemake_runner, workflow_copier, other_cpu
    )
    a, b = checksums(first), checksums(second)
    assert len(a) > 50  # every case, sweep, table and figure
    assert sorted(a) == sorted(b), f"{how} run: other files"
    figures = [p for p in a if p.startswith("paper_figures/")]
    assert len(figures) > 30
    differ = [p for p in figures if a[p] != b[p]]
    assert not differ, f"{how} run: {len(differ)} of {len(figures)} figures differ: {differ[:10]}"
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "slurm"))
    try:
        from compare_tables import compare
    finally:
        sys.path.pop(0)
    diffs = compare(first, second)
    assert not diffs, f"{how} run: {len(diffs)} table differences: {diffs[:10]}"
