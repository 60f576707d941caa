"""The switching regimes of Fig. 4: a name for the structure of a two-link solution."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from sto.core.constants import MANY_SWITCHES

__all__ = ["regime", "REGIMES", "SYMMETRY_TOL", "MANY_SWITCHES"]

SYMMETRY_TOL = 1e-3  # switch set = its reflection tf - t within this (time units)
REGIMES = ("one_switch", "two_shoulder", "singular", "symmetric", "other")


def _symmetric(times: Sequence[float], tf: float, tol: float = SYMMETRY_TOL) -> bool:
    """The switch set equals its reflection tf - t (controls symmetric about tf / 2)."""
    a = np.sort(np.asarray(times, float))
    b = np.sort(tf - a)
    return len(a) == len(b) and bool(np.all(np.abs(a - b) <= tol))


def regime(record: Mapping) -> str:
    """Structure class of a two-link solution, the four regimes of Fig. 4.

    ``"singular"``: more than 3 shoulder switches with a singular-arc candidate in the
    certificate, or at least :data:`MANY_SWITCHES` switches of one control (a chattering
    approximation of a singular arc, Fig. 7); ``"symmetric"``: both switch sets equal their
    reflections ``tf - t`` within :data:`SYMMETRY_TOL` (Figs 3b, 8, 9); ``"one_switch"``: one
    shoulder and one elbow switch (Fig. 5); ``"two_shoulder"``: two shoulder switches and one
    elbow switch (Fig. 6); ``"other"`` otherwise. The checks run in this order.
    """
    ts, te = list(record.get("ts") or []), list(record.get("te") or [])
    tf = float(record["tf"])
    arcs = (record.get("certificate") or {}).get("singular_arcs") or []
    n_ts, n_te = len(ts), len(te)
    if (arcs and n_ts > 3) or max(n_ts, n_te) >= MANY_SWITCHES:
        return "singular"
    if n_ts + n_te > 0 and _symmetric(ts, tf) and _symmetric(te, tf):
        return "symmetric"
    if n_ts == 1 and n_te == 1:
        return "one_switch"
    if n_ts == 2 and n_te == 1:
        return "two_shoulder"
    return "other"
