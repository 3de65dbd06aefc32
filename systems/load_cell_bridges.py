"""Three PSD-S1 load cells as bridges: cell force -> sampled bridge voltage (Gattringer et al. 2021, Table 1).

Per cell i (compression f_w,i > 0, transverse force (f_tx, f_ty) on the cell):

    v_b,i = S V_ex (1 + g_i) (f_w,i + c_i · (f_tx, f_ty)) / F_rated + v_off,i      [V]

with S = 2 mV/V, V_ex = 10 V, F_rated = 300 kg · g0 (2942 N), hence 6.80 µV/N nominal.
The seeded true deviations from that nominal model, which calibration has to find:

- gain g_i ~ U(±gain_tolerance); the datasheet's ±0.004 mV/V on 2 mV/V is read as a
  ±0.2 % sensitivity tolerance (it is a calibration uncertainty, not a noise figure);
- zero offset v_off,i ~ U(±zero_balance·V_ex), zero_balance 0.02 mV/V (1 % FS) [EST];
- cross-sensitivity c_i of magnitude ``cross_sensitivity`` (1 % [EST], parameters.md
  §3.1: 0.5-2 %) in a seeded direction: unmodelled by eqs. (2)-(4), an honest error.

Noise is the channel's (``systems/bridge_electronics.py``): white, e_n over the
Nyquist band of the sampling period (σ = 1.8 µV = 0.26 N per sample at 400 µs with the
defaults), then amplifier and ADC. A cell loaded beyond its rating saturates: its
voltage is clamped at the rated output and its flag is 1 (as is an ADC clip).

Input ports:
    cell_forces: Per cell [f_w (compression), f_tx, f_ty], [N] (9), e.g. the station's
        ``true_cell_forces``.

Output ports (sampled and held every ``period``):
    cell_voltages: u_w1..u_w3, the readings at the bridges [V] (3).
    saturated: 1.0 per cell at or beyond its rating or clipped by the ADC (3).

Examples:
    >>> from basesense.systems.load_cell_bridges import LoadCellBridges, LoadCellBridgeConfig
    >>> bridges = LoadCellBridges(LoadCellBridgeConfig(seed=1), period=4e-4)
    >>> bridges.GetOutputPort("cell_voltages").size()
    3
"""

from dataclasses import dataclass, field

import numpy as np

from basesense.plants.mount_load_cells import PSD_S1_RATED_FORCE
from basesense.plants.validation import check_scalar
from basesense.systems.bridge_electronics import BridgeChannelConfig, SampledBridges


@dataclass
class LoadCellBridgeConfig:
    """The three load cells and their input channels.

    Attributes:
        supply_voltage: Bridge excitation V_ex [V].
        sensitivity: Rated output S [V/V] (2 mV/V).
        rated_force: Rated load per cell [N] (300 kg).
        resistance: Bridge resistance [Ω] (350 Ω; documents the Johnson-noise floor).
        gain_tolerance: Bound of the seeded per-cell gain deviation [-].
        zero_balance: Bound of the seeded per-cell zero offset [V/V].
        cross_sensitivity: Transverse sensitivity magnitude [-].
        seed: Seeds the sensor's true deviations (one seed = one physical sensor).
        noise_seed: Seeds the noise (vary it per run; keep ``seed`` for the same sensor).
        channel: Amplifier, noise and ADC.
    """

    supply_voltage: float = 10.0
    sensitivity: float = 2e-3
    rated_force: float = PSD_S1_RATED_FORCE
    resistance: float = 350.0
    gain_tolerance: float = 0.004e-3 / 2e-3
    zero_balance: float = 0.02e-3
    cross_sensitivity: float = 0.01
    seed: int = 0
    noise_seed: int = 0
    channel: BridgeChannelConfig = field(default_factory=BridgeChannelConfig)

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        for name in ("supply_voltage", "sensitivity", "rated_force", "resistance"):
            check_scalar(name, getattr(self, name), positive=True)
        for name in ("gain_tolerance", "zero_balance", "cross_sensitivity", "seed", "noise_seed"):
            check_scalar(name, getattr(self, name), nonnegative=True)
        self.channel.validate("channel.", channels=3)

    def volts_per_newton(self) -> float:
        """Nominal bridge output per newton [V/N]."""
        return self.sensitivity * self.supply_voltage / self.rated_force

    def true_deviations(self) -> dict:
        """The seeded per-cell truth: gain deviation g, offset v_off [V], cross-sensitivity c (3 x 2)."""
        rng = np.random.default_rng([int(self.seed), 101])
        g = rng.uniform(-self.gain_tolerance, self.gain_tolerance, 3)
        v_off = rng.uniform(-self.zero_balance, self.zero_balance, 3) * self.supply_voltage
        phi = rng.uniform(0, 2 * np.pi, 3)
        c = self.cross_sensitivity * np.column_stack([np.cos(phi), np.sin(phi)])
        return {"gain": g, "offset_v": v_off, "cross": c}

    def true_calibration(self) -> dict:
        """The k_wi [N/V], d_wi [N] of eq. (3) that invert the true (cross-free) cell model."""
        dev = self.true_deviations()
        k = 1.0 / (self.volts_per_newton() * (1 + dev["gain"]))
        return {"k_w": k, "d_w": -k * dev["offset_v"]}

    def bridge_voltages(self, cell_forces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Noise-free bridge outputs [V] (3) and over-rating flags for ``cell_forces`` (9 or 3 x 3)."""
        return self.bridge_model()(cell_forces)

    def bridge_model(self):
        """``bridge_voltages`` with the seeded truth drawn once: the function a sampled system calls per tick."""
        dev = self.true_deviations()
        cross, rated = dev["cross"], float(self.rated_force)
        gain, offset = self.volts_per_newton() * (1 + dev["gain"]), dev["offset_v"]

        def voltages(cell_forces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            f = np.asarray(cell_forces, float).reshape(3, 3)
            load = f[:, 0] + np.sum(cross * f[:, 1:], axis=1)
            over = np.abs(load) >= rated
            return gain * np.clip(load, -rated, rated) + offset, over

        return voltages


class LoadCellBridges(SampledBridges):
    """The three load-cell bridges sampled at ``period``; ports and model in the module docstring."""

    def __init__(self, config: LoadCellBridgeConfig, period: float):
        config.validate()
        super().__init__(
            "cell_forces", 9, "cell_voltages", 3, config.bridge_model(), config.channel, period, config.noise_seed, 202
        )
        self._config = config

    def config(self) -> LoadCellBridgeConfig:
        """The configuration (with the seeded truth)."""
        return self._config
