"""Three vertical load cells under the robot's mounting plate (Gattringer et al. 2021).

Footprint of Gattringer Fig. 5: cell 1 at (l_B1, 0), cells 2 and 3 at (-l_B2, +b_B/2)
and (-l_B2, -b_B/2) in B, at depth ``cell_depth`` below Bo. With f_wi the compressive
force of cell i, eq. (2) gives f_Bz = -(f_w1 + f_w2 + f_w3),
M_Bx = (b_B/2)(f_w3 - f_w2), M_By = l_B1 f_w1 - l_B2 (f_w2 + f_w3): the wrench the arm
exerts on the sensor, as everywhere in this library.

Each cell is a PSD-S1 class S-beam (300 kg rated, ~0.3 mm at rated load, so
k_v ≈ 2942 N / 0.3 mm ≈ 9.8e6 N/m) with a weaker transverse path k_t [EST: 1e6 N/m, a tenth of
k_v. An S-beam measures along its axis through two bending flexures; across it the same
flexures bend sideways and its rod ends or mounting bolts add their own give, so a side load
meets a stiffness a few to a few tens of times below the axial one; no datasheet gives it. It
sets the base's lateral modes (9-12 Hz with the TX90L) and ~1 µm/N of the TCP's lateral
compliance; the insertion envelope's sensitivity to x0.3 and x3 is `basesense insert-sensitivity`'s table]. Three
identical cells make the plate's stiffness diagonal at their centroid (the elastic centre
Co, at cell depth): k_x = k_y = 3 k_t, k_z = 3 k_v, k_rx = k_v Σ y_i², k_ry = k_v Σ x_i²,
k_rz = k_t Σ (x_i² + y_i²), coordinates relative to Co (exact for small deflection).

Cell forces are read from the elastic wrench on the plate: the vertical ones are
statically determinate from (f_z, M_x, M_y) at Co; the transverse ones follow the
stiffness split of (f_x, f_y, M_z).

Examples:
    >>> from basesense.plants.mount_load_cells import LoadCellMountConfig
    >>> cfg = LoadCellMountConfig()
    >>> cfg.cell_positions_B().shape
    (3, 3)
"""

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from basesense.plants.compliant_mount import MountStiffness
from basesense.plants.validation import ConfigError, check_scalar

#: Rated capacity of a PSD-S1 cell: 300 kg [N].
PSD_S1_RATED_FORCE = 300.0 * 9.80665
#: Deflection at rated load [m], [EST].
PSD_S1_RATED_DEFLECTION = 0.3e-3


