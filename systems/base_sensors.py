"""The base sensors' chains: the sensor side of the base-sensor plug-in registry.

``BASE_SENSORS`` maps each mount config type of ``plants/mounts.py`` to its ``BaseSensor``: how its sensing
elements' ground truth becomes a measured base wrench in a diagram (its electronics and its reconstruction),
whether that wrench is the reduced h_B,red = (f_Bz, M_Bx, M_By) about a point Bs or the full F_Bo_B, and
whether Gattringer's calibration (``systems/calibration.py``) identifies it, or why not. The estimate
(``systems/base_sensor_wrench_estimate.py``) and the scenarios ask this registry; nothing else looks at a
mount's kind. A mount without an entry (the ideal weld) has no sensor chain: its true wrench is read directly.

Examples:
    >>> from basesense.plants.mounts import ResolveMount
    >>> from basesense.systems.base_sensors import SensorFor
    >>> sensor = SensorFor(ResolveMount("load_cells"))
    >>> sensor.reduced, sensor.calibration
    (True, 'load_cells')
"""

import functools
import operator

import numpy as np
from pydrake.systems.primitives import ConstantVectorSource

from basesense.plants.mount_load_cells import LoadCellMountConfig
from basesense.plants.mount_six_axis import SixAxisMountConfig
from basesense.plants.mount_spoke_plate import SpokePlateMountConfig
from basesense.plants.mounts import MOUNT_TYPES, MountName
from basesense.plants.validation import ConfigError
from basesense.systems.base_sensor_chain import BaseSensor, SensorReading
from basesense.systems.base_wrench_reconstruction import BaseWrenchReconstruction
from basesense.systems.force_plate_sensor import ForcePlateSensor
from basesense.systems.load_cell_bridges import LoadCellBridges
from basesense.systems.six_axis_sensor_noise import SixAxisSensorNoise
from basesense.systems.strain_gauge_plate import PlateModelCalibration, StrainGaugePlate
from basesense.systems.wrench_sources import EeFtSource, LoadCellSource, SixAxisSource, SpokePlateSource


class LoadCellSensor(BaseSensor):
    """Three load cells through their bridges (``LoadCellBridges``) and eq. (2)'s reconstruction."""

    mount_type = LoadCellMountConfig
    source_type = LoadCellSource
    reduced = True
    calibration = "load_cells"

    def sensing_point(self, mount: LoadCellMountConfig) -> np.ndarray:
        return mount.p_BoBs_B()

    def add_electronics(self, add, builder, station_system, source: LoadCellSource, period: float):
        bridges = add("load_cell_bridges", LoadCellBridges(source.bridges, period))
        builder.Connect(station_system.GetOutputPort("true_cell_forces"), bridges.GetInputPort("cell_forces"))
        return bridges.GetOutputPort("cell_voltages"), bridges.GetOutputPort("saturated")

    def add(self, add, builder, station_system, station, source, calibration, model) -> SensorReading:
        h, mount = station.config.time_step, station.config.mount
        voltages, saturated = self.add_electronics(add, builder, station_system, source, h)
        cal = calibration or source.bridges.true_calibration()
        stuck = source.stuck_samples if source.bridges.channel.noise_density > 0 else 0
        rec = add(
            "reconstruction",
            BaseWrenchReconstruction.ForLoadCells(
                cal["k_w"], cal["d_w"], mount.theta1(), stuck_samples=stuck, period=h
            ),
        )
        builder.Connect(voltages, rec.GetInputPort("voltages"))
        builder.Connect(saturated, rec.GetInputPort("saturated"))
        return SensorReading(rec.GetOutputPort("h_B_red"), rec.GetOutputPort("valid"))

    def identified_calibration(self, source: LoadCellSource):
        return source.identified()

    def truth_reading(self, mount: LoadCellMountConfig, truth: dict) -> np.ndarray:
        cells = truth["true_cell_forces"].reshape(3, 3, -1)[:, 0, :]  # compressions
        return mount.theta1() @ cells - np.array([[-mount.top_mass * 9.81], [0.0], [0.0]])  # the plate's weight off


