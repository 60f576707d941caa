"""Boundary conditions of a minimum-time problem, Eqs (7)-(9).

A problem adds to a bang-bang system the initial state, with k1 free components
x0^(k1) (Eq. 7), the q terminal conditions Psi(x(tf), x0^(k1)) = 0 with their Jacobians
(Eq. 8), and the cost J = tf (Eq. 9). The STO core sees only this interface, plus a few
optional hooks (canonical form, equivalent problems, search starts, the names of a
solution's switch structure) with generic defaults.
"""

from __future__ import annotations

import itertools

import numpy as np

from sto.core.system import BangBangSystem

__all__ = ["Problem", "sign_patterns"]


def sign_patterns(m: int) -> list[tuple[int, ...]]:
    """All 2^m initial sign patterns (+1/-1 per control)."""
    return [tuple(p) for p in itertools.product((-1, 1), repeat=m)]


class Problem:
    """Interface: ``system``, ``free_names`` (the k1 free initial quantities),
    :meth:`initial_state` and :meth:`terminal`."""

    system: BangBangSystem
    kind: str = "problem"
    free_names: tuple[str, ...] = ()
    psi_names: tuple[str, ...] = ()

    @property
    def k1(self) -> int:
        """Number of free initial quantities x0^(k1) (Eq. 7)."""
        return len(self.free_names)

    @property
    def q(self) -> int:
        """Number of terminal conditions Psi (Eq. 8)."""
        return len(self.psi_names)

    def initial_state(self, p0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """x(t0) and d x(t0) / d p0, shape (n,) and (n, k1): Eq. (7)."""
        raise NotImplementedError

    def terminal(self, xf: np.ndarray, p0: np.ndarray):
        """Psi (q,), Psi_x (q, n) and Psi_p0 (q, k1): Eq. (8)."""
        raise NotImplementedError

    def terminal_value(self, xf: np.ndarray, p0: np.ndarray) -> np.ndarray:
        """Psi (q,) alone (the first result of :meth:`terminal`, the same numbers): what
        an evaluation without the Jacobian needs. A problem whose Jacobians cost more
        than Psi may override it."""
        return self.terminal(xf, p0)[0]

    def initial_state_symbolic(self, p0):
        """x(t0) of Eq. (7) for a CasADi symbol ``p0`` (k1,): a CasADi expression (n,).

        Used for the second derivatives (:mod:`sto.core.second_order`). Default: the
        constant initial state when nothing is free (k1 = 0).
        """
        if self.k1:
            raise NotImplementedError(f"{type(self).__name__} has no initial_state_symbolic")
        return self.initial_state(np.zeros(0))[0]

    def terminal_symbolic(self, xf, p0):
        """Psi of Eq. (8) for CasADi symbols ``xf`` (n,), ``p0`` (k1,): an expression (q,).

        Used for the second derivatives (:mod:`sto.core.second_order`); problems without
        it get "undecided" SSC verdicts.
        """
        raise NotImplementedError(f"{type(self).__name__} has no terminal_symbolic")

    def symbolic_key(self):
        """What :meth:`terminal_symbolic` and :meth:`initial_state_symbolic` depend on
        (hashable): problems of the same class and key share one set of compiled
        terminal second derivatives (:mod:`sto.core.second_order`), so a sweep that
        builds a new problem for every solve builds them once per key. Default None: no
        sharing (built once per instance)."""
        return None

    def default_free(self) -> np.ndarray:
        """Starting values of the free initial quantities, shape (k1,)."""
        return np.zeros(self.k1)

    def describe(self) -> dict:
        """The problem's parameters, as the keys of a JSON record."""
        return {"problem": self.kind}

    def solution_fields(self, switches, signs0, free0) -> dict:
        """A solution's switch structure under the problem's own names, in record order:
        the keys of ``Solution.to_dict`` after ``tf`` and of the search's local minima,
        read back by ``Guess.from_record`` (or a system's own guess form), and attributes
        of :class:`sto.core.solution.Solution`. ``switches``: one array of switch times per
        control; ``signs0``: the initial signs; ``free0``: x0^(k1). Default: the generic
        names ``switches``, ``signs0`` and ``free0``."""
        return {
            "switches": [[float(v) for v in s] for s in switches],
            "signs0": [int(v) for v in signs0],
            "free0": [float(v) for v in free0],
        }

    def wrap_free(self, free0: np.ndarray) -> np.ndarray:
        """The free initial values x0^(k1) mapped into one period where the problem is
        periodic in them (the Seed's guess reports them so). Default: unchanged."""
        return free0

    # --- hooks: problem-specific behaviour the core calls, with generic defaults ---

    def canonical(self, structure, z: np.ndarray, xf: np.ndarray):
        """(name, structure, z) of the image of a solution that is reported; problems with
        symmetries override it (the arm: mirror and time reversal). Default: identity."""
        return "identity", structure, z

    def start_images(self, structure, z: np.ndarray) -> list:
        """Images (structure, z) of a start under exact symmetries of the problem that map
        z to z (no free initial state is changed): a search that has solved a start
        skips its images, which lead to the images of the same minima. Default: none."""
        return []

    def sign_patterns(self) -> list[tuple[int, ...]]:
        """The initial sign patterns a guess without signs is solved from, the likeliest
        first; where a symmetry maps a start (signs, switch times, x0^(k1)) of one pattern
        onto a start of another that a guess stands for as well, only one of the two is
        needed. Default: all 2^m patterns (:func:`sign_patterns`)."""
        return sign_patterns(self.system.m)

    def equivalents(self) -> list[Problem] | None:
        """Problems to solve instead of this one, where its own conditions are degenerate;
        the best of their solutions answers it (its message adds
        :meth:`equivalents_note`). Default: None."""
        return None

    def equivalents_note(self, merged: bool) -> str:
        """What a solution found through :meth:`equivalents` adds to its message;
        ``merged``: the solution lists the local minima of all of them (the search),
        otherwise it is the best of their solutions."""
        return "solved as the equivalent problems" if merged else "solved as an equivalent problem"

    def rough_tf(self) -> float:
        """A time scale for the starts of the no-guess search (time units). Default 1."""
        return 1.0

    def search_starts(self, progress=None, **options) -> list | None:
        """The starts of the no-guess search, or None for the generic ones (default):
        the continuous relaxation's, :func:`sto.core.relaxation.relaxation_starts`, with
        the enumeration :func:`sto.core.search.structure_starts` as the fallback. A list of
        :class:`sto.core.search.Start` (run first) and tiers, callables ``tier(found)``
        returning Starts, run while the search's stopping rule allows
        (:func:`sto.core.search.global_search`). ``progress`` is a callable taking one
        message line, or None."""
        if options:
            raise TypeError(f"unknown search options for {self.kind}: {sorted(options)}")
        return None
