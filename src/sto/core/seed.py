"""The Seed program: initial guesses for STO from a penalised problem, Eqs (31)-(32).

Sec. "Obtaining Good Initial Guesses": the controls are not assumed bang-bang; the
bounds are approximated by penalising the deviation of the controls from them,

    J = integral_0^tf [1 + B sum_i (u_i^2 - 1)^2] dt          (Eq. 31, for m controls)

so that the Hamiltonian H = 1 + B sum_i (u_i^2 - 1)^2 + Lambda^T f (Eq. 32) is
nonlinear in u, and a continuous-function gradient method (Bryson's FCNOPT) drives the
controls from zero towards their bounds. The zero crossings of the resulting controls
are the first guesses of the switch times t_ij.

Discretisation
--------------
Time is normalised, tau = t / tf in [0, 1], so that tf is a parameter; the controls are
piecewise constant on N equal intervals of tau and are used normalised, v_i = u_i /
bound_i in [-1, 1] (so that the penalty of Eq. 31 is B (v_i^2 - 1)^2 for any bounds,
e.g. a bound of 0.5). One classical RK4 step per interval integrates dx/dtau = tf f(x, u).
The unknowns are z = (v (N x m, row-major), tf, x0^(k1)), and the discrete problem is

    min  J = tf h sum_k [1 + B sum_i (v_ki^2 - 1)^2],   h = 1 / N
    s.t. Psi(x_N, x0^(k1)) = 0,   -1 <= v_ki <= 1.

The cost does not depend on the state, so its gradient is explicit; the gradients of the
terminal conditions are the influence functions of Bryson & Ho (1975, ch. 7): the
adjoint of the RK4 recursion, Lambda_k = A_k^T Lambda_k+1 from Lambda_N = Psi_x^T
(the discrete form of Lambda' = -f_x^T Lambda, Eq. 10), is exact for the discrete map,
so both methods below see exact first derivatives.

Methods and starts
------------------
Both methods share a restoration phase (minimum-norm Gauss-Newton steps to Psi = 0)
and then descend on Eq. (31) with B raised from 10^-5 B to B (see :func:`seed`);
``"fcnopt"`` is steepest descent with a growing step, ``"fast"`` uses Barzilai-Borwein
steps.

Any :class:`sto.core.problem.Problem` runs here through the generic interface (the RK4
recursion of :func:`_generic_forward`); a system with compiled kernels plugs its own step
map in through a subclass of :class:`_Discrete` and its own guess form through a subclass
of :class:`SeedResult` (the two-link arm: :mod:`sto.arm.seed`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from sto.core.kernels import seed_kernels
from sto.core.problem import Problem
from sto.core.solution import Guess
from sto.errors import InputError, check_number

__all__ = [
    "SeedResult",
    "seed",
    "METHODS",
    "default_tf0",
    "default_u0",
    "lowfreq_u0",
    "continuation",
    "SEED_MAXITER",
]


METHODS = ("fcnopt", "fast")
DV_MAX = 0.1  # trust region: largest change of a normalised control per step
DTF_MAX = 0.05  # ... of tf, relative
DP_MAX = 0.25  # ... of a free initial state (its units: radians for an angle)
FAST_RADIUS = 2.5  # method="fast": trust region of the descent (not the restoration) x 2.5
# The Seed's iteration budget as a start generator (``sto seed`` keeps its own 3000). A
# Seed that needs more is crawling through its last penalty stages (B = 10, 100) with its
# zero crossings settled: on the arm (mu = 1, D = 2.6 / 3.0; mu = 2, D = 2.3) the starts
# that ran into 3000 iterations (1.2-1.8 s each, the largest part of those searches) had
# their crossings within 0.04 time units of the 3000-iteration ones after 1000.
SEED_MAXITER = 1000


# -- discrete dynamics: RK4 steps with their Jacobians ---------------------------------
def _generic_forward(system, x0, V, tf, jac):
    """The same RK4 recursion and step Jacobians for any system (numpy, one step at a time)."""
    N, m = V.shape
    n = len(x0)
    H = tf / N
    bounds = np.asarray(system.bounds, float)
    X = np.empty((N + 1, n))
    A = np.zeros((N, n, n))
    Bv = np.zeros((N, n, m))
    C = np.zeros((N, n))
    X[0] = x0
    eye = np.eye(n)
    for k in range(N):
        x = X[k]
        u = V[k] * bounds
        kp = np.zeros(n)
        kx = np.zeros((n, n))
        kv = np.zeros((n, m))
        kh = np.zeros(n)
        S = np.zeros(n)
        Sx = np.zeros((n, n))
        Sv = np.zeros((n, m))
        Sh = np.zeros(n)
        for a, w in ((0.0, 1.0), (0.5, 2.0), (0.5, 2.0), (1.0, 1.0)):
            y = x + a * H * kp
            f = np.asarray(system.rhs(y, u), float)
            if jac:
                J = np.asarray(system.jac_x(y, u), float)
                Fu = np.asarray(system.jac_u(y, u), float) * bounds
                kx, kv, kh = (
                    J @ (eye + a * H * kx),
                    J @ (a * H * kv) + Fu,
                    J @ (a * (kp + H * kh)),
                )
                Sx += w * kx
                Sv += w * kv
                Sh += w * kh
            kp = f
            S += w * f
        X[k + 1] = x + H / 6.0 * S
        if jac:
            A[k] = eye + H / 6.0 * Sx
            Bv[k] = H / 6.0 * Sv
            C[k] = (S / 6.0 + H / 6.0 * Sh) / N
    return X, A, Bv, C


# -- the discretised penalised problem -------------------------------------------------
@dataclass
class _Eval:
    """One evaluation of the discrete problem at z."""

    J: float
    gJ: np.ndarray  # dJ/dz (nz,)
    psi: np.ndarray  # (q,)
    G: np.ndarray | None  # dPsi/dz (q, nz)
    X: np.ndarray  # (N+1, n)


class _Discrete:
    """The penalised problem of Eq. (31) on N intervals: z = (v, tf, x0^(k1))."""

    def __init__(self, problem: Problem, N: int, B: float):
        self.problem = problem
        self.system = problem.system
        self.N = int(N)
        self.B = float(B)
        self.m = self.system.m
        self.k1 = problem.k1
        self.nv = self.N * self.m
        self.nz = self.nv + 1 + self.k1
        self.bounds = np.asarray(self.system.bounds, float)
        self.nev = 0
        self.kernels = seed_kernels()  # the same module at every call of one process

    def split(self, z):
        return z[: self.nv].reshape(self.N, self.m), float(z[self.nv]), z[self.nv + 1 :]

    def pack(self, V, tf, p0):
        return np.concatenate([np.ravel(V), [tf], np.ravel(p0)]).astype(float)

    def trust(self, z, step, radius: float = 1.0) -> float:
        """Factor <= 1 that keeps a step inside the trust region (DV_MAX, DTF_MAX, DP_MAX),
        all scaled by ``radius``."""
        return self.kernels._trust_factor(
            step, float(z[self.nv]), self.nv, radius, DV_MAX, DTF_MAX, DP_MAX
        )

    def step_map(self, x0, V, tf, jac):
        """The RK4 recursion and its step Jacobians, (X, A, Bv, C) of
        :func:`_generic_forward`; a subclass may use a system's compiled kernels."""
        return _generic_forward(self.system, x0, V, tf, jac)

    def forward(self, V, tf, p0, jac):
        x0, dx0 = self.problem.initial_state(np.asarray(p0, float))
        x0 = np.asarray(x0, float)
        out = self.step_map(x0, V, tf, jac)
        return out, np.asarray(dx0, float)

    def cost(self, z):
        """J of Eq. (31) in normalised controls and its gradient (explicit: L has no x)."""
        V, tf, _ = self.split(z)
        return self._cost(V, tf)

    def _cost(self, V, tf):
        """:meth:`cost` at the split ``V``, ``tf`` of z."""
        h = 1.0 / self.N
        L, gv = self.kernels._penalty(V, tf, h, self.B)
        total = float(L.sum())
        g = np.zeros(self.nz)
        g[: self.nv] = gv
        g[self.nv] = h * total
        return tf * h * total, g

    def evaluate(self, z, jac=True) -> _Eval:
        self.nev += 1
        V, tf, p0 = self.split(z)
        (X, A, Bv, C), dx0 = self.forward(V, tf, p0, jac)
        psi, Px, Pp = self.problem.terminal(X[-1], p0)
        psi = np.asarray(psi, float)
        J, gJ = self._cost(V, tf)
        G = None
        if jac:
            Gv, Gt, lam0 = self.kernels._influence(
                A, Bv, C, np.ascontiguousarray(np.asarray(Px, float).T)
            )
            G = np.empty((len(psi), self.nz))
            G[:, : self.nv] = Gv.reshape(self.nv, -1).T
            G[:, self.nv] = Gt
            if self.k1:
                G[:, self.nv + 1 :] = lam0.T @ dx0 + np.asarray(Pp, float)
        return _Eval(J, gJ, psi, G, X)


