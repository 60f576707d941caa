"""Serial robot arms on the generic core: dynamics from a URDF (ADAM), rest-to-rest moves.

:mod:`~sto.robots.urdf` writes n-link planar arms (the paper's arm for n = 2) and finds
the URDFs of ``example-robot-data``; :mod:`~sto.robots.dynamics` builds M(q) and
h(q, qd) with ADAM; :mod:`~sto.robots.system` makes the :class:`sto.SymbolicSystem` of
Eq. (6) with normalised torques and the rest-to-rest problem (issue 31);
:mod:`~sto.robots.distance` the paper's given tip distance (Eqs 33-36) for n links.
"""

from sto.robots.distance import frame_position, given_distance
from sto.robots.dynamics import GRAVITY, JointDynamics, urdf_dynamics, urdf_joints
from sto.robots.system import RobotSystem, rest_to_rest, robot_system
from sto.robots.urdf import EXAMPLE_ROBOTS, TIP_FRAME, example_robot_urdf, planar_urdf

__all__ = [
    "GRAVITY",
    "JointDynamics",
    "urdf_dynamics",
    "urdf_joints",
    "RobotSystem",
    "robot_system",
    "rest_to_rest",
    "EXAMPLE_ROBOTS",
    "example_robot_urdf",
    "planar_urdf",
    "TIP_FRAME",
    "frame_position",
    "given_distance",
]
