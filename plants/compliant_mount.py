"""A compliant base mount built from six joints, the way SAP integrates it stably.

The mount's top body T carries the sensor frame B (origin Bo, the reference point on the
mounting plate where the arm's base link is attached). T hangs from the world through a
chain of three prismatic joints (x, y, z) and three revolute joints (x, y, z) whose
common origin is the mount's elastic centre Co, where the 6x6 stiffness is diagonal.

- Discrete plant (time_step > 0): each joint has an actuator with PD gains
  kp = stiffness and kd = damping; SAP treats these implicitly, so a stiff mount is
  stable at 400 µs. Effort limits are infinite (the mount never saturates).
- Continuous plant (time_step = 0, for analysis): the same stiffness as
  PrismaticSpring/RevoluteSpring force elements and the damping as joint damping.

Damping is stiffness-proportional: c_i = beta · k_i, beta [s].

The elastic wrench on T is read exactly from the reaction force of the last joint
(F_TCo_C: on T at Co, expressed in the joint frame C fixed to T), and the wrench the arm
exerts on the sensor from the reaction of the weld between T and the arm's base.

Examples:
    >>> from pydrake.multibody.plant import MultibodyPlant
    >>> from basesense.plants.compliant_mount import AddCompliantMount, MountStiffness
    >>> plant = MultibodyPlant(4e-4)
    >>> k = MountStiffness(translational=[1e6] * 3, rotational=[1e5] * 3, beta=1e-4)
    >>> mount = AddCompliantMount(plant, "m", k, top_mass=5.0, p_BoCo_B=[0, 0, -0.02])
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Cylinder
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    ModelInstanceIndex,
    PdControllerGains,
    PrismaticJoint,
    PrismaticSpring,
    RevoluteJoint,
    RevoluteSpring,
    RigidBody,
    SpatialInertia,
    UnitInertia,
)

#: Joint order of every mount: translation x, y, z then rotation x, y, z (in C).
MOUNT_JOINT_SUFFIXES = ("x", "y", "z", "rx", "ry", "rz")


@dataclass
class MountStiffness:
    """Diagonal stiffness and damping of a mount at its elastic centre Co.

    Attributes:
        translational: Stiffness along x, y, z of C [N/m].
        rotational: Stiffness about x, y, z of C [N·m/rad].
        beta: Stiffness-proportional damping coefficient [s] (c = beta · k).
    """

    translational: list
    rotational: list
    beta: float

    def diagonal(self) -> np.ndarray:
        """The six stiffnesses in joint order (x, y, z, rx, ry, rz)."""
        return np.concatenate([self.translational, self.rotational]).astype(float)


@dataclass
class MountHandles:
    """What AddCompliantMount added.

    Attributes:
        instance: Model instance of the mount joints and top body.
        top_body: The top body T (its body frame is B, origin Bo).
        joints: The six mount joints in order x, y, z, rx, ry, rz.
        stiffness: Diagonal stiffness in that order [N/m, N·m/rad].
        damping: Diagonal damping in that order [N·s/m, N·m·s/rad].
        p_BoCo_B: Elastic centre in B [m].
    """

    instance: ModelInstanceIndex
    top_body: RigidBody
    joints: list
    stiffness: np.ndarray
    damping: np.ndarray
    p_BoCo_B: np.ndarray

    def sensor_frame(self):
        """The sensor frame B (body frame of T, origin Bo)."""
        return self.top_body.body_frame()


def AddCompliantMount(
    plant: MultibodyPlant,
    name: str,
    stiffness: MountStiffness,
    *,
    top_mass: float,
    p_BoCo_B,
    top_radius: float = 0.15,
    X_WBo: RigidTransform | None = None,
) -> MountHandles:
    """Adds a compliant six-joint mount to an unfinalized plant.

    Args:
        plant: The plant; discrete (SAP) or continuous.
        name: Model instance name of the mount.
        stiffness: Diagonal stiffness and damping at Co.
        top_mass: Mass of the top body T above the elastic elements [kg].
        p_BoCo_B: Elastic centre relative to Bo, in B [m].
        top_radius: Radius of the disc used for T's inertia [m].
        X_WBo: Rest pose of B in W (identity if None).

    Returns:
        MountHandles.
    """
    instance = plant.AddModelInstance(name)
    X_WBo = X_WBo or RigidTransform()
    p_BoCo_B = np.asarray(p_BoCo_B, dtype=float)
    thickness = 0.02
    I_cm = UnitInertia.SolidCylinder(top_radius, thickness, [0, 0, 1]) * top_mass
    M_top = SpatialInertia.MakeFromCentralInertia(top_mass, [0, 0, -thickness / 2], I_cm)
    top = plant.AddRigidBody(f"{name}_top", instance, M_top)
    if plant.geometry_source_is_registered():  # illustration only: the mounting plate and a pedestal under it
        plate = np.array([0.45, 0.47, 0.5, 1.0])
        plant.RegisterVisualGeometry(
            top,
            RigidTransform([0.0, 0.0, -thickness / 2]),
            Cylinder(top_radius, thickness),
            f"{name}_plate_visual",
            plate,
        )
        pedestal_top = (X_WBo @ RigidTransform(p_BoCo_B)).translation()[2] - 0.01
        if pedestal_top > 0.02:
            X_WP = RigidTransform(X_WBo.translation() * [1.0, 1.0, 0.0] + [0.0, 0.0, pedestal_top / 2])
            plant.RegisterVisualGeometry(
                plant.world_body(),
                X_WP,
                Cylinder(0.8 * top_radius, pedestal_top),
                f"{name}_pedestal_visual",
                np.array([0.3, 0.3, 0.32, 1.0]),
            )
    world_C = plant.AddFrame(FixedOffsetFrame(f"{name}_rest_C", plant.world_frame(), X_WBo @ RigidTransform(p_BoCo_B)))
    top_C = plant.AddFrame(FixedOffsetFrame(f"{name}_top_C", top.body_frame(), RigidTransform(p_BoCo_B)))
    k = stiffness.diagonal()
    c = stiffness.beta * k
    discrete = plant.time_step() > 0
    joints = []
    parent = world_C
    axes = np.eye(3)
    for i, suffix in enumerate(MOUNT_JOINT_SUFFIXES):
        if i < 5:
            link = plant.AddRigidBody(f"{name}_{suffix}_link", instance, SpatialInertia.Zero())
            child = link.body_frame()
        else:
            child = top_C
        jname = f"{name}_{suffix}"
        damping = 0.0 if discrete else c[i]
        if i < 3:
            joint = plant.AddJoint(PrismaticJoint(jname, parent, child, axes[i], damping=damping))
        else:
            joint = plant.AddJoint(RevoluteJoint(jname, parent, child, axes[i - 3], damping))
        if discrete:
            actuator = plant.AddJointActuator(f"{jname}_elastic", joint, np.inf)
            actuator.set_controller_gains(PdControllerGains(p=k[i], d=c[i]))
        elif i < 3:
            plant.AddForceElement(PrismaticSpring(joint, 0.0, k[i]))
        else:
            plant.AddForceElement(RevoluteSpring(joint, 0.0, k[i]))
        joints.append(joint)
        parent = child
    return MountHandles(instance, top, joints, k, c, p_BoCo_B)


def ElasticWrenchOnTop(plant: MultibodyPlant, mount: MountHandles, reactions) -> tuple:
    """Wrench of the elastic elements on T, at Co, expressed in the joint frame C on T.

    Args:
        plant: The finalized plant.
        mount: The mount.
        reactions: The value of the plant's reaction-forces output port.

    Returns:
        (torque [N·m], force [N]) as numpy arrays, F_TCo_C.
    """
    F = reactions[int(mount.joints[-1].index())]
    return F.rotational(), F.translational()
