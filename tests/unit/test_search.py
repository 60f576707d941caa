"""Global search with no guess (issue: Seed and global search)."""

from __future__ import annotations

import math

import pytest

import sto
from sto.paper.published import published_case, published_cases

PRINTED_TOL = 0.01


def _problem(figure):
    if published_case(figure).problem == "unstated":  # Fig. 15: sto.paper.fig15's case
        from sto.paper.fig15 import fig15_problems

        opt, conv = fig15_problems()
        return opt if figure == "15opt" else conv
    return published_case(figure).build_problem()


@pytest.fixture(scope="module")
def searched():
    cache = {}

    def get(figure):
        p = _problem(figure)
        key = repr(p)
        if key not in cache:
            cache[key] = sto.solve(p)  # no guess: nothing printed reaches the search
        return cache[key]

    return get


def shape(sol) -> str:
    """The paper's four regimes (Fig. 4) from a solution's switch structure."""
    sym = len(sol.te) == 1 and len(sol.ts) == 3 and abs(sol.ts[0] + sol.ts[2] - sol.tf) < 1e-4
    if sym:
        return "symmetric"
    if sol.certificate.singular_arcs and len(sol.ts) > 3:
        return "singular"
    return {(1, 1): "one_switch", (2, 1): "two_shoulder"}.get((len(sol.ts), len(sol.te)), "other")


@pytest.mark.parametrize(
    "figure,regime",
    [
        ("5", "one_switch"),
        ("6", "two_shoulder"),
        ("7", "singular"),
        ("8", "symmetric"),
        ("9", "symmetric"),
        ("12", None),
        ("14", None),
    ],
)
def test_no_guess_finds_the_printed_optimum(searched, figure, regime):
    case = published_case(figure)
    sol = searched(figure)
    assert sol.converged, sol.status
    assert sol.tf == pytest.approx(case.tf, abs=PRINTED_TOL)
    if regime:
        assert shape(sol) == regime
    if figure == "14":  # weak shoulder: one shoulder switch, an extra elbow pair
        assert (len(sol.ts), len(sol.te)) == (1, 3)
    assert sol.local_minima and sol.local_minima[0]["tf"] == pytest.approx(sol.tf)


@pytest.mark.parametrize("figure", [c.figure for c in published_cases()])
def test_every_printed_case_found_without_the_papers_guesses(searched, figure):
    """Every row of published_values.csv, solved with no guess, reaches its printed tf
    (Fig. 11, the printed suboptimal minimum, among the distinct minima)."""
    case = published_case(figure)
    sol = searched(figure)
    assert sol.converged, sol.status
    tfs = [m["tf"] for m in sol.local_minima]
    if case.printed_suboptimal:
        assert any(abs(t - case.tf) <= PRINTED_TOL for t in tfs[1:]), tfs
    else:
        assert sol.tf == pytest.approx(case.tf, abs=PRINTED_TOL)


def test_fig12_five_switch_minimum_without_a_guess(searched):
    """mu = 2, D = 3.8: the best minimum is the five-switch one collocation also finds
    (3.567549), not the three-switch 3.567775."""
    sol = searched("12")
    assert sol.tf == pytest.approx(3.567549, abs=2e-6)
    assert (len(sol.ts), len(sol.te)) == (5, 1)


def test_fig11_found_beside_fig12(searched):
    sol = searched("12")
    tfs = [m["tf"] for m in sol.local_minima]
    assert min(tfs) == pytest.approx(3.57, abs=PRINTED_TOL)
    fig11 = [m for m in sol.local_minima if abs(m["tf"] - 3.58) <= PRINTED_TOL]
    assert fig11, tfs
    assert fig11[0]["ts"][0] < 1.1 and fig11[0]["ts"][-1] > 2.5  # spread shoulder switches
    assert fig11[0]["tf"] - min(tfs) > 5e-3


