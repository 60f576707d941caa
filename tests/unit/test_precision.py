"""Figures drawn at the precision they can show (sto.paper.precision, issue 30): inputs
that differ in their last digits, as two CPUs compute them, give the same PDF bytes."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from sto.paper.figures import SAVE_METADATA, save_figure  # noqa: E402
from sto.paper.precision import quantum, round_to  # noqa: E402


def _figure(noise: float):
    rng = np.random.default_rng(7)
    x = np.linspace(0.0, 3.1, 200)
    y = np.sin(x) * (1.0 + noise * rng.standard_normal(x.size))
    fig, (a, b) = plt.subplots(1, 2)
    a.plot(x, y)
    a.step(x, np.sign(y - 0.5), where="pre")
    b.scatter(x[::10], y[::10] * 3.0)
    b.fill_between(x, y, 0.0, alpha=0.3)
    return fig


def test_last_digit_noise_does_not_reach_the_pdf(tmp_path):
    paths = []
    for k, noise in enumerate((0.0, 1e-13)):
        fig = _figure(noise)
        save_figure(fig, tmp_path / f"q{k}.pdf", 72)
        plt.close(fig)
        paths.append((tmp_path / f"q{k}.pdf").read_bytes())
    assert paths[0] == paths[1]
    # and without the rounding the noise is there: the test can fail
    raw = []
    for k, noise in enumerate((0.0, 1e-13)):
        fig = _figure(noise)
        fig.savefig(tmp_path / f"r{k}.pdf", metadata=SAVE_METADATA[".pdf"])
        plt.close(fig)
        raw.append((tmp_path / f"r{k}.pdf").read_bytes())
    assert raw[0] != raw[1]


@pytest.mark.parametrize(("span", "step"), [(4.3, 1e-6), (0.02, 1e-8), (100.0, 1e-4), (0.0, 0.0)])
def test_the_grid_is_a_power_of_ten_below_a_millionth_of_the_span(span, step):
    assert quantum(span) == pytest.approx(step, rel=1e-12)


def test_rounding_keeps_nan_and_leaves_a_zero_step_alone():
    v = round_to([1.23456789, np.nan, np.inf], 1e-3)
    assert v[0] == pytest.approx(1.235) and np.isnan(v[1]) and np.isinf(v[2])
    assert round_to([1.0 + 1e-15], 0.0)[0] == 1.0 + 1e-15
