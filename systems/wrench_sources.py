"""The wrench sources an estimate reads: typed config variants, one per base sensor, and the ideal EE sensor.

A wrench source is the sensor an estimate (``systems/base_sensor_wrench_estimate.py``) or a scenario reads, with
the settings of that sensor's own electronics and nothing else: the load cells' bridges, the plate's half
bridges, the six-axis sensor's noise. Each base sensor of ``systems/base_sensors.py`` names its source type
(``BaseSensor.source_type``); ``EeFtSource`` is the ideal EE force/torque sensor, and ``NoSensor`` (a scenario
without force feedback) is an alternative only where a scenario offers it (the insertion). In YAML a source is
chosen by its tag (``source: !LoadCellSource {bridges: {seed: 3}}``) or, at its defaults, by its kind's name
(``source: load_cells``, ``--sensor load_cells``, ``BaseSensorWrenchEstimateConfig(source="load_cells")``).

Example:
    >>> from basesense.systems.wrench_sources import LoadCellSource, ResolveSource, SIMPLE_SOURCES
    >>> ResolveSource("load_cells", SIMPLE_SOURCES).bridges.seed
    0
    >>> ResolveSource(LoadCellSource(stuck_samples=0), SIMPLE_SOURCES).stuck_samples
    0
"""

from dataclasses import dataclass, field
from typing import ClassVar

from basesense.plants.validation import ConfigError, check_vector, field_prefix, resolve_kind
from basesense.systems.load_cell_bridges import LoadCellBridgeConfig
from basesense.systems.six_axis_sensor_noise import DEFAULT_SIGMA
from basesense.systems.strain_gauge_plate import StrainGaugePlateConfig


class _BridgedSource:
    """What a source read through bridges checks: its bridges' config, then the stuck detection."""

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        with field_prefix("bridges."):
            self.bridges.validate()
        if isinstance(self.stuck_samples, bool) or not isinstance(self.stuck_samples, int) or self.stuck_samples < 0:
            raise ConfigError(f"stuck_samples: {self.stuck_samples!r} must be an integer >= 0 (0: no detection)")


@dataclass
class LoadCellSource(_BridgedSource):
    """The three load cells read through their bridges.

    Attributes:
        bridges: The cells' electronics (``seed`` = the physical sensor, ``noise_seed`` = the run's noise).
        stuck_samples: A channel whose reading repeats this many samples running is stuck (invalid;
            ``systems/base_wrench_reconstruction.py``); 0: no stuck detection. Off by itself on noise-free
            channels (``bridges.channel.noise_density`` 0), whose readings repeat by nature at rest.
    """

    KIND: ClassVar[str] = "load_cells"
    bridges: LoadCellBridgeConfig = field(default_factory=LoadCellBridgeConfig)
    stuck_samples: int = 50


@dataclass
class SpokePlateSource(_BridgedSource):
    """The four-spoke plate's eight gauges read through its four half bridges.

    Attributes:
        bridges: The plate's electronics (``seed`` = the physical plate, ``noise_seed`` = the run's noise).
        stuck_samples: As for ``LoadCellSource``.
    """

    KIND: ClassVar[str] = "spoke_plate"
    bridges: StrainGaugePlateConfig = field(default_factory=StrainGaugePlateConfig)
    stuck_samples: int = 50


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


#: The built-in sources with a type of their own here (the force plate's is in ``systems/force_plate_sensor.py``;
#: every source of the estimate is ``systems/base_sensors.py``'s ``SOURCE_TYPES``).
SIMPLE_SOURCES = (LoadCellSource, SpokePlateSource, SixAxisSource, EeFtSource)


def ResolveSource(value, alternatives: tuple, field: str = "source"):
    """The source config for ``value``: one of ``alternatives`` (returned as is) or a kind's name (that
    alternative at its defaults).

    Raises:
        ConfigError: naming ``field`` and the known kinds.
    """
    return resolve_kind(field, value, alternatives)


def AssignSource(current, value, alternatives: tuple, field: str = "source"):
    """What a config stores when ``value`` is assigned to its source field holding ``current`` (call it from the
    config's ``__setattr__``): a kind's name gives that alternative at its defaults, or keeps ``current`` when
    it is of that kind already (selecting a kind keeps its settings); a source config is kept as is.

    Raises:
        ConfigError: naming ``field``, for a value that is none of ``alternatives``.
    """
    if isinstance(value, str) and getattr(current, "KIND", None) == value:
        return current
    return ResolveSource(value, alternatives, field)
