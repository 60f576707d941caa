"""Boundary conditions of a minimum-time problem, Eqs (7)-(9).

A problem adds to a bang-bang system the initial state, with k1 free components
x0^(k1) (Eq. 7), the q terminal conditions Psi(x(tf), x0^(k1)) = 0 with their Jacobians
(Eq. 8), and the cost J = tf (Eq. 9). The STO core sees only this interface, plus a few
optional hooks (canonical form, equivalent problems, search starts) with generic defaults.
"""

from __future__ import annotations

import numpy as np

from sto.core.system import BangBangSystem

__all__ = ["Problem"]


class Problem:
    """Interface: ``system``, ``free_names`` (the k1 free initial quantities),
    :meth:`initial_state` and :meth:`terminal`."""

    system: BangBangSystem
    kind: str = "problem"
    free_names: tuple[str, ...] = ()
    psi_names: tuple[str, ...] = ()

    @property
    def k1(self) -> int:
        return len(self.free_names)

    @property
    def q(self) -> int:
        return len(self.psi_names)

    def initial_state(self, p0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """x(t0) and d x(t0) / d p0, shape (n,) and (n, k1): Eq. (7)."""
        raise NotImplementedError

    def terminal(self, xf: np.ndarray, p0: np.ndarray):
        """Psi (q,), Psi_x (q, n) and Psi_p0 (q, k1): Eq. (8)."""
        raise NotImplementedError

    def default_free(self) -> np.ndarray:
        return np.zeros(self.k1)

    def describe(self) -> dict:
        """The problem's parameters, as the keys of a JSON record."""
        return {"problem": self.kind}

    # --- hooks: problem-specific behaviour the core calls, with generic defaults ---

    def canonical(self, structure, z: np.ndarray, xf: np.ndarray):
        """(name, structure, z) of the image of a solution that is reported; problems with
        symmetries override it (the arm: mirror and time reversal). Default: identity."""
        return "identity", structure, z

    def equivalents(self) -> list[Problem] | None:
        """Problems to solve instead of this one, where its own conditions are degenerate
        (the arm at D = 4); the best of their solutions answers it. Default: None."""
        return None

    def rough_tf(self) -> float:
        """A time scale for the starts of the no-guess search (time units). Default 1."""
        return 1.0

    def search_starts(self, progress=None, **options) -> list | None:
        """The starts of the no-guess search, or None for the generic enumeration
        :func:`sto.core.search.structure_starts` (default). A list of
        :class:`sto.core.search.Start` (run first) and tiers, callables ``tier(found)``
        returning Starts, run while the search's stopping rule allows
        (:func:`sto.core.search.global_search`). ``progress`` is a callable taking one
        message line, or None."""
        if options:
            raise TypeError(f"unknown search options for {self.kind}: {sorted(options)}")
        return None
