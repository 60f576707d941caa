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


def _write(work: Path, tf: float, seconds: float, ts=(1.0, 2.0)) -> Path:
    (work / "results").mkdir(parents=True)
    for name in compare_tables.TABLES:
        t = pa.table({"tf": [tf], "seconds": [seconds], "ts": [list(ts)], "status": ["converged"]})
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
    assert len(diffs) == len(compare_tables.TABLES) and diffs[0].startswith("cases[0].tf")
    assert compare_tables.compare(a, c)[0].startswith("cases[0].ts")
    assert compare_tables.main([str(a), str(b)]) == 1
