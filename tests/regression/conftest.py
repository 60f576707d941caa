"""The regression tests read the tables of one CI-sized pipeline run (config/ci.yaml)."""

from __future__ import annotations

import pandas as pd
import pytest

CI_CONFIG = "config/ci.yaml"


@pytest.fixture(scope="session")
def ci_run(pipeline_run):
    work, _ = pipeline_run(CI_CONFIG)
    return work


@pytest.fixture(scope="session")
def cases(ci_run) -> pd.DataFrame:
    return pd.read_parquet(ci_run / "results" / "cases.parquet").set_index("figure")


@pytest.fixture(scope="session")
def sweeps(ci_run) -> pd.DataFrame:
    return pd.read_parquet(ci_run / "results" / "sweeps.parquet")
