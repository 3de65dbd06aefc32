"""A stuck-encoder monitor for the servo's position loop: a quick stop on a lost encoder.

An encoder that stops counting leaves the position loop blind on its joint: its error stays what it was, the
integral winds it into a growing speed reference, and the drive, whose speed loop measures the motor itself,
runs the joint away. A live encoder on a servo-held joint never repeats its reading exactly (the motor is always
being corrected by a few nanoradians), so a reading that repeats ``stuck_samples`` ticks running is a stopped
encoder (the same rule as the bridges' in ``systems/base_wrench_reconstruction.py``). The monitor then latches
``encoder_fault`` for that joint and commands every drive to zero speed (a quick stop: the drives' speed loops
hold the motors where they are, as a controlled stop of category 1 would before the brakes). Per tick it costs
one Python update and the gate's evaluation (pydrake 1.51 binds neither a multiplier nor variable saturation
limits to do the gate in C++); ``encoder_fault`` is a state port, free to log.

Input ports:
    motor_state: The encoders [θ (rad); θ̇ (rad/s)] (12), what the position loop reads.
    speed_reference: The position loop's motor speed reference [rad/s, joint side] (6).

Output ports:
    speed_reference: The same while no encoder is stuck, zero on every joint after (6).
    drives_enabled: 1.0 on every joint while no encoder is stuck, 0.0 on all after (6).
    encoder_fault: 1.0 per joint from the tick its encoder was found stuck (latched) (6).

Examples:
    >>> from basesense.systems.encoder_monitor import EncoderMonitor
    >>> monitor = EncoderMonitor(stuck_samples=50, period=4e-4)
    >>> monitor.GetOutputPort("encoder_fault").size()
    6
"""

import numpy as np
from pydrake.systems.framework import LeafSystem


class EncoderMonitor(LeafSystem):
    """Stuck-encoder detection and quick stop; see the module docstring.

    Args:
        stuck_samples: Repeats of an exactly equal reading that mean a stopped encoder (>= 1).
        period: The control tick [s] (> 0).
    """

    def __init__(self, stuck_samples: int, period: float):
        super().__init__()
        if not isinstance(stuck_samples, int) or stuck_samples < 1:
            raise ValueError(f"EncoderMonitor: stuck_samples {stuck_samples!r} must be an integer >= 1")
        if not period > 0:
            raise ValueError(f"EncoderMonitor: period {period!r} must be > 0 [s]")
        self._n = stuck_samples
        self._enc = self.DeclareVectorInputPort("motor_state", 12)
        self._ref = self.DeclareVectorInputPort("speed_reference", 6)
        self._repeats = self.DeclareDiscreteState(np.r_[np.full(6, np.nan), np.zeros(6)])  # [last angle, repeats]
        self._fault = self.DeclareDiscreteState(6)
        self._enabled = self.DeclareDiscreteState(np.ones(6))
        self.DeclarePeriodicDiscreteUpdateEvent(float(period), 0.0, self._update)
        self.DeclareVectorOutputPort("speed_reference", 6, self._calc_reference)
        self.DeclareStateOutputPort("drives_enabled", self._enabled)
        self.DeclareStateOutputPort("encoder_fault", self._fault)

    def _update(self, context, discrete_state) -> None:
        x = context.get_discrete_state(self._repeats).get_value()
        q = self._enc.Eval(context)[:6]
        count = np.where(q == x[:6], x[6:] + 1.0, 0.0)
        fault = np.maximum(context.get_discrete_state(self._fault).get_value(), (count >= self._n).astype(float))
        discrete_state.get_mutable_vector(self._repeats).SetFromVector(np.r_[q, count])
        discrete_state.get_mutable_vector(self._fault).SetFromVector(fault)
        discrete_state.get_mutable_vector(self._enabled).SetFromVector(np.full(6, 0.0 if fault.any() else 1.0))

    def _calc_reference(self, context, output) -> None:
        enabled = context.get_discrete_state(self._enabled).get_value()
        output.SetFromVector(self._ref.Eval(context) if enabled[0] > 0.5 else np.zeros(6))
