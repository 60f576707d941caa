"""The given tip distance for n-link arms: Eqs (33)-(36) of Meier & Bryson (1990), any n.

Rest to rest, the tip moves a given distance D: x(0) = (q(0), 0), Psi = (qd(tf),
|p_tip(q(tf)) - p_tip(q(0))| - D), tf minimum. The tip position p_tip(q) is the forward
kinematics of a frame of the URDF by ADAM (the same model as the dynamics of
:mod:`sto.robots.dynamics`; :func:`sto.robots.planar_urdf` writes a ``tip`` frame at the
end of the last link). For n = 2 it is the paper's problem, whose Eq. (5) (erratum 2) is
the planar formula of this distance.

The free initial state. The problem is invariant under a rotation of the base: rotating
the whole motion about joint 1's axis changes neither the dynamics of a planar arm (its
mass matrix depends on q2 .. qn only; gravity along the axis does no work) nor the
distance. So q1(0) = 0, as the paper's theta_s(0) = 0, and the free initial values
(p0 of Eq. 7) are the remaining joint angles q2(0) .. qn(0), relative angles like the
paper's theta_e(0) (k1 = n - 1; the final configuration is free but for the distance).
A second symmetry, the mirror q -> -q (with qd -> -qd and u -> -u: the planar dynamics
are odd in (q, qd, u), the distance even), maps every solution with p0 to one with -p0.
It is not removed by a bound on p0 (both images are interior solutions and a bound
would make one of them a boundary point); it is removed, as in :mod:`sto.arm.symmetry`,
by the sign of the first control where one wants one answer of the pair.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca

from sto.core.symbolic.problem import SymbolicProblem
from sto.errors import InputError, check_number
from sto.robots.dynamics import JointDynamics, _fixed, quiet_urdf_parser
from sto.robots.system import RobotSystem
from sto.robots.urdf import TIP_FRAME

__all__ = ["frame_position", "given_distance"]


def frame_position(urdf: str, dynamics: JointDynamics, frame: str = TIP_FRAME) -> ca.Function:
    """The position of ``frame`` in the base frame as a function of the free joints.

    Parameters
    ----------
    urdf : the URDF document the ``dynamics`` were built from.
    dynamics : its free and locked joints (:func:`sto.robots.urdf_dynamics`).
    frame : a link of the URDF.

    Returns
    -------
    casadi.Function
        ``p(q) -> (3,)``, ADAM's forward kinematics with the locked joints held as in
        ``dynamics``.
    """
    from adam.casadi import KinDynComputations

    turned = [j for j, v in dynamics.locked.items() if v == 0.0]
    bent = [j for j, v in dynamics.locked.items() if v != 0.0]
    with quiet_urdf_parser():
        kd = KinDynComputations(_fixed(urdf, turned), [*dynamics.joints, *bent])
    q = ca.SX.sym("q", dynamics.n)
    q_all = ca.vertcat(q, ca.DM([dynamics.locked[j] for j in bent]))
    try:
        H = kd.forward_kinematics(frame, ca.SX.eye(4), q_all)
    except ValueError as exc:  # ADAM (0.5.0): a frame not in the URDF
        raise InputError("frame", "a link of the URDF", frame) from exc
    return ca.Function("p_tip", [q], [ca.simplify(H[:3, 3])])


def given_distance(
    system: RobotSystem,
    D: float,
    tip: ca.Function,
    free0: Sequence[float] | None = None,
    rough_tf: float = 1.0,
) -> SymbolicProblem:
    """The tip moves the distance D, rest to rest, q1(0) = 0 and q2(0) .. qn(0) free.

    The n-link form of the paper's problem (Eqs 33-36; Eq. 5 with erratum 2 the n = 2
    distance): x(0) = (0, p0, 0) with p0 = (q2(0), .., qn(0)) (Eq. 7; the module's
    docstring says why), Psi = (qd(tf), |p_tip(q(tf)) - p_tip(q(0))| - D) (Eq. 8; n + 1
    conditions), the final joint angles free.

    Parameters
    ----------
    system : a robot's bang-bang system (:func:`sto.robots.robot_system`), n >= 2 joints.
    D : the tip's travel (the URDF's length unit), 0 < D below the reach (at full reach
        stretched at both ends the distance's gradient vanishes).
    tip : ``p(q) -> (3,)``, the tip position (:func:`frame_position`).
    free0 : (n - 1,) default q2(0) .. qn(0) (default 0: stretched), the start of a guess
        without them and of the search.
    rough_tf : time scale of the no-guess search (time units).
    """
    dyn = system.dynamics
    n = dyn.n
    if n < 2:
        raise InputError("system", "an arm of at least two joints (q2(0) .. qn(0) free)", n)
    D = check_number("D", D, lo=0.0, lo_open=True)
    joints = dyn.joints

    def x0(p0):  # Eq. (7): q1(0) = 0 (base rotation), q2(0) .. qn(0) = p0, at rest
        return [0.0, *[p0[i] for i in range(n - 1)], *([0.0] * n)]

    def psi(xf, p0):  # Eq. (8): at rest, and the tip's travel D (Eq. 5 for n = 2)
        start = tip(ca.vertcat(0.0, p0))
        travel = ca.sqrt(ca.sumsqr(tip(xf[:n]) - start))
        return [*[xf[n + i] for i in range(n)], travel - D]

    return SymbolicProblem(
        system,
        x0,
        psi,
        free_names=[f"q_{j}0" for j in joints[1:]],
        psi_names=[f"qd_{j}(tf)" for j in joints] + ["distance - D"],
        free0=free0,
        rough_tf=rough_tf,
        kind="robot_given_distance",
    )
