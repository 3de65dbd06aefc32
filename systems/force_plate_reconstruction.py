"""The force plate's wrench from its eight channels: Kistler's force-plate formulae, then the reset's offset.

The channels' voltages become forces through each channel's range (V / V_fs · range), and the formulae of
``plants/mount_force_plate.py`` (``PlateFormulae``) give the wrench about Bo in Drake's order [τ; f]. A piezo
plate reads the change since its amplifiers left reset, so ``offset`` (the base wrench at that moment, e.g.
the arm model's static wrench at its start pose) is added to give the base wrench F_Bo_B, the arm's wrench on
the sensor at Bo in B. Direct feedthrough: the amplifiers' sample and hold is the only delay.

Input ports:
    channel_voltages: fx12, fx34, fy14, fy23, fz1..fz4 [V] (8).
    saturated: 1 per saturated channel (8).
    operating: 1 once the amplifiers left reset (1).

Output ports:
    F_Bo_B: The base wrench [τ (N·m); f (N)] at Bo in B (6).
    valid: 1 while the amplifiers operate and every channel is finite and unsaturated (1).
    channel_fault: 1 per channel that is saturated or not finite (8).

Examples:
    >>> from basesense.plants.mount_force_plate import ForcePlateMountConfig
    >>> from basesense.systems.force_plate_reconstruction import ForcePlateReconstruction
    >>> ForcePlateReconstruction(ForcePlateMountConfig()).GetOutputPort("F_Bo_B").size()
    6
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from basesense.plants.mount_force_plate import ForcePlateMountConfig, PlateFormulae


class ForcePlateReconstruction(LeafSystem):
    """F_Bo_B from the channel voltages (module docstring); ``offset`` [τ (N·m); f (N)] is the wrench at reset."""

    def __init__(self, plate: ForcePlateMountConfig, offset=None):
        super().__init__()
        plate.validate()
        amp = plate.amplifier
        self._K = PlateFormulae(plate.a, plate.b, plate.sensor_depth) @ np.diag(
            amp.channel_ranges() / amp.full_scale_voltage
        )
        self._offset = np.zeros(6) if offset is None else np.asarray(offset, float).reshape(6)
        self._u = self.DeclareVectorInputPort("channel_voltages", 8)
        self._sat = self.DeclareVectorInputPort("saturated", 8)
        self._on = self.DeclareVectorInputPort("operating", 1)
        self.DeclareVectorOutputPort("F_Bo_B", 6, self._calc_wrench)
        self.DeclareVectorOutputPort("valid", 1, self._calc_valid)
        self.DeclareVectorOutputPort("channel_fault", 8, self._calc_channel_fault)

    def _calc_wrench(self, context, output) -> None:
        output.SetFromVector(self._K @ self._u.Eval(context) + self._offset)

    def _faults(self, context) -> np.ndarray:
        return ~np.isfinite(self._u.Eval(context)) | (self._sat.Eval(context) > 0.5)

    def _calc_valid(self, context, output) -> None:
        ok = not np.any(self._faults(context)) and self._on.Eval(context)[0] > 0.5
        output.SetFromVector([1.0 if ok else 0.0])

    def _calc_channel_fault(self, context, output) -> None:
        output.SetFromVector(self._faults(context).astype(float))
