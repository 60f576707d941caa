"""Generic bang-bang systems: x' = f(x, u) with |u_i| <= bound_i, Eq. (6).

The STO machinery (``sto.core.simulate``, ``sto.sto``, ``sto.core.pontryagin``) only sees this
interface: a right-hand side, its Jacobians f_x and f_u, and the control bounds. The
two-link arm (``sto.arm.model``) is one instance, the double integrator below a second one
with a known answer ("the STO algorithm is applicable to any bang-bang system").

A system integrates *arcs*: intervals of constant control between consecutive switch
times, never a fixed grid that would smear a switch. Classical Runge-Kutta (RK4) steps
end on the nodes of a uniform grid of spacing ``hgrid`` and on every switch time. The
state transition matrix (STM) Phi = dx(end)/dx(start) is integrated with the same
steps (variational equation Phi' = f_x Phi), so it is the exact derivative of the
discrete flow.

Subclasses may override the ``*_arcs`` kernels with compiled versions (the arm does,
in C with numba twins: :mod:`sto.arm.kernels`); the defaults here are plain numpy and
serve small or user systems.
"""

from __future__ import annotations

import math

import numpy as np

from sto.core.constants import NODE_TOL

__all__ = ["BangBangSystem", "substeps"]


def substeps(a: float, b: float, hgrid: float) -> list[float]:
    """Step nodes of the arc [a, b]: a, the grid nodes j * hgrid inside, b.

    Steps end on a uniform grid and on the switch times, so the discrete flow is a
    smooth function of the switch times (a step count per arc would jump). A grid node
    within ``NODE_TOL`` of a step's start or of b is no node of its own.
    """
    nodes = [a]
    t = a
    while t < b:
        g = (math.floor(t / hgrid) + 1.0) * hgrid
        if g - t < NODE_TOL * hgrid:
            g += hgrid
        t = b if b - g < NODE_TOL * hgrid else min(g, b)  # a node at b to rounding: b
        nodes.append(t)
    return nodes


