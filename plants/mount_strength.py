"""Static strength of a base sensor under the design load cases of Gattringer et al. 2021, Table 2.

A load case is the wrench the arm exerts on the sensor at Bo, in B: a downward force f_z and a moment M_x or M_y
(the table's 1500 N with 700 N·m; the text reads the 1500 N as the 120 kg arm's weight with a margin, and the
700 N·m as the arm stretched out horizontally, its weight at 0.5 m and 70 N at the EE 1.35 m out). Each moment is
taken with both signs.

- The four-spoke plate (``SpokePlateStress``): the hub's deflection under the load, K⁻¹ w at Co
  (``SpokePlateMountConfig.hub_stiffness_matrix``), gives each spoke's end displacements; beam theory then gives,
  at both ends of every spoke (the peaks of a beam loaded at its ends), the normal stress of the axial force and
  of the two bending moments and the torsional shear τ = T t / J (the thin-section bound). The von Mises stress
  √(σ² + 3τ²) takes the three normal stresses added at the worst corner together with the torsion's peak: a
  bound (the peaks sit at neighbouring points, not one), times a stress concentration factor at the spoke's
  narrowing.
- The load cells (``LoadCellLoads``): each cell's compression and transverse force (``cell_forces``) against its
  rating; an S-beam's transverse load is held below 10 % of its rating (parameters.md §3.1 [EST]).

Examples:
    >>> from basesense.plants.mount_spoke_plate import SpokePlateMountConfig
    >>> from basesense.plants.mount_strength import LOAD_CASES, SpokePlateStress
    >>> stress = SpokePlateStress(SpokePlateMountConfig(), LOAD_CASES)
    >>> bool(50e6 < stress.peak_von_mises < 500e6)
    True
"""

from dataclasses import dataclass

import numpy as np

from basesense.plants.mount_load_cells import LoadCellMountConfig, cell_forces
from basesense.plants.mount_spoke_plate import SpokePlateMountConfig
from basesense.plants.validation import ConfigError, check_vector


@dataclass
class LoadCase:
    """A static design load: the wrench the arm exerts on the sensor at Bo, in B.

    Attributes:
        name: A label.
        f_z: The downward force [N] (positive: compression of the sensor).
        M_x, M_y: The moments [N·m] (each also taken with the opposite sign).
    """

    name: str = "load case"
    f_z: float = 0.0
    M_x: float = 0.0
    M_y: float = 0.0

    def validate(self, prefix: str = "") -> None:
        """Raises ConfigError naming the first bad field."""
        check_vector(f"{prefix}f_z", [self.f_z, self.M_x, self.M_y], size=3)

    def wrenches_Bo_B(self) -> list[np.ndarray]:
        """The case's wrenches on the sensor at Bo, in B, [f (N); M (N·m)], each moment's sign both ways."""
        out = []
        for sign in (1.0, -1.0):
            w = np.array([0.0, 0.0, -self.f_z, sign * self.M_x, sign * self.M_y, 0.0])
            if not any(np.array_equal(w, v) for v in out):
                out.append(w)
        return out


#: Gattringer et al. 2021, Table 2.
LOAD_CASES = (
    LoadCase("weight", 1500.0),
    LoadCase("weight and M_x", 1500.0, M_x=700.0),
    LoadCase("weight and M_y", 1500.0, M_y=700.0),
)


def _at_point(w_Bo: np.ndarray, p_BoP_B: np.ndarray) -> np.ndarray:
    """The wrench [f; M] at Bo shifted to P (p_BoP_B from Bo): M_P = M_Bo - p_BoP × f."""
    f, M = w_Bo[:3], w_Bo[3:]
    return np.r_[f, M - np.cross(p_BoP_B, f)]


@dataclass
class SpokeStress:
    """Stresses at one end of one spoke [Pa]."""

    spoke: int
    end: str
    axial: float
    bending_out_of_plane: float
    bending_in_plane: float
    torsion_shear: float

    @property
    def von_mises(self) -> float:
        """√(σ² + 3τ²) with the normal stresses added at the worst corner [Pa]."""
        sigma = abs(self.axial) + abs(self.bending_out_of_plane) + abs(self.bending_in_plane)
        return float(np.sqrt(sigma**2 + 3.0 * self.torsion_shear**2))


