"""Joint torques and the EE wrench from a six-axis F/T sensor inside the chain (iCub paper §II-C, §IV).

The sensor at link k's origin reads F_S, the wrench the proximal side applies to the
distal sub-chain (links k..6 and the tool), expressed in link k. Newton-Euler outward
from the sensor, everything at the world origin in W (Drake order [τ; f]):

    W_j = F_S + Σ_{k ≤ m < j} (G_m - D_m)            (what joint j ≥ k transmits outward)
    W_j = F_S - Σ_{j ≤ m < k} (G_m - D_m)            (joint j < k: it also carries links j..k-1)
    τ_j = a_j · (moment of W_j about joint j)
    F_E = -(F_S + Σ_{m ≥ k} (G_m - D_m))   shifted to Eo      (one external wrench at the EE)

with G_m the gravity and D_m the momentum rate of link m (from q, q̇, q̈ in the
estimator's own model). Joint k itself is W_k = F_S (the iCub paper's eq. 6): the sensor
sits between the joint and its link. The joints proximal to the sensor (the iCub's shoulder,
below its upper-arm sensor) follow from the sensor and the proximal links' own dynamics,
with no base reaction needed, as long as nothing else touches links j..k-1. The base
sensor is the case k = 0 with F_S = -F_B (``systems/base_sensor_joint_torques.py``). A
second external wrench on the distal chain would be confused with F_E.

Joint torque sensors beside the F/T sensor (iCub §II-D, §III-B): ``CalibrateJointTorqueSensors``
fits each sensor's gain and offset by least squares against the F/T-based estimates, and
``FuseJointTorques`` falls back on the F/T-based estimate where a joint sensor has failed.

Example:
    >>> import numpy as np
    >>> from basesense.systems.arm_model import ArmModel
    >>> from basesense.systems.chain_sensor_estimator import FromChainSensor
    >>> tau, F_E = FromChainSensor(ArmModel("tx90l"), 3, np.zeros(6), np.zeros(6))
    >>> bool(np.isfinite(tau).all())  # every joint, the proximal ones too
    True
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from basesense.systems.arm_model import ArmModel
from basesense.systems.base_sensor_joint_torques import Accelerations, BodyWrenches


def _chain_bodies(model: ArmModel) -> list:
    """The six links and what is welded to them (the tool): every body but the base."""
    chain = [f"link_{m}" for m in range(1, 7)]
    extras = [model.plant.get_body(i) for i in model.plant.GetBodyIndices(model.instance)
              if model.plant.get_body(i).name() not in {"base_link"} | {f"link_{m}" for m in range(1, 7)}]  # fmt: skip
    return [model.plant.GetBodyByName(n, model.instance) for n in chain] + extras


def FromChainSensor(model: ArmModel, k: int, q, F_S_L, v=None, vdot=None) -> tuple[np.ndarray, np.ndarray]:
    """(τ [N·m] for the six joints, F_E_W [τ; f] at the TCP in W) from the sensor at link k.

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
    bodies = _chain_bodies(model)
    parts = {int(b.index()): BodyWrenches(model, b, acc) for b in bodies}
    link = {m: parts[int(plant.GetBodyByName(f"link_{m}", model.instance).index())] for m in range(1, 7)}
    tau = np.empty(6)
    for j in range(1, 7):
        W = F_S.copy()
        for m in range(k, j):  # distal of the sensor (j > k): links k..j-1 are carried by the sensor, not joint j
            W += link[m][0] - link[m][1]
        for m in range(j, k):  # proximal (j < k): joint j carries links j..k-1 as well
            W -= link[m][0] - link[m][1]
        axis, origin = model.joint_axis_W(j)
        tau[j - 1] = axis @ (W[:3] - np.cross(origin, W[3:]))
    proximal = {f"link_{m}" for m in range(1, k)}  # the EE wrench is what the sensor's distal side needs
    total = F_S + sum(parts[int(b.index())][0] - parts[int(b.index())][1] for b in bodies if b.name() not in proximal)
    F_ext = -total
    p_E = model.p_BoEo()
    return tau, np.concatenate([F_ext[:3] - np.cross(p_E, F_ext[3:]), F_ext[3:]])


class ChainSensorEstimator(LeafSystem):
    """The joint torques and the EE wrench from an in-chain sensor at link ``k``, direct feedthrough.

    Input ports:
        chain_sensor_wrench: F_S at link k's origin, in link k [τ (N·m); f (N)] (6).
        joint_state: [q (rad); q̇ (rad/s)] (12).
        joint_acceleration: q̈ [rad/s²] (6); zero if unconnected.

    Output ports:
        joint_torque_estimate: τ̂ [N·m] (6), every joint (the proximal ones through links 1..k-1).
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
