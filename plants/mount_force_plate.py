"""A multicomponent piezoelectric force plate as the robot's base (Kistler's four-sensor layout).

Four three-axis piezoelectric sensors carry a rigid top plate at (±a, ±b) about the plate's centre, in the
sensors' plane ``sensor_depth`` below Bo (the top surface, where the arm's base is bolted). In B (z up):
sensor 1 at (a, b), 2 at (-a, b), 3 at (-a, -b), 4 at (a, -b), the numbering of Kistler's force-plate formulae
[PUB] (reference/parameters.md), so that their eight channels and formulae hold as printed:

    fx12 = fx1 + fx2, fx34, fy14 = fy1 + fy4, fy23, fz1 .. fz4
    Fx = fx12 + fx34, Fy = fy14 + fy23, Fz = fz1 + fz2 + fz3 + fz4
    Mx = b (fz1 + fz2 - fz3 - fz4), My = a (-fz1 + fz2 + fz3 - fz4), Mz = b (-fx12 + fx34) + a (fy14 - fy23)
    Mx' = Mx + Fy h, My' = My - Fx h    (h = sensor_depth; Kistler's az0 = -h with its z axis down)

Here fx_i, fy_i, fz_i are the forces the top plate exerts on sensor i (the wrench's sign is then the base
wrench's: at rest Fz = -m g), and (Mx', My', Mz) are the moments about Bo.

The mount is compliant like the others (six joints at the sensors' centroid Co, ``plants/compliant_mount.py``):
identical sensors of axial stiffness ``sensor_axial_stiffness`` and shear stiffness ``sensor_shear_stiffness``
under a rigid plate give the diagonal stiffness at Co, and share the load linearly (no warping of a rigid
plate): ``piezo_force_matrix`` is that share, the ground truth ``true_piezo_forces`` (12: sensor 1 [fx, fy,
fz], ..., sensor 4) [N]. The charge amplifiers, the plate's electronics (high-pass drift, range, reset), are
``amplifier`` (``systems/charge_amplifiers.py``); the sensor chain is ``systems/force_plate_sensor.py``.

Figures, all [EST] but the formulae: a 600 x 400 mm plate (the size of a Kistler 9281 series plate, the
laboratory standard), sensors 80 mm in from its long edges and 100 mm in from its short ones (a = 0.12 m,
b = 0.20 m), their plane 50 mm below the top surface; 30 kg of top plate; per sensor 2.5e8 N/m axial and
1.0e8 N/m in shear, which put the bare plate's vertical mode at 920 Hz and its lateral one at 580 Hz
(Kistler quotes about 1 kHz for its plates on a rigid foundation); damping 2 % at 300 Hz.

Examples:
    >>> from basesense.plants.mount_force_plate import ForcePlateMountConfig
    >>> plate = ForcePlateMountConfig()
    >>> plate.validate()
    >>> plate.piezo_force_matrix().shape
    (12, 6)
"""

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from basesense.plants.compliant_mount import MountStiffness
from basesense.plants.validation import ConfigError, check_scalar


@dataclass
class ChargeAmplifierConfig:
    """The force plate's eight charge amplifiers and their digitizer.

    Attributes:
        time_constant: High-pass time constant τ of each amplifier [s]: a force held from a time t0 reads
            ΔF exp(-(t - t0)/τ) (the drift of piezo plates under static load) [EST: a "long" setting].
        range_xy: Full-scale force of the fx12, fx34, fy14, fy23 channels [N] (the selected measuring range;
            beyond it the channel saturates and the reading is invalid).
        range_z: Full-scale force of the fz1..fz4 channels [N].
        reset_time: The amplifiers leave reset at this time [s]: before it they read 0 (invalid), after it the
            change of force since then.
        full_scale_voltage: Output at full scale [V].
        adc_bits: Digitizer resolution over ± full_scale_voltage [bits]; 0: not quantized.
        noise: Output noise std per channel, white at the sampling period [V].
        seed: Seeds the noise.
    """

    time_constant: float = 1000.0
    range_xy: float = 2500.0
    range_z: float = 5000.0
    reset_time: float = 0.0
    full_scale_voltage: float = 10.0
    adc_bits: int = 16
    noise: float = 1.0e-3
    seed: int = 0

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        for name in ("time_constant", "range_xy", "range_z", "full_scale_voltage"):
            check_scalar(f"mount.amplifier.{name}", getattr(self, name), positive=True)
        for name in ("reset_time", "noise"):
            check_scalar(f"mount.amplifier.{name}", getattr(self, name), nonnegative=True)
        if not isinstance(self.adc_bits, int) or not 0 <= self.adc_bits <= 32:
            raise ConfigError(f"mount.amplifier.adc_bits: {self.adc_bits!r} is not an integer in 0..32")

    def channel_ranges(self) -> np.ndarray:
        """Full-scale force of the eight channels fx12, fx34, fy14, fy23, fz1..fz4 [N]."""
        return np.r_[np.full(4, self.range_xy), np.full(4, self.range_z)]


