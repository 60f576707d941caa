"""The user-facing guess and solution objects."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from sto.core.pontryagin import Certificate
from sto.core.problem import Problem
from sto.core.simulate import Structure, schedule
from sto.core.status import Status, status_of
from sto.errors import InputError, check_number

__all__ = ["Guess", "Solution", "Status", "status_of"]


@dataclass
class Guess:
    """A first guess of the switch times (Sec. "Obtaining Good Initial Guesses"), any system.

    ``switches`` holds one list of switch times per control (ascending, inside (0, tf)),
    ``tf`` the final time, ``signs0`` the initial sign of each control (+1 or -1; when
    missing, :func:`sto.solve` tries the problem's sign patterns) and ``free0`` the free
    initial values x0^(k1), one per ``problem.free_names`` (when missing, the problem's
    defaults). A system may add its own vocabulary in a subclass
    (:class:`sto.arm.guess.ArmGuess`, which is ``sto.Guess``).
    """

    switches: Sequence[Sequence[float]] = ()
    tf: float = 1.0
    signs0: Sequence[int] | None = None
    free0: Sequence[float] | None = None

    @classmethod
    def from_record(cls, record) -> Guess:
        """The guess that holds a solution record's own switch structure (a JSON record of
        ``Solution.to_dict`` or a local minimum of the search, in the generic names of
        :meth:`sto.core.problem.Problem.solution_fields`)."""
        return cls(
            switches=[list(v) for v in record["switches"]],
            tf=float(record["tf"]),
            signs0=record.get("signs0"),
            free0=record.get("free0"),
        )

    # -- the names of the fields in error messages; a subclass renames them -------------
    def switch_labels(self, m: int) -> list[str]:
        """The name of each control's switch list in error messages."""
        return [f"switches[{i}]" for i in range(m)]

    def signs_label(self) -> str:
        """The name of the initial signs in error messages."""
        return "signs0"

    # -- validation -------------------------------------------------------------------
    def resolve(self, problem: Problem):
        """Validate against ``problem``: (switch lists, signs0 or None, p0, tf).

        Raises
        ------
        InputError
            Naming the field and its allowed range.
        """
        m = problem.system.m
        tf = check_number("tf", self.tf, lo=0.0, lo_open=True)
        lists = [list(s) for s in self.switches]
        if len(lists) != m:
            raise InputError("switches", f"needs one list of switch times per control ({m})")
        clean = []
        for name, s in zip(self.switch_labels(m), lists, strict=True):
            vals = [check_number(name, v, lo=0.0, hi=tf, lo_open=True, hi_open=True) for v in s]
            if any(b <= a for a, b in zip(vals, vals[1:], strict=False)):
                raise InputError(name, "switch times must be strictly increasing", s)
            clean.append(vals)
        signs = None
        if self.signs0 is not None:
            signs = tuple(self.signs0)
            if len(signs) != m or any(v not in (-1, 1) for v in signs):
                raise InputError(
                    self.signs_label(), f"one initial sign per control ({m}), each +1 or -1", signs
                )
            signs = tuple(int(v) for v in signs)
        return clean, signs, self.free_values(problem), tf

    def free_values(self, problem: Problem) -> np.ndarray:
        """x0^(k1) of the guess, shape (k1,): ``free0`` validated (one finite value per
        ``problem.free_names``), or ``problem.default_free()`` without it."""
        if self.free0 is None:
            return np.array(problem.default_free(), float)
        vals = list(self.free0)
        if len(vals) != problem.k1:
            names = ", ".join(problem.free_names) or "none"
            raise InputError("free0", f"one value per free initial quantity ({names})", vals)
        out = [check_number(nm, v) for nm, v in zip(problem.free_names, vals, strict=True)]
        return np.array(out, float)


