"""The piezoelectric force plate (plants/mount_force_plate.py, its chain in systems/force_plate_sensor.py):
Kistler's formulae in closed form, the plate's wrench against the plant's truth, the amplifiers' drift against
their time constant, reset and range, and the chain in the estimate and the command line."""

import numpy as np
import pytest
from pydrake.multibody.math import SpatialForce
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from basesense.diagrams.cli import main
from basesense.diagrams.scenarios.static import RunStatic, StaticScenario
from basesense.plants.mount_force_plate import (
    ChannelMatrix,
    ChargeAmplifierConfig,
    ForcePlateMountConfig,
    PlateFormulae,
)
from basesense.plants.mounts import MOUNTS
from basesense.plants.station import MakeStation, StationConfig
from basesense.systems.base_sensors import SensorFor
from basesense.systems.charge_amplifiers import ChargeAmplifiers

PLATE = ForcePlateMountConfig()


def test_formulae_give_the_centre_of_pressure_of_a_vertical_load():
    # A vertical force F at (x, y) on the top surface, carried by the sensors in the rigid plate's shares: the
    # formulae give back its wrench about Bo exactly, and their COP (ax = -My'/Fz, ay = Mx'/Fz, Kistler's
    # definitions) is (x, y).
    x, y, F = 0.07, -0.04, -800.0
    w_Bo = np.r_[np.cross([x, y, 0.0], [0.0, 0.0, F]), 0.0, 0.0, F]  # [τ; f] of the load on the plate, about Bo
    # The sensors carry it: the elastic wrench on the top plate at Co balances the load (top plate at rest).
    p_BoCo = PLATE.p_BoCo_B()
    on_top_Co = -SpatialForce(w_Bo[:3], w_Bo[3:]).Shift(p_BoCo).get_coeffs()
    formulae = PlateFormulae(PLATE.a, PLATE.b, PLATE.sensor_depth)
    reading = formulae @ ChannelMatrix() @ PLATE.piezo_force_matrix() @ on_top_Co
    np.testing.assert_allclose(reading, w_Bo, atol=1e-9)  # the formulae are exact for the rigid plate's share
    assert -reading[1] / reading[5] == pytest.approx(x) and reading[0] / reading[5] == pytest.approx(y)


def test_formulae_as_printed():
    # Kistler's table, term by term, for one set of channels (fx12, fx34, fy14, fy23, fz1..fz4).
    a, b, h = 0.12, 0.2, 0.05
    fx12, fx34, fy14, fy23, fz1, fz2, fz3, fz4 = 3.0, -5.0, 7.0, 2.0, -100.0, -120.0, -90.0, -80.0
    Fx, Fy, Fz = fx12 + fx34, fy14 + fy23, fz1 + fz2 + fz3 + fz4
    Mx = b * (fz1 + fz2 - fz3 - fz4) + Fy * h
    My = a * (-fz1 + fz2 + fz3 - fz4) - Fx * h
    Mz = b * (-fx12 + fx34) + a * (fy14 - fy23)
    got = PlateFormulae(a, b, h) @ np.array([fx12, fx34, fy14, fy23, fz1, fz2, fz3, fz4])
    np.testing.assert_allclose(got, [Mx, My, Mz, Fx, Fy, Fz], rtol=1e-15)


