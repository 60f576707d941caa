"""Shared fixtures: the paper's printed cases, solved once per session."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

import sto
from sto.paper.published import published_case


@pytest.fixture(scope="session")
def printed_solutions():
    """Solutions started from the printed switch times (newton), by figure id."""
    cache: dict[str, sto.Solution] = {}

    def get(figure: str, method: str = "newton") -> sto.Solution:
        key = f"{figure}/{method}"
        if key not in cache:
            case = published_case(figure)
            cache[key] = sto.solve(case.build_problem(), case.guess(), method=method)
        return cache[key]

    return get


# -- the Snakemake workflow, run once per config in a temporary copy of the repo ---------
REPO = Path(__file__).resolve().parents[1]
WORKFLOW_FILES = ("Snakefile", "config", "workflow")
PIPELINE_TIMEOUT_S = 2400  # generous: a loaded machine; CI itself stops at 90 min


def run_snakemake(cwd: Path, *args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    """``snakemake ARGS`` in ``cwd`` with this interpreter, ``sto`` on PATH."""
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env["MPLBACKEND"] = "Agg"
    return subprocess.run(
        [sys.executable, "-m", "snakemake", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def copy_workflow(dest: Path) -> Path:
    for name in WORKFLOW_FILES:
        src = REPO / name
        if src.is_dir():
            shutil.copytree(src, dest / name)
        else:
            shutil.copy2(src, dest / name)
    return dest


@pytest.fixture(scope="session")
def pipeline_run(tmp_path_factory):
    """``pipeline_run("config/ci.yaml")`` -> (work dir, wall seconds), run once a session."""
    runs: dict[str, tuple[Path, float]] = {}

    def get(configfile: str) -> tuple[Path, float]:
        if configfile not in runs:
            work = copy_workflow(tmp_path_factory.mktemp(Path(configfile).stem))
            t0 = time.perf_counter()
            res = run_snakemake(
                work, "-j2", "--configfile", configfile, "--quiet", timeout=PIPELINE_TIMEOUT_S
            )
            elapsed = time.perf_counter() - t0
            logs = "\n".join(
                f"== {p}\n{p.read_text()[-1500:]}" for p in (work / "logs").rglob("*.log")
            )
            assert res.returncode == 0, f"{res.stderr[-3000:]}\n{logs[-6000:]}"
            runs[configfile] = (work, elapsed)
        return runs[configfile]

    return get


@pytest.fixture
def snakemake_runner():
    """:func:`run_snakemake`, for tests that run their own small workflow."""
    return run_snakemake


@pytest.fixture
def workflow_copier():
    """:func:`copy_workflow`, for tests that run their own small workflow."""
    return copy_workflow
