"""The regression tests read the tables of one CI-sized pipeline run (config/ci.yaml).

The run builds only what they read, the cases and sweeps tables, and what those depend on
(seeds, cases, sweeps, their linking and audit); every other rule is run end to end by the
smoke runs (tests/e2e), and the figures, cross-check and report of this config by
``snakemake -j2 --configfile config/ci.yaml``.
"""

from __future__ import annotations

import pandas as pd
import pytest

CI_CONFIG = "config/ci.yaml"
CI_TARGETS = ("results/cases.parquet", "results/sweeps.parquet")


@pytest.fixture(scope="session")
def ci_run(pipeline_run):
    work, _ = pipeline_run(CI_CONFIG, CI_TARGETS)
    return work


@pytest.fixture(scope="session")
def cases(ci_run) -> pd.DataFrame:
    return pd.read_parquet(ci_run / "results" / "cases.parquet").set_index("figure")


@pytest.fixture(scope="session")
def sweeps(ci_run) -> pd.DataFrame:
    return pd.read_parquet(ci_run / "results" / "sweeps.parquet")