class BangBangSystem:
    """Interface of a bang-bang system x' = f(x, u), |u_i| <= bounds[i].

    Subclasses set ``state_names``, ``control_names`` and ``bounds`` and implement
    :meth:`rhs`, :meth:`jac_x` and :meth:`jac_u` for one state ``x`` (shape (n,)) and one
    control ``u`` (shape (m,), the actual control values, not their signs).
    """

    state_names: tuple[str, ...] = ()
    control_names: tuple[str, ...] = ()
    bounds: np.ndarray = np.ones(0)

    @property
    def n(self) -> int:
        """Number of states."""
        return len(self.state_names)

    @property
    def m(self) -> int:
        """Number of controls."""
        return len(self.control_names)

    # -- model -------------------------------------------------------------------------
    def rhs(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:  # Eq. (6)
        """x' = f(x, u): state x (n,), control u (m,) -> (n,)."""
        raise NotImplementedError

    def jac_x(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """f_x, shape (n, n), at state x (n,) and control u (m,)."""
        raise NotImplementedError

    def jac_u(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """f_u, shape (n, m), at state x (n,) and control u (m,)."""
        raise NotImplementedError

    def rhs_symbolic(self, x, u):
        """f(x, u) for CasADi symbols ``x`` (n,) and ``u`` (m,): a CasADi expression (n,).

        Optional; the second derivatives of :mod:`sto.core.second_order` (and hence the
        second-order sufficient conditions and ``method="newton"``) differentiate it
        automatically. Systems without it get "undecided" SSC verdicts.
        """
        raise NotImplementedError(f"{type(self).__name__} has no rhs_symbolic")

    def rhs_symbolic_key(self):
        """What :meth:`rhs_symbolic` depends on besides (x, u) (hashable): systems of the
        same class and key share one compiled second-derivative kernel. Default None:
        no sharing (one kernel per instance)."""
        return None

    def rhs_many(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        """f at many points: X (M, n), U (M, m) -> (M, n)."""
        return np.array([self.rhs(x, u) for x, u in zip(X, U, strict=True)])

    def jac_u_many(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        """f_u at many points: (M, n, m)."""
        return np.array([self.jac_u(x, u) for x, u in zip(X, U, strict=True)])

    # -- arc kernels (numpy defaults) ---------------------------------------------------
    def flow_jumps(self, x0: np.ndarray, times: np.ndarray, U: np.ndarray, hgrid: float):
        """:meth:`flow_arcs` and f on both sides of each interior arc boundary.

        Returns
        -------
        X, PHI : as :meth:`flow_arcs`.
        dF : (K - 1, n) f(X_k, U_{k-1}) - f(X_k, U_k), k = 1 .. K - 1 (the jump Delta u of
            Eq. 26 through f).
        f_tf : (n,) f(X_K, U_{K-1}).

        A model with compiled kernels may do it in one call (the same numbers).
        """
        X, PHI = self.flow_arcs(x0, times, U, hgrid)
        K = len(times) - 1
        dF = self.rhs_many(X[1:K], U[: K - 1]) - self.rhs_many(X[1:K], U[1:K])
        return X, PHI, dF, self.rhs(X[-1], U[-1])

    def flow_arcs(
        self, x0: np.ndarray, times: np.ndarray, U: np.ndarray, hgrid: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Integrate consecutive arcs with the state transition matrix of each arc.

        Parameters
        ----------
        x0 : (n,) initial state.
        times : (K + 1,) arc boundaries, non-decreasing, from t0 = 0 to tf.
        U : (K, m) control values on each arc.
        hgrid : spacing of the uniform step grid (tf / N); steps end on grid nodes and
            on the arc boundaries.

        Returns
        -------
        X : (K + 1, n) states at the arc boundaries.
        PHI : (K, n, n) state transition matrix of each arc.
        """
        n = self.n
        K = len(times) - 1
        X = np.empty((K + 1, n))
        PHI = np.empty((K, n, n))
        X[0] = x0
        x = np.array(x0, dtype=float)
        for k in range(K):
            P = np.eye(n)
            nodes = substeps(times[k], times[k + 1], hgrid)
            for t0, t1 in zip(nodes[:-1], nodes[1:], strict=True):
                x, P = self._rk4_stm(x, P, U[k], t1 - t0)
            X[k + 1] = x
            PHI[k] = P
        return X, PHI

    def states_arcs(
        self, x0: np.ndarray, times: np.ndarray, U: np.ndarray, hgrid: float
    ) -> np.ndarray:
        """The states X (K + 1, n) of :meth:`flow_arcs` without the transition matrices
        (the same steps; a compiled override skips the variational equation)."""
        return self.flow_arcs(x0, times, U, hgrid)[0]

    def nodes_arcs(
        self, x0: np.ndarray, times: np.ndarray, U: np.ndarray, hgrid: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """States at every step node: times (M,), states (M, n), arc index (M,)."""
        ts, xs, ks = [0.0], [np.array(x0, dtype=float)], [0]
        x = np.array(x0, dtype=float)
        for k in range(len(times) - 1):
            nodes = substeps(times[k], times[k + 1], hgrid)
            for t0, t1 in zip(nodes[:-1], nodes[1:], strict=True):
                x = self._rk4(x, U[k], t1 - t0)
                ts.append(t1)
                xs.append(x)
                ks.append(k)
        return np.array(ts), np.array(xs), np.array(ks)

    def nodes_states_arcs(
        self, x0: np.ndarray, times: np.ndarray, U: np.ndarray, hgrid: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """:meth:`nodes_arcs` and, from the same steps, the states (K + 1, n) at the arc
        boundaries, those of :meth:`states_arcs` bit for bit; None (the default) where
        the system has no such single pass. Psi alone then keeps the step nodes for the
        second derivatives at the same point (:func:`sto.core.simulate.evaluate`)."""
        return None

    def costate_arcs(
        self, xf: np.ndarray, lamf: np.ndarray, times: np.ndarray, U: np.ndarray, hgrid: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Backward integration of state and costate, Eq. (10): Lambda' = -f_x^T Lambda.

        Starts from x(tf), Lambda(tf) and runs the arcs in reverse on the same step nodes
        as the forward pass; returns node times (ascending), states and costates. The
        state is re-integrated backward rather than read from the forward pass, so the
        costates are an independent check of the forward sensitivities.
        """
        n = self.n
        ts, xs, ls = [float(times[-1])], [np.array(xf, float)], [np.array(lamf, float)]
        y = np.concatenate([xf, lamf]).astype(float)
        for k in range(len(times) - 2, -1, -1):
            u = U[k]

            def F(yy, u=u):
                x, lam = yy[:n], yy[n:]
                return np.concatenate([self.rhs(x, u), -self.jac_x(x, u).T @ lam])

            nodes = substeps(times[k], times[k + 1], hgrid)
            for t0, t1 in zip(nodes[-2::-1], nodes[:0:-1], strict=True):
                h = t0 - t1  # negative
                k1 = F(y)
                k2 = F(y + 0.5 * h * k1)
                k3 = F(y + 0.5 * h * k2)
                k4 = F(y + h * k3)
                y = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
                ts.append(t0)
                xs.append(y[:n].copy())
                ls.append(y[n:].copy())
        return np.array(ts[::-1]), np.array(xs[::-1]), np.array(ls[::-1])

    def _rk4(self, x, u, h):
        k1 = self.rhs(x, u)
        k2 = self.rhs(x + 0.5 * h * k1, u)
        k3 = self.rhs(x + 0.5 * h * k2, u)
        k4 = self.rhs(x + h * k3, u)
        return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)

    def _rk4_stm(self, x, P, u, h):
        f, J = self.rhs, self.jac_x
        x1 = x
        k1, K1 = f(x1, u), J(x1, u) @ P
        x2 = x + 0.5 * h * k1
        k2, K2 = f(x2, u), J(x2, u) @ (P + 0.5 * h * K1)
        x3 = x + 0.5 * h * k2
        k3, K3 = f(x3, u), J(x3, u) @ (P + 0.5 * h * K2)
        x4 = x + h * k3
        k4, K4 = f(x4, u), J(x4, u) @ (P + h * K3)
        return (
            x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4),
            P + h / 6.0 * (K1 + 2 * K2 + 2 * K3 + K4),
        )
