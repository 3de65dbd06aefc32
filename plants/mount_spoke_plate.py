"""Four-spoke 8 mm steel plate with eight strain gauges (Gattringer et al. 2021, §3.2).

Geometry [EST; the paper gives the thickness, not the outline]: a rigid hub of radius
``hub_radius`` carries the arm; four straight spokes of length ``spoke_length``, width
``spoke_width`` and thickness ``thickness`` run along +x, +y, -x, -y of B to an outer ring
that is bolted to the floor (clamped). Bo is the hub centre on the plate's top face; the
elastic centre Co is the hub centre at mid-thickness.

Compliance from beam theory (Euler-Bernoulli, documented here because it is the model):
each spoke is a 3D beam element clamped at the ring. Its hub-end stiffness in local axes
(x' radial, y' in-plane, z' vertical) is

    axial EA/L;  torsion GJ/L with J = β w t³, β = (1 - 0.63 t/w)/3;
    in-plane   [v, θz]: EIz [[12/L³, 6/L²], [6/L², 4/L]],  Iz = t w³/12;
    out-of-plane [w, θy]: EIy [[12/L³, -6/L²], [-6/L², 4/L]], Iy = w t³/12.

The hub is rigid: a hub twist (u, θ) at Co moves spoke end i by u + θ × r_i and turns it
by θ. Summing K_hub = Σ Tᵢᵀ Kᵢ Tᵢ over the four spokes gives a diagonal 6x6 stiffness at
Co (the four-fold symmetry cancels every coupling; ``stiffness()`` checks it).

Gauges: two per spoke (top and bottom face, on the spoke's centre line, at distance
``gauge_distance`` from the hub along it, the narrowing where bending strain peaks); the
pair forms one half bridge in the calibration (Gattringer §4). Surface strain is ε = ε_axial ∓ (t/2) w''(s), from
the Hermite shape functions of the element (exact within beam theory for end loads).

Examples:
    >>> from basesense.plants.mount_spoke_plate import SpokePlateMountConfig
    >>> k = SpokePlateMountConfig().stiffness()
    >>> bool(k.translational[2] > 1e6)
    True
"""

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from basesense.plants.compliant_mount import MountStiffness
from basesense.plants.spoke_plate_fe import SPOKE_ANGLES, PlateOutOfPlaneStiffness
from basesense.plants.validation import ConfigError, check_scalar

STEEL_YOUNGS_MODULUS = 210e9  # Pa
STEEL_SHEAR_MODULUS = 81e9  # Pa


