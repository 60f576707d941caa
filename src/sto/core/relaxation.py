"""Starts of the no-guess search from a continuous relaxation: the Seed of Eqs (31)-(32).

The enumeration of switch counts (:func:`sto.core.search.structure_starts`) grows as
(MAX_ENUM_SWITCHES + 1)^m x 2^m with the number m of controls. The paper's own way to a
first guess does not: the penalised continuous problem of Eqs (31)-(32)
(:func:`sto.core.seed.seed`, controls not assumed bang-bang) is solved, and the zero
crossings of its controls are the switch times, its sign at t = 0+ the initial sign of
each control (sec. "Obtaining Good Initial Guesses"). Its cost is one continuous
optimisation per start, whatever m.

:func:`relaxation_starts` runs the Seed from several starts, all fixed (nothing random
at run time, nothing taken from any solution): zero controls at the Seed's own tf0
(:func:`sto.core.seed.default_tf0`) and at multiples of ``problem.rough_tf()``, and the
low-frequency control shapes of :func:`sto.core.seed.lowfreq_u0` with modes and signs
drawn from a generator of fixed seed. Each Seed result becomes one :class:`Start`
(switch counts, switch times, tf, free initial values, initial signs); starts with the
same counts and signs and switch times within :data:`SAME_START` are one start. A Seed
that stops before it converges still gives a start: its crossings are a structure that
STO with switch insertion and removal corrects (:mod:`sto.core.search`, phase 2).

The discrete problem's RK4 steps and their Jacobians come from CasADi where the system
has ``rhs_symbolic`` (:class:`_SymbolicDiscrete`: every step of a trajectory in one call
of a CasADi function, derivatives by automatic differentiation), else from the generic
numpy recursion of :mod:`sto.core.seed`; both are the same steps, to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from sto.core.codegen import _Buffered, compiled_external
from sto.core.problem import Problem
from sto.core.seed import SEED_MAXITER, _Discrete, lowfreq_u0, seed
from sto.core.start import RELAXATION_PREFIX, Start

__all__ = ["relaxation_starts", "Relaxation", "SEED_TF_SCALES", "LOWFREQ_STARTS"]

N_INTERVALS = 100  # control intervals of the Seed (the paper's grid of Eq. 31's program)
SEED_TF_SCALES = (1.0, 2.0)  # zero-control starts at these multiples of rough_tf()
LOWFREQ_STARTS = 3  # low-frequency starts (lowfreq_u0 modes 1-2, random signs)
LOWFREQ_SEED = 33  # ... drawn from np.random.default_rng(LOWFREQ_SEED)
SAME_START = 1e-2  # two Seed starts with switch times this close (relative to tf): one
SEED_FAILURES = (np.linalg.LinAlgError, ValueError, ArithmeticError)  # a Seed that raises: no start


# -- the Seed's RK4 steps through CasADi ------------------------------------------------
def _step_function(system, m: int):
    """``step(x, v, bounds, H) -> (x', A, Bv, dx'/dH)``: one classical RK4 step of
    x' = f(x, v * bounds) over H (the step of :func:`sto.core.seed._generic_forward`)
    and its Jacobians in x, v and H, by CasADi's automatic differentiation."""
    n = system.n
    x, v = ca.SX.sym("x", n), ca.SX.sym("v", m)
    b, H = ca.SX.sym("b", m), ca.SX.sym("H")
    u = v * b

    def f(y):
        fy = system.rhs_symbolic(y, u)
        return ca.vec(ca.vertcat(*fy) if isinstance(fy, list | tuple) else fy)

    k1 = f(x)
    k2 = f(x + 0.5 * H * k1)
    k3 = f(x + 0.5 * H * k2)
    k4 = f(x + H * k3)
    xn = x + H / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    jac = [ca.vec(ca.jacobian(xn, x).T), ca.vec(ca.jacobian(xn, v).T), ca.jacobian(xn, H)]
    out = [ca.densify(e) for e in (xn, *jac)]  # dense: the buffer interface (_Buffered)
    return ca.Function("sto_seed_step", [x, v, b, H], out)


_TRAJECTORIES: dict = {}


def _trajectory_function(system, N: int):
    """The N steps of :func:`_step_function` as one CasADi function (``mapaccum``),
    compiled to C (:func:`sto.core.codegen.compiled_external`: the Seed spends
    nearly all its time in this call), built once per model and N (keyed like the
    second-order kernels by the system's class and ``rhs_symbolic_key``; a system
    without a key keeps its own)."""
    own = system.rhs_symbolic_key()
    key = (type(system).__module__, type(system).__qualname__, repr(own), system.n, N)
    store = _TRAJECTORIES if own is not None else system.__dict__.setdefault("_sto_seed", {})
    if key not in store:
        steps = _step_function(system, len(system.bounds)).mapaccum("sto_seed_steps", N)
        store[key] = _Buffered(compiled_external(steps))  # numpy in and out, no DM
    return store[key]


def has_symbolic(system) -> bool:
    """Whether ``system`` gives its f as a CasADi expression (``rhs_symbolic``)."""
    try:
        x, u = ca.SX.sym("x", system.n), ca.SX.sym("u", len(system.bounds))
        system.rhs_symbolic(x, u)
    except NotImplementedError:
        return False
    return True


