"""Arms as profiles: a URDF plus the few things a URDF does not say.

A profile is a small YAML file (schema ``ArmProfile``) beside a robot's URDF: the base link, the TCP frame,
the six actuated joints and per joint the drive data a URDF leaves out (gear ratio, rotor inertia, encoder
resolution; effort and velocity limits when the URDF's are to be replaced), the friction file, the drive kind
(electric, or hydraulic), an in-chain F/T sensor and the joint gains that hold a pose. The four built-in arms
are profiles shipped in ``plants/profiles/`` over their generated URDFs; ``plants/profiles/ur10.yaml`` is one
over a URDF nobody here wrote (the UR10 of the ``example-robot-data`` package).

``LoadArm(arm)`` takes a built-in name (``tx90l``) or a profile's path and returns a ``LoadedArm``: the
profile, the arm's URDF text in the library's canonical names and its ``ArmSpec`` read from that text with
numpy (the independent model the static checks use). The canonical names are what every other module uses:
``base_link``, ``joint_1`` .. ``joint_6`` (the profile's joints in order), ``link_1`` .. ``link_6`` (their
child links), actuators ``joint_k_motor`` and the TCP frame ``tcp``; ``LoadedArm.joint_names`` maps back to
the user's names. The user's file is never edited: the text is rewritten in memory, and

- a ``world`` link welded to the base is dropped (the library places the base on its mount);
- ``<collision>`` elements are dropped (the library's arms touch nothing: contact is the tool's and the
  fixtures', added by the scenarios), and so are ``<gazebo>`` and ``<transmission>`` elements (the profile's
  drive data replace them);
- a visual mesh Drake cannot read (an extension it does not know, a missing file) is skipped, with one warning
  line for the whole model;
- a floating or planar joint, a base link that is not the root of the tree, a joint or link the file does not
  have, a joint that is not revolute, or joints that do not form one serial chain are refused, naming the field.

Units: m, rad, kg, kg·m², N·m, rad/s.

Examples:
    >>> from basesense.plants.arm_profile import LoadArm
    >>> arm = LoadArm("tx90l")
    >>> arm.profile.drive, arm.spec.tcp, len(arm.spec.joints)
    ('electric', 'tcp', 6)
    >>> LoadArm("ur10").joint_names[0]
    'shoulder_pan_joint'
"""

import os
import sys
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load_typed

from basesense.plants.arm_specs import ArmSpec, FixedFrameSpec, JointSpec, LinkSpec
from basesense.plants.validation import ConfigError, check_choice, check_scalar, check_vector, field_prefix

#: The built-in arms, each a profile in ``plants/profiles/``.
BUILTIN_ARMS = ("puma560", "tx90l", "icub", "titan2", "ur10")
#: Drive kinds: ``electric`` (a geared motor per joint, ``plants/drive.py``) or ``hydraulic`` (flow-valve
#: actuators, ``plants/hydraulic_actuator.py``: the command is the joint torque).
DRIVES = ("electric", "hydraulic")
#: How many actuated joints every scenario of the library needs.
NUM_JOINTS = 6
#: Drake's URDF extensions (rotor inertia, gear ratio), written with the ``drake:`` prefix its parser expects.
_DRAKE = "{http://drake.mit.edu}"
ET.register_namespace("drake", "http://drake.mit.edu")
#: Mesh formats Drake 1.51 reads as visual geometry.
VISUAL_MESH_EXTENSIONS = (".obj", ".gltf", ".glb", ".stl", ".dae", ".vtk")


