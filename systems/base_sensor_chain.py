"""What a base sensor's chain is: the interface of the sensor side of the plug-in registry.

``BaseSensor`` is subclassed once per mount type, and the subclass is registered in ``systems/base_sensors.py``'s
``BASE_SENSORS``; ``SensorReading`` is what its ``add`` puts in a diagram.

Examples:
    >>> from basesense.systems.base_sensor_chain import BaseSensor
    >>> BaseSensor().sensing_point(None).tolist()
    [0.0, 0.0, 0.0]
"""

from dataclasses import dataclass

import numpy as np

from basesense.plants.validation import ConfigError


@dataclass
class SensorReading:
    """What a sensor chain added to a diagram.

    Attributes:
        measured: Output port of the measured base wrench: h_B,red (f_Bz [N], M_Bx, M_By [N·m]) about Bs for a
            reduced sensor, F_Bo_B [τ (N·m); f (N)] for a full one.
        valid: Output port (1): 1 while every channel is live and unsaturated.
    """

    measured: object
    valid: object


class BaseSensor:
    """One base sensor's chain (subclass per mount type; register it in ``BASE_SENSORS``).

    Attributes:
        mount_type: The mount config type it reads (``plants/mounts.py``).
        source_type: Its wrench source config type (``systems/wrench_sources.py``): the settings of its own
            electronics an estimate reads it with.
        reduced: True: it reads h_B,red = (f_Bz, M_Bx, M_By) about ``sensing_point``; False: the full wrench.
        calibration: The sensor's name in ``systems/calibration.py``'s identification (eqs. 8/14/17), or None.
        no_calibration: Why there is none (when ``calibration`` is None).
    """

    mount_type: type | None = None
    source_type: type | None = None
    reduced: bool = False
    calibration: str | None = None
    no_calibration: str = ""

    @property
    def offline_reading(self) -> bool:
        """Whether the sensor gives a noise-free reading from logged truth (it implements ``truth_reading``)."""
        return type(self).truth_reading is not BaseSensor.truth_reading

    def sensing_point(self, mount) -> np.ndarray:
        """p_BoBs_B [m]: the point the reading's moments are about, from Bo, in B (Bo for a full sensor)."""
        return np.zeros(3)

    def add(self, add, builder, station_system, station, source, calibration, model) -> SensorReading:
        """Adds the electronics and the reconstruction; ``add(name, system)`` adds a named system.

        Args:
            source: Its ``source_type`` config (the electronics' settings).
            calibration: An identified calibration (the sensor's own format), or None for the true one.
            model: The estimator's ``ArmModel``.
        """
        raise NotImplementedError

    def add_electronics(self, add, builder, station_system, source, period: float):
        """Adds the sensor's electronics alone (a calibration records their raw output): returns the ports
        (voltages [V], saturated flags). ``source`` is its ``source_type`` config (the electronics' settings)."""
        raise ConfigError(f"station.mount: the {type(self).__name__} has no raw electronics to record")

    def identified_calibration(self, source):
        """The identified calibration its ``source`` config holds (Gattringer's chain), in the sensor's own format
        (the reconstruction's), or None when it holds none.

        Raises:
            ConfigError: the sensor has no identification here.
        """
        raise ConfigError(
            f"chain: the {self.mount_type.KIND} sensor has no identified calibration here: {self.no_calibration}"
        )

    def quiet(self, mount):
        """The mount config with this sensor's own noise and quantization off (a linearization's operating
        point); the default: the mount as it is (its electronics' settings live elsewhere)."""
        return mount

    def truth_reading(self, mount, truth: dict) -> np.ndarray:
        """The noise-free reading (k x N) from logged ground truth (port name -> k x N array), through the
        sensor's own geometry (no electronics): what an ideal instance of this sensor would read."""
        raise NotImplementedError

    def add_bsc_reading(self, add, builder, station_system, station, model):
        """(port, rest): the full base wrench F_Bo_B [τ (N·m); f (N)] a BSC loop reads through this sensor's own
        chain, and what it reads with the arm at rest at its start pose; None (the default): the papers'
        reading, the top body's wrench on the sensing elements with the six-axis sensor's noise
        (``diagrams/scenarios/tracking.py``)."""
        return None
