"""EE wrench from a base wrench (Gattringer et al. 2021, eqs. 22-27).

Statics of the arm at rest: the external wrench the environment applies on the EE,
F_E_B (at Eo, Drake order [τ; f]), reaches the base sensor shifted to Bo:

    ΔF_Bo_B = T(p_BoEo_B) F_E_B,    T(p) = [[I, [p]×], [0, I]]   (Drake order)

where ΔF_Bo_B is the change of the base wrench (the arm's wrench on the sensor, after
the robot's own wrench is compensated). Sign: we return the wrench *on the EE by the
environment* (Drake's convention, F_E_B); the paper's h_E,ext of eq. (28) is its
negative (the EE's wrench on the environment).

Three solutions:

- ``MinimumNormEEWrench``: the reduced sensor gives h_B,red = (f_Bz, M_Bx, M_By) = S T F,
  3 equations in 6 unknowns (eq. 23; under-determined, despite the paper's wording). The
  W-weighted minimum-norm solution F = W⁻¹Aᵀ(A W⁻¹ Aᵀ)⁻¹ h (eqs. 24-26), default W =
  diag(1,1,1,50,50,50) in the paper's force-first order (eq. 27), i.e. the torques cost
  50 times more. What the reduced sensor cannot see (f_Ex, f_Ey and M_Ez in their lever-arm
  combinations, see CONVENTIONS.md) comes out as the smallest consistent guess.
- ``ContactForceEEWrench``: a pure force f through a known contact point C (p_EoC_B):
  F = [p_EoC × f; f]; with the reduced sensor this is 3 equations in 3 unknowns, exact
  when the system is regular.
- ``FullEEWrench``: a 6-axis base sensor gives F = T⁻¹ ΔF_Bo_B exactly.

Examples:
    >>> import numpy as np
    >>> from basesense.systems.ee_wrench_solver import ShiftMatrix, FullEEWrench
    >>> F = np.array([0.0, 0.0, 0.0, 0.0, 0.0, -20.0])  # 20 N down on the EE
    >>> p = np.array([1.0, 0.0, 0.5])
    >>> np.allclose(FullEEWrench(ShiftMatrix(p) @ F, p), F)
    True
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

#: Paper's weighting (eq. 27), force-first order (f, M).
PAPER_WEIGHTS_FORCE_FIRST = np.array([1.0, 1.0, 1.0, 50.0, 50.0, 50.0])
#: Rows of the reduced base wrench (f_Bz, M_Bx, M_By) in a Drake-order 6-vector [τ; f].
REDUCED_ROWS = (5, 0, 1)


def _skew(p: np.ndarray) -> np.ndarray:
    x, y, z = p
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def ShiftMatrix(p_BoEo_B: np.ndarray) -> np.ndarray:
    """T with F_Bo = T F_Eo for a wrench [τ; f] moved from Eo to Bo, p_BoEo_B [m] (6x6)."""
    T = np.eye(6)
    T[:3, 3:] = _skew(np.asarray(p_BoEo_B, float))
    return T


def ReducedMap(p_BoEo_B: np.ndarray) -> np.ndarray:
    """A = S T: EE wrench [τ; f] -> h_B,red = (f_Bz, M_Bx, M_By) (3x6): rows 5, 0, 1 of ``ShiftMatrix``,
    written out (the solver forms it every tick)."""
    x, y, z = (float(c) for c in p_BoEo_B)
    return np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0, -z, y], [0.0, 1.0, 0.0, z, 0.0, -x]])


def DrakeOrderWeights(force_first: np.ndarray = PAPER_WEIGHTS_FORCE_FIRST) -> np.ndarray:
    """The paper's force-first weights (f, M) reordered to Drake's [τ; f] (the one reordering helper)."""
    w = np.asarray(force_first, float)
    return np.concatenate([w[3:], w[:3]])


def MinimumNormEEWrench(
    h_B_red: np.ndarray, p_BoEo_B: np.ndarray, weights_force_first: np.ndarray = PAPER_WEIGHTS_FORCE_FIRST
) -> np.ndarray:
    """Eq. (25): the W-weighted minimum-norm F_E_B [τ (N·m); f (N)] from h_B,red [N, N·m, N·m]."""
    A = ReducedMap(p_BoEo_B)
    w_inv = 1.0 / DrakeOrderWeights(weights_force_first)
    AW = A * w_inv  # A W⁻¹
    return w_inv * (A.T @ np.linalg.solve(AW @ A.T, np.asarray(h_B_red, float)))


def ContactForceEEWrench(h_B_red: np.ndarray, p_BoEo_B: np.ndarray, p_EoC_B: np.ndarray) -> np.ndarray:
    """A pure force through the known point C: F_E_B = [p_EoC × f; f] with f solved exactly (3x3).

    Raises:
        np.linalg.LinAlgError: if the geometry makes the 3x3 system singular.
    """
    G = _ForceToWrench(p_EoC_B)
    f = np.linalg.solve(ReducedMap(p_BoEo_B) @ G, np.asarray(h_B_red, float))
    return G @ f


def _ForceToWrench(p_EoC_B) -> np.ndarray:
    """G (6x3): a force f through C -> the wrench [p_EoC × f; f] at Eo."""
    return np.vstack([_skew(np.asarray(p_EoC_B, float)), np.eye(3)])


def FullEEWrench(F_Bo_B: np.ndarray, p_BoEo_B: np.ndarray) -> np.ndarray:
    """Exact F_E_B from a full 6-axis base wrench change F_Bo_B [τ; f] (Drake order)."""
    T_inv = np.eye(6)
    T_inv[:3, 3:] = -_skew(np.asarray(p_BoEo_B, float))
    return T_inv @ np.asarray(F_Bo_B, float)


class EEWrenchSolver(LeafSystem):
    """The EE wrench from the (compensated) base wrench, direct feedthrough.

    Args:
        mode: "min_norm" (eq. 25, reduced sensor), "contact_point" (pure force through
            ``p_EoC_B``, reduced sensor) or "full" (6-axis sensor, exact).
        weights_force_first: W of eq. (24) in the paper's (f, M) order (min_norm).
        p_EoC_B: Contact point from Eo, in B [m] (contact_point).
        p_BoBs_B: The point Bs a reduced sensor reads its moments about, from Bo, in B [m] (the mount's
            ``p_BoBs_B()``: the load cells' plane, the plate's mid-plane). The solver takes the lever arms
            from Bs: p_BsEo_B = p_BoEo_B - p_BoBs_B. Zero for a full sensor, whose wrench is shifted to Bo.

    Input ports:
        h_B_red: (f_Bz [N], M_Bx, M_By [N·m]) external part about Bs in B (reduced modes), or
        base_wrench: ΔF_Bo_B [τ (N·m); f (N)] (full mode).
        p_BoEo_B: EE position from Bo in B [m] (3), from the estimator's own kinematics.

    Output ports:
        F_E_B: Wrench of the environment on the EE at Eo, in B, [τ; f] (6).

    Examples:
        >>> from basesense.systems.ee_wrench_solver import EEWrenchSolver
        >>> EEWrenchSolver("min_norm").GetOutputPort("F_E_B").size()
        6
    """

    def __init__(
        self,
        mode: str = "min_norm",
        weights_force_first=PAPER_WEIGHTS_FORCE_FIRST,
        p_EoC_B=(0.0, 0.0, 0.0),
        p_BoBs_B=(0.0, 0.0, 0.0),
    ):
        super().__init__()
        if mode not in ("min_norm", "contact_point", "full"):
            raise ValueError(f"EEWrenchSolver: mode '{mode}' is not one of min_norm, contact_point, full")
        self._mode = mode
        self._p_BoBs = np.asarray(p_BoBs_B, float)
        if mode == "full" and np.any(self._p_BoBs):
            raise ValueError("EEWrenchSolver: p_BoBs_B is for a reduced sensor; the full wrench is taken at Bo")
        self._w = np.asarray(weights_force_first, float)
        self._c = np.asarray(p_EoC_B, float)
        self._G = _ForceToWrench(self._c)
        if mode == "full":
            self._h = self.DeclareVectorInputPort("base_wrench", 6)
        else:
            self._h = self.DeclareVectorInputPort("h_B_red", 3)
        self._p = self.DeclareVectorInputPort("p_BoEo_B", 3)
        self.DeclareVectorOutputPort("F_E_B", 6, self._calc)

    def _calc(self, context, output) -> None:
        h, p = self._h.Eval(context), self._p.Eval(context) - self._p_BoBs
        if self._mode == "full":
            output.SetFromVector(FullEEWrench(h, p))
        elif self._mode == "contact_point":  # ContactForceEEWrench with its constant G formed once
            output.SetFromVector(self._G @ np.linalg.solve(ReducedMap(p) @ self._G, h))
        else:
            output.SetFromVector(MinimumNormEEWrench(h, p, self._w))
