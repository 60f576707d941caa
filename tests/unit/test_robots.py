"""sto.robots: the URDF dynamics path against Pinocchio and against the paper's arm.

Known answers: Pinocchio's articulated-body algorithm (Featherstone 2008, Ch. 7) and its
analytic derivatives (Carpentier & Mansard 2018) for the dynamics ADAM builds; Eqs (1)-(4)
of Meier & Bryson (1990) (``sto.arm.model``, erratum 1: mu = M/m) for the two-link
planar URDF; and the arm's fixed-end-point solution of Fig. 3 (README, tf 2.958757)
through the robots path.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

import sto

pytest.importorskip("adam", reason="the robots extra (pip install 'sto[robots]')")

from sto.arm.model import mass_matrix, rhs_kernel
from sto.arm.problems import FixedEndpoints
from sto.robots import (
    EXAMPLE_ROBOTS,
    GRAVITY,
    example_robot_urdf,
    planar_urdf,
    rest_to_rest,
    robot_system,
    urdf_dynamics,
)

pin = pytest.importorskip("pinocchio")

PINOCCHIO_REL = 1e-10  # issue 31: ADAM's qdd and derivatives against Pinocchio's
ARM_REL = 1e-12  # the two-link URDF's M and h against Eqs (1)-(4)
SAME_TF = 1e-9  # the arm's tf through the robots path (issue 31)
STATES = 1000  # random states of the Pinocchio check

UR5_WRIST = {"wrist_1_joint": -math.pi / 2, "wrist_2_joint": 1.0, "wrist_3_joint": 0.3}
CASES = {
    "ur5": ("ur5", {}),
    "ur5_wrist_locked": ("ur5", UR5_WRIST),
    "panda": ("panda", {}),
}


def _rel(a, b) -> float:
    """max |a - b| / max |b| (b the reference)."""
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _pinocchio(urdf: str, dyn):
    """Pinocchio's model of the same free joints (the others locked as in ``dyn``)."""
    model = pin.buildModelFromXML(urdf)
    q_ref = pin.neutral(model)
    for joint, value in dyn.locked.items():
        q_ref[model.idx_qs[model.getJointId(joint)]] = value
    locked = [model.getJointId(j) for j in dyn.locked]
    model = pin.buildReducedModel(model, locked, q_ref) if locked else model
    model.gravity.linear = np.array([0.0, 0.0, -dyn.gravity])
    assert [model.names[i] for i in range(1, model.njoints)] == list(dyn.joints)
    return model, model.createData()


def _adam_and_pinocchio(urdf: str, dyn, states: int):
    """The largest relative errors of qdd, d qdd / dq, d qdd / d qd and d qdd / d tau
    (= M^-1) of ADAM (differentiated by CasADi) against Pinocchio's ABA and
    computeABADerivatives, at ``states`` random states."""
    model, data = _pinocchio(urdf, dyn)
    n = dyn.n
    q, qd, tau = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("tau", n)
    qdd = dyn.forward_dynamics(q, qd, tau)
    F = ca.Function(
        "F", [q, qd, tau], [qdd, ca.jacobian(qdd, q), ca.jacobian(qdd, qd), ca.jacobian(qdd, tau)]
    )
    rng = np.random.default_rng(31)
    err = np.zeros(4)
    for _ in range(states):
        x = rng.uniform(-math.pi, math.pi, n)
        v = rng.uniform(-2.0, 2.0, n)
        u = rng.uniform(-1.0, 1.0, n) * dyn.torque_limits
        ours = [np.array(o) for o in F(x, v, u)]
        ours[0] = ours[0].ravel()
        a = pin.aba(model, data, x, v, u)
        pin.computeABADerivatives(model, data, x, v, u)
        Minv = np.triu(data.Minv) + np.triu(data.Minv, 1).T  # the upper triangle is filled
        for k, ref in enumerate((a, data.ddq_dq, data.ddq_dv, Minv)):
            err[k] = max(err[k], _rel(ours[k], ref))
    return err


@pytest.mark.parametrize("case", sorted(CASES))
def test_adam_matches_pinocchio_on_example_robots(case):
    robot, locked = CASES[case]
    urdf = example_robot_urdf(robot)
    joints = [j for j in EXAMPLE_ROBOTS[robot][1] if j not in locked]
    dyn = urdf_dynamics(urdf, joints=joints, locked=locked)
    assert dyn.gravity == GRAVITY
    err = _adam_and_pinocchio(urdf, dyn, STATES)
    assert np.all(err <= PINOCCHIO_REL), err