class SpokePlateSensor(BaseSensor):
    """The four-spoke plate's gauges through its half bridges (``StrainGaugePlate``) and eq. (10)."""

    mount_type = SpokePlateMountConfig
    source_type = SpokePlateSource
    reduced = True
    calibration = "spoke_plate"

    def sensing_point(self, mount: SpokePlateMountConfig) -> np.ndarray:
        return mount.p_BoBs_B()

    def identified_calibration(self, source: SpokePlateSource):
        return source.identified()

    def add_electronics(self, add, builder, station_system, source: SpokePlateSource, period: float):
        bridges = add("plate_bridges", StrainGaugePlate(source.bridges, period))
        builder.Connect(station_system.GetOutputPort("true_gauge_strains"), bridges.GetInputPort("gauge_strains"))
        return bridges.GetOutputPort("bridge_voltages"), bridges.GetOutputPort("saturated")

    def add(self, add, builder, station_system, station, source, calibration, model) -> SensorReading:
        h, mount = station.config.time_step, station.config.mount
        voltages, saturated = self.add_electronics(add, builder, station_system, source, h)
        cal = calibration or PlateModelCalibration(mount, source.bridges)
        stuck = source.stuck_samples if source.bridges.channel.noise_density > 0 else 0
        rec = add("reconstruction", BaseWrenchReconstruction.ForPlate(cal["S_m"], cal["h_off"], stuck, period=h))
        builder.Connect(voltages, rec.GetInputPort("voltages"))
        builder.Connect(saturated, rec.GetInputPort("saturated"))
        return SensorReading(rec.GetOutputPort("h_B_red"), rec.GetOutputPort("valid"))

    def truth_reading(self, mount: SpokePlateMountConfig, truth: dict) -> np.ndarray:
        # The exact model calibration of the default bridges on their noise-free output (S_m G ε: the offsets
        # cancel), less the hub's own weight, as the load cells' reading drops their plate's.
        gauges = SpokePlateSource().bridges
        G, _ = gauges.strain_to_bridge()
        reading = PlateModelCalibration(mount, gauges)["S_m"] @ G @ truth["true_gauge_strains"]
        return reading - np.array([[-mount.top_mass * 9.81], [0.0], [0.0]])


class SixAxisSensor(BaseSensor):
    """The six-axis sensor: the full wrench at Bo with its noise (``SixAxisSensorNoise``)."""

    no_calibration = (
        "the six-axis sensor comes calibrated (its own 6 x 6 matrix); Gattringer's identification "
        "is for the reduced sensors, load_cells and spoke_plate"
    )

    mount_type = SixAxisMountConfig
    source_type = SixAxisSource

    def add(self, add, builder, station_system, station, source, calibration, model) -> SensorReading:
        h = station.config.time_step
        noise = add("six_axis_noise", SixAxisSensorNoise(source.noise, h, source.noise_seed))
        builder.Connect(station_system.GetOutputPort("true_base_wrench"), noise.GetInputPort("wrench"))
        valid = add("six_axis_valid", ConstantVectorSource([1.0])).get_output_port()
        return SensorReading(noise.GetOutputPort("measured_wrench"), valid)

    def truth_reading(self, mount, truth: dict) -> np.ndarray:
        return truth["true_base_wrench"]


#: Mount config type -> its sensor chain (each chain names its ``mount_type``). A new base sensor adds its line here.
BASE_SENSORS = {
    sensor.mount_type: sensor
    for sensor in (
        LoadCellSensor(),
        SpokePlateSensor(),
        SixAxisSensor(),
        ForcePlateSensor(),
    )
}
#: Every wrench source config type (``systems/wrench_sources.py``): each base sensor's, then the ideal EE sensor's.
SOURCE_TYPES = (*(sensor.source_type for sensor in BASE_SENSORS.values()), EeFtSource)
#: The typed variant of a wrench source (``BaseSensorWrenchEstimateConfig.source``): the Union of ``SOURCE_TYPES``.
WrenchSourceConfig = functools.reduce(operator.or_, SOURCE_TYPES)
#: The wrench sources' names, in the order of ``SOURCE_TYPES``.
SOURCES = tuple(t.KIND for t in SOURCE_TYPES)


