"""The Titan II model and its valve-controlled actuators against closed forms: the valve's pressure build-up, the
held valve's oil spring and the structural mode it sets."""

from dataclasses import replace

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from basesense.plants.arm_specs import TITAN2_EFFORT, TITAN2_PAYLOAD_N, arm_spec
from basesense.plants.chain_kinematics import link_poses
from basesense.plants.hydraulic_actuator import (
    TITAN2_FITTED_VALVE,
    TITAN2_REFERENCE_INERTIA,
    TITAN2_REFERENCE_POSE,
    AddHydraulicActuators,
    HydraulicActuators,
    OilDampingRatio,
    Titan2Hydraulics,
)
from basesense.plants.models.generate_urdfs import gravity_torques
from basesense.plants.station import MakeStation, StationConfig
from basesense.plants.validation import ConfigError
from basesense.systems.arm_model import ArmModel


def test_the_titan2_model_has_the_published_weight_and_reach():
    """77 kg and a 1.9 m reach from the azimuth axis, the wrist stretched out (BSC paper §4)."""
    spec = arm_spec("titan2")
    assert spec.total_mass() == pytest.approx(77.0, abs=1e-12)
    X = link_poses(spec, np.radians([0.0, 0.0, 0.0, 0.0, -90.0, 0.0]), np.eye(4))
    assert np.hypot(*X["tcp"][:2, 3]) == pytest.approx(1.9, abs=1e-9)
    assert all(j.gear_ratio == 1.0 and j.rotor_inertia == 0.0 for j in spec.joints)  # ungeared, no motor


def test_the_titan2_effort_limits_follow_their_rule():
    """1.5 x the largest static torque with the 210 N payload over the stated grid, rounded up to 10 N·m."""
    spec, worst = arm_spec("titan2"), np.zeros(6)
    for q2 in np.radians(np.arange(-90, 91, 10)):
        for q3 in np.radians(np.arange(-135, 136, 15)):
            for q4 in np.radians(np.arange(-90, 91, 30)):
                for q5 in np.radians([-90, 0, 90]):
                    q = np.array([0.0, q2, q3, q4, q5, 0.0])
                    worst = np.maximum(worst, np.abs(gravity_torques(spec, q, TITAN2_PAYLOAD_N / 9.81)))
    np.testing.assert_array_equal(np.ceil(1.5 * worst[1:5] / 10) * 10, TITAN2_EFFORT[1:5])


def test_the_reference_inertias_are_the_models():
    model = ArmModel("titan2")  # its URDF, welded at the base
    plant, ctx = model.plant, model.context
    plant.SetPositions(ctx, TITAN2_REFERENCE_POSE)
    np.testing.assert_allclose(np.diag(plant.CalcMassMatrix(ctx)), TITAN2_REFERENCE_INERTIA, rtol=2e-3)  # 4 digits


def test_an_opened_valve_on_a_still_joint_builds_pressure_to_the_leak_balance():
    """q̇ = 0, u held: Ṗ = (4β/V)(K_q u - C P), so P = (K_q u / C)(1 - e^{-t/T}), T = V / (4β C). The implicit
    step differs from it by at most h/(2T) of the final value (first order in h/T). The valve linear, its spool
    without lag (the closed form's)."""
    cfg = Titan2Hydraulics(flow_law="linear", spool_bandwidth=None)
    h = 4e-4
    act = HydraulicActuators(cfg, h)
    ctx = act.CreateDefaultContext()
    u = np.full(6, 0.01)
    act.GetInputPort("valve_command").FixValue(ctx, u)
    act.GetInputPort("joint_state").FixValue(ctx, np.zeros(12))
    sim = Simulator(act, ctx)
    V, D, C, Kq = (np.asarray(getattr(cfg, n)) for n in ("volume", "displacement", "leakage", "valve_gain"))
    T = V / (4 * cfg.bulk_modulus * C)
    P_final = Kq * u / C
    assert np.all(P_final < cfg.supply_pressure)  # below the relief: the balance is reached
    for t in (0.5 * T.min(), 2.0 * T.min()):
        sim.AdvanceTo(round(t / h) * h)
        P = act.GetOutputPort("load_pressure").Eval(sim.get_context())
        exact = P_final * (1 - np.exp(-sim.get_context().get_time() / T))
        assert np.all(np.abs(P - exact) <= h / (2 * T) * P_final + 1e-9 * P_final)
        np.testing.assert_allclose(act.GetOutputPort("joint_torque").Eval(sim.get_context()), D * P)


