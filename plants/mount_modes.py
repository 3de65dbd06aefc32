"""Structural modes of an arm on a compliant mount, by linearization and by ringdown.

The arm is held rigid at pose q (its joints are turned into welds at q, as a stiff
position servo would hold it), so the only degrees of freedom are the mount's six.

- ``MountModes``: builds the continuous plant (mount springs as force elements, joint
  damping), finds the static equilibrium under gravity, linearizes with Drake's
  ``Linearize`` and returns the eigenvalues of A. Continuous-time analysis.
- ``MountRingdown``: builds the discrete SAP plant (mount as PD actuators, the way every
  scenario builds it), starts it displaced along the lowest mode and measures the
  oscillation frequency from the zero crossings of the response. An independent check of
  the same physics through a different Drake mechanism.

Examples:
    >>> import numpy as np
    >>> from basesense.plants.mount_modes import MountModes
    >>> from basesense.plants.mount_load_cells import LoadCellMountConfig
    >>> modes = MountModes("tx90l", LoadCellMountConfig(), np.zeros(6))
    >>> 1.0 < modes.lowest_frequency_hz() < 100.0
    True
"""

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, InputPortSelection, OutputPortSelection
from pydrake.systems.primitives import ConstantVectorSource, Linearize, LogVectorOutput

from basesense.plants.arm_profile import LoadArm
from basesense.plants.chain_kinematics import rot_axis, rot_rpy, rpy_of
from basesense.plants.compliant_mount import AddCompliantMount


def LockedArmUrdf(arm: str, q) -> str:
    """URDF text of ``arm`` (a built-in name or a profile's path) with every revolute joint welded at angle q [rad]."""
    root = ET.fromstring(LoadArm(arm).urdf_text)
    for tr in root.findall("transmission"):
        root.remove(tr)
    for i in range(6):
        joint = root.find(f"./joint[@name='joint_{i + 1}']")
        origin = joint.find("origin")
        axis = np.array([float(x) for x in joint.find("axis").get("xyz").split()])
        rpy = np.array([float(x) for x in origin.get("rpy").split()])
        origin.set("rpy", " ".join(repr(float(x)) for x in rpy_of(rot_rpy(rpy) @ rot_axis(axis, q[i]))))
        joint.set("type", "fixed")
        for tag in ("axis", "limit", "dynamics"):
            joint.remove(joint.find(tag))
    return ET.tostring(root, encoding="unicode")


def _build(arm: str, mount_config, q, time_step: float, tool_mass: float = 0.0, p_TcpToolcm=(0.0, 0.0, 0.05)):
    plant = MultibodyPlant(time_step)
    mount = AddCompliantMount(
        plant,
        "mount",
        mount_config.stiffness(),
        top_mass=mount_config.top_mass,
        p_BoCo_B=mount_config.p_BoCo_B(),
        top_radius=mount_config.top_radius,
    )
    instance = Parser(plant).AddModelsFromString(LockedArmUrdf(arm, q), "urdf")[0]
    plant.WeldFrames(mount.top_body.body_frame(), plant.GetFrameByName("base_link", instance))
    if tool_mass > 0:
        tool = plant.AddRigidBody("tool", instance, SpatialInertia.SolidSphereWithMass(tool_mass, 0.04))
        plant.WeldFrames(plant.GetFrameByName("tcp", instance), tool.body_frame(), RigidTransform(list(p_TcpToolcm)))
    plant.Finalize()
    return plant, mount