# -- the descent: restoration + projected steepest descent (Bryson & Ho ch. 7) ---------
def _qp_step(G, psi, g, winv, dlo, dhi, mu=None, lm=1e-12, gram=None):
    """The step of one iteration: a small QP solved through its q multipliers.

    min_dz  g^T dz + 1/2 dz^T W dz   s.t.  Psi_z dz = -Psi,  dlo <= dz <= dhi.

    With g = k J_z and the box keeping z inside its bounds this is the steepest-descent
    step with step size k plus the restoration of the linearised terminal error (Bryson &
    Ho 1975, sec. 7.2; the same split as the STO iteration, Eqs 28-30):
    dz = clip(-W^-1 (g + Psi_z^T mu), dlo, dhi), where mu = k nu + (restoration) are the
    multipliers that make Psi_z dz = -Psi and nu those of the terminal conditions. W is
    diagonal, so the dual is a concave piecewise-quadratic function of the q
    multipliers alone; it is maximised by Newton steps with a line search (a few q x q
    solves). The regularisation -lam |mu|^2 / 2 of the dual (lam = lm times the mean
    diagonal of Psi_z W^-1 Psi_z^T) is that of a Levenberg-Marquardt step: the primal
    minimises g^T dz + 1/2 dz^T W dz + |Psi_z dz + Psi|^2 / (2 lam), so an unreachable
    Psi is restored as far as the bounds allow; lm = 1e-12 is practically exact.

    ``gram``: sum(Psi_z^2 W^-1), if the caller has it (one per iterate, several steps).

    Returns dz, mu and the free set (components strictly inside their box).
    """
    q = len(psi)
    mu = np.zeros(q) if mu is None else np.array(mu, float)
    if gram is None and q:
        gram = float((G * G * winv).sum())
    lam = lm * gram / q if q else 0.0
    # the callers pass float64 C-contiguous arrays (the C wrapper converts anything else)
    return seed_kernels()._qp_dual(G, psi, g, winv, dlo, dhi, mu, lam)


