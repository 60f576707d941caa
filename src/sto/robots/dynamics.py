"""Joint-space rigid-body dynamics from a URDF, by ADAM (never written by hand).

M(q) qdd + h(q, qd) = tau: the mass matrix M (CRBA) and the bias forces h (Coriolis,
centrifugal and gravity; RNEA with qdd = 0) are CasADi expressions built by ADAM
(``adam-robotics``, Dafarra et al.'s Automatic Differentiation for rigid-body-dynamics
AlgorithMs; Featherstone, *Rigid Body Dynamics Algorithms*, 2008, Chs 5-6). ADAM models
a floating base; with the base fixed (transform I, velocity 0) the joint rows and
columns of its mass matrix and bias force are those of the fixed-base arm.

Locked joints (a wrist held still) are held at given angles with zero rate and
acceleration: the free joints then obey M_ff(q) qdd_f + h_f(q, qd_f) = tau_f, the free
rows and columns with the locked values substituted.
``tests/unit/test_robots.py`` checks qdd and its derivatives against Pinocchio's ABA.
"""

from __future__ import annotations

import contextlib
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from sto.errors import InputError, check_number

__all__ = ["GRAVITY", "JointDynamics", "urdf_dynamics", "urdf_joints"]

GRAVITY = 9.80665  # standard gravity (m / s^2), along -z of the URDF's base frame
_MOVING = ("revolute", "continuous", "prismatic")


def urdf_joints(urdf: str, kinds: bool = False) -> dict:
    """The moving joints of a URDF document in file order, with their ``effort`` limits
    (inf where the URDF gives none), or with ``kinds`` their types."""
    out = {}
    for joint in ET.fromstring(urdf).iter("joint"):
        if joint.get("type") in _MOVING and kinds:
            out[joint.get("name")] = joint.get("type")
        elif joint.get("type") in _MOVING:
            limit = joint.find("limit")
            effort = None if limit is None else limit.get("effort")
            out[joint.get("name")] = float(effort) if effort is not None else np.inf
    return out


def _fixed(urdf: str, names: Sequence[str]) -> str:
    """The URDF with the joints ``names`` (held at zero) made fixed joints.

    The same robot at those joints' zero, and ADAM never sees them: its CasADi backend
    (0.5.0) builds a 12 x 1 motion subspace for a prismatic joint, so the Panda's finger
    joints, even unactuated, would stop it."""
    if not names:
        return urdf
    root = ET.fromstring(urdf)
    for joint in root.iter("joint"):
        if joint.get("name") in names:
            joint.set("type", "fixed")
            for tag in ("axis", "limit", "dynamics", "mimic", "safety_controller"):
                for child in joint.findall(tag):
                    joint.remove(child)
    return ET.tostring(root, encoding="unicode")


@dataclass(frozen=True)
class JointDynamics:
    """M(q) and h(q, qd) of the free joints, as CasADi functions.

    Attributes
    ----------
    joints : the n free joints, in the order of q.
    locked : the locked joints and their angles (rad, or m for prismatic joints).
    torque_limits : (n,) |tau_i| <= torque_limits[i] (N m, or N).
    gravity : magnitude of gravity along -z (m / s^2).
    mass_matrix : ``M(q) -> (n, n)``.
    bias_forces : ``h(q, qd) -> (n,)``.
    """

    joints: tuple[str, ...]
    locked: Mapping[str, float]
    torque_limits: np.ndarray
    gravity: float
    mass_matrix: ca.Function
    bias_forces: ca.Function

    @property
    def n(self) -> int:
        """The number of free joints."""
        return len(self.joints)

    def forward_dynamics(self, q, qd, tau):
        """qdd = M(q)^-1 (tau - h(q, qd)) for CasADi symbols or numbers: (n,)."""
        return ca.solve(self.mass_matrix(q), tau - self.bias_forces(q, qd))


