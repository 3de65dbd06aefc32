"""Model-based calibration of the base sensors (Gattringer et al. 2021, §4), numpy/scipy only.

Identification forms:

- load cells, eqs. (2)-(8): h_B,red = Θ1 Θ2(u_w) p_w with p_w = (k_w1, d_w1, k_w2, d_w2,
  k_w3, d_w3), f_wi = k_wi u_wi + d_wi [N/V, N];
- four-spoke plate, eqs. (10)-(14): h_B,red = S_m u_m - h_B,red,off with S_m (3x4) [N/V,
  N·m/V] and h_B,red,off = (f_Bz,off, M_Bx,off, M_By,off);
- reference wrench, eqs. (15)-(17), from the joint-2 holding torque τ2 = i_G2 M_mot,2:

      f_Bz = -(m_rob + m_pay) g
      M_Bx = -sin q1 (s τ2 + m_pay g a1 + M_y,off) + cos q1 (M_x,off - m_pay g y'_pay)
      M_By =  cos q1 (s τ2 + m_pay g a1 + M_y,off) + sin q1 (M_x,off - m_pay g y'_pay)

  Correction (a) to eq. (15): the term M_y,off. The moment of the arm's weight about the
  base splits, in the frame turning with q1, into a lateral part (the paper's M_x,off)
  and a reach part. The joint-2 torque gives the reach part only about the joint-2 axis,
  which sits a1 = 50 mm in front of the joint-1 axis; the distal weight times a1 and link
  1's own COM add a constant reach moment M_y,off that turns with q1 like τ2 does. Without
  its column the fit pushes it into the load-cell gains. A known payload m_pay at the tool
  adds m_pay g a1 to it (and its weight to f_Bz). s = ±1 is the sign relating the joint's
  holding torque to the reach moment (+1 in the paper's Fig. 6 convention).
  Correction (c), found on the way: the robot's base (the part that does not turn with
  q1) puts a constant moment on the sensor that eq. (15) omits; the sensor offsets then
  absorb it and every later estimate is off by it (3 N·m for the TX90L model). It is
  added from the robot model, like m_rob (``static_moment``).
- tilt-aware reference (``TiltColumns``, ``IdentifySensorTiltAware``): eq. (15) takes the base as
  rigid. The mount turns under the arm's moment by θ = diag(C_Bx, C_By) M_Co [rad], and in the
  tilted base every weight above the sensing element leans: a mass m at height z above Bs adds
  m g z θ to the moment about Bs (first order). τ2 is measured in the tilted base, so it already
  holds the lean of the links beyond joint 2 about the joint-2 axis; what it misses is their lean
  at the height z_J2 of that axis and the lean of the base link and link 1. In the frame turning
  with q1 that gives ΔM_lat = g Z_lat θ_lat and ΔM_reach = g Z_reach θ_reach with
  Z_lat = Σ m z over everything above the element and Z_reach = Σ_{base, link 1} m z + m_distal z_J2
  [kg·m] (from the robot model, like m_rob). The two compliances C_Bx, C_By [rad/(N·m)] are
  identified with the rest; the moment they multiply is the reference's own, so the fit iterates
  on it (the correction is ~0.1 % of M: two or three passes).
- static model along a path, eqs. (20)-(21), with an intercept: h_B,red = S rᴮᴱ + h0.

Solver: ``SolveLeastSquares``, SVD of the column-equilibrated regressor with a stated
relative cut-off (``rcond``); it returns parameters, standard errors, residuals, rank and
condition number. A rank-deficient set raises CalibrationError naming the combinations
of parameters the data cannot separate; an ill-conditioned one warns. Combinations known
to be invisible to any base load (the plate's "saddle" bridge pattern) can be fixed at 0
(``fixed_combinations``), the standard gauge fixing of identification.

Examples:
    >>> import numpy as np
    >>> from basesense.systems.calibration import SolveLeastSquares
    >>> A = np.array([[1.0, 0.0], [0.0, 2.0], [1.0, 1.0]])
    >>> fit = SolveLeastSquares(A, A @ [3.0, -1.0], ["a", "b"])
    >>> np.round(fit.parameters, 9).tolist(), fit.rank
    ([3.0, -1.0], 2)
"""