@dataclass
class _Stage:
    z: np.ndarray
    ev: _Eval
    iterations: int
    message: str
    k: float
    kkt: float
    trace: list = field(default_factory=list)
    converged: bool = False  # the KKT and terminal tolerances met (``message`` says it)


def _restore(
    d: _Discrete,
    z0: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    w: np.ndarray,
    maxiter: int,
    tol_psi: float,
    radius: float = 1.0,
) -> _Stage:
    """Restoration only: minimum-W-norm Gauss-Newton steps on Psi = 0.

    The QP of :func:`_qp_step` with g = 0, inside the trust region (DV_MAX, DTF_MAX,
    DP_MAX), accepted when |Psi|_2 decreases; otherwise the Levenberg-Marquardt
    parameter grows (x 100) and the step is tried again. From the (nearly) zero start
    this gives a smooth feasible control, the same for both methods.
    """
    z = np.clip(np.array(z0, float), lo, hi)
    winv = 1.0 / w
    ev = d.evaluate(z)
    zero = np.zeros(d.nz)
    it = 0
    lm = 1e-12
    msg = "iteration limit"
    while it < maxiter:
        err = float(np.abs(ev.psi).max(initial=0.0))
        if err < tol_psi:
            msg = "feasible"
            break
        it += 1
        base = float(ev.psi @ ev.psi)
        gram = float((ev.G * ev.G * winv).sum())
        accepted = False
        dlo, dhi = lo - z, hi - z
        for _ in range(12):
            step, _, _ = _qp_step(ev.G, ev.psi, zero, winv, dlo, dhi, lm=lm, gram=gram)
            step *= d.trust(z, step, radius)
            ev1 = d.evaluate(z + step)
            if float(ev1.psi @ ev1.psi) < base:
                accepted = True
                break
            lm = min(lm * 100.0, 1e12)
        if not accepted:
            msg = "restoration failed"
            break
        z, ev = z + step, ev1
        lm = max(lm / 100.0, 1e-12)
    return _Stage(z, ev, it, msg, 0.0, math.inf)


