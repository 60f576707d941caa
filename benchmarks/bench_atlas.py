"""Wall time of the regime atlas (``snakemake --configfile ... atlas``) with -j1 and -j2.

Each run starts in a fresh copy of the workflow (Snakefile, config, workflow) in a temporary
directory, so nothing is reused; ``--jobs 2`` alone times the full atlas, ``--jobs 1 2`` the
scaling (same config, one run each). From the row jobs' logs of the last run
(``logs/atlas/<name>/row*.log``; the tables hold no wall time): the per-point solve time
(the solve that produced each point: median, max) and the row jobs' wall times. Prints
a Markdown section and writes it to ``benchmarks/RESULTS.md`` (between its own markers;
other sections kept).

    python benchmarks/bench_atlas.py --configfile config/atlas.yaml --jobs 2
    python benchmarks/bench_atlas.py --configfile benchmarks/atlas_scaling.yaml --jobs 1 2
    python benchmarks/bench_atlas.py --jobs 2 --after results/sweeps.parquet
    python benchmarks/bench_atlas.py --summarize WORKDIR   # solve times of a finished run

``--jobs 1 2 1 2`` interleaves the runs: this machine changes speed for minutes at a
time, so the scaling is the ratio of the median walls, with each run's calibration (the
reference workload of :data:`CEILING_CODE` alone, just before it) beside it.

``--after TARGET``: first build TARGET in the fresh copy, untimed (``results/sweeps.parquet``:
the three sweeps the atlas report compares its rows with, as a user has them after the
paper run), then time the atlas alone.

The machine may be shared: the load average before and after each run is recorded with it.
With ``--jobs 1 2`` the machine's own ceiling is measured too (:func:`pair_ceiling`): two
CPU-bound solver processes side by side each run slower than one alone (shared caches,
memory bandwidth, SMT siblings), so -j2 cannot beat 2 x (one alone) / (one of a pair).
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).resolve().parent / "RESULTS.md"
BEGIN = "<!-- bench_atlas: begin -->"
END = "<!-- bench_atlas: end -->"


def run(configfile: str, jobs: int, after: str | None = None) -> tuple[float, Path, tuple, tuple]:
    """One ``snakemake -j<jobs> --configfile <configfile> atlas`` in a fresh copy
    (``after``: a target built there first, untimed).

    Returns
    -------
    (wall seconds, work directory, load average before, load average after)
    """
    work = Path(tempfile.mkdtemp(prefix=f"sto-bench-atlas-j{jobs}-"))
    for name in ("Snakefile", "config", "workflow"):
        src = ROOT / name
        (shutil.copytree if src.is_dir() else shutil.copy2)(src, work / name)
    cfg = work / Path(configfile).name
    shutil.copy2(ROOT / configfile, cfg)
    env = dict(os.environ, MPLBACKEND="Agg")
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")

    def snakemake(target: str) -> None:
        res = subprocess.run(
            [sys.executable, "-m", "snakemake", f"-j{jobs}", "--configfile", str(cfg)]
            + ["--quiet", "--", target],
            cwd=work,
            env=env,
            capture_output=True,
            text=True,
        )
        if res.returncode != 0:
            sys.exit(f"snakemake -j{jobs} {target} failed:\n{res.stderr[-3000:]}")

    if after:
        snakemake(after)
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    snakemake("atlas")
    wall = time.perf_counter() - t0
    return wall, work, load0, os.getloadavg()


CEILING_CODE = """
import time, sto
p = sto.GivenDistance(sto.TwoLinkArm(), 1.0)
sto.solve(p)
t = time.perf_counter()
for _ in range(8):
    sto.solve(p)
