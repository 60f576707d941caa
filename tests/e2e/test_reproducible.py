"""Byte-identical reruns: two clean smoke runs (config/smoke.yaml) in two temporary
directories give the same bytes in every file of ``results/**`` and ``paper_figures/**``.

The first run is the session's local smoke run (tests/conftest.py ``pipeline_run``). The
second is the session's run of the same config on the single-node SLURM cluster
(``slurm_smoke_run``, also checked by tests/e2e/test_slurm.py) where SLURM can run here:
a clean copy of the workflow in another directory, every job a separate SLURM job, so
equal bytes show more than a local rerun would. Elsewhere (not root), or if that run
failed, the second run is a local ``snakemake -j2`` in a fresh copy. Either second run
emulates another CPU (tests/conftest.py ``OTHER_CPU_ENV``: OpenBLAS's Prescott kernel, one
BLAS thread, numba's generic target), so equal bytes also say that the results do not hang
on the machine's arithmetic (issue 30). Nothing is excluded: no wall time, creation date,
absolute path, executor or CPU may reach an output.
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


def test_two_clean_smoke_runs_are_byte_identical(
    request, slurm_reason, pipeline_run, tmp_path, snakemake_runner, workflow_copier, other_cpu
):
    first, _ = pipeline_run("config/smoke.yaml")
    second, how = second_run(
        request, slurm_reason, tmp_path, snakemake_runner, workflow_copier, other_cpu
    )
    a, b = checksums(first), checksums(second)
    assert len(a) > 50  # every case, sweep, table and figure
    assert sorted(a) == sorted(b), f"{how} run: other files"
    differ = [path for path in a if a[path] != b[path]]
    assert not differ, f"{how} run: {len(differ)} of {len(a)} outputs differ: {differ[:10]}"
