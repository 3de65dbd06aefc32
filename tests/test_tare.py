"""The tare (``systems/tare.py``): the reading at the first tick at or after tare_time, subtracted from then on."""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from basesense.systems.tare import Tare


def test_the_tare_subtracts_the_reading_of_its_instant_and_nothing_before():
    """A ramp reading r(t) = [1 + 2t, -3t] [any unit], tared at 0.0102 s with ticks every 4 ms: the tare takes the
    tick at 0.012 s (the first at or after it), so the output is 0 before it and r(t) - r(0.012) after, exactly
    (a ramp is sampled without error by a first-order hold)."""
    period, t_tare = 4e-3, 0.0102
    b = DiagramBuilder()
    ramp = PiecewisePolynomial.FirstOrderHold([0.0, 1.0], np.array([[1.0, 3.0], [0.0, -3.0]]))
    src = b.AddSystem(TrajectorySource(ramp))
    tare = b.AddSystem(Tare(2, period, t_tare))
    b.Connect(src.get_output_port(), tare.GetInputPort("reading"))
    log = LogVectorOutput(tare.GetOutputPort("tared"), b, period)
    sim = Simulator(b.Build())
    sim.AdvanceTo(0.1)
    t, y = log.FindLog(sim.get_context()).sample_times(), log.FindLog(sim.get_context()).data()
    stored = np.array([1.0 + 2 * 0.012, -3 * 0.012])
    expected = np.where(t < 0.012 - 1e-12, 0.0, 1.0) * (np.array([1.0 + 2 * t, -3 * t]) - stored[:, None])
    np.testing.assert_allclose(y, expected, atol=1e-12)  # 1e-12: the ramp's evaluation rounding
    assert np.abs(y[:, t > 0.05]).min() > 0.05  # it subtracts, it does not zero the reading
