"""The paper's qualitative claims (Figs 4, 10, 13) on the sweep tables (config/ci.yaml)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import sto


def curve(sweeps, mu, us_max):
    s = sweeps[(sweeps.mu == mu) & (sweeps.us_max == us_max) & (sweeps.ue_max == 1.0)]
    return s.sort_values("D").set_index("D")


def test_every_sweep_point_is_certified(sweeps):
    bad = sweeps[~sweeps.converged.astype(bool)]
    assert bad.empty, bad[["mu", "us_max", "D", "tf", "status"]]


@pytest.mark.parametrize(
    "lo,hi,regime",
    [
        (0.1, 1.4, "one_switch"),
        (1.5, 2.0, "two_shoulder"),
        (2.1, 2.6, "singular"),
        (2.7, 4.0, "symmetric"),
    ],
)
def test_four_regimes_of_fig4(sweeps, lo, hi, regime):
    """mu = 1: one switch per control to 1.4, two shoulder switches 1.5-2.0, a singular
    shoulder arc 2.1-2.6, symmetric from 2.7 on."""
    c = curve(sweeps, 1.0, 1.0)
    part = c[(c.index >= lo - 1e-9) & (c.index <= hi + 1e-9)]
    assert len(part) >= 2
    assert set(part.regime) == {regime}, part.regime.to_dict()


def test_tf_decreases_with_D_for_symmetric_maneuvers(sweeps):
    """'at these large distances, the final times actually decrease' (3.09 at 2.7 to 2.91
    at 3.9)."""
    c = curve(sweeps, 1.0, 1.0)
    part = c[(c.index >= 2.7) & (c.index <= 3.9 + 1e-9)].tf
    assert np.all(np.diff(part.to_numpy()) < 0)


def test_larger_tip_mass_is_about_20_percent_slower(sweeps):
    """Fig. 10: 'about 20% higher'; on average 15-30% over the sweep."""
    c1, c2 = curve(sweeps, 1.0, 1.0), curve(sweeps, 2.0, 1.0)
    ratio = (c2.tf / c1.tf).dropna()
    assert len(ratio) >= 10
    assert 1.15 <= ratio.mean() <= 1.30
    assert np.all(ratio > 1.0)


def test_weak_shoulder_is_only_about_5_percent_slower_up_to_3p7(sweeps):
    """Fig. 13: us_max = 0.5 within 0-10% of us_max = 1 for D <= 3.7, considerably higher
    above 3.8."""
    c1, ch = curve(sweeps, 1.0, 1.0), curve(sweeps, 1.0, 0.5)
    ratio = (ch.tf / c1.tf).dropna()
    low = ratio[ratio.index <= 3.7 + 1e-9]
    assert np.all((low >= 1.0) & (low <= 1.10))
    high = ratio[ratio.index >= 3.8 - 1e-9]
    assert high.max() > 1.10


def test_halving_both_bounds_scales_tf_by_sqrt2(sweeps):
    """The exact identity: tf(us/2, ue/2) = sqrt(2) tf(us, ue), on sweep points."""
    c = curve(sweeps, 1.0, 1.0)
    for D in (0.6, 1.4, 3.0):
        rec = c.loc[D]
        arm = sto.TwoLinkArm(1.0, 0.5, 0.5)
        r = math.sqrt(2.0)
        g = sto.Guess(
            ts=[t * r for t in rec.ts],
            te=[t * r for t in rec.te],
            tf=rec.tf * r,
            theta_e0=rec.theta_e0,
            us0=int(rec.us0),
            ue0=int(rec.ue0),
        )
        half = sto.solve(sto.GivenDistance(arm, D), g)
        assert half.converged
        assert half.tf == pytest.approx(r * rec.tf, rel=1e-8)
