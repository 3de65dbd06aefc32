"""The industrial servo (plants/servo.py): static TCP stiffness of the gears and the base, step response of the
cascade, saturation reported, bad configs refused."""

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from basesense.plants.applied_wrench import AddStepWrenchOnTcp
from basesense.plants.elastic_joints import ElasticJointConfig
from basesense.plants.servo import IndustrialServoConfig, ServoPositionLoop
from basesense.plants.station import MakeStation, StationConfig
from basesense.plants.validation import ConfigError

#: The insertion's kind of pose: elbow up, tool pointing down.
Q0 = np.array([0.0, 0.6, 1.6, 0.0, 0.9, 0.0])
H = 4e-4


def _servo_hold(mount: str, q_d, F_W=None, t_on: float = 0.3):
    """The TX90L on ``mount`` under the servo holding q_d (gravity feedforward at Q0), friction off (it would
    add its presliding stiffness to the gears'), an optional step wrench [τ; f] on the TCP."""
    cfg = StationConfig(
        arm="tx90l",
        mount=mount,
        q0=Q0.tolist(),
        friction_enabled=False,
        actuation="servo",
        elastic_joints=ElasticJointConfig(enabled=True),
    )
    st = MakeStation(cfg)
    b = DiagramBuilder()
    sd = b.AddNamedSystem("station", st.diagram)
    loop = b.AddNamedSystem("servo", ServoPositionLoop(cfg.servo, cfg.time_step))
    ref = b.AddNamedSystem("reference", ConstantVectorSource(np.r_[q_d, np.zeros(6)]))
    b.Connect(ref.get_output_port(), loop.GetInputPort("desired_state"))
    b.Connect(sd.GetOutputPort("motor_state"), loop.GetInputPort("motor_state"))
    b.Connect(loop.GetOutputPort("speed_reference"), sd.GetInputPort("speed_reference"))
    pc = st.plant.CreateDefaultContext()
    st.plant.SetPositions(pc, st.arm_instance, Q0)
    ff = b.AddNamedSystem("gravity", ConstantVectorSource(-st.plant.CalcGravityGeneralizedForces(pc)[-6:]))
    b.Connect(ff.get_output_port(), sd.GetInputPort("torque_feedforward"))
    if F_W is not None:
        AddStepWrenchOnTcp(b, sd, st, F_W=F_W, t_on=t_on)
    logs = {
        name: LogVectorOutput(sd.GetOutputPort(name), b, H)
        for name in ("motor_state", "saturation_excess", "measured_motor_torque")
    }
    sim = Simulator(b.Build())
    st.SetInitialState(sim.get_mutable_context(), mount_at_rest=True)
    return cfg, st, sim, logs


@pytest.mark.parametrize("mount", ["load_cells", "ideal"])
def test_the_servo_shows_the_gears_and_the_base_stiffness_at_the_tcp(mount):
    """Integral action holds the motor angles, so a TCP force moves the TCP by (J K⁻¹ Jᵀ) f with K the joint
    springs and the mount's six diagonal stiffnesses at its elastic centre (the mount joints' coordinates).
    20 N lateral keeps every drive inside its limits (joint 5's 29 N·m saturates near 100 N here)."""
    F = np.array([0.0, 0.0, 0.0, 20.0, 10.0, 5.0])
    cfg, st, sim, logs = _servo_hold(mount, Q0, F)
    sim.AdvanceTo(0.3)
    pc = st.plant.GetMyContextFromRoot(sim.get_context())
    p0 = st.tcp_frame.CalcPoseInWorld(pc).translation().copy()
    J = st.plant.CalcJacobianTranslationalVelocity(
        pc, JacobianWrtVariable.kV, st.tcp_frame, [0, 0, 0], st.plant.world_frame(), st.plant.world_frame()
    )
    k = st.elastic_motors.stiffness()
    if mount != "ideal":
        k = np.r_[cfg.mount_config().stiffness().diagonal(), k]
    dp_model = J @ np.diag(1.0 / k) @ J.T @ F[3:]
    sim.AdvanceTo(2.0)  # the integral settles in ~0.3 s; the load cells' slow base mode rings ~1 s longer
    dp = st.tcp_frame.CalcPoseInWorld(pc).translation() - p0
    # 2 %: gravity's geometric stiffness (m g l ~ 1e3 N·m/rad against 1e4-1e6) and the mount's joints taken
    # at small angles; measured 0.1 %.
    np.testing.assert_allclose(dp, dp_model, rtol=0.02, atol=0.02 * np.linalg.norm(dp_model))
    assert np.linalg.norm(dp) > 50e-6  # a real deflection: ~6 µm/N along x at this pose
    motors = logs["motor_state"].FindLog(sim.get_context()).data()
    assert np.abs(motors[:6, -1] - Q0).max() < 1e-2 * np.abs(dp).max()  # the encoders did not move (rad vs m)
    assert not np.any(logs["saturation_excess"].FindLog(sim.get_context()).data())