def _descent(
    d: _Discrete,
    z0: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    w: np.ndarray,
    maxiter: int,
    tol: float,
    tol_psi: float,
    k: float,
    spectral: bool,
    radius: float = 1.0,
) -> _Stage:
    """Minimise the discrete Eq. (31) subject to Psi = 0 and the bounds.

    Each iteration takes the step of :func:`_qp_step` with g = k J_z: steepest descent
    of J in the W metric with step size k, projected so that the linearised Psi does
    not change, plus the restoration of the linearised terminal error, with every
    control kept inside [-1, 1]. The step is scaled into the trust region (DV_MAX,
    DTF_MAX, DP_MAX times ``radius``): small steps keep the iteration on the path of
    the continuous steepest-descent flow, whose end point (the local minimum) is what
    the Seed is for. Step control: the step is accepted when the exact l1 merit
    J + rho |Psi|_1 (rho >= 2 max |nu| + 1) decreases, and k is halved until it does.

    ``spectral=False`` (FCNOPT) then grows k by 1.5. ``spectral=True`` (method "fast")
    sets k to the Barzilai-Borwein step (s^T W s) / (s^T y) of the projected gradient
    and accepts against the largest merit of the last five iterations (non-monotone).
    Converged when max |Psi| < tol_psi and the W^-1 norm of the projected gradient of
    J + nu^T Psi (the KKT residual) is below ``tol``.
    """
    z = np.clip(np.array(z0, float), lo, hi)
    winv = 1.0 / w
    ev = d.evaluate(z)
    rho = 1.0
    hist: list[tuple[float, float]] = []
    prev = None
    nu_prev = None
    trace: list[tuple] = []
    msg, converged = "iteration limit", False
    it = 0
    kkt = math.inf
    while it < maxiter:
        it += 1
        G, psi, gJ = ev.G, ev.psi, ev.gJ
        gram = float((G * G * winv).sum())
        dirn, nu, F = _kkt_direction(z, lo, hi, G, psi, gJ, winv, nu_prev, gram)
        nu_prev = nu
        kkt = float(np.sqrt((dirn[F] ** 2 * w[F]).sum()))
        err = float(np.abs(psi).max(initial=0.0))
        trace.append((ev.J, err, kkt, k, int(F.sum())))
        if err < tol_psi and kkt < tol:
            msg, converged = "converged", True
            break
        pg = -dirn * w
        if spectral and prev is not None:
            k = _barzilai_borwein(z, pg, F, prev, w, k)
        prev = (z, pg, F)
        hist = (hist + [(ev.J, float(np.abs(psi).sum()))])[-(5 if spectral else 1) :]
        # l1 merit: rho > max |nu| makes the step a descent direction
        rho = max(rho, 2.0 * float(np.abs(nu).max(initial=0.0)) + 1.0)
        phi_ref = max(a + rho * b for a, b in hist)
        found, k = _merit_step(d, z, lo, hi, G, psi, gJ, winv, gram, k, radius, rho, phi_ref)
        if found is None:
            msg = "step control failed (no decrease of the merit function)"
            break
        z, ev = found
        if not spectral:
            k *= 1.5
    return _Stage(z, ev, it, msg, k, kkt, trace, converged=converged)


def _kkt_direction(z, lo, hi, G, psi, gJ, winv, nu_prev, gram):
    """The KKT test of :func:`_descent`: the projected gradient of J + nu^T Psi in the W
    metric (the step of :func:`_qp_step` for k -> inf and Psi = 0), with the controls at
    a bound held there: (direction, nu, free set)."""
    eps = 1e-9
    at_lo, at_hi = z <= lo + eps, z >= hi - eps
    return _qp_step(
        G,
        np.zeros_like(psi),
        gJ,
        winv,
        np.where(at_lo, 0.0, -np.inf),
        np.where(at_hi, 0.0, np.inf),
        nu_prev,
        gram=gram,
    )


