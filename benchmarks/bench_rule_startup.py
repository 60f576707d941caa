"""What each rule's job pays at start-up against its work (issue 34, item 3).

For one job of every rule of a finished paper run (the work directory of
``bench_pipeline.py --keep``, or of any ``snakemake -j2`` run), the job's own shell command
(Snakemake's dry run with ``--forceall -p``) runs again in a copy of that directory, as
``python -X importtime -c 'sto.cli.main()' ARGS`` so that the interpreter reports every
module import as it happens. Reported per rule, medians of ``--repeat`` runs:

- ``wall``: the job's whole process;
- ``startup``: the interpreter's start (``python -c pass``, measured alone) plus the time
  of every top-level import of the run (``-X importtime``'s cumulative column; an import
  made late, in the middle of the work, counts too, since a batched job would pay it once);
- ``share``: startup / wall, and ``pipeline s``: startup x the rule's number of jobs in
  the run (what batching every job of the rule into one would save, at most).

A job longer than 10 s is run once.

    python benchmarks/bench_rule_startup.py WORKDIR [--configfile config/config.yaml]
        [--repeat 3] [--rules case seed ...]
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

LONG_S = 10.0  # a job longer than this is run once
ENTRY = "import sys; sys.argv[0] = 'sto'; from sto.cli import main; sys.exit(main())"


def commands(work: Path, configfile: str) -> dict[str, tuple[int, str]]:
    """rule -> (number of its jobs, the shell command of its first job)."""
    cmd = [sys.executable, "-m", "snakemake", "-n", "-p", "--forceall"]
    cmd += ["--configfile", configfile] if configfile else []
    out = subprocess.run(cmd, cwd=work, capture_output=True, text=True).stdout
    rules: dict[str, list[str]] = {}
    rule = None
    for line in out.splitlines():
        m = re.match(r"^(?:local)?rule (\w+):", line)
        if m:
            rule = m.group(1)
        elif line.startswith("Shell command: sto ") and rule:
            rules.setdefault(rule, []).append(line.removeprefix("Shell command: "))
    return {r: (len(c), c[0]) for r, c in rules.items()}


def import_seconds(stderr: str) -> float:
    """The sum of the top-level imports' cumulative times (microseconds in ``-X
    importtime``'s second column; a top-level import's name is not indented)."""
    total = 0
    for line in stderr.splitlines():
        m = re.match(r"import time:\s+\d+ \|\s+(\d+) \| (\S.*)$", line)
        if m and not m.group(2).startswith(" "):
            total += int(m.group(1))
    return total * 1e-6


def one(work: Path, shell: str) -> tuple[float, float] | None:
    """(wall, import seconds) of one run of the job's command in ``work``; None (and a
    line on stderr) where it fails."""
    words = shlex.split(shell.split(" 2> ")[0])
    env = dict(os.environ, MPLBACKEND="Agg")
    t0 = time.perf_counter()
    res = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", ENTRY, *words[1:]],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        tail = [ln for ln in res.stderr.splitlines() if not ln.startswith("import time:")]
        print(f"# {shell}: exit {res.returncode}: {' '.join(tail[-2:])}", file=sys.stderr)
        return None
    return wall, import_seconds(res.stderr)


def interpreter_start(repeat: int) -> float:
    """Median wall time of ``python -c pass``."""
    out = []
    for _ in range(repeat * 3):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "pass"], check=True)
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("workdir", type=Path, help="a finished run's work directory")
    ap.add_argument("--configfile", default="", help="the run's --configfile")
    ap.add_argument("--repeat", type=int, default=3, help="runs per rule (median)")
    ap.add_argument("--rules", nargs="*", default=(), help="only these rules (default all)")
    a = ap.parse_args(argv)
    scratch = Path(tempfile.mkdtemp(prefix="sto-bench-startup-")) / "work"
    shutil.copytree(a.workdir, scratch, symlinks=True, ignore=shutil.ignore_patterns(".snakemake"))
    base = interpreter_start(a.repeat)
    print(f"# python -c pass: {base * 1e3:.0f} ms; {time.strftime('%Y-%m-%d %H:%M')}")
    print(f"# load average {os.getloadavg()[0]:.1f}; medians of {a.repeat} runs a rule")
    print("| rule | jobs | wall s | startup s | share | pipeline s |")
    print("|---|---|---|---|---|---|")
    rows = []
    for rule, (n, shell) in sorted(commands(scratch, a.configfile).items()):
        if a.rules and rule not in a.rules:
            continue
        runs = [one(scratch, shell)]
        if runs[0] is None:
            continue
        if runs[0][0] < LONG_S:  # a long job is run once: its startup share is small
            runs += [one(scratch, shell) for _ in range(a.repeat - 1)]
        runs = [r for r in runs if r is not None]
        wall = statistics.median(r[0] for r in runs)
        start = base + statistics.median(r[1] for r in runs)
        rows.append((rule, n, wall, start))
    for rule, n, wall, start in sorted(rows, key=lambda r: -r[1] * r[3]):
        print(f"| {rule} | {n} | {wall:.2f} | {start:.2f} | {start / wall:.0%} | {n * start:.1f} |")
    total = sum(n * s for _, n, _, s in rows)
    print(f"# startup of every job of the run: {total:.0f} s of job time")
    return 0


if __name__ == "__main__":
    sys.exit(main())