def _two_mass_step(T, kp, ki, Kv, B, M, K, D, step, n_ticks, n_sub=400):
    """Independent computation: one joint as motor B on a gear spring (K, D) to a link M, the speed loop on the
    motor and the position PI at T with one tick of delay, integrated by explicit Euler at T / n_sub."""
    th = w = q = v = z = v_ref = 0.0
    dt, out = T / n_sub, []
    for _ in range(n_ticks):
        out.append(th)
        e = step - th
        z_new = z + T * e
        v_ref_new = kp * e + ki * z_new
        for _ in range(n_sub):
            tau_s = K * (th - q) + D * (w - v)
            w += dt * (Kv * (v_ref - w) - tau_s) / B
            v += dt * tau_s / M
            th += dt * w
            q += dt * v
        z, v_ref = z_new, v_ref_new
    return np.array(out)


def test_the_servo_step_response_is_the_cascade_it_states():
    """A 0.1 mrad step on joint 1 (vertical axis: no gravity change) against the two-mass cascade computed
    independently with the servo's stated gains (K_v from the stated speed bandwidth and the axis inertia)."""
    step = 1e-4
    cfg, st, sim, logs = _servo_hold("ideal", Q0 + np.r_[step, 0, 0, 0, 0, 0])
    sim.AdvanceTo(0.3)
    log = logs["motor_state"].FindLog(sim.get_context())
    theta = log.data()[0] - Q0[0]
    s = cfg.servo
    Kv = st.elastic_motors.speed_gain()[0]
    J = Kv / (2 * np.pi * s.speed_bandwidth_hz)  # B + M_11 at Q0
    B, K = st.elastic_motors.rotor_inertia()[0], st.elastic_motors.stiffness()[0]
    D = cfg.elastic_joints.resolved("tx90l")[1][0]
    ref = _two_mass_step(H, s.position_gain, s.position_integral_gain, Kv, B, J - B, K, D, step, theta.size)
    # 6 % max, 3 % RMS of the step: the plant's implicit step damps the link's 23 Hz gear mode numerically
    # (ω h / 2 ≈ 3 % damping ratio against ~0.5 % physical), so its ringing on the overshoot is smaller; the
    # other joints, held by their own servos, couple through the mass matrix. Measured 4.7 % and 1.5 %.
    assert np.abs(theta - ref).max() < 0.06 * step
    assert np.sqrt(np.mean((theta - ref) ** 2)) < 0.03 * step
    # The stated position bandwidth: 10 Hz, so the step is 40 % done after 10 ms, and settled by 0.3 s.
    k10 = int(round(0.01 / H))
    assert 0.35 < theta[k10] / step < 0.45 and abs(theta[-1] / step - 1) < 0.005


def test_a_drive_at_its_effort_limit_is_reported_and_applies_the_limit():
    """100 N at the TCP needs more than joint 5's 29 N·m at this pose: the drive clamps and says so."""
    cfg, st, sim, logs = _servo_hold("ideal", Q0, np.array([0.0, 0.0, 0.0, 100.0, 0.0, 0.0]))
    sim.AdvanceTo(0.5)
    ctx = sim.get_context()
    excess = logs["saturation_excess"].FindLog(ctx).data()
    applied = logs["measured_motor_torque"].FindLog(ctx).data() * st.gear_ratios()[:, None]
    clamped = np.abs(excess[4]) > 0
    assert clamped.any() and not np.abs(excess[[0, 1, 2, 3, 5]]).any()
    np.testing.assert_allclose(np.abs(applied[4, clamped]), st.effort_limits()[4], rtol=1e-12)


def test_bad_servo_configs_are_refused_with_the_field_named():
    with pytest.raises(ConfigError, match="elastic joints"):
        StationConfig(actuation="servo").validate()
    with pytest.raises(ConfigError, match="servo.position_gain"):
        StationConfig(
            actuation="servo",
            elastic_joints=ElasticJointConfig(enabled=True),
            servo=IndustrialServoConfig(position_gain=float("nan")),
        ).validate()
    with pytest.raises(ConfigError, match="motor_torque_noise"):
        cfg = StationConfig(actuation="servo", elastic_joints=ElasticJointConfig(enabled=True))
        cfg.drive.motor_torque_noise = 0.01
        cfg.validate()