@dataclass
class JointProfile:
    """One actuated joint of a profile.

    Attributes:
        name: The joint's name in the model file.
        gear_ratio: Motor-to-joint gear ratio [-] (joint torque = ratio · motor torque; nonzero, its sign the
            direction); None: the model's ``drake:gear_ratio``, else an error.
        rotor_inertia: Motor rotor inertia, motor side [kg·m²]; None: the model's ``drake:rotor_inertia``, else 0.
        effort: Joint-side effort limit [N·m]; None: the model's ``<limit effort>``.
        velocity: Velocity limit [rad/s]; None: the model's ``<limit velocity>``.
        encoder_resolution: Joint-side encoder resolution [rad/count]; 0: unquantized.
    """

    name: str = ""
    gear_ratio: float | None = None
    rotor_inertia: float | None = None
    effort: float | None = None
    velocity: float | None = None
    encoder_resolution: float = 0.0


@dataclass
class ArmProfile:
    """What a URDF does not say about an arm (YAML, loaded by ``LoadArmProfile``).

    Attributes:
        name: The arm's name (reports, the model instance).
        model: The URDF: a path relative to the profile file, an absolute path, or ``package://NAME/PATH``
            (NAME found in ``packages``, then ``ROS_PACKAGE_PATH``, then ``share/NAME`` of the Python
            environment, where pip-installed ROS packages such as ``example-robot-data`` live).
        packages: Package name -> folder (relative to the profile file) for ``package://`` addresses.
        base_link: The link that stands on the base sensor (the root of the model's tree).
        tcp: The link or frame that is the TCP E.
        flange: The tool mounting face; None: the TCP's.
        joints: The six actuated joints, base to tip.
        friction_file: Joint friction YAML (``plants/friction.py``'s ``FrictionConfig``), relative to the profile.
        drive: ``electric`` or ``hydraulic``.
        ft_sensor: None, or the link whose weld to its parent is a six-axis F/T sensor built into the arm.
        model_bodies: Links welded into the chain that are links of the arm (an estimator's seeded model errors
            perturb them too); the base and the joints' child links are always included.
        hold_kp: Joint-side PD stiffness that holds a pose [N·m/rad] (the static scenario's default).
        hold_kd: Joint-side PD damping that holds a pose [N·m·s/rad].
        joint_stiffness: Joint springs for elastic joints [N·m/rad]; None: the arm has no default.
        joint_damping: Their damping [N·m·s/rad].
        home: A pose inside the limits [rad], clear of singularities, where a scenario written for another arm
            stands this one; None: the scenario's own default pose.
    """

    name: str = ""
    model: str = ""
    packages: dict[str, str] = field(default_factory=dict)
    base_link: str = ""
    tcp: str = ""
    flange: str | None = None
    joints: list[JointProfile] = field(default_factory=list)
    friction_file: str = ""
    drive: str = "electric"
    ft_sensor: str | None = None
    model_bodies: list[str] = field(default_factory=list)
    hold_kp: list[float] = field(default_factory=list)
    hold_kd: list[float] = field(default_factory=list)
    joint_stiffness: list[float] | None = None
    joint_damping: list[float] | None = None
    home: list[float] | None = None

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field (the model file is checked by ``LoadArm``)."""
        for name in ("name", "model", "base_link", "tcp", "friction_file"):
            if not getattr(self, name):
                raise ConfigError(f"{name}: not set")
        check_choice("drive", self.drive, DRIVES)
        if len(self.joints) < NUM_JOINTS:
            raise ConfigError(
                f"joints: {len(self.joints)} given; the library's scenarios need {NUM_JOINTS} actuated joints"
            )
        if len(self.joints) > NUM_JOINTS:
            raise ConfigError(
                f"joints: {len(self.joints)} given; give the {NUM_JOINTS} the library drives (weld "
                "the others in the model)"
            )
        names = [j.name for j in self.joints]
        for i, joint in enumerate(self.joints):
            with field_prefix(f"joints[{i}]."):
                if not joint.name:
                    raise ConfigError("name: not set")
                if names.count(joint.name) > 1:
                    raise ConfigError(f"name: {joint.name!r} is listed twice")
                if joint.gear_ratio is not None and check_scalar("gear_ratio", joint.gear_ratio) == 0:
                    raise ConfigError(
                        "gear_ratio: 0; a motor drives its joint through a nonzero ratio (its sign is the direction)"
                    )
                if joint.rotor_inertia is not None:
                    check_scalar("rotor_inertia", joint.rotor_inertia, nonnegative=True)
                for limit in ("effort", "velocity"):
                    if getattr(joint, limit) is not None:
                        check_scalar(limit, getattr(joint, limit), positive=True)
                check_scalar("encoder_resolution", joint.encoder_resolution, nonnegative=True)
        check_vector("hold_kp", self.hold_kp, size=NUM_JOINTS, nonnegative=True)
        check_vector("hold_kd", self.hold_kd, size=NUM_JOINTS, nonnegative=True)
        if (self.joint_stiffness is None) != (self.joint_damping is None):
            raise ConfigError("joint_stiffness: give it with joint_damping, or neither")
        if self.joint_stiffness is not None:
            check_vector("joint_stiffness", self.joint_stiffness, size=NUM_JOINTS, positive=True)
            check_vector("joint_damping", self.joint_damping, size=NUM_JOINTS, nonnegative=True)
        if self.home is not None:
            check_vector("home", self.home, size=NUM_JOINTS)


@dataclass
class LoadedArm:
    """An arm ready to build: its profile, canonical URDF text and numpy model.

    Attributes:
        profile: The profile as loaded.
        source: The profile file.
        urdf_text: The model in the library's canonical names (module docstring).
        spec: Links, joints and frames read from ``urdf_text`` with numpy (no Drake), joint data resolved.
        joint_names: The user's names of joints 1..6.
        friction_file: The friction YAML's absolute path.
        skipped_meshes: Visual meshes left out (Drake cannot read them).
    """

    profile: ArmProfile
    source: Path
    urdf_text: str
    spec: ArmSpec
    joint_names: tuple[str, ...]
    friction_file: Path
    skipped_meshes: tuple[str, ...] = ()

    @property
    def name(self) -> str:
        """The arm's name."""
        return self.profile.name

    def effort_limits(self) -> np.ndarray:
        """Joint-side effort limits of joints 1..6 [N·m]."""
        return np.array([j.effort for j in self.spec.joints])

    def gear_ratios(self) -> np.ndarray:
        """Gear ratios of joints 1..6 [-]."""
        return np.array([j.gear_ratio for j in self.spec.joints])

    def reflected_rotor_inertia(self) -> np.ndarray:
        """G²·J_m of joints 1..6, joint side [kg·m²]."""
        return np.array([j.gear_ratio**2 * j.rotor_inertia for j in self.spec.joints])

    def encoder_resolution(self) -> np.ndarray:
        """Joint-side encoder resolution of joints 1..6 [rad/count] (0: unquantized)."""
        return np.array([j.encoder_resolution for j in self.profile.joints], float)