import warnings
from dataclasses import dataclass, field

import numpy as np

GRAVITY = 9.81
#: Default relative singular-value cut-off of the identification [-].
RCOND = 1e-9
#: Condition number (of the equilibrated regressor) above which a warning is issued.
CONDITION_WARNING = 1e6


class CalibrationError(ValueError):
    """The calibration data cannot identify the model (names what cannot be identified)."""


class IllConditionedWarning(UserWarning):
    """The calibration data identify the model only weakly (large condition number)."""


@dataclass
class LeastSquaresResult:
    """Attributes:
    names: Parameter names.
    parameters: Estimates (in the units of each parameter).
    standard_errors: From the residual variance and (ΘᵀΘ)⁻¹ (NaN with no redundancy).
    covariance: Parameter covariance.
    residuals: Q - Θ p.
    rank: Numerical rank of the (constrained) regressor.
    condition_number: Of the column-equilibrated regressor.
    residual_rms: RMS of the residuals.
    fixed: Combinations fixed at zero (text).
    """

    names: list
    parameters: np.ndarray
    standard_errors: np.ndarray
    covariance: np.ndarray
    residuals: np.ndarray
    rank: int
    condition_number: float
    residual_rms: float
    fixed: list = field(default_factory=list)

    def as_dict(self) -> dict:
        """JSON-ready summary."""
        return {
            "names": list(self.names),
            "parameters": self.parameters.tolist(),
            "standard_errors": self.standard_errors.tolist(),
            "rank": self.rank,
            "condition_number": self.condition_number,
            "residual_rms": self.residual_rms,
            "fixed_combinations": list(self.fixed),
        }


def DescribeCombination(vector: np.ndarray, names: list, terms: int = 5) -> str:
    """A parameter-space direction as text, largest coefficients first: ``0.71·a - 0.71·b``."""
    v = np.asarray(vector, float)
    v = v / np.max(np.abs(v))
    order = [i for i in np.argsort(-np.abs(v)) if abs(v[i]) > 1e-6][:terms]
    parts = [f"{'-' if v[i] < 0 else '+'} {abs(v[i]):.3g}·{names[i]}" for i in order]
    text = " ".join(parts).lstrip("+ ")
    return text + (" ..." if np.sum(np.abs(v) > 1e-6) > terms else "")