@pytest.mark.parametrize("arm", ["tx90l", "ur10"])
def test_plate_reading_matches_the_plants_base_wrench(arm):
    # The plant's own truth: the sensors' forces (true_piezo_forces, from the mount's elastic joints) through the
    # formulae, less the top plate's weight, against the weld's reaction force (true_base_wrench) after settling.
    q0 = [0.3, 0.5, 0.4, 0.2, 0.6, 0.1] if arm == "tx90l" else [0.0, -1.2, 1.4, -1.8, -1.5708, 0.0]
    scenario = StaticScenario(station=StationConfig(arm=arm, mount="force_plate", q0=q0), settle_time=1.0)
    metrics = RunStatic(scenario, with_modes=False).metrics
    truth = {"true_piezo_forces": np.array(metrics["true_piezo_forces"])[:, None]}
    reading = SensorFor(scenario.station.mount).truth_reading(scenario.station.mount, truth)[:, 0]
    measured = np.array(metrics["base_wrench_measured"])
    # Exactly (to rounding) what the sensors carry: the top plate's wrench on them, its weight taken off.
    carried = np.array(metrics["true_sensor_wrench"]) - np.r_[0.0, 0.0, 0.0, 0.0, 0.0, -PLATE.top_mass * 9.81]
    np.testing.assert_allclose(reading, carried, atol=1e-9 * np.max(np.abs(measured)))
    # The arm's wrench on the plate differs by the top plate's inertia alone: 30 kg at the arm's residual motion
    # at the readout (~1e-4 m/s² here: 3e-3 N, 1e-5 of the load).
    np.testing.assert_allclose(reading, measured, atol=1e-5 * np.max(np.abs(measured)))
    assert metrics["base_wrench_relative_error"] < 1e-6  # and both against the independent static computation


def _amplifier_run(config: ChargeAmplifierConfig, forces, t_end: float, h: float = 1e-2):
    b = DiagramBuilder()
    amps = b.AddSystem(ChargeAmplifiers(config, h))
    src = b.AddSystem(ConstantVectorSource(np.asarray(forces, float)))
    b.Connect(src.get_output_port(), amps.GetInputPort("piezo_forces"))
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    return sim, ctx, diagram, amps, src


def test_held_load_drifts_with_the_amplifiers_time_constant():
    # A load applied after reset and held: the channel reads ΔF e^(-(t - t0)/τ) (the first-order high-pass).
    tau, h = 2.0, 1e-2
    cfg = ChargeAmplifierConfig(time_constant=tau, noise=0.0, adc_bits=0)
    sim, ctx, diagram, amps, src = _amplifier_run(cfg, np.zeros(12), 0.0, h)
    sim.AdvanceTo(0.5)  # reset at 0 with no load, then a load of -1000 N on sensor 1's z at t0 = 0.5 s
    load = np.zeros(12)
    load[2] = -1000.0
    src.get_mutable_source_value(src.GetMyMutableContextFromRoot(ctx)).SetFromVector(load)
    out = amps.GetOutputPort("channel_voltages")
    for t in (0.5 + h, 1.5, 2.5, 4.5):
        sim.AdvanceTo(t)
        fz1 = out.Eval(amps.GetMyContextFromRoot(ctx))[4] / cfg.full_scale_voltage * cfg.range_z
        # The load enters at the first sample at or after t0 = 0.5 s (a sample every h from t = 0).
        expected = -1000.0 * np.exp(-(t - (0.5 + h)) / tau)
        assert fz1 == pytest.approx(expected, rel=1e-9), t


def test_reset_and_range():
    h = 1e-2
    cfg = ChargeAmplifierConfig(reset_time=0.2, noise=0.0, adc_bits=0, range_z=500.0)
    load = np.zeros(12)
    load[2] = -300.0
    sim, ctx, diagram, amps, src = _amplifier_run(cfg, load, 0.0, h)
    actx = amps.GetMyContextFromRoot(ctx)
    sim.AdvanceTo(0.1)  # in reset: reads 0, not operating
    assert amps.GetOutputPort("operating").Eval(actx)[0] == 0.0
    assert np.all(amps.GetOutputPort("channel_voltages").Eval(actx) == 0.0)
    sim.AdvanceTo(0.3)  # out of reset: the held load is not seen (a piezo plate reads changes)
    assert amps.GetOutputPort("operating").Eval(actx)[0] == 1.0
    assert np.allclose(amps.GetOutputPort("channel_voltages").Eval(actx), 0.0)
    load[2] = -900.0  # a 600 N change against a 500 N range: fz1 clipped and flagged
    src.get_mutable_source_value(src.GetMyMutableContextFromRoot(ctx)).SetFromVector(load)
    sim.AdvanceTo(0.4)
    assert amps.GetOutputPort("saturated").Eval(actx)[4] == 1.0
    assert amps.GetOutputPort("channel_voltages").Eval(actx)[4] == -cfg.full_scale_voltage


