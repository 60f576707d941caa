"""A library of published time-optimal bang-bang problems, each written once through
:mod:`sto.core.symbolic` (issue 33, item 3).

Every problem is a function returning a :class:`~sto.core.symbolic.SymbolicProblem`;
its docstring gives the equations, the citation, the published value and how that value
was obtained. :data:`LIBRARY` maps each name to an :class:`Entry`: sizes, the published
tf (None where the stored reference texts did not confirm one), the citation and a rough
guess read off the published structure (switch counts and initial signs with evenly
spread switch times; never the published switch times). The comparison with the
published values is ``benchmarks/bench_library.py`` and ``tests/unit/test_library.py``;
the table is in ``benchmarks/RESULTS.md``, "A library of published time-optimal
problems (issue 33, item 3)".

Uses :mod:`sto.core` alone, like the other examples.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from sto.core.simulate import schedule
from sto.core.solution import Guess
from sto.core.symbolic import SymbolicProblem, SymbolicSystem, fixed_endpoints

__all__ = [
    "Entry",
    "LIBRARY",
    "double_integrator",
    "rayleigh",
    "f8_aircraft",
    "cops_robot",
    "oscillator_free_start",
    "dubins",
    "dubins_tf",
    "replay",
]


# -- 1. the double integrator: the analytic reference ------------------------------------
def double_integrator(d: float = 1.0, u_max: float = 1.0) -> SymbolicProblem:
    """x1' = x2, x2' = u, |u| <= u_max, rest at 0 to rest at d.

    Citation: Pontryagin, Boltyanskii, Gamkrelidze & Mishchenko (1962), *The
    Mathematical Theory of Optimal Processes*, Ch. 1 (the synthesis of x'' = u).
    Published value: tf = 2 sqrt(d / u_max), one switch at tf / 2 (closed form).
    """
    system = SymbolicSystem(lambda x, u: [x[1], u[0]], ("x1", "x2"), ("u",), [u_max])
    return fixed_endpoints(system, [0.0, 0.0], [d, 0.0], rough_tf=2.0, kind="double_integrator")


# -- 2. the Rayleigh problem ---------------------------------------------------------------
RAYLEIGH = (1.4, 0.14, 4.0)  # damping, cubic coefficient and gain as published


def rayleigh() -> SymbolicProblem:
    """x1' = x2, x2' = -x1 + x2 (1.4 - 0.14 x2^2) + 4 u, |u| <= 1, (-5, -5) to 0.

    Citation: Maurer & Osmolovskii (2004), "Second order sufficient conditions for
    time-optimal bang-bang control", SIAM J. Control Optim. 42(6), the Rayleigh
    example (after Maurer & Augustin 2001). Published value: tf = 3.66817 with two
    switches, by the switching-time (induced) optimization with the SSC verified; this
    value is quoted by issue 33 and was not found in the stored reference texts, so the
    library does not claim it (:data:`LIBRARY` entry ``published_tf=None``). The same
    problem, hand-written, is :mod:`sto.examples.rayleigh`.
    """
    a, b, g = RAYLEIGH
    system = SymbolicSystem(
        lambda x, u: [x[1], -x[0] + x[1] * (a - b * x[1] ** 2) + g * u[0]],
        ("x1", "x2"),
        ("u",),
        [1.0],
    )
    return fixed_endpoints(system, [-5.0, -5.0], [0.0, 0.0], rough_tf=4.0, kind="rayleigh")


# -- 3. the F-8 aircraft: a control entering polynomially, convexified ----------------------
F8_XI = 0.05236  # the tail deflection bound (rad), 3 degrees


def _f8_rhs(x, w):
    """The F-8 model of Garrard & Jordan (1977) with tail deflection w (rad)."""
    x1, x2, x3 = x[0], x[1], x[2]
    return [
        -0.877 * x1
        + x3
        - 0.088 * x1 * x3
        + 0.47 * x1**2
        - 0.019 * x2**2
        - x1**2 * x3
        + 3.846 * x1**3
        - 0.215 * w
        + 0.28 * x1**2 * w
        + 0.47 * x1 * w**2
        + 0.63 * w**3,
        x3,
        -4.208 * x1
        - 0.396 * x3
        - 0.47 * x1**2
        - 3.564 * x1**3
        - 20.967 * w
        + 6.265 * x1**2 * w
        + 46.0 * x1 * w**2
        + 61.4 * w**3,
    ]


def f8_aircraft() -> SymbolicProblem:
    """The F-8 aircraft, time-optimal from x(0) = (0.4655, 0, 0) to the origin.

    x1 angle of attack (rad), x2 pitch angle (rad), x3 pitch rate (rad/s); the tail
    deflection w in {-0.05236, 0.05236} enters polynomially (w, w^2, w^3):

        x1' = -0.877 x1 + x3 - 0.088 x1 x3 + 0.47 x1^2 - 0.019 x2^2 - x1^2 x3
              + 3.846 x1^3 - 0.215 w + 0.28 x1^2 w + 0.47 x1 w^2 + 0.63 w^3
        x2' = x3
        x3' = -4.208 x1 - 0.396 x3 - 0.47 x1^2 - 3.564 x1^3
              - 20.967 w + 6.265 x1^2 w + 46 x1 w^2 + 61.4 w^3

    Convexified (Sager's outer convexification, which the mintOC page states): with
    v in [-1, 1], x' = (1 + v)/2 f(x, +xi) + (1 - v)/2 f(x, -xi), affine in v, so the
    time-optimal v is bang-bang and v = +-1 is exactly w = +-xi.

    Citation: model Garrard & Jordan (1977), Automatica 13(5), 497-505; the time-optimal
    problem Kaya & Noakes (2003), "Computational method for time-optimal switching
    control", J. Optim. Theory Appl. 117(1), 69-92; the benchmark and its value mintOC
    (Sager), "F-8 aircraft" and "F-8 aircraft (AMPL)" (https://mintoc.de). Published
    value: tf = 3.78086, the best time-optimal solution listed by mintOC (a switching
    time optimization of the convexified problem; the AMPL page fixes tf = 3.78086 as
    "the time-optimal solution"); Kaya & Noakes' own values are larger.
    """
    fp, fm = (lambda x: _f8_rhs(x, F8_XI)), (lambda x: _f8_rhs(x, -F8_XI))

    def rhs(x, u):
        a, b = fp(x), fm(x)
        return [0.5 * (1 + u[0]) * p + 0.5 * (1 - u[0]) * m for p, m in zip(a, b, strict=True)]

    system = SymbolicSystem(rhs, ("x1", "x2", "x3"), ("v",), [1.0])
    return fixed_endpoints(system, [0.4655, 0.0, 0.0], [0.0, 0.0, 0.0], rough_tf=4.0, kind="f8")


# -- 4. the COPS robot arm: six states, three controls --------------------------------------
COPS_L = 5.0  # the arm's length


def cops_robot() -> SymbolicProblem:
    """The COPS robot arm: rest to rest in minimum time, |u_i| <= 1.

    State (rho, rho', theta, theta', phi, phi'); with I = ((L - rho)^3 + rho^3) / 3:

        L rho'' = u_rho,   I sin(phi)^2 theta'' = u_theta,   I phi'' = u_phi,

    from (rho, theta, phi) = (4.5, 0, pi/4) to (4.5, 2 pi/3, pi/4), L = 5, all rates 0
    at both ends. The state bounds of COPS (0 <= rho <= L, |theta| <= pi,
    0 <= phi <= pi) are not imposed: the solution stays inside them
    (``tests/unit/test_library.py``).

    Citation: Dolan, Moré & Munson (2004), "Benchmarking optimization software with
    COPS 3.0", Argonne ANL/MCS-TM-273, Sec. 8 "Robot arm" (after Monika Mössner-Beigel
    1995). Published value: tf = 9.14113 (9.141125 at 250 trapezoidal intervals with
    IPOPT, the reference objective of control-toolbox/OptimalControlProblems.jl,
    ``ext/MetaData/references/robot.toml``; the report's own table was not in the
    stored texts). A direct transcription's tf carries its discretization error.
    """
    L = COPS_L

    def rhs(x, u):
        rho, phi = x[0], x[4]
        inertia = ((L - rho) ** 3 + rho**3) / 3.0
        return [
            x[1],
            u[0] / L,
            x[3],
            u[1] / (inertia * ca.sin(phi) ** 2),
            x[5],
            u[2] / inertia,
        ]

    names = ("rho", "rho_dot", "theta", "theta_dot", "phi", "phi_dot")
    system = SymbolicSystem(rhs, names, ("u_rho", "u_theta", "u_phi"), [1.0, 1.0, 1.0])
    x0 = [4.5, 0.0, 0.0, 0.0, math.pi / 4, 0.0]
    xf = [4.5, 0.0, 2.0 * math.pi / 3, 0.0, math.pi / 4, 0.0]
    return fixed_endpoints(system, x0, xf, rough_tf=9.0, kind="cops_robot")


# -- 5. the harmonic oscillator from a line: a free initial state ---------------------------
def oscillator_free_start(a: float = 1.0) -> SymbolicProblem:
    """x1' = x2, x2' = -x1 + u, |u| <= 1, from the line x1(0) = -a (x2(0) free) to 0.

    Citation: the time-optimal synthesis of the harmonic oscillator, Pontryagin et al.
    (1962), Ch. 1: arcs of circles about (+-1, 0) traversed at unit angular speed. The
    value is derived from it here, not printed there: the set reachable backwards from
    the origin in time t <= pi reaches x1 = -(1 - cos t) at the furthest left (its
    support function in the direction (-1, 0) is the integral of |sin s| over [0, t]),
    so for 0 < a <= 2 the line is first reached at tf = arccos(1 - a), on the arc u = -1
    into the origin: no switch, x2(0) = sqrt(1 - (1 - a)^2). For a = 1: tf = pi/2,
    x2(0) = 1.
    """
    system = SymbolicSystem(lambda x, u: [x[1], -x[0] + u[0]], ("x1", "x2"), ("u",), [1.0])
    return fixed_endpoints(
        system,
        [-a, None],
        [0.0, 0.0],
        free_initial={"x2": 0.0},
        rough_tf=2.0,
        kind="oscillator_free_start",
    )


# -- 6. the Dubins car: a minimum-time problem with a singular arc --------------------------
DUBINS_TARGET = (4.0, 4.0, math.pi / 2)  # (x, y, heading) at tf, from (0, 0, 0)


def dubins(target=DUBINS_TARGET) -> SymbolicProblem:
    """x' = cos(h), y' = sin(h), h' = u, |u| <= 1 (unit speed, unit turning radius),
    from (0, 0, 0) to ``target`` in minimum time (the shortest path).

    The optimal paths are CSC or CCC (C an arc with u = +-1, S a straight line): S is a
    singular arc (u = 0, the switching function vanishes on it), which the switch times
    here can only approximate (status "extremal, singular arc approximated"; tf from
    above); :func:`sto.core.singular_arc.follow_arc` then follows it with its costates
    from that approximation (tests/unit/test_follow_arc.py). For the default target
    (4, 4, pi/2) the shortest path is LSL: a quarter turn of pi/4 left, 3 sqrt(2)
    straight, pi/4 left; tf = pi/2 + 3 sqrt(2) = 5.81344.

    Citation: Dubins (1957), "On curves of minimal length with a constraint on average
    curvature, and with prescribed initial and terminal positions and tangents", Amer.
    J. Math. 79(3), 497-516 (CSC/CCC); the straight segment as the singular arc of the
    minimum-time problem by the maximum principle: Boissonnat, Cérézo & Leblond (1994),
    "Shortest paths of bounded curvature in the plane", J. Intell. Robot. Syst. 11,
    5-20. Published value: Dubins' closed form (:func:`dubins_tf`).
    """
    system = SymbolicSystem(
        lambda x, u: [ca.cos(x[2]), ca.sin(x[2]), u[0]], ("x", "y", "h"), ("u",), [1.0]
    )
    return fixed_endpoints(system, [0.0, 0.0, 0.0], list(target), rough_tf=6.0, kind="dubins")


def dubins_tf(target=DUBINS_TARGET) -> float:
    """The length of the LSL Dubins path from (0, 0, 0) to ``target`` (unit radius):
    turn left about (0, 1), straight along the common outer tangent, turn left about the
    target's left centre. It is the shortest path for the default target: the other
    Dubins words that exist there are LSR and RSL (11.97067) and RSR (18.06664), RLR and
    LRL do not (the word formulas of Shkel & Lumelsky 2001, "Classification of the
    Dubins set", Robot. Auton. Syst. 34, evaluated when this entry was written)."""
    x, y, h = target
    cx, cy = x - math.sin(h), y + math.cos(h)  # the target's left centre
    dx, dy = cx - 0.0, cy - 1.0
    straight = math.hypot(dx, dy)
    heading = math.atan2(dy, dx)
    first = heading % (2 * math.pi)
    last = (h - heading) % (2 * math.pi)
    return first + straight + last


# -- an independent check of a solution's end point --------------------------------------
REPLAY_TOL = 1e-12  # rtol and atol of the independent integration


def replay(solution) -> tuple:
    """x(tf) and Psi of ``solution``'s bang-bang control integrated independently.

    scipy's ``solve_ivp`` (DOP853, rtol = atol = :data:`REPLAY_TOL`) restarted at every
    switch, on the problem's own f; the solver's RK4 grid plays no part. Returns the end
    state (n,) and the terminal conditions Psi (q,) there.
    """
    from scipy.integrate import solve_ivp  # here: scipy.integrate costs an import

    problem = solution.problem
    system = problem.system
    sched = schedule(solution.structure, solution.z)
    p0 = solution.structure.split(solution.z)[1]
    x, _ = problem.initial_state(p0)
    for k, sign in enumerate(sched.signs):
        a, b = sched.times[k], sched.times[k + 1]
        if b <= a:
            continue
        u = np.asarray(sign, float) * system.bounds
        run = solve_ivp(
            lambda t, y, u=u: system.rhs(y, u),
            (a, b),
            x,
            method="DOP853",
            rtol=REPLAY_TOL,
            atol=REPLAY_TOL,
        )
        x = run.y[:, -1]
    psi, _, _ = problem.terminal(x, p0)
    return x, psi


# -- the registry ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Entry:
    """One library problem: how to build it, its sizes and what the literature says.

    ``published_tf`` is None where the stored reference texts did not confirm a value;
    ``guess`` is a rough start read off the published structure (switch counts and
    initial signs, evenly spread times), not the published switch times.
    """

    build: Callable[[], SymbolicProblem]
    states: int
    controls: int
    published_tf: float | None
    digits: int  # the published value's printed decimals
    citation: str
    obtained: str  # how the published value was obtained
    expected: str  # the status expected of our solution
    guess: Guess | None = None
    notes: str = field(default="")


def _spread(counts, tf):
    """Switch lists of the given counts, evenly spread over (0, tf)."""
    return [[tf * (j + 1) / (c + 1) for j in range(c)] for c in counts]


LIBRARY: dict[str, Entry] = {
    "double_integrator": Entry(
        double_integrator,
        2,
        1,
        2.0,
        6,
        "Pontryagin et al. (1962), Ch. 1",
        "closed form 2 sqrt(d / u_max)",
        "strict local minimum",
        Guess(switches=[[0.6]], tf=1.5, signs0=[1]),
    ),
    "rayleigh": Entry(
        rayleigh,
        2,
        1,
        None,
        5,
        "Maurer & Osmolovskii (2004), SIAM J. Control Optim. 42",
        "switching-time optimization with SSC (3.66817 quoted, not confirmed)",
        "strict local minimum",
        Guess(switches=[[1.0, 3.0]], tf=3.6, signs0=[1]),
    ),
    "f8_aircraft": Entry(
        f8_aircraft,
        3,
        1,
        3.78086,
        5,
        "Kaya & Noakes (2003), JOTA 117; mintOC 'F-8 aircraft' (Sager)",
        "switching-time optimization of the convexified problem (mintOC)",
        "strict local minimum",
        Guess(switches=_spread([3], 3.8), tf=3.8, signs0=[1]),
    ),
    "cops_robot": Entry(
        cops_robot,
        6,
        3,
        9.14113,
        5,
        "Dolan, Moré & Munson (2004), COPS 3.0, ANL/MCS-TM-273, Sec. 8",
        "direct transcription, 250 trapezoidal intervals, IPOPT (OptimalControlProblems.jl)",
        "strict local minimum",
        Guess(switches=_spread([2, 1, 2], 9.0), tf=9.0, signs0=[-1, 1, -1]),
    ),
    "oscillator_free_start": Entry(
        oscillator_free_start,
        2,
        1,
        math.pi / 2,
        6,
        "Pontryagin et al. (1962), Ch. 1 (harmonic oscillator synthesis)",
        "closed form arccos(1 - a), derived from the synthesis",
        "strict local minimum",
        Guess(switches=[[]], tf=1.0, signs0=[-1], free0=[0.5]),
    ),
    "dubins": Entry(
        dubins,
        3,
        1,
        dubins_tf(),
        5,
        "Dubins (1957), Amer. J. Math. 79; Boissonnat, Cérézo & Leblond (1994)",
        "closed form pi/2 + 3 sqrt(2) (LSL)",
        "extremal, singular arc approximated",
        Guess(switches=[[1.3, 2.3, 3.4, 4.5]], tf=6.0, signs0=[1]),  # LSL, S by pulses
    ),
}
