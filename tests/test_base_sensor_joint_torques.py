"""Joint torques from the base wrench (BSC): against the plant's transmitted torques, at rest and moving."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from basesense.diagrams.scenarios.static import DEFAULT_GAINS
from basesense.plants.station import MakeStation, StationConfig
from basesense.systems.arm_model import ArmModel
from basesense.systems.base_sensor_joint_torques import (
    AxisProjection,
    BaseSensorJointTorqueEstimator,
    JointTorquesFromBaseWrench,
)
from basesense.systems.ee_wrench_solver import ShiftMatrix
from basesense.systems.joint_pd_controller import JointPdController

Q0 = np.array([0.3, 0.5, 0.4, 0.2, 0.6, 0.1])
G = np.array([100.0, 100.0, 100.0, 80.0, 80.0, 50.0])


def _run(friction: bool, amplitude: float, t_end: float = 1.0):
    """TX90L on the ideal sensor under PD, tracking q0 + amplitude·sin(2π·0.8 t) on every joint."""
    st = MakeStation(StationConfig(arm="tx90l", mount="ideal", friction_enabled=friction, q0=list(Q0)))
    b = DiagramBuilder()
    b.AddNamedSystem("station", st.diagram)
    kp, kd = DEFAULT_GAINS["tx90l"]
    pd = b.AddSystem(JointPdController(kp, kd, G, 4e-4))
    t = np.linspace(0, 2, 50)
    Q = np.array([Q0 + amplitude * np.sin(2 * np.pi * 0.8 * ti) for ti in t]).T
    src = b.AddSystem(TrajectorySource(PiecewisePolynomial.CubicShapePreserving(t, Q, True), output_derivative_order=1))
    b.Connect(src.get_output_port(), pd.GetInputPort("desired_state"))
    b.Connect(st.diagram.GetOutputPort("joint_state"), pd.GetInputPort("joint_state"))
    b.Connect(pd.get_output_port(), st.diagram.GetInputPort("motor_torque_command"))
    sim = Simulator(b.Build())
    st.SetInitialState(sim.get_mutable_context())
    sim.AdvanceTo(t_end)
    sc = st.diagram.GetMyContextFromRoot(sim.get_context())
    pc = st.plant.GetMyContextFromRoot(sim.get_context())
    out = {
        name: st.diagram.GetOutputPort(name).Eval(sc).copy()
        for name in ("true_base_wrench", "joint_state", "true_joint_torque", "measured_motor_torque")
    }
    out["vdot"] = st.plant.get_generalized_acceleration_output_port().Eval(pc).copy()
    return out


def test_at_rest_the_estimate_is_the_transmitted_torque_and_friction_does_not_enter():
    r = _run(friction=True, amplitude=0.0)
    x = r["joint_state"]
    assert np.max(np.abs(x[6:])) < 1e-6  # stuck
    est = JointTorquesFromBaseWrench(ArmModel("tx90l"), x[:6], r["true_base_wrench"])
    np.testing.assert_allclose(est, r["true_joint_torque"], atol=1e-6 * np.max(np.abs(r["true_joint_torque"])))
    # The motor torque holds the same pose against friction: it differs from what the joint transmits.
    assert np.max(np.abs(G * r["measured_motor_torque"] - r["true_joint_torque"])) > 0.3


def test_moving_arm_needs_the_dynamic_terms_of_eq_21():
    r = _run(friction=False, amplitude=0.3)
    x, model = r["joint_state"], ArmModel("tx90l")
    assert np.max(np.abs(x[6:])) > 0.3
    truth = r["true_joint_torque"]
    dyn = JointTorquesFromBaseWrench(model, x[:6], r["true_base_wrench"], v=x[6:], vdot=r["vdot"])
    static = JointTorquesFromBaseWrench(model, x[:6], r["true_base_wrench"], dynamic=False)
    np.testing.assert_allclose(dyn, truth, atol=1e-5 * np.max(np.abs(truth)))
    assert np.max(np.abs(static - truth)) > 5.0  # N·m: gravity alone misses the proximal links' inertia


def test_simplified_bsc_projection_equals_minus_jacobian_transpose():
    """Eq. (23): an EE wrench F at rest changes the base wrench by T F and the joint torques by -Jᵀ F."""
    model = ArmModel("tx90l")
    model.set_q(Q0)
    A = AxisProjection(model, Q0)
    J = model.jacobian()
    F = np.array([1.0, -2.0, 0.5, 30.0, -20.0, -50.0])
    np.testing.assert_allclose(A @ ShiftMatrix(model.p_BoEo()) @ F, -J.T @ F, atol=1e-9)
    est = BaseSensorJointTorqueEstimator(
        model, "static_offset", static_q=Q0, static_base_wrench=np.zeros(6), static_torques=np.zeros(6)
    )
    ctx = est.CreateDefaultContext()
    est.GetInputPort("base_wrench").FixValue(ctx, ShiftMatrix(model.p_BoEo()) @ F)
    est.GetInputPort("joint_state").FixValue(ctx, np.concatenate([Q0, np.zeros(6)]))
    np.testing.assert_allclose(est.GetOutputPort("joint_torque_estimate").Eval(ctx), -J.T @ F, atol=1e-9)
    with pytest.raises(ValueError, match="static_offset needs"):
        BaseSensorJointTorqueEstimator(model, "static_offset")


@pytest.mark.parametrize("pose_correction", [False, True])
def test_simplified_bsc_projects_on_the_axes_of_the_current_pose(pose_correction):
    """Eq. 23 is written with A(q): at a pose q away from the rest reading's q_s, an EE wrench read through
    the base changes the joint torques by -J(q)ᵀ F (Drake's Jacobian, an independent computation), not by
    the projection on the rest pose's axes. Here joint 1 has turned 0.3 rad and joint 2 0.2 rad since the
    rest reading (a frozen A(q_s) errs by 22 N·m on joints 4 and 6 and 1-2 N·m on joints 2-3 for this wrench)."""
    model = ArmModel("tx90l")
    q_s, q = Q0, Q0 + np.array([0.3, 0.2, 0.0, 0.0, 0.0, 0.0])
    F_rest, tau_rest = model.inverse_dynamics(q_s)  # the rest reading: the base wrench and torques at q_s
    F_q, tau_q = model.inverse_dynamics(q)  # the arm's own base wrench and torques at q
    model.set_q(q)
    p_E, J = model.p_BoEo(), model.jacobian()  # at q
    F = np.array([1.0, -2.0, 0.5, 30.0, -20.0, -50.0])  # on the EE, at Eo, in B
    est = BaseSensorJointTorqueEstimator(
        model,
        "static_offset",
        static_q=q_s,
        static_base_wrench=F_rest,
        static_torques=tau_rest,
        pose_correction=pose_correction,
    )
    ctx = est.CreateDefaultContext()
    est.GetInputPort("base_wrench").FixValue(ctx, F_q + ShiftMatrix(p_E) @ F)
    est.GetInputPort("joint_state").FixValue(ctx, np.concatenate([q, np.zeros(6)]))
    change = est.GetOutputPort("joint_torque_estimate").Eval(ctx) - tau_rest
    A_s, A_q = AxisProjection(model, q_s), AxisProjection(model, q)
    if pose_correction:  # the model accounts for the pose change exactly (the model is the plant here)
        np.testing.assert_allclose(change, tau_q - tau_rest - J.T @ F, atol=1e-8)
    else:  # eq. 23 as published: the arm's own base wrench change is read as if external
        expected = A_q @ (F_q - F_rest) - J.T @ F
        np.testing.assert_allclose(change, expected, atol=1e-8)
    assert np.max(np.abs((A_s - A_q) @ ShiftMatrix(p_E) @ F)) > 5.0


@pytest.mark.parametrize("mode", ["dynamic", "quasi_static"])
def test_estimator_system_fast_form_equals_newton_euler(mode):
    """The system's inverse-dynamics form and the Newton-Euler sums give the same torques (any model errors)."""
    model = ArmModel("tx90l", mass_error=0.03, com_error=0.005, seed=3)
    x = np.concatenate([Q0, np.array([0.4, -0.2, 0.3, 0.1, -0.5, 0.2])])
    a = np.array([0.5, -1.0, 2.0, 0.3, -0.7, 1.1])
    F = np.array([10.0, -150.0, 3.0, 20.0, -5.0, -1150.0])
    est = BaseSensorJointTorqueEstimator(model, mode)
    ctx = est.CreateDefaultContext()
    est.GetInputPort("base_wrench").FixValue(ctx, F)
    est.GetInputPort("joint_state").FixValue(ctx, x)
    est.GetInputPort("joint_acceleration").FixValue(ctx, a)
    dynamic = mode == "dynamic"
    reference = JointTorquesFromBaseWrench(
        model, x[:6], F, v=x[6:] if dynamic else None, vdot=a if dynamic else None, dynamic=dynamic
    )
    np.testing.assert_allclose(est.GetOutputPort("joint_torque_estimate").Eval(ctx), reference, atol=1e-9)