def SpokeEndStresses(plate: SpokePlateMountConfig, w_Co: np.ndarray) -> list[SpokeStress]:
    """The stresses at both ends (hub, ring) of each spoke under the load ``w_Co`` on the hub at Co, in B,
    [f (N); M (N·m)] (beam theory, module docstring), without stress concentration."""
    x = np.linalg.solve(plate.hub_stiffness_matrix(), np.asarray(w_Co, float))
    E, G, L = plate.youngs_modulus, plate.shear_modulus, plate.spoke_length
    t, w = plate.thickness, plate.spoke_width
    out = []
    for i, T in enumerate(plate._spoke_transforms()):
        u, v, wz, th_x, th_y, th_z = T @ x
        slope_w = -th_y  # dw/dx' at the hub end (the spoke clamped at the ring)
        axial = E * (-u / L)
        torsion = G * t * th_x / L  # τ = T t / J with T = G J θx / L
        for end, xi in (("hub", 0.0), ("ring", 1.0)):
            n1, n2 = (-6 + 12 * xi) / L**2, (-4 + 6 * xi) / L
            curvature_w = n1 * wz + n2 * slope_w
            curvature_v = n1 * v + n2 * th_z
            out.append(SpokeStress(i, end, axial, E * 0.5 * t * curvature_w, E * 0.5 * w * curvature_v, torsion))
    return out


@dataclass
class SpokePlateStress:
    """The plate's peak stresses over a set of load cases.

    Attributes:
        plate: The plate.
        load_cases: The cases (``LOAD_CASES``).
        stress_concentration: K_t at the spoke's narrowing [-] (1: the beam's nominal stress).
    """

    plate: SpokePlateMountConfig
    load_cases: tuple
    stress_concentration: float = 1.0

    def __post_init__(self):
        if not self.stress_concentration >= 1.0:
            raise ConfigError(f"stress_concentration: {self.stress_concentration!r} must be >= 1")
        worst, where = 0.0, None
        for case in self.load_cases:
            for w in case.wrenches_Bo_B():
                for s in SpokeEndStresses(self.plate, _at_point(w, self.plate.p_BoCo_B())):
                    if s.von_mises > worst:
                        worst, where = s.von_mises, (case.name, s)
        #: The largest von Mises stress [Pa] (with K_t) and where: (load case, ``SpokeStress``).
        self.peak_von_mises = self.stress_concentration * worst
        self.peak_at = where


def SpokePlateStrainPerLoad(plate: SpokePlateMountConfig) -> np.ndarray:
    """The largest gauge strain per unit load [1/N, 1/(N·m)] for each component of the load on the hub at Co
    (f_x, f_y, f_z, M_x, M_y, M_z): the gauges' sensitivity to each."""
    strains = plate.gauge_strain_matrix() @ np.linalg.inv(plate.hub_stiffness_matrix())
    return np.max(np.abs(strains), axis=0)


@dataclass
class LoadCellLoads:
    """The cells' peak loads over a set of load cases, against their rating.

    Attributes:
        cells: The mount.
        load_cases: The cases (``LOAD_CASES``).
    """

    cells: LoadCellMountConfig
    load_cases: tuple

    def __post_init__(self):
        peak_c, peak_t, least_c = 0.0, 0.0, np.inf
        p = self.cells.p_BoCo_B()
        for case in self.load_cases:
            for w in case.wrenches_Bo_B():
                w_C = _at_point(w, p)
                # At rest the cells' elastic wrench on the plate balances the arm's: it is -w_C.
                forces = cell_forces(self.cells, -w_C[3:], -w_C[:3])
                peak_c = max(peak_c, float(np.max(forces[:, 0])))
                least_c = min(least_c, float(np.min(forces[:, 0])))
                peak_t = max(peak_t, float(np.max(np.hypot(forces[:, 1], forces[:, 2]))))
        #: The largest compression of a cell [N], the least (negative: a cell is pulled) [N], the largest
        #: transverse force [N].
        self.peak_compression, self.least_compression, self.peak_transverse = peak_c, least_c, peak_t

    @property
    def rating_fraction(self) -> float:
        """The largest cell load (compression or tension) over the rating [-]."""
        return max(self.peak_compression, -self.least_compression) / self.cells.rated_force