def SolveLeastSquares(
    Theta: np.ndarray,
    Q: np.ndarray,
    names: list,
    *,
    rcond: float = RCOND,
    fixed_combinations: np.ndarray | None = None,
    fixed_names: list | None = None,
    condition_warning: float = CONDITION_WARNING,
) -> LeastSquaresResult:
    """min ‖Q - Θ p‖ by SVD, with p constrained to C p = 0 for the rows C of ``fixed_combinations``.

    Raises:
        CalibrationError: when the (constrained) regressor has rank < number of free
            parameters; the message lists the combinations the data cannot identify.
    """
    Theta = np.asarray(Theta, float)
    Q = np.asarray(Q, float).ravel()
    m, n = Theta.shape
    if len(names) != n:
        raise ValueError(f"SolveLeastSquares: {len(names)} names for {n} columns")
    if not np.all(np.isfinite(Theta)) or not np.all(np.isfinite(Q)):
        raise CalibrationError("calibration data contain NaN or inf")
    if fixed_combinations is not None and len(fixed_combinations):
        C = np.atleast_2d(np.asarray(fixed_combinations, float))
        _, sc, vct = np.linalg.svd(C)
        N = vct[int(np.sum(sc > 1e-12 * sc.max())) :].T  # basis of {p : C p = 0}
    else:
        N = np.eye(n)
    A = Theta @ N
    scale = np.linalg.norm(A, axis=0)
    scale[scale == 0] = 1.0
    U, s, Vt = np.linalg.svd(A / scale, full_matrices=False)
    rank = int(np.sum(s > rcond * s[0])) if s.size else 0
    if rank < A.shape[1]:
        null = (N @ (Vt[rank:].T / scale[:, None])).T
        combos = [DescribeCombination(v, names) for v in null]
        raise CalibrationError(
            f"calibration data identify {rank} of {A.shape[1]} free parameters; not identifiable: " + "; ".join(combos)
        )
    cond = float(s[0] / s[-1])
    if cond > condition_warning:
        warnings.warn(
            f"calibration is ill-conditioned (condition number {cond:.3g})", IllConditionedWarning, stacklevel=2
        )
    z = (Vt.T @ ((U.T @ Q) / s)) / scale
    p = N @ z
    r = Q - Theta @ p
    dof = m - rank
    sigma2 = float(r @ r / dof) if dof > 0 else np.nan
    cov_z = (Vt.T / s**2) @ Vt
    cov = sigma2 * (N / scale) @ cov_z @ (N / scale).T
    return LeastSquaresResult(
        list(names),
        p,
        np.sqrt(np.abs(np.diag(cov))),
        cov,
        r,
        rank,
        cond,
        float(np.sqrt(np.mean(r**2))) if m else 0.0,
        list(fixed_names or []),
    )


# --- reference wrench (eqs. 15-17, corrected) ----------------------------------------


def ReferenceWrench(
    q1: np.ndarray,
    joint2_torque: np.ndarray,
    total_mass: float,
    shoulder_offset: float,
    *,
    payload_mass: np.ndarray | None = None,
    reach_sign: float = 1.0,
    static_moment: np.ndarray | None = None,
    payload_lateral_offset: float = 0.0,
    g: float = GRAVITY,
) -> tuple[np.ndarray, np.ndarray]:
    """Known part Q̄ and offset columns of eq. (16), stacked per pose as (f_Bz, M_Bx, M_By).

    Args:
        q1: Joint-1 angles [rad] (N).
        joint2_torque: Joint-side holding torque of joint 2, τ2 = i_G2 M_mot,2 [N·m] (N).
        total_mass: m_rob, the robot with its gripper [kg].
        shoulder_offset: a1, joint-2 axis ahead of the joint-1 axis [m].
        payload_mass: Known payload at the tool per pose [kg] (N), default 0.
        reach_sign: s in the module docstring.
        static_moment: (M_Bx, M_By) of the robot's parts that do not turn with q1 (its
            base) about Bo [N·m], from the robot model; default 0 (the paper's eq. 15).
        payload_lateral_offset: The payload's COM off the arm's plane, y' in the frame
            turning with q1 [m] (the TX90L's tool sits 50 mm aside): its weight adds
            -m_pay g y' to the lateral moment, which τ2 does not see.
        g: Gravity [m/s²].

    Returns:
        (Q̄ (3N), offset columns (3N x 2) for (M_x,off, M_y,off)): the base wrench is
        Q̄ + offsets @ (M_x,off, M_y,off).
    """
    q1 = np.asarray(q1, float)
    t2 = np.asarray(joint2_torque, float)
    mp = np.zeros_like(q1) if payload_mass is None else np.asarray(payload_mass, float)
    reach = reach_sign * t2 + mp * g * shoulder_offset
    c, s = np.cos(q1), np.sin(q1)
    m0 = np.zeros(2) if static_moment is None else np.asarray(static_moment, float)
    lateral = -mp * g * payload_lateral_offset
    Q = np.column_stack(
        [-(total_mass + mp) * g, -s * reach + c * lateral + m0[0], c * reach + s * lateral + m0[1]]
    ).ravel()
    cols = np.zeros((3 * q1.size, 2))
    cols[1::3, 0], cols[2::3, 0] = c, s  # M_x,off
    cols[1::3, 1], cols[2::3, 1] = -s, c  # M_y,off (correction a)
    return Q, cols


