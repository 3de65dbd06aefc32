"""In-chain F/T sensor (iCub): distal joint torques and one EE wrench, against the plant's truth."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from basesense.diagrams.scenarios.static import DEFAULT_GAINS
from basesense.plants.chain_sensor import FLANGE_INERTIA, FLANGE_MASS
from basesense.plants.station import MakeStation, StationConfig
from basesense.systems.arm_model import ArmModel
from basesense.systems.base_sensor_joint_torques import JointTorquesFromBaseWrench
from basesense.systems.chain_sensor_estimator import FromChainSensor
from basesense.systems.joint_pd_controller import JointPdController
from basesense.systems.joint_torque_sensors import CalibrateJointTorqueSensors, FuseJointTorques
from tests.locked_arm import LockedArm

Q0 = np.array([0.3, 0.5, 0.4, 0.2, 0.6, 0.1])
K = 3


def _station():
    return MakeStation(
        StationConfig(arm="tx90l", mount="ideal", friction_enabled=False, q0=list(Q0), chain_sensor_link=K)
    )


def _flange_moments(model: ArmModel, k: int) -> np.ndarray:
    """Per joint, the moment about its axis of the 50 g sensor flange's weight [N·m] for the joints proximal to
    it (0 elsewhere): the plant carries the flange, the estimator's model (the plain arm) does not. Numpy on
    the model's own kinematics, apart from the estimator's Newton-Euler sums."""
    p_f = model.plant.GetBodyByName(f"link_{k}", model.instance).EvalPoseInWorld(model.context).translation()
    out = np.zeros(6)
    for j in range(1, k):
        axis, origin = model.joint_axis_W(j)
        out[j - 1] = axis @ np.cross(p_f - origin, [0.0, 0.0, -FLANGE_MASS * 9.81])
    return out


@pytest.mark.parametrize("k", [1, 3, 5])
def test_locked_arm_external_wrench_and_every_joint_torque_from_the_chain_sensor(k):
    """Joint k is the sensor's own reading about its axis (iCub eq. 6); the distal joints add links k..j-1;
    the proximal ones (the iCub's shoulder) subtract links j..k-1 and need no base: all equal the plant's
    transmitted torques to 1e-6 once the flange, which only the plant carries, is accounted."""
    arm = LockedArm(chain_sensor_link=k)
    F_E = np.array([1.0, -2.0, 0.5, 30.0, -20.0, -50.0])
    arm.apply(F_E)
    F_S, truth = arm.port("true_chain_sensor_wrench"), arm.port("true_joint_torque")
    model = ArmModel("tx90l")
    tau, F_est = FromChainSensor(model, k, Q0, F_S)
    np.testing.assert_allclose(F_est, F_E, atol=1e-6)
    np.testing.assert_allclose(tau - _flange_moments(model, k), truth, atol=1e-6)
    assert k == 1 or np.max(np.abs(tau[: k - 1] - truth[: k - 1])) > 0.05  # the flange is not negligible here


def test_locked_arm_external_wrench_and_distal_torques_from_the_chain_sensor():
    arm = LockedArm(chain_sensor_link=K)
    F_E = np.array([1.0, -2.0, 0.5, 30.0, -20.0, -50.0])
    arm.apply(F_E)
    F_S, truth = arm.port("true_chain_sensor_wrench"), arm.port("true_joint_torque")
    tau, F_est = FromChainSensor(ArmModel("tx90l"), K, Q0, F_S)
    np.testing.assert_allclose(F_est, F_E, atol=1e-6)
    np.testing.assert_allclose(tau[K:], truth[K:], atol=1e-6)
    # The base sensor (the k = 0 case) sees the same joints, up to the 50 g sensor flange's weight,
    # which its model (the plain arm) does not carry: at most m g times the reach, 0.05·9.81·1.5 N·m.
    from_base = JointTorquesFromBaseWrench(ArmModel("tx90l"), Q0, arm.port("true_base_wrench"))
    assert np.max(np.abs(from_base - truth)) < 0.05 * 9.81 * 1.5


def test_moving_arm_distal_torques_and_no_phantom_ee_wrench():
    st = _station()
    b = DiagramBuilder()
    b.AddNamedSystem("station", st.diagram)
    kp, kd = DEFAULT_GAINS["tx90l"]
    pd = b.AddSystem(JointPdController(kp, kd, [100.0, 100.0, 100.0, 80.0, 80.0, 50.0], 4e-4))
    t = np.linspace(0, 2, 50)
    Q = np.array([Q0 + 0.3 * np.sin(2 * np.pi * 0.8 * ti) for ti in t]).T
    src = b.AddSystem(TrajectorySource(PiecewisePolynomial.CubicShapePreserving(t, Q, True), output_derivative_order=1))
    b.Connect(src.get_output_port(), pd.GetInputPort("desired_state"))
    b.Connect(st.diagram.GetOutputPort("joint_state"), pd.GetInputPort("joint_state"))
    b.Connect(pd.get_output_port(), st.diagram.GetInputPort("motor_torque_command"))
    sim = Simulator(b.Build())
    st.SetInitialState(sim.get_mutable_context())
    sim.AdvanceTo(1.0)
    sc = st.diagram.GetMyContextFromRoot(sim.get_context())
    pc = st.plant.GetMyContextFromRoot(sim.get_context())
    x = st.diagram.GetOutputPort("joint_state").Eval(sc)
    vdot = st.plant.get_generalized_acceleration_output_port().Eval(pc)
    truth = st.diagram.GetOutputPort("true_joint_torque").Eval(sc)
    F_S = st.diagram.GetOutputPort("true_chain_sensor_wrench").Eval(sc)
    tau, F_est = FromChainSensor(ArmModel("tx90l"), K, x[:6], F_S, v=x[6:], vdot=vdot)
    np.testing.assert_allclose(tau[K:], truth[K:], atol=1e-5 * np.max(np.abs(truth)))
    # Joint k: its reading about its axis; the flange sits on that axis, so only its 1e-5 kg·m² spins with q̈_k.
    assert abs(tau[K - 1] - truth[K - 1]) < 1e-5 * np.max(np.abs(truth)) + FLANGE_INERTIA * abs(vdot[K - 1])
    assert np.max(np.abs(F_est)) < 1e-4 * np.max(np.abs(F_S))  # no external load, none estimated


def test_joint_torque_sensors_calibrated_against_the_ft_estimates_and_the_fallback():
    """iCub §III-B: joint torque sensors (seeded gains within ±5 %, offsets within ±1 N·m, 0.02 N·m noise) on
    the joints proximal to and at the upper-arm sensor, read at locked poses under different loads; least
    squares against the F/T-based estimates recovers the gains to 1 % and the offsets to 0.1 N·m (Fig. 7c's
    0.1 N·m). What is left is the flange's weight, which the F/T estimate misses on the proximal joints
    (<= 0.05 kg · 9.81 · 0.6 m = 0.3 N·m, varying with the pose), and the noise. §II-D: a failed sensor's
    joint falls back on the F/T estimate."""
    rng = np.random.default_rng(4)
    gain, offset = 1 + rng.uniform(-0.05, 0.05, 3), rng.uniform(-1.0, 1.0, 3)
    readings, reference, truths = [], [], []
    model = ArmModel("tx90l")
    for _ in range(12):
        q = Q0 + rng.uniform(-0.4, 0.4, 6)
        arm = LockedArm(chain_sensor_link=K, q0=q)
        arm.apply(np.r_[rng.uniform(-2, 2, 3), rng.uniform(-40, 40, 3)])
        truth = arm.port("true_joint_torque")[:K]
        tau, _ = FromChainSensor(model, K, q, arm.port("true_chain_sensor_wrench"))
        readings.append(gain * truth + offset + rng.normal(0.0, 0.02, K))
        reference.append(tau[:K])
        truths.append(truth)
    cal = CalibrateJointTorqueSensors(np.array(readings), np.array(reference))
    np.testing.assert_allclose(cal.gains, gain, rtol=0.01)
    np.testing.assert_allclose(cal.offsets, offset, atol=0.1)
    calibrated = cal.apply(readings[-1])
    # Against the plant's truth: the flange's weight the reference missed (0.3 N·m bound above) and 3σ of noise.
    np.testing.assert_allclose(calibrated, truths[-1], atol=FLANGE_MASS * 9.81 * 0.6 + 3 * 0.02)
    fused = FuseJointTorques(np.r_[calibrated[0], np.nan, calibrated[2]], [1.0, 0.0, 1.0], reference[-1])
    assert fused[1] == reference[-1][1] and fused[0] == calibrated[0]
