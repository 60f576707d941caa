"""Starts of the generic collocation: a bang-bang guess averaged exactly onto the mesh and
simulated for the node states, and the broad starts (zero controls, random bang-bang
controls from a fixed seed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sto.core.collocation.nlp import simulator
from sto.core.problem import Problem

__all__ = ["CollocationStart", "as_start", "broad_starts", "RANDOM_STARTS", "RANDOM_SEED"]

RANDOM_STARTS = 4  # broad_starts: random bang-bang starts beside the zero-control one
RANDOM_SEED = 3133  # ... drawn from np.random.default_rng(RANDOM_SEED)
RANDOM_SWITCHES = 3  # ... with 1 to this many switches per control
RANDOM_TF = (0.8, 2.0)  # ... and tf = rough_tf x U(RANDOM_TF)


@dataclass(frozen=True)
class CollocationStart:
    """One start: a name, tf, the free initial values p0 (k1,) and the controls, either
    bang-bang (``switches`` per control and ``signs0``) or piecewise constant on a mesh
    (``breaks`` (K + 1,) and ``values`` (K, m)); ``warm``: solve it with the small
    barrier start of a near-optimal point."""

    name: str
    tf: float
    free0: tuple[float, ...]
    switches: tuple[tuple[float, ...], ...] = ()
    signs0: tuple[int, ...] = ()
    breaks: np.ndarray | None = None
    values: np.ndarray | None = None
    warm: bool = False

    def controls(self, t: np.ndarray, bounds: np.ndarray) -> np.ndarray:
        """The interval averages (len(t) - 1, m) of the start's controls on the mesh t."""
        if self.breaks is not None:
            return np.column_stack(
                [pc_average(t, self.breaks, self.values[:, i]) for i in range(len(bounds))]
            )
        out = []
        for i, b in enumerate(bounds):
            tf = float(t[-1])
            sw = sorted(float(s) for s in self.switches[i] if 0.0 < float(s) < tf)
            breaks = np.array([0.0, *sw, tf])
            vals = self.signs0[i] * b * (-1.0) ** np.arange(len(breaks) - 1)
            out.append(pc_average(t, breaks, vals))
        return np.column_stack(out)


def pc_average(t: np.ndarray, breaks: np.ndarray, vals: np.ndarray) -> np.ndarray:
    """Exact averages over the intervals of the mesh ``t`` of a piecewise constant signal
    (``vals[k]`` on ``[breaks[k], breaks[k + 1])``; time beyond the last break holds the
    last value)."""
    tf = max(float(t[-1]), float(breaks[-1]))
    breaks = np.append(np.asarray(breaks, float), tf + 1.0)
    vals = np.append(np.asarray(vals, float), vals[-1])
    cum = np.concatenate([[0.0], np.cumsum(np.diff(breaks) * vals)])
    return np.diff(np.interp(t, breaks, cum)) / np.diff(t)


def as_start(problem: Problem, guess, name: str = "guess") -> CollocationStart:
    """A warm :class:`CollocationStart` from a :class:`sto.core.solution.Guess` or a
    :class:`sto.core.solution.Solution` (anything with ``switches``, ``tf``, ``signs0``
    and ``free0``): missing signs are +1, missing free values the problem's defaults."""
    m, k1 = problem.system.m, problem.k1
    switches = tuple(tuple(float(v) for v in s) for s in guess.switches)
    if len(switches) != m:
        raise ValueError(f"{name}: one switch list per control ({m}), got {len(switches)}")
    signs = guess.signs0 if guess.signs0 is not None else [1] * m
    free = guess.free0 if guess.free0 is not None else problem.default_free()
    free = tuple(float(v) for v in np.ravel(free))
    if len(free) != k1:
        raise ValueError(f"{name}: one free initial value per {problem.free_names}")
    signs = tuple(1 if v >= 0 else -1 for v in signs)
    return CollocationStart(name, float(guess.tf), free, switches, signs, warm=True)


def broad_starts(
    problem: Problem, n: int = RANDOM_STARTS, seed: int = RANDOM_SEED
) -> list[CollocationStart]:
    """The broad starts: zero controls at tf = rough_tf, then ``n`` random bang-bang
    starts (1 to ``RANDOM_SWITCHES`` switches per control at uniform random times, random
    initial signs, tf = rough_tf x U(RANDOM_TF)) from ``np.random.default_rng(seed)``;
    the free initial values at the problem's defaults."""
    m, tf0 = problem.system.m, float(problem.rough_tf())
    free = tuple(float(v) for v in problem.default_free())
    zero = CollocationStart(
        "zero controls", tf0, free, breaks=np.array([0.0, tf0]), values=np.zeros((1, m))
    )
    out = [zero]
    rng = np.random.default_rng(seed)
    for j in range(n):
        tf = tf0 * rng.uniform(*RANDOM_TF)
        counts = rng.integers(1, RANDOM_SWITCHES + 1, size=m)
        switches = tuple(tuple(sorted(rng.uniform(0.0, tf, size=c).tolist())) for c in counts)
        signs = tuple(int(s) for s in rng.choice((-1, 1), size=m))
        out.append(CollocationStart(f"random {j}", tf, free, switches, signs))
    return out


def initial_point(
    problem: Problem, start: CollocationStart, N: int, substeps: int
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """tf, p0, node states X (N + 1, n) and controls U (N, m) of a start: the controls
    averaged on the mesh, the states integrated from x0(p0) (Eq. 7) by the NLP's own RK4
    steps; where that integration blows up, the states are held at x0."""
    sys = problem.system
    tf = float(start.tf)
    p0 = np.asarray(start.free0, float)
    t = np.linspace(0.0, tf, N + 1)
    U = start.controls(t, np.asarray(sys.bounds, float))
    x0 = np.asarray(problem.initial_state(p0)[0], float)
    with np.errstate(all="ignore"):
        X = np.array(simulator(sys, N, substeps)(x0, U.T, tf / N)).T
    if not np.all(np.isfinite(X)):
        X = np.tile(x0, (N + 1, 1))
    return tf, p0, X, U
