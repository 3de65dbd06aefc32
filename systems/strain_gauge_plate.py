"""The four-spoke plate's eight strain gauges as four half bridges (Gattringer et al. 2021, §3.2, eq. 9).

Bridge i takes the top and bottom gauge of spoke i (HBM 1-DY11-3/350: 350 Ω, gauge
factor k ≈ 2) as the two active arms of a half bridge, so bending (ε_top = -ε_bottom)
adds and the axial strain common to both cancels:

    v_b,i / V_ex = (k_top,i ε_top,i - k_bot,i ε_bot,i) / 4 + o_i      (small-signal)

The seeded per-bridge mismatch calibration has to absorb: each gauge's factor differs
from k by U(±gauge_factor_tolerance) (1 %), and the completion resistors' mismatch gives a
zero offset o_i ~ U(±resistor_tolerance/4) [V/V] (0.35 % resistors: up to 0.9 mV/V,
comparable with the 0.9 mV/V of a 700 N·m base moment). Noise, amplifier and ADC are the
channel's (``systems/bridge_electronics.py``). A gauge beyond ``strain_limit`` or an ADC
clip sets the bridge's saturated flag.

Input ports:
    gauge_strains: Eight surface strains [-], spoke 1 top, spoke 1 bottom, ..., spoke 4
        bottom (the station's ``true_gauge_strains``).

Output ports (sampled and held every ``period``):
    bridge_voltages: u_m1..u_m4, readings at the bridges [V] (4).
    saturated: 1.0 per bridge with a gauge over its limit or an ADC clip (4).

Examples:
    >>> from basesense.systems.strain_gauge_plate import StrainGaugePlate, StrainGaugePlateConfig
    >>> plate = StrainGaugePlate(StrainGaugePlateConfig(seed=2), period=4e-4)
    >>> plate.GetOutputPort("bridge_voltages").size()
    4
"""

from dataclasses import dataclass, field

import numpy as np

from basesense.plants.validation import check_scalar
from basesense.systems.bridge_electronics import BridgeChannelConfig, SampledBridges


@dataclass
class StrainGaugePlateConfig:
    """The plate's four bridges and their input channels.

    Attributes:
        supply_voltage: Bridge excitation V_ex [V].
        gauge_factor: Nominal k [-].
        resistance: Gauge resistance [Ω].
        gauge_factor_tolerance: Bound of each gauge's seeded factor deviation [-].
        resistor_tolerance: Bound of the completion-resistor mismatch [-].
        strain_limit: Largest strain a gauge measures [-] (3000 µε [EST]).
        seed: Seeds the true mismatch (one seed = one physical plate).
        noise_seed: Seeds the noise (vary it per run; keep ``seed`` for the same plate).
        channel: Amplifier, noise and ADC.
    """

    supply_voltage: float = 10.0
    gauge_factor: float = 2.0
    resistance: float = 350.0
    gauge_factor_tolerance: float = 0.01
    resistor_tolerance: float = 0.0035
    strain_limit: float = 3e-3
    seed: int = 0
    noise_seed: int = 0
    channel: BridgeChannelConfig = field(default_factory=BridgeChannelConfig)

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        for name in ("supply_voltage", "gauge_factor", "resistance", "strain_limit"):
            check_scalar(name, getattr(self, name), positive=True)
        for name in ("gauge_factor_tolerance", "resistor_tolerance", "seed", "noise_seed"):
            check_scalar(name, getattr(self, name), nonnegative=True)
        self.channel.validate("channel.", channels=4)

    def true_deviations(self) -> dict:
        """Seeded truth: gauge factors (4 x 2: top, bottom) and bridge offsets [V/V] (4)."""
        rng = np.random.default_rng([int(self.seed), 303])
        k = self.gauge_factor * (1 + rng.uniform(-self.gauge_factor_tolerance, self.gauge_factor_tolerance, (4, 2)))
        offset = rng.uniform(-self.resistor_tolerance, self.resistor_tolerance, 4) / 4
        return {"gauge_factors": k, "offset": offset}

    def strain_to_bridge(self) -> tuple[np.ndarray, np.ndarray]:
        """(G (4 x 8) [V per unit strain], offsets (4) [V]): noise-free v_b = G ε + offsets."""
        dev = self.true_deviations()
        G = np.zeros((4, 8))
        for i in range(4):
            G[i, 2 * i] = dev["gauge_factors"][i, 0] / 4
            G[i, 2 * i + 1] = -dev["gauge_factors"][i, 1] / 4
        return self.supply_voltage * G, self.supply_voltage * dev["offset"]

    def bridge_voltages(self, strains: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Noise-free bridge outputs [V] (4) and over-limit flags for eight strains."""
        eps = np.asarray(strains, float).ravel()
        G, off = self.strain_to_bridge()
        over = np.any(np.abs(eps.reshape(4, 2)) > self.strain_limit, axis=1)
        return G @ eps + off, over


class StrainGaugePlate(SampledBridges):
    """The plate's four bridges sampled at ``period``; ports and model in the module docstring."""

    def __init__(self, config: StrainGaugePlateConfig, period: float):
        config.validate()
        super().__init__(
            "gauge_strains",
            8,
            "bridge_voltages",
            4,
            config.bridge_voltages,
            config.channel,
            period,
            config.noise_seed,
            404,
        )
        self._config = config

    def config(self) -> StrainGaugePlateConfig:
        """The configuration (with the seeded truth)."""
        return self._config


def PlateModelCalibration(plate, gauges: StrainGaugePlateConfig) -> dict:
    """The S_m (3x4) [N/V, N·m/V] and h_B,red,off (3) [N, N·m] of eqs. (10)-(14) that invert this plate's
    quasi-static bridge model exactly: what a perfect calibration of the plate would identify.

    The bridges see u = G E K⁻¹ w_C + o (``gauge_strain_matrix`` E, ``hub_stiffness_matrix`` K at the
    elastic centre Co, the seeded G and offsets o of ``strain_to_bridge``), with the wrench at Co
    w_C = (f, M_Bo + p_CoBo × f). S_m is the least-squares inverse of the columns of (f_Bz, M_Bx, M_By);
    the lateral force's moment about Co (4 mm below Bo) and the in-plane components it cannot see are the
    plate's own cross-talk, left in as a calibration on gravity data would.

    Args:
        plate: The mount's geometry (``basesense.plants.mount_spoke_plate.SpokePlateMountConfig``).
        gauges: The bridges (``seed`` = the physical plate).
    """
    G, off = gauges.strain_to_bridge()
    K = plate.hub_stiffness_matrix()
    A = G @ plate.gauge_strain_matrix() @ np.linalg.inv(K)  # 4 x 6 on w_C = (f, M_C)
    # (f_Bz, M_Bx, M_By) at Bo: f_z moves no moment between Bo and Co (both on the z axis).
    A_red = A[:, [2, 3, 4]]
    S_m = np.linalg.pinv(A_red)
    return {"S_m": S_m, "h_off": S_m @ off}
