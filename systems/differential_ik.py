"""Damped-least-squares differential inverse kinematics: EE pose reference to joint references.

Every ``period`` [s], from the commanded joint angles q_c it holds (not the measured ones, so
the reference is smooth and the joint loop closes on the robot), with E the model's TCP:

    ν  = V_d + k [log(R_d R_WE(q_c)ᵀ); p_d - p_WE(q_c)]           ([ω; v] in W)
    q̇_c = Jᵀ (J Jᵀ + λ² I)⁻¹ ν,      q_c ← q_c + h q̇_c,

J the TCP's geometric Jacobian [ω; v] in W at q_c. λ [m, rad] keeps the step bounded near
singularities (with λ small against J's singular values it is the exact inverse); k [1/s]
pulls the commanded pose onto the reference. ~60 µs per tick (the model's kinematics in C++),
against ~120 µs for Drake's QP-based DoDifferentialInverseKinematics.

The desired orientation is R_d = exp([θ]×) R_ref: ``rotation_offset`` θ [rad] about a fixed
``R_ref`` (a small tilt, as the admittance law's rotational offset).

Input ports:
    position_desired: p_WEd [m] (3).
    rotation_offset: θ [rad] (3); zero if unconnected.
    velocity_desired: V_d [ω (rad/s); v (m/s)] in W (6); zero if unconnected.

Output ports:
    joint_desired_state: [q_c (rad); q̇_c (rad/s)] (12), held (for the joint position loop).

Examples:
    >>> import numpy as np
    >>> from pydrake.math import RotationMatrix
    >>> from basesense.systems.arm_model import ArmModel
    >>> from basesense.systems.differential_ik import DampedLeastSquaresIK
    >>> ik = DampedLeastSquaresIK(ArmModel("tx90l"), RotationMatrix(), q0=np.zeros(6), period=4e-4)
    >>> ik.GetOutputPort("joint_desired_state").size()
    12
"""

import numpy as np
from pydrake.math import RotationMatrix
from pydrake.systems.framework import LeafSystem

from basesense.systems.arm_model import ArmModel


def RotationError(R_d: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Rotation vector [rad] (angle × axis, in W) of R_d Rᵀ: the rotation taking R to R_d."""
    aa = RotationMatrix(R_d @ R.T).ToAngleAxis()
    return aa.angle() * aa.axis()


def RotationFromVector(theta: np.ndarray) -> np.ndarray:
    """exp([θ]×) (3 x 3) for a rotation vector θ [rad] (Rodrigues)."""
    theta = np.asarray(theta, float)
    a = np.linalg.norm(theta)
    if a < 1e-15:
        return np.eye(3)
    k = theta / a
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K


class DampedLeastSquaresIK(LeafSystem):
    """Differential IK of the model's TCP; see the module docstring.

    Args:
        model: The controller's arm model (its TCP is E).
        R_ref: Reference orientation R_WE the rotation offset is applied to.
        q0: Initial commanded joint angles [rad] (6).
        period: Sampling period [s].
        damping: λ [-] (> 0).
        gain: k [1/s] (> 0; k·period < 1).
    """

    def __init__(self, model: ArmModel, R_ref, q0, period: float, damping: float = 1e-3, gain: float = 50.0):
        super().__init__()
        self._model = model
        self._R_ref = R_ref.matrix() if isinstance(R_ref, RotationMatrix) else np.asarray(R_ref, float)
        self._h, self._lam, self._k = float(period), float(damping), float(gain)
        if not (self._h > 0 and self._lam > 0 and self._k > 0 and self._k * self._h < 1):
            raise ValueError("DampedLeastSquaresIK: need period > 0, damping > 0, gain > 0 and gain·period < 1")
        self._p = self.DeclareVectorInputPort("position_desired", 3)
        self._theta = self.DeclareVectorInputPort("rotation_offset", 3)
        self._V = self.DeclareVectorInputPort("velocity_desired", 6)
        self._state = self.DeclareDiscreteState(np.concatenate([np.asarray(q0, float), np.zeros(6)]))
        self.DeclarePeriodicDiscreteUpdateEvent(self._h, 0.0, self._update)
        self.DeclareStateOutputPort("joint_desired_state", self._state)

    def Step(self, q_c: np.ndarray, p_d: np.ndarray, theta: np.ndarray, V_d: np.ndarray) -> np.ndarray:
        """q̇_c [rad/s] for the commanded angles q_c and the reference (the update's formula)."""
        m = self._model
        m.set_q(q_c)
        X = m.plant.CalcRelativeTransform(m.context, m.plant.world_frame(), m.tcp)
        R_d = RotationFromVector(theta) @ self._R_ref
        err = np.concatenate([RotationError(R_d, X.rotation().matrix()), p_d - X.translation()])
        J = m.jacobian()
        nu = V_d + self._k * err
        return J.T @ np.linalg.solve(J @ J.T + self._lam**2 * np.eye(6), nu)

    def _update(self, context, discrete_state) -> None:
        x = context.get_discrete_state(self._state).get_value()
        theta = self._theta.Eval(context) if self._theta.HasValue(context) else np.zeros(3)
        V_d = self._V.Eval(context) if self._V.HasValue(context) else np.zeros(6)
        qdot = self.Step(x[:6], self._p.Eval(context), theta, V_d)
        discrete_state.get_mutable_vector(self._state).SetFromVector(np.concatenate([x[:6] + self._h * qdot, qdot]))

    def SetCommand(self, context, q) -> None:
        """Sets the commanded joint angles [rad] (e.g. to the measured ones before a move), at rest."""
        context.SetDiscreteState(self._state, np.concatenate([np.asarray(q, float), np.zeros(6)]))


def SolvePose(model: ArmModel, p_d, R_d, q_start, *, iterations: int = 200, tol: float = 1e-10) -> np.ndarray:
    """Joint angles [rad] putting the model's TCP at (p_d, R_d), by damped Newton from q_start.

    Raises:
        RuntimeError: if it does not converge (unreachable pose).
    """
    q = np.asarray(q_start, float).copy()
    R_d = R_d.matrix() if isinstance(R_d, RotationMatrix) else np.asarray(R_d, float)
    for _ in range(iterations):
        model.set_q(q)
        X = model.plant.CalcRelativeTransform(model.context, model.plant.world_frame(), model.tcp)
        err = np.concatenate([RotationError(R_d, X.rotation().matrix()), np.asarray(p_d) - X.translation()])
        if np.linalg.norm(err) < tol:
            return q
        J = model.jacobian()
        q = q + J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(6), err)
    raise RuntimeError(f"SolvePose: no convergence to p = {np.round(p_d, 4)} (unreachable or singular)")
