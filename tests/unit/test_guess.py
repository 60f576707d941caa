"""The generic guess of any system (``sto.core.solution.Guess``) and the arm's own words
for it (``sto.arm.guess.ArmGuess``, which is ``sto.Guess``); issue 33, item 4.

Known answers: the fields a guess is resolved into, and the field (and allowed range) each
bad input is reported under, on a one-control system with a free initial value and a
three-control one from :mod:`sto.examples.library`.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import sto
from sto.arm.guess import ARM_FIELDS, ArmGuess
from sto.core.solution import Guess
from sto.errors import InputError
from sto.examples.library import LIBRARY


@pytest.fixture(scope="module")
def oscillator():
    """One control, x2(0) free: ``free_names == ("x20",)``."""
    return LIBRARY["oscillator_free_start"].build()


@pytest.fixture(scope="module")
def robot():
    """Three controls (COPS robot arm), nothing free."""
    return LIBRARY["cops_robot"].build()


# -- resolve: what a valid guess becomes -------------------------------------------------
def test_one_control_with_a_free_initial_value(oscillator):
    lists, signs, p0, tf = Guess(switches=[[0.4]], tf=1.2, signs0=[-1], free0=[0.5]).resolve(
        oscillator
    )
    assert (lists, signs, tf) == ([[0.4]], (-1,), 1.2)
    np.testing.assert_array_equal(p0, [0.5])


def test_missing_signs_and_free_values_are_left_to_the_problem(oscillator):
    _, signs, p0, _ = Guess(switches=[[]], tf=1.0).resolve(oscillator)
    assert signs is None  # sto.solve tries problem.sign_patterns()
    np.testing.assert_array_equal(p0, oscillator.default_free())


def test_three_controls(robot):
    g = Guess(switches=[[1.0, 5.0], [4.5], [2.0, 7.0]], tf=9.0, signs0=[-1, 1, -1])
    lists, signs, p0, tf = g.resolve(robot)
    assert lists == [[1.0, 5.0], [4.5], [2.0, 7.0]] and signs == (-1, 1, -1) and tf == 9.0
    assert p0.shape == (0,)


# -- resolve: bad input, reported by field and allowed range ------------------------------
@pytest.mark.parametrize(
    "guess, message",
    [
        (Guess(switches=[[1.0], [2.0]], tf=9.0), r"switches: needs one list .* \(3\)"),
        (Guess(switches=[[1.0], [3.0, 2.0], []], tf=9.0), r"switches\[1\]: .*strictly increasing"),
        (Guess(switches=[[1.0], [], [9.5]], tf=9.0), r"switches\[2\]: .*0 < value < 9"),
        (Guess(switches=[[], [], []], tf=-1.0), r"tf: .*0 < value"),
        (Guess(switches=[[], [], []], tf=9.0, signs0=[1, 0, 1]), r"signs0: .*\+1 or -1"),
        (Guess(switches=[[], [], []], tf=9.0, signs0=[1, 1]), r"signs0: one initial sign .*\(3\)"),
        (Guess(switches=[[], [], []], tf=9.0, free0=[0.1]), r"free0: one value per .*\(none\)"),
    ],
)
def test_bad_input_names_the_field(robot, guess, message):
    with pytest.raises(InputError, match=message):
        guess.resolve(robot)


def test_a_bad_free_value_is_named_after_the_problem(oscillator):
    with pytest.raises(InputError, match=r"x20: must be a finite number"):
        Guess(switches=[[]], tf=1.0, free0=[math.nan]).resolve(oscillator)


# -- records: the generic names, and back ---------------------------------------------------
def test_a_generic_solution_has_generic_records_and_no_arm_names(oscillator):
    entry = LIBRARY["oscillator_free_start"]
    sol = sto.solve(oscillator, entry.guess)
    rec = sol.to_dict()
    assert {"switches", "signs0", "free0"} <= set(rec) and not set(ARM_FIELDS) & set(rec)
    assert rec["signs0"] == sol.signs0 == [-1] and rec["free0"] == sol.free0
    assert abs(sol.free0[0] - 1.0) < 1e-8  # x2(0) = 1 (the library's closed form)
    with pytest.raises(AttributeError):
        sol.ts  # noqa: B018 - the arm's name is the arm's alone
    back = Guess.from_record(rec)
    assert back.switches == rec["switches"] and back.tf == rec["tf"]
    again = sto.solve(oscillator, back)
    assert again.converged and again.tf == pytest.approx(sol.tf, abs=1e-8)


# -- the arm's words -------------------------------------------------------------------------
def test_the_arm_words_are_the_generic_fields():
    g = sto.Guess(ts=[1.08], te=[0.56], tf=2.16, theta_e0=0.16, us0=-1, ue0=1)
    assert sto.Guess is ArmGuess and isinstance(g, Guess)
    assert (g.switches, g.signs0, g.free0) == ([[1.08], [0.56]], (-1, 1), [0.16])
    assert (g.ts, g.te, g.theta_e0, g.us0, g.ue0) == ([1.08], [0.56], 0.16, -1, 1)
    assert g == ArmGuess(switches=[[1.08], [0.56]], tf=2.16, signs0=(-1, 1), free0=[0.16])
    assert repr(g).startswith("ArmGuess(ts=[1.08], te=[0.56], tf=2.16, theta_e0=0.16")


def test_sto_guess_takes_the_generic_fields_too(robot):
    g = sto.Guess(switches=[[1.0], [], []], tf=9.0, signs0=[1, 1, 1])
    assert g.resolve(robot)[:2] == ([[1.0], [], []], (1, 1, 1))
    with pytest.raises(InputError, match=r"switches\[0\]"):
        sto.Guess(switches=[[10.0], [], []], tf=9.0).resolve(robot)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(ts=[1.2, 1.0], te=[0.5], tf=2.0), r"^ts: .*strictly increasing"),
        (dict(ts=[1.0], te=[2.5], tf=2.0), r"^te: .*0 < value < 2"),
        (dict(ts=[1.0], te=[0.5], tf=2.0, us0=1, ue0=2), r"^us0/ue0: .*\+1 or -1"),
        (dict(ts=[1.0], te=[0.5], tf=2.0, theta_e0="x"), r"^theta_e0: must be a finite"),
    ],
)
def test_arm_errors_name_the_arm_fields(kwargs, message):
    problem = sto.GivenDistance(sto.TwoLinkArm(), 1.4)
    with pytest.raises(InputError, match=message):
        sto.Guess(**kwargs).resolve(problem)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(us0=1), "us0/ue0"),
        (dict(ue0=-1, signs0=[1, -1]), "us0/ue0"),
    ],
)
def test_arm_signs_are_not_half_given(kwargs, field):
    with pytest.raises(InputError, match=f"^{field}:"):
        sto.Guess(tf=2.0, **kwargs)


def test_theta_e0_is_ignored_where_nothing_is_free():
    arm = sto.TwoLinkArm()
    fixed = sto.FixedEndpoints(arm, (0.0, 0.0), (math.radians(135), math.radians(-360)))
    g = sto.Guess(ts=[0.9, 1.5, 2.1], te=[1.5], tf=3.0, theta_e0=0.3)
    assert g.resolve(fixed)[2].shape == (0,)


def test_arm_records_read_back_in_either_vocabulary():
    arm_rec = {"tf": 2.16, "ts": [1.08], "te": [0.56], "theta_e0": 0.16, "us0": -1, "ue0": 1}
    generic = {"tf": 2.16, "switches": [[1.08], [0.56]], "signs0": [-1, 1], "free0": [0.16]}
    a, b = ArmGuess.from_record(arm_rec), ArmGuess.from_record(generic)
    problem = sto.GivenDistance(sto.TwoLinkArm(), 1.4)
    ra, rb = a.resolve(problem), b.resolve(problem)
    assert ra[:2] == rb[:2] and ra[3] == rb[3]
    np.testing.assert_array_equal(ra[2], rb[2])


def test_arm_solution_names_come_from_its_problem():
    problem = sto.GivenDistance(sto.TwoLinkArm(), 1.4)
    sol = sto.solve(problem, sto.Guess(ts=[1.08], te=[0.56], tf=2.16, theta_e0=0.16))
    assert (
        list(sol.fields())
        == list(ARM_FIELDS)
        == list(problem.solution_fields([[], []], [1, 1], []))
    )
    assert (sol.ts, sol.te) == tuple([float(v) for v in s] for s in sol.switches)
    assert (sol.us0, sol.ue0) == tuple(sol.signs0) and sol.theta_e0 == sol.free0[0]
    assert {"ts", "te", "theta_e0"} <= set(dir(sol))
    rec = sol.to_dict()
    assert [k for k in rec if k in ARM_FIELDS] == list(ARM_FIELDS)
    assert list(rec).index("theta_e0") == list(rec).index("tf") + 1


def test_dataclasses_replace_changes_what_it_names():
    """replace() passes every generic field beside the arm word it changes: the arm word
    wins (no signs after replace(g, us0=None, ue0=None); the stability harness's
    no-signs solves kept their signs before)."""
    import dataclasses

    g = sto.Guess(ts=[1.0], te=[0.5], tf=2.0, theta_e0=0.1, us0=-1, ue0=1)
    assert dataclasses.replace(g, us0=None, ue0=None).signs0 is None
    h = dataclasses.replace(g, ts=[1.1], theta_e0=0.2)
    assert (h.ts, h.te, h.theta_e0, h.signs0, h.tf) == ([1.1], [0.5], 0.2, (-1, 1), 2.0)