def LoadCellRegressor(u_w: np.ndarray, theta1: np.ndarray) -> np.ndarray:
    """Θ_w of eqs. (5)-(7): rows (f_Bz, M_Bx, M_By) per pose, columns p_w = (k1, d1, k2, d2, k3, d3)."""
    u_w = np.atleast_2d(np.asarray(u_w, float))
    rows = []
    for u in u_w:
        theta2 = np.zeros((3, 6))
        for i in range(3):
            theta2[i, 2 * i], theta2[i, 2 * i + 1] = u[i], 1.0
        rows.append(theta1 @ theta2)
    return np.vstack(rows)


LOAD_CELL_NAMES = ["k_w1", "d_w1", "k_w2", "d_w2", "k_w3", "d_w3"]
PLATE_NAMES = [
    name
    for r, off in ((1, "f_Bz_off"), (2, "M_Bx_off"), (3, "M_By_off"))
    for name in [f"S_m{r}{c}" for c in range(1, 5)] + [off]
]
OFFSET_NAMES = ["M_x_off", "M_y_off"]
#: The tilt-aware reference's parameters: the mount's rotational compliance about x and y of B [rad/(N·m)].
TILT_NAMES = ["C_Bx", "C_By"]


def PlateCalibration(parameters) -> dict:
    """The plate's {"S_m": sensor matrix (3 x 4) [N/V, N·m/V], "h_off": offsets (3) [N, N·m]} (h = S_m u - h_off)
    from its 15 identified parameters in ``PLATE_NAMES`` order (extra trailing parameters, the M_off, ignored)."""
    p = np.asarray(parameters, float).ravel()
    if p.size < 15:
        raise CalibrationError(f"spoke_plate: 15 parameters (PLATE_NAMES) are needed, got {p.size}")
    return {"S_m": np.vstack([p[0:4], p[5:9], p[10:14]]), "h_off": p[[4, 9, 14]].copy()}


def PlateRegressor(u_m: np.ndarray) -> np.ndarray:
    """Θ_m of eqs. (12)-(13), columns (S_m,1 (4), f_Bz,off, S_m,2, M_Bx,off, S_m,3, M_By,off); h = S u - off."""
    u_m = np.atleast_2d(np.asarray(u_m, float))
    rows = []
    for u in u_m:
        block = np.zeros((3, 15))
        for i in range(3):
            block[i, 5 * i : 5 * i + 4] = u
            block[i, 5 * i + 4] = -1.0
        rows.append(block)
    return np.vstack(rows)


#: The plate's bridge pattern no base load excites (four-fold symmetry): u1 - u2 + u3 - u4.
PLATE_SADDLE = np.array([1.0, -1.0, 1.0, -1.0]) / 2.0


def PlateSaddleConstraints() -> tuple[np.ndarray, list]:
    """Rows fixing S_m,r · saddle = 0 for each row r (3 x 17 with the two offset columns)."""
    C = np.zeros((3, 17))
    for r in range(3):
        C[r, 5 * r : 5 * r + 4] = PLATE_SADDLE
    return C, [f"S_m,{r + 1}·(u1 - u2 + u3 - u4)/2 = 0" for r in range(3)]


