"""Elastic joints (Lange et al. §II): the springs' statics (eqs. 2-5) and the motor-against-link mode."""

import numpy as np
import pytest
import scipy.linalg as sl
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import ExternallyAppliedSpatialForce, MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource, LogVectorOutput

from basesense.plants.arm_profile import LoadArm
from basesense.plants.elastic_joints import ElasticJointConfig
from basesense.plants.station import MakeStation, StationConfig
from basesense.plants.validation import ConfigError
from basesense.systems.joint_pd_controller import JointPdController

Q0 = np.array([0.0, 0.6, 1.6, 0.0, 0.9, 0.0])


def _station(gravity: bool = True, time_step: float = 4e-4, friction_file: str | None = None):
    cfg = StationConfig(
        arm="tx90l",
        mount="ideal",
        q0=Q0.tolist(),
        friction_enabled=False,
        elastic_joints=ElasticJointConfig(enabled=True),
        time_step=time_step,
        friction_file=friction_file,
    )

    def no_gravity(plant, instance, tcp):
        plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
        return {}

    return cfg, MakeStation(cfg, before_finalize=None if gravity else no_gravity)


def _commanded(st):
    """(simulator, root context, the constant motor-torque command's source [N·m, motor side], the station in the
    diagram) of ``st`` driven by a constant command, set to its initial state (the motors at q0, the links hanging
    in their springs)."""
    b = DiagramBuilder()
    sd = b.AddSystem(st.diagram)
    command = b.AddSystem(ConstantVectorSource(np.zeros(6)))
    b.Connect(command.get_output_port(), sd.GetInputPort("motor_torque_command"))
    sim = Simulator(b.Build())
    ctx = sim.get_mutable_context()
    st.SetInitialState(ctx)
    return sim, ctx, command, sd


def test_the_motors_start_at_q0_and_the_links_hang_in_the_springs_by_K_inverse_tau_g():
    cfg, st = _station()
    b = DiagramBuilder()
    sd = b.AddSystem(st.diagram)
    G = st.gear_ratios()
    hold = b.AddSystem(ConstantVectorSource(np.zeros(6)))
    b.Connect(hold.get_output_port(), sd.GetInputPort("motor_torque_command"))
    log = LogVectorOutput(sd.GetOutputPort("joint_state"), b, 4e-3)
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    st.SetInitialState(ctx)
    pc = st.plant.GetMyContextFromRoot(ctx)
    q_link = st.plant.GetPositions(pc, st.arm_instance)
    tau_g = st.plant.CalcGravityGeneralizedForces(pc)
    K, _ = cfg.elastic_joints.resolved("tx90l")
    motors = sd.GetOutputPort("motor_state").Eval(sd.GetMyContextFromRoot(ctx))
    np.testing.assert_allclose(motors, np.r_[Q0, np.zeros(6)], atol=1e-15)  # the encoders read q0
    np.testing.assert_allclose(q_link - Q0, tau_g / K, rtol=1e-9, atol=1e-15)  # eq. 2 with C_q = K⁻¹
    assert abs(tau_g[1]) / K[1] > 1e-4  # a visible deflection: 0.6 mrad on joint 2
    np.testing.assert_allclose(
        sd.GetOutputPort("spring_torque").Eval(sd.GetMyContextFromRoot(ctx)), -tau_g, rtol=1e-9, atol=1e-9
    )
    # The drive holds the motors with G τ_m = −τ_g: nothing moves.
    hold.get_mutable_source_value(hold.GetMyMutableContextFromRoot(ctx)).set_value(-tau_g / G)
    sim.AdvanceTo(0.5)
    assert np.abs(log.FindLog(ctx).data()[:6] - q_link[:, None]).max() < 1e-9