@contextlib.contextmanager
def quiet_urdf_parser():
    """urdf_parser_py (ADAM's URDF reader) without its notes on the URDF elements it
    does not model (a UR5's ``<transmission>`` joints: 'Unknown attribute "type"'), which
    it writes to stderr on every load; its other messages go through."""
    try:
        from urdf_parser_py.xml_reflection import core
    except ImportError:  # no ADAM: nothing to quieten
        yield
        return
    previous = core.on_error

    def on_error(message: str) -> None:
        if not message.startswith(("Unknown attribute", "Unknown tag")):
            previous(message)

    core.on_error = on_error
    try:
        yield
    finally:
        core.on_error = previous


def urdf_dynamics(
    urdf: str,
    joints: Sequence[str] | None = None,
    locked: Mapping[str, float] | None = None,
    torque_limits: Sequence[float] | None = None,
    gravity: float = GRAVITY,
) -> JointDynamics:
    """The joint-space dynamics of a fixed-base URDF robot, by ADAM's CasADi backend.

    Parameters
    ----------
    urdf : the URDF document (text).
    joints : the free joints (default: every moving joint not in ``locked``, file order).
    locked : joints held at the given values (the others not in ``joints`` are held at 0;
        a prismatic joint only at 0).
    torque_limits : (n,) bounds of the free joints' torques (default: the URDF's
        ``effort`` limits).
    gravity : magnitude of gravity along the base's -z (0: none).
    """
    try:
        from adam.casadi import KinDynComputations
    except ImportError as exc:
        raise InputError("urdf", "needs ADAM: pip install 'sto[robots]'") from exc

    moving = urdf_joints(urdf)
    locked = {str(k): check_number(f"locked[{k}]", v) for k, v in dict(locked or {}).items()}
    if joints is None:
        joints = [j for j in moving if j not in locked]
    joints = tuple(str(j) for j in joints)
    unknown = [j for j in (*joints, *locked) if j not in moving]
    if unknown:
        raise InputError("joints", f"moving joints of the URDF {list(moving)}", unknown)
    if set(joints) & set(locked) or len(set(joints)) != len(joints) or not joints:
        raise InputError("joints", "distinct free joints, none of them locked", joints)
    held = {j: locked.get(j, 0.0) for j in moving if j not in joints}
    kinds = urdf_joints(urdf, kinds=True)
    sliding = [j for j, v in held.items() if v != 0.0 and kinds[j] == "prismatic"]
    if sliding:
        raise InputError("locked", "prismatic joints can be locked at 0 only", sliding)
    if torque_limits is None:
        limits = np.array([moving[j] for j in joints])
    else:
        limits = np.array([check_number("torque_limits", v) for v in torque_limits])
    if limits.shape != (len(joints),) or not np.all(np.isfinite(limits) & (limits > 0)):
        raise InputError("torque_limits", f"{len(joints)} positive finite bounds", limits)
    g = check_number("gravity", gravity, lo=0.0)
    turned = [j for j, v in held.items() if v == 0.0]
    bent = [j for j, v in held.items() if v != 0.0]  # ADAM's q: the free joints, then these
    with quiet_urdf_parser():
        kd = KinDynComputations(
            _fixed(urdf, turned), [*joints, *bent], gravity=np.array([0.0, 0.0, -g, 0.0, 0.0, 0.0])
        )
    n = len(joints)
    q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
    q_all = ca.vertcat(q, ca.DM([held[j] for j in bent]))
    qd_all = ca.vertcat(qd, ca.DM.zeros(len(bent)))
    base, base_v = ca.SX.eye(4), ca.SX.zeros(6)
    M = kd.mass_matrix(base, q_all)[6 : 6 + n, 6 : 6 + n]  # CRBA, the free block
    h = kd.bias_force(base, q_all, base_v, qd_all)[6 : 6 + n]  # RNEA with qdd = 0
    return JointDynamics(
        joints=joints,
        locked=held,
        torque_limits=limits,
        gravity=g,
        mass_matrix=ca.Function("M", [q], [M]),
        bias_forces=ca.Function("h", [q, qd], [h]),
    )
