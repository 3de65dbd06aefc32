"""Joint torques and the EE wrench from a six-axis F/T sensor inside the chain (iCub paper §II-C, §IV).

The sensor reads F_S, the wrench the proximal side applies to the distal sub-chain D (the bodies
that hang from the sensor body, the tool included), at the sensor body's origin in its frame:
link k's origin for a sensor inserted between joint k and link k (``plants/chain_sensor.py``), the
sensor frame for one built into a link (the iCub's upper arm, ``ArmSpec.ft_sensor``). Newton-Euler
on sub-chains, everything at the world origin in W (Drake order [τ; f]), with S_j the bodies joint
j carries and G_m, D_m the gravity and momentum rate of body m (from q, q̇, q̈ in the estimator's
own model):

    W_j = F_S + Σ_{m ∈ S_j ∖ D} (D_m - G_m) - Σ_{m ∈ D ∖ S_j} (D_m - G_m)   (what joint j transmits)
    τ_j = a_j · (moment of W_j about joint j)
    F_E = Σ_{m ∈ D} (D_m - G_m) - F_S   shifted to Eo      (one external wrench at the EE)

A joint distal to the sensor (S_j ⊂ D) subtracts the bodies between the sensor and itself; a
proximal one (the iCub's shoulder, below its upper-arm sensor) adds the bodies between itself and
the sensor, and needs no base reaction, as long as nothing else touches them. A joint right at the
sensor (S_j = D) reads the sensor alone (the iCub paper's eq. 6). The base sensor is the case D =
the whole arm with F_S = -F_B (``systems/base_sensor_joint_torques.py``). A second external wrench
on the distal chain would be confused with F_E.

Joint torque sensors beside the F/T sensor (iCub §II-D, §III-B): ``CalibrateJointTorqueSensors``
fits each sensor's gain and offset by least squares against the F/T-based estimates, and
``FuseJointTorques`` falls back on the F/T-based estimate where a joint sensor has failed.

Examples:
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


def SensorBody(model: ArmModel, sensor: int | str):
    """The body the sensor reads the wrench on: link k for a sensor inserted at link k (1..6), else the body
    named ``sensor`` (the iCub's built-in ``upper_arm``)."""
    if isinstance(sensor, str):
        if not model.plant.HasBodyNamed(sensor, model.instance):
            raise ValueError(f"FromChainSensor: the {model.arm} arm has no body {sensor!r}")
        return model.plant.GetBodyByName(sensor, model.instance)
    if not 1 <= int(sensor) <= 6:
        raise ValueError(f"FromChainSensor: link {sensor} is not in 1..6")
    return model.plant.GetBodyByName(f"link_{int(sensor)}", model.instance)


def FromChainSensor(model: ArmModel, k: int | str, q, F_S_L, *, v=None, vdot=None) -> tuple[np.ndarray, np.ndarray]:
    """(τ [N·m] for the six joints, F_E_W [τ; f] at the TCP in W) from the sensor at link k.

    Args:
        model: The estimator's arm model.
        k: The sensor: its link (1..6; it sits at that link's origin, between joint k and the link) or the name
            of the body whose weld is the sensor (the iCub's ``upper_arm``, ``ArmSpec.ft_sensor``).
        q, v, vdot: Joint angles, speeds, accelerations [rad, rad/s, rad/s²].
        F_S_L: Sensor reading [τ (N·m); f (N)] at the sensor body's origin, in its frame.
    """
    sensor = SensorBody(model, k)
    model.set_state(q, v)
    acc = Accelerations(model, vdot)
    plant, ctx = model.plant, model.context
    X_WL = sensor.EvalPoseInWorld(ctx)
    R, p = X_WL.rotation().matrix(), X_WL.translation()
    F = np.asarray(F_S_L, float)
    f_W = R @ F[3:]
    F_S = np.concatenate([R @ F[:3] + np.cross(p, f_W), f_W])  # at the world origin
    bodies = [plant.get_body(i) for i in plant.GetBodyIndices(model.instance)]
    need = {}  # per body with mass: its momentum rate less its gravity, D - G, what the rest must supply to it
    for b in bodies:
        if b.default_mass() > 0:
            gravity, momentum_rate = BodyWrenches(model, b, acc)
            need[int(b.index())] = momentum_rate - gravity
    D = {int(b.index()) for b in model.outboard_bodies(sensor)}  # the sensor's distal sub-chain
    tau = np.empty(6)
    for j in range(1, 7):
        S = {int(b.index()) for b in model.outboard_bodies(model.joint(j).child_body())}  # what joint j carries
        # Joint j carries S_j; the sensor carries D; the external wrench acts on the EE, in both:
        # W_j = F_S + Σ_{S_j ∖ D} (D - G) - Σ_{D ∖ S_j} (D - G).
        W = F_S + sum((need[b] for b in S - D if b in need), np.zeros(6))
        W -= sum((need[b] for b in D - S if b in need), np.zeros(6))
        axis, origin = model.joint_axis_W(j)
        tau[j - 1] = axis @ (W[:3] - np.cross(origin, W[3:]))
    # The EE wrench is what the distal sub-chain needs beyond the sensor: F_E = Σ_D (D - G) - F_S.
    F_ext = sum((need[b] for b in D if b in need), np.zeros(6)) - F_S
    p_E = model.p_BoEo()
    return tau, np.concatenate([F_ext[:3] - np.cross(p_E, F_ext[3:]), F_ext[3:]])


class ChainSensorEstimator(LeafSystem):
    """The joint torques and the EE wrench from an in-chain sensor at link ``k`` (or the body named ``k``, the
    iCub's ``upper_arm``), direct feedthrough.

    Input ports:
        chain_sensor_wrench: F_S at the sensor body's origin, in its frame [τ (N·m); f (N)] (6).
        joint_state: [q (rad); q̇ (rad/s)] (12).
        joint_acceleration: q̈ [rad/s²] (6); zero if unconnected.

    Output ports:
        joint_torque_estimate: τ̂ [N·m] (6), every joint (the proximal ones through links 1..k-1).
        ee_wrench_estimate: F_E_W at the TCP in W [τ; f] (6), the environment's wrench on the EE.

    Examples:
        >>> from basesense.systems.arm_model import ArmModel
        >>> from basesense.systems.chain_sensor_estimator import ChainSensorEstimator
        >>> ChainSensorEstimator(ArmModel("tx90l"), 3).GetOutputPort("ee_wrench_estimate").size()
        6
    """

    def __init__(self, model: ArmModel, k: int | str):
        super().__init__()
        SensorBody(model, k)  # a bad sensor raises here, before any simulation
        self._model, self._k = model, k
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
            self._last_key, self._last = key, FromChainSensor(self._model, self._k, x[:6], F, v=x[6:], vdot=vdot)
        return self._last
