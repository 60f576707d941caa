"""The regime map's workflow pieces without a solve (sto.robots.regime_map, sto.cli.robot_map,
sto.io.robot_tables, sto.robots.report): the grid's parts, the rule's flags, the tables and
the report section. The map itself: tests/e2e/test_robots_workflow.py, bench_robots_map.py.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from sto.cli.app import build_parser
from sto.cli.robot_map import _spec, robot_map_flags, robot_map_part_files
from sto.errors import InputError
from sto.io.robot_tables import robot_map_boundary_table, robot_map_table
from sto.robots.regime_map import map_anchors, map_grid, map_parts
from sto.robots.report import regime_map_section

REPO = Path(__file__).resolve().parents[2]


def test_the_grid_is_cut_at_anchors():
    Ds = map_grid(0.3, 5.5, 0.2)
    assert len(Ds) == 27 and Ds[-1] == 5.5 and Ds[5] == 1.3
    assert map_anchors(Ds, 5) == [0.3, 1.3, 2.3, 3.3, 4.3, 5.3, 5.5]
    assert map_parts(Ds, 5, 4) == [(0, 10), (10, 20), (20, 26), (26, 27)]
    assert map_parts(Ds, 5, 1) == [(0, 27)]
    # more parts than anchors: one part per anchor
    assert map_parts(map_grid(0.5, 1.1, 0.2), 3, 5) == [(0, 3), (3, 4)]


@pytest.mark.parametrize("config", ["robots.yaml", "robots_smoke.yaml"])
def test_the_rules_flags_pose_the_config_entry(config):
    entry = yaml.safe_load((REPO / "config" / config).read_text())["robots"]["map"]
    flags = robot_map_flags(entry).split()
    a = build_parser().parse_args(["robot", "map-part", *flags, "--part", "0", "--out", "x"])
    spec = _spec(a)
    assert {k: spec[k] for k in entry if k in spec} == {k: entry[k] for k in entry if k in spec}
    n = len(
        map_parts(
            map_grid(entry["d_start"], entry["d_stop"], entry["d_step"]),
            entry["anchor_every"],
            entry["parts"],
        )
    )
    assert robot_map_part_files(entry) == [f"results/robots_map/part{k}.json" for k in range(n)]


def test_a_grid_beyond_the_reach_is_refused():
    a = build_parser().parse_args(
        ["robot", "map-part", "--links", "2", "--d-stop", "4", "--part", "0", "--out", "x"]
    )
    with pytest.raises(InputError, match="d_stop"):
        _spec(a)


def _rec(D, tf, regime, status="strict local minimum", converged=True):
    counts = [int(c) for c in regime.split()[0].split("-")]
    return {
        "D": D, "tf": tf, "status": status, "converged": converged,
        "switches": [[0.1 * (k + 1) for k in range(c)] for c in counts],
        "switch_counts": counts, "signs0": [-1, 1, 1], "free0": [0.1, 0.2],
        "mirrored": False, "singular": "singular" in regime, "regime": regime,
        "terminal_residual": 1e-14, "branch": "anchor", "n_candidates": 1,
        "no_guess_search": D == 0.5,
    }  # fmt: skip


def test_tables_and_section():
    recs = [
        _rec(0.5, 1.0, "1-1-1"),
        _rec(0.7, 1.2, "2-1-1"),
        _rec(0.9, 1.4, "1-1-4", "not converged: transversality", False),
    ]
    bound = {"D_lo": 0.5, "D_hi": 0.7, "regime_lo": "1-1-1", "regime_hi": "2-1-1",
             "kind": "continuous", "D": 0.6, "tf_lo_at_lo": 1.0, "tf_hi_at_hi": 1.2,
             "tf_lo_at_hi": 1.2, "tf_hi_at_lo": None, "D_end": None, "jump": None}  # fmt: skip
    points = robot_map_table(recs, 3, 1.0, "abc").to_pandas()
    assert list(points["certified"]) == [True, True, False]
    bounds = robot_map_boundary_table([bound]).to_pandas()
    text = regime_map_section(points, bounds, "robots_map.png")
    assert "three-link planar arm" in text and "![regime map](robots_map.png)" in text
    assert "| 0.5-0.7 | 1-1-1 -> 2-1-1 | continuous | 0.600 | 1.20000 | - | - | - |" in text
    assert "| not converged | 0.9 | 0.9 | 1 |" in text
    assert "(1-1-4) | not converged: transversality (not certified)" in text
    assert "Not converged (1 of 3 points): D = 0.9" in text


def _fake_solver(monkeypatch, converges):
    """``sto.solve`` replaced: ``converges(D, guess)`` says whether the solve at D (the
    problem is D itself) converges; returns the list of (D, no guess) of every call."""
    from types import SimpleNamespace

    import sto.robots.regime_map as rm
    from sto.core.status import Status

    calls = []

    def fake_solve(D, guess):
        calls.append((D, guess is None))
        ok = converges(D, guess)
        return SimpleNamespace(
            converged=ok, tf=D + 1.0, local_minima=[], switches=[[0.5], [0.6], [0.7]],
            signs0=[-1, 1, 1], free0=[0.1, 0.2],
            status="strict local minimum" if ok else "not converged: transversality",
            verdict=Status.STRICT_LOCAL_MINIMUM if ok else Status.NOT_CONVERGED,
            certificate=SimpleNamespace(terminal_residual=1e-14),
        )  # fmt: skip

    monkeypatch.setattr(rm, "solve", fake_solve)
    return rm, calls


def test_an_anchor_that_does_not_converge_is_searched_once(monkeypatch):
    """D = 5.5 of the three-link map: the no-guess search fails (transversality) and no
    branch reaches; its attempt is the point's record, without a second search."""
    rm, calls = _fake_solver(monkeypatch, lambda D, guess: False)
    part = rm.regime_part(lambda D: D, [5.5], [5.5])
    assert [c for c in calls if c[1]] == [(5.5, True)]
    (rec,) = part["records"]
    assert not rec["converged"] and rec["branch"] == "search at D=5.5"
    assert part["edges"] == {"lo": [], "hi": []}


def test_a_part_leaves_a_point_no_branch_reached_to_the_merge(monkeypatch):
    """A part's branch fails before its last point: no search there (the merge continues
    the next part's solutions back to it first); the merge's polish reaches it."""
    rm, calls = _fake_solver(monkeypatch, lambda D, guess: D != 1.1 or guess is None)
    part = rm.regime_part(lambda D: D, [1.0, 1.1], [1.0])
    assert [r["D"] for r in part["records"]] == [1.0]
    assert (1.1, True) not in calls
    # the merge: the neighbour's warm start fails there too, so the last resort searches
    recs, _ = rm.merge_parts(lambda D: D, [{**part, "part": 0}])
    assert [r["D"] for r in recs] == [1.0, 1.1] and recs[1]["branch"] == "search at D=1.1"