@dataclass
class LoadCellMountConfig:
    """Parameters of the three-load-cell mount.

    Attributes:
        b_B: Lateral distance between cells 2 and 3 [m] (Gattringer Fig. 5).
        l_B1: Distance of cell 1 in front of Bo along x of B [m].
        l_B2: Distance of cells 2 and 3 behind Bo along x of B [m].
        cell_depth: Depth of the cells' load points below Bo [m].
        vertical_stiffness: Each cell's axial stiffness [N/m].
        transverse_stiffness: Each cell's stiffness across its axis [N/m], [EST].
        rated_force: Each cell's rated capacity [N].
        rated_deflection: Each cell's deflection at rated load [m] as its datasheet gives it, the design
            compliance's source; None: the plant's own cells', ``rated_force / vertical_stiffness`` (the default
            cells are built from the datasheet's 0.3 mm; a design that changes the cells changes both).
        damping_beta: Stiffness-proportional damping [s].
        top_radius: Radius of the disc that gives the top body its inertia [m].
        top_mass: Mass of the mounting plate resting on the cells [kg].
    """

    #: The variant's name (``mount: load_cells`` in YAML, ``--mount load_cells``).
    KIND: ClassVar[str] = "load_cells"
    #: A compliant mount (six joints at its elastic centre, ``plants/compliant_mount.py``).
    COMPLIANT: ClassVar[bool] = True
    #: Where ``design_compliance`` comes from (reports name it).
    DESIGN_COMPLIANCE_SOURCE: ClassVar[str] = "the cells' datasheet deflection"

    b_B: float = 0.30
    l_B1: float = 0.20
    l_B2: float = 0.10
    cell_depth: float = 0.05
    vertical_stiffness: float = PSD_S1_RATED_FORCE / PSD_S1_RATED_DEFLECTION
    transverse_stiffness: float = 1.0e6
    rated_force: float = PSD_S1_RATED_FORCE
    rated_deflection: float | None = None
    damping_beta: float = 6.0e-4
    top_mass: float = 15.0
    top_radius: float = 0.25

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        for name in (
            "b_B",
            "l_B1",
            "l_B2",
            "vertical_stiffness",
            "transverse_stiffness",
            "rated_force",
            "top_mass",
        ):
            check_scalar(f"mount.{name}", getattr(self, name), positive=True)
        if self.rated_deflection is not None:
            check_scalar("mount.rated_deflection", self.rated_deflection, positive=True)
        check_scalar("mount.cell_depth", self.cell_depth, nonnegative=True)
        check_scalar("mount.damping_beta", self.damping_beta, nonnegative=True)
        if self.vertical_stiffness < self.transverse_stiffness:
            raise ConfigError("mount.transverse_stiffness: exceeds vertical_stiffness")

    def cell_positions_B(self) -> np.ndarray:
        """Load points of cells 1-3 relative to Bo, in B [m], one row per cell."""
        z = -self.cell_depth
        return np.array([[self.l_B1, 0.0, z], [-self.l_B2, 0.5 * self.b_B, z], [-self.l_B2, -0.5 * self.b_B, z]])

    def p_BoCo_B(self) -> np.ndarray:
        """Elastic centre (cell centroid at cell depth) relative to Bo, in B [m]."""
        return self.cell_positions_B().mean(axis=0)

    def p_BoBs_B(self) -> np.ndarray:
        """The point Bs the reduced wrench (f_Bz, M_Bx, M_By) of eq. (2) is about, from Bo, in B [m].

        Θ1 takes the cells' moments about the vertical through Bo; the cells carry the unmeasured transverse
        forces at their own depth, where those have no lever arm. So eq. (2) gives the moments about Bs, on
        that vertical at ``cell_depth`` below Bo: M_Bs = M_Bo + d ẑ × f (M_x - d f_y, M_y + d f_x). An EE
        solver that took them about Bo would read a lateral force at height z above Bo (z + d)/z times too
        high (1.14x at a TCP 0.35 m above Bo with d = 0.05 m; measured 1.13-1.14x, tests/test_building_blocks.py).
        """
        return np.array([0.0, 0.0, -self.cell_depth])

    def stiffness(self) -> MountStiffness:
        """Diagonal stiffness at the elastic centre."""
        r = self.cell_positions_B() - self.p_BoCo_B()
        kv, kt = self.vertical_stiffness, self.transverse_stiffness
        return MountStiffness(
            translational=[3 * kt, 3 * kt, 3 * kv],
            rotational=[kv * np.sum(r[:, 1] ** 2), kv * np.sum(r[:, 0] ** 2), kt * np.sum(r[:, 0] ** 2 + r[:, 1] ** 2)],
            beta=self.damping_beta,
        )

    def design_compliance(self) -> np.ndarray:
        """The designer's rotational compliance (1/k_rx, 1/k_ry) at Co [rad/(N·m)] from the cells' datasheet
        deflection at rated load (``rated_force / rated_deflection`` a cell, the top plate rigid); with
        ``rated_deflection`` None, the plant's cells' (the default cells are the datasheet's)."""
        r = self.cell_positions_B() - self.p_BoCo_B()
        k_v = self.vertical_stiffness if self.rated_deflection is None else self.rated_force / self.rated_deflection
        return 1.0 / (k_v * np.array([np.sum(r[:, 1] ** 2), np.sum(r[:, 0] ** 2)]))

    def sensing_outputs(self) -> dict:
        """Ground-truth ports of the sensing elements: ``true_cell_forces`` (9), per cell [f_w (compression),
        f_tx, f_ty], [N] (``cell_forces``), a linear map of the elastic wrench on the plate at Co, in C [τ; f]."""
        basis = np.eye(6)
        cell_map = np.column_stack([cell_forces(self, e[:3], e[3:]).ravel() for e in basis])
        return {"true_cell_forces": ("elastic_wrench", cell_map)}

    def theta1(self) -> np.ndarray:
        """Θ1 of Gattringer eq. (2): (f_Bz, M_Bx, M_By) = Θ1 (f_w1, f_w2, f_w3)."""
        b, l1, l2 = self.b_B, self.l_B1, self.l_B2
        return np.array([[-1.0, -1.0, -1.0], [0.0, -b / 2, b / 2], [l1, -l2, -l2]])


def cell_forces(config: LoadCellMountConfig, tau_C: np.ndarray, f_C: np.ndarray) -> np.ndarray:
    """Per-cell forces from the elastic wrench on the plate.

    Args:
        config: The mount.
        tau_C: Elastic torque on the plate about Co, in C (= B axes) [N·m].
        f_C: Elastic force on the plate, in C [N].

    Returns:
        Array (3, 3): per cell [f_w (compression, N), f_tx, f_ty (force of the plate on
        the cell along x, y of B, N)].
    """
    r = config.cell_positions_B() - config.p_BoCo_B()
    # Vertical: upward forces f_w,i on the plate satisfy Σ f = f_z, Σ y f = τx, -Σ x f = τy.
    A = np.vstack([np.ones(3), r[:, 1], -r[:, 0]])
    f_w = np.linalg.inv(A) @ np.array([f_C[2], tau_C[0], tau_C[1]])
    rr = np.sum(r[:, 0] ** 2 + r[:, 1] ** 2)
    # Transverse: each cell carries a third of (f_x, f_y) plus its share of M_z; the
    # cell feels the opposite of what it exerts on the plate. (Plain arithmetic, so the
    # function also runs on AutoDiffXd arrays.)
    f_tx = -(f_C[0] / 3 - tau_C[2] * r[:, 1] / rr)
    f_ty = -(f_C[1] / 3 + tau_C[2] * r[:, 0] / rr)
    return np.column_stack([f_w, f_tx, f_ty])
