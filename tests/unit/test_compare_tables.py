"""tests/slurm/compare_tables.py: two runs' tables agree except for wall times."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

SCRIPT = Path(__file__).resolve().parents[1] / "slurm" / "compare_tables.py"
spec = importlib.util.spec_from_file_location("compare_tables", SCRIPT)
compare_tables = importlib.util.module_from_spec(spec)
spec.loader.exec_module(compare_tables)


PAPER = ("cases", "sweeps", "crosscheck")
ROBOTS = ("robots", "robots/histories/m", "robots_map", "robots_map_boundaries")


def _write(work: Path, tf: float, seconds: float, ts=(1.0, 2.0), names=PAPER) -> Path:
    for name in names:
        t = pa.table({"tf": [tf], "seconds": [seconds], "ts": [list(ts)], "status": ["converged"]})
        (work / "results" / name).parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(t, work / "results" / f"{name}.parquet")
    return work


def test_equal_tables_but_wall_times(tmp_path):
    a = _write(tmp_path / "a", 2.158859, 0.01)
    b = _write(tmp_path / "b", 2.158859 * (1 + 1e-12), 5.0)
    assert compare_tables.compare(a, b) == []
    assert compare_tables.main([str(a), str(b)]) == 0


def test_a_different_tf_or_switch_time_is_named(tmp_path):
    a = _write(tmp_path / "a", 2.158859, 0.01)
    b = _write(tmp_path / "b", 2.158860, 0.01)
    c = _write(tmp_path / "c", 2.158859, 0.01, ts=(1.0, 2.001))
    diffs = compare_tables.compare(a, b)
    assert len(diffs) == len(PAPER) and diffs[0].startswith("cases[0].tf")
    assert compare_tables.compare(a, c)[0].startswith("cases[0].ts")
    assert compare_tables.main([str(a), str(b)]) == 1


def test_the_robots_tables_are_compared_when_the_reference_has_them(tmp_path):
    """A robots run (config/robots_smoke.yaml): its tables, the move histories and the
    regime map's; a table of the reference missing in the other run is a difference."""
    a = _write(tmp_path / "a", 1.0, 0.01, names=ROBOTS)
    b = _write(tmp_path / "b", 1.0, 3.0, names=ROBOTS)
    assert compare_tables.tables(a) == [f"{n}.parquet" for n in ROBOTS]
    assert compare_tables.compare(a, b) == []
    (b / "results" / "robots_map.parquet").unlink()
    assert compare_tables.compare(a, b) == [f"robots_map: missing in {b}"]
    c = _write(tmp_path / "c", 1.0 + 1e-6, 0.01, names=ROBOTS)
    assert compare_tables.compare(a, c)[1].startswith("robots/histories/m[0].tf")
    assert compare_tables.compare(tmp_path / "none", a)[0].endswith(
        ", ".join(compare_tables.TABLES)
    )
