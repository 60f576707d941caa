"""Newton-KKT with the exact Hessian (method="newton") against SLSQP (method="slsqp")."""

from __future__ import annotations

import numpy as np
import pytest

import sto
import sto.core.methods as methods
import sto.core.optimize as opt
from sto.arm.search import enumeration_starts
from sto.core.optimize import newton_kkt_method
from sto.core.simulate import Structure, grid_count
from sto.examples.double_integrator import RestToRest
from sto.paper.published import published_case

# Figs 7, 12 and 14: the near-singular cases where SLSQP's quasi-Newton Hessian crawls
FIGURES = ["5", "7", "11", "12", "14"]


@pytest.mark.parametrize("figure", FIGURES)
def test_newton_reaches_the_slsqp_solution_in_fewer_evaluations(figure):
    case = published_case(figure)
    problem, guess = case.build_problem(), case.guess()
    newton = sto.solve(problem, guess, method="newton")
    slsqp = sto.solve(problem, guess, method="slsqp")
    assert newton.converged and slsqp.converged
    assert newton.structure == slsqp.structure
    assert newton.tf <= slsqp.tf + 1e-9
    assert np.max(np.abs(newton.z - slsqp.z)) < 1e-6
    assert newton.status == slsqp.status
    if figure in ("7", "12", "14"):
        assert newton.evaluations < slsqp.evaluations


def test_newton_kkt_converges_quadratically_on_the_double_integrator():
    """From a feasible-ish start the exact-Hessian iteration needs a handful of steps
    and ends on the analytic optimum tf = 2 sqrt(d) (RK4 is exact here)."""
    problem, st = RestToRest(1.7), Structure((1,), (1,), 0)
    r = newton_kkt_method(problem, st, np.array([1.1, 2.4]), grid_count(2.4))
    assert r.message == "converged" and r.iterations <= 6
    assert r.z[-1] == pytest.approx(2.0 * np.sqrt(1.7), abs=1e-12)
    assert r.z[0] == pytest.approx(np.sqrt(1.7), abs=1e-12)
    assert r.second is not None and np.array_equal(r.second.z, r.z)


def test_newton_falls_back_to_slsqp_at_the_ordering_boundary():
    """mu = 1, us_max = 0.5: from the five-switch solution at D = 2.4, the Newton step
    toward D = 2.2 runs two switches into each other; SLSQP from the same start keeps
    the five switches and the lower tf, and the fallback is logged."""
    arm = sto.TwoLinkArm(1.0, 0.5, 1.0)
    start = sto.solve(sto.GivenDistance(arm, 2.4), method="slsqp")
    g = sto.Guess(
        ts=start.ts, te=start.te, tf=start.tf, theta_e0=start.theta_e0, us0=start.us0, ue0=start.ue0
    )
    newton = sto.solve(sto.GivenDistance(arm, 2.2), g, method="newton")
    slsqp = sto.solve(sto.GivenDistance(arm, 2.2), g, method="slsqp")
    assert newton.converged and abs(newton.tf - slsqp.tf) < 1e-9
    assert any("SLSQP fallback" in line for line in newton.log)


def test_a_system_without_symbolic_hooks_falls_back_and_is_undecided():
    """No rhs_symbolic: Newton falls back to SLSQP, the SSC verdict is "undecided" and the
    status "extremal" (first-order conditions only)."""
    from sto.examples.double_integrator import DoubleIntegrator

    class Plain(DoubleIntegrator):
        def rhs_symbolic(self, x, u):
            raise NotImplementedError("Plain has no rhs_symbolic")

    problem = RestToRest(1.0)
    problem.system = Plain()
    sol = sto.solve(problem, sto.Guess(switches=[[0.7]], tf=1.7, signs0=[1]))
    assert sol.converged and sol.tf == pytest.approx(2.0, abs=1e-10)
    assert sol.certificate.ssc == "undecided" and sol.status == "extremal"
    assert any("SLSQP fallback" in line for line in sol.log)


def test_ordering_patience_hands_over_to_slsqp_with_the_same_result(monkeypatch):
    """Newton-KKT gives a start whose steps the switch ordering keeps cutting to SLSQP
    after ORDERING_PATIENCE cut steps instead of closing the gap geometrically: SLSQP
    starts from z0 either way, so every result is the same, in fewer evaluations."""
    problem = sto.GivenDistance(sto.TwoLinkArm(), 1.0)
    starts = enumeration_starts(problem, [], 0.3)[:12]
    out = {}
    for patience in (0, methods.ORDERING_PATIENCE):
        monkeypatch.setattr(methods, "ORDERING_PATIENCE", patience)
        rows = []
        for s in starts:
            st = Structure(s.signs[0], tuple(len(v) for v in s.switches), problem.k1)
            z0 = Structure.pack(s.switches, s.free0 or problem.default_free(), s.tf)
            n = grid_count(z0[-1])
            kkt = newton_kkt_method(problem, st, z0, n)
            r = opt.newton_with_fallback(problem, st, z0, n)
            rows.append((kkt.message, kkt.evaluations, r.z, r.message, r.evaluations))
        out[patience] = rows
    patient, eager = out[0], out[methods.ORDERING_PATIENCE]
    handed = [i for i, row in enumerate(patient) if row[0] == "switch ordering reached"]
    assert handed, "no start of this sample reaches the ordering"
    for a, b in zip(patient, eager, strict=True):
        assert a[0] == b[0] and np.array_equal(a[2], b[2]) and a[3] == b[3]
    assert all(b[1] <= a[1] for a, b in zip(patient, eager, strict=True))
    assert any(eager[i][1] < patient[i][1] for i in handed)


