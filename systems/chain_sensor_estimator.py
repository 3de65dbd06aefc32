"""Joint torques and the EE wrench from a six-axis F/T sensor inside the chain (iCub paper §II-C, §IV).

The sensor at link k's origin reads F_S, the wrench the proximal side applies to the
distal sub-chain (links k..6 and the tool), expressed in link k. Newton-Euler outward
from the sensor, everything at the world origin in W (Drake order [τ; f]):

    W_j = F_S + Σ_{k ≤ m < j} (G_m - D_m)            (what joint j > k transmits outward)
    τ_j = a_j · (moment of W_j about joint j)
    F_E = -(F_S + Σ_{m ≥ k} (G_m - D_m))   shifted to Eo      (one external wrench at the EE)

with G_m the gravity and D_m the momentum rate of link m (from q, q̇, q̈ in the
estimator's own model). The base sensor is the case k = 0 with F_S = -F_B
(``systems/base_sensor_joint_torques.py``). Joints proximal to the sensor are not
estimated; a second external wrench on the distal chain would be confused with F_E.

Example:
    >>> import numpy as np
    >>> from basesense.systems.arm_model import ArmModel
    >>> from basesense.systems.chain_sensor_estimator import FromChainSensor
    >>> tau, F_E = FromChainSensor(ArmModel("tx90l"), 3, np.zeros(6), np.zeros(6))
    >>> bool(np.isnan(tau[:3]).all())
    True
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from basesense.systems.arm_model import ArmModel
from basesense.systems.base_sensor_joint_torques import Accelerations, BodyWrenches


def _distal_bodies(model: ArmModel, k: int) -> list:
    chain = [f"link_{m}" for m in range(k, 7)]
    extras = [model.plant.get_body(i) for i in model.plant.GetBodyIndices(model.instance)
              if model.plant.get_body(i).name() not in {"base_link"} | {f"link_{m}" for m in range(1, 7)}]  # fmt: skip
    return [model.plant.GetBodyByName(n, model.instance) for n in chain] + extras


def FromChainSensor(model: ArmModel, k: int, q, F_S_L, v=None, vdot=None) -> tuple[np.ndarray, np.ndarray]:
    """(τ [N·m] with NaN for joints 1..k, F_E_W [τ; f] at the TCP in W) from the sensor at link k.

    Args:
        model: The estimator's arm model.
        k: The sensor's link (1..6).
        q, v, vdot: Joint angles, speeds, accelerations [rad, rad/s, rad/s²].
        F_S_L: Sensor reading [τ (N·m); f (N)] at link k's origin, in link k.
    """
    if not 1 <= k <= 6:
        raise ValueError(f"FromChainSensor: link {k} is not in 1..6")
    model.set_state(q, v)
    acc = Accelerations(model, vdot)
    plant, ctx = model.plant, model.context
    X_WL = plant.GetBodyByName(f"link_{k}", model.instance).EvalPoseInWorld(ctx)
    R, p = X_WL.rotation().matrix(), X_WL.translation()
    F = np.asarray(F_S_L, float)
    f_W = R @ F[3:]
    F_S = np.concatenate([R @ F[:3] + np.cross(p, f_W), f_W])  # at the world origin
    parts = {int(b.index()): BodyWrenches(model, b, acc) for b in _distal_bodies(model, k)}
    tau = np.full(6, np.nan)
    for j in range(k + 1, 7):
        W = F_S.copy()
        for m in range(k, j):
            g, d = parts[int(plant.GetBodyByName(f"link_{m}", model.instance).index())]
            W += g - d
        axis, origin = model.joint_axis_W(j)
        tau[j - 1] = axis @ (W[:3] - np.cross(origin, W[3:]))
    total = F_S + sum(g - d for g, d in parts.values())
    F_ext = -total
    p_E = model.p_BoEo()
    return tau, np.concatenate([F_ext[:3] - np.cross(p_E, F_ext[3:]), F_ext[3:]])


class ChainSensorEstimator(LeafSystem):
    """Distal joint torques and the EE wrench from an in-chain sensor at link ``k``, direct feedthrough.

    Input ports:
        chain_sensor_wrench: F_S at link k's origin, in link k [τ (N·m); f (N)] (6).
        joint_state: [q (rad); q̇ (rad/s)] (12).
        joint_acceleration: q̈ [rad/s²] (6); zero if unconnected.

    Output ports:
        joint_torque_estimate: τ̂ [N·m] (6), NaN for joints 1..k (not observable from here).
        ee_wrench_estimate: F_E_W at the TCP in W [τ; f] (6), the environment's wrench on the EE.

    Example:
        >>> from basesense.systems.arm_model import ArmModel
        >>> from basesense.systems.chain_sensor_estimator import ChainSensorEstimator
        >>> ChainSensorEstimator(ArmModel("tx90l"), 3).GetOutputPort("ee_wrench_estimate").size()
        6
    """

    def __init__(self, model: ArmModel, k: int):
        super().__init__()
        if not 1 <= k <= 6:
            raise ValueError(f"ChainSensorEstimator: link {k} is not in 1..6")
        self._model, self._k = model, int(k)
        self._F = self.DeclareVectorInputPort("chain_sensor_wrench", 6)
        self._x = self.DeclareVectorInputPort("joint_state", 12)
        self._a = self.DeclareVectorInputPort("joint_acceleration", 6)
        self.DeclareVectorOutputPort("joint_torque_estimate", 6, lambda c, o: o.SetFromVector(self._solve(c)[0]))
        self.DeclareVectorOutputPort("ee_wrench_estimate", 6, lambda c, o: o.SetFromVector(self._solve(c)[1]))

    def _solve(self, context):
        # Both ports come from one solve: reuse it while the inputs are unchanged.
        x = self._x.Eval(context)
        vdot = self._a.Eval(context) if self._a.HasValue(context) else None
        F = self._F.Eval(context)
        key = (x.tobytes(), F.tobytes(), None if vdot is None else np.asarray(vdot).tobytes())
        if getattr(self, "_last_key", None) != key:
            self._last_key, self._last = key, FromChainSensor(self._model, self._k, x[:6], F, x[6:], vdot)
        return self._last
