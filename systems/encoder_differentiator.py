"""Velocities and accelerations from sampled encoder angles by filtered differentiation.

Per joint, a critically damped second-order state-variable filter at the sample period h
(bandwidth ω_c [rad/s]) tracks the measured angle q_m:

    a = ω_c² (q_m - q̂) - 2 ω_c v̂,   v̂ ← v̂ + h a,   q̂ ← q̂ + h v̂      (semi-implicit Euler)

and outputs (v̂, â): the filtered derivative and second derivative. Their lag is about
2/ω_c; a higher ω_c passes more encoder quantization noise (which is amplified ∝ ω_c²
in â). Initialized at rest at the first reading.

Input ports:
    joint_position: Measured joint angles [rad] (n).

Output ports (held every ``period``):
    joint_velocity: v̂ [rad/s] (n).
    joint_acceleration: â [rad/s²] (n).

Examples:
    >>> from basesense.systems.encoder_differentiator import EncoderDifferentiator
    >>> d = EncoderDifferentiator(6, period=4e-4, bandwidth=2 * 3.14159 * 20)
    >>> d.GetOutputPort("joint_acceleration").size()
    6
"""

import numpy as np
from pydrake.systems.framework import LeafSystem


def DifferentiateLog(q: np.ndarray, h: float, bandwidth_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """The same recursion over a log of angles q (n x N, sampled every h [s]), offline: (v̂ [rad/s], â [rad/s²]),
    each n x N. ``bandwidth_hz`` is ω_c / 2π [Hz].

    Examples:
        >>> import numpy as np
        >>> t = np.arange(0.0, 2.0, 1e-3)
        >>> v, a = DifferentiateLog(np.atleast_2d(0.5 * t**2), 1e-3, 20.0)  # q̈ = 1 rad/s²
        >>> round(float(a[0, -1]), 3), round(float(v[0, -1] - t[-1]), 3)  # lags 2/ω_c = 16 ms, less a step
        (1.0, -0.015)
    """
    w = 2 * np.pi * bandwidth_hz
    q = np.atleast_2d(np.asarray(q, float))
    q_hat, v_hat = q[:, 0].copy(), np.zeros(q.shape[0])
    V, A = np.zeros_like(q), np.zeros_like(q)
    for k in range(q.shape[1]):
        a = w * w * (q[:, k] - q_hat) - 2 * w * v_hat
        v_hat = v_hat + h * a
        q_hat = q_hat + h * v_hat
        V[:, k], A[:, k] = v_hat, a
    return V, A


class EncoderDifferentiator(LeafSystem):
    """See the module docstring; ``bandwidth`` ω_c [rad/s], ``period`` [s]."""

    def __init__(self, n: int, period: float, bandwidth: float):
        super().__init__()
        if not period > 0 or not bandwidth > 0:
            raise ValueError("EncoderDifferentiator: period and bandwidth must be positive")
        if bandwidth * period > 0.5:
            raise ValueError(
                f"EncoderDifferentiator: bandwidth·period = {bandwidth * period:.3g} > 0.5 "
                "is too close to the sampling rate"
            )
        self._n, self._h, self._w = int(n), float(period), float(bandwidth)
        self._q = self.DeclareVectorInputPort("joint_position", self._n)
        self._state = self.DeclareDiscreteState(3 * self._n)  # q̂, v̂, â
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(self._h, 0.0, self._update)
        n = self._n
        self.DeclareVectorOutputPort(
            "joint_velocity", n, lambda c, o: o.SetFromVector(self._x(c)[n : 2 * n]), {self.xd_ticket()}
        )
        self.DeclareVectorOutputPort(
            "joint_acceleration", n, lambda c, o: o.SetFromVector(self._x(c)[2 * n :]), {self.xd_ticket()}
        )

    def _x(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).get_value()

    def _initialize(self, context, state) -> None:
        state.get_mutable_vector(self._state).SetFromVector(
            np.concatenate([self._q.Eval(context), np.zeros(2 * self._n)])
        )

    def _update(self, context, state) -> None:
        n, h, w = self._n, self._h, self._w
        x = self._x(context)
        q_hat, v_hat = x[:n], x[n : 2 * n]
        a = w * w * (self._q.Eval(context) - q_hat) - 2 * w * v_hat
        v_new = v_hat + h * a
        state.get_mutable_vector(self._state).SetFromVector(np.concatenate([q_hat + h * v_new, v_new, a]))
