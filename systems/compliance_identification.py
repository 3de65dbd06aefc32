"""Identifying the total compliance from pressing data (Lange et al. §II-E, eqs. 18 and 22).

The robot presses on a fixed contact point and is moved vertically by small Cartesian steps;
at each step the TCP position computed from the *motor-side* encoders (before the joint
compliance) and the sensed force are recorded. The contact stays where it is, so

    z_e = z + c_z · f                                                            (18)

with z_e the contact's height and c_z the third row of the total compliance C: linear in
(z_e, c_z), identified by least squares. With several contact postures of different Jacobians
J_i the joint compliance C_q = diag(c_q) and the environment's c_e separate (eq. 22, the
TCP-frame form: r'_z the third row of the TCP rotation):

    z_e,i = z + r'_z (J_i C_q J_iᵀ + C_e) f

again linear in (z_e,i per posture, c_q, c_e,z). Parameters of different orders of magnitude
are scaled to unit columns before solving (the paper's numerical advice).

Examples:
    >>> import numpy as np
    >>> from basesense.systems.compliance_identification import IdentifyContactCompliance
    >>> f = np.array([[0, 0, 10.0], [0, 0, 20.0], [0, 0, 40.0]])
    >>> z = 0.1 - 3e-6 * f[:, 2]
    >>> fit = IdentifyContactCompliance(z, f)
    >>> round(fit["z_e"], 9), np.round(fit["c_z"] * 1e6, 6).tolist()
    (0.1, [0.0, 0.0, 3.0])
"""

import numpy as np
from numpy.typing import ArrayLike


def _solve_scaled(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least squares with unit-norm columns; (parameters, their standard deviations from the residual)."""
    scale = np.linalg.norm(A, axis=0)
    if np.any(scale == 0):
        raise ValueError("compliance identification: a parameter is not excited by the data (a zero column)")
    As = A / scale
    if np.linalg.matrix_rank(As) < A.shape[1]:
        raise ValueError(
            "compliance identification: the data do not separate the parameters (rank deficient); "
            "add postures or force directions"
        )
    p, res, _, _ = np.linalg.lstsq(As, b, rcond=None)
    dof = max(1, A.shape[0] - A.shape[1])
    sigma2 = float(res[0]) / dof if res.size else 0.0
    cov = sigma2 * np.linalg.inv(As.T @ As)
    return p / scale, np.sqrt(np.diag(cov)) / scale


def IdentifyContactCompliance(z: ArrayLike, f: ArrayLike, force_components: tuple[int, ...] = (2,)) -> dict:
    """Eq. (18) at one contact point.

    Args:
        z: Motor-side TCP heights [m] (N).
        f: Sensed forces [N] (N x 3), the environment's force on the TCP.
        force_components: Which force components enter c_z (vertical pressing: only f_z is excited;
            the others are ~0 besides friction and cannot be identified).

    Returns:
        {"z_e" [m], "c_z" [m/N] (3, zero where not identified), "std": per parameter, "residual_rms_m"}.
    """
    z, f = np.asarray(z, float).ravel(), np.atleast_2d(np.asarray(f, float))
    if f.shape != (z.size, 3) or z.size < len(force_components) + 2:
        raise ValueError("IdentifyContactCompliance: need N >= parameters + 1 samples of z (N) and f (N x 3)")
    cols = list(force_components)
    # z = z_e - c f  ->  [1, -f]·[z_e; c] = z
    A = np.column_stack([np.ones(z.size), -f[:, cols]])
    p, std = _solve_scaled(A, z)
    c = np.zeros(3)
    c[cols] = p[1:]
    return {"z_e": float(p[0]), "c_z": c, "std": std, "residual_rms_m": float(np.sqrt(np.mean((A @ p - z) ** 2)))}


def IdentifyJointCompliance(postures: list[dict], joints: list[int] | None = None) -> dict:
    """Eq. (22) over several contact postures.

    Args:
        postures: Each {"z": (N,) motor-side TCP heights [m], "f": (N x 6) sensed wrench in the TCP
            frame [τ; f], [N·m, N] (Drake order), "J": (6 x n) TCP-frame Jacobian [θ; p] rows, "r_z":
            (3,) third row of the TCP rotation R'}.
        joints: Indices (0-based) of the joints whose compliance is identified; None: every joint the
            data excite. The others are taken as rigid (c_q = 0): vertical pressing with the TCP
            pointing down leaves the joints whose axes only move the TCP sideways (the paper's
            "zero elements in jᵀ_z") unobservable.

    Returns:
        {"c_q" [rad/(N·m)] (n), "c_e_z" [m/N] (the environment's normal compliance, TCP frame z),
        "z_e" [m] per posture, "std" (per parameter: z_e per posture, c_q, c_e_z), "residual_rms_m" [m]}.
    """
    rows, rhs = [], []
    n = np.asarray(postures[0]["J"]).shape[1]
    k = len(postures)
    for i, p in enumerate(postures):
        z, F, J, r = (np.asarray(p[key], float) for key in ("z", "f", "J", "r_z"))
        Jp = J[3:]  # translational rows (TCP frame)
        for zj, Fj in zip(z, F, strict=True):
            # z_e,i = z + r_z · (J C_q Jᵀ F + C_e f): linear in c_q (column per joint) and c_e,z.
            joint_cols = [r @ (Jp[:, q] * (J[:, q] @ Fj)) if joints is None or q in joints else 0.0 for q in range(n)]
            env_col = r[2] * Fj[5]
            row = np.zeros(k + n + 1)
            row[i] = 1.0
            row[k : k + n] = [-c for c in joint_cols]
            row[-1] = -env_col
            rows.append(row)
            rhs.append(zj)
    A, b = np.array(rows), np.array(rhs)
    used = np.linalg.norm(A, axis=0) > 0
    p = np.zeros(A.shape[1])
    std = np.full(A.shape[1], np.nan)
    p[used], std[used] = _solve_scaled(A[:, used], b)
    return {
        "z_e": p[:k],
        "c_q": p[k : k + n],
        "c_e_z": float(p[-1]),
        "std": std,
        "identified_joints": used[k : k + n],
        "residual_rms_m": float(np.sqrt(np.mean((A @ p - b) ** 2))),
    }
