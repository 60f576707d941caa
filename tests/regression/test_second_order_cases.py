"""Second-order verdicts of the pipeline's tables (issue 13): the status words and the
smallest reduced-Hessian eigenvalue, as written by ``sto case`` and ``sto sweep``."""

from __future__ import annotations

from sto.core.status import EXTREMAL_STATUSES, NOT_CONVERGED


def test_figs_11_and_12_are_strict_local_minima(cases):
    """The paper's two competing trajectories at mu = 2, D = 3.8: Fig. 11 (the printed
    suboptimal one, three shoulder switches) and Fig. 12 (the global search's optimum,
    five shoulder switches) both satisfy the SSC."""
    for fig in ("11", "12"):
        row = cases.loc[fig]
        assert row["status"] == "strict local minimum", (fig, row["status"])
        assert row["ssc"] == "holds" and row["ssc_min_eigenvalue"] > 0
    assert cases.loc["12", "tf"] < cases.loc["11", "tf"]


def test_status_words_are_the_documented_ones(cases, sweeps):
    for df in (cases, sweeps):
        for s in df["status"]:
            assert s in EXTREMAL_STATUSES or s.startswith(f"{NOT_CONVERGED}: "), s
        strict = df["status"].eq("strict local minimum")
        assert (df.loc[strict, "ssc"] == "holds").all()
        assert df["converged"].equals(df["status"].isin(EXTREMAL_STATUSES))
