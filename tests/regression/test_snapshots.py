"""Snapshots of our own tables (pytest-regressions). Regenerate only in a commit that says
why: ``pytest tests/regression/test_snapshots.py --force-regen``.

Tolerances come from the solver, not pytest-regressions' defaults: a certified solution
has |Psi| <= 1e-8 and the RK4 grid moves tf by ~1e-9, so regular points are compared to
TF_TOL = 1e-6. Singular points (bang-bang approximations of a singular arc) depend on how
many switches the search settles on, ~1e-4 of tf: SINGULAR_TF_TOL = 2e-3.
"""

from __future__ import annotations

import numpy as np

TF_TOL = 1e-6
THETA_TOL = 1e-5
SINGULAR_TF_TOL = 2e-3


def test_cases_snapshot(cases, num_regression):
    c = cases.sort_index()
    regular = ~c.regime.eq("singular")
    num_regression.check(
        {
            "tf_regular": c.tf.where(regular, np.nan).to_numpy(),
            "tf_singular": c.tf.where(~regular, np.nan).to_numpy(),
            "n_ts_regular": c.n_ts.where(regular, -1).to_numpy(),
            "n_te": c.n_te.to_numpy(),
        },
        default_tolerance={"atol": 0, "rtol": 0},
        tolerances={"tf_regular": {"atol": TF_TOL}, "tf_singular": {"atol": SINGULAR_TF_TOL}},
    )


def test_sweeps_snapshot(sweeps, num_regression):
    s = sweeps.sort_values(["mu", "us_max", "ue_max", "D"])
    regular = ~s.regime.eq("singular")
    num_regression.check(
        {
            "mu": s.mu.to_numpy(),
            "us_max": s.us_max.to_numpy(),
            "D": s.D.to_numpy(),
            "tf_regular": s.tf.where(regular, np.nan).to_numpy(),
            "tf_singular": s.tf.where(~regular, np.nan).to_numpy(),
            "theta_e0_regular": s.theta_e0.where(regular, np.nan).to_numpy(),
        },
        default_tolerance={"atol": 0, "rtol": 0},
        tolerances={
            "tf_regular": {"atol": TF_TOL},
            "tf_singular": {"atol": SINGULAR_TF_TOL},
            "theta_e0_regular": {"atol": THETA_TOL},
        },
    )