def test_a_command_beyond_full_opening_is_clamped_and_flagged():
    act = HydraulicActuators(Titan2Hydraulics(), 4e-4)
    ctx = act.CreateDefaultContext()
    act.GetInputPort("valve_command").FixValue(ctx, [1.5, -2.0, 0.5, 0.0, 0.0, 1.0])
    act.GetInputPort("joint_state").FixValue(ctx, np.zeros(12))
    sim = Simulator(act, ctx)
    sim.AdvanceTo(4e-4)
    np.testing.assert_array_equal(act.GetOutputPort("valve_saturated").Eval(sim.get_context()), [1, 1, 0, 0, 0, 0])


def test_the_held_valve_is_the_oil_spring_and_sets_the_structural_mode():
    """Joint 3 alone (the others locked) at the reference pose, its valve at the offset that balances the leak
    under the gravity load, kicked: it rings at ω_h √(1 - ζ²), ω_h = √(2βD / M_33) with the oil spring
    4βD²/V = 2βD, and decays with the leakage's damping ratio (``OilDampingRatio``, 0.01) and the seals' viscous
    friction's. The valve linear (its hold opening the closed form's). Tolerances: 1 % on the frequency (gravity's
    own stiffness, 0.25 % of the oil's, and the step's (ω h)² / 24), 0.025 on ζ (the log decrement over one period
    of a sampled signal)."""
    cfg = Titan2Hydraulics(flow_law="linear")
    st = MakeStation(StationConfig(arm="titan2", mount="ideal", friction_enabled=False, q0=TITAN2_REFERENCE_POSE))
    q0 = np.asarray(TITAN2_REFERENCE_POSE)
    ctx0 = st.plant.CreateDefaultContext()
    st.plant.SetPositions(ctx0, q0)
    tau_g = -st.plant.CalcGravityGeneralizedForces(ctx0)
    D, C, Kq = (np.asarray(getattr(cfg, n)) for n in ("displacement", "leakage", "valve_gain"))
    P0 = tau_g / D
    b = DiagramBuilder()
    sd = b.AddNamedSystem("station", st.diagram)
    act = b.AddNamedSystem("hydraulics", HydraulicActuators(cfg, st.config.time_step, initial_pressure=P0))
    b.Connect(sd.GetOutputPort("joint_state"), act.GetInputPort("joint_state"))
    b.Connect(act.GetOutputPort("joint_torque"), sd.GetInputPort("motor_torque_command"))
    hold = b.AddSystem(ConstantVectorSource(C * P0 / Kq))  # the flow that balances the leak under the load
    b.Connect(hold.get_output_port(), act.GetInputPort("valve_command"))
    log = LogVectorOutput(sd.GetOutputPort("joint_state"), b, publish_period=st.config.time_step)
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    st.SetInitialState(ctx)
    plant_ctx = st.plant.GetMyMutableContextFromRoot(ctx)
    for i, joint in enumerate(st.arm_joints):
        if i != 2:
            joint.Lock(plant_ctx)
    st.arm_joints[2].set_angular_rate(plant_ctx, 0.02)
    sim.AdvanceTo(1.0)
    data = log.FindLog(sim.get_context())
    t, x = data.sample_times(), data.data()[2]
    # The sampled free response of a damped mode obeys x[k+1] = a1 x[k] + a2 x[k-1] + c (c: where it settles,
    # the kick's displacement that the leak's zero root keeps); the roots of z² - a1 z - a2 give the mode.
    m = t < 0.4  # before it has decayed into the step's rounding
    xs = x[m]
    A = np.column_stack([xs[1:-1], xs[:-2], np.ones(xs.size - 2)])
    (a1, a2, _), *_ = np.linalg.lstsq(A, xs[2:], rcond=None)
    s = np.log(np.roots([1.0, -a1, -a2]).astype(complex)[0]) / st.config.time_step
    w0 = np.sqrt(2 * cfg.bulk_modulus * D[2] / TITAN2_REFERENCE_INERTIA[2])
    viscous = st.friction.viscous[2]  # the joint's own viscous friction adds b / (2 ω M_33)
    assert abs(s) == pytest.approx(w0, rel=0.01)
    zeta = OilDampingRatio(cfg)[2] + viscous / (2 * w0 * TITAN2_REFERENCE_INERTIA[2])
    assert -s.real / abs(s) == pytest.approx(zeta, abs=0.025)


