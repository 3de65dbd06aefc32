"""Removes the arm's own wrench from the measured base wrench (Gattringer et al. 2021, eqs. 18-21).

    F_B,ext = F_B - F_B,rob(q, q̇, q̈)

with the robot's wrench on the sensor from its own model (``systems/arm_model.py``, never
the simulator's; seed it with mass/COM errors to see their effect), by one of four models:

- ``dynamics`` (eqs. 18-19): F_B,rob = Σ_k (G_k - D_k) over every link, gravity and
  momentum rate from q, q̇, q̈ (from ``systems/encoder_differentiator.py``);
- ``quasi_static``: gravity only;
- ``static_offset``: a base wrench read at rest before the task, held constant (the
  simplified BSC);
- ``linear_model`` (eq. 20, reduced wrench only): h_B,red,rob = S r_BE + h0 from
  ``basesense.systems.calibration.FitStaticPathModel`` along the task's path, r_BE from the model.

Works on the full 6-axis wrench [τ; f] (Drake order) or on the reduced h_B,red =
(f_Bz, M_Bx, M_By) (paper order), the full one at Bo, the reduced one about the point Bs the sensor reads
its moments about (``p_BoBs_B``), both in B; the sign is the sensor's: the arm's wrench on the sensor.
Direct feedthrough.

Input ports:
    base_wrench: Measured F_B (6) or h_B,red (3).
    joint_state: Encoder [q (rad); q̇ (rad/s)] (12).
    joint_acceleration: q̈ [rad/s²] (6); zero if unconnected.

Output ports:
    external_base_wrench: F_B,ext (same size and order as the input).

Examples:
    >>> from basesense.systems.arm_model import ArmModel
    >>> from basesense.systems.base_wrench_compensator import BaseWrenchCompensator
    >>> comp = BaseWrenchCompensator(ArmModel("tx90l"), "quasi_static", reduced=True)
    >>> comp.GetOutputPort("external_base_wrench").size()
    3
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from basesense.systems.arm_model import ArmModel
from basesense.systems.base_sensor_joint_torques import Accelerations, BodyWrenches
from basesense.systems.calibration import LeastSquaresResult, PredictStaticPathModel

MODELS = ("dynamics", "quasi_static", "static_offset", "linear_model")
#: (f_Bz, M_Bx, M_By) rows of a Drake-order [τ; f] 6-vector.
REDUCED_ROWS = [5, 0, 1]


def RobotBaseWrench(model: ArmModel, q, v=None, *, vdot=None, dynamic: bool = True) -> np.ndarray:
    """F_B,rob [τ (N·m); f (N)] at Bo in B: the arm's own wrench on the sensor (eq. 18).

    At no external load the sensor balances the whole arm: F_B = Σ_k (G_k - D_k).
    """
    model.set_state(q, v)
    acc = Accelerations(model, vdot if dynamic else None)
    total = np.zeros(6)
    for index in model.plant.GetBodyIndices(model.instance):
        g, d = BodyWrenches(model, model.plant.get_body(index), acc)
        total += g - d if dynamic else g
    return total


def ShiftToSensingPoint(F_Bo_B: np.ndarray, p_BsBo_B: np.ndarray) -> np.ndarray:
    """The wrench [τ (N·m); f (N)] at Bo moved to the point Bs, p_BsBo_B [m] from Bs to Bo: τ + p_BsBo × f."""
    F = np.array(F_Bo_B, float)
    F[:3] += np.cross(p_BsBo_B, F[3:])
    return F


class BaseWrenchCompensator(LeafSystem):
    """See the module docstring.

    Args:
        model: The estimator's arm model.
        kind: One of MODELS.
        reduced: True for h_B,red (3), False for the full F_B (6).
        static_base_wrench: The rest reading (``static_offset``), same size as the input.
        linear_fit: Eq. (20) fit (``linear_model``, reduced only).
        p_BoBs_B: The point Bs a reduced sensor reads its moments about, from Bo, in B [m] (the mount's
            ``p_BoBs_B()``); the model's wrench at Bo is moved there before it is reduced (M_Bs = M_Bo + p_BsBo
            × f; zero change for the arm's weight when Bs is straight below Bo, not for its inertial forces).
    """

    def __init__(
        self,
        model: ArmModel,
        kind: str = "dynamics",
        reduced: bool = False,
        static_base_wrench=None,
        linear_fit: LeastSquaresResult | None = None,
        p_BoBs_B=(0.0, 0.0, 0.0),
    ):
        super().__init__()
        if kind not in MODELS:
            raise ValueError(f"kind: '{kind}' is not one of {', '.join(MODELS)}")
        if kind == "static_offset" and static_base_wrench is None:
            raise ValueError("static_offset needs static_base_wrench (a reading at rest before the task)")
        if kind == "linear_model" and (linear_fit is None or not reduced):
            raise ValueError("linear_model needs linear_fit and works on the reduced wrench")
        self._model, self._kind, self._reduced = model, kind, reduced
        self._static = None if static_base_wrench is None else np.asarray(static_base_wrench, float)
        self._fit = linear_fit
        self._p_BsBo = -np.asarray(p_BoBs_B, float)
        if not reduced and np.any(self._p_BsBo):
            raise ValueError("p_BoBs_B is for a reduced sensor; the full wrench is taken at Bo")
        n = 3 if reduced else 6
        self._F = self.DeclareVectorInputPort("base_wrench", n)
        self._x = self.DeclareVectorInputPort("joint_state", 12)
        self._a = self.DeclareVectorInputPort("joint_acceleration", 6)
        self.DeclareVectorOutputPort("external_base_wrench", n, self._calc)

    def robot_wrench(self, context) -> np.ndarray:
        """The robot's own part, in the port's size and order."""
        if self._kind == "static_offset":
            return self._static
        x = self._x.Eval(context)
        if self._kind == "linear_model":
            self._model.set_q(x[:6])
            return PredictStaticPathModel(self._fit, self._model.p_BoEo())[0]
        vdot = self._a.Eval(context) if self._a.HasValue(context) else None
        if self._kind == "dynamics":
            F = self._model.base_wrench(x[:6], x[6:], vdot)  # C++ inverse dynamics (= RobotBaseWrench)
        else:
            F = self._model.base_wrench(x[:6])
        if not self._reduced:
            return F
        return ShiftToSensingPoint(F, self._p_BsBo)[REDUCED_ROWS]

    def _calc(self, context, output) -> None:
        output.SetFromVector(self._F.Eval(context) - self.robot_wrench(context))

    def robot_wrench_along(self, q: np.ndarray, v: np.ndarray, vdot: np.ndarray) -> np.ndarray:
        """``robot_wrench`` at each sample of a recorded path, q [rad], q̇ [rad/s], q̈ [rad/s²] (6 x n each):
        the model's part (3 or 6 x n), as the system subtracts it at those inputs (an offline estimate of a log
        goes through the same compensator as the diagram)."""
        context = self.CreateDefaultContext()
        state, accel = self.GetInputPort("joint_state"), self.GetInputPort("joint_acceleration")
        out = []
        for k in range(np.shape(q)[1]):
            state.FixValue(context, np.concatenate([q[:, k], v[:, k]]))
            accel.FixValue(context, vdot[:, k])
            out.append(self.robot_wrench(context))
        return np.array(out).T
