"""Friction: true sticking below breakaway, slip above, asymmetry, Stribeck; drive saturation."""

import numpy as np
import pytest
import scipy.linalg
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource
from scipy.optimize import brentq

from basesense.plants.drive import SaturationFlags
from basesense.plants.friction import LoadFrictionConfig
from basesense.plants.station import MakeStation, StationConfig

#: PUMA encoder count (BSC journal paper: 0.00583 deg).
ENCODER_COUNT = np.radians(0.00583)
Q0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # qz: joint 1 axis vertical, no gravity torque


def _run(tau_joint1: float, duration: float):
    """PUMA on the ideal mount, joints 2-6 under exact gravity compensation, joint 1 pushed."""
    station = MakeStation(StationConfig(arm="puma560", mount="ideal", q0=list(Q0)))
    plant = station.plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, station.arm_instance, Q0)
    tau = -plant.CalcGravityGeneralizedForces(ctx)
    tau[0] = tau_joint1
    G = np.array([plant.GetJointActuatorByName(f"joint_{i + 1}_motor").default_gear_ratio() for i in range(6)])
    builder = DiagramBuilder()
    builder.AddSystem(station.diagram)
    src = builder.AddSystem(ConstantVectorSource(tau / G))
    builder.Connect(src.get_output_port(), station.diagram.GetInputPort("motor_torque_command"))
    diagram = builder.Build()
    sim = Simulator(diagram)
    station.SetInitialState(sim.get_mutable_context())
    out = []
    for t in (1.0, duration):
        sim.AdvanceTo(t)
        st_ctx = station.diagram.GetMyContextFromRoot(sim.get_context())
        out.append(station.diagram.GetOutputPort("joint_state").Eval(st_ctx).copy())
    return out


@pytest.fixture(scope="module")
def friction():
    return LoadFrictionConfig("puma560")


@pytest.mark.parametrize("sign", [1, -1])
def test_sticks_below_breakaway(friction, sign):
    level = friction.breakaway_pos[0] if sign > 0 else friction.breakaway_neg[0]
    x1, x11 = _run(0.9 * sign * level, 11.0)
    # No creep: less than 0.01 encoder count in 10 s, after the presliding transient.
    assert abs(x11[0] - x1[0]) < 0.01 * ENCODER_COUNT
    # The elastic presliding displacement stays below half an encoder count. (SAP's
    # regularization softens the presliding spring: ~2.7e-5 rad here for 1.8e-5 nominal.)
    assert abs(x11[0]) < 0.5 * ENCODER_COUNT


@pytest.mark.parametrize("sign", [1, -1])
def test_slips_above_breakaway(friction, sign):
    level = friction.breakaway_pos[0] if sign > 0 else friction.breakaway_neg[0]
    x1, _ = _run(1.1 * sign * level, 1.0)
    assert sign * x1[0] > 100 * ENCODER_COUNT


def test_asymmetry_honoured(friction):
    sp, sn = friction.breakaway_pos[0], friction.breakaway_neg[0]
    assert sn > sp
    mid = 0.5 * (sp + sn)  # above +breakaway, below -breakaway
    up, _ = _run(mid, 1.0)
    down, _ = _run(-mid, 1.0)
    assert up[0] > 100 * ENCODER_COUNT
    assert abs(down[0]) < 1.0 * ENCODER_COUNT  # presliding only: held


def test_sliding_velocity_follows_coulomb_stribeck_viscous(friction):
    # Steady sliding under a constant torque τ: τ + τ_f(v) = 0 with the closed-form τ_f.
    tau = 1.1 * friction.breakaway_pos[0]
    _, x = _run(tau, 10.0)  # ≥ 12 time constants I/b
    v = x[6]

    v_expected = brentq(lambda w: tau + friction.sliding_torque(np.full(6, w))[0], 1e-6, 10.0)
    # SAP's regularized effort-limited constraint leaves ~1e-3 N m of the 4.55 N m level.
    assert v == pytest.approx(v_expected, rel=2e-3)
    # Without the Stribeck drop (sliding at the breakaway level) it would be much slower.
    v_no_drop = (tau - friction.breakaway_pos[0]) / friction.viscous[0]
    assert v > 1.5 * v_no_drop


