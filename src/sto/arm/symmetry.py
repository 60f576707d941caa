"""Symmetries of the given-distance problem and the canonical form of its solutions.

Two exact symmetries map optimal solutions to optimal solutions of the same problem:

- mirror: (theta, omega, u) -> (-theta, -omega, -u); Eqs (1)-(4) are odd in
  (theta_e, omega, u) and the distance of Eq. (5) is even;
- time reversal: x(t) -> x(tf - t) with the velocities negated; the same torques
  u(tf - t) produce it (no dissipation), and the rotation theta_s -> theta_s - theta_s(tf)
  brings the new start back to theta_s(t0) = 0. The new theta_e0 is theta_e(tf).

So every solution stands for four. The canonical form reported everywhere is the one with
u_s(0) = -1 and u_e(0) = +1 where one of the four has it (the printed theta_e0 of
Figs 5-14 all fit this choice: tests/unit/test_paper_cases.py), and, between a solution
and its time-reversed mirror image when both have these signs, the one whose first elbow
switch comes first (Fig. 5: t_e1 = 0.56 rather than tf - 0.56 = 1.60).
"""

from __future__ import annotations

import math

import numpy as np

from sto.core.simulate import Structure

__all__ = [
    "variants",
    "canonical",
    "canonical_given_distance",
    "canonical_fixed_endpoints",
    "reversed_mirror",
    "reversible",
]


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def variants(structure: Structure, z: np.ndarray, xf: np.ndarray):
    """The four images (name, structure, z) of a given-distance solution."""
    switches, p0, tf = structure.split(z)
    signs = np.array(structure.signs0)
    final_signs = signs * (-1) ** np.array(structure.counts)
    rev = [np.sort(tf - np.asarray(s)) for s in switches]
    the_f = _wrap(float(xf[2]))
    out = []
    th0 = _wrap(float(p0[0]))  # theta_e enters only through sin and cos: wrap it
    for name, sw, sg, th in (
        ("identity", switches, signs, th0),
        ("mirror", switches, -signs, -th0),
        ("reversal", rev, final_signs, the_f),
        ("reversal+mirror", rev, -final_signs, -the_f),
    ):
        st = Structure(tuple(int(v) for v in sg), structure.counts, structure.k1)
        out.append((name, st, Structure.pack(sw, [th], tf)))
    return out


def reversed_mirror(structure: Structure, z: np.ndarray):
    """Time reversal and mirror together, for problems without free initial states."""
    switches, p0, tf = structure.split(z)
    final_signs = np.array(structure.signs0) * (-1) ** np.array(structure.counts)
    rev = [np.sort(tf - np.asarray(s)) for s in switches]
    st = Structure(tuple(int(v) for v in -final_signs), structure.counts, structure.k1)
    return st, Structure.pack(rev, p0, tf)


def canonical_given_distance(structure: Structure, z: np.ndarray, xf: np.ndarray):
    """(name, structure, z) of the canonical image of a given-distance solution."""
    return _first_min(variants(structure, z, xf), _key)


def reversible(theta0, thetaf) -> bool:
    """Whether reversal + mirror, theta(t) -> theta0 + thetaf - theta(tf - t), maps the
    fixed end points (theta_s0, theta_e0) -> (theta_sf, theta_ef) onto themselves: it
    does for any theta_s (Eqs 1-4 do not contain theta_s) and where theta_e0 + theta_ef
    is a multiple of 2 pi (theta_e enters only through sin and cos): theta_e0 = -theta_ef
    (Fig. 3a, Fig. 15's "conventional" problem), Fig. 3b (0 -> -360 deg) and both
    problems equivalent to D = 4 (0 -> 0 and 0 -> -360 deg)."""
    k = (theta0[1] + thetaf[1]) / (2.0 * math.pi)
    return abs(k - round(k)) < 1e-12


def canonical_fixed_endpoints(theta0, thetaf, structure: Structure, z: np.ndarray):
    """(name, structure, z) of the canonical image of a fixed-end-point solution.

    Where reversal + mirror maps the end points onto themselves (:func:`reversible`)
    both images are candidates, and the one whose first elbow switch comes first is
    reported. Otherwise the identity.
    """
    if reversible(theta0, thetaf):
        st2, z2 = reversed_mirror(structure, z)
        cands = [("identity", structure, z), ("reversal+mirror", st2, z2)]
        return _first_min(cands, lambda v: _key(v)[2:])  # the end points fix the signs
    return "identity", structure, z


def canonical(problem, structure: Structure, z: np.ndarray, xf: np.ndarray):
    """(name, structure, z) of the canonical image of a solution of ``problem``
    (:meth:`Problem.canonical`; the identity where no symmetry applies)."""
    return problem.canonical(structure, z, xf)


def _first_min(cands, key):
    """The first candidate whose key is smallest, switch times compared to within
    TIE_TIME: a time-symmetric solution and its image differ only by rounding, and a
    rounded comparison would let the last digits pick the image (Fig. 3b flipped to its
    reversal + mirror between two runs whose tf agreed to 1e-15)."""
    best, kb = cands[0], key(cands[0])
    for c in cands[1:]:
        kc = key(c)
        for a, b in zip(kc, kb, strict=True):
            if isinstance(a, float) and abs(a - b) <= TIE_TIME:
                continue
            if a < b:
                best, kb = c, kc
            if a != b:
                break
    return best


TIE_TIME = 1e-6  # switch times this close (time units) are equal in the canonical choice


def _key(v):
    """Prefer u_s(0) = -1, then u_e(0) = +1, then the earlier first elbow switch; ties
    (time-symmetric solutions) keep the first variant, the identity."""
    name, st, zz = v
    sw, _, tf = st.split(zz)
    te1 = sw[1][0] if len(sw[1]) else tf
    ts1 = sw[0][0] if len(sw[0]) else tf
    return (st.signs0[0] != -1, st.signs0[1] != 1, float(te1), float(ts1))
