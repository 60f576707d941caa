"""Shared fixtures: the paper's printed cases, solved once per session."""

from __future__ import annotations

import pytest

import sto
from sto.published import published_case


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