def SensorFor(mount, field: str = "station.mount") -> BaseSensor:
    """The sensor chain of a mount config.

    Raises:
        ConfigError: naming ``field``, when the mount has no sensor (the ideal weld).
    """
    sensor = BASE_SENSORS.get(type(mount))
    if sensor is None:
        kinds = ", ".join(t.KIND for t in BASE_SENSORS)
        raise ConfigError(f"{field}: the {MountName(mount)} mount has no base sensor (one of {kinds} has)")
    return sensor


def AddBscReading(builder, station_system, station, *, model):
    """(port, rest reading) of the full base wrench through the station mount's own sensor chain, where its
    sensor has one for BSC (``BaseSensor.add_bsc_reading``); None: the caller's six-axis reading."""
    sensor = BASE_SENSORS.get(type(station.config.mount))
    if sensor is None:
        return None
    return sensor.add_bsc_reading(
        lambda name, system: builder.AddNamedSystem(name, system), builder, station_system, station, model
    )


def QuietMount(mount):
    """The mount config with its sensor's own noise and quantization off (``BaseSensor.quiet``)."""
    sensor = BASE_SENSORS.get(type(mount))
    return mount if sensor is None else sensor.quiet(mount)


def HasSensor(mount) -> bool:
    """Whether the mount carries a base sensor (every mount but the ideal weld)."""
    return type(mount) in BASE_SENSORS


def ReadsFullWrench(mount) -> bool:
    """Whether what the station gives a controller at the base is the full wrench: a full sensor's reading or
    the ideal weld's reaction force (the BSC loops need all six components)."""
    return not HasSensor(mount) or not SensorFor(mount).reduced


def FullWrenchMounts() -> tuple[str, ...]:
    """The mounts' names whose reading is the full wrench (``ReadsFullWrench``), for messages."""
    return tuple(t.KIND for t in MOUNT_TYPES if ReadsFullWrench(t()))


def CheckSourceFitsMount(source, mount, field: str = "source") -> None:
    """ConfigError naming ``field`` unless ``source`` (a source config) is the EE sensor's or the one of this
    mount's sensor."""
    if not isinstance(source, SOURCE_TYPES):
        raise ConfigError(f"{field}: {type(source).__name__} is not one of {', '.join(SOURCES)}")
    sensor = BASE_SENSORS.get(type(mount))
    if IsBaseSource(source) and (sensor is None or not isinstance(source, sensor.source_type)):
        raise ConfigError(
            f"{field}: '{source.KIND}' reads the {source.KIND} mount, but station.mount is {MountName(mount)!r}"
        )


def SensorOfSource(source) -> BaseSensor:
    """The sensor chain a base wrench source (a source config) reads."""
    return next(sensor for sensor in BASE_SENSORS.values() if isinstance(source, sensor.source_type))


def IsBaseSource(source) -> bool:
    """Whether a wrench source (a source config) reads a base sensor."""
    return any(isinstance(source, sensor.source_type) for sensor in BASE_SENSORS.values())


def CalibrationName(mount, field: str = "sensor") -> str:
    """The name of the mount's sensor in ``systems/calibration.py``'s identification.

    Raises:
        ConfigError: naming ``field``, with the sensor's reason when it has no such calibration.
    """
    sensor = SensorFor(mount, field)
    if sensor.calibration is None:
        raise ConfigError(f"{field}: the {MountName(mount)} sensor has no calibration here: {sensor.no_calibration}")
    return sensor.calibration
