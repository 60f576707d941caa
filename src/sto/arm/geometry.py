"""Geometry of the two-link arm (links of length L = 1): tip position and Eq. (5).

Light on purpose (no numba): the CLI, the tables and the report check distances with it.
"""

from __future__ import annotations

import math
from types import ModuleType
from typing import Any

import numpy as np

__all__ = ["D_MAX", "tip_position", "distance", "tip_offset", "tip_offset_terms"]

D_MAX = 4.0  # fully stretched at both ends: the largest tip travel, in link lengths


def tip_position(theta_s, theta_e):
    """Tip (x, y) in link lengths for shoulder angle theta_s and elbow angle theta_e."""
    theta_s = np.asarray(theta_s, float)
    theta_e = np.asarray(theta_e, float)
    return (
        np.cos(theta_s) + np.cos(theta_s + theta_e),
        np.sin(theta_s) + np.sin(theta_s + theta_e),
    )


def distance(theta_e0: float, theta_sf: float, theta_ef: float) -> float:
    """Tip travel with theta_s(t0) = 0: Eq. (5) corrected by erratum 2.

    D = {[1 + cos theta_e0 - cos theta_sf - cos(theta_sf + theta_ef)]^2
         + [sin theta_e0 - sin theta_sf - sin(theta_sf + theta_ef)]^2}^(1/2)
    """
    return math.hypot(*tip_offset(theta_e0, theta_sf, theta_ef))


def tip_offset(
    theta_e0: Any, theta_sf: Any, theta_ef: Any, lib: ModuleType = math
) -> tuple[Any, Any]:
    """The two components under the root of the corrected Eq. (5) (erratum 2: the outer
    link at theta_sf + theta_ef), with theta_s(t0) = 0; link lengths.

    ``lib``: the module whose ``cos`` and ``sin`` are used, :mod:`math` for floats or
    ``casadi`` for symbolic arguments (:mod:`sto.arm.symbolic`): one formula for both.
    """
    dx, dy, _ = tip_offset_terms(theta_e0, theta_sf, theta_ef, lib)
    return dx, dy


def tip_offset_terms(theta_e0: Any, theta_sf: Any, theta_ef: Any, lib: ModuleType = math):
    """:func:`tip_offset` and the cosines and sines it is made of, (dx, dy, (cos theta_e0,
    sin theta_e0, cos theta_sf, sin theta_sf, cos(theta_sf + theta_ef), sin(theta_sf +
    theta_ef))), for a caller that differentiates it (the distance problem's Psi_x)."""
    c0, s0 = lib.cos(theta_e0), lib.sin(theta_e0)
    cs, ss = lib.cos(theta_sf), lib.sin(theta_sf)
    ce, se = lib.cos(theta_sf + theta_ef), lib.sin(theta_sf + theta_ef)
    return 1.0 + c0 - cs - ce, s0 - ss - se, (c0, s0, cs, ss, ce, se)  # Eq. (5), erratum 2
