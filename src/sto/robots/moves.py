"""A catalogue move: a rest-to-rest motion of a robot named by a few parameters, posed and
solved twice (STO without a guess, then the collocation warm from STO's answer).

A move is one entry of the workflow's ``robots.moves`` (config/robots.yaml): a planar
n-link arm of :func:`sto.robots.planar_urdf` (``robot: planar``) or an arm of
``example-robot-data`` (``ur5``, ``panda``) with some joints locked, rest at q0 to rest
at qf (:func:`sto.robots.rest_to_rest`). :func:`solve_move` runs ``sto.solve`` (the
no-guess search of :mod:`sto.core.search`), then
:func:`sto.core.collocation.collocate` on N intervals from STO's solution and its mesh
error |tf_N - tf_2N| (:func:`sto.core.collocation.mesh_error`), the cross-check of
issue 31, item 3.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field

from sto.core.status import Status
from sto.errors import InputError, check_number
from sto.robots.dynamics import GRAVITY, urdf_dynamics
from sto.robots.system import RobotSystem, rest_to_rest, robot_system
from sto.robots.urdf import EXAMPLE_ROBOTS, example_robot_urdf, planar_urdf

__all__ = ["MoveSpec", "MoveResult", "move_spec", "move_urdf", "move_problem", "solve_move"]

ROBOTS = ("planar", *sorted(EXAMPLE_ROBOTS))
PLANAR_LINKS_MAX = 6  # planar arms of 1 .. this many links
JOINT_ANGLE_MAX_DEG = 720.0  # |q0|, |qf| and locked angles at most this (deg)
CERTIFIED = (Status.STRICT_LOCAL_MINIMUM, Status.SINGULAR_ARC)  # issue 31's certified words
_KEYS = {
    "robot",
    "links",
    "payload",
    "joints",
    "locked_deg",
    "gravity",
    "time_unit_s",
    "q0_deg",
    "qf_deg",
    "rough_tf",
}


@dataclass(frozen=True)
class MoveSpec:
    """One move of the catalogue (the keys of a ``robots.moves`` entry, config/README.md).

    Attributes
    ----------
    name : the move's key (file stem of its outputs).
    robot : ``planar`` or a key of :data:`sto.robots.EXAMPLE_ROBOTS`.
    links, payload : planar arms: number of unit rods, point mass at the tip.
    joints : URDF robots: the free joints (default: every moving joint not locked).
    locked_deg : joints held still, at these angles (deg); the others not free at 0.
    gravity : magnitude of gravity along the base's -z (m / s^2).
    time_unit_s : the unit of time T (s); tf is reported in T and in seconds.
    q0_deg, qf_deg : (n,) rest configurations at t0 and tf (deg).
    rough_tf : a rough final time (units T) for the search's starts.
    """

    name: str
    robot: str
    q0_deg: tuple[float, ...]
    qf_deg: tuple[float, ...]
    links: int = 3
    payload: float = 0.0
    joints: tuple[str, ...] = ()
    locked_deg: Mapping[str, float] = field(default_factory=dict)
    gravity: float = GRAVITY
    time_unit_s: float = 1.0
    rough_tf: float = 1.0

    def to_dict(self) -> dict:
        """The spec as a JSON-ready dict (lists, a plain dict of locked angles)."""
        d = asdict(self)
        d["q0_deg"], d["qf_deg"] = list(self.q0_deg), list(self.qf_deg)
        d["joints"], d["locked_deg"] = list(self.joints), dict(self.locked_deg)
        return d


def _angles(where: str, values) -> tuple[float, ...]:
    if not isinstance(values, list | tuple) or not values:
        raise InputError(where, "a list of joint angles (deg)", values)
    return tuple(
        check_number(f"{where}[{i}]", v, lo=-JOINT_ANGLE_MAX_DEG, hi=JOINT_ANGLE_MAX_DEG)
        for i, v in enumerate(values)
    )


def move_spec(name: str, entry: Mapping) -> MoveSpec:
    """The :class:`MoveSpec` of config entry ``robots.moves.<name>``, checked key by key
    (an :class:`~sto.errors.InputError` names the key)."""
    where = f"robots.moves.{name}"
    unknown = sorted(set(entry) - _KEYS)
    if unknown:
        raise InputError(where, f"keys among {sorted(_KEYS)}", unknown)
    robot = entry.get("robot")
    if robot not in ROBOTS:
        raise InputError(f"{where}.robot", f"one of {list(ROBOTS)}", robot)
    links = entry.get("links", 3)
    if robot == "planar" and (not isinstance(links, int) or not 1 <= links <= PLANAR_LINKS_MAX):
        raise InputError(f"{where}.links", f"an integer 1 .. {PLANAR_LINKS_MAX}", links)
    locked = {
        str(k): check_number(
            f"{where}.locked_deg.{k}", v, lo=-JOINT_ANGLE_MAX_DEG, hi=JOINT_ANGLE_MAX_DEG
        )
        for k, v in dict(entry.get("locked_deg") or {}).items()
    }
    spec = MoveSpec(
        name=name,
        robot=robot,
        q0_deg=_angles(f"{where}.q0_deg", entry.get("q0_deg")),
        qf_deg=_angles(f"{where}.qf_deg", entry.get("qf_deg")),
        links=links,
        payload=check_number(f"{where}.payload", entry.get("payload", 0.0), lo=0.0),
        joints=tuple(str(j) for j in entry.get("joints") or ()),
        locked_deg=locked,
        gravity=check_number(f"{where}.gravity", entry.get("gravity", GRAVITY), lo=0.0),
        time_unit_s=check_number(
            f"{where}.time_unit_s", entry.get("time_unit_s", 1.0), lo=0.0, lo_open=True
        ),
        rough_tf=check_number(
            f"{where}.rough_tf", entry.get("rough_tf", 1.0), lo=0.0, lo_open=True
        ),
    )
    if len(spec.q0_deg) != len(spec.qf_deg):
        raise InputError(f"{where}.qf_deg", f"{len(spec.q0_deg)} angles, as q0_deg", spec.qf_deg)
    return spec


def move_urdf(spec: MoveSpec) -> str:
    """The URDF document of the move's robot."""
    if spec.robot == "planar":
        return planar_urdf(spec.links, payload=spec.payload)
    return example_robot_urdf(spec.robot)


