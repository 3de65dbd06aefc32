"""The ideal mount: the arm's base welded to the world, its wrench read through the weld's reaction force.

No compliance and no sensing elements: ``true_base_wrench`` is exact. It stands for a rigid stand (the
iCub's) and for an ideal six-axis sensor.

Examples:
    >>> from basesense.plants.mount_ideal import IdealMountConfig
    >>> IdealMountConfig().validate()
"""

from dataclasses import dataclass
from typing import ClassVar


@dataclass
class IdealMountConfig:
    """A rigid weld read through its reaction force (no fields)."""

    #: The variant's name (``mount: ideal`` in YAML, ``--mount ideal``).
    KIND: ClassVar[str] = "ideal"
    #: No compliance: the arm's base is welded to the world.
    COMPLIANT: ClassVar[bool] = False

    def validate(self) -> None:
        """Nothing to check."""

    def sensing_outputs(self) -> dict:
        """No sensing elements."""
        return {}
