"""The arm's names of a switch structure, and its guess form (``sto.Guess``).

The core speaks of ``switches`` (one list per control), ``signs0`` and ``free0``
(:class:`sto.core.solution.Guess`). The two-link arm names them after the paper: the
shoulder and elbow switch times ``ts`` and ``te``, the initial signs ``us0`` and ``ue0``
of u_s and u_e, and the free initial elbow angle ``theta_e0`` (radians; given-distance
problems). :func:`arm_fields` is the one place where the generic structure gets these
names (the keys of the arm's JSON records and local minima, the attributes
``Solution.ts`` etc.); :class:`ArmGuess` reads them back.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sto.core.problem import Problem
from sto.core.solution import Guess
from sto.errors import InputError, check_number

__all__ = ["ARM_FIELDS", "ArmGuess", "arm_fields"]

ARM_FIELDS = ("theta_e0", "ts", "te", "us0", "ue0")  # record order (Solution.to_dict)


def arm_fields(switches, signs0, free0) -> dict:
    """The arm's names of a switch structure, in record order (:data:`ARM_FIELDS`):
    theta_e0 (None where nothing is free: fixed end points), ts and te (lists of float),
    us0 and ue0 (int)."""
    return {
        "theta_e0": float(free0[0]) if len(free0) else None,
        "ts": [float(v) for v in switches[0]],
        "te": [float(v) for v in switches[1]],
        "us0": int(signs0[0]),
        "ue0": int(signs0[1]),
    }


_UNSET: Any = object()  # an arm word not given (None given: "none", e.g. no signs)


def _merge_switches(ts, te, switches):
    """The switch lists from ``ts``/``te`` (either given) and ``switches``."""
    if ts is _UNSET and te is _UNSET:
        return [[], []] if switches is None else switches
    if switches is not None and len(switches) != 2:
        raise InputError("switches", "ts/te are the arm's two controls' switch lists")
    old = [[], []] if switches is None else [list(v) for v in switches]
    return [old[0] if ts is _UNSET else list(ts or ()), old[1] if te is _UNSET else list(te or ())]


def _merge_signs(us0, ue0, signs0):
    """The initial signs from ``us0``/``ue0`` (both or neither) and ``signs0``."""
    if us0 is _UNSET and ue0 is _UNSET:
        return signs0
    us0 = None if us0 is _UNSET else us0
    ue0 = None if ue0 is _UNSET else ue0
    if (us0 is None) != (ue0 is None):
        raise InputError("us0/ue0", "give both initial signs or neither")
    if us0 is None:
        return None  # e.g. dataclasses.replace(guess, us0=None, ue0=None): no signs
    return (us0, ue0)


@dataclass(init=False, eq=False)
class ArmGuess(Guess):
    """A first guess in the arm's words or the generic ones (``sto.Guess``).

    ``ArmGuess(ts=[...], te=[...], tf=..., theta_e0=..., us0=..., ue0=...)``: shoulder
    switch times ``ts``, elbow switch times ``te``, final time ``tf``, optionally the
    initial elbow angle ``theta_e0`` (radians; given-distance problems; ignored where
    nothing is free, and wrapped by 2 pi beyond +-2 pi) and both initial control signs
    ``us0``, ``ue0`` (+1 or -1; when missing, :func:`sto.solve` tries the problem's sign
    patterns). Any other system passes the generic fields of
    :class:`sto.core.solution.Guess` instead: ``switches`` (one list per control),
    ``signs0`` and ``free0``. An arm word given (None too: ``us0=None, ue0=None`` is "no
    signs") wins over its generic field, so that ``dataclasses.replace`` changes what it
    names. Error messages name the fields as they were given.
    """

    # which parts were given in the arm's words ("switches", "signs", "free"): a field,
    # so that dataclasses.replace carries it to the new guess
    arm: frozenset = field(default=frozenset(), repr=False)

    def __init__(
        self,
        ts: Sequence[float] = _UNSET,
        te: Sequence[float] = _UNSET,
        tf: float = 1.0,
        theta_e0: float | None = _UNSET,
        us0: int | None = _UNSET,
        ue0: int | None = _UNSET,
        switches: Sequence[Sequence[float]] | None = None,
        signs0: Sequence[int] | None = None,
        free0: Sequence[float] | None = None,
        arm: frozenset = frozenset(),
    ):
        # An arm word given (even None) names that part of the guess and wins over the
        # generic field (dataclasses.replace passes every field beside the one it
        # changes: replace(g, us0=None, ue0=None) drops the signs, replace(g, ts=[...])
        # replaces the shoulder's switch times)
        switches = _merge_switches(ts, te, switches)
        signs0 = _merge_signs(us0, ue0, signs0)
        if theta_e0 is not _UNSET:
            free0 = None if theta_e0 is None else [theta_e0]
        super().__init__(switches=switches, tf=tf, signs0=signs0, free0=free0)
        words = set(arm)
        for part, given, kept in (
            ("switches", ts is not _UNSET or te is not _UNSET, True),
            ("signs", us0 is not _UNSET or ue0 is not _UNSET, self.signs0 is not None),
            ("free", theta_e0 is not _UNSET, self.free0 is not None),
        ):
            if given:
                words.add(part) if kept else words.discard(part)
        self.arm = frozenset(words)
        self._arm_switches = "switches" in words
        self._arm_signs = "signs" in words
        self._arm_free = "free" in words

    def __repr__(self) -> str:
        if not (self._arm_switches and len(self.switches) == 2):
            return super().__repr__()
        return (
            f"{type(self).__name__}(ts={self.ts!r}, te={self.te!r}, tf={self.tf!r}, "
            f"theta_e0={self.theta_e0!r}, us0={self.us0!r}, ue0={self.ue0!r})"
        )

    @classmethod
    def from_record(cls, record) -> ArmGuess:
        """The guess that holds a record's own switch structure: the arm's keys (a JSON
        record of ``Solution.to_dict``, a sweep or case row, a local minimum of the
        search) or the generic ones (:meth:`sto.core.solution.Guess.from_record`)."""
        if "switches" in record:
            return super().from_record(record)
        return cls(
            ts=list(record["ts"]),
            te=list(record["te"]),
            tf=float(record["tf"]),
            theta_e0=record.get("theta_e0"),
            us0=record.get("us0"),
            ue0=record.get("ue0"),
        )

    # -- the arm's names --------------------------------------------------------------
    @property
    def ts(self) -> list[float]:
        """Switch times of the first control (the shoulder)."""
        return list(self.switches[0]) if len(self.switches) else []

    @property
    def te(self) -> list[float]:
        """Switch times of the second control (the elbow); [] without one."""
        return list(self.switches[1]) if len(self.switches) > 1 else []

    @property
    def theta_e0(self) -> float | None:
        """The first free initial value (theta_e(t0), rad), or None."""
        return self.free0[0] if self.free0 is not None and len(self.free0) else None

    @property
    def us0(self) -> int | None:
        """Initial sign of u_s, or None."""
        return self.signs0[0] if self.signs0 is not None else None

    @property
    def ue0(self) -> int | None:
        """Initial sign of u_e, or None."""
        return self.signs0[1] if self.signs0 is not None and len(self.signs0) > 1 else None

    # -- validation in the words the guess was given in ------------------------------
    def switch_labels(self, m: int) -> list[str]:
        """``ts``, ``te`` where the guess was given so."""
        return ["ts", "te"] if self._arm_switches and m == 2 else super().switch_labels(m)

    def signs_label(self) -> str:
        """``us0/ue0`` where the guess was given so."""
        return "us0/ue0" if self._arm_signs else super().signs_label()

    def free_values(self, problem: Problem) -> np.ndarray:
        """x0^(k1); a ``theta_e0`` is ignored where nothing is free (fixed end points) and,
        an angle, takes any finite value: beyond +-2 pi (e.g. 2 pi + 1e-9 from a
        collocation) it is wrapped."""
        if not self._arm_free:
            return super().free_values(problem)
        if not problem.k1:
            return np.array(problem.default_free(), float)
        the0 = check_number("theta_e0", self.free0[0])
        if abs(the0) > 2 * math.pi:
            the0 = math.remainder(the0, 2 * math.pi)
        return np.array([the0], float)
