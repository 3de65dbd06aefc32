"""Published kinematic and inertial parameters of the arms, as plain numbers.

This module is the single source of the numbers that go into ``plants/models/*.urdf``
(``plants/models/generate_urdfs.py`` writes the URDFs from it) and into the numpy forward
kinematics used as an independent check (``plants/chain_kinematics.py``). Drake never
reads this module directly: it reads the URDF.

Sources are tagged as in ``reference/parameters.md``: [PUB] published, [OSS] open-source
model file, [DER] derived here, [EST] estimate.

Units: m, rad, kg, kg·m², N·m, rad/s.

Examples:
    >>> from basesense.plants.arm_specs import arm_spec
    >>> spec = arm_spec("tx90l")
    >>> len(spec.joints), spec.tcp
    (6, 'tcp')
    >>> arm_spec("icub").ft_sensor  # the iCub's F/T sensor is built into its upper arm
    'upper_arm'

PUMA 560 (Corke & Armstrong-Hélouvry 1994 consensus set, standard DH, as in
robotics-toolbox-python ``models/DH/Puma560.py``):

- The URDF link frame ``link_i`` is the DH frame i-1 rotated by the joint angle about
  z_{i-1}, so q = 0 is the consensus zero pose ("qz", L-shape) and every joint turns in
  the same direction as in the DH model. The DH frame i is the fixed offset
  ``Tz(d_i) Tx(a_i) Rx(alpha_i)`` from ``link_i``; the next joint sits there.
- Repairs of physically invalid inertias (each minimal, each documented):
  1. Link 1 has m = 0 and I = diag(0, 0.35, 0) in the set. Drake stores unit inertia
     I/m, so a massless link cannot carry 0.35 kg·m². We give it m = 1 kg [EST] with the
     COM on the J1 axis, and I = diag(0.175, 0.35, 0.175): 0.35 about J1 (frame-1 y axis)
     is kept; 0.175 about the other two axes is the smallest value that satisfies the
     triangle inequality (a flat disk). These two only affect the base wrench, not τ1.
  2. Link 3 has I = diag(0.066, 0.086, 0.0125), which violates Ixx + Izz >= Iyy. We keep
     Iyy = 0.086 (about the J3 axis, the one that enters τ3) and raise Ixx from 0.066 to
     0.0735, the smallest value that satisfies the inequality.
- The pedestal (base link) has no inertial data in the set; we give it 30 kg [EST] as a
  steel column of radius 0.12 m and height 0.6 m, so that the base sensor sees a
  plausible total (≈ 55 kg with the links).
- Effort limits (joint side) are the often-quoted PUMA 560 peak torques
  97.6, 186.4, 89.4, 24.2, 20.1, 21.3 N·m [EST, not checked against a document].
- Motor inertia Jm and gear ratio G per actuator are the consensus values; Drake adds the
  reflected inertia G²·Jm to the mass matrix.

Stäubli TX90L:

- Kinematics from the ros-industrial ``tx90l_macro.xacro`` (all link frames parallel to
  the base at q = 0, arm pointing straight up), which matches the published DH table
  (reference §2.2). q is in Stäubli's convention: q = 0 is the arm upright.
- Mass model [EST]: the CAD masses of the ros-industrial URDF sum to 56.47 kg, about half
  the published 114 kg arm weight (motors, gears and cables are missing from the CAD
  shells). We scale every link's mass and inertia by the same factor 114 / 56.47 and
  keep the CAD COMs, i.e. we assume the missing mass is distributed like the modelled
  mass. The TX90L link_6 COM z = -0.206293 is a copy/offset error in that file (the COM of
  a 31 g flange 0.2 m away from it); we use -0.006293 (the TX90 file's value).
- Gripper [EST]: 6 kg, so that arm + gripper = 120 kg as in Gattringer et al. 2021; a
  solid cylinder of radius 0.05 m and length 0.15 m on the flange axis; the TCP is
  0.20 m beyond the flange.
- Known deviation (flagged, not fitted): stretched out horizontally (q2 = 90°) the model's COM
  lies 0.30 m from the J1 axis and the arm's weight loads the base with 357 N·m; the paper's §3.2
  estimates 0.5 m and "almost 600 N·m" for that pose (a design load case for the plate's FE
  analysis, with the same 120 kg), 1.7x ours. Reaching 0.5 m would need the missing non-CAD mass
  (motors, gears, cables) placed toward the wrist instead of like the CAD shells'. It scales the
  moment range of the calibration grid (q2 up to 90°) and the cells' peak loads there, not the
  insertion or the tracking figures (both at poses far from stretched).
- Effort limits: the manual's values (via ros-industrial) are 318, 130, 65, 34, 29, 11
  N·m. With the 114 kg mass model, holding q2 = 90° (the calibration grid of
  Gattringer et al. §4.4 goes up to q2 = 90° and the paper's robot did it) needs about
  383 N·m at J2 and 126 N·m at J3 (5 kg tool), so the published 130 N·m and 65 N·m contradict the
  published arm mass (they are probably rated, not peak, torques). We keep the manual's
  values for J1, J4, J5 (25 N·m needed), J6 and set J2 and J3 to 1.5 times the largest static gravity
  torque over the calibration grid with the gripper and a 5 kg tool, rounded up to
  10 N·m (computed in ``plants/models/generate_urdfs.py`` and checked by a test).

Schilling Titan II (the BSC paper's hydraulic arm, §4), every figure [EST] unless marked:

- No kinematic table is public. The structure is ROBOOP's (``Schilling_DH``): an azimuth joint, three parallel
  pitch joints, wrist yaw and roll. The lengths (a1 0.15, a2 0.65, a3 0.65, a4 0.15, d6 0.30 m; shoulder
  height d1 0.30 m) sum to the paper's 1.9 m reach from the azimuth axis with the wrist stretched out.
- 77 kg (the paper's figure) split as base 12 kg, links 14, 20, 16, 6, 5, 4 kg; solid cylinders along each
  link for the inertias.
- Ungeared (the paper: "an ungeared, lightweight arm"): gear ratio 1, no rotor. Its joints are driven by the
  valve-controlled actuators of ``plants/hydraulic_actuator.py`` through ``motor_torque_command``.
- Effort limits from the static torques with the paper's 210 N payload (``TITAN2_EFFORT``); friction in
  ``plants/config/titan2_friction.yaml``.

iCub right arm (the iCub arm paper's testbed), on a rigid stand:

- Kinematics and inertias [OSS]: robotology/icub-models, ``iCub/robots/iCubGenova04/model.urdf``
  (a CAD export of a real iCub; its Gazebo models pad the shoulder inertias to 0.01 kg·m², this
  one does not). The numbers below are that file's, frame for frame: the link frames are iCub's,
  so q is iCub's joint convention. The base link is the iCub's ``root_link`` frame (z up, x back,
  y to the robot's right) with the torso locked at zero and the chest's mass on it; joint 1's
  origin is the chest's ``r_shoulder_pitch`` joint composed with the torso chain at zero.
- Six joints of the seven: shoulder pitch, roll, yaw (joints 1-3), elbow (4), wrist
  pronosupination (5) and pitch (6). The wrist yaw is locked at zero and the hand welded to the
  wrist: the paper's experiments hold the wrist, and its joint torque sensors are on joints 1-4.
- The six-axis F/T sensor sits between the shoulder and the elbow, as on the robot: the fixed
  joint ``upper_arm_weld`` (the file's ``r_arm_ft_sensor``) between link 3 (``r_shoulder_3``) and
  the upper arm, whose frame is the sensor frame. ``ArmSpec.ft_sensor`` names it; the station
  reads it like an inserted chain sensor (``true_chain_sensor_wrench``).
- The TCP is the file's ``r_hand_dh_frame`` (the palm frame of iCub's kinematics).
- Drives [EST]: the file gives no gear ratios, rotor inertias, effort or speed limits (it writes
  50000). Gear 100 (harmonic drives of this size); rotor inertia 3e-6 kg·m² (a frameless motor
  of ~50 mm); effort limits three times the largest static torque with a 1 kg load at the TCP
  over the joint limits, rounded up (7.5, 7.5, 3.5, 3.1, 0.7, 0.8 N·m over 20000 random poses
  give 24, 24, 12, 10, 2.5, 2.5 N·m); speed limit 4 rad/s (the paper's 180 deg/s elbow motion
  fits); viscous friction 0.05 N·m·s/rad. None of them enters the paper's figures,
  which compare torque estimates against the torques the joints transmit.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class LinkSpec:
    """One rigid link of a serial chain.

    Attributes:
        name: Link name in the URDF.
        mass: Mass [kg].
        p_LoLcm_L: COM position in the link frame L [m].
        I_Lcm_F: Rotational inertia about the COM [kg·m²], 3x3, expressed in frame F.
        R_LF_rpy: Roll-pitch-yaw [rad] of the frame F in which I_Lcm_F is given,
            relative to L.
    """

    name: str
    mass: float
    p_LoLcm_L: np.ndarray
    I_Lcm_F: np.ndarray
    R_LF_rpy: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass
class JointSpec:
    """One revolute joint between two links.

    Attributes:
        name: Joint name.
        parent: Parent link name.
        child: Child link name.
        p_PJ: Joint origin in the parent link frame [m].
        rpy_PJ: Joint frame orientation in the parent link frame [rad].
        axis: Unit axis in the joint (= child) frame.
        lower: Lower position limit [rad].
        upper: Upper position limit [rad].
        effort: Joint-side effort limit [N·m].
        velocity: Velocity limit [rad/s].
        gear_ratio: Motor-to-joint gear ratio (joint torque = gear_ratio · motor torque).
        rotor_inertia: Motor rotor inertia on the motor side [kg·m²].
        damping: Viscous friction, joint side [N·m·s/rad].
    """

    name: str
    parent: str
    child: str
    p_PJ: np.ndarray
    rpy_PJ: np.ndarray
    axis: np.ndarray
    lower: float
    upper: float
    effort: float
    velocity: float
    gear_ratio: float
    rotor_inertia: float
    damping: float


@dataclass
class FixedFrameSpec:
    """A frame fixed to a link (flange, TCP), written to the URDF as a fixed joint.

    Attributes:
        name: Link name of the frame.
        parent: Parent link name.
        p_PF: Position in the parent frame [m].
        rpy_PF: Orientation in the parent frame [rad].
        link: Optional inertial body at this frame (a gripper).
    """

    name: str
    parent: str
    p_PF: np.ndarray
    rpy_PF: np.ndarray = field(default_factory=lambda: np.zeros(3))
    link: LinkSpec | None = None


@dataclass
class ArmSpec:
    """A 6-axis arm: links, joints and fixed frames, base link first.

    A joint's parent may be a fixed frame that carries a body (the iCub's elbow hangs from its upper
    arm, welded to link 3 through the F/T sensor).

    Attributes:
        name: Arm name (``puma560``, ``tx90l``, ``icub`` or ``titan2``).
        base: Base link.
        links: Moving links 1..6.
        joints: Joints 1..6.
        fixed_frames: Flange, gripper and TCP frames.
        flange: Name of the flange frame (tool mounting face).
        tcp: Name of the TCP frame E.
        ft_sensor: Empty, or the fixed frame whose weld to its parent is a built-in six-axis F/T
            sensor (the iCub's upper arm): the sensor frame is that frame, and it reads the wrench
            the proximal side applies to it.
        model_bodies: Fixed frames whose bodies are links of the arm (not a tool), so that an
            estimator's model with seeded errors perturbs them like the moving links.
    """

    name: str
    base: LinkSpec
    links: list[LinkSpec]
    joints: list[JointSpec]
    fixed_frames: list[FixedFrameSpec]
    flange: str
    tcp: str
    ft_sensor: str = ""
    model_bodies: tuple[str, ...] = ()

    def total_mass(self) -> float:
        """Mass of base, links and fixed bodies [kg]."""
        m = self.base.mass + sum(link.mass for link in self.links)
        return m + sum(f.link.mass for f in self.fixed_frames if f.link is not None)


def _rx(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _solid_cylinder_z(m: float, r: float, h: float) -> np.ndarray:
    ixx = m * (3 * r**2 + h**2) / 12.0
    return np.diag([ixx, ixx, 0.5 * m * r**2])


# ---------------------------------------------------------------------------- PUMA 560

#: Standard DH of the consensus set: rows (d [m], a [m], alpha [rad]), theta = q.
PUMA560_DH = np.array(
    [
        [0.67183, 0.0, np.pi / 2],
        [0.0, 0.4318, 0.0],
        [0.15005, 0.0203, -np.pi / 2],
        [0.4318, 0.0, np.pi / 2],
        [0.0, 0.0, -np.pi / 2],
        [0.0, 0.0, 0.0],
    ]
)

#: Link masses [kg] (link 1 repaired from 0, see module docstring).
PUMA560_MASS = np.array([1.0, 17.4, 4.8, 0.82, 0.34, 0.09])
#: COMs in the DH frame i [m].
PUMA560_COM = np.array(
    [
        [0.0, 0.0, 0.0],
        [-0.3638, 0.006, 0.2275],
        [-0.0203, -0.0141, 0.070],
        [0.0, 0.019, 0.0],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.032],
    ]
)
#: Principal moments about the COM in DH frame i [kg·m²] (links 1 and 3 repaired).
PUMA560_INERTIA = np.array(
    [
        [0.175, 0.35, 0.175],
        [0.13, 0.524, 0.539],
        [0.0735, 0.086, 0.0125],
        [1.8e-3, 1.3e-3, 1.8e-3],
        [0.3e-3, 0.4e-3, 0.3e-3],
        [0.15e-3, 0.15e-3, 0.04e-3],
    ]
)
PUMA560_GEAR = np.array([-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686])
PUMA560_JM = np.array([200e-6, 200e-6, 200e-6, 33e-6, 33e-6, 33e-6])
#: Motor-side viscous friction B [N·m·s/rad]; joint side is B·G².
PUMA560_B_MOTOR = np.array([1.48e-3, 0.817e-3, 1.38e-3, 71.2e-6, 82.6e-6, 36.7e-6])
PUMA560_QLIM_DEG = np.array([160.0, 110.0, 135.0, 266.0, 100.0, 266.0])
PUMA560_EFFORT = np.array([97.6, 186.4, 89.4, 24.2, 20.1, 21.3])
#: No published speed limits in the set; [EST] typical PUMA 560 joint speeds.
PUMA560_VEL = np.radians([180.0, 180.0, 180.0, 360.0, 360.0, 360.0])
PUMA560_PEDESTAL_MASS = 30.0


def _standard_dh_chain(dh, masses, coms, inertias, limits, effort, velocity, gear, rotor, damping):
    """Links and joints of a standard-DH arm, base link ``base_link``: the URDF link frame ``link_i`` is the DH
    frame i-1 turned by q_i about its z, so q = 0 is the table's zero; the DH frame i is the fixed offset
    ``Tz(d_i) Tx(a_i) Rx(alpha_i)`` from ``link_i`` and the next joint sits there. COMs and principal inertias
    are given in the DH frame i. Returns (links, joints, the last DH frame's offset and rpy in link 6)."""
    links, joints = [], []
    parent, p_prev, rpy_prev = "base_link", np.zeros(3), np.zeros(3)
    for i in range(6):
        d, a, alpha = dh[i]
        p_LDi = np.array([a, 0.0, d])  # DH frame i seen from link_i
        links.append(
            LinkSpec(
                f"link_{i + 1}",
                masses[i],
                p_LDi + _rx(alpha) @ coms[i],
                np.diag(inertias[i]),
                np.array([alpha, 0.0, 0.0]),
            )
        )
        joints.append(
            JointSpec(
                name=f"joint_{i + 1}",
                parent=parent,
                child=f"link_{i + 1}",
                p_PJ=p_prev.copy(),
                rpy_PJ=rpy_prev.copy(),
                axis=np.array([0.0, 0.0, 1.0]),
                lower=limits[i][0],
                upper=limits[i][1],
                effort=effort[i],
                velocity=velocity[i],
                gear_ratio=gear[i],
                rotor_inertia=rotor[i],
                damping=damping[i],
            )
        )
        parent, p_prev, rpy_prev = f"link_{i + 1}", p_LDi, np.array([alpha, 0.0, 0.0])
    return links, joints, p_prev, rpy_prev


def puma560_spec() -> ArmSpec:
    """The PUMA 560 arm spec (consensus set with documented repairs)."""
    r = 0.12
    h = 0.6
    base = LinkSpec(
        "base_link",
        PUMA560_PEDESTAL_MASS,
        np.array([0.0, 0.0, 0.5 * h]),
        _solid_cylinder_z(PUMA560_PEDESTAL_MASS, r, h),
    )
    limits = [(-np.radians(x), np.radians(x)) for x in PUMA560_QLIM_DEG]
    links, joints, p_end, rpy_end = _standard_dh_chain(
        PUMA560_DH,
        PUMA560_MASS,
        PUMA560_COM,
        PUMA560_INERTIA,
        limits,
        PUMA560_EFFORT,
        PUMA560_VEL,
        PUMA560_GEAR,
        PUMA560_JM,
        PUMA560_B_MOTOR * PUMA560_GEAR**2,
    )
    flange = FixedFrameSpec("flange", "link_6", p_end, rpy_end)
    tcp = FixedFrameSpec("tcp", "flange", np.zeros(3))
    return ArmSpec("puma560", base, links, joints, [flange, tcp], "flange", "tcp")


# ---------------------------------------------------------------------------- TX90L

#: Standard DH of the TX90L (reference §2.2): rows (theta offset, d, a, alpha).
TX90L_DH = np.array(
    [
        [0.0, 0.478, 0.050, -np.pi / 2],
        [-np.pi / 2, 0.050, 0.500, 0.0],
        [np.pi / 2, 0.0, 0.0, np.pi / 2],
        [0.0, 0.550, 0.0, -np.pi / 2],
        [0.0, 0.0, 0.0, np.pi / 2],
        [0.0, 0.100, 0.0, 0.0],
    ]
)
#: Joint origins in the parent link frame [m] (ros-industrial tx90l_macro.xacro).
TX90L_JOINT_XYZ = np.array(
    [
        [0.0, 0.0, 0.478],
        [0.050, 0.0, 0.0],
        [0.0, 0.050, 0.500],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.550],
        [0.0, 0.0, 0.100],
    ]
)
TX90L_AXES = np.array([[0, 0, 1], [0, 1, 0], [0, 1, 0], [0, 0, 1], [0, 1, 0], [0, 0, 1.0]])
TX90L_QLIM_DEG = np.array([[-180, 180], [-130, 147.5], [-145, 145], [-270, 270], [-115, 140], [-270, 270.0]])
TX90L_VEL_DEG = np.array([400.0, 390.0, 420.0, 540.0, 475.0, 760.0])
#: Manual effort limits [N·m] (via ros-industrial); J2 and J3 are replaced, see docstring.
TX90L_EFFORT_MANUAL = np.array([318.0, 130.0, 65.0, 34.0, 29.0, 11.0])
#: Effort limits used in the model [N·m]; J2, J3 from plants/models/generate_urdfs.py.
TX90L_EFFORT = np.array([318.0, 580.0, 190.0, 34.0, 29.0, 11.0])
#: Gear ratios [EST]: Stäubli does not publish them; typical for this class.
TX90L_GEAR = np.array([100.0, 100.0, 100.0, 80.0, 80.0, 50.0])
#: Motor rotor inertias [kg·m²], [EST]: reflected G²·Jm ≈ 0.1-0.3 kg·m² on J1-J3.
TX90L_JM = np.array([2.0e-5, 2.0e-5, 1.5e-5, 5.0e-6, 5.0e-6, 5.0e-6])
#: Viscous friction, joint side [N·m·s/rad], [EST].
TX90L_DAMPING = np.array([8.0, 8.0, 5.0, 1.0, 1.0, 0.3])
#: CAD links of ros-industrial tx90l_macro.xacro: mass, COM, (Ixx Iyy Izz Ixy Ixz Iyz).
TX90L_CAD = [
    (
        "base_link",
        10.733459,
        [0.014288, 0.000001, 0.122264],
        [0.096590, 0.087591, 0.081632, -0.000005, -0.003803, -0.000001],
    ),
    (
        "link_1",
        16.934564,
        [0.019143, 0.024764, -0.064596],
        [0.222318, 0.208959, 0.157081, 0.016499, 0.023794, 0.031663],
    ),
    (
        "link_2",
        14.350897,
        [-0.000007, 0.221192, 0.206856],
        [0.595207, 0.625683, 0.059863, 0.000005, -0.000008, -0.003766],
    ),
    ("link_3", 7.501506, [0.000002, 0.065008, -0.071428], [0.058902, 0.056884, 0.034271, 0.0, 0.000001, -0.003672]),
    (
        "link_4",
        6.420429,
        [-0.001998, 0.049992, 0.360301],
        [0.103999, 0.098782, 0.019071, 0.000003, -0.001379, -0.000007],
    ),
    ("link_5", 0.568760, [0.0, 0.049931, 0.022823], [0.001084, 0.001123, 0.000383, 0.0, 0.0, 0.000001]),
    ("link_6", 0.030977, [-0.000243, 0.050000, -0.006293], [0.000012, 0.000011, 0.000022, 0.0, 0.0, 0.0]),
]
TX90L_ARM_MASS = 114.0
TX90L_GRIPPER_MASS = 6.0
TX90L_GRIPPER_RADIUS = 0.05
TX90L_GRIPPER_LENGTH = 0.15
TX90L_TCP_OFFSET = 0.20


def _inertia_matrix(ixx, iyy, izz, ixy, ixz, iyz) -> np.ndarray:
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def tx90l_spec() -> ArmSpec:
    """The Stäubli TX90L arm spec (CAD inertias scaled to 114 kg, 6 kg gripper)."""
    cad_total = sum(row[1] for row in TX90L_CAD)
    scale = TX90L_ARM_MASS / cad_total
    bodies = [
        LinkSpec(name, m * scale, np.array(com), _inertia_matrix(*inertia) * scale)
        for name, m, com, inertia in TX90L_CAD
    ]
    joints = []
    for i in range(6):
        joints.append(
            JointSpec(
                name=f"joint_{i + 1}",
                parent=bodies[i].name,
                child=bodies[i + 1].name,
                p_PJ=TX90L_JOINT_XYZ[i].copy(),
                rpy_PJ=np.zeros(3),
                axis=TX90L_AXES[i].astype(float),
                lower=np.radians(TX90L_QLIM_DEG[i, 0]),
                upper=np.radians(TX90L_QLIM_DEG[i, 1]),
                effort=TX90L_EFFORT[i],
                velocity=np.radians(TX90L_VEL_DEG[i]),
                gear_ratio=TX90L_GEAR[i],
                rotor_inertia=TX90L_JM[i],
                damping=TX90L_DAMPING[i],
            )
        )
    m_g, r_g, h_g = TX90L_GRIPPER_MASS, TX90L_GRIPPER_RADIUS, TX90L_GRIPPER_LENGTH
    gripper = LinkSpec("gripper", m_g, np.array([0.0, 0.0, 0.5 * h_g]), _solid_cylinder_z(m_g, r_g, h_g))
    # The flange face is 0.1 m above joint 5 along z of link_6 (joint_6 origin is the face).
    flange = FixedFrameSpec("flange", "link_6", np.zeros(3))
    grip = FixedFrameSpec("gripper", "flange", np.zeros(3), link=gripper)
    tcp = FixedFrameSpec("tcp", "flange", np.array([0.0, 0.0, TX90L_TCP_OFFSET]))
    return ArmSpec("tx90l", bodies[0], bodies[1:], joints, [flange, grip, tcp], "flange", "tcp")


# ---------------------------------------------------------------------------- iCub right arm

#: iCubGenova04 ``model.urdf`` [OSS]: (name, parent, xyz [m], rpy [rad], axis) of the six joints in use. The file's
#: axes are unit to 1e-7 only; the spec normalizes them, as Drake does when it reads a URDF.
ICUB_JOINTS = [
    (
        "joint_1",
        "base_link",
        [-0.0134668, 0.120016, 0.1748],
        [-1.570796327, 0.0, 2.094395211],
        [-0.9659259262, 0.0, 0.2588192755],
    ),  # r_shoulder_pitch (composed with the torso at zero)
    (
        "joint_2",
        "link_1",
        [-0.007580465732, 0.0, 0.01421024636],
        [-0.2705976116, -0.2526801546, -1.5015568],
        [-0.258819, 0.0, -0.965926],
    ),  # r_shoulder_roll
    (
        "joint_3",
        "link_2",
        [-0.02534607132, 2.327504273e-07, -0.005387648065],
        [-0.2526895462, 0.008518618321, 0.06703988914],
        [0.9659258439, 0.0, -0.2588189794],
    ),  # r_shoulder_yaw
    ("joint_4", "upper_arm", [0.0, -0.0224999, 0.07926], [0.0, 1.308997007, 0.0], [0.0, 1.0, 0.0]),  # r_elbow
    (
        "joint_5",
        "link_4",
        [-0.0384624299, 0.0224999, -0.005223168194],
        [0.0, 0.0, 0.0],
        [0.9659258439, 0.0, -0.2588189794],
    ),  # r_wrist_prosup
    (
        "joint_6",
        "link_5",
        [-0.1035052089, 7e-06, 0.02519770299],
        [0.0, 0.0, 0.0],
        [0.2588189794, 0.0, 0.9659258439],
    ),  # r_wrist_pitch
]
#: Joint limits [rad] of the same file.
ICUB_QLIM = np.array(
    [
        [-1.6667894357, 0.1745329252],
        [0.0, 2.8064894372],
        [-0.6457718232, 1.3962634016],
        [0.2617993878, 1.8500490071],
        [-1.0471975512, 1.0471975512],
        [-1.3962634016, 0.4363323130],
    ]
)
#: Link inertials [OSS]: (name, mass [kg], COM [m], inertia rpy [rad], (Ixx Iyy Izz Ixy Ixz Iyz) [kg·m²]).
#: ``base_link`` is the chest, moved into the root frame (torso at zero).
ICUB_LINKS = [
    (
        "base_link",
        7.638,
        [0.0417406, -0.000188619, 0.155091],
        [0.0, 0.0, 0.0],
        [0.02605632499, 0.04303248786, 0.04408357255, 0.0001819852299, 0.0004291064091, -2.910753888e-05],
    ),
    (
        "link_1",
        0.114862,
        [-0.01226560141, 3.2e-05, -0.003210642904],
        [0.0, 0.0, 0.0],
        [2.24541e-05, 2.29582e-05, 1.00116e-05, -1.65173e-08, -3.55626e-06, -6.13337e-08],
    ),  # r_shoulder_1
    (
        "link_2",
        0.238162,
        [-0.02141417094, 0.0002717252726, -0.01944023445],
        [0.0, 0.0, 0.0],
        [0.000158626, 0.000206526, 0.000104956, -1.12091e-07, 1.02574e-05, 1.19785e-06],
    ),  # r_shoulder_2
    (
        "link_3",
        0.35913,
        [-0.02676207669, -7e-06, 0.01469992077],
        [0.0, 0.0, 0.0],
        [0.000142333, 0.000197746, 0.000151821, 3.60361e-07, 4.94445e-05, 2.65919e-07],
    ),  # r_shoulder_3
    (
        "link_4",
        0.267903,
        [-0.006739129328, 0.0188019, -0.004657692362],
        [0.0, 0.0, 0.0],
        [8.13344e-05, 5.86947e-05, 9.68353e-05, 7.36974e-06, -1.04536e-05, 3.92498e-06],
    ),  # r_elbow_1
    (
        "link_5",
        0.6347,
        [-0.04043911339, -0.000328, 0.005327334484],
        [0.0, 0.0, 0.0],
        [0.000370044, 0.000672279, 0.000553637, -1.65419e-06, 0.00010538, 1.1456e-06],
    ),  # r_forearm
    (
        "link_6",
        0.0362615,
        [0.0009861019555, -0.001176, 0.004101327367],
        [0.0, 0.0, 0.0],
        [5.57722e-06, 5.29845e-06, 1.87724e-06, -3.10462e-08, -9.44554e-07, -1.59685e-07],
    ),  # r_wrist_1
    (
        "upper_arm",
        0.745104,
        [-0.006087, 0.000126, 0.0293121],
        [0.0, 1.308997007, 0.0],
        [0.000509527, 0.000668487, 0.000599254, 1.19292e-06, -1.17426e-05, 1.13363e-06],
    ),  # r_upper_arm
    (
        "hand",
        0.248289,
        [-0.06466816372, 0.0056002, 0.02268129409],
        [0.0, 0.0, 0.0],
        [0.000162381, 0.00043138, 0.00030575, -2.3536e-06, 3.61526e-05, 2.07146e-05],
    ),  # r_hand
]
#: The F/T sensor frame in link 3 (``r_arm_ft_sensor``) [m, rad], [OSS].
ICUB_FT_XYZ, ICUB_FT_RPY = [-0.05089730177, 0.0, 0.02916702962], [0.0, -1.308997007, 0.0]
#: The hand in link 6 (``r_wrist_yaw`` at zero) and the TCP in the hand (``r_hand_dh_frame``) [m, rad], [OSS].
ICUB_HAND_XYZ = [0.0006341064996, -0.0194999, 0.002366518318]
ICUB_TCP_XYZ, ICUB_TCP_RPY = [-0.05765429784, -0.0055568, 0.01369383231], [-1.570796327, -0.2617993198, 3.141592654]
#: Drives [EST], see the module docstring.
ICUB_EFFORT = np.array([24.0, 24.0, 12.0, 10.0, 2.5, 2.5])
ICUB_GEAR, ICUB_JM, ICUB_VEL, ICUB_DAMPING = 100.0, 3.0e-6, 4.0, 0.05


def icub_spec() -> ArmSpec:
    """The iCub right arm on a rigid stand (iCubGenova04 model, wrist yaw locked, F/T sensor in the upper arm)."""
    bodies = {
        name: LinkSpec(name, m, np.array(com), _inertia_matrix(*inertia), np.array(rpy))
        for name, m, com, rpy, inertia in ICUB_LINKS
    }
    joints = [
        JointSpec(
            name=name,
            parent=parent,
            child=f"link_{i + 1}",
            p_PJ=np.array(xyz),
            rpy_PJ=np.array(rpy),
            axis=np.array(axis) / np.linalg.norm(axis),
            lower=ICUB_QLIM[i, 0],
            upper=ICUB_QLIM[i, 1],
            effort=ICUB_EFFORT[i],
            velocity=ICUB_VEL,
            gear_ratio=ICUB_GEAR,
            rotor_inertia=ICUB_JM,
            damping=ICUB_DAMPING,
        )
        for i, (name, parent, xyz, rpy, axis) in enumerate(ICUB_JOINTS)
    ]
    frames = [
        FixedFrameSpec("upper_arm", "link_3", np.array(ICUB_FT_XYZ), np.array(ICUB_FT_RPY), bodies["upper_arm"]),
        FixedFrameSpec("hand", "link_6", np.array(ICUB_HAND_XYZ), np.zeros(3), bodies["hand"]),
        FixedFrameSpec("tcp", "hand", np.array(ICUB_TCP_XYZ), np.array(ICUB_TCP_RPY)),
    ]
    links = [bodies[f"link_{i}"] for i in range(1, 7)]
    return ArmSpec(
        "icub",
        bodies["base_link"],
        links,
        joints,
        frames,
        "hand",
        "tcp",
        ft_sensor="upper_arm",
        model_bodies=("upper_arm", "hand"),
    )


# ---------------------------------------------------------------------------- Schilling Titan II

#: Standard DH of the Titan II [EST], rows (d [m], a [m], alpha [rad]): ROBOOP's structure (azimuth, three
#: parallel pitch joints, wrist yaw, roll), lengths summing to the 1.9 m reach.
TITAN2_DH = np.array(
    [
        [0.30, 0.15, -np.pi / 2],
        [0.0, 0.65, 0.0],
        [0.0, 0.65, 0.0],
        [0.0, 0.15, np.pi / 2],
        [0.0, 0.0, -np.pi / 2],
        [0.30, 0.0, 0.0],
    ]
)
#: Masses [kg], [EST]: base 12 + links = 77 kg, the arm's published weight; the heavy links are the upper arm
#: and forearm with their cylinders.
TITAN2_BASE_MASS = 12.0
TITAN2_MASS = np.array([14.0, 20.0, 16.0, 6.0, 5.0, 4.0])
#: Link radii for the inertias (solid cylinders along the link) [m], [EST].
TITAN2_RADIUS = np.array([0.10, 0.07, 0.06, 0.05, 0.05, 0.05])
TITAN2_QLIM_DEG = np.array([170.0, 120.0, 135.0, 180.0, 120.0, 360.0])
#: Joint-side effort limits [N·m], [DER]: 1.5 times the largest static torque with the paper's 210 N payload at the
#: TCP over q2 in [-90, 90], q3 in [-135, 135], q4 in [-90, 90] deg, q5 in {-90, 0, 90} deg, rounded up to 10 N·m
#: (799, 401, 118, 69 N·m on joints 2-5; a test recomputes it). Joints 1 and 6 carry no static torque: joint 1
#: gets joint 2's actuator class, joint 6 100 N·m [EST].
TITAN2_EFFORT = np.array([1200.0, 1200.0, 610.0, 180.0, 110.0, 100.0])
TITAN2_PAYLOAD_N = 210.0
TITAN2_VEL = np.ones(6)  # rad/s [EST]


def titan2_spec() -> ArmSpec:
    """The Schilling Titan II [EST]: ROBOOP's kinematic structure at a 1.9 m reach, 77 kg, ungeared hydraulic joints
    (gear ratio 1, no rotor: ``plants/hydraulic_actuator.py`` drives them)."""
    base = LinkSpec(
        "base_link", TITAN2_BASE_MASS, np.array([0.0, 0.0, 0.15]), _solid_cylinder_z(TITAN2_BASE_MASS, 0.12, 0.30)
    )
    coms, inertias = [], []
    for (d, a, _), m, r in zip(TITAN2_DH, TITAN2_MASS, TITAN2_RADIUS, strict=True):
        length = max(a, d, 0.1)
        # In the DH frame i, link i runs back along -x over a (or along -z over d): its COM at the middle.
        coms.append(np.array([-a / 2, 0.0, 0.0]) if a > 0 else np.array([0.0, 0.0, -d / 2]))
        axial, lateral = 0.5 * m * r**2, m * (3 * r**2 + length**2) / 12.0
        inertias.append([axial, lateral, lateral] if a > 0 else [lateral, lateral, axial])
    limits = [(-np.radians(x), np.radians(x)) for x in TITAN2_QLIM_DEG]
    links, joints, p_end, rpy_end = _standard_dh_chain(
        TITAN2_DH,
        TITAN2_MASS,
        np.array(coms),
        np.array(inertias),
        limits,
        TITAN2_EFFORT,
        TITAN2_VEL,
        np.ones(6),
        np.zeros(6),
        np.zeros(6),
    )
    flange = FixedFrameSpec("flange", "link_6", p_end, rpy_end)
    tcp = FixedFrameSpec("tcp", "flange", np.zeros(3))
    return ArmSpec("titan2", base, links, joints, [flange, tcp], "flange", "tcp")


ARM_SPECS = {"puma560": puma560_spec, "tx90l": tx90l_spec, "icub": icub_spec, "titan2": titan2_spec}


def arm_spec(name: str) -> ArmSpec:
    """Returns the spec of arm ``name`` (``puma560``, ``tx90l``, ``icub`` or ``titan2``).

    Raises:
        ValueError: naming the unknown arm and the known ones.
    """
    if name not in ARM_SPECS:
        raise ValueError(f"unknown arm '{name}'; known arms: {', '.join(sorted(ARM_SPECS))}")
    return ARM_SPECS[name]()
