"""Logging only the window a run is read over: loggers that record when asked, on the instants of a periodic one.

A run that averages its last 0.15 s still pays, with ordinary periodic loggers, for evaluating every logged port
on every sample from t = 0. Some ports are dear: the plant's true base wrench solves for the mount's reaction at
each evaluation (40 % of a calibration pose's run). ``LogOnDemand`` adds a logger that records only when forced,
and ``RecordInWindow`` forces it at exactly the instants a periodic logger of the same diagram records (its
"clock"), from ``t_start`` on. Inside the window the samples are the ones the periodic logger would have taken:
same times, same values; before it nothing of them is computed.

Examples:
    >>> import numpy as np
    >>> from pydrake.systems.analysis import Simulator
    >>> from pydrake.systems.framework import DiagramBuilder
    >>> from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput
    >>> from basesense.diagrams.analysis.window_log import LogOnDemand, RecordInWindow
    >>> builder = DiagramBuilder()
    >>> source = builder.AddSystem(ConstantVectorSource(np.array([1.0])))
    >>> clock = LogVectorOutput(source.get_output_port(), builder, 0.1)
    >>> late = LogOnDemand(source.get_output_port(), builder)
    >>> diagram = builder.Build()
    >>> sim = Simulator(diagram)
    >>> recorder = RecordInWindow(sim, clock, [late], t_start=0.5)
    >>> sim.AdvanceTo(1.0)  # doctest: +ELLIPSIS
    <...>
    >>> np.round(late.FindLog(sim.get_context()).sample_times(), 6).tolist()
    [0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
"""

from pydrake.systems.framework import EventStatus, TriggerType
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink


def LogOnDemand(port, builder) -> VectorLogSink:
    """A logger of ``port`` (an output port of a system in ``builder``) that records only when forced: what
    ``RecordInWindow`` forces. Its log is read like any logger's (``FindLog(context)``), in the port's units."""
    return LogVectorOutput(port, builder, publish_triggers={TriggerType.kForced})


class RecordInWindow:
    """A ``Simulator`` monitor that makes on-demand loggers record with a periodic one, from ``t_start`` on.

    After each step it looks whether ``clock`` (a periodic logger of the simulated diagram) took a sample in that
    step; if it did and the time is ``t_start`` or later, each of ``loggers`` records the same context. The simulator's
    monitor in place before (a ``DivergenceMonitor``, say) is kept and called after, its verdict returned.

    Args:
        simulator: The Simulator; its monitor is wrapped (the loggers' contexts are found from its root context).
        clock: A periodic ``VectorLogSink`` in the simulated diagram: its sampling instants are the window's.
        loggers: ``LogOnDemand`` loggers in the same diagram.
        t_start: The window's first instant [s] (a sample of ``clock`` within 1e-12 s of it counts).
    """

    def __init__(self, simulator, clock: VectorLogSink, loggers: list, t_start: float):
        self._clock, self._loggers = clock, list(loggers)
        self._t_start = float(t_start) - 1e-12
        self._previous = simulator.get_monitor()
        self._seen = 0
        simulator.set_monitor(self)

    def __call__(self, root_context):
        n = self._clock.FindLog(root_context).num_samples()
        if n != self._seen:
            self._seen = n
            if root_context.get_time() >= self._t_start:
                for logger in self._loggers:
                    logger.ForcedPublish(logger.GetMyContextFromRoot(root_context))
        return self._previous(root_context) if self._previous is not None else EventStatus.DidNothing()
