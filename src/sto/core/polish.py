"""The polish of a one-parameter family of solves (a sweep over D, a regime map): passes
up and down the grid, each point warm-started from its neighbour's best, until no point
improves. It catches minima that no anchor's branch reached; the arm's sweeps
(:mod:`sto.arm.sweep`) and the robots' regime maps (:mod:`sto.robots.regime_map`) use it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from sto.core.constants import POLISH_PASSES, SAME_SOLUTION_TF
from sto.core.solution import Guess, Solution


class Grid(Protocol):
    """What :func:`polish` needs of a family of solves."""

    Ds: list[float]  # the grid, in order
    results: dict  # D -> [(Solution, how it was found)]

    def best(self, D: float) -> tuple[Solution, str] | None: ...

    def solve_at(self, D: float, guess: Guess) -> Solution: ...

    def say(self, message: str) -> None: ...


def polish(grid: Grid, guess_of: Callable[[Solution], Guess]) -> None:
    """At most :data:`~sto.core.constants.POLISH_PASSES` passes up and down ``grid``:
    each point solved from ``guess_of`` its previous neighbour's best, kept where that is
    faster than the point's own best by more than
    :data:`~sto.core.constants.SAME_SOLUTION_TF` (relative); stops after a pass in which
    no point improved."""
    Ds = grid.Ds
    for p in range(POLISH_PASSES):
        improved = 0
        for order in (range(1, len(Ds)), range(len(Ds) - 2, -1, -1)):
            for k in order:
                nb = grid.best(Ds[k - order.step])
                cur = grid.best(Ds[k])
                if nb is None:
                    continue
                sol = grid.solve_at(Ds[k], guess_of(nb[0]))
                if sol.converged and (
                    cur is None or sol.tf < cur[0].tf - SAME_SOLUTION_TF * sol.tf
                ):
                    grid.results[Ds[k]].append((sol, f"{nb[1]} (polish {p + 1})"))
                    improved += 1
        grid.say(f"polish pass {p + 1}: {improved} points improved")
        if not improved:
            break