def _barzilai_borwein(z, pg, F, prev, w, k):
    """The Barzilai-Borwein step (s^T W s) / (s^T y) of the projected gradient over the
    components free at both iterates (method "fast"); 2 k if s^T y <= 0."""
    zp, pgp, Fp = prev
    both = F & Fp
    s_, y_ = (z - zp)[both], (pg - pgp)[both]
    sy = float(s_ @ y_)
    return float(np.clip((s_ @ (w[both] * s_)) / sy, 1e-8, 1e8)) if sy > 0 else 2.0 * k


def _merit_step(d, z, lo, hi, G, psi, gJ, winv, gram, k, radius, rho, phi_ref):
    """The step control of :func:`_descent`: the step of :func:`_qp_step` with g = k J_z,
    scaled into the trust region, k halved (at most 40 times) until the l1 merit
    J + rho |Psi|_1 is below ``phi_ref``. Returns ((z1, its evaluation) or None, k)."""
    dlo, dhi = lo - z, hi - z
    for _ in range(40):
        step, _, _ = _qp_step(G, psi, k * gJ, winv, dlo, dhi, gram=gram)
        step *= d.trust(z, step, radius)
        z1 = np.clip(z + step, lo, hi)
        ev1 = d.evaluate(z1)
        if ev1.J + rho * float(np.abs(ev1.psi).sum()) < phi_ref:
            return (z1, ev1), k
        k *= 0.5
    return None, k


# -- result ----------------------------------------------------------------------------
@dataclass
class SeedResult:
    """A solution of the penalised problem of Eq. (31) and the STO guess it implies.

    ``t`` are the N + 1 grid times (``t[-1] = tf``), ``u`` the N control values (actual
    torques, constant on each interval), ``x`` the states at the grid times, ``free0`` the
    free initial states x0^(k1). ``J`` is Eq. (31),
    ``terminal_residual`` max |Psi|.
    """

    problem: Problem
    t: np.ndarray
    u: np.ndarray
    x: np.ndarray
    tf: float
    free0: np.ndarray
    J: float
    terminal_residual: float
    iterations: int
    seconds: float
    converged: bool
    message: str
    method: str
    B: float
    stages: list = field(default_factory=list, repr=False)

    def zero_crossings(self) -> list[list[float]]:
        """Sign changes of each control, linearly interpolated between interval midpoints.

        Intervals where a control is exactly zero are skipped (the crossing is placed
        between the neighbouring nonzero values).
        """
        mid = 0.5 * (self.t[1:] + self.t[:-1])
        out = []
        for i in range(self.u.shape[1]):
            ui = self.u[:, i]
            idx = np.flatnonzero(ui != 0.0)
            cross = []
            for a, b in zip(idx[:-1], idx[1:], strict=True):
                if np.sign(ui[a]) != np.sign(ui[b]):
                    frac = ui[a] / (ui[a] - ui[b])
                    cross.append(float(mid[a] + frac * (mid[b] - mid[a])))
            out.append(cross)
        return out

    def initial_signs(self) -> list[int]:
        """Sign of each control at t = 0 (first nonzero interval; +1 if never nonzero)."""
        signs = []
        for i in range(self.u.shape[1]):
            nz = self.u[self.u[:, i] != 0.0, i]
            signs.append(int(np.sign(nz[0])) if len(nz) else 1)
        return signs

    def guess(self) -> Guess:
        """The STO first guess: switch times at the zero crossings, the initial signs,
        ``Guess(switches=..., signs0=..., free0=..., tf=...)`` (a subclass gives a
        system's own form, :class:`sto.arm.seed.SeedResult`).
        """
        cross, signs, free0 = self._guess_parts()
        return Guess(
            switches=cross,
            signs0=signs,
            free0=[float(v) for v in free0] if len(free0) else None,
            tf=float(self.tf),
        )

    def _guess_parts(self) -> tuple[list[list[float]], list[int], np.ndarray]:
        """Zero crossings, initial signs and the free initial states of the guess, the
        latter in the problem's period where it is periodic in them
        (:meth:`sto.core.problem.Problem.wrap_free`)."""
        cross = self.zero_crossings()
        signs = self.initial_signs()
        free0 = np.array(self.free0, float)
        if len(free0):
            free0 = np.asarray(self.problem.wrap_free(free0), float)
        return cross, signs, free0


