"""Shared fixtures: the paper's printed cases, solved once per session; the Snakemake
workflows, each run once per session even on several workers.

The suite runs on two pytest-xdist workers (``addopts`` in pyproject.toml; ``-n 0`` runs it
in one process). A workflow run (:func:`pipeline_run`, :func:`slurm_smoke_run`) is made
once for all workers: the first worker that needs it runs it under a file lock in the
session's shared temporary directory and leaves its outcome there; the others wait on the
lock and read it. The modules are scheduled whole (``--dist loadscope``) in the order of
:data:`MODULE_ORDER`: the longest first (the SLURM chain, smoke run then SLURM run, on one
worker; the stability harness and the workflows on the other), the unit tests last, on
both.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from filelock import FileLock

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


#: another CPU, emulated (issue 30): OpenBLAS's Prescott kernel, one BLAS thread, numba
#: compiling for a generic x86-64. The second clean smoke run of the session (the SLURM
#: run, or a local one) runs under it, so tests/e2e/test_reproducible.py's byte-for-byte
#: comparison is one between two machines as well as two runs.
OTHER_CPU_ENV = {
    "OPENBLAS_CORETYPE": "Prescott",
    "OPENBLAS_NUM_THREADS": "1",
    "NUMBA_CPU_NAME": "generic",
}


def run_snakemake(
    cwd: Path, *args: str, timeout: float = 60, env_extra: dict | None = None
) -> subprocess.CompletedProcess:
    """``snakemake ARGS`` in ``cwd`` with this interpreter, ``sto`` on PATH, and the
    variables of ``env_extra`` set."""
    env = dict(os.environ, **(env_extra or {}))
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


# -- scheduling and sharing across xdist workers -----------------------------------------
# Modules in this order (stable within a rank); with --dist loadscope each module goes to
# one worker whole, longest first so that short unit modules fill the end (a suite at
# 54fba29 left one core idle for its last 80 s, three end-to-end modules finishing alone).
# - The SLURM chain (the smoke run, then the SLURM run: a quarter of the suite's work) and
#   the reproducibility test (it compares the two runs: one scheduling unit, CHAIN).
# - A small unit module: xdist queues a second unit on a worker whose first has two tests
#   or fewer, as the chain has, and that unit waits for the whole chain.
# - On the other worker: the stability harness and the robots workflow (no smoke run
#   needed), then the regression tests (the CI-sized run, started from the smoke run's
#   directory, which the chain has made by then) and the other end-to-end tests (the smoke
#   run's outputs), then the unit tests, which both workers share at the end.
MODULE_ORDER = (
    "e2e/test_slurm.py",
    "e2e/test_reproducible.py",
    "unit/test_compare_tables.py",
    "e2e/test_stability.py",
    "e2e/test_robots_workflow.py",
    "regression/",
    "e2e/",
    "unit/",
)


def _module_rank(item) -> int:
    path = item.path.resolve().relative_to(REPO / "tests").as_posix()
    return next((i for i, p in enumerate(MODULE_ORDER) if path.startswith(p)), len(MODULE_ORDER))


def pytest_collection_modifyitems(config, items):
    items.sort(key=_module_rank)  # list.sort is stable: the order inside a module is kept


# the two modules of the SLURM chain are one scheduling unit: the reproducibility test
# waits for the SLURM run, so on another worker it would hold that worker idle
CHAIN = ("tests/e2e/test_slurm.py", "tests/e2e/test_reproducible.py")


def pytest_xdist_make_scheduler(config, log):
    """--dist loadscope, with the modules of :data:`CHAIN` as one scope."""
    if config.getoption("dist") != "loadscope":
        return None
    from xdist.scheduler import LoadScopeScheduling

    class Scheduling(LoadScopeScheduling):
        def _split_scope(self, nodeid: str) -> str:
            return "slurm chain" if nodeid.startswith(CHAIN) else super()._split_scope(nodeid)

    return Scheduling(config, log)


def shared_dir(tmp_path_factory) -> Path:
    """A directory every worker of this session sees: the parent of the worker's own
    base temporary directory under xdist, the session's base directory without it."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def run_once(shared: Path, name: str, make: Callable[[Path], dict]) -> dict:
    """``make(dir)`` once per session for all workers; every caller gets its (JSON) result.

    The first caller runs it under ``<shared>/<name>.lock`` in the new directory
    ``<shared>/<name>`` and writes the result to ``<name>.json``; later callers, on any
    worker, wait for the lock and read that file. A failure is recorded in the result (not
    raised), so that each caller reports it without running the workflow again.
    """
    marker = shared / f"{name}.json"
    with FileLock(str(shared / f"{name}.lock")):
        if not marker.is_file():
            work = shared / name
            work.mkdir()
            marker.write_text(json.dumps(make(work)))
        return json.loads(marker.read_text())


# -- the Snakemake workflow, run once per config in a temporary copy of the repo ---------
# The CI-sized run starts from a copy of the smoke run's work directory: the two configs
# share every case (both merge over config/config.yaml), so Snakemake's rerun triggers
# (parameters, inputs, code) leave the seeds, cases and histories as they are and rerun
# every job whose parameters differ (the sweeps, the cross-check, the tables with their
# config hash, and what depends on them). The smoke run's cases are those a clean run of
# the CI config makes: two clean runs are byte-identical (tests/e2e/test_reproducible.py).
STARTS_FROM = {"config/ci.yaml": "config/smoke.yaml"}