def test_estimate_through_the_plate_reads_a_push():
    # The whole chain (amplifiers, formulae, offset at reset, compensation, tare, full solver) on the station, a
    # known 40 N push at the TCP from t = 0.4 s: the estimate reads it to the amplifiers' noise and drift.
    from basesense.diagrams.scenarios.static import DEFAULT_GAINS
    from basesense.plants.applied_wrench import StepWrench
    from basesense.systems.arm_model import ArmModel
    from basesense.systems.base_sensor_wrench_estimate import (
        AddBaseSensorWrenchEstimate,
        BaseSensorWrenchEstimateConfig,
    )
    from basesense.systems.joint_pd_controller import JointPdController

    q0 = [0.3, 0.5, 0.4, 0.2, 0.6, 0.1]
    station = MakeStation(StationConfig(arm="tx90l", mount="force_plate", q0=q0, friction_enabled=False))
    b = DiagramBuilder()
    sd = b.AddNamedSystem("station", station.diagram)
    kp, kd = DEFAULT_GAINS["tx90l"]
    pd = b.AddSystem(JointPdController(kp, kd, station.gear_ratios(), station.config.time_step))
    model = ArmModel("tx90l")
    gravity = model.inverse_dynamics(q0)[1]
    hold = b.AddSystem(ConstantVectorSource(np.r_[q0, np.zeros(6)]))
    b.Connect(hold.get_output_port(), pd.GetInputPort("desired_state"))
    b.Connect(b.AddSystem(ConstantVectorSource(gravity)).get_output_port(), pd.GetInputPort("feedforward_torque"))
    b.Connect(sd.GetOutputPort("joint_state"), pd.GetInputPort("joint_state"))
    b.Connect(pd.get_output_port(), sd.GetInputPort("motor_torque_command"))
    push = np.array([0.0, 0.0, 0.0, 40.0, 0.0, -20.0])
    tcp = station.tcp_frame
    load = b.AddSystem(StepWrench(tcp.body().index(), tcp.GetFixedPoseInBodyFrame().translation(), push, 0.4))
    b.Connect(load.get_output_port(), sd.GetInputPort("applied_spatial_force"))
    config = BaseSensorWrenchEstimateConfig(source="force_plate", tare_time=0.3)
    est = AddBaseSensorWrenchEstimate(b, sd, station, model=model, config=config)
    diagram = b.Build()
    sim = Simulator(diagram)
    station.SetInitialState(sim.get_mutable_context(), mount_at_rest=True)
    sim.AdvanceTo(0.8)
    ctx = sim.get_context()
    F = est.wrench.Eval(diagram.GetSubsystemContext(est.wrench.get_system(), ctx))
    assert est.valid.Eval(diagram.GetSubsystemContext(est.valid.get_system(), ctx))[0] == 1.0
    # 1.5 N: the channels' noise (0.25-0.5 N each) and 16-bit steps through the formulae, and the arm's settling.
    np.testing.assert_allclose(F[3:], push[3:], atol=1.5)


def test_the_plate_is_a_mount_and_its_calibration_is_refused_with_exit_2():
    assert "force_plate" in MOUNTS
    assert main(["calibrate", "--sensor", "force_plate", "--out", "/tmp/basesense-fp-calibrate"]) == 2


def test_bsc_loop_through_the_plate_linearizes_and_is_stable_at_a_small_gain():
    # The gain rules linearize the BSC loop at rest: through the plate's own chain (AddBscReading), with its
    # amplifiers' noise and digitizer off (BaseSensor.quiet; with them on, two periods from one state differ and
    # the linearization refuses). A small integral gain (20 1/s on joint 1; the tests run BSC at hundreds of 1/s) is
    # stable: |z| < 1.
    from basesense.diagrams.scenarios.tracking import ElectricTracking, LoopSpectralRadius

    s = ElectricTracking(controller="bsc")
    s.station.mount = "force_plate"
    ki = np.zeros(6)
    ki[0] = 20.0
    assert LoopSpectralRadius(s, ki) < 1.0