def test_the_actuators_refuse_a_geared_arm():
    st = MakeStation(StationConfig(arm="puma560", mount="ideal"))
    b = DiagramBuilder()
    sd = b.AddNamedSystem("station", st.diagram)
    with pytest.raises(ConfigError, match="hydraulic: the puma560 arm has gears"):
        AddHydraulicActuators(b, sd, st, config=Titan2Hydraulics())


def test_an_overlapped_spool_passes_no_flow_inside_its_deadband():
    """δ = 0.05: a command of 0.04 leaves the pressure at 0; 0.09 builds it as 0.04 would without the overlap
    (the flow is K_q (|u| − δ)), one implicit step compared to its closed form."""
    h = 4e-4
    linear = {"flow_law": "linear", "spool_bandwidth": None}  # the closed form's valve
    cfg = Titan2Hydraulics(deadband=0.05, **linear)
    P = {}
    for label, config, u in (
        ("inside", cfg, 0.04),
        ("past", cfg, 0.09),
        ("reference", Titan2Hydraulics(**linear), 0.04),
    ):
        act = HydraulicActuators(config, h)
        ctx = act.CreateDefaultContext()
        act.GetInputPort("valve_command").FixValue(ctx, np.full(6, u))
        act.GetInputPort("joint_state").FixValue(ctx, np.zeros(12))
        sim = Simulator(act, ctx)
        sim.AdvanceTo(h)
        P[label] = act.GetOutputPort("load_pressure").Eval(sim.get_context())
    c = 4 * cfg.bulk_modulus / np.asarray(cfg.volume)
    expected = h * c * np.asarray(cfg.valve_gain) * 0.04 / (1 + h * c * np.asarray(cfg.leakage))
    np.testing.assert_array_equal(P["inside"], 0.0)
    np.testing.assert_allclose(P["past"], expected, rtol=1e-12)
    np.testing.assert_allclose(P["reference"], expected, rtol=1e-12)


def _held(config, u, h=4e-4, until=None, initial_pressure=None):
    """One actuator bank on a still joint, its command held at ``u``, advanced to ``until`` [s]; returns the
    simulator."""
    act = HydraulicActuators(config, h, initial_pressure=initial_pressure)
    ctx = act.CreateDefaultContext()
    act.GetInputPort("valve_command").FixValue(ctx, np.asarray(u, float))
    act.GetInputPort("joint_state").FixValue(ctx, np.zeros(12))
    sim = Simulator(act, ctx)
    sim.AdvanceTo(until if until is not None else h)
    return act, sim