# -- driver ----------------------------------------------------------------------------
EPS_U0 = 1e-3  # amplitude of the deterministic perturbation of the zero start
STAGE_TOL = 1e-3  # KKT tolerance of the continuation stages before the last
LAST_STAGE_TOL_PSI = 1e-9  # terminal tolerance of the last stage
STAGE_TOL_PSI = 1e-6
N_STAGES = 6  # B * 10^-5, ..., B


def continuation(B: float, stages: int = N_STAGES) -> list[float]:
    """The schedule of penalty weights: B 10^-(stages-1), ..., B / 10, B (just [B] if B = 0)."""
    if B == 0.0:
        return [0.0]
    return [B * 10.0 ** (j - stages + 1) for j in range(stages)]


def default_tf0(problem: Problem) -> float:
    """Starting final time: sqrt(D / b) + 1/2, b the geometric mean of the bounds.

    D is the tip travel of the problem (``problem.D``, or ``problem.d``); without one, the
    largest terminal error at the initial state. It is meant to lie *below* the optimum:
    the restoration then has to use the bounds and stretch tf, and it produces a control
    that is already close to bang-bang with the structure of the fast maneuvers. From a
    long tf0 the minimum-norm controls are small and smooth, and the descent from them
    may prefer other local minima (the arm's numbers: :mod:`sto.arm.seed`).
    """
    D = getattr(problem, "D", None)
    if D is None:
        D = getattr(problem, "d", None)
    if D is None:
        x0, _ = problem.initial_state(problem.default_free())
        psi, _, _ = problem.terminal(np.asarray(x0, float), problem.default_free())
        D = float(np.max(np.abs(psi), initial=1.0))
    b = float(np.exp(np.mean(np.log(np.asarray(problem.system.bounds, float)))))
    return math.sqrt(abs(float(D)) / b) + 0.5


def default_u0(N: int, m: int) -> np.ndarray:
    """Zero controls plus the tiny deterministic perturbation of :func:`seed` (normalised)."""
    tau = (np.arange(N) + 0.5) / N
    signs = np.array([(-1.0) ** (i + 1) for i in range(m)])  # -, +, -, ...
    return EPS_U0 * np.outer(1.0 - 2.0 * tau, signs)


def lowfreq_u0(N: int, waves, signs) -> np.ndarray:
    """Low-frequency starting controls, (N, m), in units of the bounds.

    ``v_i(tau) = signs[i] cos(waves[i] pi tau)`` for tau = t / tf at the interval
    midpoints: ``waves[i] = 1`` accelerates then brakes (one zero crossing at tf / 2),
    ``waves[i] = 2`` brakes in the middle (crossings at tf / 4 and 3 tf / 4), and so on.
    A generic family (the first cosine modes, both signs), not fitted to any solution;
    multiply by ``system.bounds`` for the ``u0`` of :func:`seed`.

    Parameters
    ----------
    N : number of control intervals.
    waves : (m,) positive integers, the half-waves of each control over [0, tf].
    signs : (m,) +1 or -1, the sign of each control at t = 0.
    """
    tau = (np.arange(N) + 0.5) / N
    return np.column_stack(
        [float(s) * np.cos(int(k) * math.pi * tau) for k, s in zip(waves, signs, strict=True)]
    )


