"""Which EE wrench directions a sensor layout can see, at a pose.

Every layout measures a linear map of the external wrench on the EE, F_E_W = [τ; f] at Eo
in W (the arm at rest, its own loads compensated):

- ``base_reduced``: (f_Bz, M_Bx, M_By) = S T(p_BoEo) F (3 x 6; Gattringer eq. 23);
- ``base_full``: the 6-axis base wrench T(p_BoEo) F (6 x 6);
- ``joint_torques``: τ = Jᵀ F with J the EE's geometric Jacobian [ω; v] (6 x 6): one torque
  sensor per joint, or the rows of the joints that have one (``joints``: the iCub's four, 4 x 6);
- ``in_chain``: a 6-axis F/T sensor at the origin of link k, or of the body named k (the iCub's
  ``upper_arm``): T(p_SoEo) F (6 x 6).

The singular values of the map say how well each direction is seen; right singular
vectors with σ below ``tol``·σ_max are the unobservable directions. Joint torque sensors
go blind where J loses rank: a force whose line of action meets every joint axis loads no
joint (the iCub paper's observation), while a base or in-chain sensor still sees it.

Examples:
    >>> from basesense.systems.arm_model import ArmModel
    >>> from basesense.systems.observability import EEWrenchObservability
    >>> model = ArmModel("tx90l")
    >>> obs = EEWrenchObservability("base_reduced", model, [0, 0.5, 0.5, 0, 0.5, 0])
    >>> obs.rank
    3
"""

from dataclasses import dataclass

import numpy as np

from basesense.systems.arm_model import ArmModel
from basesense.systems.ee_wrench_solver import ReducedMap, ShiftMatrix

LAYOUTS = ("base_reduced", "base_full", "joint_torques", "in_chain")


@dataclass
class Observability:
    """Attributes:
    layout: The sensor layout.
    singular_values: Of its measurement map, largest first.
    rank: Number with σ > tol·σ_max.
    unobservable: Unit EE-wrench directions [τ; f] it cannot see (rows).
    condition_number: σ_max / σ_min (inf when rank-deficient).
    """

    layout: str
    singular_values: np.ndarray
    rank: int
    unobservable: np.ndarray
    condition_number: float


def MeasurementMap(
    layout: str, model: ArmModel, q, *, link: int | str | None = None, joints: list[int] | None = None
) -> np.ndarray:
    """The matrix from F_E_W [τ; f] to the layout's measurements at pose q.

    Args:
        layout: One of ``LAYOUTS``.
        model: The arm.
        q: Pose [rad].
        link: ``in_chain`` only: the sensor's link (1..6) or body name.
        joints: ``joint_torques`` only: the joints (1..6) that carry a torque sensor; all six if None.
    """
    model.set_q(q)
    p = model.p_BoEo()
    if layout == "base_reduced":
        return ReducedMap(p)
    if layout == "base_full":
        return ShiftMatrix(p)
    if layout == "joint_torques":
        rows = list(range(1, 7)) if joints is None else [int(j) for j in joints]
        if not rows or any(not 1 <= j <= 6 for j in rows):
            raise ValueError(f"joint_torques: joints {joints} must be in 1..6")
        return model.jacobian().T[[j - 1 for j in rows]]
    if layout == "in_chain":
        if isinstance(link, str):
            return ShiftMatrix(p - model.p_BoLink(link))
        if link is None or not 1 <= link <= 6:
            raise ValueError("in_chain: give the sensor's link k in 1..6 (or its body's name)")
        return ShiftMatrix(p - model.p_BoLink(link))
    raise ValueError(f"layout: '{layout}' is not one of {', '.join(LAYOUTS)}")


def EEWrenchObservability(
    layout: str,
    model: ArmModel,
    q,
    *,
    link: int | str | None = None,
    tol: float = 1e-6,
    joints: list[int] | None = None,
) -> Observability:
    """Singular values and unobservable directions of ``layout`` at pose q [rad] (``link``, ``joints``: as in
    ``MeasurementMap``).

    The torque and force parts of F have different units; the analysis uses them as they
    are (N·m and N), which is the natural scale for arm-sized lever arms (~1 m).
    """
    A = MeasurementMap(layout, model, q, link=link, joints=joints)
    _, s, vt = np.linalg.svd(A)
    rank = int(np.sum(s > tol * s[0]))
    cond = float(s[0] / s[-1]) if rank == 6 and s[-1] > 0 else float("inf")
    return Observability(layout, s, rank, vt[rank:], cond)
