"""Which EE wrench directions each sensor layout sees (iCub paper §IV; Gattringer eq. 23)."""

import numpy as np

from basesense.plants.arm_specs import arm_spec
from basesense.plants.chain_kinematics import link_poses
from basesense.systems.arm_model import ArmModel
from basesense.systems.observability import EEWrenchObservability

STRETCHED = [0.0, 0.3, 0.0, 0.0, 0.5, 0.0]  # TX90L elbow straight: a kinematic singularity
BENT = [0.4, 0.3, 0.8, 0.2, 0.5, 0.1]


def _numpy_jacobian(q, h=1e-6):
    """[ω; v] of the TCP by differentiating the numpy forward kinematics (independent of Drake)."""
    spec = arm_spec("tx90l")

    def pose(qq):
        return link_poses(spec, np.asarray(qq, float), np.eye(4))[spec.tcp]

    X0 = pose(q)
    J = np.zeros((6, 6))
    for i in range(6):
        e = np.zeros(6)
        e[i] = h
        Xp, Xm = pose(np.add(q, e)), pose(np.subtract(q, e))
        dR = (Xp[:3, :3] - Xm[:3, :3]) / (2 * h) @ X0[:3, :3].T
        J[:3, i] = [dR[2, 1], dR[0, 2], dR[1, 0]]
        J[3:, i] = (Xp[:3, 3] - Xm[:3, 3]) / (2 * h)
    return J


def test_joint_torque_map_is_the_transpose_of_the_kinematic_jacobian():
    model = ArmModel("tx90l")
    model.set_q(BENT)
    np.testing.assert_allclose(model.jacobian(), _numpy_jacobian(BENT), atol=1e-6)


def test_joint_torque_sensors_go_blind_at_a_singularity_where_base_and_chain_sensors_see():
    model = ArmModel("tx90l")
    torques = EEWrenchObservability("joint_torques", model, STRETCHED)
    assert torques.rank == 5
    u = torques.unobservable[0]
    assert np.linalg.norm(u[3:]) > 0.9  # mostly a force: along the stretched arm
    model.set_q(STRETCHED)
    arm = model.p_BoEo() - model.p_BoLink(2)
    assert abs(u[3:] @ arm) / (np.linalg.norm(u[3:]) * np.linalg.norm(arm)) > 0.95
    for layout, link in (("base_full", None), ("in_chain", 3)):
        obs = EEWrenchObservability(layout, model, STRETCHED, link=link)
        assert obs.rank == 6 and obs.singular_values[-1] > 0.1
    assert EEWrenchObservability("joint_torques", model, BENT).rank == 6


def test_reduced_base_sensor_never_sees_the_vertical_ee_moment():
    model = ArmModel("tx90l")
    for q in (STRETCHED, BENT):
        obs = EEWrenchObservability("base_reduced", model, q)
        assert obs.rank == 3 and obs.unobservable.shape == (3, 6)
        # τ_z lies in the null space: its component outside the span of the unobservable rows is zero.
        tz = np.array([0, 0, 1.0, 0, 0, 0])
        residual = tz - obs.unobservable.T @ (obs.unobservable @ tz)
        assert np.linalg.norm(residual) < 1e-12
