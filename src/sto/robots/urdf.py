"""Robot descriptions (URDF): n-link planar arms from their parameters, real arms from
``example-robot-data``.

:func:`planar_urdf` writes the URDF of the arm of Meier & Bryson (1990) generalised to
n links: revolute joints about z, the links in the horizontal plane (gravity along -z
does no work on them), uniform links by default, a point payload at the tip. With
n = 2, unit lengths and masses, rod inertias and payload mu it is the paper's arm
(Eqs 1-4; erratum 1: mu = M/m), which ``tests/unit/test_robots.py`` checks.
:func:`example_robot_urdf` returns the URDF text of a robot of the
``example-robot-data`` wheel (its files ship in the wheel; nothing is downloaded).
"""

from __future__ import annotations

from collections.abc import Sequence
from importlib import metadata
from pathlib import Path

from sto.errors import InputError, check_number

__all__ = ["planar_urdf", "example_robot_urdf", "EXAMPLE_ROBOTS", "TIP_FRAME"]

# the URDFs of example-robot-data used here, by short name: (file under robots/, the
# joints in chain order from the base)
EXAMPLE_ROBOTS = {
    "ur5": (
        "ur_description/urdf/ur5_robot.urdf",
        (
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint",
        ),
    ),
    "panda": (
        "panda_description/urdf/panda.urdf",
        tuple(f"panda_joint{i}" for i in range(1, 8)),
    ),
}
TIP_FRAME = "tip"  # the link at the end of the last link of planar_urdf (no inertia)
_ROBOTS_DIR = "cmeel.prefix/share/example-robot-data/robots"


def _per_link(name: str, value, n: int, default) -> list[float]:
    """n positive numbers from a scalar, a sequence of n, or the default (a callable of
    the link index)."""
    if value is None:
        vals = [default(i) for i in range(n)]
    elif isinstance(value, int | float):
        vals = [value] * n
    else:
        vals = list(value)
    if len(vals) != n:
        raise InputError(name, f"{n} values, one per link", vals)
    return [check_number(f"{name}[{i}]", v, lo=0.0, lo_open=True) for i, v in enumerate(vals)]


def _point(link: str, parent: str, offset: float, mass: float | None) -> list[str]:
    """URDF lines of a link fixed at ``offset`` along ``parent``'s x axis: a point mass
    (no rotational inertia), or with ``mass`` None a frame without inertia."""
    out = [
        f'  <joint name="{link}_joint" type="fixed">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{link}"/>',
        f'    <origin xyz="{offset!r} 0 0" rpy="0 0 0"/>',
        "  </joint>",
    ]
    if mass is None:
        return [*out, f'  <link name="{link}"/>']
    return [
        *out,
        f'  <link name="{link}">',
        "    <inertial>",
        '      <origin xyz="0 0 0" rpy="0 0 0"/>',
        f'      <mass value="{mass!r}"/>',
        '      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
        "    </inertial>",
        "  </link>",
    ]


def planar_urdf(
    n: int,
    lengths: float | Sequence[float] = 1.0,
    masses: float | Sequence[float] = 1.0,
    inertias: float | Sequence[float] | None = None,
    payload: float = 0.0,
    torque_limits: float | Sequence[float] = 1.0,
    name: str = "planar_arm",
) -> str:
    """The URDF of an n-link planar arm: joints ``joint_1`` .. ``joint_n`` about z.

    Parameters
    ----------
    n : number of links (and revolute joints), >= 1.
    lengths : link lengths l_i (joint i+1 sits at l_i along link i's x axis).
    masses : link masses m_i, each with its centre of mass at l_i / 2.
    inertias : moments of inertia about z through each link's centre of mass (default
        m_i l_i^2 / 12, a uniform rod; the paper's links).
    payload : point mass at the tip of link n (the paper's M; mu = M / m for unit m).
    torque_limits : |tau_i| <= torque_limits[i] (the URDF's ``effort``).
    name : the robot's name.

    Returns
    -------
    str
        The URDF document. Each link is a rod along x (inertia about x zero, about y
        and z the given one); the payload is a massless-inertia link on a fixed joint, and a
        link ``tip`` without inertia marks the end of the last link (the tip frame).
    """
    if not isinstance(n, int) or n < 1:
        raise InputError("n", "a positive number of links", n)
    ls = _per_link("lengths", lengths, n, lambda i: 1.0)
    ms = _per_link("masses", masses, n, lambda i: 1.0)
    Is = _per_link("inertias", inertias, n, lambda i: ms[i] * ls[i] ** 2 / 12.0)
    taus = _per_link("torque_limits", torque_limits, n, lambda i: 1.0)
    payload = check_number("payload", payload, lo=0.0)
    out = [f'<?xml version="1.0"?>\n<robot name="{name}">', '  <link name="base_link"/>']
    parent, offset = "base_link", 0.0
    for i in range(n):
        link = f"link_{i + 1}"
        out += [
            f'  <joint name="joint_{i + 1}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="{link}"/>',
            f'    <origin xyz="{offset!r} 0 0" rpy="0 0 0"/>',
            '    <axis xyz="0 0 1"/>',
            f'    <limit effort="{taus[i]!r}" lower="-1e6" upper="1e6" velocity="1e6"/>',
            "  </joint>",
            f'  <link name="{link}">',
            "    <inertial>",
            f'      <origin xyz="{ls[i] / 2.0!r} 0 0" rpy="0 0 0"/>',
            f'      <mass value="{ms[i]!r}"/>',
            f'      <inertia ixx="0" ixy="0" ixz="0" iyy="{Is[i]!r}" iyz="0" izz="{Is[i]!r}"/>',
            "    </inertial>",
            "  </link>",
        ]
        parent, offset = link, ls[i]
    out += _point(TIP_FRAME, parent, offset, None)  # the tip frame: no mass of its own
    if payload > 0:
        out += _point("payload", parent, offset, payload)
    out.append("</robot>\n")
    return "\n".join(out)


def example_robots_dir() -> Path:
    """The ``robots/`` folder of the installed ``example-robot-data`` wheel."""
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError as exc:
        raise InputError("robot", "needs example-robot-data: pip install 'sto[robots]'") from exc
    return Path(dist.locate_file(_ROBOTS_DIR))


def example_robot_urdf(robot: str) -> str:
    """The URDF text of ``robot`` (a key of :data:`EXAMPLE_ROBOTS`: ``ur5``, ``panda``)."""
    if robot not in EXAMPLE_ROBOTS:
        raise InputError("robot", f"one of {sorted(EXAMPLE_ROBOTS)}", robot)
    return (example_robots_dir() / EXAMPLE_ROBOTS[robot][0]).read_text()