@dataclass
class MountModes:
    """Continuous-time linearized modes of the mount with the arm held at q.

    Attributes:
        arm: Arm name.
        mount_config: A mount config (six_axis, load_cells or spoke_plate).
        q: Arm joint angles [rad].
        tool_mass: Optional tool at the TCP [kg].
    """

    arm: str
    mount_config: object
    q: np.ndarray
    tool_mass: float = 0.0

    def __post_init__(self):
        plant, mount = _build(self.arm, self.mount_config, self.q, 0.0, self.tool_mass)
        context = plant.CreateDefaultContext()

        # Static equilibrium: K x = τ_g(x), by fixed-point iteration (gravity's geometric
        # stiffness is small next to K, so this contracts fast).
        k = mount.stiffness
        x_eq = np.zeros(6)
        for _ in range(100):
            plant.SetPositions(context, x_eq)
            x_new = plant.CalcGravityGeneralizedForces(context) / k
            if np.max(np.abs(x_new - x_eq)) < 1e-16:
                break
            x_eq = x_new
        else:
            raise RuntimeError("mount equilibrium: fixed-point iteration did not converge")
        plant.SetPositions(context, x_eq)
        plant.SetVelocities(context, np.zeros(6))
        lin = Linearize(
            plant,
            context,
            input_port_index=InputPortSelection.kNoInput,
            output_port_index=OutputPortSelection.kNoOutput,
            equilibrium_check_tolerance=1e-5,
        )
        self.equilibrium = x_eq
        self.A = lin.A()
        eig, vec = np.linalg.eig(self.A)
        order = np.argsort(np.abs(eig))
        self.eigenvalues = eig[order]
        self.eigenvectors = vec[:, order]

    def natural_frequencies_hz(self) -> np.ndarray:
        """Undamped natural frequencies |λ|/2π of the six modes, ascending [Hz]."""
        f = np.abs(self.eigenvalues) / (2 * np.pi)
        return f[::2]

    def damped_frequencies_hz(self) -> np.ndarray:
        """Damped frequencies |Im λ|/2π of the six modes, ascending [Hz]."""
        return np.abs(self.eigenvalues.imag[::2]) / (2 * np.pi)

    def lowest_frequency_hz(self) -> float:
        """Lowest undamped natural frequency [Hz]."""
        return float(self.natural_frequencies_hz()[0])

    def lowest_mode_shape(self) -> np.ndarray:
        """Position part of the lowest mode, real, unit max norm (x, y, z, rx, ry, rz)."""
        v = self.eigenvectors[:6, 0]
        v = np.real(v * np.exp(-1j * np.angle(v[np.argmax(np.abs(v))])))
        return v / np.max(np.abs(v))


def MountRingdown(modes: MountModes, time_step: float = 2e-5, amplitude: float = 1e-5, *, cycles: int = 6) -> float:
    """Frequency [Hz] of a simulated ringdown of the discrete SAP mount.

    Args:
        modes: The linearized modes; gives the pose, the equilibrium and the start shape.
        time_step: Plant step of the ringdown [s] (small: SAP's implicit step shortens
            and damps a mode with ω·h not small; at 400 µs a 200 Hz mode reads ~10 % low).
        amplitude: Initial displacement along the lowest mode [m or rad, max entry].
        cycles: Number of periods to simulate.

    Returns:
        Mean frequency from the zero crossings of the dominant mount coordinate [Hz].
    """
    plant, mount = _build(modes.arm, modes.mount_config, modes.q, time_step, modes.tool_mass)
    builder = DiagramBuilder()
    builder.AddSystem(plant)
    zero6 = builder.AddSystem(ConstantVectorSource(np.zeros(6)))
    zero12 = builder.AddSystem(ConstantVectorSource(np.zeros(12)))
    builder.Connect(zero6.get_output_port(), plant.get_actuation_input_port())
    builder.Connect(zero12.get_output_port(), plant.get_desired_state_input_port(mount.instance))
    logger = LogVectorOutput(plant.get_state_output_port(), builder, time_step)
    diagram = builder.Build()
    sim = Simulator(diagram)
    shape = modes.lowest_mode_shape()
    pc = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    plant.SetPositions(pc, modes.equilibrium + amplitude * shape)
    f0 = modes.damped_frequencies_hz()[0]
    sim.AdvanceTo(cycles / f0)
    log = logger.FindLog(sim.get_context())
    k = int(np.argmax(np.abs(shape)))
    t = log.sample_times()
    x = log.data()[k] - modes.equilibrium[k]
    # Linear interpolation of the zero crossings after the first quarter period.
    s = np.sign(x)
    idx = np.nonzero(s[1:] * s[:-1] < 0)[0]
    tz = t[idx] - x[idx] * (t[idx + 1] - t[idx]) / (x[idx + 1] - x[idx])
    if len(tz) < 3:
        raise RuntimeError("ringdown: fewer than three zero crossings (overdamped?)")
    return float(1.0 / (2 * np.mean(np.diff(tz))))