@pytest.fixture(scope="session")
def pipeline_run(tmp_path_factory):
    """``pipeline_run("config/ci.yaml", targets)`` -> (work dir, wall seconds), run once a
    session (per config: the first call's targets, default every target, are the run's)."""
    shared = shared_dir(tmp_path_factory)

    def get(configfile: str, targets: tuple[str, ...] = ()) -> tuple[Path, float]:
        start = STARTS_FROM.get(configfile)
        base = get(start)[0] if start else None

        def make(parent: Path) -> dict:
            work = parent / "work"
            if base is not None:
                shutil.copytree(base, work, symlinks=True)
            else:
                work.mkdir()
                copy_workflow(work)
            t0 = time.perf_counter()
            args = ("-j2", "--configfile", configfile, "--quiet")
            args += ("--", *targets) if targets else ()
            res = run_snakemake(work, *args, timeout=PIPELINE_TIMEOUT_S)
            elapsed = time.perf_counter() - t0
            logs = "\n".join(
                f"== {p}\n{p.read_text()[-1500:]}" for p in (work / "logs").rglob("*.log")
            )
            return {
                "work": str(work),
                "elapsed": elapsed,
                "returncode": res.returncode,
                "message": f"{res.stderr[-3000:]}\n{logs[-6000:]}",
            }

        out = run_once(shared, Path(configfile).stem, make)
        assert out["returncode"] == 0, out["message"]
        return Path(out["work"]), out["elapsed"]

    return get


@pytest.fixture
def other_cpu():
    """:data:`OTHER_CPU_ENV`, the environment of an emulated other CPU."""
    return dict(OTHER_CPU_ENV)


@pytest.fixture
def snakemake_runner():
    """:func:`run_snakemake`, for tests that run their own small workflow."""
    return run_snakemake


@pytest.fixture
def workflow_copier():
    """:func:`copy_workflow`, for tests that run their own small workflow."""
    return copy_workflow


# -- the smoke workflow on a real single-node SLURM cluster (tests/slurm/run.sh) ----------
SLURM_SCRIPT = REPO / "tests" / "slurm" / "run.sh"
SLURM_TIMEOUT_S = 1800
SLURM_MARK = "written by sto tests/slurm/run.sh"


def slurm_unavailable() -> str | None:
    """Why tests/slurm/run.sh cannot run here (None: it can)."""
    if os.name != "posix" or os.geteuid() != 0:
        return "needs root (apt-get install slurm-wlm munge; munged, slurmctld, slurmd)"
    if shutil.which("slurmctld") is None and shutil.which("apt-get") is None:
        return "no slurmctld and no apt-get to install it"
    conf = Path("/etc/slurm/slurm.conf")
    if conf.exists() and SLURM_MARK not in conf.read_text(errors="replace"):
        return "a system SLURM is configured here (/etc/slurm/slurm.conf): not replacing it"
    return None


@pytest.fixture(scope="session")
def slurm_reason() -> str | None:
    """:func:`slurm_unavailable` (None: tests/slurm/run.sh can run here)."""
    return slurm_unavailable()


@pytest.fixture(scope="session")
def slurm_smoke_run(pipeline_run, tmp_path_factory):
    """The smoke workflow run once a session through workflow/profiles/slurm on a
    single-node cluster started by tests/slurm/run.sh, which also compares its tables
    with the session's local smoke run: (work dir, CompletedProcess of the script).
    Skips, saying why, where the script cannot run."""
    why = slurm_unavailable()
    if why is not None:
        pytest.skip(why)
    local, _ = pipeline_run("config/smoke.yaml")

    def make(parent: Path) -> dict:
        work = parent / "work"
        env = dict(os.environ, **OTHER_CPU_ENV)  # every SLURM job inherits it (--export=ALL)
        env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
        env["STO_PYTHON"] = sys.executable
        env["STO_SLURM_WORKDIR"] = str(work)
        proc = subprocess.Popen(
            ["bash", str(SLURM_SCRIPT), str(local)],
            cwd=REPO,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        try:
            out, err = proc.communicate(timeout=SLURM_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            # SIGTERM to the script's process group, not subprocess.run's SIGKILL of the
            # script alone: Snakemake cancels its SLURM jobs, and the script's trap stops
            # the daemons it started (by process id) before it exits
            os.killpg(proc.pid, signal.SIGTERM)
            out, err = proc.communicate(timeout=120)
            err += f"\ntests/slurm/run.sh: stopped after {SLURM_TIMEOUT_S} s"
        return {
            "work": str(work),
            "args": proc.args,
            "returncode": proc.returncode,
            "stdout": out,
            "stderr": err,
        }

    r = run_once(shared_dir(tmp_path_factory), "slurm", make)
    res = subprocess.CompletedProcess(r["args"], r["returncode"], r["stdout"], r["stderr"])
    return Path(r["work"]), res