@dataclass
class SensorCalibration:
    """An identified base sensor.

    Attributes:
        sensor: "load_cells" or "spoke_plate".
        fit: The least-squares result over (sensor parameters, M_x,off, M_y,off).
        corrected: Whether the M_y,off column (correction a) was used.
    """

    sensor: str
    fit: LeastSquaresResult
    corrected: bool

    def parameter(self, name: str) -> float:
        """One identified parameter by name."""
        return float(self.fit.parameters[self.fit.names.index(name)])

    def reduced_wrench(self, u: np.ndarray, theta1: np.ndarray | None = None) -> np.ndarray:
        """h_B,red = (f_Bz, M_Bx, M_By) [N, N·m] per row of voltages u [V] (N x 3 or N x 4)."""
        u = np.atleast_2d(np.asarray(u, float))
        if self.sensor == "load_cells":
            A = LoadCellRegressor(u, theta1)
            return (A @ self.fit.parameters[:6]).reshape(-1, 3)
        return (PlateRegressor(u) @ self.fit.parameters[:15]).reshape(-1, 3)


def IdentifySensor(
    sensor: str,
    u: np.ndarray,
    reference: np.ndarray,
    offset_columns: np.ndarray,
    *,
    theta1: np.ndarray | None = None,
    corrected: bool = True,
    rcond: float = RCOND,
    tilt_columns: np.ndarray | None = None,
) -> SensorCalibration:
    """Solves eq. (17): Q̄ = [Θ | -offset columns] (p, M_off) for one sensor.

    Args:
        sensor: "load_cells" (u: N x 3 cell voltages, theta1 needed) or "spoke_plate"
            (u: N x 4 bridge voltages; the saddle pattern is fixed at zero).
        u: Voltages [V].
        reference, offset_columns: From ``ReferenceWrench``.
        corrected: False drops the M_y,off column (the paper's eq. 15 as printed).
        rcond: Singular-value cut-off.
        tilt_columns: From ``TiltColumns`` (3N x 2): the base wrench gains ``tilt_columns @ (C_Bx, C_By)`` and
            the two compliances are identified with the rest (``TILT_NAMES``, after the offsets).

    Raises:
        CalibrationError: rank deficiency (names the combinations), unknown sensor.
    """
    if sensor == "load_cells":
        if theta1 is None:
            raise CalibrationError("load_cells: theta1 (the footprint) is needed")
        Theta, names = LoadCellRegressor(u, theta1), list(LOAD_CELL_NAMES)
    elif sensor == "spoke_plate":
        Theta, names = PlateRegressor(u), list(PLATE_NAMES)
    else:
        raise CalibrationError(f"sensor: '{sensor}' is not one of load_cells, spoke_plate")
    cols = offset_columns if corrected else offset_columns[:, :1]
    names += OFFSET_NAMES[: cols.shape[1]]
    if tilt_columns is not None:
        cols = np.hstack([cols, np.asarray(tilt_columns, float)])
        names += TILT_NAMES
    # The base wrench is Q̄ + cols·M_off, and Θ p equals it: Q̄ = Θ p - cols·M_off.
    A = np.hstack([Theta, -cols])
    C = fixed = None
    if sensor == "spoke_plate":
        f_ref = np.asarray(reference, float)[0::3]
        if np.ptp(f_ref) <= 1e-9 * np.max(np.abs(f_ref)):
            # Correction (b): every bridge sees f_Bz through the same pattern Σu, so a
            # constant f_Bz cannot tell the scale of that pattern from the offsets.
            raise CalibrationError(
                "not identifiable: S_m,r·(u1 + u2 + u3 + u4) against the offsets (f_Bz_off, M_Bx_off, M_By_off): "
                "f_Bz of the reference is the same in every pose; add poses with known payloads at the tool"
            )
        C, fixed = PlateSaddleConstraints()
        C = np.hstack([C, np.zeros((3, A.shape[1] - C.shape[1]))]) if A.shape[1] > C.shape[1] else C[:, : A.shape[1]]
    fit = SolveLeastSquares(A, reference, names, rcond=rcond, fixed_combinations=C, fixed_names=fixed)
    return SensorCalibration(sensor, fit, corrected)