def test_fig3_two_end_point_choices_give_two_optima():
    arm = sto.TwoLinkArm()
    a = sto.solve(sto.FixedEndpoints(arm, (0, 0), (math.radians(135), 0.0)))
    b = sto.solve(sto.FixedEndpoints(arm, (0, 0), (math.radians(135), math.radians(-360))))
    assert a.converged and b.converged
    assert a.tf == pytest.approx(3.99, abs=PRINTED_TOL)
    assert b.tf == pytest.approx(2.95, abs=PRINTED_TOL)
    assert (len(b.ts), len(b.te)) == (3, 1)
    assert b.ts[0] + b.ts[2] == pytest.approx(b.tf, abs=1e-6)  # symmetric about tf/2
    assert b.te[0] == pytest.approx(b.tf / 2, abs=1e-6)
    assert 1 - b.tf / a.tf == pytest.approx(0.26, abs=0.01)  # "a 26% improvement"


def test_search_is_deterministic():
    p = sto.GivenDistance(sto.TwoLinkArm(), 1.4)
    a, b = sto.solve(p), sto.solve(p)
    assert a.tf == b.tf and a.ts == b.ts and a.local_minima == b.local_minima


def test_cli_search_json_lists_local_minima(capsys):
    import json

    from sto.cli.app import main

    assert main(["solve", "--distance", "1.4", "--json", "--quiet"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert abs(d["tf"] - 2.1589) < 1e-3
    assert {"tf", "ts", "te", "theta_e0", "status"} <= set(d["local_minima"][0])


def test_stopping_rule_boender_rinnooy_kan():
    """w (n - 1) / (n - w - 2) < w + 0.5: one minimum from 8 successful searches is
    enough, from 7 it is not; two minima need 17."""
    from sto.core.search import saturated

    assert not saturated(7, 1) and saturated(8, 1)
    assert not saturated(16, 2) and saturated(17, 2)
    assert not saturated(100, 0)


def test_structure_enumeration_is_generic():
    """Every switch count 1..3 per control, fewest first, evenly spread, given signs."""
    from sto.core.search import structure_starts

    p = sto.GivenDistance(sto.TwoLinkArm(), 2.0)
    starts = structure_starts(p, max_switches=3, min_switches=1, tf=4.0, signs=((-1, 1),))
    counts = [tuple(len(s) for s in st.switches) for st in starts]
    assert sorted(counts) == sorted((a, b) for a in (1, 2, 3) for b in (1, 2, 3))
    assert [sum(c) for c in counts] == sorted(sum(c) for c in counts)
    three = next(st for st in starts if len(st.switches[0]) == 3)
    assert three.switches[0] == pytest.approx((1.0, 2.0, 3.0))
    assert all(st.signs == ((-1, 1),) and st.tf == 4.0 for st in starts)


def test_cosine_spread_is_generic():
    """The second placement of the enumeration: the interior Chebyshev-Gauss-Lobatto
    points of [0, 1] (2 switches: 1/4, 3/4; 1 switch: the middle, as the even spread)."""
    from sto.core.search import spread_fractions

    assert spread_fractions(1, "cosine") == pytest.approx((0.5,))
    assert spread_fractions(2, "cosine") == pytest.approx((0.25, 0.75))
    assert spread_fractions(3, "cosine") == pytest.approx((0.1464466, 0.5, 0.8535534))
    assert spread_fractions(3, "even") == pytest.approx((0.25, 0.5, 0.75))
    with pytest.raises(ValueError, match="spread"):
        spread_fractions(2, "random")


@pytest.mark.slow
def test_no_guess_search_finds_the_mu2_short_elbow_arc_minimum():
    """mu = 2, D = 2.2 (Fig. 10, a point the paper did not print): the certified minimum
    3.529216 (one shoulder switch at tf / 2, elbow switches near tf / 4 and 0.8 tf,
    theta_e0 ~ 0) was reached before only by continuation from the anchor D = 2.5 of the
    full sweep; the no-guess search stopped at the singular-arc approximation 3.548568
    (0.55% slower). The cosine spread of the enumeration reaches it from no guess."""
    sol = sto.solve(sto.GivenDistance(sto.TwoLinkArm(mu=2.0), 2.2))
    assert sol.status == "strict local minimum"
    assert sol.tf == pytest.approx(3.529216, abs=2e-6)
    assert (len(sol.ts), len(sol.te)) == (1, 2)


@pytest.mark.slow
def test_no_guess_search_finds_a_narrow_end_pulse_minimum():
    """mu = 2.412, us_max = 1.04, D = 2.467 (a point of the random check of
    benchmarks/bench_random.py that the search missed): the broad collocation multistart
    (N = 100) finds 3.987962; the search stopped at 4.036919. Its (1, 2) candidate fails
    Eq. (21) on the last 20% of tf, a run the switch insertion skipped because it reaches
    tf; a pulse on the run's middle half leads to a strict local minimum with a shoulder
    pulse of 0.5% of tf near 0.97 tf. Reached: at or below the collocation value."""
    sol = sto.solve(sto.GivenDistance(sto.TwoLinkArm(mu=2.412, us_max=1.04), 2.467))
    assert sol.status == "strict local minimum"
    assert sol.tf <= 3.987962
    assert (len(sol.ts), len(sol.te)) == (3, 2)
    assert sol.ts[2] - sol.ts[1] < 0.01 * sol.tf  # the narrow shoulder pulse


@pytest.mark.parametrize(
    ("thetaf_deg", "expected"),
    [
        ((180, 0), True),
        ((180, -360), True),
        ((135, -360), True),
        ((135, 0), True),
        ((180, -90), False),
    ],
)
def test_reversal_mirror_maps_fixed_end_points_onto_themselves(thetaf_deg, expected):
    """theta(t) -> theta0 + thetaf - theta(tf - t) maps (0, 0) -> thetaf onto itself where
    theta_e0 + theta_ef is a multiple of 2 pi (theta_e only through sin and cos)."""
    from sto.arm.symmetry import reversible

    assert reversible((0.0, 0.0), tuple(math.radians(v) for v in thetaf_deg)) is expected


def test_search_skips_the_images_of_solved_starts(monkeypatch):
    """Fixed end points (0, 0) -> (pi, 0) (D = 4): the enumeration's starts come in image
    pairs; skipping the images gives the same minimum with fewer solves."""
    import numpy as np

    from sto.arm.problems import FixedEndpoints
    from sto.core.simulate import Structure, evaluate

    p = sto.FixedEndpoints(sto.TwoLinkArm(), (0.0, 0.0), (math.pi, 0.0))
    with_images = sto.solve(p)
    assert with_images.status == "strict local minimum"
    # the image of the minimum is a feasible trajectory with the same tf
    st = Structure(with_images.structure.signs0, with_images.structure.counts, 0)
    ((st2, z2),) = p.start_images(st, with_images.z)
    assert z2[-1] == with_images.tf
    assert np.max(np.abs(evaluate(p, st2, z2).psi)) < 1e-6
    monkeypatch.setattr(FixedEndpoints, "start_images", lambda self, st, z: [])
    without = sto.solve(p)
    assert with_images.tf == pytest.approx(without.tf, abs=1e-9)
    assert with_images.message == without.message  # what was found (the counts: the log)

    def solves(sol):
        (line,) = [s for s in sol.log if s.startswith("global search: ")]
        return int(line.split(" solves")[0].split()[-1])

    assert solves(with_images) < 0.85 * solves(without)


@pytest.mark.slow
def test_no_guess_search_takes_its_time_scale_from_the_seed():
    """mu = 1.428, us_max = 1.064, D = 3.08 (draw 62 of benchmarks/bench_random.py, which
    the search missed by 10%): the broad collocation multistart (N = 100) finds 3.330394
    with three shoulder switches and theta_e0 = -0.25; the search stopped at the (1, 1)
    extremal 3.657541. The enumeration spread its switches over the double-integrator
    estimate tf = 2.42 (the Seed from zero had not certified); over the Seed's tf it
    reaches the minimum."""
    sol = sto.solve(sto.GivenDistance(sto.TwoLinkArm(mu=1.428, us_max=1.064), 3.08))
    assert sol.status == "strict local minimum"
    assert sol.tf <= 3.330394
    assert (len(sol.ts), len(sol.te)) == (3, 1)
