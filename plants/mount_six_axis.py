"""Six-axis base force/torque sensor (AMTI OR6 class) as a stiff compliant mount.

The BSC papers (Morel & Dubowsky 1996; the 2000 journal paper) mount the PUMA on an
AMTI OR6 six-axis plate. We model it as a stiff six-joint mount (see
``plants/compliant_mount.py``) whose structural modes with an arm on it lie at a few
hundred hertz, so that a loop closed through the sensor has a real oscillation limit.
Its readout is the full wrench at Bo in B.

Stiffness values are [EST]: AMTI does not publish them; they are chosen so that the
bare plate's vertical mode (top mass only) lies near the ~480 Hz quoted for an OR6-7,
and the PUMA on it rocks at ~240 Hz (TX90L: ~135 Hz). Damping ratio ≈ 2 % at 200 Hz.

Examples:
    >>> from basesense.plants.mount_six_axis import SixAxisMountConfig
    >>> SixAxisMountConfig().validate()
"""

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from basesense.plants.compliant_mount import MountStiffness
from basesense.plants.validation import check_scalar, check_vector


@dataclass
class SixAxisMountConfig:
    """Parameters of the six-axis base sensor mount.

    Attributes:
        translational_stiffness: Along x, y, z of B [N/m].
        rotational_stiffness: About x, y, z of B [N·m/rad].
        damping_beta: Stiffness-proportional damping [s].
        top_radius: Radius of the disc that gives the top body its inertia [m].
        top_mass: Mass of the sensor's top plate above the elastic elements [kg].
        elastic_centre_depth: Depth of the elastic centre below Bo (the top face) [m].
    """

    #: The variant's name (``mount: six_axis`` in YAML, ``--mount six_axis``).
    KIND: ClassVar[str] = "six_axis"
    #: A compliant mount (six joints at its elastic centre, ``plants/compliant_mount.py``).
    COMPLIANT: ClassVar[bool] = True

    translational_stiffness: list[float] = field(default_factory=lambda: [1.5e8, 1.5e8, 4.0e8])
    rotational_stiffness: list[float] = field(default_factory=lambda: [8.0e7, 8.0e7, 5.0e7])
    damping_beta: float = 3.2e-5
    top_mass: float = 6.0
    top_radius: float = 0.25
    elastic_centre_depth: float = 0.04

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        check_vector("mount.translational_stiffness", self.translational_stiffness, size=3, positive=True)
        check_vector("mount.rotational_stiffness", self.rotational_stiffness, size=3, positive=True)
        check_scalar("mount.damping_beta", self.damping_beta, nonnegative=True)
        check_scalar("mount.top_mass", self.top_mass, positive=True)
        check_scalar("mount.elastic_centre_depth", self.elastic_centre_depth, nonnegative=True)

    def stiffness(self) -> MountStiffness:
        """Diagonal stiffness at the elastic centre."""
        return MountStiffness(
            list(self.translational_stiffness),
            list(self.rotational_stiffness),
            self.damping_beta,
        )

    def p_BoCo_B(self) -> np.ndarray:
        """Elastic centre relative to Bo, in B [m]."""
        return np.array([0.0, 0.0, -self.elastic_centre_depth])

    def sensing_outputs(self) -> dict:
        """Ground-truth ports of the sensing elements: none (the sensor's reading is the full wrench,
        ``true_base_wrench``)."""
        return {}