@dataclass
class ForcePlateMountConfig:
    """Parameters of the piezoelectric force plate (module docstring for the figures).

    Attributes:
        a: Sensor offset from the plate centre along x of B [m].
        b: Sensor offset along y of B [m].
        sensor_depth: Depth h of the sensors' plane below Bo, the top surface [m].
        sensor_axial_stiffness: Each sensor's stiffness along z [N/m].
        sensor_shear_stiffness: Each sensor's stiffness along x and y [N/m].
        damping_beta: Stiffness-proportional damping [s].
        top_mass: Mass of the top plate above the sensors [kg].
        top_radius: Radius of the disc that gives the top body its inertia [m].
        amplifier: The charge amplifiers.
    """

    #: The variant's name (``mount: force_plate`` in YAML, ``--mount force_plate``).
    KIND: ClassVar[str] = "force_plate"
    #: A compliant mount (six joints at its elastic centre, ``plants/compliant_mount.py``).
    COMPLIANT: ClassVar[bool] = True

    a: float = 0.12
    b: float = 0.20
    sensor_depth: float = 0.05
    sensor_axial_stiffness: float = 2.5e8
    sensor_shear_stiffness: float = 1.0e8
    damping_beta: float = 2.1e-5
    top_mass: float = 30.0
    top_radius: float = 0.25
    amplifier: ChargeAmplifierConfig = field(default_factory=ChargeAmplifierConfig)

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        for name in ("a", "b", "sensor_axial_stiffness", "sensor_shear_stiffness", "top_mass", "top_radius"):
            check_scalar(f"mount.{name}", getattr(self, name), positive=True)
        for name in ("sensor_depth", "damping_beta"):
            check_scalar(f"mount.{name}", getattr(self, name), nonnegative=True)
        self.amplifier.validate()

    def sensor_positions_B(self) -> np.ndarray:
        """Sensors 1-4 relative to Bo, in B [m], one row each (Kistler's numbering)."""
        a, b, z = self.a, self.b, -self.sensor_depth
        return np.array([[a, b, z], [-a, b, z], [-a, -b, z], [a, -b, z]])

    def p_BoCo_B(self) -> np.ndarray:
        """Elastic centre (the sensors' centroid in their plane) relative to Bo, in B [m]."""
        return np.array([0.0, 0.0, -self.sensor_depth])

    def stiffness(self) -> MountStiffness:
        """Diagonal stiffness at Co of four identical sensors under a rigid plate."""
        kz, ks, a, b = self.sensor_axial_stiffness, self.sensor_shear_stiffness, self.a, self.b
        return MountStiffness(
            translational=[4 * ks, 4 * ks, 4 * kz],
            rotational=[4 * kz * b**2, 4 * kz * a**2, 4 * ks * (a**2 + b**2)],
            beta=self.damping_beta,
        )

    def piezo_force_matrix(self) -> np.ndarray:
        """12 x 6: the forces the top plate exerts on sensors 1-4 ([fx, fy, fz] each) [N] from the elastic
        wrench [τ; f] the sensors exert on the top plate at Co, in C (= B axes): each sensor carries a quarter of
        the forces and its share of the moments in proportion to its lever arm (a rigid plate)."""
        a, b = self.a, self.b
        M = np.zeros((12, 6))
        for i, (x, y, _) in enumerate(self.sensor_positions_B()):
            # Upward forces on the plate: F_z = f_z/4 + τx y/(4b²) - τy x/(4a²); lateral from f and τz.
            on_plate = np.zeros((3, 6))
            on_plate[0, 3], on_plate[0, 2] = 0.25, -y / (4 * (a**2 + b**2))
            on_plate[1, 4], on_plate[1, 2] = 0.25, x / (4 * (a**2 + b**2))
            on_plate[2, 5], on_plate[2, 0], on_plate[2, 1] = 0.25, y / (4 * b**2), -x / (4 * a**2)
            M[3 * i : 3 * i + 3] = -on_plate  # the sensor feels the opposite
        return M

    def sensing_outputs(self) -> dict:
        """Ground-truth ports of the sensing elements: ``true_piezo_forces`` (12), sensor 1 [fx, fy, fz] .. sensor
        4, the forces of the top plate on each sensor in B [N], a linear map of the elastic wrench at Co."""
        return {"true_piezo_forces": ("elastic_wrench", self.piezo_force_matrix())}


def ChannelMatrix() -> np.ndarray:
    """8 x 12: the eight output channels fx12, fx34, fy14, fy23, fz1..fz4 from the twelve sensor components
    (sensor 1 [fx, fy, fz], ..., sensor 4): the charges the plate's wiring sums before the amplifiers."""
    S = np.zeros((8, 12))
    for row, (component, sensors) in enumerate([(0, (1, 2)), (0, (3, 4)), (1, (1, 4)), (1, (2, 3))]):
        for k in sensors:
            S[row, 3 * (k - 1) + component] = 1.0
    for k in range(1, 5):
        S[3 + k, 3 * (k - 1) + 2] = 1.0
    return S


def PlateFormulae(a: float, b: float, h: float) -> np.ndarray:
    """6 x 8: Kistler's force-plate formulae, the wrench [Mx', My', Mz, Fx, Fy, Fz] (Drake's order [τ; f], about
    Bo) from the channels fx12, fx34, fy14, fy23, fz1..fz4 [N] (module docstring)."""
    F = np.zeros((6, 8))
    F[3, 0:2] = 1.0  # Fx = fx12 + fx34
    F[4, 2:4] = 1.0  # Fy = fy14 + fy23
    F[5, 4:8] = 1.0  # Fz = fz1 + ... + fz4
    F[0, 4:8] = b * np.array([1.0, 1.0, -1.0, -1.0])  # Mx
    F[1, 4:8] = a * np.array([-1.0, 1.0, 1.0, -1.0])  # My
    F[2, 0:4] = [-b, b, a, -a]  # Mz
    F[0] += h * F[4]  # Mx' = Mx + Fy h
    F[1] -= h * F[3]  # My' = My - Fx h
    return F
