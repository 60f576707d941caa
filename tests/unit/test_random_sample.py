"""Issue 9: the no-guess search reaches the best minimum of a broad collocation
multistart on random configurations (the first points of the fixed sample of
benchmarks/bench_random.py, which runs the whole sample; seed there and here)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from bench_random import SEED, check_point, sample  # noqa: E402

POINTS = 2  # keep CI small; the benchmark runs 12


@pytest.mark.slow
@pytest.mark.parametrize("point", sample(POINTS, SEED), ids=lambda p: f"mu{p[0]}-us{p[1]}-D{p[3]}")
def test_no_guess_search_reaches_the_collocation_minimum(point):
    r = check_point(*point, N=60)
    assert r["certified"]
    assert r["reached"], r
