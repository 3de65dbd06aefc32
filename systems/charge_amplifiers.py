"""The force plate's charge amplifiers: eight channels, high-pass, ranged, reset, digitized.

Piezoelectric sensors give a charge proportional to the change of force; each charge amplifier integrates it
through a feedback capacitor that a resistor slowly discharges, so the output is the force through a first-
order high-pass of time constant τ, counted from the moment the amplifier leaves reset. Sampled every
``period`` h with the force held over the sample (exact for a held force):

    y[k] = e^(-h/τ) y[k-1] + F[k] - F[k-1],    V = y / range · V_fs

so a force change ΔF held from t0 reads ΔF e^(-(t - t0)/τ): the drift of a piezo plate under a static load,
and the reason a robot standing on one must be reset (zeroed) before use and read over times short against τ.
Before ``reset_time`` the amplifiers are in reset: y = 0 and ``operating`` is 0. A channel beyond ±V_fs is
clipped and flagged (the selected range is too small); then white noise of std ``noise`` and the digitizer's
quantization over ±V_fs.

Input port:
    piezo_forces: The sensors' forces (12), sensor 1 [fx, fy, fz], ..., sensor 4 [N] (the station's
        ``true_piezo_forces``); the plate's wiring sums them into the eight channels (``ChannelMatrix``).

Output ports (held from the last sample):
    channel_voltages: fx12, fx34, fy14, fy23, fz1..fz4 [V] (8).
    saturated: 1 per channel clipped at full scale (8).
    operating: 1 once the amplifiers left reset (1).

Examples:
    >>> from basesense.plants.mount_force_plate import ChargeAmplifierConfig
    >>> from basesense.systems.charge_amplifiers import ChargeAmplifiers
    >>> ChargeAmplifiers(ChargeAmplifierConfig(), period=4e-4).GetOutputPort("channel_voltages").size()
    8
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from basesense.plants.mount_force_plate import ChannelMatrix, ChargeAmplifierConfig


class ChargeAmplifiers(LeafSystem):
    """Eight charge amplifiers of a four-sensor force plate (module docstring), sampled every ``period`` [s]."""

    def __init__(self, config: ChargeAmplifierConfig, period: float):
        super().__init__()
        config.validate()
        if not (np.isfinite(period) and period > 0):
            raise ValueError(f"ChargeAmplifiers: period {period!r} must be > 0 [s]")
        self._config, self._h = config, float(period)
        self._S = ChannelMatrix()
        self._decay = float(np.exp(-self._h / config.time_constant))
        self._ranges = config.channel_ranges()
        self._lsb = 2 * config.full_scale_voltage / 2**config.adc_bits if config.adc_bits else 0.0
        self._rng = np.random.default_rng([int(config.seed), 5070])
        self._forces = self.DeclareVectorInputPort("piezo_forces", 12)
        # [y (8) N: the high-passed channel forces; F_prev (8) N; V (8); saturated (8); operating (1); primed (1):
        # F_prev holds a sample]. Out of reset at the start (reset_time 0), the amplifiers operate from t = 0 on.
        x0 = np.zeros(34)
        x0[32] = 1.0 if config.reset_time <= 0 else 0.0
        self._state = self.DeclareDiscreteState(BasicVector(x0))
        self.DeclarePeriodicDiscreteUpdateEvent(self._h, 0.0, self._update)
        self.DeclareVectorOutputPort("channel_voltages", 8, lambda c, o: o.SetFromVector(self._x(c)[16:24]))
        self.DeclareVectorOutputPort("saturated", 8, lambda c, o: o.SetFromVector(self._x(c)[24:32]))
        self.DeclareVectorOutputPort("operating", 1, lambda c, o: o.SetFromVector(self._x(c)[32:33]))

    def _x(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).get_value()

    def _update(self, context, discrete_state) -> None:
        x = self._x(context)
        F = self._S @ self._forces.Eval(context)
        operating = context.get_time() >= self._config.reset_time - 0.5 * self._h
        if operating and x[33] > 0.5:
            y = self._decay * x[0:8] + F - x[8:16]
        else:  # in reset, or the first sample: the output starts from zero at the present force
            y = np.zeros(8)
        fs = self._config.full_scale_voltage
        V = y / self._ranges * fs
        saturated = (np.abs(V) > fs) | ~np.isfinite(V)
        V = np.clip(V, -fs, fs)
        if self._config.noise > 0:
            V = V + self._rng.normal(0.0, self._config.noise, 8)
        if self._lsb > 0:
            V = np.clip(np.round(V / self._lsb) * self._lsb, -fs, fs)
        if not operating:
            V = np.zeros(8)
        discrete_state.get_mutable_vector(self._state).SetFromVector(
            np.r_[y, F, V, saturated.astype(float), float(operating), float(operating)]
        )