class _SymbolicDiscrete(_Discrete):
    """The penalised problem of Eq. (31) (:class:`sto.core.seed._Discrete`) with every RK4
    step of a trajectory and its Jacobians from one CasADi call."""

    def step_map(self, x0, V, tf, jac):
        F = _trajectory_function(self.system, self.N)
        n, m, N = len(x0), self.m, self.N
        H = tf / N
        # the (m, N) inputs column-major: V (N, m) row by row
        xs, A, Bv, C = F(x0, V, np.tile(self.bounds, (N, 1)), np.full(N, H))
        X = np.empty((N + 1, n))
        X[0] = x0
        X[1:] = np.asarray(xs).T
        if not jac:
            return X, None, None, None
        A = np.asarray(A).T.reshape(N, n, n)
        Bv = np.asarray(Bv).T.reshape(N, n, m)
        C = np.asarray(C).T / N  # dx'/dtf = dx'/dH / N
        return X, A, Bv, C


# -- the starts -------------------------------------------------------------------------
@dataclass
class Relaxation:
    """What :func:`relaxation_starts` ran: the Seed starts tried, their distinct starts
    for STO, and one line per Seed (its name, tf, convergence and zero-crossing counts)."""

    seeds: int = 0
    starts: list[Start] = field(default_factory=list)
    lines: list[str] = field(default_factory=list)

    def summary(self) -> str:
        """The line of ``sol.log`` and the progress output."""
        return (
            f"relaxation: {self.seeds} Seed starts (Eqs 31-32), "
            f"{len(self.starts)} distinct structures"
        )


def seed_inputs(problem: Problem) -> list[tuple[str, np.ndarray | None, float | None]]:
    """The Seed starts (name, u0 (N, m) or None for zero controls, tf0 or None), see the
    module docstring: zero controls at default_tf0 and at SEED_TF_SCALES x rough_tf;
    LOWFREQ_STARTS low-frequency shapes (modes 1-2, signs from a fixed seed) at rough_tf."""
    m = problem.system.m
    bounds = np.asarray(problem.system.bounds, float)
    tf = problem.rough_tf()
    out: list = [("zero controls", None, None)]
    out += [(f"zero controls, tf0 = {s:g} x rough_tf", None, s * tf) for s in SEED_TF_SCALES]
    rng = np.random.default_rng(LOWFREQ_SEED)
    for _ in range(LOWFREQ_STARTS):
        waves = rng.integers(1, 3, m)
        signs = rng.choice((-1, 1), m)
        name = f"low frequency, modes {waves.tolist()}, signs {signs.tolist()}"
        out.append((name, lowfreq_u0(N_INTERVALS, waves, signs) * bounds, tf))
    return out


def _same(a: Start, b: Start) -> bool:
    """Equal counts and signs, switch times within SAME_START x tf."""
    if a.signs != b.signs or [len(s) for s in a.switches] != [len(s) for s in b.switches]:
        return False
    scale = SAME_START * max(a.tf, b.tf)
    if abs(a.tf - b.tf) > scale:
        return False
    pairs = zip(sum(a.switches, ()), sum(b.switches, ()), strict=True)
    return all(abs(x - y) <= scale for x, y in pairs)


def _start_of(problem: Problem, name: str, r) -> Start:
    """The STO start of one Seed result: zero crossings, tf, free initial values, signs."""
    sw = tuple(tuple(float(t) for t in c) for c in r.zero_crossings())
    free0 = tuple(float(v) for v in r.free0)
    signs = (tuple(int(s) for s in r.initial_signs()),)
    return Start(f"{RELAXATION_PREFIX} from {name}", sw, float(r.tf), free0, signs)


def relaxation_starts(problem: Problem, progress=None) -> Relaxation:
    """Run the Seed (Eqs 31-32) from every start of :func:`seed_inputs`; the distinct STO
    starts of its results (module docstring).

    Parameters
    ----------
    problem : any problem of the core.
    progress : callable taking one message line, or None.

    Returns
    -------
    Relaxation
        ``seeds`` (Seed runs), ``starts`` (distinct :class:`Start` objects, in the order
        found) and one line per Seed.
    """
    discrete = _SymbolicDiscrete if has_symbolic(problem.system) else None
    out = Relaxation()
    for name, u0, tf0 in seed_inputs(problem):
        out.seeds += 1
        try:
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                r = seed(problem, tf0=tf0, u0=u0, maxiter=SEED_MAXITER, discrete=discrete)
        except SEED_FAILURES as e:
            out.lines.append(f"Seed from {name}: failed ({type(e).__name__})")
            continue
        if not (np.isfinite(r.tf) and np.all(np.isfinite(r.u))):
            out.lines.append(f"Seed from {name}: not finite")
            continue
        s = _start_of(problem, name, r)
        new = not any(_same(s, t) for t in out.starts)
        if new:
            out.starts.append(s)
        state = "converged" if r.converged else f"stopped, |Psi| = {r.terminal_residual:.1e}"
        out.lines.append(
            f"Seed from {name}: tf = {r.tf:.4f} ({state}), crossings "
            f"{[len(c) for c in s.switches]}{'' if new else ' (a repeat)'}"
        )
        if progress:
            progress(out.lines[-1])
    return out