def ProfilePath(arm: str) -> Path:
    """The profile file of ``arm``: a built-in name or a path to a profile YAML.

    Raises:
        ConfigError: ``arm`` is neither a built-in name nor an existing file.
    """
    if arm in BUILTIN_ARMS:
        return Path(str(resources.files("basesense.plants.profiles").joinpath(f"{arm}.yaml")))
    path = Path(arm)
    if arm.endswith((".yaml", ".yml")) or os.sep in arm:
        if not path.is_file():
            raise ConfigError(f"arm: profile {arm!r} is not a file")
        return path.resolve()
    raise ConfigError(f"arm: {arm!r} is neither a built-in arm ({', '.join(BUILTIN_ARMS)}) nor a profile's path")


def LoadArmProfile(path: str | Path) -> ArmProfile:
    """Reads and validates a profile YAML file; errors name the file and the field."""
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"arm: cannot read profile {str(path)!r}: {e}") from None
    try:
        profile = yaml_load_typed(schema=ArmProfile, data=text)
    except Exception as e:  # the loader's own message names the key
        raise ConfigError(f"arm: {path}: {e}") from None
    with field_prefix(f"{path.name}: "):
        profile.validate()
    return profile


def LoadArm(arm: str) -> LoadedArm:
    """The arm named by a built-in name or a profile's path, loaded and checked (cached per profile file).

    Raises:
        ConfigError: one line naming the profile field or the model's element at fault.
    """
    path = ProfilePath(arm)
    return _load(str(path), path.stat().st_mtime_ns)