@dataclass
class Solution:
    """A solved minimum-time problem with its optimality certificate.

    ``status`` is one of the words of :func:`status_of`: ``"strict local minimum"``,
    ``"extremal"``, ``"extremal, singular arc approximated"`` or ``"not converged:
    <failed checks>"``; ``converged`` is True for the first three (the optimizer
    converged and every first-order check of the certificate passed).

    ``switches``, ``signs0`` and ``free0`` are the switch structure in any system; the
    problem may name it in its own words (:meth:`Problem.solution_fields`; the arm's:
    :mod:`sto.arm.guess`), which are read as attributes too and are the keys of
    :meth:`to_dict`.
    """

    problem: Problem
    structure: Structure
    z: np.ndarray
    status: str
    certificate: Certificate
    iterations: int
    evaluations: int
    method: str
    seconds: float
    message: str
    history: dict = field(repr=False, default_factory=dict)
    log: list = field(repr=False, default_factory=list)
    n_grid: int = 0
    local_minima: list = field(default_factory=list)
    transform: str = "identity"

    # -- the numbers ------------------------------------------------------------------
    @property
    def verdict(self) -> Status:
        """What is proven (:meth:`Status.of` the certificate; ``status`` is its word)."""
        return Status.of(self.certificate)

    @property
    def converged(self) -> bool:
        """First-order conditions hold (every status but ``Status.NOT_CONVERGED``)."""
        return self.verdict.first_order

    @property
    def tf(self) -> float:
        """Minimum time found (time units)."""
        return float(self.z[-1])

    @property
    def switches(self) -> list[np.ndarray]:
        """Switch times of each control, ascending (time units)."""
        return self.structure.split(self.z)[0]

    @property
    def signs0(self) -> list[int]:
        """Initial sign of each control (+1 or -1)."""
        return [int(v) for v in self.structure.signs0]

    @property
    def free0(self) -> list[float]:
        """The free initial values x0^(k1), one per ``problem.free_names``."""
        return [float(v) for v in self.structure.split(self.z)[1]]

    # -- the problem's own names ------------------------------------------------------
    def fields(self) -> dict:
        """The switch structure under the problem's names, in record order
        (:meth:`sto.core.problem.Problem.solution_fields`); each is an attribute too."""
        return self.problem.solution_fields(self.switches, self.signs0, self.free0)

    def __getattr__(self, name: str):
        # only called when normal lookup fails: a name of the problem's own (fields()).
        # Private names, the class's own properties and a half-built object (unpickling)
        # are not looked up, so the lookup cannot recurse.
        d = self.__dict__
        if name.startswith("_") or hasattr(type(self), name) or "problem" not in d:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        fields = self.fields()
        if name not in fields:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        return fields[name]

    def __dir__(self):
        own = self.fields() if "problem" in self.__dict__ else {}
        return sorted({*super().__dir__(), *own})

    # -- time histories ---------------------------------------------------------------
    def _nodes(self):
        if "nodes" not in self.history:
            sched = schedule(self.structure, self.z)
            system = self.problem.system
            p0 = self.structure.split(self.z)[1]
            x0, _ = self.problem.initial_state(p0)
            U = sched.signs * system.bounds
            T, X, arc = system.nodes_arcs(x0, sched.times, U, self.tf / self.n_grid)
            F = system.rhs_many(X, U[arc])
            self.history["nodes"] = (T, X, arc, F, sched, U)
        return self.history["nodes"]

    def trajectory(self, t) -> np.ndarray:
        """State at time(s) t in [0, tf]: cubic Hermite between the RK4 nodes of each arc.

        The interpolant is built per arc, so it never smears a switch.
        """
        # imported here: scipy.interpolate costs ~0.4 s to import, and most processes
        # that load a Solution (figures, tables, animations) never interpolate one
        from scipy.interpolate import CubicHermiteSpline

        T, X, arc, F, sched, U = self._nodes()
        t = np.atleast_1d(np.asarray(t, float))
        out = np.empty((len(t), X.shape[1]))
        k_of_t = np.clip(np.searchsorted(sched.times, t, side="right") - 1, 0, len(U) - 1)
        for k in np.unique(k_of_t):
            idx = np.flatnonzero((arc == k) | (np.r_[arc[1:], -1] == k))
            sel = k_of_t == k
            if len(idx) < 2:
                out[sel] = X[idx[0]] if len(idx) else X[0]
                continue
            Fk = self.problem.system.rhs_many(X[idx], np.repeat(U[k][None], len(idx), 0))
            out[sel] = CubicHermiteSpline(T[idx], X[idx], Fk)(t[sel])
        return out if np.ndim(t) else out[0]

    def controls(self, t) -> np.ndarray:
        """Control values at time(s) t, shape (len(t), m)."""
        sched = schedule(self.structure, self.z)
        t = np.atleast_1d(np.asarray(t, float))
        k = np.clip(np.searchsorted(sched.times, t, side="right") - 1, 0, len(sched.signs) - 1)
        return sched.signs[k] * self.problem.system.bounds

    def to_dict(self) -> dict:
        """The JSON record of ``sto solve --json``."""
        d = dict(self.problem.describe())
        d["tf"] = self.tf
        d.update(self.fields())
        d.update(
            {
                "status": self.status,
                "iterations": self.iterations,
                "seconds": self.seconds,
                "method": self.method,
                "message": self.message,
                "canonical_transform": self.transform,
                "certificate": self.certificate.to_dict(),
            }
        )
        return d
