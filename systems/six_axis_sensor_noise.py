"""Measurement noise of a six-axis base force/torque sensor (the AMTI plate of the BSC papers).

Adds zero-mean Gaussian noise, white at the sampling rate, to the sensor's true wrench
[τ (N·m); f (N)]: sample k = round(t / period) gets row k (mod the table length) of a
table drawn once from ``seed``, so a run is repeatable and the noise is held between
ticks. A zero sigma passes the wrench through exactly (linearization, noise-free tests).

Default sigmas [EST]: 0.02 N·m and 0.1 N. The BSC 2000 paper reports "very low noise"
of its modified AMTI OR6-1000 (§3.1) without a figure; an OR6 channel of ±10 V on a
16-bit converter resolves ~0.03 N in f_z, and the noise-limited resolution is a few
counts (reference/parameters.md §3.4-3.5).

Input ports:
    wrench: True wrench [τ (N·m); f (N)] (6).

Output ports:
    measured_wrench: wrench + noise (6).

Examples:
    >>> from basesense.systems.six_axis_sensor_noise import SixAxisSensorNoise
    >>> noise = SixAxisSensorNoise(sigma=[0.02] * 3 + [0.1] * 3, period=1 / 300, seed=1)
    >>> noise.GetOutputPort("measured_wrench").size()
    6
"""

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

DEFAULT_SIGMA = [0.02, 0.02, 0.02, 0.1, 0.1, 0.1]
#: Rows in the noise table (at 300 Hz, 218 s before it repeats).
TABLE_LENGTH = 1 << 16


@TemplateSystem.define("SixAxisSensorNoise_", T_list=[float, AutoDiffXd])
def SixAxisSensorNoise_(T):
    class Impl(LeafSystem_[T]):
        """Gaussian noise sampled at ``period``; see the module docstring.

        Args:
            sigma: Standard deviation per component [N·m (3), N (3)].
            period: Sampling period [s].
            seed: Seeds the table.
        """

        def _construct(self, sigma, period, seed=0, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._sigma = np.asarray(sigma, dtype=float).ravel()
            self._period = float(period)
            self._seed = int(seed)
            if self._sigma.size != 6 or np.any(~(self._sigma >= 0)):
                raise ValueError("SixAxisSensorNoise: sigma needs 6 entries >= 0 [N·m, N·m, N·m, N, N, N]")
            if not self._period > 0:
                raise ValueError(f"SixAxisSensorNoise: period must be > 0, got {period}")
            rng = np.random.default_rng([self._seed, 6006])
            self._table = rng.standard_normal((TABLE_LENGTH, 6)) * self._sigma
            self._in = self.DeclareVectorInputPort("wrench", 6)
            self.DeclareVectorOutputPort("measured_wrench", 6, self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._sigma, other._period, other._seed, converter)

        def noise_at(self, t: float) -> np.ndarray:
            """The noise added at time t [s] (N·m, N)."""
            return self._table[int(np.floor(t / self._period + 0.5)) % TABLE_LENGTH]

        def _calc(self, context, output: BasicVector_[T]) -> None:
            F = self._in.Eval(context)
            if np.any(self._sigma > 0):
                t = context.get_time()
                F = F + self.noise_at(float(t if isinstance(t, float) else t.value()))
            output.SetFromVector(F)

    return Impl


SixAxisSensorNoise = SixAxisSensorNoise_[None]