def IsHydraulic(arm: str) -> bool:
    """True when the arm's joints are hydraulic actuators (the command is the joint torque)."""
    return LoadArm(arm).profile.drive == "hydraulic"


@lru_cache(maxsize=32)
def _load(path: str, _mtime: int) -> LoadedArm:
    source = Path(path)
    profile = LoadArmProfile(source)
    where = f"{source.name}: "
    packages = {name: str((source.parent / folder).resolve()) for name, folder in profile.packages.items()}
    model = _resolve_uri(profile.model, source.parent, packages, where + "model")
    if model.suffix.lower() == ".sdf":
        raise ConfigError(f"{where}model: {str(model)!r} is an SDF file; give the arm's URDF")
    if not model.is_file():
        raise ConfigError(f"{where}model: {str(model)!r} is not a file")
    friction = (source.parent / profile.friction_file).resolve()
    if not friction.is_file():
        raise ConfigError(f"{where}friction_file: {str(friction)!r} is not a file")
    try:
        root = ET.fromstring(model.read_text())
    except (OSError, UnicodeDecodeError, ET.ParseError) as e:
        raise ConfigError(f"{where}model: {str(model)!r} is not a readable URDF: {e}") from None
    with field_prefix(where):
        text, skipped, link_names = _canonical_urdf(root, profile, model, packages)
        spec = _spec_of(ET.fromstring(text), profile, link_names)
    if skipped:
        warnings.warn(
            f"arm {profile.name}: {len(skipped)} visual meshes Drake cannot read are left out (first: {skipped[0]})",
            stacklevel=3,
        )
    return LoadedArm(profile, source, text, spec, tuple(j.name for j in profile.joints), friction, tuple(skipped))


def _resolve_uri(uri: str, base: Path, packages: dict[str, str], name: str) -> Path:
    """A file address of a profile or a URDF (relative, absolute, ``file://`` or ``package://``) as a path."""
    if uri.startswith("file://"):
        return Path(uri[len("file://") :])
    if not uri.startswith("package://"):
        path = Path(uri)
        return path if path.is_absolute() else (base / path).resolve()
    package, _, rest = uri[len("package://") :].partition("/")
    return _find_package(package, base, packages, name) / rest


