"""Sensor faults as a feature: a dead, stuck or saturated bridge channel makes the wrench invalid, the
admittance law stops on it without ever storing a NaN, and an insertion reports the fault with its time and
channel while the robot stops within the force criterion."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Sine

from basesense.diagrams.scenarios.insertion import FORCE_LIMIT_N, InsertionScenario, RunInsertion
from basesense.plants.encoder_faults import EncoderFault
from basesense.systems.admittance_law import AdmittanceLaw
from basesense.systems.base_wrench_reconstruction import BaseWrenchReconstruction
from basesense.systems.bridge_electronics import ChannelFault
from basesense.systems.encoder_monitor import EncoderMonitor

THETA1 = np.array([[-1.0, -1, -1], [0, -0.15, 0.15], [0.2, -0.1, -0.1]])


def _reconstruction(u, saturated=None, **kw):
    rec = BaseWrenchReconstruction.ForLoadCells(np.full(3, 1.47e5), np.zeros(3), THETA1, **kw)
    ctx = rec.CreateDefaultContext()
    rec.GetInputPort("voltages").FixValue(ctx, np.asarray(u, float))
    if saturated is not None:
        rec.GetInputPort("saturated").FixValue(ctx, np.asarray(saturated, float))
    return rec, ctx


def test_a_dead_channel_is_invalid_and_named():
    rec, ctx = _reconstruction([2.7e-3, np.nan, 2.7e-3], saturated=[0, 0, 0])
    assert rec.GetOutputPort("valid").Eval(ctx)[0] == 0.0
    np.testing.assert_array_equal(rec.GetOutputPort("channel_fault").Eval(ctx), [0, 1, 0])
    assert np.all(np.isnan(rec.GetOutputPort("h_B_red").Eval(ctx)))
    rec, ctx = _reconstruction([2.7e-3] * 3, saturated=[0, 0, 1])
    np.testing.assert_array_equal(rec.GetOutputPort("channel_fault").Eval(ctx), [0, 0, 1])
    with pytest.raises(ValueError, match="offsets must be finite"):
        BaseWrenchReconstruction.ForLoadCells(np.full(3, 1.47e5), [0.0, np.nan, 0.0], THETA1)


def test_a_stuck_channel_is_invalid_after_its_repeats():
    """A reading that repeats ``stuck_samples`` samples running is stuck: constant voltages into the detector with
    N = 5 at 1 ms are valid up to the fifth repeat and invalid after it."""
    b = DiagramBuilder()
    rec = b.AddSystem(
        BaseWrenchReconstruction.ForLoadCells(np.full(3, 1.47e5), np.zeros(3), THETA1, stuck_samples=5, period=1e-3)
    )
    b.Connect(
        b.AddSystem(ConstantVectorSource([2.7e-3, 2.8e-3, 2.6e-3])).get_output_port(), rec.GetInputPort("voltages")
    )
    sim = Simulator(b.Build())
    sub = rec.GetMyContextFromRoot(sim.get_context())
    sim.AdvanceTo(4.5e-3)  # samples at 0..4 ms: four repeats
    assert rec.GetOutputPort("valid").Eval(sub)[0] == 1.0
    sim.AdvanceTo(6.5e-3)  # six repeats
    assert rec.GetOutputPort("valid").Eval(sub)[0] == 0.0
    np.testing.assert_array_equal(rec.GetOutputPort("channel_fault").Eval(sub), [1, 1, 1])


def test_the_admittance_law_stops_on_an_invalid_wrench_and_holds_the_commanded_pose():
    """A push in x moves the offset; then the wrench turns NaN and invalid while the nominal pose moves on in z:
    the law latches the fault, its state stays finite, and z_c = z_d + e stays where it was."""
    h = 1e-3
    b = DiagramBuilder()
    law = b.AddSystem(AdmittanceLaw(np.full(6, 2.0), np.full(6, 200.0), np.zeros(6), [0, 0, 0, 1, 1, 0], h))
    sim = Simulator(b.Build())
    ctx = law.GetMyContextFromRoot(sim.get_context())
    F, valid, nominal = (law.GetInputPort(n) for n in ("measured_wrench", "wrench_valid", "nominal_pose"))
    F.FixValue(ctx, [0, 0, 0, 10.0, 0, 0])
    valid.FixValue(ctx, [1.0])
    nominal.FixValue(ctx, np.zeros(6))
    sim.AdvanceTo(0.05)
    e0 = law.GetOutputPort("pose_offset").Eval(ctx).copy()
    assert e0[3] > 1e-4 and law.GetOutputPort("sensor_fault").Eval(ctx)[0] == 0.0
    F.FixValue(ctx, np.full(6, np.nan))
    valid.FixValue(ctx, [0.0])
    sim.AdvanceTo(0.0505)  # one tick: the fault latches on the first bad sample
    z_c = law.GetOutputPort("pose_offset").Eval(ctx).copy()
    nominal.FixValue(ctx, [0, 0, 0, 0, 0, -0.01])  # the nominal path goes on down by 10 mm
    F.FixValue(ctx, [0, 0, 0, 10.0, 0, 0])  # and the wrench is finite again: the latch holds
    valid.FixValue(ctx, [1.0])
    sim.AdvanceTo(0.1)
    e = law.GetOutputPort("pose_offset").Eval(ctx)
    assert law.GetOutputPort("sensor_fault").Eval(ctx)[0] == 1.0
    root = sim.get_context()
    assert all(
        np.all(np.isfinite(root.get_discrete_state(g).CopyToVector())) for g in range(root.num_discrete_state_groups())
    )
    # z_c held: e + z_d equals z_c at the fault (0.1 µm: the tick the fault latched moved it by h·v at most)
    np.testing.assert_allclose(e + [0, 0, 0, 0, 0, -0.01], z_c, atol=1e-6)
    np.testing.assert_allclose(law.GetOutputPort("offset_velocity").Eval(ctx), 0.0)


@pytest.mark.slow
@pytest.mark.parametrize("sensor, kind", [("load_cells", "dead"), ("spoke_plate", "stuck")])
def test_a_channel_that_fails_mid_insertion_stops_the_robot_and_is_reported(sensor, kind):
    """0.5 mm off, admittance on; channel 1 fails 0.15 s into the motion, while the tool enters the opening. The
    robot stops where it was commanded, the contact stays within the force criterion, and the run says: sensor
    fault, which channel, when (a stuck channel after its 50 samples, 20 ms)."""
    s = InsertionScenario(sensor=sensor, dx=5e-4, gap=5e-4, speed=0.02, hold=0.1)
    s.station.mount = sensor
    t_fault = s.settle + 0.15
    bridges = s.sensor.bridges
    bridges.channel.faults = [ChannelFault(channel=1, time=t_fault, kind=kind)]
    m = RunInsertion(s).metrics
    assert m["sensor_fault"] and not m["success"]
    assert m["sensor_fault_channels"] == [1]
    delay = 0.0 if kind == "dead" else 50 * s.station.time_step
    # Within three control ticks of the fault (and of its detection delay): the bridges sample it, the
    # reconstruction latches the channel on the next tick, its state port shows it on the one after.
    assert abs(m["sensor_fault_time_s"] - (t_fault + delay)) <= 3 * s.station.time_step + 1e-9
    assert m["within_force_limit"] and m["max_force_N"] < FORCE_LIMIT_N
    assert not m["seated"]  # it stopped on the way in


def test_a_stuck_encoder_stops_every_drive():
    """A constant reading on one joint for ``stuck_samples`` ticks latches its fault and disables every drive;
    readings that change (a live encoder) never trip it."""

    def monitor_on(encoders):
        b = DiagramBuilder()
        monitor = b.AddSystem(EncoderMonitor(stuck_samples=5, period=1e-3))
        b.Connect(b.AddSystem(encoders).get_output_port(0), monitor.GetInputPort("motor_state"))
        b.Connect(
            b.AddSystem(ConstantVectorSource(np.full(6, 0.1))).get_output_port(),
            monitor.GetInputPort("speed_reference"),
        )
        sim = Simulator(b.Build())
        return sim, monitor, monitor.GetMyContextFromRoot(sim.get_context())

    # The angles 1 mm·sin(50 t) change every tick (the velocities, zero, are not watched).
    sim, monitor, sub = monitor_on(Sine(np.r_[np.full(6, 1e-3), np.zeros(6)], np.full(12, 50.0), np.zeros(12)))
    sim.AdvanceTo(0.5)
    assert not np.any(monitor.GetOutputPort("encoder_fault").Eval(sub))
    np.testing.assert_array_equal(monitor.GetOutputPort("drives_enabled").Eval(sub), np.ones(6))
    np.testing.assert_array_equal(monitor.GetOutputPort("speed_reference").Eval(sub), np.full(6, 0.1))

    sim, monitor, sub = monitor_on(ConstantVectorSource(np.r_[0.3, np.zeros(11)]))
    sim.AdvanceTo(4.5e-3)
    assert not np.any(monitor.GetOutputPort("encoder_fault").Eval(sub))
    sim.AdvanceTo(6.5e-3)
    np.testing.assert_array_equal(monitor.GetOutputPort("encoder_fault").Eval(sub), np.ones(6))
    np.testing.assert_array_equal(monitor.GetOutputPort("drives_enabled").Eval(sub), np.zeros(6))
    np.testing.assert_array_equal(monitor.GetOutputPort("speed_reference").Eval(sub), np.zeros(6))


@pytest.mark.slow
def test_an_encoder_that_stops_counting_mid_insertion_stops_the_drives_and_is_reported():
    """Joint 2's encoder stops 0.15 s into the motion: the position loop would wind its frozen error into a
    runaway; the monitor sees the repeated reading after its 50 ticks (20 ms), stops the drives, and the run
    says: encoder fault, joint 2, when, within the force criterion."""
    s = InsertionScenario(sensor="load_cells", dx=5e-4, gap=5e-4, speed=0.02, hold=0.1)
    s.station.mount = "load_cells"
    t_fault = s.settle + 0.15
    s.station.encoder_faults = [EncoderFault(joint=1, time=t_fault)]
    m = RunInsertion(s).metrics
    assert m["encoder_fault"] and m["encoder_fault_joints"] == [1] and not m["success"]
    # The fault holds at the first tick at or after its time; the monitor latches 50 ticks later (+1: its count
    # starts at the first repeat).
    assert abs(m["encoder_fault_time_s"] - (t_fault + 50 * s.station.time_step)) <= 2 * s.station.time_step
    assert m["within_force_limit"] and not m["seated"]
