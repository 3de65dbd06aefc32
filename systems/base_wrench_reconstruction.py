"""Voltages -> reduced base wrench h_B,red = (f_Bz, M_Bx, M_By) with calibrated parameters.

Load cells: f_wi = k_wi u_wi + d_wi and h_B,red = Θ1 f_w (Gattringer et al. 2021, eqs.
2-4). Plate: h_B,red = S_m u_m - h_B,red,off (eq. 10). The output keeps the paper's order
(f_Bz [N], M_Bx [N·m], M_By [N·m]): the wrench the arm exerts on the sensor at Bo,
expressed in B (at rest f_Bz = -m g). Direct feedthrough (computed once per tick from the
sampled voltages). A sample with any faulty channel is invalid: ``valid`` = 0 and the
wrench is NaN, so that it cannot be used silently. A channel is faulty when it is saturated (its
flag), dead (a non-finite reading: a lost channel) or, with ``stuck_samples`` = N > 0 and a
``period``, stuck (the same reading N samples running: with the bridges' noise of about two ADC
steps per sample, a live channel repeats its code with probability ~0.2 per sample, 0.2^50 ≈ 1e-35
for N = 50; N = 0 switches this off, as it must be for noise-free channels).

Input ports:
    voltages: Bridge readings [V] (3 for load cells, 4 for the plate).
    saturated: Per-channel saturation flags (same size); unconnected means none.

Output ports:
    h_B_red: (f_Bz, M_Bx, M_By) [N, N·m, N·m] (3), NaN when invalid.
    valid: 1.0 when every channel is in range, else 0.0.
    channel_fault: 1.0 per channel that is saturated, dead or stuck (3 or 4); with a ``period``, latched: the
        channels found faulty at any tick so far, a state port (its log costs no Python callback per tick).

Examples:
    >>> import numpy as np
    >>> from basesense.systems.base_wrench_reconstruction import BaseWrenchReconstruction
    >>> theta1 = np.array([[-1.0, -1, -1], [0, -0.15, 0.15], [0.2, -0.1, -0.1]])
    >>> rec = BaseWrenchReconstruction.ForLoadCells(np.full(3, 1.47e5), np.zeros(3), theta1)
    >>> ctx = rec.CreateDefaultContext()
    >>> _ = rec.GetInputPort("voltages").FixValue(ctx, np.full(3, 2.7e-3))
    >>> round(float(rec.GetOutputPort("h_B_red").Eval(ctx)[0]), 1)
    -1190.7
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from basesense.systems.calibration import PlateCalibration, SensorCalibration


class BaseWrenchReconstruction(LeafSystem):
    """Affine map voltages -> h_B,red: h = A u + b, with A (3 x n) and b (3) from a calibration."""

    def __init__(self, A: np.ndarray, b: np.ndarray, sensor: str, stuck_samples: int = 0, period: float = 0.0):
        super().__init__()
        self._A = np.asarray(A, float)
        self._b = np.asarray(b, float).ravel()
        if self._A.shape[0] != 3 or self._b.size != 3 or not np.all(np.isfinite(self._A)):
            raise ValueError("BaseWrenchReconstruction: need a finite 3 x n map and a 3-vector offset")
        if not np.all(np.isfinite(self._b)):
            raise ValueError(f"BaseWrenchReconstruction: the offsets must be finite, got {self._b.tolist()}")
        if not isinstance(stuck_samples, int) or stuck_samples < 0:
            raise ValueError(f"BaseWrenchReconstruction: stuck_samples {stuck_samples!r} must be an integer >= 0")
        if stuck_samples > 0 and not period > 0:
            raise ValueError("BaseWrenchReconstruction: stuck detection (stuck_samples > 0) needs a period > 0 [s]")
        n = self._A.shape[1]
        self.sensor = sensor
        self.reads_faults_as_nan = True  # the stuck detector keeps a dead channel's NaN reading
        self._n, self._stuck_samples = n, stuck_samples
        self._u = self.DeclareVectorInputPort("voltages", n)
        self._sat = self.DeclareVectorInputPort("saturated", n)
        self._last = None
        if stuck_samples > 0:  # [last reading (n), samples it has repeated (n)]
            self._last = self.DeclareDiscreteState(np.full(2 * n, np.nan))
        self.DeclareVectorOutputPort("h_B_red", 3, self._calc_wrench)
        self.DeclareVectorOutputPort("valid", 1, self._calc_valid)
        if period > 0:  # one update per tick: the repeats counted, the faulty channels latched
            self._seen = self.DeclareDiscreteState(n)
            self.DeclarePeriodicDiscreteUpdateEvent(float(period), 0.0, self._update)
            self.DeclareStateOutputPort("channel_fault", self._seen)
        else:
            self.DeclareVectorOutputPort("channel_fault", n, self._calc_channel_fault)

    @classmethod
    def ForLoadCells(
        cls, k_w: np.ndarray, d_w: np.ndarray, theta1: np.ndarray, *, stuck_samples: int = 0, period: float = 0.0
    ) -> "BaseWrenchReconstruction":
        """Eqs. (2)-(4): gains k_w [N/V], offsets d_w [N], footprint Θ1; stuck detection as in ``__init__``."""
        theta1 = np.asarray(theta1, float)
        return cls(
            theta1 @ np.diag(np.asarray(k_w, float)),
            theta1 @ np.asarray(d_w, float),
            "load_cells",
            stuck_samples,
            period,
        )

    @classmethod
    def ForPlate(
        cls, S_m: np.ndarray, h_off: np.ndarray, stuck_samples: int = 0, *, period: float = 0.0
    ) -> "BaseWrenchReconstruction":
        """Eq. (10): sensor matrix S_m (3 x 4) [N/V, N·m/V], offsets h_B,red,off (3); stuck detection as in
        ``__init__``."""
        return cls(S_m, -np.asarray(h_off, float), "spoke_plate", stuck_samples, period)

    @classmethod
    def FromCalibration(cls, calibration: SensorCalibration, theta1: np.ndarray | None = None):
        """From ``basesense.systems.calibration.IdentifySensor``'s result."""
        p = calibration.fit.parameters
        if calibration.sensor == "load_cells":
            return cls.ForLoadCells(p[0:6:2], p[1:6:2], theta1)
        plate = PlateCalibration(p)
        return cls.ForPlate(plate["S_m"], plate["h_off"])

    def _update(self, context, discrete_state) -> None:
        seen = np.maximum(context.get_discrete_state(self._seen).get_value(), self._channel_faults(context))
        discrete_state.get_mutable_vector(self._seen).SetFromVector(seen)
        if self._last is not None:
            x = context.get_discrete_state(self._last).get_value()
            u = self._u.Eval(context)
            count = np.where(u == x[: self._n], x[self._n :] + 1.0, 0.0)
            discrete_state.get_mutable_vector(self._last).SetFromVector(np.r_[u, count])

    def _channel_faults(self, context) -> np.ndarray:
        bad = ~np.isfinite(self._u.Eval(context))
        if self._sat.HasValue(context):
            bad |= self._sat.Eval(context) > 0.5
        if self._stuck_samples > 0:
            bad |= context.get_discrete_state(self._last).get_value()[self._n :] >= self._stuck_samples
        return bad

    def _is_valid(self, context) -> bool:
        return not np.any(self._channel_faults(context))

    def _calc_channel_fault(self, context, output) -> None:
        output.SetFromVector(self._channel_faults(context).astype(float))

    def _calc_wrench(self, context, output) -> None:
        if not self._is_valid(context):
            output.SetFromVector(np.full(3, np.nan))
            return
        output.SetFromVector(self._A @ self._u.Eval(context) + self._b)

    def _calc_valid(self, context, output) -> None:
        output.SetFromVector([1.0 if self._is_valid(context) else 0.0])