def test_adam_matches_pinocchio_on_a_planar_arm_with_payload():
    urdf = planar_urdf(3, lengths=[1.0, 0.8, 0.6], masses=[2.0, 1.5, 1.0], payload=0.5)
    err = _adam_and_pinocchio(urdf, urdf_dynamics(urdf), STATES)
    assert np.all(err <= PINOCCHIO_REL), err


def test_torque_limits_come_from_the_urdf():
    dyn = urdf_dynamics(example_robot_urdf("ur5"), locked=UR5_WRIST)
    assert dyn.joints == EXAMPLE_ROBOTS["ur5"][1][:3]
    assert dyn.torque_limits.tolist() == [150.0, 150.0, 150.0]
    panda = urdf_dynamics(example_robot_urdf("panda"), joints=EXAMPLE_ROBOTS["panda"][1])
    assert panda.locked == {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    assert panda.torque_limits.tolist() == [87.0] * 4 + [12.0] * 3


# -- the paper's arm through the URDF path -----------------------------------------------
MU = 1.0
# q = (theta_s, theta_e) (joint angles), the arm's rates (omega_s, omega_e) = A q'
A = np.array([[1.0, 0.0], [1.0, 1.0]])


def papers_arm(mu: float = MU):
    """The arm of Eqs (1)-(4) as a 2-link planar URDF: unit rods, tip mass mu (units of
    m, L and T_max: time in 1/sqrt(T_max / (m L^2)))."""
    return urdf_dynamics(planar_urdf(2, payload=mu), gravity=0.0)


@pytest.mark.parametrize("mu", [0.0, 1.0, 2.0])
def test_two_link_urdf_is_the_papers_arm(mu):
    """M(q) = A^T M_abs A (kinetic energy in joint rates) and h = -M A^-1 omega'(x, 0)
    (Eqs 1-2 with u = 0), at random states."""
    dyn = papers_arm(mu) if mu else urdf_dynamics(planar_urdf(2), gravity=0.0)
    rng = np.random.default_rng(1990)
    for _ in range(200):
        q = rng.uniform(-math.pi, math.pi, 2)
        qd = rng.uniform(-3.0, 3.0, 2)
        M = np.array(dyn.mass_matrix(q))
        M_arm = A.T @ mass_matrix(q[1], mu) @ A
        assert _rel(M, M_arm) <= ARM_REL
        w = A @ qd
        x = np.array([w[0], w[1], q[1], q[0]])  # (omega_s, omega_e, theta_e, theta_s)
        h_arm = -M_arm @ np.linalg.solve(A, rhs_kernel(x, 0.0, 0.0, mu)[:2])
        h = np.array(dyn.bias_forces(q, qd)).ravel()
        assert _rel(h, h_arm) <= ARM_REL


def test_two_link_fixed_endpoints_reproduce_the_arm():
    """README's Fig. 3 case, (0, 0) -> (135, -360) deg: the same tf, status and switches
    through the URDF path as through sto.arm."""
    thetaf = (math.radians(135.0), math.radians(-360.0))
    ref = sto.solve(
        FixedEndpoints(sto.TwoLinkArm(mu=MU), (0.0, 0.0), thetaf),
        sto.Guess(ts=[0.9, 1.5, 2.1], te=[1.5], tf=3.0, us0=1, ue0=-1),
    )
    problem = rest_to_rest(robot_system(papers_arm()), [0.0, 0.0], list(thetaf), rough_tf=3.0)
    sol = sto.solve(problem, sto.Guess(switches=[[0.9, 1.5, 2.1], [1.5]], tf=3.0, signs0=[1, -1]))
    assert sol.status == ref.status == "strict local minimum"
    assert abs(sol.tf - ref.tf) <= SAME_TF
    assert [len(s) for s in sol.switches] == [len(ref.ts), len(ref.te)] == [3, 1]
    np.testing.assert_allclose(sol.switches[0], ref.ts, atol=1e-6)
    np.testing.assert_allclose(sol.switches[1], ref.te, atol=1e-6)
