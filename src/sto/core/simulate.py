"""Bang-bang simulation arc by arc and first-order sensitivities of the end state.

The unknowns of a switch-time problem are packed in one vector

    z = (t_11 .. t_1st(1), t_21 .. t_2st(2), ..., x0^(k1), tf)

(switch times of each control in ascending order, then the free initial states, then
the final time). :func:`evaluate` integrates the arcs between the exact switch times and
returns Psi(z) with its Jacobian dPsi/dz, using

    d x(tf) / d t_ij  = Phi(tf, t_ij) [f(x, u^-) - f(x, u^+)]     (Eq. 27, the jump
                                                                    Delta u_i of Eq. 26)
    d x(tf) / d x0    = Phi(tf, t0) d x0 / d x0^(k1)               (Eq. 23)
    d x(tf) / d tf    = f(x(tf), u(tf))                            (Eq. 23)

with Phi the state transition matrices of the arcs. The same quantities appear in the
paper through the adjoints R of Eq. (24); :mod:`sto.core.pontryagin` computes those by
backward integration as an independent check.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from sto.core import kernels
from sto.core.constants import H_MAX
from sto.core.problem import Problem

__all__ = ["Structure", "Schedule", "Evaluation", "evaluate", "schedule", "grid_count", "H_MAX"]


def grid_count(tf: float, h_max: float = H_MAX) -> int:
    """Number N = ceil(tf / h_max) of steps of the uniform grid of spacing tf / N.

    A solve fixes N from its starting tf, so the grid scales with tf and the discrete
    map z -> Psi stays smooth while tf moves.
    """
    return max(4, int(np.ceil(tf / h_max - 1e-12)))


@dataclass(frozen=True)
class Structure:
    """Control structure: the initial sign of each control and its number of switches."""

    signs0: tuple[int, ...]
    counts: tuple[int, ...]
    k1: int

    @functools.cached_property  # read at every evaluation: computed once
    def n_switch(self) -> int:
        """Switches of all controls together."""
        return int(sum(self.counts))

    @functools.cached_property
    def nz(self) -> int:
        """Length of z: switch times, free initial states, tf."""
        return self.n_switch + self.k1 + 1

    def split(self, z: np.ndarray) -> tuple[list[np.ndarray], np.ndarray, float]:
        """Switch times per control, free initial states, tf."""
        out, i = [], 0
        for c in self.counts:
            out.append(np.asarray(z[i : i + c], float))
            i += c
        return out, np.asarray(z[i : i + self.k1], float), float(z[-1])

    @staticmethod
    def pack(switches, p0, tf) -> np.ndarray:
        parts = [np.asarray(s, float).ravel() for s in switches]
        return np.concatenate(parts + [np.asarray(p0, float).ravel(), [float(tf)]])


@dataclass
class Schedule:
    """Arcs of constant control between consecutive switches (of any control).

    ``times`` (K + 1,) arc boundaries from 0 to tf; ``signs`` (K, m) control signs on each
    arc; ``event_control`` / ``event_z`` (K - 1,): the control that switches at interior
    boundary k + 1 and the index of that switch time in z.
    """

    times: np.ndarray
    signs: np.ndarray
    event_control: np.ndarray
    event_z: np.ndarray

    @property
    def taus(self) -> np.ndarray:
        """Arc durations, shape (K,) (time units; never negative)."""
        return np.maximum(np.diff(self.times), 0.0)

    @property
    def n_arcs(self) -> int:
        """K, the number of arcs."""
        return len(self.times) - 1


def schedule(structure: Structure, z: np.ndarray) -> Schedule:
    """The arcs of constant control of ``structure`` at the unknowns ``z`` (nz,)."""
    nsw = structure.n_switch
    tf = float(z[-1])
    ev_c, rows, signs0 = _layout(tuple(structure.signs0), tuple(structure.counts))
    zs = np.asarray(z[:nsw], float)
    # the loop in C (numba where no compiler works), the numbers of _schedule_numpy
    times, signs, ev_i, order = kernels.core().schedule_kernel(zs, tf, ev_c, signs0)
    if times.shape[0] == nsw + 2:
        return Schedule(times, signs, ev_i, order)
    return _schedule_numpy(zs, tf, ev_c, rows, signs0)  # tf or a switch time is NaN


def _schedule_numpy(zs, tf, ev_c, rows, signs0) -> Schedule:
    """The arcs by NumPy operations (the reference of the compiled
    :func:`sto.core.kernels.core_numba.schedule_kernel` and its C twin)."""
    nsw = zs.shape[0]
    # np.minimum/np.maximum: np.clip's result, at half its cost on these short arrays
    ev_t = np.minimum(np.maximum(zs, 0.0), tf)
    order = np.lexsort((ev_c, ev_t))  # by time; simultaneous switches by control
    ev_t, ev_i = ev_t[order], ev_c[order]
    flips = np.ones((nsw + 1, len(signs0)))
    flips[rows, ev_i] = -1.0
    signs = np.cumprod(flips, axis=0) * signs0  # products of +-1: exact
    times = np.concatenate(([0.0], ev_t, [tf]))
    return Schedule(times, signs, ev_i, order)


@functools.lru_cache(maxsize=1024)
def _layout(signs0: tuple[int, ...], counts: tuple[int, ...]):
    """What :func:`schedule` needs of a structure alone (cached, never written): the
    control of each switch in z order (0..0 1..1 ...), the rows 1..n_switch of the sign
    table and the initial signs as floats. Not flagged read-only: the C kernel reads
    them through the buffer protocol (:func:`sto.core.kernels.loader.address`), which
    refuses a read-only array, and they do not leave :func:`schedule`."""
    ev_c = np.repeat(np.arange(len(counts)), counts)
    rows = np.arange(1, len(ev_c) + 1)
    s0 = np.asarray(signs0, float)
    rows.setflags(write=False)
    return ev_c, rows, s0


@dataclass
class Evaluation:
    """Psi(z), its Jacobian and what was integrated to get them."""

    z: np.ndarray
    psi: np.ndarray
    A: np.ndarray | None  # (q, nz) dPsi/dz
    X: np.ndarray  # (K + 1, n) states at the arc boundaries
    sched: Schedule
    p0: np.ndarray
    extra: dict = field(default_factory=dict)

    @property
    def tf(self) -> float:
        """Final time (time units)."""
        return float(self.z[-1])

    @property
    def xf(self) -> np.ndarray:
        """End state x(tf), shape (n,)."""
        return self.X[-1]


def evaluate(
    problem: Problem,
    structure: Structure,
    z: np.ndarray,
    n_grid: int | None = None,
    jacobian: bool = True,
) -> Evaluation:
    """Integrate the bang-bang trajectory of ``z`` and differentiate Psi, Eq. (8).

    ``n_grid`` is the number of steps of the uniform grid over [0, tf] (default
    :func:`grid_count` of this tf); hold it fixed while z changes for a smooth map.
    """
    system = problem.system
    z = np.asarray(z, float)
    sched = schedule(structure, z)
    nsw = structure.n_switch
    p0, tf = z[nsw : nsw + structure.k1], float(z[-1])  # Structure.split's
    x0, dx0 = problem.initial_state(p0)
    U = sched.signs * system.bounds
    if n_grid is None:
        n_grid = grid_count(tf)
    if not jacobian:  # Psi alone: the states without their transition matrices
        nodes = getattr(system, "nodes_states_arcs", _none)(x0, sched.times, U, tf / n_grid)
        if nodes is None:
            X = system.states_arcs(x0, sched.times, U, tf / n_grid)
        else:  # the same states, and the step nodes kept for derivatives at this z
            X = nodes[3]
            _remember(problem, structure, z, n_grid, (sched, p0, tf, x0, dx0, U, *nodes[:3]))
        psi = problem.terminal_value(X[-1], p0)
        return Evaluation(z, psi, None, X, sched, p0, {"n_grid": n_grid})
    # Eqs (26)-(27): delaying the switch at t_k keeps u^- on [t_k, t_k + dt] (dF)
    X, PHI, dF, f_tf = system.flow_jumps(x0, sched.times, U, tf / n_grid)
    psi, Px, Pp = problem.terminal(X[-1], p0)
    n, K = system.n, sched.n_arcs
    dxf = np.zeros((n, structure.nz))
    P = np.eye(n)
    for k in range(K - 1, 0, -1):
        P = P @ PHI[k]  # Phi(tf, t_k)
        dxf[:, sched.event_z[k - 1]] = P @ dF[k - 1]
    P = P @ PHI[0]  # Phi(tf, t0)
    dxf[:, nsw : nsw + structure.k1] = P @ dx0
    dxf[:, -1] = f_tf
    A = Px @ dxf
    A[:, nsw : nsw + structure.k1] += Pp
    return Evaluation(z, psi, A, X, sched, p0, {"dxf": dxf, "Phi_tf_t0": P, "n_grid": n_grid})


def _none(*args):
    return None


# the step nodes of the last Psi-alone evaluation of a problem, kept on the problem:
# Newton-KKT takes its second derivatives (:func:`sto.core.second_order.derivatives`) at
# the point its restoration evaluated last, and integrates the same steps again otherwise
_NODES_KEY = "_sto_last_nodes"


def _remember(problem: Problem, structure: Structure, z: np.ndarray, n_grid: int, traj) -> None:
    problem.__dict__[_NODES_KEY] = (structure, n_grid, z.tobytes(), traj)


def recall_nodes(problem: Problem, structure: Structure, z: np.ndarray, n_grid: int):
    """What :func:`evaluate` integrated last for ``problem`` without the Jacobian, if at
    this ``structure``, ``z`` (its bytes) and ``n_grid``: (schedule, p0, tf, x0,
    dx0 / dp0, U, step node times T (M + 1,), states there (M + 1, n), arc of each
    (M + 1,)); else None. Read-only: the arrays are shared."""
    memo = problem.__dict__.get(_NODES_KEY)
    if memo is None or memo[1] != n_grid or memo[0] != structure or memo[2] != z.tobytes():
        return None
    return memo[3]