def seed(
    problem: Problem,
    tf0: float | None = None,
    free0=None,
    B: float = 100.0,
    N: int = 100,
    method: str = "fcnopt",
    u0: np.ndarray | None = None,
    maxiter: int = 3000,
    tol: float = 1e-5,
    schedule: list[float] | None = None,
    *,
    discrete: type[_Discrete] | None = None,
    result_type: type[SeedResult] | None = None,
) -> SeedResult:
    """Solve the penalised problem of Eqs (31)-(32) from (nearly) zero controls.

    Parameters
    ----------
    problem : any :class:`sto.core.problem.Problem`; its system, initial state and terminal
        conditions are used through the generic interface (a system with compiled
        kernels through its own step map, ``discrete``: :func:`sto.arm.seed.seed`).
    tf0 : starting final time; default :func:`default_tf0` (a deliberate under-estimate).
    free0 : starting free initial states x0^(k1), default 0.
    B : penalty weight of Eq. (31); 100 is the paper's choice.
    N : number of control intervals (of tau = t / tf).
    method : ``"fcnopt"`` (default) -- steepest descent in the style of Bryson's FCNOPT,
        k grown by 1.5 after each accepted step; ``"fast"`` -- the same iteration with
        Barzilai-Borwein step sizes, a non-monotone merit test and a 2.5 times larger
        trust region in the descent (the restoration is shared, see below).
    u0 : (N, m) starting controls (actual torques, clipped to the bounds). Default: zero
        controls with a tiny deterministic perturbation, see below.
    maxiter : iteration budget over all phases.
    tol : KKT tolerance of the last stage (W^-1 norm of the projected gradient).
    schedule : penalty weights of the continuation, default :func:`continuation` (B).
    discrete, result_type : subclasses of :class:`_Discrete` and :class:`SeedResult` with a
        system's own step map and guess form (default: the generic ones).

    Returns
    -------
    SeedResult

    Notes
    -----
    *Zero start.* At u = 0 the penalty gradient 4 B v (v^2 - 1) vanishes, and so may the
    gradient of Psi (a system at rest whose terminal condition is a distance, which is
    not differentiable at zero: the arm's given distance, :mod:`sto.arm.seed`). The
    default start is therefore v_i(tau) = 1e-3 s_i (1 - 2 tau), s = (-1, +1, -1, ...): it
    moves the system a little (accelerate, decelerate) and fixes the initial signs (the
    arm's canonical image, :mod:`sto.arm.symmetry`); the restoration then grows it. An
    all-zero ``u0`` gets the same perturbation.

    *Phases.* (1) Restoration (:func:`_restore`): minimum-norm Gauss-Newton steps on
    Psi = 0 from the start, with tf and x0^(k1) free: a smooth feasible control. It is
    the same for both methods, and it decides which local minimum the descent reaches.
    (2) Descent (:func:`_descent`) on Eq. (31), with B raised along ``schedule``.
    Started at B = 100, the penalty dominates while the controls are small: its concave
    part (|v| < 1/sqrt 3) drives every control to a bound within a few steps and the
    switch structure freezes wherever it happens to be (a switch can then only move
    through an interval that crosses zero, against a barrier of about B h tf). The
    default schedule starts at 10^-5 B, practically the minimum-time problem with
    bounded controls, where the switches move freely, and multiplies B by 10 per stage
    up to B; each stage starts from the last one, the stages before the last stop at
    a KKT residual of 1e-3. The result is practically bang-bang with its switches on
    the grid (J = tf up to a few intervals held inside the bounds), so the zero
    crossings land within about one interval of the STO switch times.
    """
    t_start = time.perf_counter()
    B, N = _check_options(method, B, N)
    tf0, p0, V0 = _start(problem, N, tf0, free0, u0)
    Bs = _penalty_schedule(B, schedule)
    lo, hi, w = _box_and_metric(N, problem.system.m, problem.k1, tf0)
    z = np.concatenate([V0.ravel(), [tf0], p0])
    discrete = _Discrete if discrete is None else discrete
    d, st, iterations, stages = _run_stages(
        problem, N, Bs, z, lo, hi, w, maxiter, tol, method, discrete
    )
    result_type = SeedResult if result_type is None else result_type
    return _result(d, st, iterations, stages, method, tol, t_start, result_type)


# -- the steps of the driver -----------------------------------------------------------
def _check_options(method: str, B: float, N: int) -> tuple[float, int]:
    """Check ``method`` and return the validated penalty weight ``B`` and interval count ``N``."""
    if method not in METHODS:
        raise InputError("method", f"must be one of {', '.join(METHODS)}", method)
    B = check_number("B", B, lo=0.0)
    if isinstance(N, bool) or int(N) != N or N < 4:
        raise InputError("N", "must be an integer >= 4", N)
    return B, int(N)


