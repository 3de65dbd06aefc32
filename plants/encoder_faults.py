"""Encoders that stop counting: a fault injected into the station's ``motor_state`` (for fault-handling studies).

From ``time`` on, the faulty joint's encoder reports the angle it read at the first tick after ``time`` and a
speed of zero, as an encoder whose signal is lost (a broken cable, a failed read head) does to a position loop
that has no other measurement of that joint. Only what the controller reads changes; the plant, its friction
and the drives' own speed loops go on with the true motion.

Input ports:
    motor_state: The true encoder readings [θ (rad); θ̇ (rad/s)] (12).

Output ports:
    motor_state: The readings with the faults [θ (rad); θ̇ (rad/s)] (12): the true ones (direct feedthrough)
        but for the frozen joints; a fault takes hold at the first ``period`` tick at or after its time.

Examples:
    >>> from basesense.plants.encoder_faults import EncoderFault, FaultyEncoders
    >>> enc = FaultyEncoders([EncoderFault(joint=1, time=0.5)], period=4e-4)
    >>> enc.GetOutputPort("motor_state").size()
    12
"""

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import LeafSystem

from basesense.plants.validation import ConfigError, check_scalar


@dataclass
class EncoderFault:
    """One encoder that stops counting.

    Attributes:
        joint: The joint's index (0-based: joint 1 is 0).
        time: When it stops [s].
    """

    joint: int = 0
    time: float = 0.0

    def validate(self, prefix: str = "") -> None:
        """Raises ConfigError naming the first bad field."""
        if not isinstance(self.joint, int) or not 0 <= self.joint < 6:
            raise ConfigError(f"{prefix}joint: {self.joint!r} is not a joint index 0-5")
        check_scalar(f"{prefix}time", self.time, nonnegative=True)


class FaultyEncoders(LeafSystem):
    """The six encoders with ``faults``, sampled and held every ``period`` [s]; see the module docstring."""

    def __init__(self, faults: list, period: float):
        super().__init__()
        check_scalar("period", period, positive=True)
        for i, fault in enumerate(faults):
            fault.validate(f"encoder_faults[{i}].")
        self._faults = [(f.joint, float(f.time)) for f in faults]
        self._in = self.DeclareVectorInputPort("motor_state", 12)
        self._state = self.DeclareDiscreteState(12)  # [the frozen angle per joint (6), 1 where frozen (6)]
        self.DeclarePeriodicDiscreteUpdateEvent(float(period), 0.0, self._update)
        self.DeclareVectorOutputPort("motor_state", 12, self._calc)

    def _update(self, context, discrete_state) -> None:
        x = context.get_discrete_state(self._state).get_value().copy()
        t = context.get_time()
        for j, t_fault in self._faults:
            if t >= t_fault and x[6 + j] < 0.5:
                x[j], x[6 + j] = self._in.Eval(context)[j], 1.0
        discrete_state.get_mutable_vector(self._state).SetFromVector(x)

    def _calc(self, context, output) -> None:
        reading = self._in.Eval(context).copy()
        x = context.get_discrete_state(self._state).get_value()
        frozen = x[6:] > 0.5
        reading[:6][frozen], reading[6:][frozen] = x[:6][frozen], 0.0
        output.SetFromVector(reading)

    def frozen(self, context) -> np.ndarray:
        """1 per joint whose encoder has stopped, in ``context``."""
        return context.get_discrete_state(self._state).get_value()[6:].copy()