def test_saturating_command_raises_flag():
    station = MakeStation(StationConfig(arm="puma560", mount="ideal"))
    d = station.diagram
    ctx = d.CreateDefaultContext()
    G = np.array([station.plant.GetJointActuatorByName(f"joint_{i + 1}_motor").default_gear_ratio() for i in range(6)])
    limit = np.array([station.plant.GetJointActuatorByName(f"joint_{i + 1}_motor").effort_limit() for i in range(6)])
    cmd = np.zeros(6)
    cmd[1] = 2.0 * limit[1] / G[1]
    d.GetInputPort("motor_torque_command").FixValue(ctx, cmd)
    flags = d.GetOutputPort("saturated").Eval(ctx)
    np.testing.assert_array_equal(flags, [0, 1, 0, 0, 0, 0])
    measured = d.GetOutputPort("measured_motor_torque").Eval(ctx)
    assert measured[1] == pytest.approx(limit[1] / G[1])
    # The Drake-primitive path the plant sees: the excess is the command beyond the limit, zero elsewhere,
    # and the plant's motor actuators apply G times the clamped command (the effort limit on joint 2).
    excess = d.GetOutputPort("saturation_excess").Eval(ctx)
    np.testing.assert_allclose(excess, [0, limit[1] / G[1], 0, 0, 0, 0], rtol=1e-12)
    np.testing.assert_array_equal(SaturationFlags(excess), flags)
    plant = station.plant
    actuation = plant.get_net_actuation_output_port(station.arm_instance).Eval(plant.GetMyContextFromRoot(ctx))
    np.testing.assert_allclose(actuation[:6][1], limit[1], rtol=1e-9)


@pytest.mark.parametrize("arm", ["tx90l", "puma560"])
def test_station_actuation_reaches_a_frictionless_joint(arm):
    """With friction off, a motor torque accelerates the arm as M v̇ = τ - B v (reflected inertia included).

    Guards a drake 1.51 behaviour: a joint carrying two actuators without PD gains receives
    no actuation at all (the station gives every friction actuator gains).
    """
    q0 = [0.0, 0.3, 0.4, 0.0, 0.5, 0.0]
    station = MakeStation(StationConfig(arm=arm, mount="ideal", q0=q0, friction_enabled=False))
    plant = station.plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, station.arm_instance, q0)
    tau = -plant.CalcGravityGeneralizedForces(ctx)
    M = plant.CalcMassMatrix(ctx)
    B = np.diag([j.default_damping() for j in station.arm_joints])
    tau[0] = 5.0
    G = np.array([plant.GetJointActuatorByName(f"joint_{i + 1}_motor").default_gear_ratio() for i in range(6)])
    builder = DiagramBuilder()
    builder.AddSystem(station.diagram)
    src = builder.AddSystem(ConstantVectorSource(tau / G))
    builder.Connect(src.get_output_port(), station.diagram.GetInputPort("motor_torque_command"))
    sim = Simulator(builder.Build())
    station.SetInitialState(sim.get_mutable_context())
    t = 0.02
    sim.AdvanceTo(t)
    v = station.diagram.GetOutputPort("joint_state").Eval(station.diagram.GetMyContextFromRoot(sim.get_context()))[6]
    # v(t) = (I - exp(-M⁻¹B t)) B⁻¹ e₁ τ₁ from rest (gravity is compensated exactly).
    A = np.linalg.solve(M, B)
    expected = ((np.eye(6) - scipy.linalg.expm(-A * t)) @ np.linalg.solve(B, np.eye(6)[:, 0] * 5.0))[0]
    assert v == pytest.approx(expected, rel=0.02)


@pytest.mark.parametrize("arm", ["tx90l", "puma560"])
def test_discrete_station_keeps_the_reflected_rotor_inertia(arm):
    """M(q) of the SAP station (two actuators per joint) equals the continuous build's, rotor G²·J_r included."""
    q0 = [0.1, 0.3, 0.4, 0.2, 0.5, 0.1]
    mats = []
    for time_step in (4e-4, 0.0):
        st = MakeStation(StationConfig(arm=arm, mount="ideal", q0=q0, time_step=time_step, friction_enabled=False))
        ctx = st.plant.CreateDefaultContext()
        st.plant.SetPositions(ctx, st.arm_instance, q0)
        mats.append(st.plant.CalcMassMatrix(ctx))
        rotor = np.array(
            [
                m.default_reflected_inertia()
                for m in (st.plant.GetJointActuatorByName(f"joint_{i + 1}_motor") for i in range(6))
            ]
        )
        assert np.all(np.diag(mats[-1]) > rotor)
    np.testing.assert_allclose(mats[0], mats[1], rtol=1e-12, atol=1e-12)
