"""Wall time of the full paper run, ``snakemake -j2`` from a fresh copy (issue 9).

The workflow (Snakefile, config, workflow) is copied into a temporary directory and
``snakemake -j<jobs>`` builds everything there (the package is the installed one; the
compiled audit solver in ``~/.cache/sto`` is reused where it exists, as on a user's second
run). Reported:

- the wall time and the CPU time of Snakemake and its jobs (``resource.getrusage`` of the
  children);
- the job seconds per rule, each job counted once (Snakemake writes one metadata file per
  output file, so they are deduplicated by ``job_hash``), the span from the first job's
  start to the last job's end, and the two-core floor (job seconds / jobs);
- a calibration before and after the run: eight no-guess solves at D = 1 in one process
  alone (:data:`bench_atlas.CEILING_CODE`). This machine runs at two speeds about 1.5-2x
  apart for minutes at a time; a run is comparable with another only when their
  calibrations agree.

    python benchmarks/bench_pipeline.py [--jobs 2] [--configfile config/config.yaml]
        [--keep] [--write]

``--write`` replaces the section of benchmarks/RESULTS.md between the bench_pipeline markers.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_atlas import calibration, write_section  # noqa: E402 (the same workload)

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).resolve().parent / "RESULTS.md"
BEGIN = "<!-- bench_pipeline: begin -->"
END = "<!-- bench_pipeline: end -->"
TARGET_S = 300.0  # issue 9: <= 5 min


def job_seconds(work: Path) -> tuple[dict, dict, float]:
    """Per rule (job seconds, jobs) from Snakemake's metadata, each job once, and the span
    from the first start to the last end."""
    jobs = {}
    for f in (work / ".snakemake" / "metadata").glob("*"):
        try:
            d = json.loads(f.read_text())
        except (OSError, ValueError):
            continue
        if d.get("rule") and d.get("starttime") and d.get("endtime"):
            jobs[(d["rule"], d.get("job_hash"))] = (float(d["starttime"]), float(d["endtime"]))
    secs, count = collections.defaultdict(float), collections.Counter()
    for (rule, _), (s, e) in jobs.items():
        secs[rule] += e - s
        count[rule] += 1
    span = max(e for _, e in jobs.values()) - min(s for s, _ in jobs.values()) if jobs else 0.0
    return dict(secs), dict(count), span


def run(configfile: str, jobs: int) -> dict:
    """One ``snakemake -j<jobs>`` in a fresh copy; returns the measurements."""
    work = Path(tempfile.mkdtemp(prefix=f"sto-bench-pipeline-j{jobs}-"))
    for name in ("Snakefile", "config", "workflow"):
        src = ROOT / name
        (shutil.copytree if src.is_dir() else shutil.copy2)(src, work / name)
    env = dict(os.environ, MPLBACKEND="Agg")
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    cmd = [sys.executable, "-m", "snakemake", f"-j{jobs}", "--quiet"]
    if configfile:
        cmd += ["--configfile", configfile]
    cal0, load0 = calibration(), os.getloadavg()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    res = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if res.returncode != 0:
        sys.exit(f"snakemake -j{jobs} failed in {work}:\n{res.stderr[-3000:]}")
    load1, cal1 = os.getloadavg(), calibration()
    secs, count, span = job_seconds(work)
    return {
        "work": work,
        "wall": wall,
        "cpu": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
        "secs": secs,
        "count": count,
        "span": span,
        "calibration": (cal0, cal1),
        "load": (load0[0], load1[0]),
        "jobs": jobs,
    }


def markdown(m: dict, configfile: str) -> str:
    total = sum(m["secs"].values())
    rules = sorted(m["secs"], key=lambda r: -m["secs"][r])
    lines = [
        f"## Full paper run (`benchmarks/bench_pipeline.py --jobs {m['jobs']}`)",
        "",
        f"Date {time.strftime('%Y-%m-%d %H:%M')}; {platform.machine()}, {os.cpu_count()} "
        f"cores, python {platform.python_version()}. Fresh copy of the workflow, "
        f"`snakemake -j{m['jobs']}`{' --configfile ' + configfile if configfile else ''}; "
        "the compiled audit solver reused from `~/.cache/sto` where it was there.",
        "",
        f"- wall **{m['wall']:.0f} s ({m['wall'] / 60:.1f} min)**; target <= "
        f"{TARGET_S:.0f} s: **{'met' if m['wall'] <= TARGET_S else 'not met'}**",
        f"- CPU of Snakemake and its jobs {m['cpu']:.0f} s; {total:.0f} job seconds in "
        f"{sum(m['count'].values())} jobs (each once); span {m['span']:.0f} s, floor "
        f"{total / m['jobs']:.0f} s",
        f"- calibration (eight no-guess solves at D = 1, one process alone) before "
        f"{m['calibration'][0]:.2f} s, after {m['calibration'][1]:.2f} s; load average "
        f"before {m['load'][0]:.1f}, after {m['load'][1]:.1f}",
        "",
        "| rule | jobs | job seconds |",
        "|---|---|---|",
    ]
    lines += [f"| {r} | {m['count'][r]} | {m['secs'][r]:.1f} |" for r in rules]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=2, help="snakemake -j (default 2)")
    ap.add_argument("--configfile", default="", help="default: the Snakefile's config")
    ap.add_argument("--keep", action="store_true", help="keep the work directory")
    ap.add_argument("--write", action="store_true", help="write the section of RESULTS.md")
    a = ap.parse_args(argv)
    m = run(a.configfile, a.jobs)
    text = markdown(m, a.configfile)
    print(text)
    if a.write:
        write_section(text, RESULTS, BEGIN, END)
    if a.keep:
        print(f"kept {m['work']}", file=sys.stderr)
    else:
        shutil.rmtree(m["work"], ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
