"""Writes plants/models/{puma560,tx90l,icub,titan2}.urdf from plants/arm_specs.py.

Run ``python -m basesense.plants.models.generate_urdfs`` after changing a number in arm_specs.py; the test
suite checks that the committed URDFs equal what this script writes. With
``--effort-check`` it prints the static gravity torques over the calibration grid of
Gattringer et al. 2021 §4.4 that the TX90L J2/J3 effort limits are derived from.

Visual geometry (illustration only: no collision, no effect on the dynamics) is sized from each
link's kinematics: a sphere at the link's origin (its joint housing, radius from the link's mass)
and a cylinder from there to the origin of every joint and frame the link carries; the flange is a
disc, the gripper a box, the TCP a small marker sphere.

Examples:
    >>> from basesense.plants.arm_specs import arm_spec
    >>> from basesense.plants.models.generate_urdfs import urdf_text
    >>> text = urdf_text(arm_spec("tx90l"))
    >>> text.count("<visual>") >= text.count("<link ")  # every link drawn
    True
    >>> all(f'<link name="{n}">' in text for n in ("base_link", "link_6", "tcp"))
    True
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix

from basesense.plants.arm_specs import ARM_SPECS, ArmSpec, LinkSpec, arm_spec
from basesense.plants.chain_kinematics import is_outboard, link_poses

#: Where the URDFs live: this folder (in the source tree, the one the package installs from).
MODELS = Path(__file__).resolve().parent
GRAVITY = 9.81


def _f(x: float) -> str:
    """A number as the shortest text that reads back as the same double (Python's repr): exact, so the files hold
    what the model computes. A computed value (an inertia's principal frame from LAPACK) can differ in its last ulp
    between CPUs (numpy's BLAS picks its kernel per CPU); the tests compare the files within 1e-12 for that."""
    return repr(float(x))


def _vec(v) -> str:
    return " ".join(_f(x) for x in v)


def _inertial(link: LinkSpec) -> str:
    inertia = link.I_Lcm_F
    return (
        f'    <inertial>\n      <origin xyz="{_vec(link.p_LoLcm_L)}" rpy="{_vec(link.R_LF_rpy)}"/>\n'
        f'      <mass value="{_f(link.mass)}"/>\n'
        f'      <inertia ixx="{_f(inertia[0, 0])}" iyy="{_f(inertia[1, 1])}" '
        f'izz="{_f(inertia[2, 2])}" ixy="{_f(inertia[0, 1])}" ixz="{_f(inertia[0, 2])}" '
        f'iyz="{_f(inertia[1, 2])}"/>\n    </inertial>\n'
    )


#: Link colours (RGBA): the TX90L in Stäubli's yellow, the PUMA in grey, the iCub in white; fixtures darker.
COLOURS = {"tx90l": "1 0.78 0.1 1", "puma560": "0.72 0.72 0.74 1", "icub": "0.9 0.9 0.92 1"}
FIXTURE_COLOUR = "0.25 0.25 0.28 1"


def _radius(mass: float) -> float:
    """Visual radius of a link [m] from its mass [kg]: 2.5 cm per kg^(1/3), 2-9 cm."""
    return float(np.clip(0.025 * max(mass, 0.0) ** (1.0 / 3.0), 0.02, 0.09))


def _visual(geometry: str, xyz, rpy, rgba: str, material: str) -> str:
    """A visual element; its material is named (urdfdom, the parser of ROS, RViz and Pinocchio, refuses a
    material without a name)."""
    return (
        f'    <visual>\n      <origin xyz="{_vec(xyz)}" rpy="{_vec(rpy)}"/>\n'
        f"      <geometry>{geometry}</geometry>\n"
        f'      <material name="{material}"><color rgba="{rgba}"/></material>\n    </visual>\n'
    )


def _segment(p, r: float, rgba: str, material: str) -> str:
    """A cylinder of radius r from the link origin to p (in the link frame)."""
    p = np.asarray(p, float)
    length = float(np.linalg.norm(p))
    if length < 1e-6:
        return ""
    z = p / length
    axis = np.cross([0.0, 0.0, 1.0], z)
    s, c = np.linalg.norm(axis), float(z[2])
    if s < 1e-12:
        R = RotationMatrix() if c > 0 else RotationMatrix.MakeXRotation(np.pi)
    else:
        R = RotationMatrix(_axis_angle(axis / s, np.arctan2(s, c)))
    rpy = RollPitchYaw(R).vector()
    return _visual(f'<cylinder radius="{_f(r)}" length="{_f(length)}"/>', p / 2, rpy, rgba, material)


def _axis_angle(k, angle: float) -> np.ndarray:
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _link_visuals(spec: ArmSpec, link: LinkSpec) -> str:
    rgba, material = (COLOURS[spec.name], f"{spec.name}_body") if spec.name in COLOURS else (FIXTURE_COLOUR, "fixture")
    r = _radius(link.mass)
    children = [j.p_PJ for j in spec.joints if j.parent == link.name]
    children += [fr.p_PF for fr in spec.fixed_frames if fr.parent == link.name]
    out = _visual(f'<sphere radius="{_f(r)}"/>', np.zeros(3), np.zeros(3), rgba, material)
    return out + "".join(_segment(p, 0.75 * r, rgba, material) for p in children)


def _frame_visuals(spec: ArmSpec, name: str) -> str:
    frame = next(fr for fr in spec.fixed_frames if fr.name == name)
    if frame.link is not None and name in spec.model_bodies:  # a link of the arm (the iCub's upper arm, hand)
        return _link_visuals(spec, frame.link)
    if name == spec.tcp:
        return _visual('<sphere radius="0.008"/>', np.zeros(3), np.zeros(3), "0.9 0.1 0.1 1", "tcp_marker")
    if name == spec.flange:
        disc = '<cylinder radius="0.04" length="0.01"/>'
        return _visual(disc, [0.0, 0.0, -0.005], np.zeros(3), FIXTURE_COLOUR, "fixture")
    # A gripper: a box from its frame to the TCP (the TCP hangs off the same parent, or off the gripper).
    parent = next(fr.parent for fr in spec.fixed_frames if fr.name == name)
    tcp = next(fr for fr in spec.fixed_frames if fr.name == spec.tcp)
    depth = float(np.linalg.norm(tcp.p_PF)) if tcp.parent in (name, parent) else 0.05
    box = f'<box size="0.06 0.05 {_f(depth)}"/>'
    return _visual(box, [0.0, 0.0, 0.5 * depth], np.zeros(3), FIXTURE_COLOUR, "fixture")


def urdf_text(spec: ArmSpec) -> str:
    """URDF text of an arm spec (Drake extensions for rotor inertia and gear ratio)."""
    out = [
        '<?xml version="1.0"?>\n',
        "<!-- Generated by plants/models/generate_urdfs.py from plants/arm_specs.py: do not edit.\n"
        "     Units: m, rad, kg, kg m^2, N m. See plants/arm_specs.py for sources. -->\n",
        f'<robot name="{spec.name}" xmlns:drake="http://drake.mit.edu">\n',
    ]
    for link in [spec.base, *spec.links]:
        out.append(f'  <link name="{link.name}">\n{_inertial(link)}{_link_visuals(spec, link)}  </link>\n')
    for j in spec.joints:
        out.append(
            f'  <joint name="{j.name}" type="revolute">\n'
            f'    <parent link="{j.parent}"/>\n    <child link="{j.child}"/>\n'
            f'    <origin xyz="{_vec(j.p_PJ)}" rpy="{_vec(j.rpy_PJ)}"/>\n'
            f'    <axis xyz="{_vec(j.axis)}"/>\n'
            f'    <limit lower="{_f(j.lower)}" upper="{_f(j.upper)}" effort="{_f(j.effort)}" '
            f'velocity="{_f(j.velocity)}"/>\n'
            f'    <dynamics damping="{_f(j.damping)}"/>\n  </joint>\n'
        )
    for fr in spec.fixed_frames:
        body = _inertial(fr.link) if fr.link is not None else ""
        out.append(f'  <link name="{fr.name}">\n{body}{_frame_visuals(spec, fr.name)}  </link>\n')
        out.append(
            f'  <joint name="{fr.name}_weld" type="fixed">\n'
            f'    <parent link="{fr.parent}"/>\n    <child link="{fr.name}"/>\n'
            f'    <origin xyz="{_vec(fr.p_PF)}" rpy="{_vec(fr.rpy_PF)}"/>\n  </joint>\n'
        )
    for j in spec.joints:
        out.append(
            f'  <transmission name="{j.name}_transmission">\n'
            "    <type>transmission_interface/SimpleTransmission</type>\n"
            f'    <joint name="{j.name}">\n'
            "      <hardwareInterface>EffortJointInterface</hardwareInterface>\n    </joint>\n"
            f'    <actuator name="{j.name}_motor">\n'
            f'      <drake:rotor_inertia value="{_f(j.rotor_inertia)}"/>\n'
            f'      <drake:gear_ratio value="{_f(j.gear_ratio)}"/>\n'
            "    </actuator>\n  </transmission>\n"
        )
    out.append("</robot>\n")
    return "".join(out)


def gravity_torques(spec: ArmSpec, q: np.ndarray, tool_mass: float) -> np.ndarray:
    """Static joint torques [N·m] that hold the arm at q, with a tool mass at the TCP."""
    X = link_poses(spec, q, np.eye(4))
    bodies = [(link.name, link.mass, link.p_LoLcm_L) for link in spec.links]
    bodies += [(f.name, f.link.mass, f.link.p_LoLcm_L) for f in spec.fixed_frames if f.link]
    bodies.append((spec.tcp, tool_mass, np.zeros(3)))
    tau = np.zeros(6)
    for i, joint in enumerate(spec.joints):
        X_J = X[joint.child]
        axis_W = X_J[:3, :3] @ joint.axis
        for name, m, p in bodies:
            if not is_outboard(spec, name, i):
                continue
            p_W = X[name][:3, :3] @ p + X[name][:3, 3]
            f_W = np.array([0.0, 0.0, -m * GRAVITY])
            tau[i] -= np.cross(p_W - X_J[:3, 3], f_W) @ axis_W
    return tau


def calibration_grid_max_torque(spec: ArmSpec, tool_mass: float) -> np.ndarray:
    """Largest |static torque| per joint over the Gattringer §4.4 calibration grid [N·m]."""
    worst = np.zeros(6)
    for q1 in np.radians(np.arange(-135, 136, 45)):
        for q2 in np.radians(np.arange(-5, 91, 5)):
            q = np.array([q1, q2, 0, 0, 0, 0])
            worst = np.maximum(worst, np.abs(gravity_torques(spec, q, tool_mass)))
    return worst


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--effort-check", action="store_true")
    args = parser.parse_args()
    if args.effort_check:
        worst = calibration_grid_max_torque(arm_spec("tx90l"), tool_mass=5.0)
        print("TX90L max static torque over the calibration grid [N m]:", np.round(worst, 1))
        print("1.5x, rounded up to 10 N m:", np.ceil(1.5 * worst / 10) * 10)
        return
    for name in ARM_SPECS:
        path = MODELS / f"{name}.urdf"
        path.write_text(urdf_text(arm_spec(name)))
        print("wrote", path)


if __name__ == "__main__":
    main()