def TiltColumns(
    q1: np.ndarray,
    moment_B: np.ndarray,
    heights: np.ndarray,
    *,
    f_Bz: np.ndarray | None = None,
    p_CoBs_B=(0.0, 0.0, 0.0),
    g: float = GRAVITY,
) -> np.ndarray:
    """The base wrench's change per unit rotational compliance of the mount, stacked like ``ReferenceWrench``.

    Args:
        q1: Joint-1 angles [rad] (N).
        moment_B: (M_Bx, M_By) the arm exerts about Bs, in B [N·m] (N x 2): the reference's own.
        heights: (Z_lat, Z_reach) [kg·m] per pose (N x 2), see the module docstring.
        f_Bz: The vertical force on the sensor [N] (N), needed when the mount's elastic centre Co is off the
            vertical through Bs (the tilt follows the moment about Co).
        p_CoBs_B: Bs from Co, in B [m].
        g: Gravity [m/s²].

    Returns:
        (3N x 2): the base wrench gains ``columns @ (C_Bx, C_By)`` [N·m per rad/(N·m)]; the f_Bz rows are 0.

    Examples:
        >>> import numpy as np
        >>> from basesense.systems.calibration import TiltColumns
        >>> T = TiltColumns([0.0], [[0.0, 300.0]], [[80.0, 54.0]])  # reach moment 300 N·m along +y of B
        >>> round(float(T[2, 1] * 2e-6), 4)  # 2 µrad/(N·m): 9.81 · 54 kg·m · 6e-4 rad
        0.3178
    """
    q1 = np.asarray(q1, float).ravel()
    M = np.atleast_2d(np.asarray(moment_B, float)).copy()
    Z = np.atleast_2d(np.asarray(heights, float))
    d = np.asarray(p_CoBs_B, float)
    if f_Bz is not None and np.any(d[:2] != 0.0):
        fz = np.asarray(f_Bz, float).ravel()
        M = M + np.column_stack([d[1] * fz, -d[0] * fz])  # the moment about Co
    c, s = np.cos(q1), np.sin(q1)
    out = np.zeros((3 * q1.size, 2))
    for j in range(2):
        theta = np.zeros_like(M)
        theta[:, j] = M[:, j]  # the tilt per unit C_Bj [rad per rad/(N·m)]
        lat, reach = c * theta[:, 0] + s * theta[:, 1], -s * theta[:, 0] + c * theta[:, 1]
        d_lat, d_reach = g * Z[:, 0] * lat, g * Z[:, 1] * reach
        out[1::3, j], out[2::3, j] = c * d_lat - s * d_reach, s * d_lat + c * d_reach
    return out


