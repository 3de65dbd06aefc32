"""Incremental joint encoders: quantized angle, and velocity from the quantized angle.

Every ``period`` [s] the controller reads q_m = Δ·round(q / Δ) (Δ the resolution per
joint [rad/count]; 0: unquantized) and a velocity from successive readings, the backward
difference through a first-order low-pass at ``velocity_cutoff_hz``:

    v_m[k] = v_m[k-1] + a ((q_m[k] - q_m[k-1]) / h - v_m[k-1]),    a = 1 - exp(-2π f_c h).

The output is direct feedthrough of the current angle (a controller sampling it at its
tick reads that tick's angle, no extra delay); the state holds the previous reading and
velocity. Default resolutions: the PUMA's Trident interface scales for joints 2-6
(reference/parameters.md §1.4) and 0.00583° per count on joint 1 (BSC 2000 §3.3).

Input ports:
    joint_state: [q (rad); v (rad/s)] (2n); v is ignored.

Output ports:
    joint_state: Measured [q_m (rad); v_m (rad/s)] (2n).

Examples:
    >>> import numpy as np
    >>> from basesense.systems.quantized_encoder import QuantizedEncoder
    >>> enc = QuantizedEncoder(resolution=[1e-4], period=1 / 300)
    >>> enc.GetOutputPort("joint_state").size()
    2
"""

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

#: Joint 1: 0.00583 deg/count (BSC 2000 §3.3); joints 2-6: |rad/count| of the PUMA 560's Trident scales.
PUMA_ENCODER_RESOLUTION = [np.radians(0.00583), 7.3156e-5, 1.17e-4, 8.2663e-5, 8.7376e-5, 1.6377e-4]


@TemplateSystem.define("QuantizedEncoder_", T_list=[float, AutoDiffXd])
def QuantizedEncoder_(T):
    class Impl(LeafSystem_[T]):
        """Quantized angle and filtered difference velocity; see the module docstring.

        Args:
            resolution: Δ per joint [rad/count]; 0 leaves that joint unquantized.
            period: Sampling period [s] (> 0).
            velocity_cutoff_hz: f_c of the velocity low-pass [Hz] (> 0).
        """

        def _construct(self, resolution, period, velocity_cutoff_hz=50.0, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._res = np.asarray(resolution, dtype=float).ravel()
            n = self._res.size
            self._period = float(period)
            self._fc = float(velocity_cutoff_hz)
            if np.any(self._res < 0) or not np.all(np.isfinite(self._res)):
                raise ValueError("QuantizedEncoder: resolution must be finite and >= 0 per joint")
            if not self._period > 0 or not self._fc > 0:
                raise ValueError("QuantizedEncoder: period and velocity_cutoff_hz must be > 0")
            self._n = n
            self._alpha = 1.0 - np.exp(-2 * np.pi * self._fc * self._period)
            self._in = self.DeclareVectorInputPort("joint_state", 2 * n)
            self.DeclareDiscreteState(2 * n)  # [previous q_m; v_m]
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
            self.DeclareVectorOutputPort("joint_state", 2 * n, self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._res, other._period, other._fc, converter)

        def quantize(self, q):
            """Δ·round(q/Δ) per joint (q unchanged where Δ = 0) [rad]."""
            out = []
            for qi, d in zip(q, self._res, strict=True):
                if d > 0:
                    if not isinstance(qi, float | np.floating):
                        raise ValueError(
                            "QuantizedEncoder: quantization is not differentiable; set resolution 0 to linearize"
                        )
                    qi = d * np.round(qi / d)
                out.append(qi)
            return np.array(out)

        def _reading(self, context):
            n = self._n
            q_m = self.quantize(self._in.Eval(context)[:n])
            x = context.get_discrete_state_vector().CopyToVector()
            v_m = x[n:] + self._alpha * ((q_m - x[:n]) / self._period - x[n:])
            return q_m, v_m

        def _update(self, context, discrete_state) -> None:
            q_m, v_m = self._reading(context)
            discrete_state.get_mutable_vector().SetFromVector(np.concatenate([q_m, v_m]))

        def _calc(self, context, output: BasicVector_[T]) -> None:
            q_m, v_m = self._reading(context)
            output.SetFromVector(np.concatenate([q_m, v_m]))

        def SetAtRest(self, context, q) -> None:
            """Sets the previous reading to quantize(q) and the velocity to zero (no start-up spike)."""
            context.SetDiscreteState(np.concatenate([self.quantize(np.asarray(q, float)), np.zeros(self._n)]))

    return Impl


QuantizedEncoder = QuantizedEncoder_[None]