def test_the_orifice_valve_balances_its_leak_at_the_square_root_law():
    """A still joint, the valve held at ±0.01 with the orifice law: the pressure settles where the flow through the
    metering edge, K_q |u| √((P_s − |P|) / P_s), meets the leak C |P| (the root of C² P² P_s + K_q² u² P − K_q² u²
    P_s = 0), below the linear law's K_q u / C: a load pressure opposing the flow throttles it. To 1e-6 of the
    value (the implicit step's error has decayed by then: 40 time constants)."""
    cfg = Titan2Hydraulics()  # the orifice law, a 100 Hz spool
    Ps, C, Kq = cfg.supply_pressure, np.asarray(cfg.leakage), np.asarray(cfg.valve_gain)
    u = np.array([0.01, -0.01, 0.01, -0.01, 0.01, -0.01])
    T = np.asarray(cfg.volume) / (4 * cfg.bulk_modulus * (C + Kq * 0.01 / (2 * Ps)))  # the balance's time constant
    act, sim = _held(cfg, u, until=40 * T[:3].max())
    P = act.GetOutputPort("load_pressure").Eval(sim.get_context())
    a, b = C**2 * Ps, (Kq * u) ** 2
    expected = np.sign(u) * (-b + np.sqrt(b**2 + 4 * a * b * Ps)) / (2 * a)
    np.testing.assert_allclose(P[:3], expected[:3], rtol=1e-6)
    assert np.all(np.abs(expected) < Kq * 0.01 / C)


def test_the_spool_follows_its_first_order_lag():
    """A step to 0.2 on a still, leak-free joint: the spool is at 0.2 (1 − e^{−2π f t}) at each sample (exact: the
    lag's discrete step is its continuous solution), so the pressure, the integral of its flow, trails the
    lag-free valve's by the lag's time constant (8 % at 20 ms): P(t) = (4β/V) K_q 0.2 (t − τ (1 − e^{−t/τ})),
    τ = 1 / (2π f), to the sum's first-order error in h / τ (the flow of a step uses the spool at its end)."""
    f, h = 100.0, 4e-4
    cfg = replace(Titan2Hydraulics(spool_bandwidth=f, flow_law="linear"), leakage=[0.0] * 6)
    act, sim = _held(cfg, np.full(6, 0.2), h=h, until=50 * h)
    t, tau = sim.get_context().get_time(), 1 / (2 * np.pi * f)
    spool = sim.get_context().get_discrete_state(act.state_index()).get_value()[12:]
    np.testing.assert_allclose(spool, 0.2 * (1 - np.exp(-t / tau)), rtol=1e-12)
    c = 4 * cfg.bulk_modulus / np.asarray(cfg.volume)
    exact = c * np.asarray(cfg.valve_gain) * 0.2 * (t - tau * (1 - np.exp(-t / tau)))
    P = act.GetOutputPort("load_pressure").Eval(sim.get_context())
    np.testing.assert_allclose(P, exact, rtol=h / tau)
    bare, no_lag = _held(replace(cfg, spool_bandwidth=None), np.full(6, 0.2), h=h, until=50 * h)
    assert np.all(P < 0.95 * bare.GetOutputPort("load_pressure").Eval(no_lag.get_context()))


def test_the_mechanisms_leakage_leaves_the_oil_column_lightly_damped():
    """C = λ K_q / P_s with the servo valve's null leakage λ = 1.5 %: the oil-column mode's damping from leakage
    alone, (4β/V) C / (2 ω_h), is a few hundredths on joints 1-3 (the ζ = 0.3 of the fitted leakage needs 20-30x
    more leak than a servo valve has)."""
    mech = Titan2Hydraulics()
    zeta = OilDampingRatio(mech)
    assert np.all(zeta[:3] < 0.03) and np.all(zeta[:3] > 0.005)
    np.testing.assert_allclose(OilDampingRatio(Titan2Hydraulics(**TITAN2_FITTED_VALVE)), 0.3, rtol=1e-12)


def test_the_valve_refuses_unknown_laws_and_bandwidths():
    with pytest.raises(ConfigError, match="flow_law"):
        replace(Titan2Hydraulics(), flow_law="poiseuille").validate()
    with pytest.raises(ConfigError, match="spool_bandwidth"):
        replace(Titan2Hydraulics(), spool_bandwidth=0.0).validate()
