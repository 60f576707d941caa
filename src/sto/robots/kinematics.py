"""Where a robot's links are: the origins of the link frames along its URDF chain, by
ADAM's forward kinematics (for drawing the arm; never written by hand).

The chain is read from the URDF (joint parent -> child, from the root link to the
deepest leaf; a serial arm has one such chain), fixed joints included, so a payload or
a tool frame at the end is a point of the chain too.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence

import numpy as np

from sto.robots.dynamics import _fixed, quiet_urdf_parser, urdf_joints

__all__ = ["chain_links", "link_points"]


def chain_links(urdf: str) -> list[str]:
    """The links of the URDF's longest chain from its root, root first."""
    children: dict[str, list[str]] = {}
    parents = set()
    for joint in ET.fromstring(urdf).findall("joint"):  # not a <transmission>'s
        parent, child = joint.find("parent").get("link"), joint.find("child").get("link")
        children.setdefault(parent, []).append(child)
        parents.add(child)
    roots = [p for p in children if p not in parents]

    def longest(link: str) -> list[str]:
        below = [longest(c) for c in children.get(link, [])]
        return [link, *max(below, key=len, default=[])]

    return longest(roots[0]) if roots else []


def link_points(
    urdf: str, joints: Sequence[str], locked: Mapping[str, float], Q: np.ndarray
) -> np.ndarray:
    """Origins of the chain's link frames in the base frame.

    Parameters
    ----------
    urdf : the URDF document.
    joints : the n free joints, the columns of ``Q``.
    locked : joints held at these values (rad); the other moving joints at 0.
    Q : (M, n) joint values (rad).

    Returns
    -------
    (M, K, 3) array
        The K link frames of :func:`chain_links` at each of the M configurations (the
        URDF's units, m).
    """
    from adam.casadi import KinDynComputations

    moving = list(urdf_joints(urdf))
    held = {j: float(locked.get(j, 0.0)) for j in moving if j not in joints}
    at_zero = [j for j, v in held.items() if v == 0.0]
    bent = [j for j, v in held.items() if v != 0.0]
    model_urdf = _fixed(urdf, at_zero)
    with quiet_urdf_parser():
        kd = KinDynComputations(model_urdf, [*joints, *bent])
    fk = [kd.forward_kinematics_fun(link) for link in chain_links(model_urdf)]
    base = np.eye(4)
    Q = np.atleast_2d(np.asarray(Q, float))
    out = np.empty((len(Q), len(fk), 3))
    for m, q in enumerate(Q):
        s = np.concatenate([q, [held[j] for j in bent]])
        for k, f in enumerate(fk):
            out[m, k] = np.asarray(f(base, s))[:3, 3]
    return out
