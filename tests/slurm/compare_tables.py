"""Do two runs of the workflow give the same tables? ``compare_tables.py REF_DIR OTHER_DIR``.

Compares the tables of :data:`TABLES` that the reference directory holds (the paper's
``results/{cases,sweeps,crosscheck}.parquet``; the robots workflow's
``results/robots.parquet``, its move histories and the regime map's two tables) with the
other directory's, row by row: each must exist there too, and every column but the wall
times (names containing ``seconds``) must agree, numbers within
:data:`RTOL` (switch times within :data:`SWITCH_RTOL`): the same solutions to well below
their accuracy (RK4, ~1e-9 in tf), not the same last digits (the suite's SLURM run emulates
another CPU, tests/conftest.py ``OTHER_CPU_ENV``, whose BLAS kernel and numba target round
differently by ~1e-15).
Exit 0 when they agree, 1 with one line per difference.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

#: the tables compared, as patterns under results/ (those the reference run made)
TABLES = (
    "cases.parquet",
    "sweeps.parquet",
    "crosscheck.parquet",
    "robots.parquet",
    "robots/histories/*.parquet",
    "robots_map.parquet",
    "robots_map_boundaries.parquet",
)
RTOL = 1e-9  # relative, and absolute for values near zero
# Switch times are determined less sharply than tf: Newton-KKT stops on its KKT residual
# (~1e-9), and a switch time moves by about residual / curvature, the curvature down to
# the smallest reduced-Hessian eigenvalue, ~1e-3 of tf's scale on a singular arc's
# bang-bang approximation (mu = 1, D = 2.6: 8.2e-4); two CPUs' 11-switch approximations
# there differ by up to 5e-9 in their switch times, with tf equal to 1e-13
SWITCH_RTOL = 1e-6
# (the robots' and the map's switch lists and the map's free initial angles likewise)
SWITCH_COLUMNS = ("ts", "te", "switches", "free0")
SKIP = "seconds"  # wall-time columns differ between any two runs


def _same(a, b, rtol: float = RTOL) -> bool:
    if isinstance(a, float) or isinstance(b, float):
        if a is None or b is None:
            return a is b
        return bool(np.isclose(a, b, rtol=rtol, atol=rtol, equal_nan=True))
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y, rtol) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k], rtol) for k in a)
    return a == b


def tables(ref: Path) -> list[str]:
    """The tables of :data:`TABLES` in work directory ``ref``, as paths under results/."""
    found = []
    for pattern in TABLES:
        found += sorted(
            p.relative_to(ref / "results").as_posix() for p in (ref / "results").glob(pattern)
        )
    return found


def compare(ref: Path, other: Path) -> list[str]:
    """Differences between the tables of two work directories, one line each.

    Parameters
    ----------
    ref, other : Path
        Work directories; every table of :data:`TABLES` that ``ref/results`` holds must
        be in ``other/results`` too (at least one must be).

    Returns
    -------
    list of str
        Empty when every table agrees.
    """
    out = []
    names = tables(ref)
    if not names:
        return [f"{ref}/results: none of the tables {', '.join(TABLES)}"]
    for name in names:
        label = name.removesuffix(".parquet")
        if not (other / "results" / name).is_file():
            out.append(f"{label}: missing in {other}")
            continue
        a = pq.read_table(ref / "results" / name).to_pylist()
        b = pq.read_table(other / "results" / name).to_pylist()
        if len(a) != len(b):
            out.append(f"{label}: {len(a)} rows against {len(b)}")
            continue
        for i, (ra, rb) in enumerate(zip(a, b, strict=True)):
            for col in ra:
                rtol = SWITCH_RTOL if col in SWITCH_COLUMNS else RTOL
                if SKIP in col or _same(ra[col], rb.get(col), rtol):
                    continue
                out.append(f"{label}[{i}].{col}: {ra[col]!r} against {rb.get(col)!r}")
    return out


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__.splitlines()[0], file=sys.stderr)
        return 2
    diffs = compare(Path(argv[0]), Path(argv[1]))
    for line in diffs[:50]:
        print(line, file=sys.stderr)
    names = tables(Path(argv[0]))
    n = sum(pq.read_metadata(Path(argv[0]) / "results" / t).num_rows for t in names)
    shown = ", ".join(t.removesuffix(".parquet") for t in names)
    print(f"compare_tables: {n} rows of {shown}: {len(diffs)} differences")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