def _find_package(package: str, base: Path, packages: dict[str, str], name: str) -> Path:
    if package in packages:  # absolute (the profile's, resolved against its folder)
        return (base / packages[package]).resolve()
    candidates = [Path(p) / package for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    candidates += [Path(sys.prefix) / "share" / package]
    candidates += [Path(p) / "cmeel.prefix" / "share" / package for p in sys.path if p]  # pip's ROS packages
    for folder in candidates:
        if folder.is_dir():
            return folder
    raise ConfigError(
        f"{name}: package {package!r} not found (give it under packages:, in ROS_PACKAGE_PATH, "
        "or install it; the UR10's is `pip install example-robot-data`)"
    )


def _tree(root: ET.Element):
    """(links by name, joints by name, parent joint of each child link)."""
    links = {link.get("name"): link for link in root.findall("link")}
    joints = {joint.get("name"): joint for joint in root.findall("joint")}
    parent_joint = {}
    for joint in joints.values():
        parent_joint[joint.find("child").get("link")] = joint
    return links, joints, parent_joint


def _canonical_urdf(root: ET.Element, profile: ArmProfile, model: Path, packages: dict) -> tuple[str, list, dict]:
    """(the model's URDF text in canonical names with the profile's drive data, the visual meshes skipped, the
    user's link names -> canonical ones); see the module docstring."""
    links, joints, parent_joint = _tree(root)
    for joint in joints.values():
        if joint.get("type") in ("floating", "planar"):
            raise ConfigError(
                f"model: joint {joint.get('name')!r} is {joint.get('type')}; the arm must stand on its "
                "base (a fixed base link), not float"
            )
    if profile.base_link not in links:
        raise ConfigError(f"base_link: the model has no link {profile.base_link!r}")
    above = parent_joint.get(profile.base_link)
    if above is not None:  # a world link welded to the base is ROS's habit; anything else is refused
        parent = above.find("parent").get("link")
        if parent != "world" or above.get("type") != "fixed" or parent in parent_joint:
            raise ConfigError(
                f"base_link: {profile.base_link!r} hangs from {parent!r} through joint "
                f"{above.get('name')!r}; the base link must be the root of the model's tree"
            )
        root.remove(above)
        root.remove(links.pop("world"))
        joints.pop(above.get("name"))
    roots = [name for name in links if name not in {j.find("child").get("link") for j in joints.values()}]
    if roots != [profile.base_link]:
        raise ConfigError(
            f"model: the tree has roots {roots}; only the base link {profile.base_link!r} may be one "
            "(a second root would float)"
        )
    _, _, parent_joint = _tree(root)
    for i, jp in enumerate(profile.joints):
        joint = joints.get(jp.name)
        if joint is None:
            raise ConfigError(f"joints[{i}].name: the model has no joint {jp.name!r}")
        if joint.get("type") not in ("revolute", "continuous"):
            raise ConfigError(
                f"joints[{i}].name: joint {jp.name!r} is {joint.get('type')}; the library drives revolute joints"
            )
        if i > 0:  # joint i must hang from joint i-1's child through fixed joints only
            link, previous = joint.find("parent").get("link"), joints[profile.joints[i - 1].name]
            while link != previous.find("child").get("link"):
                up = parent_joint.get(link)
                if up is None or up.get("type") != "fixed":
                    raise ConfigError(
                        f"joints[{i}].name: joint {jp.name!r} does not follow "
                        f"{profile.joints[i - 1].name!r} in one serial chain"
                    )
                link = up.find("parent").get("link")
    for name, what in ((profile.tcp, "tcp"), (profile.flange, "flange"), (profile.ft_sensor, "ft_sensor")):
        if name is not None and name not in links:
            raise ConfigError(f"{what}: the model has no link {name!r}")
    for i, name in enumerate(profile.model_bodies):
        if name not in links:
            raise ConfigError(f"model_bodies[{i}]: the model has no link {name!r}")

    link_names = {profile.base_link: "base_link"}
    for k, jp in enumerate(profile.joints, start=1):
        link_names[joints[jp.name].find("child").get("link")] = f"link_{k}"
    if profile.tcp not in link_names:
        link_names[profile.tcp] = "tcp"
    canonical = set(link_names.values())
    for name in links:  # a user's link that happens to carry a canonical name moves aside
        if name not in link_names and name in canonical | {f"link_{k}" for k in range(1, 7)} | {"tcp"}:
            link_names[name] = f"model_{name}"
    joint_names = {jp.name: f"joint_{k}" for k, jp in enumerate(profile.joints, start=1)}
    for name in joints:
        if name not in joint_names and name in {f"joint_{k}" for k in range(1, 7)}:
            joint_names[name] = f"model_{name}"

    drive_data = _model_drive_data(root)
    for tag in ("transmission", "gazebo"):
        for element in root.findall(tag):
            root.remove(element)
    skipped = []
    for link in root.findall("link"):
        for collision in link.findall("collision"):
            link.remove(collision)
        for visual in link.findall("visual"):
            mesh = visual.find("geometry/mesh")
            if mesh is None:
                continue
            path = _resolve_uri(mesh.get("filename", ""), model.parent, packages, "model mesh")
            if path.suffix.lower() not in VISUAL_MESH_EXTENSIONS or not path.is_file():
                link.remove(visual)
                skipped.append(str(path))
            else:
                mesh.set("filename", path.as_uri())
        if link.find("visual/material") is not None:
            for material in link.iter("material"):
                material.attrib.setdefault("name", f"{link.get('name')}_material")
        link.set("name", link_names.get(link.get("name"), link.get("name")))
    for joint in root.findall("joint"):
        for end in ("parent", "child"):
            element = joint.find(end)
            element.set("link", link_names.get(element.get("link"), element.get("link")))
        joint.set("name", joint_names.get(joint.get("name"), joint.get("name")))
        _normalize_joint(joint)
    for k, (jp, joint) in enumerate(
        zip(profile.joints, [root.find(f"./joint[@name='joint_{k}']") for k in range(1, 7)], strict=True), start=1
    ):
        _apply_drive(joint, jp, k, root, drive_data.get(jp.name, (None, None)))
    root.set("name", profile.name)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n", skipped, link_names


def _model_drive_data(root: ET.Element) -> dict[str, tuple[float | None, float | None]]:
    """Joint name -> (gear ratio, rotor inertia) from the model's Drake transmission tags, where it has them."""
    out = {}
    for transmission in root.findall("transmission"):
        joint, actuator = transmission.find("joint"), transmission.find("actuator")
        if joint is None or actuator is None:
            continue
        values = [actuator.find(_DRAKE + tag) for tag in ("gear_ratio", "rotor_inertia")]
        out[joint.get("name")] = tuple(None if v is None else float(v.get("value")) for v in values)
    return out


def _normalize_joint(joint: ET.Element) -> None:
    """Every joint gets an explicit origin (xyz and rpy), and a moving one an axis (URDF's default x)."""
    origin = joint.find("origin")
    if origin is None:
        origin = ET.SubElement(joint, "origin")
    origin.set("xyz", origin.get("xyz", "0 0 0"))
    origin.set("rpy", origin.get("rpy", "0 0 0"))
    if joint.get("type") != "fixed" and joint.find("axis") is None:
        ET.SubElement(joint, "axis", xyz="1 0 0")


def _apply_drive(joint: ET.Element, jp: JointProfile, k: int, root: ET.Element, model: tuple) -> None:
    """The profile's limits on joint k and a Drake transmission with its rotor inertia and gear ratio."""
    name = f"joints[{k - 1}]"
    limit = joint.find("limit")
    if limit is None:
        limit = ET.SubElement(joint, "limit", lower="-inf", upper="inf")
    if joint.get("type") == "continuous":  # a revolute joint without position limits
        joint.set("type", "revolute")
        limit.set("lower", "-inf")
        limit.set("upper", "inf")
    for attr in ("effort", "velocity"):
        value = getattr(jp, attr)
        if value is None:
            value = float(limit.get(attr, "nan"))
            if not (np.isfinite(value) and value > 0):
                raise ConfigError(
                    f"{name}.{attr}: not set, and the model's joint {jp.name!r} gives no finite {attr} limit"
                )
        limit.set(attr, repr(float(value)))
    if joint.find("dynamics") is None:
        ET.SubElement(joint, "dynamics", damping="0")
    gear = jp.gear_ratio if jp.gear_ratio is not None else model[0]
    rotor = jp.rotor_inertia if jp.rotor_inertia is not None else model[1]
    if gear is None:
        raise ConfigError(f"{name}.gear_ratio: not set, and the model gives none for {jp.name!r}")
    if not (np.isfinite(gear) and gear != 0):
        raise ConfigError(f"{name}.gear_ratio: the model's {gear!r} for {jp.name!r} is not a finite nonzero number")
    transmission = ET.SubElement(root, "transmission", name=f"joint_{k}_transmission")
    ET.SubElement(transmission, "type").text = "transmission_interface/SimpleTransmission"
    ET.SubElement(
        ET.SubElement(transmission, "joint", name=f"joint_{k}"), "hardwareInterface"
    ).text = "EffortJointInterface"
    actuator = ET.SubElement(transmission, "actuator", name=f"joint_{k}_motor")
    ET.SubElement(actuator, _DRAKE + "rotor_inertia", value=repr(float(rotor or 0.0)))
    ET.SubElement(actuator, _DRAKE + "gear_ratio", value=repr(float(gear)))


def _floats(text: str | None, size: int, default: float = 0.0) -> np.ndarray:
    if text is None:
        return np.full(size, default)
    return np.array([float(x) for x in text.split()])


def _link_spec(link: ET.Element) -> LinkSpec:
    inertial = link.find("inertial")
    if inertial is None:
        return LinkSpec(link.get("name"), 0.0, np.zeros(3), np.zeros((3, 3)))
    origin = inertial.find("origin")
    i = inertial.find("inertia")
    get = (lambda a: float(i.get(a, "0"))) if i is not None else (lambda a: 0.0)
    inertia = np.array(
        [
            [get("ixx"), get("ixy"), get("ixz")],
            [get("ixy"), get("iyy"), get("iyz")],
            [get("ixz"), get("iyz"), get("izz")],
        ]
    )
    mass = inertial.find("mass")
    return LinkSpec(
        link.get("name"),
        float(mass.get("value")) if mass is not None else 0.0,
        _floats(origin.get("xyz") if origin is not None else None, 3),
        inertia,
        _floats(origin.get("rpy") if origin is not None else None, 3),
    )


def _spec_of(root: ET.Element, profile: ArmProfile, link_names: dict[str, str]) -> ArmSpec:
    """The canonical URDF read into an ArmSpec with numpy only (the independent model of ``chain_kinematics``)."""
    links = {link.get("name"): link for link in root.findall("link")}
    joints, fixed = [], []
    for k in range(1, 7):
        j = root.find(f"./joint[@name='joint_{k}']")
        actuator = root.find(f"./transmission[@name='joint_{k}_transmission']/actuator")
        limit, origin, dynamics = j.find("limit"), j.find("origin"), j.find("dynamics")
        axis = _floats(j.find("axis").get("xyz"), 3)
        joints.append(
            JointSpec(
                f"joint_{k}",
                j.find("parent").get("link"),
                j.find("child").get("link"),
                _floats(origin.get("xyz"), 3),
                _floats(origin.get("rpy"), 3),
                axis / np.linalg.norm(axis),
                float(limit.get("lower", "-inf")),
                float(limit.get("upper", "inf")),
                float(limit.get("effort")),
                float(limit.get("velocity")),
                float(actuator.find(_DRAKE + "gear_ratio").get("value")),
                float(actuator.find(_DRAKE + "rotor_inertia").get("value")),
                float(dynamics.get("damping", "0")),
            )
        )
    for j in root.findall("joint"):
        if j.get("type") != "fixed":
            continue
        child, origin = j.find("child").get("link"), j.find("origin")
        body = _link_spec(links[child])
        fixed.append(
            FixedFrameSpec(
                child,
                j.find("parent").get("link"),
                _floats(origin.get("xyz"), 3),
                _floats(origin.get("rpy"), 3),
                body if body.mass > 0 else None,
            )
        )
    named = lambda name: link_names.get(name, name)  # noqa: E731
    return ArmSpec(
        profile.name,
        _link_spec(links["base_link"]),
        [_link_spec(links[j.child]) for j in joints],
        joints,
        fixed,
        named(profile.flange or profile.tcp),
        named(profile.tcp),
        named(profile.ft_sensor) if profile.ft_sensor else "",
        tuple(named(name) for name in profile.model_bodies),
    )
