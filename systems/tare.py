"""Taring a sensor: subtract its reading at a chosen instant (the robot at rest before the task).

At the first tick at or after ``tare_time`` the input is stored; from then on the output is
the input minus that reading, before it zero. This is the static-offset compensation of a
base sensor for a short task in a fixed pose (Gattringer et al. 2021 §5: the arm's own
wrench and the sensor's offsets are constant while the tool moves a few millimetres).

Input ports:
    reading: The sensor signal (n), any units.

Output ports:
    tared: reading − reading(tare) (n), same units; zero before the tare.

Examples:
    >>> from basesense.systems.tare import Tare
    >>> Tare(3, period=4e-4, tare_time=0.01).GetOutputPort("tared").size()
    3
"""

import numpy as np
from pydrake.systems.framework import LeafSystem


class Tare(LeafSystem):
    """Stores the reading at ``tare_time`` [s] (first tick at or after it), sampled every ``period`` [s]."""

    def __init__(self, n: int, period: float, tare_time: float):
        super().__init__()
        if not (period > 0 and tare_time >= 0):
            raise ValueError("Tare: period must be > 0 and tare_time >= 0")
        self._n, self._t = int(n), float(tare_time)
        self._in = self.DeclareVectorInputPort("reading", self._n)
        self._stored = self.DeclareDiscreteState(self._n + 1)  # [reading; done]
        # One event, at the first tick at or after tare_time (k·period, as Drake times the ticks of every
        # system sampled at ``period``): no Python call on the other ticks.
        k = max(int(np.floor(self._t / period)) - 1, 0)
        while k * float(period) < self._t - 1e-12:
            k += 1
        self.DeclarePeriodicDiscreteUpdateEvent(1e9, k * float(period), self._update)
        self.DeclareVectorOutputPort("tared", self._n, self._calc, prerequisites_of_calc={self.all_sources_ticket()})

    def _update(self, context, discrete_state) -> None:
        x = context.get_discrete_state(self._stored).get_value()
        if x[-1] == 0.0 and context.get_time() >= self._t - 1e-12:
            discrete_state.get_mutable_vector(self._stored).SetFromVector(np.r_[self._in.Eval(context), 1.0])

    def _calc(self, context, output) -> None:
        x = context.get_discrete_state(self._stored).get_value()
        output.SetFromVector(self._in.Eval(context) - x[:-1] if x[-1] else np.zeros(self._n))
