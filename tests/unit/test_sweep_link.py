"""Sweeps that cannot lose a branch (issue 9): continuation across the sweep sets, the
cases, and the sweep at mu = 2, D = 3.8 against the case."""

from __future__ import annotations

import pytest

import sto
from sto.arm.sweep import homotopy, link, record, sweep


def _rec(mu, us, D, guess=None):
    p = sto.GivenDistance(sto.TwoLinkArm(mu, us, 1.0), D)
    sol = sto.solve(p, guess) if guess else sto.solve(p)
    return record(sol, D, "test")


def test_homotopy_in_mu_reaches_the_direct_solution():
    """D = 1.4: the mu = 1 minimum continued to mu = 2 is the mu = 2 minimum."""
    src = _rec(1.0, 1.0, 1.4, sto.Guess(ts=[1.08], te=[0.56], tf=2.16, theta_e0=0.16))
    sol = homotopy(src, (2.0, 1.0, 1.0))
    direct = sto.solve(sto.GivenDistance(sto.TwoLinkArm(2.0, 1.0, 1.0), 1.4))
    assert sol is not None and sol.converged
    assert sol.tf == pytest.approx(direct.tf, abs=1e-6)


def test_link_replaces_a_worse_point_by_the_continuation_from_another_set():
    """A deliberately poor point (the slower two-shoulder-switch minimum at mu = 1,
    D = 1.4, tf 2.17977) is replaced by the continuation from the mu = 2 set (the
    one-switch branch), and a set point never stays worse than a case at its parameters."""
    p = sto.GivenDistance(sto.TwoLinkArm(), 1.4)
    second = sto.solve(p).local_minima[1]  # the slower distinct minimum the search met
    slow = _rec(1.0, 1.0, 1.4, sto.Guess.from_record(second))
    assert slow["tf"] > 2.17
    other = _rec(2.0, 1.0, 1.4)
    linked, summary = link({"a": [slow], "b": [other]})
    assert linked["a"][0]["tf"] == pytest.approx(2.158859, abs=1e-5)
    assert summary["homotopy_improved"] >= 1
    case = dict(slow, **{"tf": 2.158859, "ts": [1.08], "te": [0.56], "theta_e0": 0.16})
    case.update(us0=-1, ue0=1, figure="5", local_minima=[])
    linked, summary = link({"a": [slow]}, cases=[case])
    assert linked["a"][0]["tf"] == pytest.approx(2.158859, abs=1e-5)
    assert summary["case_improved"] == 1


@pytest.mark.slow
def test_sweep_at_mu2_d38_matches_the_case():
    """Issue 9: the sweep keeps the five-switch 3.567549 at mu = 2, D = 3.8 (the case's
    tf), not the three-switch 3.567775."""
    recs = sweep(2.0, 1.0, 1.0, [3.7, 3.8], anchor_step=0.5)
    at = next(r for r in recs if abs(r["D"] - 3.8) < 1e-9)
    assert at["tf"] == pytest.approx(3.567549, abs=2e-6)
    assert len(at["ts"]) == 5


def test_sweep_link_bad_input_exits_2(tmp_path, capsys):
    from sto.cli.app import main

    assert main(["sweep-link", "--in", str(tmp_path / "missing.json"), "--out", "x.json"]) == 2
    assert "sto: error: in:" in capsys.readouterr().err
    a = tmp_path / "a.json"
    a.write_text("[]")
    assert main(["sweep-link", "--in", str(a), "--out", "x.json", "y.json"]) == 2
    assert "sto: error: out:" in capsys.readouterr().err


def test_report_section_of_the_link_summary():
    from sto.paper.report import sweep_link_section

    summary = {"homotopy_improved": 3, "case_improved": 1, "polish_improved": 2}
    text = "\n".join(sweep_link_section(summary))
    assert "3 by the continuation across sets" in text and "No collocation audit" in text
    point = {"set": "mu2_us1", "D": 2.2, "tf": 3.55, "tf_colloc": 3.53}
    summary["audit"] = {
        "points": 117,
        "flagged": [point, point],
        "improved": [dict(point, tf_new=3.529)],
        "unexplained": [point],
    }
    text = "\n".join(sweep_link_section(summary))
    assert "audit of 117 points" in text and "2 flagged" in text
    assert "1 improved" in text and "1 still unexplained" in text
    assert "**unexplained**" in text
