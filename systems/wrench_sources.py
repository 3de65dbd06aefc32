"""The wrench sources an estimate reads: typed config variants, one per base sensor, and the ideal EE sensor.

A wrench source is the sensor an estimate (``systems/base_sensor_wrench_estimate.py``) or a scenario reads, with
the settings of that sensor's own electronics and nothing else: the load cells' bridges, the plate's half
bridges, the six-axis sensor's noise. Each base sensor of ``systems/base_sensors.py`` names its source type
(``BaseSensor.source_type``); ``EeFtSource`` is the ideal EE force/torque sensor, and ``NoSensor`` (a scenario
without force feedback) is an alternative only where a scenario offers it (the insertion). In YAML a source is
chosen by its tag (``source: !LoadCellSource {bridges: {seed: 3}}``) or, at its defaults, by its kind's name
(``source: load_cells``, ``--sensor load_cells``, ``BaseSensorWrenchEstimateConfig(source="load_cells")``).

A config holding a source takes the name through ``plants/validation.py``'s ``KindShorthand``.

Examples:
    >>> from basesense.systems.base_sensor_wrench_estimate import BaseSensorWrenchEstimateConfig
    >>> config = BaseSensorWrenchEstimateConfig(source="load_cells")
    >>> config.source.bridges.seed, config.source.calibration
    (0, None)
"""

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from basesense.plants.validation import ConfigError, check_vector, field_prefix
from basesense.systems.calibration import PlateCalibration
from basesense.systems.load_cell_bridges import LoadCellBridgeConfig
from basesense.systems.six_axis_sensor_noise import DEFAULT_SIGMA
from basesense.systems.strain_gauge_plate import StrainGaugePlateConfig


@dataclass
class LoadCellCalibration:
    """The load cells' calibration identified by Gattringer's eq. 8 (``systems/calibration.py``).

    Attributes:
        k_w: Per-cell gains [N/V] (3).
        d_w: Per-cell offsets [N] (3).
    """

    k_w: list[float] = field(default_factory=list)
    d_w: list[float] = field(default_factory=list)

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        check_vector("k_w", self.k_w, size=3, positive=True)
        check_vector("d_w", self.d_w, size=3)


class _BridgedSource:
    """What a source read through bridges checks: its bridges' config, the stuck detection, its calibration."""

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        with field_prefix("bridges."):
            self.bridges.validate()
        if isinstance(self.stuck_samples, bool) or not isinstance(self.stuck_samples, int) or self.stuck_samples < 0:
            raise ConfigError(f"stuck_samples: {self.stuck_samples!r} must be an integer >= 0 (0: no detection)")
        if self.calibration is not None:
            self._check_calibration()


@dataclass
class LoadCellSource(_BridgedSource):
    """The three load cells read through their bridges.

    Attributes:
        bridges: The cells' electronics (``seed`` = the physical sensor, ``noise_seed`` = the run's noise).
        stuck_samples: A channel whose reading repeats this many samples running is stuck (invalid;
            ``systems/base_wrench_reconstruction.py``); 0: no stuck detection. Off by itself on noise-free
            channels (``bridges.channel.noise_density`` 0), whose readings repeat by nature at rest.
        calibration: The cells' identified calibration (``LoadCellCalibration``): what an estimate of this source
            reconstructs with (``AddBaseSensorWrenchEstimate``); None: not identified (the sensor's true one).
    """

    KIND: ClassVar[str] = "load_cells"
    bridges: LoadCellBridgeConfig = field(default_factory=LoadCellBridgeConfig)
    stuck_samples: int = 50
    calibration: LoadCellCalibration | None = None

    def _check_calibration(self) -> None:
        with field_prefix("calibration."):
            self.calibration.validate()

    def identified(self) -> dict | None:
        """The identified calibration as the reconstruction takes it, {"k_w", "d_w"} (arrays), or None."""
        if self.calibration is None:
            return None
        return {"k_w": np.asarray(self.calibration.k_w, float), "d_w": np.asarray(self.calibration.d_w, float)}


@dataclass
class SpokePlateSource(_BridgedSource):
    """The four-spoke plate's eight gauges read through its four half bridges.

    Attributes:
        bridges: The plate's electronics (``seed`` = the physical plate, ``noise_seed`` = the run's noise).
        stuck_samples: As for ``LoadCellSource``.
        calibration: The plate's 15 parameters identified by eq. 14, in the order of ``systems/calibration.py``'s
            ``PLATE_NAMES`` (per row of (f_Bz, M_Bx, M_By) the four entries of S_m [N/V, N·m/V], then the row's
            offset [N, N·m]): what an estimate of this source reconstructs with; None: not identified (the plate's
            exact model inverse).
    """

    KIND: ClassVar[str] = "spoke_plate"
    bridges: StrainGaugePlateConfig = field(default_factory=StrainGaugePlateConfig)
    stuck_samples: int = 50
    calibration: list[float] | None = None

    def _check_calibration(self) -> None:
        if not isinstance(self.calibration, list):
            raise ConfigError(f"calibration: expected a list of 15 numbers (PLATE_NAMES), got {self.calibration!r}")
        check_vector("calibration", self.calibration, size=15)

    def identified(self) -> dict | None:
        """The identified calibration as the reconstruction takes it, {"S_m" (3 x 4), "h_off" (3)}, or None."""
        return None if self.calibration is None else PlateCalibration(self.calibration)


@dataclass
class SixAxisSource:
    """The six-axis base sensor's calibrated wrench at Bo with its noise (``SixAxisSensorNoise``).

    Attributes:
        noise: The noise std [N·m (3), N (3)].
        noise_seed: Seeds that noise.
    """

    KIND: ClassVar[str] = "six_axis"
    noise: list[float] = field(default_factory=lambda: list(DEFAULT_SIGMA))
    noise_seed: int = 0

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        check_vector("noise", self.noise, size=6, nonnegative=True)


@dataclass
class EeFtSource:
    """An ideal EE force/torque sensor: the true contact wrench at the TCP, passed on (no electronics)."""

    KIND: ClassVar[str] = "ee_ft"

    def validate(self) -> None:
        """Nothing to check."""


@dataclass
class NoSensor:
    """No force sensor: the scenario runs without force feedback (a stiff position loop)."""

    KIND: ClassVar[str] = "none"

    def validate(self) -> None:
        """Nothing to check."""