@dataclass
class SpokePlateMountConfig:
    """Parameters of the four-spoke plate.

    Attributes:
        thickness: Plate thickness t [m] (8 mm in the paper).
        hub_radius: Radius of the rigid hub carrying the arm [m], [EST].
        spoke_length: Free length of each spoke, hub to ring [m], [EST].
        spoke_width: Width of each spoke [m], [EST].
        gauge_distance: Gauge section's distance from the hub along the spoke [m].
        youngs_modulus: E [Pa].
        shear_modulus: G [Pa].
        damping_beta: Stiffness-proportional damping [s].
        top_radius: Radius of the disc that gives the top body its inertia [m].
        top_mass: Mass of the hub and the adapter plate above it [kg], [EST].
    """

    #: The variant's name (``mount: spoke_plate`` in YAML, ``--mount spoke_plate``).
    KIND: ClassVar[str] = "spoke_plate"
    #: A compliant mount (six joints at its elastic centre, ``plants/compliant_mount.py``).
    COMPLIANT: ClassVar[bool] = True
    #: Where ``design_compliance`` comes from (reports name it).
    DESIGN_COMPLIANCE_SOURCE: ClassVar[str] = "the plate FE model"

    thickness: float = 0.008
    hub_radius: float = 0.12
    spoke_length: float = 0.12
    spoke_width: float = 0.05
    gauge_distance: float = 0.01
    youngs_modulus: float = STEEL_YOUNGS_MODULUS
    shear_modulus: float = STEEL_SHEAR_MODULUS
    damping_beta: float = 1.0e-3
    top_mass: float = 8.0
    top_radius: float = 0.15

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        for name in (
            "thickness",
            "hub_radius",
            "spoke_length",
            "spoke_width",
            "youngs_modulus",
            "shear_modulus",
            "top_mass",
        ):
            check_scalar(f"mount.{name}", getattr(self, name), positive=True)
        check_scalar("mount.damping_beta", self.damping_beta, nonnegative=True)
        check_scalar("mount.gauge_distance", self.gauge_distance, nonnegative=True)
        if self.gauge_distance >= self.spoke_length:
            raise ConfigError("mount.gauge_distance: must be shorter than spoke_length")
        if self.thickness >= self.spoke_width:
            raise ConfigError("mount.thickness: must be smaller than spoke_width")

    def p_BoCo_B(self) -> np.ndarray:
        """Elastic centre (hub centre at mid-thickness) relative to Bo, in B [m]."""
        return np.array([0.0, 0.0, -0.5 * self.thickness])

    def p_BoBs_B(self) -> np.ndarray:
        """The point Bs the gauges' reduced wrench (f_Bz, M_Bx, M_By) is about, from Bo, in B [m]: the hub's
        centre at mid-thickness, where the strains are computed (``gauge_strain_matrix``). A lateral force,
        carried in the plate's plane, has no lever arm there; about Bo it would have t/2 (a 1 % error at the
        insertion's height, kept out all the same)."""
        return self.p_BoCo_B()

    # -- beam model -----------------------------------------------------------------
    def _local_stiffness(self) -> np.ndarray:
        """6x6 hub-end stiffness of one spoke in local axes, order (u, v, w, θx, θy, θz)."""
        E, G, L = self.youngs_modulus, self.shear_modulus, self.spoke_length
        t, w = self.thickness, self.spoke_width
        A, Iy, Iz = w * t, w * t**3 / 12, t * w**3 / 12
        J = (1 - 0.63 * t / w) / 3 * w * t**3
        K = np.zeros((6, 6))
        K[0, 0] = E * A / L
        K[3, 3] = G * J / L
        K[np.ix_([1, 5], [1, 5])] = E * Iz * np.array([[12 / L**3, 6 / L**2], [6 / L**2, 4 / L]])
        K[np.ix_([2, 4], [2, 4])] = E * Iy * np.array([[12 / L**3, -6 / L**2], [-6 / L**2, 4 / L]])
        return K

    def _spoke_transforms(self) -> list[np.ndarray]:
        """T_i mapping the hub twist (u, θ) at Co, in B, to spoke i's local end DOFs."""
        out = []
        for a in SPOKE_ANGLES:
            R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
            r = self.hub_radius * R[:, 0]
            skew_r = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
            T = np.zeros((6, 6))
            T[:3, :3] = R.T
            T[:3, 3:] = -R.T @ skew_r
            T[3:, 3:] = R.T
            out.append(T)
        return out

    def hub_stiffness_matrix(self) -> np.ndarray:
        """Full 6x6 stiffness of the hub at Co in B, order (u_x, u_y, u_z, θx, θy, θz)."""
        K_loc = self._local_stiffness()
        return sum(T.T @ K_loc @ T for T in self._spoke_transforms())

    def stiffness(self) -> MountStiffness:
        """Diagonal stiffness at Co (checked: the full matrix is diagonal)."""
        K = self.hub_stiffness_matrix()
        d = np.diag(K)
        off = K - np.diag(d)
        scale = np.sqrt(np.outer(d, d))
        if np.max(np.abs(off) / scale) > 1e-9:
            raise ConfigError("mount: the plate's geometry gives a non-diagonal stiffness")
        return MountStiffness(list(d[:3]), list(d[3:]), self.damping_beta)

    def design_compliance(self) -> np.ndarray:
        """The designer's rotational compliance (1/k_rx, 1/k_ry) at Co [rad/(N·m)], from a computation that does
        not use ``stiffness()``: the plate FE model of the spokes (``plants/spoke_plate_fe.py``; 4.2 % below the
        beam model's at the defaults, mostly the plate's Poisson stiffening)."""
        return 1.0 / PlateOutOfPlaneStiffness(self)[1:]

    def sensing_outputs(self) -> dict:
        """Ground-truth ports of the sensing elements: ``true_gauge_strains`` (8) [-], a linear map of the hub's
        twist (the mount deflection) (``gauge_strain_matrix``)."""
        return {"true_gauge_strains": ("deflection", self.gauge_strain_matrix())}

    def gauge_strain_matrix(self) -> np.ndarray:
        """8x6 matrix mapping the hub twist (u, θ) at Co to the eight gauge strains [-].

        Row order: spoke 1 top, spoke 1 bottom, spoke 2 top, ... spoke 4 bottom.
        """
        L, t, s = self.spoke_length, self.thickness, self.gauge_distance
        xi = s / L
        n1 = (-6 + 12 * xi) / L**2
        n2 = (-4 + 6 * xi) / L
        rows = []
        for T in self._spoke_transforms():
            # Local end DOFs: u (axial), w (vertical), θy; dw/dx = -θy at the hub end.
            axial = -T[0] / L
            curvature = n1 * T[2] + n2 * (-T[4])
            rows.append(axial - 0.5 * t * curvature)
            rows.append(axial + 0.5 * t * curvature)
        return np.array(rows)
