"""Forward kinematics and mass properties of an arm spec in plain numpy.

An independent computation, used to check Drake (the URDF parsed into a MultibodyPlant)
against the published numbers: it never touches pydrake. Poses are 4x4 homogeneous
transforms; lengths in m, angles in rad, masses in kg.

Examples:
    >>> import numpy as np
    >>> from basesense.plants.arm_specs import arm_spec
    >>> from basesense.plants.chain_kinematics import arm_com
    >>> m, p_WCcm = arm_com(arm_spec("tx90l"), np.zeros(6), np.eye(4))
    >>> round(m, 1)
    120.0
"""

from __future__ import annotations

import numpy as np

from basesense.plants.arm_specs import ArmSpec


def rot_rpy(rpy: np.ndarray) -> np.ndarray:
    """Rotation matrix of URDF roll-pitch-yaw angles [rad]: Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def rpy_of(R: np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw [rad] of a rotation matrix (inverse of ``rot_rpy``)."""
    pitch = np.arcsin(-np.clip(R[2, 0], -1.0, 1.0))
    return np.array([np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])])


def rot_axis(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation by ``angle`` [rad] about the unit ``axis`` (Rodrigues)."""
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def transform(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """4x4 homogeneous transform from a rotation R and a translation p [m]."""
    X = np.eye(4)
    X[:3, :3] = R
    X[:3, 3] = p
    return X


def link_poses(spec: ArmSpec, q: np.ndarray, X_WBase: np.ndarray) -> dict[str, np.ndarray]:
    """Poses X_WL of every link and fixed frame of the arm.

    Args:
        spec: The arm.
        q: Joint angles [rad], shape (6,).
        X_WBase: Pose of the arm's base link frame in W (4x4).

    Returns:
        Mapping from link or frame name to its pose in W (4x4).
    """
    q = np.asarray(q, dtype=float)
    if q.shape != (6,):
        raise ValueError(f"q must have shape (6,), got {q.shape}")
    X = {spec.base.name: np.asarray(X_WBase, dtype=float)}
    # (parent, child, X_PC) of every joint and fixed frame, resolved parent first: a joint may hang
    # from a fixed frame (the iCub's elbow from its upper arm).
    edges = [
        (j.parent, j.child, transform(rot_rpy(j.rpy_PJ), j.p_PJ) @ transform(rot_axis(j.axis, qi), np.zeros(3)))
        for j, qi in zip(spec.joints, q, strict=True)
    ]
    edges += [(f.parent, f.name, transform(rot_rpy(f.rpy_PF), f.p_PF)) for f in spec.fixed_frames]
    while edges:
        ready = [e for e in edges if e[0] in X]
        if not ready:
            raise ValueError(f"{spec.name}: frames {[e[1] for e in edges]} do not hang from the base")
        for parent, child, X_PC in ready:
            X[child] = X[parent] @ X_PC
        edges = [e for e in edges if e[1] not in X]
    return X


def parent_map(spec: ArmSpec) -> dict[str, str]:
    """Each link and fixed frame of the arm mapped to its parent (the base has none)."""
    out = {j.child: j.parent for j in spec.joints}
    out.update({f.name: f.parent for f in spec.fixed_frames})
    return out


def is_outboard(spec: ArmSpec, name: str, joint_index: int) -> bool:
    """True if link or frame ``name`` moves with joint ``joint_index`` (0-based): it is the joint's child
    or hangs from it."""
    parents, child = parent_map(spec), spec.joints[joint_index].child
    while name != child:
        if name not in parents:
            return False
        name = parents[name]
    return True


def dh_flange_pose(dh: np.ndarray, q: np.ndarray, theta_offset: np.ndarray | None = None):
    """Flange pose in the DH base frame from a standard DH table.

    Args:
        dh: Rows (d [m], a [m], alpha [rad]) per joint.
        q: Joint angles [rad].
        theta_offset: Added to q to give the DH theta [rad] (zeros if None).

    Returns:
        4x4 pose of DH frame n in DH frame 0.
    """
    X = np.eye(4)
    offsets = np.zeros(len(q)) if theta_offset is None else theta_offset
    for (d, a, alpha), qi, off in zip(dh, q, offsets, strict=True):
        th = qi + off
        ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(alpha), np.sin(alpha)
        X = X @ np.array(
            [[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]]
        )
    return X


def arm_com(
    spec: ArmSpec,
    q: np.ndarray,
    X_WBase: np.ndarray,
    extra_bodies: list[tuple[str, float, np.ndarray]] | None = None,
) -> tuple[float, np.ndarray]:
    """Total mass and COM position in W of the arm (base link included).

    Args:
        spec: The arm.
        q: Joint angles [rad].
        X_WBase: Pose of the base link frame in W.
        extra_bodies: Optional (parent frame name, mass [kg], p_FoFcm_F [m]) of bodies
            rigidly attached to a frame of the arm (a tool).

    Returns:
        (mass [kg], p_WCcm [m]).
    """
    X = link_poses(spec, q, X_WBase)
    bodies = [(spec.base.name, spec.base)] + [(link.name, link) for link in spec.links]
    bodies += [(f.name, f.link) for f in spec.fixed_frames if f.link is not None]
    m_total = 0.0
    moment = np.zeros(3)
    for name, link in bodies:
        p = X[name][:3, :3] @ link.p_LoLcm_L + X[name][:3, 3]
        m_total += link.mass
        moment += link.mass * p
    for parent, m, p_FoFcm_F in extra_bodies or []:
        p = X[parent][:3, :3] @ np.asarray(p_FoFcm_F) + X[parent][:3, 3]
        m_total += m
        moment += m * p
    return m_total, moment / m_total