def _start(
    problem: Problem, N: int, tf0: float | None, free0, u0: np.ndarray | None
) -> tuple[float, np.ndarray, np.ndarray]:
    """The validated start: tf0, free initial states p0 (k1,), normalised controls V0 (N, m)."""
    m, k1 = problem.system.m, problem.k1
    bounds = np.asarray(problem.system.bounds, float)
    tf0 = default_tf0(problem) if tf0 is None else check_number("tf0", tf0, lo=0.0, lo_open=True)
    if free0 is None:
        p0 = np.asarray(problem.default_free(), float)
    else:
        p0 = np.atleast_1d(np.asarray(free0, float)).ravel()
        if len(p0) != k1 or not np.all(np.isfinite(p0)):
            names = ", ".join(problem.free_names) or "none free"
            raise InputError("free0", f"needs {k1} finite value(s) ({names})", free0)
    if u0 is None:
        V0 = default_u0(N, m)
    else:
        U0 = np.asarray(u0, float)
        if U0.shape != (N, m) or not np.all(np.isfinite(U0)):
            raise InputError("u0", f"must be a finite array of shape ({N}, {m})")
        V0 = np.clip(U0 / bounds, -1.0, 1.0)
        if not np.any(V0):
            V0 = default_u0(N, m)
    return tf0, p0, V0


def _penalty_schedule(B: float, schedule: list[float] | None) -> list[float]:
    """The validated penalty weights of the continuation, default :func:`continuation` (B)."""
    Bs = (
        continuation(B)
        if schedule is None
        else [check_number("schedule", b, lo=0.0) for b in schedule]
    )
    if not Bs:
        raise InputError("schedule", "needs at least one penalty weight")
    return Bs


def _box_and_metric(
    N: int, m: int, k1: int, tf0: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bounds lo, hi (nz,) on z = (v, tf, x0^(k1)) and the weights w (nz,) of the metric."""
    h = 1.0 / N
    lo = np.concatenate([-np.ones(N * m), [1e-3 * tf0], np.full(k1, -np.inf)])
    hi = np.concatenate([np.ones(N * m), [np.inf], np.full(k1, np.inf)])
    # metric of the steepest descent: the L2 inner product of u(tau) (weight h per
    # interval, so that W^-1 dJ/dv is the function gradient H_u), unit weights on tf and
    # on the free initial states
    w = np.concatenate([np.full(N * m, h), [1.0], np.ones(k1)])
    return lo, hi, w


def _run_stages(
    problem: Problem,
    N: int,
    Bs: list[float],
    z: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    w: np.ndarray,
    maxiter: int,
    tol: float,
    method: str,
    discrete: type[_Discrete] = _Discrete,
) -> tuple[_Discrete, _Stage, int, list[dict]]:
    """Restoration, then one descent per weight of ``Bs``: (last d, last stage, iterations, log)."""
    k = 1e-3
    st = _restore(discrete(problem, N, Bs[0]), z, lo, hi, w, maxiter, STAGE_TOL_PSI)
    z = st.z
    iterations = st.iterations
    stages = [{"B": None, "iterations": st.iterations, "message": st.message, "kkt": st.kkt}]
    for j, Bj in enumerate(Bs):
        last = j == len(Bs) - 1
        d = discrete(problem, N, Bj)
        budget = max(1, maxiter - iterations)
        st = _descent(
            d,
            z,
            lo,
            hi,
            w,
            budget,
            tol if last else max(tol, STAGE_TOL),
            LAST_STAGE_TOL_PSI if last else STAGE_TOL_PSI,
            k,
            spectral=method == "fast",
            radius=FAST_RADIUS if method == "fast" else 1.0,
        )
        iterations += st.iterations
        z, k = st.z, st.k
        stages.append({"B": Bj, "iterations": st.iterations, "message": st.message, "kkt": st.kkt})
    return d, st, iterations, stages


def _result(
    d: _Discrete,
    st: _Stage,
    iterations: int,
    stages: list[dict],
    method: str,
    tol: float,
    t_start: float,
    result_type: type[SeedResult] = SeedResult,
) -> SeedResult:
    """The result (a ``result_type``) of the last stage ``st`` of the last discrete problem
    ``d``."""
    V, tf, p0 = d.split(st.z)
    err = float(np.max(np.abs(st.ev.psi), initial=0.0))
    converged = st.converged or (err < 1e-6 and st.kkt < 10 * tol)
    return result_type(
        problem=d.problem,
        t=np.linspace(0.0, tf, d.N + 1),
        u=V * d.bounds,
        x=st.ev.X,
        tf=tf,
        free0=np.array(p0, float),
        J=float(st.ev.J),
        terminal_residual=err,
        iterations=iterations,
        seconds=time.perf_counter() - t_start,
        converged=bool(converged),
        message=st.message,
        method=method,
        B=d.B,
        stages=stages,
    )