def test_tcp_compliance_with_the_motors_held_is_J_K_inverse_J_transpose():
    """Eqs. 4-5: a PI loop on the motor-side encoders holds the motors; a TCP force moves the TCP by
    J K⁻¹ Jᵀ f (gravity off, so the gravity stiffness does not enter). The integral at Ki/Kp = 3 1/s settles the
    encoders to 1 µrad in 3 s; at 10 1/s the zero-gravity arm rings near 0.5 Hz for seconds (it did so at plant
    steps of 0.1 and 0.05 ms alike: the loop's own, once the motor's step no longer drags the joints to ground)."""
    cfg, st = _station(gravity=False)
    K, _ = cfg.elastic_joints.resolved("tx90l")
    f_W = np.array([20.0, -10.0, 50.0])
    b = DiagramBuilder()
    sd = b.AddSystem(st.diagram)
    # Motor-side damping stays below ~B/(2h) (the rotor alone is what the first ticks see).
    pd = b.AddSystem(
        JointPdController(
            [1.2e5, 1.2e5, 6e4, 6e3, 6e3, 1.6e3],
            [250, 250, 180, 40, 40, 15],
            st.gear_ratios(),
            4e-4,
            ki=[3.6e5, 3.6e5, 1.8e5, 1.8e4, 1.8e4, 4.8e3],
        )
    )
    ref = b.AddSystem(ConstantVectorSource(np.r_[Q0, np.zeros(6)]))
    b.Connect(ref.get_output_port(), pd.GetInputPort("desired_state"))
    b.Connect(sd.GetOutputPort("motor_state"), pd.GetInputPort("joint_state"))
    b.Connect(pd.get_output_port(), sd.GetInputPort("motor_torque_command"))
    F = ExternallyAppliedSpatialForce()
    F.body_index, F.p_BoBq_B = st.tcp_frame.body().index(), st.tcp_frame.GetFixedPoseInBodyFrame().translation()
    F.F_Bq_W = SpatialForce(np.zeros(3), f_W)
    push = b.AddSystem(ConstantValueSource(AbstractValue.Make([F])))
    b.Connect(push.get_output_port(), sd.GetInputPort("applied_spatial_force"))
    sim = Simulator(b.Build())
    ctx = sim.get_mutable_context()
    st.SetInitialState(ctx)
    sim.AdvanceTo(3.0)
    motors = sd.GetOutputPort("motor_state").Eval(sd.GetMyContextFromRoot(ctx))
    assert np.abs(motors[:6] - Q0).max() < 1e-6  # the encoders back at their reference
    pc = st.plant.GetMyContextFromRoot(ctx)
    ctx0 = st.plant.CreateDefaultContext()
    st.plant.SetPositions(ctx0, st.arm_instance, Q0)
    W = st.plant.world_frame()
    J = st.plant.CalcJacobianTranslationalVelocity(ctx0, JacobianWrtVariable.kQDot, st.tcp_frame, np.zeros(3), W, W)
    predicted = J @ np.diag(1 / K) @ J.T @ f_W
    moved = st.tcp_frame.CalcPoseInWorld(pc).translation() - st.tcp_frame.CalcPoseInWorld(ctx0).translation()
    assert np.linalg.norm(predicted) > 2e-4  # 0.3 mm
    np.testing.assert_allclose(moved, predicted, rtol=0, atol=2e-3 * np.linalg.norm(predicted))


def test_free_motor_mode_matches_the_two_mass_eigenvalue():
    """With the motors free (no torque, no gravity), a modal initial twist rings at the lowest nonzero
    frequency of diag(B, M(q)) against [[K, −K], [−K, K]], M from a separate rigid plant of the URDF. At a
    0.1 ms step, to 1 %: the step is implicit Euler on this mode, which rings at atan(ω h) / h, 0.3 % low at
    ω h = 0.1 (5 % at the default 0.4 ms; the crossings' count over 0.06 s resolves 0.2 %)."""
    h = 1e-4
    cfg, st = _station(gravity=False, time_step=h)
    rigid = MultibodyPlant(0.0)
    Parser(rigid).AddModelsFromString(LoadArm("tx90l").urdf_text, "urdf")
    rigid.WeldFrames(rigid.world_frame(), rigid.GetFrameByName("base_link"))
    rigid.Finalize()
    rc = rigid.CreateDefaultContext()
    rigid.SetPositions(rc, Q0)
    reflected = [rigid.get_joint_actuator(i).default_reflected_inertia() for i in rigid.GetJointActuatorIndices()]
    M = rigid.CalcMassMatrix(rc) - np.diag(reflected)  # the rotors move to the motor side
    K, _ = cfg.elastic_joints.resolved("tx90l")
    B = st.elastic_motors.rotor_inertia()
    np.testing.assert_allclose(B, reflected)
    Kf = np.block([[np.diag(K), -np.diag(K)], [-np.diag(K), np.diag(K)]])
    w2, V = sl.eigh(Kf, sl.block_diag(np.diag(B), M))
    k = int(np.argmax(w2 > 1.0))  # the six rigid modes first
    mode = V[:, k] / np.abs(V[:, k]).max() * 2e-4
    b = DiagramBuilder()
    sd = b.AddSystem(st.diagram)
    off = b.AddSystem(ConstantVectorSource(np.zeros(6)))
    b.Connect(off.get_output_port(), sd.GetInputPort("motor_torque_command"))
    spring = LogVectorOutput(sd.GetOutputPort("spring_torque"), b, h)
    sim = Simulator(b.Build())
    ctx = sim.get_mutable_context()
    st.SetInitialState(ctx, q0=Q0 + mode[6:])
    st.elastic_motors.GetMyMutableContextFromRoot(ctx).SetDiscreteState(np.r_[Q0 + mode[:6], np.zeros(6)])
    sim.AdvanceTo(0.06)
    lg = spring.FindLog(ctx)
    signal = lg.data().T @ (mode[:6] - mode[6:])
    crossings = lg.sample_times()[np.nonzero(np.diff(np.sign(signal)) != 0)[0]]
    f_sim = 1.0 / (2 * np.mean(np.diff(crossings)))
    f_expected = np.sqrt(w2[k]) / (2 * np.pi)
    assert 100 < f_expected < 300  # the rotor against its link, ~160 Hz
    assert f_sim == pytest.approx(f_expected, rel=0.01)