print(time.perf_counter() - t)
"""


def calibration() -> float:
    """Seconds of the reference workload (:data:`CEILING_CODE`) in one process alone."""
    out = subprocess.run([sys.executable, "-c", CEILING_CODE], capture_output=True, text=True)
    return float(out.stdout)


def pair_ceiling(repeat: int = 3) -> tuple[float, float, float]:
    """The -j2 / -j1 ceiling of this machine: eight no-guess solves (D = 1) in one process
    alone and in two processes at once, alternated ``repeat`` times. Returns (median
    seconds alone, median seconds of one of a pair, ceiling 2 x alone / pair)."""
    cmd = [sys.executable, "-c", CEILING_CODE]
    alone, pair = [], []
    for _ in range(repeat):
        alone.append(float(subprocess.run(cmd, capture_output=True, text=True).stdout))
        procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True) for _ in range(2)]
        pair += [float(p.communicate()[0]) for p in procs]
    a, b = float(pd.Series(alone).median()), float(pd.Series(pair).median())
    return a, b, 2.0 * a / b


POINT_LINE = re.compile(r"D = [-\d.e+]+: tf = .* solved in ([\d.]+) s$")
ROW_LINE = re.compile(r"sweep mu = .*: \d+ points in ([\d.]+) s$")


def point_times(work: Path) -> pd.DataFrame:
    """Per atlas: points, median and max solve seconds per point, median and max row job
    seconds, read from the row logs (lines of :func:`sto.arm.sweep.sweep`)."""
    rows = []
    for d in sorted((work / "logs" / "atlas").glob("*")):
        solve_s, row_s = [], []
        for log in sorted(d.glob("row*.log")):
            for line in log.read_text().splitlines():
                if m := POINT_LINE.search(line):
                    solve_s.append(float(m.group(1)))
                elif m := ROW_LINE.search(line):
                    row_s.append(float(m.group(1)))
        if not solve_s:
            continue
        rows.append(
            {
                "atlas": d.name,
                "points": len(solve_s),
                "median solve s": float(pd.Series(solve_s).median()),
                "max solve s": max(solve_s),
                "median row job s": float(pd.Series(row_s).median()) if row_s else float("nan"),
                "max row job s": max(row_s, default=float("nan")),
            }
        )
    return pd.DataFrame(rows)


def _markdown(df: pd.DataFrame) -> str:
    cells = [[f"{v:.3f}" if isinstance(v, float) else str(v) for v in r] for r in df.values]
    out = ["| " + " | ".join(df.columns) + " |", "|" + "---|" * len(df.columns)]
    return "\n".join(out + ["| " + " | ".join(r) + " |" for r in cells])


def write_section(text: str, path: Path = RESULTS, begin: str = BEGIN, end: str = END) -> None:
    """Replace a benchmark's section of RESULTS.md, between the markers ``begin`` and
    ``end`` (default this one's), or append it; keep the rest."""
    old = path.read_text() if path.exists() else ""
    block = f"{begin}\n{text.rstrip()}\n{end}\n"
    if begin in old and end in old:
        head, _, rest = old.partition(begin)
        _, _, tail = rest.partition(end)
        path.write_text(head + block + tail.lstrip("\n"))
    else:
        path.write_text(old.rstrip("\n") + "\n\n" + block)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--configfile", default="config/atlas.yaml")
    ap.add_argument("--jobs", type=int, nargs="+", default=[2])
    ap.add_argument(
        "--after", metavar="TARGET", help="build TARGET first, untimed (results/sweeps.parquet)"
    )
    ap.add_argument("--no-write", action="store_true")
    ap.add_argument("--keep", action="store_true", help="keep the work directories")
    ap.add_argument("--summarize", metavar="DIR", help="only the solve times of a finished run")
    a = ap.parse_args(argv)
    if a.summarize:
        print(_markdown(point_times(Path(a.summarize))))
        return 0
    walls: dict[int, list[float]] = {}
    last = None
    lines = []
    for j in a.jobs:
        cal = calibration()
        wall, work, l0, l1 = run(a.configfile, j, a.after)
        walls.setdefault(j, []).append(wall)
        lines.append(
            f"- `-j{j}`: {wall:.0f} s wall ({wall / 60:.1f} min); calibration before "
            f"{cal:.2f} s; load average before {l0[0]:.1f}, after {l1[0]:.1f} (1 min)"
        )
        if last is not None and not a.keep:
            shutil.rmtree(last, ignore_errors=True)
        last = work
    times = point_times(last)
    reuse = f", timed after `{a.after}` was built there, untimed" if a.after else ", nothing reused"
    head = (
        f"## Regime atlas (`benchmarks/bench_atlas.py --configfile {a.configfile} "
        f"--jobs {' '.join(map(str, a.jobs))}{' --after ' + a.after if a.after else ''}`)\n\n"
        f"Date {time.strftime('%Y-%m-%d %H:%M')}; {platform.node()} {platform.machine()}, "
        f"{os.cpu_count()} cores, python {platform.python_version()}. Fresh copy of the "
        f"workflow per run, target `atlas`" + reuse + "."
    )
    body = [head, "", *lines]
    if 1 in walls and 2 in walls:
        w1, w2 = float(pd.Series(walls[1]).median()), float(pd.Series(walls[2]).median())
        many = len(walls[1]) > 1 or len(walls[2]) > 1
        body.append(f"- scaling -j1 / -j2{' (medians)' if many else ''}: {w1 / w2:.2f}x")
        alone, paired, ceiling = pair_ceiling()
        body.append(
            f"- this machine's ceiling: a solver process alone {alone:.2f} s, one of two "
            f"side by side {paired:.2f} s (medians of 3): -j2 can be at most {ceiling:.2f}x -j1"
        )
    body += ["", _markdown(times)]
    text = "\n".join(body)
    print(text)
    if not a.no_write:
        write_section(text)
    if not a.keep:
        shutil.rmtree(last, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
