"""Every printed number of the paper against the pipeline's tables (config/ci.yaml).

One test per row of ``data/published_values.csv``. Tolerance: the paper prints two
decimals, so 0.01 on tf, theta_e0 and the switch times (canonical form). The cases where
a printed number is not reproduced to that tolerance are listed below with the evidence;
they are checked against the documented discrepancy, never skipped.
"""

from __future__ import annotations

import csv
import filecmp
import hashlib
from pathlib import Path

import pytest

from sto.core.status import is_extremal

DATA = Path(__file__).parent / "data" / "published_values.csv"
ROWS = list(csv.DictReader(DATA.open()))
PRINTED_TOL = 0.01

# figure -> why some of its printed switch times are not compared one by one
SWITCHES_NOT_COMPARED = {
    "7": "singular shoulder arc: the number of switches is not unique (paper: ~1% in tf)",
    "12": "H_us ~ 1e-3 over the middle third: the solve ends on another shoulder structure "
    "with the printed tf and theta_e0 (tests/unit/test_paper_cases.py)",
    "15conv": "the printed structure (1 shoulder, 2 elbow switches) is a stationary point "
    "that fails Eq. (21) near tf; the certified minimum adds a short shoulder pulse before "
    "tf (tf 3.4513 vs printed 3.45; sto.paper.fig15)",
}
# (figure, control, index) -> printed value we do not reproduce to 0.01; ours sits at tf/2
# exactly (symmetric optimum, certified), the printed one 0.017 / 0.022 away
SWITCH_DEVIATIONS = {("9", "ts", 1): 0.03, ("14", "te", 1): 0.03}
# Fig. 3: ours are 3.9997 and 2.9588 against the printed 3.99 and 2.95 (truncated?):
# inside 0.01, and never below the printed value
ABOVE_PRINTED = {"3a", "3b"}


def times(s: str) -> list[float]:
    return [float(v) for v in s.split(";")] if s.strip() else []


# sha256 of shared/paper/published_values.csv, the paper's printed numbers (read 2026-12-15);
# a fresh clone has no shared/ beside it, so the copies are checked against this, always
PUBLISHED_SHA256 = "bea2ab8d0dd8e4a7a46fd996c483088396f51a5c5c9e0abbd1d699fc4533192f"


def test_copy_of_the_published_table_is_verbatim():
    packaged = Path(__file__).resolve().parents[2] / "src" / "sto" / "data" / DATA.name
    assert filecmp.cmp(DATA, packaged, shallow=False)
    assert hashlib.sha256(DATA.read_bytes()).hexdigest() == PUBLISHED_SHA256


@pytest.mark.parametrize("row", ROWS, ids=[r["figure"] for r in ROWS])
def test_printed_row(cases, row):
    fig = row["figure"]
    assert fig in cases.index, f"figure {fig} missing from results/cases.parquet"
    rec = cases.loc[fig]
    assert is_extremal(rec["status"]), rec["status"]
    tf = float(row["tf"])
    assert rec["tf"] == pytest.approx(tf, abs=PRINTED_TOL)
    if fig in ABOVE_PRINTED:
        assert rec["tf"] > tf
    if row["the0_rad"].strip() and row["problem"] == "given_distance":
        assert rec["theta_e0"] == pytest.approx(float(row["the0_rad"]), abs=PRINTED_TOL)
    if fig in SWITCHES_NOT_COMPARED:
        return
    for control in ("ts", "te"):
        printed = times(row[control])
        if not printed:
            continue
        ours = list(rec[control])
        assert len(ours) == len(printed), (control, ours, printed)
        for j, (a, b) in enumerate(zip(ours, printed, strict=True)):
            tol = SWITCH_DEVIATIONS.get((fig, control, j), PRINTED_TOL)
            assert a == pytest.approx(b, abs=tol), (control, j)


@pytest.mark.parametrize("row", ROWS, ids=[r["figure"] for r in ROWS])
def test_printed_row_found_without_the_papers_guesses(cases, row):
    """Issue 9, the second column: the search without the printed values (``sto case``
    solves it separately from the labelled printed warm start) reaches the record's tf,
    and so the printed tf."""
    rec = cases.loc[row["figure"]]
    assert bool(rec["found_without_printed"]), (rec["tf_no_guess"], rec["tf"])
    assert rec["tf_no_guess"] <= rec["tf"] * (1 + 1e-6)
    if "suboptimal" not in row["note"]:
        assert rec["tf_no_guess"] == pytest.approx(float(row["tf"]), abs=PRINTED_TOL)
