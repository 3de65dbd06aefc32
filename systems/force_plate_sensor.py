"""The piezoelectric force plate's sensor chain (the plug-in of ``plants/mount_force_plate.py``).

The station's ``true_piezo_forces`` through the charge amplifiers (``ChargeAmplifiers``: drift, range, reset,
noise, digitizer) and Kistler's formulae (``ForcePlateReconstruction``) give the full base wrench F_Bo_B. The
amplifiers leave reset with the arm at rest at its start pose, so the chain adds what the estimator's arm model
says the base carried then (``ArmModel.base_wrench(q0)``); a tare at rest removes what the model gets wrong.
No calibration here: a piezo plate comes factory-calibrated (each channel's sensitivity, a, b and az0 on its
calibration sheet), and Gattringer's identification (``systems/calibration.py``) is for the reduced
strain-gauge sensors.

Examples:
    >>> from basesense.plants.mounts import ResolveMount
    >>> from basesense.systems.base_sensors import SensorFor
    >>> SensorFor(ResolveMount("force_plate")).reduced
    False
"""

import copy
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from basesense.plants.mount_force_plate import ChannelMatrix, ForcePlateMountConfig, PlateFormulae
from basesense.systems.base_sensor_chain import BaseSensor, SensorReading
from basesense.systems.charge_amplifiers import ChargeAmplifiers
from basesense.systems.force_plate_reconstruction import ForcePlateReconstruction


@dataclass
class ForcePlateSource:
    """The force plate as a wrench source: no settings of its own (its charge amplifiers come with the plate,
    ``mount.amplifier``, as a Kistler plate ships with its amplifiers)."""

    KIND: ClassVar[str] = "force_plate"

    def validate(self) -> None:
        """Nothing to check (the amplifiers are checked with the mount)."""


class ForcePlateSensor(BaseSensor):
    """Four three-axis piezo sensors, eight charge amplifiers, Kistler's formulae: the full wrench at Bo."""

    mount_type = ForcePlateMountConfig
    source_type = ForcePlateSource
    reduced = False
    no_calibration = (
        "a piezo force plate comes factory-calibrated (channel sensitivities, a, b, az0 on its "
        "sheet); Gattringer's identification is for the reduced sensors, load_cells and spoke_plate"
    )

    def _chain(self, add, builder, station_system, station, model):
        """(reconstruction, the offset at reset [τ (N·m); f (N)])."""
        plate, h = station.config.mount, station.config.time_step
        amps = add("charge_amplifiers", ChargeAmplifiers(plate.amplifier, h))
        builder.Connect(station_system.GetOutputPort("true_piezo_forces"), amps.GetInputPort("piezo_forces"))
        offset = model.base_wrench(np.asarray(station.config.q0, float))  # the arm at rest when reset
        rec = add("reconstruction", ForcePlateReconstruction(plate, offset))
        for name in ("channel_voltages", "saturated", "operating"):
            builder.Connect(amps.GetOutputPort(name), rec.GetInputPort(name))
        return rec, offset

    def add(self, add, builder, station_system, station, source, calibration, model) -> SensorReading:
        rec, _ = self._chain(add, builder, station_system, station, model)
        return SensorReading(rec.GetOutputPort("F_Bo_B"), rec.GetOutputPort("valid"))

    def add_bsc_reading(self, add, builder, station_system, station, model):
        rec, offset = self._chain(add, builder, station_system, station, model)
        return rec.GetOutputPort("F_Bo_B"), offset

    def quiet(self, mount: ForcePlateMountConfig) -> ForcePlateMountConfig:
        quiet = copy.deepcopy(mount)
        quiet.amplifier.noise, quiet.amplifier.adc_bits = 0.0, 0
        return quiet

    def truth_reading(self, mount: ForcePlateMountConfig, truth: dict) -> np.ndarray:
        wrench = PlateFormulae(mount.a, mount.b, mount.sensor_depth) @ ChannelMatrix() @ truth["true_piezo_forces"]
        return wrench - np.array([[0.0], [0.0], [0.0], [0.0], [0.0], [-mount.top_mass * 9.81]])  # the top plate off
