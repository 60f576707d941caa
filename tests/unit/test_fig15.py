"""Fig. 15: the identified case reproduces both printed rows (sto.paper.fig15).

The identification (module docstring of :mod:`sto.paper.fig15`): mu = 1, us_max = ue_max = 1,
stretched start, (0, 0) -> (45 deg, -360 deg) for the optimum and (45 deg, 0 deg) for the
"conventional" trajectory. The bounds below are the mismatches found there (0.0081 and
0.0034), rounded up; the runner-up misses by 0.32.
"""

from __future__ import annotations

import pytest

from sto.paper.fig15 import PRINTED_CONV, PRINTED_OPT, identify_fig15, mismatch

OPT_MISMATCH = 0.009  # found 0.0081, all of it te1 (printed 1.69 != tf/2, see the docstring)
CONV_MISMATCH = 0.004  # found 0.0034
ROUNDING = 0.005  # two printed decimals


@pytest.fixture(scope="module")
def fig15():
    return identify_fig15()


def test_optimal_row_reproduced(fig15):
    opt = fig15["opt"]
    assert opt["status"] == "strict local minimum"
    assert (len(opt["ts"]), len(opt["te"])) == (3, 1)
    assert fig15["match"]["opt"] <= OPT_MISMATCH
    assert fig15["match"]["opt_without_te1"] <= ROUNDING
    assert opt["tf"] == pytest.approx(PRINTED_OPT["tf"], abs=ROUNDING)
    # the warm-started optimum is the global search's, and it winds the elbow once
    assert fig15["search"]["opt_tf"] == pytest.approx(opt["tf"], abs=1e-6)
    assert opt["elbow_travel_deg"] == pytest.approx(360.0, abs=0.5)


def test_conventional_row_reproduced(fig15):
    conv = fig15["conv"]
    assert (len(conv["ts"]), len(conv["te"])) == (1, 2)
    assert fig15["match"]["conv"] <= CONV_MISMATCH
    assert conv["tf"] == pytest.approx(PRINTED_CONV["tf"], abs=ROUNDING)
    assert "theta_e(tf) = theta_e(0)" in conv["restriction"]


def test_conventional_is_slower_and_does_not_turn_the_elbow(fig15):
    opt, conv, cert = fig15["opt"], fig15["conv"], fig15["conv_certified"]
    assert conv["tf"] > opt["tf"]
    assert conv["elbow_travel_deg"] < 360.0
    # the certified no-winding minimum (an extra end pulse) is as slow, to 0.002
    assert cert["status"] == "strict local minimum"
    assert cert["elbow_travel_deg"] < 360.0
    assert opt["tf"] < cert["tf"] <= conv["tf"]
    assert conv["tf"] - cert["tf"] < 0.002


def test_runner_up_is_clearly_worse(fig15):
    runner = fig15["runner_up"]
    assert runner["mismatch"] > 30 * fig15["match"]["max"]
    assert all(c["mismatch"] >= runner["mismatch"] for c in fig15["candidates"])
    # its "optimal" row is a slow local minimum of its problem
    assert runner["global_optimum_tf"] < runner["opt"]["tf"] - 0.3
    assert isinstance(fig15["certainty"], str) and fig15["certainty"]


def test_mismatch_images():
    rows = PRINTED_CONV
    assert mismatch(rows["tf"], rows["ts"], rows["te"], rows)["max"] == 0.0
    tf = rows["tf"]
    rev = mismatch(tf, [tf - 1.73], [tf - 2.44, tf - 0.35], rows)
    assert rev["image"] == "reversal" and rev["max"] == pytest.approx(0.0, abs=1e-12)
    other = mismatch(3.0, [1.0, 2.0], [1.0], rows)
    assert not other["structure_matches"] and other["max"] == pytest.approx(0.45)