def IdentifySensorTiltAware(
    sensor: str,
    u: np.ndarray,
    reference: np.ndarray,
    offset_columns: np.ndarray,
    q1: np.ndarray,
    heights: np.ndarray,
    *,
    theta1: np.ndarray | None = None,
    p_CoBs_B=(0.0, 0.0, 0.0),
    compliance=None,
    rcond: float = RCOND,
    iterations: int = 20,
    tol: float = 1e-9,
) -> SensorCalibration:
    """``IdentifySensor`` with the tilt-aware reference: also identifies the mount's compliance (C_Bx, C_By), or
    takes it as known.

    The tilt multiplies the reference moment, which holds the unknown offsets, so the fit is repeated with the
    moment of the previous pass (starting from the rigid fit) until the offsets change by less than ``tol``
    relative; the correction is ~0.1 % of the moment, so it converges in a few passes.

    Args:
        sensor, u, reference, offset_columns, theta1, rcond: As ``IdentifySensor`` (corrected eq. 15).
        q1: Joint-1 angles of the poses [rad] (N).
        heights: (Z_lat, Z_reach) per pose [kg·m] (N x 2) (``TiltColumns``).
        p_CoBs_B: Bs from the mount's elastic centre Co, in B [m].
        compliance: (C_Bx, C_By) [rad/(N·m)] known from the mount's design (its FE or beam model, the cells'
            datasheet): the lean joins the reference and only the sensor and the offsets are fitted (the
            result's names then hold no ``TILT_NAMES``). None identifies them.

    Raises:
        CalibrationError: as ``IdentifySensor``; or the passes do not converge.
    """
    Q = np.asarray(reference, float).ravel()
    f_Bz = Q[0::3]
    cal = IdentifySensor(sensor, u, Q, offset_columns, theta1=theta1, rcond=rcond)
    m_off = cal.fit.parameters[-2:]
    tilt = np.zeros((Q.size, 2))
    known = compliance is not None
    C = np.asarray(compliance, float) if known else np.zeros(2)
    for _ in range(int(iterations)):
        moment = (Q + offset_columns @ m_off + tilt @ C).reshape(-1, 3)[:, 1:]
        tilt = TiltColumns(q1, moment, heights, f_Bz=f_Bz, p_CoBs_B=p_CoBs_B)
        if known:
            cal = IdentifySensor(sensor, u, Q + tilt @ C, offset_columns, theta1=theta1, rcond=rcond)
            new_off = cal.fit.parameters[-2:]
        else:
            cal = IdentifySensor(sensor, u, Q, offset_columns, theta1=theta1, rcond=rcond, tilt_columns=tilt)
            new_off, C = cal.fit.parameters[-4:-2], cal.fit.parameters[-2:]
        if np.max(np.abs(new_off - m_off)) <= tol * max(1.0, np.max(np.abs(new_off))):
            return cal
        m_off = new_off
    raise CalibrationError(f"tilt-aware reference: the offsets did not converge in {iterations} passes")


def FitStaticPathModel(r_BE: np.ndarray, h_red: np.ndarray, rcond: float = RCOND) -> LeastSquaresResult:
    """Eq. (20) with an intercept: h_B,red,i = S_i · r_BE + h0_i for i = f_Bz, M_Bx, M_By.

    Args:
        r_BE: EE positions in B along the path [m] (m x 3).
        h_red: Measured reduced base wrench at those points (m x 3).

    Returns:
        LeastSquaresResult over (S_1 (3), h0_1, S_2, h0_2, S_3, h0_3).
    """
    r = np.atleast_2d(np.asarray(r_BE, float))
    blocks = []
    for p in r:
        block = np.zeros((3, 12))
        for i in range(3):
            block[i, 4 * i : 4 * i + 3] = p
            block[i, 4 * i + 3] = 1.0
        blocks.append(block)
    return SolveLeastSquares(
        np.vstack(blocks), np.asarray(h_red, float).ravel(), list(STATIC_PATH_MODEL_NAMES), rcond=rcond
    )


STATIC_PATH_MODEL_NAMES = [f"{w}_{c}" for w in ("f_Bz", "M_Bx", "M_By") for c in ("x", "y", "z", "0")]


def StaticPathModel(parameters) -> LeastSquaresResult:
    """An eq. (20) model from its 12 parameters (``FitStaticPathModel``'s order: S_1 [N/m] (3), h0_1 [N], then
    M_Bx's and M_By's [N·m/m, N·m]), e.g. read back from a config; no statistics (NaN)."""
    p = np.asarray(parameters, float).ravel()
    if p.size != 12 or not np.all(np.isfinite(p)):
        raise CalibrationError(f"static path model: needs 12 finite parameters, got {p.size}")
    nan = np.full(12, np.nan)
    return LeastSquaresResult(
        list(STATIC_PATH_MODEL_NAMES), p, nan, np.full((12, 12), np.nan), np.array([]), 12, np.nan, np.nan
    )


def PredictStaticPathModel(fit: LeastSquaresResult, r_BE: np.ndarray) -> np.ndarray:
    """h_B,red from the eq. (20) model at EE positions r_BE (m x 3)."""
    P = fit.parameters.reshape(3, 4)
    r = np.atleast_2d(np.asarray(r_BE, float))
    return r @ P[:, :3].T + P[:, 3]