def move_joints(spec: MoveSpec) -> tuple[str, ...]:
    """The free joints, in the order of q (planar: all; URDF robots: ``joints``, or the
    robot's chain without the locked ones)."""
    if spec.robot == "planar":
        return tuple(f"joint_{i + 1}" for i in range(spec.links))
    return spec.joints or tuple(
        j for j in EXAMPLE_ROBOTS[spec.robot][1] if j not in spec.locked_deg
    )


def move_problem(spec: MoveSpec):
    """The move's :class:`sto.robots.RobotSystem` and rest-to-rest problem (q in rad)."""
    deg = math.pi / 180.0
    locked = {j: v * deg for j, v in spec.locked_deg.items()}
    dyn = urdf_dynamics(
        move_urdf(spec), joints=move_joints(spec), locked=locked, gravity=spec.gravity
    )
    system: RobotSystem = robot_system(dyn, time_unit=spec.time_unit_s)
    q0 = [v * deg for v in spec.q0_deg]
    qf = [v * deg for v in spec.qf_deg]
    return system, rest_to_rest(system, q0, qf, rough_tf=spec.rough_tf)


@dataclass
class MoveResult:
    """A move solved: STO's :class:`sto.Solution`, the collocation's
    :class:`sto.core.collocation.CollocationResult` on N intervals warm from it, its mesh
    error |tf_N - tf_2N| (NaN where the 2N solve failed or the collocation did), and the
    wall seconds of the three steps (``sto``, ``collocation``, ``mesh_error``)."""

    spec: MoveSpec
    system: RobotSystem
    solution: object
    collocation: object
    mesh_error: float
    seconds: dict

    @property
    def certified(self) -> bool:
        """STO's status is a certified one (:data:`CERTIFIED`)."""
        return Status.parse(self.solution.status) in CERTIFIED


def solve_move(spec: MoveSpec, N: int, say: Callable[[str], None] | None = None) -> MoveResult:
    """STO without a guess (``sto.solve(problem)``), then the collocation on ``N``
    intervals warm from STO's solution, then its mesh error."""
    from sto.core.collocation import collocate, mesh_error
    from sto.core.solve import solve

    system, problem = move_problem(spec)
    t0 = time.perf_counter()
    sol = solve(problem)
    t1 = time.perf_counter()
    if say:
        say(f"STO: tf = {sol.tf:.6f}, {sol.status} ({t1 - t0:.1f} s)")
    col = collocate(problem, N, guess=sol)
    t2 = time.perf_counter()
    if say:
        say(f"collocation N = {N}: tf = {col.tf:.6f}, {col.status} ({t2 - t1:.1f} s)")
    err = mesh_error(col) if col.success else math.nan
    t3 = time.perf_counter()
    if say:
        say(f"mesh error |tf_N - tf_2N| = {err:.2e} ({t3 - t2:.1f} s)")
    seconds = {"sto": t1 - t0, "collocation": t2 - t1, "mesh_error": t3 - t2}
    return MoveResult(spec, system, sol, col, err, seconds)
