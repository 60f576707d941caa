"""The smoke workflow on a real single-node SLURM cluster, through workflow/profiles/slurm.

tests/slurm/run.sh installs Debian's slurm-wlm and munge, starts munged, slurmctld and
slurmd on this machine, runs the smoke config through the profile and compares its tables
with the local ``snakemake -j2`` run of the same config (the e2e smoke run of
tests/conftest.py, made once per session), then stops every daemon it started by process
id. Needs root and apt-get (CI has both); skipped otherwise, saying why (the fixture
``slurm_smoke_run`` of tests/conftest.py). Its jobs run under an emulated other CPU
(``OTHER_CPU_ENV``), so the comparison is also one across machines;
tests/e2e/test_reproducible.py compares the same run's figures and report with the local
run's byte for byte.
"""

from __future__ import annotations


def test_smoke_workflow_on_slurm_equals_local_run(slurm_smoke_run):
    _, res = slurm_smoke_run
    assert res.returncode == 0, f"{res.stdout[-2000:]}\n{res.stderr[-6000:]}"
    assert " 0 differences" in res.stdout
    assert "tables agree with the local run" in res.stderr
