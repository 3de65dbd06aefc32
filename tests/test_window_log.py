"""Window-only logging: the on-demand loggers record exactly the periodic logger's instants in the window, the
signal's own values there, and nothing before it; the monitor they wrap still decides."""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import LogVectorOutput, Sine, ZeroOrderHold

from basesense.diagrams.analysis.window_log import LogOnDemand, RecordInWindow

PERIOD = 0.004  # a period that is no binary fraction: its instants are k * 0.004 rounded, as Drake's events


def _diagram():
    builder = DiagramBuilder()
    sine = builder.AddSystem(Sine(np.array([1.0]), np.array([3.0]), np.array([0.2])))  # continuous in time
    hold = builder.AddSystem(ZeroOrderHold(PERIOD, 1))  # a discrete step every PERIOD
    builder.Connect(sine.get_output_port(0), hold.get_input_port())
    clock = LogVectorOutput(hold.get_output_port(), builder, PERIOD)
    every = LogVectorOutput(sine.get_output_port(0), builder, PERIOD)  # the reference: periodic from t = 0
    late = LogOnDemand(sine.get_output_port(0), builder)
    return builder.Build(), clock, every, late


def test_the_window_holds_the_periodic_loggers_samples_and_nothing_before():
    diagram, clock, every, late = _diagram()
    sim = Simulator(diagram)
    RecordInWindow(sim, clock, [late], t_start=0.65)
    sim.AdvanceTo(0.8)
    ctx = sim.get_context()
    t_all, y_all = every.FindLog(ctx).sample_times(), every.FindLog(ctx).data()
    t_win, y_win = late.FindLog(ctx).sample_times(), late.FindLog(ctx).data()
    sel = t_all >= 0.65 - 1e-12
    assert sel.sum() >= 37  # 0.65..0.8 at 4 ms: 38 instants (the last may fall an ulp past 0.8)
    np.testing.assert_array_equal(t_win, t_all[sel])  # the same instants, to the bit
    np.testing.assert_array_equal(y_win, y_all[:, sel])
    np.testing.assert_allclose(y_win[0], np.sin(3.0 * t_win + 0.2), atol=1e-15)  # the signal itself (closed form)


def test_the_monitor_in_place_before_keeps_its_verdict():
    diagram, clock, _, late = _diagram()
    sim = Simulator(diagram)
    calls = []

    def stop_at_half(context):
        calls.append(context.get_time())
        if context.get_time() >= 0.5:
            return EventStatus.ReachedTermination(diagram, "stop")
        return EventStatus.DidNothing()

    sim.set_monitor(stop_at_half)
    RecordInWindow(sim, clock, [late], t_start=0.4)
    sim.AdvanceTo(1.0)
    assert 0.5 <= sim.get_context().get_time() < 0.5 + PERIOD and len(calls) > 100
    assert late.FindLog(sim.get_context()).sample_times()[0] >= 0.4 - 1e-12
