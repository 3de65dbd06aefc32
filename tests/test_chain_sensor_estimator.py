"""In-chain F/T sensor (iCub): distal joint torques and one EE wrench, against the plant's truth."""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from basesense.diagrams.scenarios.static import DEFAULT_GAINS
from basesense.plants.station import MakeStation, StationConfig
from basesense.systems.arm_model import ArmModel
from basesense.systems.base_sensor_joint_torques import JointTorquesFromBaseWrench
from basesense.systems.chain_sensor_estimator import FromChainSensor
from basesense.systems.joint_pd_controller import JointPdController
from tests.locked_arm import LockedArm

Q0 = np.array([0.3, 0.5, 0.4, 0.2, 0.6, 0.1])
K = 3


def _station():
    return MakeStation(StationConfig(arm="tx90l", mount="ideal", friction_enabled=False, q0=list(Q0),
                                     chain_sensor_link=K))  # fmt: skip


def test_locked_arm_external_wrench_and_distal_torques_from_the_chain_sensor():
    arm = LockedArm(chain_sensor_link=K)
    F_E = np.array([1.0, -2.0, 0.5, 30.0, -20.0, -50.0])
    arm.apply(F_E)
    F_S, truth = arm.port("true_chain_sensor_wrench"), arm.port("true_joint_torque")
    tau, F_est = FromChainSensor(ArmModel("tx90l"), K, Q0, F_S)
    np.testing.assert_allclose(F_est, F_E, atol=1e-6)
    np.testing.assert_allclose(tau[K:], truth[K:], atol=1e-6)
    assert np.all(np.isnan(tau[:K]))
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
    tau, F_est = FromChainSensor(ArmModel("tx90l"), K, x[:6], F_S, x[6:], vdot)
    np.testing.assert_allclose(tau[K:], truth[K:], atol=1e-5 * np.max(np.abs(truth)))
    assert np.max(np.abs(F_est)) < 1e-4 * np.max(np.abs(F_S))  # no external load, none estimated