def test_a_joint_coasting_as_a_whole_keeps_its_speed(tmp_path):
    """No gravity, no friction (viscous too), no torque: joint 1 turning as a whole (motor and link at 0.1 rad/s,
    the spring at rest) coasts on. Its angular momentum about the vertical axis, B θ̇₁ + the arm's (from the plant),
    holds for 0.2 s to 1e-3 (room for the other joints' centrifugal coupling, which the motors' joint-space model
    leaves out of the balance), its speed to 1 %. A motor step that holds the link where it was at the step's start
    drags the joint to ground with K h (120 N·m·s/rad here) and loses most of the momentum in that time."""
    no_friction = tmp_path / "none.yaml"
    no_friction.write_text("viscous: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n")
    cfg, st = _station(gravity=False, friction_file=str(no_friction))
    sim, ctx, _, _ = _commanded(st)
    pc = st.plant.GetMyMutableContextFromRoot(ctx)
    v = np.zeros(6)
    v[0] = 0.1  # [rad/s]
    st.plant.SetVelocities(pc, st.arm_instance, v)
    motors = st.elastic_motors.GetMyMutableContextFromRoot(ctx)
    motors.SetDiscreteState(np.r_[motors.get_discrete_state_vector().CopyToVector()[:6], v])
    B1 = st.elastic_motors.rotor_inertia()[0]

    def momentum() -> float:
        p_W = st.plant.CalcSpatialMomentumInWorldAboutPoint(pc, [st.arm_instance], np.zeros(3))
        return B1 * motors.get_discrete_state_vector().CopyToVector()[6] + p_W.rotational()[2]

    start = momentum()
    sim.AdvanceTo(0.2)
    assert momentum() == pytest.approx(start, rel=1e-3)
    assert st.plant.GetVelocities(pc, st.arm_instance)[0] == pytest.approx(0.1, rel=1e-2)


def test_with_friction_on_held_motors_keep_the_links_stuck_and_a_torque_past_breakaway_slides_them():
    """The friction actuators' stick-slip on elastic joints: with the motors held (G τ_m = −τ_g) each loaded link,
    its spring carrying gravity (joint 2: over 20x its 4.1 N·m breakaway), stays where the springs hold it (within
    the presliding displacement, 2e-5 rad, over 0.5 s) with its stick anchor unmoved; joint 1 (no gravity load)
    then given 3x its breakaway through its motor slides (more than 1 mrad in 0.3 s). The friction's own effort is
    the joint's net actuation less the spring's torque: Drake reports the joint's total in both actuators' slots,
    which read as the friction's makes every loaded joint slide (joint 2 then drifts 32 mrad in the 0.5 s)."""
    cfg, _ = _station()
    cfg.friction_enabled = True
    st = MakeStation(cfg)
    G = st.gear_ratios()
    sim, ctx, hold, sd = _commanded(st)
    pc = st.plant.GetMyContextFromRoot(ctx)
    q_link = st.plant.GetPositions(pc, st.arm_instance)
    tau_g = st.plant.CalcGravityGeneralizedForces(pc)
    hold.get_mutable_source_value(hold.GetMyMutableContextFromRoot(ctx)).set_value(-tau_g / G)
    anchor = sd.GetSubsystemByName("friction_anchor")
    sim.Initialize()
    anchors = anchor.GetMyContextFromRoot(ctx).get_discrete_state_vector().CopyToVector()[:6]
    assert np.abs(tau_g[1]) > 20 * st.friction.breakaway_pos[1]
    sim.AdvanceTo(0.5)
    # Within the presliding displacement (the stick's elastic range): the asymmetry bias alone moves a link 1 µrad.
    moved = st.plant.GetPositions(pc, st.arm_instance) - q_link
    np.testing.assert_allclose(moved, 0.0, rtol=0, atol=st.friction.presliding_displacement)
    anchors_now = anchor.GetMyContextFromRoot(ctx).get_discrete_state_vector().CopyToVector()[:6]
    np.testing.assert_array_equal(anchors_now, anchors)
    push = -tau_g / G
    push[0] += 3 * st.friction.breakaway_pos[0] / G[0]
    hold.get_mutable_source_value(hold.GetMyMutableContextFromRoot(ctx)).set_value(push)
    sim.AdvanceTo(0.8)
    assert st.plant.GetPositions(pc, st.arm_instance)[0] - q_link[0] > 1e-3


def test_elastic_joints_need_the_drive_and_a_discrete_plant():
    with pytest.raises(ConfigError, match="elastic_joints.enabled"):
        StationConfig(actuation="builtin_pd", elastic_joints=ElasticJointConfig(enabled=True)).validate()
    with pytest.raises(ConfigError, match="elastic_joints.stiffness"):
        StationConfig(elastic_joints=ElasticJointConfig(enabled=True, stiffness=[1e5] * 5)).validate()
