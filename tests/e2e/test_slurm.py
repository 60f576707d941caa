"""The smoke workflow on a real single-node SLURM cluster, through workflow/profiles/slurm.

tests/slurm/run.sh installs Debian's slurm-wlm and munge, starts munged, slurmctld and
slurmd on this machine, runs the smoke config through the profile and compares its tables
with the local ``snakemake -j2`` run of the same config (the e2e smoke run of
tests/conftest.py, made once per session), then stops every daemon it started by process
id. Needs root and apt-get (CI has both); skipped otherwise, saying why.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "tests" / "slurm" / "run.sh"
SLURM_TIMEOUT_S = 1800


def _why_not() -> str | None:
    if os.name != "posix" or os.geteuid() != 0:
        return "needs root (apt-get install slurm-wlm munge; munged, slurmctld, slurmd)"
    if shutil.which("slurmctld") is None and shutil.which("apt-get") is None:
        return "no slurmctld and no apt-get to install it"
    if Path("/etc/slurm/slurm.conf").exists():
        text = Path("/etc/slurm/slurm.conf").read_text(errors="replace")
        if "written by sto tests/slurm/run.sh" not in text:
            return "a system SLURM is configured here (/etc/slurm/slurm.conf): not replacing it"
    return None


@pytest.mark.skipif(_why_not() is not None, reason=str(_why_not()))
def test_smoke_workflow_on_slurm_equals_local_run(pipeline_run):
    local, _ = pipeline_run("config/smoke.yaml")
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env["STO_PYTHON"] = sys.executable
    res = subprocess.run(
        ["bash", str(SCRIPT), str(local)],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=SLURM_TIMEOUT_S,
    )
    assert res.returncode == 0, f"{res.stdout[-2000:]}\n{res.stderr[-6000:]}"
    assert " 0 differences" in res.stdout
    assert "tables agree with the local run" in res.stderr
