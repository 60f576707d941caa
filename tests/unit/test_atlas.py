"""The regime atlas (sto.arm.atlas): grid, rows, continuation across rows, boundary
bisection and its classification, tables, figure, report section, command line."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from sto.arm.atlas import (
    BISECT_TOL,
    Boundary,
    bisect_boundary,
    classify,
    cross_rows,
    d_grid,
    row_arm,
    row_boundaries,
)
from sto.arm.problems import GivenDistance
from sto.arm.sweep import grid as sweep_grid
from sto.arm.sweep import record
from sto.cli.app import main
from sto.cli.atlas import atlas_row_files, atlas_row_flags
from sto.core.search import global_search
from sto.core.status import is_extremal
from sto.errors import InputError
from sto.io import atlas_tables


def test_d_grid_keeps_the_sweep_points_and_the_stop():
    Ds = d_grid(0.1, 3.95, 0.1)
    assert len(Ds) == 40 and Ds[-1] == 3.95
    assert set(np.round(sweep_grid(0.1, 4.0, 0.1), 9)) >= set(Ds[:-1])
    assert list(d_grid(1.4, 2.6, 0.6)) == [1.4, 2.0, 2.6]


def test_row_arm_axes():
    a = row_arm("mu", 0.0, ue_max=1.0)
    assert (a.mu, a.us_max, a.ue_max) == (0.0, 1.0, 1.0)
    b = row_arm("torque_ratio", 0.5, mu=1.0, ue_max=2.0)
    assert (b.mu, b.us_max, b.ue_max) == (1.0, 1.0, 2.0)
    with pytest.raises(ValueError, match="axis"):
        row_arm("payload", 1.0)


def _boundary(**kw) -> Boundary:
    base = dict(
        regime_lo="one_switch",
        regime_hi="two_shoulder",
        D_lo=1.4789,
        D_hi=1.4797,
        tf_lo_at_lo=2.22550,
        tf_lo_at_hi=2.22615,
        tf_hi_at_lo=2.22568,
        tf_hi_at_hi=2.22611,
        jump=6e-4,
        jump_prev=1.2e-3,
        slope=0.78,
        kind="unresolved",
        steps=7,
        located=True,
    )
    base.update(kw)
    return Boundary(**base)


def test_classify_kink_jump_continuous():
    assert classify(_boundary()) == "kink"  # both branches on both sides, crossing
    # the high branch does not reach D_lo and tf changes by 0.05 whatever the width
    jump = _boundary(tf_hi_at_lo=math.nan, jump=0.05, jump_prev=0.05)
    assert classify(jump) == "jump"
    # the same family on both sides: tf change halves with the bracket
    cont = _boundary(tf_hi_at_lo=math.nan, jump=4e-3, jump_prev=8e-3)
    assert classify(cont) == "continuous"
    small = _boundary(tf_lo_at_hi=math.nan, jump=3e-4, jump_prev=3e-4)
    assert classify(small) == "continuous"


def _atlas_record(mu: float, D: float) -> dict:
    sol = global_search(GivenDistance(row_arm("mu", mu), D))
    rec = record(sol, D, "test")
    rec.update({"atlas": "t", "axis": "mu", "row_value": mu, "torque_ratio": 1.0})
    rec.update({"second_order": None, "origin": "row"})
    return rec


@pytest.fixture(scope="module")
def fig5_fig6():
    """mu = 1 at D = 1.4 (one switch per control, Fig. 5) and 1.5 (two shoulder, Fig. 6)."""
    return _atlas_record(1.0, 1.4), _atlas_record(1.0, 1.5)


def test_bisection_locates_the_fig5_fig6_boundary(fig5_fig6):
    lo, hi = fig5_fig6
    assert (lo["regime"], hi["regime"]) == ("one_switch", "two_shoulder")
    (b,) = row_boundaries([lo, hi])
    assert b.located and b.D_hi - b.D_lo <= BISECT_TOL
    assert 1.4 < b.D_lo < b.D_hi < 1.5
    # evidence of the type: both branches' tf on both sides of the final bracket
    values = (b.tf_lo_at_lo, b.tf_lo_at_hi, b.tf_hi_at_lo, b.tf_hi_at_hi)
    assert not any(math.isnan(v) for v in values)
    assert b.kind == classify(b)
    assert b.kind == "kink"  # two branches cross (the one-switch branch goes on past 1.5)
    assert lo["tf"] < b.tf_lo_at_lo + b.jump + 1e-9 < hi["tf"] + 1e-9


def test_bisection_of_a_single_step(fig5_fig6):
    lo, hi = fig5_fig6
    b = bisect_boundary(lo, hi, tol=0.05)
    assert b.steps == 1 and b.D_hi - b.D_lo == pytest.approx(0.05)


def test_cross_rows_repairs_a_point_from_the_neighbouring_row(fig5_fig6):
    """A point whose own solve failed is re-solved warm from the row above."""
    lo, _ = fig5_fig6
    below = _atlas_record(1.2, 1.4)
    broken = dict(below, status="not converged: terminal", tf=below["tf"] * 1.5)
    grid, stats = cross_rows([[broken], [lo]])
    assert stats["improved"] == 1 and stats["solves"] >= 1
    fixed = grid[0][0]
    assert is_extremal(fixed["status"]) and fixed["mu"] == 1.2
    assert fixed["tf"] == pytest.approx(below["tf"], rel=1e-6)
    assert fixed["origin"] == "from mu = 1"
    assert grid[1][0] is lo  # never made worse


def test_row_flags_and_files():
    atlas = {"d_start": 0.1, "d_stop": 3.95, "d_step": 0.1, "maps": {}}
    atlas["maps"]["bounds"] = {"axis": "torque_ratio", "values": [0.25, 0.5], "mu": 1}
    assert atlas_row_files(atlas, "bounds") == [
        "results/atlas/bounds/row00.json",
        "results/atlas/bounds/row01.json",
    ]
    flags = atlas_row_flags(atlas, "bounds", 1)
    assert flags.startswith("--atlas bounds --axis torque_ratio --value 0.5 --mu 1")
    assert "--d-stop 3.95" in flags


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (["--axis", "torque_ratio", "--value", "0"], "value"),
        (["--axis", "mu", "--value", "-1"], "value"),
        (["--axis", "mu", "--value", "1", "--d-stop", "5"], "d_stop"),
        (["--axis", "mu", "--value", "1", "--d-step", "0"], "d_step"),
    ],
)
def test_cli_row_bad_input(args, field, tmp_path, capsys):
    code = main(["atlas", "row", "--atlas", "t", *args, "--out", str(tmp_path / "r.json")])
    assert code == 2
    err = capsys.readouterr().err
    assert field in err and "Traceback" not in err


def test_atlas_rows_need_the_atlas_keys(fig5_fig6):
    lo, hi = fig5_fig6
    rows = atlas_tables.atlas_rows([hi, lo])
    assert [r["D"] for r in rows] == [1.4, 1.5]
    table = atlas_tables.atlas_table(rows, "h", "atlas_t")
    assert table.schema.remove_metadata().equals(atlas_tables.ATLAS_SCHEMA)
    bad = {k: v for k, v in lo.items() if k != "row_value"}
    with pytest.raises(InputError, match="row_value"):
        atlas_tables.atlas_rows([bad])


def _frames(fig5_fig6):
    lo, hi = fig5_fig6
    rows = atlas_tables.atlas_rows([lo, hi])
    df = pd.DataFrame(rows)
    df2 = df.assign(row_value=1.5, mu=1.5)
    df = pd.concat([df, df2], ignore_index=True)
    b = row_boundaries([lo, hi])[0]
    brow = {**b.__dict__, "D": b.D, "atlas": "t", "axis": "mu", "row_value": 1.0}
    brow.update({"mu": 1.0, "us_max": 1.0, "ue_max": 1.0})
    bd = pd.DataFrame([brow, {**brow, "row_value": 1.5}])
    return df, bd


def test_cli_atlas_figure_bytes_are_reproducible(fig5_fig6, tmp_path):
    """``sto atlas figure`` twice on the same tables: the same PNG and PDF bytes (no
    creation date in the PDF, as the paper's figures)."""
    from sto.io import tables

    df, bd = _frames(fig5_fig6)
    table, bounds = tmp_path / "a.parquet", tmp_path / "b.parquet"
    tables.write_table(atlas_tables.atlas_table(df.to_dict("records"), "h", "atlas_t"), table)
    tables.write_table(atlas_tables.boundary_table(bd.to_dict("records"), "h", "atlas_t"), bounds)
    out = []
    for k in (1, 2):
        png = tmp_path / str(k) / "atlas_t.png"
        args = ["atlas", "figure", "--table", str(table), "--boundaries", str(bounds)]
        assert main([*args, "--dpi", "40", "--out", str(png)]) == 0
        out.append((png.read_bytes(), png.with_suffix(".pdf").read_bytes()))
    assert out[0] == out[1]
    assert b"CreationDate" not in out[0][1]


def test_atlas_figure_and_report_section(fig5_fig6):
    from sto.paper.atlas_figures import atlas_figure
    from sto.paper.report import ATLAS_REGION_TEXT, atlas_section

    df, bd = _frames(fig5_fig6)
    fig = atlas_figure(df, bd)
    assert len(fig.axes) >= 3  # two panels + colour bar (+ glyph insets)
    sweeps = df[df["row_value"] == 1.0][["mu", "us_max", "ue_max", "D", "tf"]]
    text = atlas_section(df, bd, sweeps=sweeps, figure="atlas_t.png")
    assert "### Regions" in text and "### Boundaries" in text
    assert ATLAS_REGION_TEXT["one_switch"] in text
    assert "one_switch -> two_shoulder" in text and "kink" in text
    assert "| mu = 1, us_max = 1, ue_max = 1 | 2 | 2/2 |" in text


@pytest.mark.parametrize("eps", [-4e-15, 4e-15])
def test_a_tie_between_the_branches_does_not_move_the_boundary(monkeypatch, eps):
    """Both branches continued to a mid-point reach one solution (here of a third
    regime, as between two_shoulder and singular at mu = 1, D = 2.0-2.1); a tf
    difference of rounding size (the measured 4.4e-15 at D = 2.05) must not decide the
    side. A model: tf(D) = D, the regime by D alone, each branch off by +-eps."""
    import sto.arm.atlas as atlas_mod

    def regime(D):
        return "two_shoulder" if D < 2.02 else ("other" if D < 2.07 else "singular")

    def resolve(target, source, origin):
        D = target["D"]
        off = eps if source["D"] < 2.06 else -eps  # the low branch vs the high one
        return {"D": D, "tf": D + off, "regime": regime(D), "status": "strict local minimum"}

    monkeypatch.setattr(atlas_mod, "_resolve", resolve)
    monkeypatch.setattr(atlas_mod, "_at", lambda rec, D: {**rec, "D": D})
    lo = {"D": 2.0, "tf": 2.0, "regime": "two_shoulder", "status": "strict local minimum"}
    hi = {"D": 2.1, "tf": 2.1, "regime": "singular", "status": "strict local minimum"}
    b = bisect_boundary(lo, hi)
    assert b.located
    assert 2.07 - BISECT_TOL <= b.D_lo < b.D_hi <= 2.07 + BISECT_TOL  # the same for +-eps


@pytest.mark.parametrize("lands_on_a_slower_extremal", [False, True])
def test_the_side_does_not_depend_on_which_extremal_a_branch_reaches(
    monkeypatch, lands_on_a_slower_extremal
):
    """From a bracket end a bisection step away, the low branch's continuation may land
    on the fastest solution at the mid-point or on a slower certified extremal (mu =
    1.2, D = 2.0125: tf 2.73359 or 2.76077, by the CPU's rounding alone). The fastest
    solution's regime decides the side either way, and it holds its side. A model:
    tf(D) = D, two_shoulder below 2.02, other below 2.07, singular above; the slower
    extremal is the low branch's from its own D = 2.0."""
    import sto.arm.atlas as atlas_mod

    def regime(D):
        return "two_shoulder" if D < 2.02 else ("other" if D < 2.07 else "singular")

    def resolve(target, source, origin):
        D = target["D"]
        slow = lands_on_a_slower_extremal and source["D"] == 2.0 and D > 2.0
        tf = D + (0.03 if slow else 0.0)
        return {"D": D, "tf": tf, "regime": "other" if slow else regime(D), "status": "ok"}

    monkeypatch.setattr(atlas_mod, "_resolve", resolve)
    monkeypatch.setattr(atlas_mod, "_at", lambda rec, D: {**rec, "D": D})
    monkeypatch.setattr(atlas_mod, "is_extremal", lambda status: True)
    lo = {"D": 2.0, "tf": 2.0, "regime": "two_shoulder", "status": "ok"}
    hi = {"D": 2.1, "tf": 2.1, "regime": "singular", "status": "ok"}
    b = bisect_boundary(lo, hi)
    assert b.located
    assert 2.07 - BISECT_TOL <= b.D_lo < b.D_hi <= 2.07 + BISECT_TOL
    assert b.tf_lo_at_lo == pytest.approx(b.D_lo) and b.tf_hi_at_hi == pytest.approx(b.D_hi)


def test_cross_rows_keeps_its_approximation_of_a_singular_arc():
    """Two bang-bang approximations of one singular arc (mu = 1, D = 2.2: 8 shoulder
    switches, tf 2.8498052, and 10, tf 2.8497942, by the path that found them; the singular
    form 2.8497773 from both) are not an improvement of one over the other; a faster
    structure of another regime, or an uncertified point, is."""
    from sto.arm.atlas import APPROXIMATION_TIE_TF, SINGULAR_SAME_TF, _better

    ok = "extremal, singular arc approximated"
    eight = {"tf": 2.8498052, "regime": "singular", "status": ok}
    ten = {"tf": 2.8497942, "regime": "singular", "status": ok}
    assert not _better(ten, eight) and not _better(eight, ten)
    faster = {"tf": eight["tf"] * (1 - 2 * SINGULAR_SAME_TF), "regime": "singular", "status": ok}
    assert _better(faster, eight)
    other = dict(ten, regime="other", status="strict local minimum")
    other["tf"] = eight["tf"] * (1 - 2 * APPROXIMATION_TIE_TF)
    assert _better(other, eight) and not _better(eight, other)
    assert _better(eight, dict(ten, tf=3.0, status="not converged: terminal"))


def test_cross_rows_ties_an_approximation_with_a_regular_extremal():
    """A singular arc's approximation and a regular extremal within the approximation's
    path-dependence (torque ratio 0.378929, D = 2.7: [3, 1] 'other' 3.2723936 and a
    neighbour's approximation 3.2723932, 1.3e-7 apart, which replaced it on one CPU and
    not on another: issue 30) tie: neither replaces the other, on every machine."""
    from sto.arm.atlas import _better

    regular = {"tf": 3.2723936, "regime": "other", "status": "strict local minimum"}
    approx = {
        "tf": 3.2723932,
        "regime": "singular",
        "status": "extremal, singular arc approximated",
    }
    assert not _better(approx, regular) and not _better(regular, approx)


def test_a_branch_that_fails_from_its_side_is_continued_from_the_other(monkeypatch):
    """A branch's continuation to a mid-point that fails from the bracket end on its side
    (a singular arc's approximation, on one CPU: mu = 1.4, D = 2.12, the boundary at
    2.1160 or 2.1254) is tried again from the same branch's solution on the other side, so
    the boundary does not move with that one solve. A model: the low branch tf = D, the
    high (singular) one tf = D + (2.03 - D) / 2, faster above D = 2.03; the high branch's
    solves from D = 2.1 to the open interval (2.0, 2.1) fail."""
    import sto.arm.atlas as atlas_mod

    def resolve(target, source, origin):
        D = target["D"]
        if source["regime"] == "singular":
            if source["D"] == 2.1 and 2.0 < D < 2.1:
                return None
            return {**source, "D": D, "tf": D + 0.5 * (2.03 - D)}
        return {**source, "D": D, "tf": D}

    monkeypatch.setattr(atlas_mod, "_resolve", resolve)
    monkeypatch.setattr(atlas_mod, "_at", lambda rec, D: {**rec, "D": D})
    monkeypatch.setattr(atlas_mod, "is_extremal", lambda status: True)
    lo = {"D": 2.0, "tf": 2.0, "regime": "two_shoulder", "status": "ok"}
    hi = {"D": 2.1, "tf": 2.095, "regime": "singular", "status": "ok"}
    b = bisect_boundary(lo, hi)
    assert b.located
    assert 2.03 - BISECT_TOL <= b.D_lo < b.D_hi <= 2.03 + BISECT_TOL


def test_branch_at_tries_the_far_side(monkeypatch):
    """_branch_at: the near start first; where it fails, the far one; None where both do."""
    import sto.arm.atlas as atlas_mod
    from sto.arm.atlas import _branch_at

    tried = []

    def resolve(target, source, origin):
        tried.append(source["D"])
        return None if source["D"] == 2.1 else {"D": target["D"], "from": source["D"]}

    monkeypatch.setattr(atlas_mod, "_resolve", resolve)
    monkeypatch.setattr(atlas_mod, "_at", lambda rec, D: {**rec, "D": D})
    near, far = {"D": 2.1}, {"D": 2.0}
    assert _branch_at({}, 2.05, near, far) == {"D": 2.05, "from": 2.0}
    assert tried == [2.1, 2.0]
    assert _branch_at({}, 2.05, near, None) is None
    tried.clear()
    assert _branch_at({}, 2.05, far, near) == {"D": 2.05, "from": 2.0} and tried == [2.0]