def test_phase1_gives_up_unrestorable_starts_without_slsqp():
    """The search's phase 1 (``unrestored=False``) returns a start that cannot be
    restored onto Psi = 0 as "restoration failed" at once; a solve from a user's guess
    (the default) still hands it to SLSQP. mu = 2, D = 3.8: starts of the enumeration
    with three elbow switches are such starts."""
    problem = sto.GivenDistance(sto.TwoLinkArm(mu=2.0), 3.8)
    starts = [s for s in enumeration_starts(problem, [], 0.3) if len(s.switches[1]) == 3]
    failed = 0
    for s in starts[:6]:
        st = Structure(s.signs[0], tuple(len(v) for v in s.switches), problem.k1)
        z0 = Structure.pack(s.switches, s.free0, s.tf)
        n = grid_count(z0[-1])
        kkt = newton_kkt_method(problem, st, z0, n)
        if kkt.message != "restoration failed":
            continue
        failed += 1
        quick = opt.newton_with_fallback(problem, st, z0, n, maxiter=50, unrestored=False)
        full = opt.newton_with_fallback(problem, st, z0, n, maxiter=50)
        assert quick.message == "restoration failed" and not getattr(quick, "note", "")
        assert "SLSQP fallback" in full.note and full.evaluations > quick.evaluations
    assert failed, "no start of this sample fails its restoration"


def test_the_restoration_starts_from_the_jacobian_it_was_handed():
    """Newton-KKT's exact restoration starts from the damped restoration's last
    Evaluation (with its Jacobian) instead of evaluating that point again: the same
    point, bit for bit, one evaluation fewer."""
    from sto.core.simulate import evaluate

    case = published_case("12")
    problem, guess = case.build_problem(), case.guess()
    st = Structure((guess.us0, guess.ue0), (len(guess.ts), len(guess.te)), problem.k1)
    z0 = Structure.pack([guess.ts, guess.te], [guess.theta_e0], guess.tf)
    n = grid_count(z0[-1])
    z, _, _, ev = opt.restore(problem, st, z0, n)
    assert ev.A is not None and np.array_equal(ev.z, z)
    assert np.array_equal(ev.psi, evaluate(problem, st, z, n).psi)
    again = methods._restore_exactly(problem, st, z, n, 1e-12)
    handed = methods._restore_exactly(problem, st, z, n, 1e-12, ev=ev)
    assert np.array_equal(again[0], handed[0]) and handed[1] == again[1] - 1


def _fig7():
    case = published_case("7")
    return case.build_problem(), case.guess()


def test_the_probe_inserts_where_the_certificate_would_at_fewer_iterations(monkeypatch):
    """Fig. 7 from its printed guess: Eq. (21) fails on an arc of the five-switch
    solution and a pair is inserted. The probe of Newton-KKT (the adjoints of the map)
    sees it before that structure is converged, and the solve ends on the same minimum
    (tf to 1e-10, the same structure and status) in fewer iterations than with the probe
    off (PROBE_KKT = 0: never asked)."""
    problem, guess = _fig7()
    probed = sto.solve(problem, guess, use_canonical=False)
    monkeypatch.setattr(methods, "PROBE_KKT", 0.0)
    full = sto.solve(problem, guess, use_canonical=False)
    assert any(opt.Outcome.PULSE_DUE.value in line for line in probed.log)
    assert not any(opt.Outcome.PULSE_DUE.value in line for line in full.log)
    assert probed.structure == full.structure and probed.status == full.status
    assert abs(probed.tf - full.tf) < 1e-10
    assert probed.iterations < full.iterations


@pytest.mark.parametrize("figure", ["5", "7"])
def test_the_switching_functions_of_the_probe_are_the_certificates(figure):
    """The probe's H_u (adjoints of the discrete map at its nodes) against the
    certificate's (costates integrated backward), at a converged point: the same
    function to 1e-7 of its scale, on the same nodes, and the same switch pair to
    insert (or none)."""
    from sto.core.pontryagin import certify, switching_functions
    from sto.core.second_order import derivatives
    from sto.core.simulate import evaluate, schedule

    case = published_case(figure)
    problem = case.build_problem()
    sol = sto.solve(problem, case.guess(), use_canonical=False, insert=False)
    st, z, n = sol.structure, sol.z, sol.n_grid
    so = derivatives(problem, st, z, n)
    U = schedule(st, z).signs[so.node_arc] * problem.system.bounds
    hu = switching_functions(problem, so.states, so.adjoints, U)
    _, hist = certify(problem, st, evaluate(problem, st, z, n))
    assert np.allclose(hist["t"], so.nodes, rtol=0, atol=1e-12)
    scale = np.max(np.abs(hist["H_u"]), axis=0)
    assert np.max(np.abs(hu - hist["H_u"]) / scale) < 1e-7
    due = opt.pulse_due(problem, st, so, n, sto.Tolerances())
    if figure == "5":  # a strict local minimum: nothing to insert
        assert due is None
    else:  # Fig. 7 without insertion: Eq. (21) fails on an arc; the certificate's pulse
        st2, z2, added = opt.insert_pairs(st, z, hist, sto.Tolerances().switching)
        assert added == due.pairs == 1 and due.structure == st2
        assert np.max(np.abs(due.z - z2)) < 1e-12
