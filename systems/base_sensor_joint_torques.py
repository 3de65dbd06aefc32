"""Joint torques from the base wrench (base sensor control; Morel & Dubowsky 1996 eqs. 1-9, BSC 2000 eqs. 1-23).

Newton-Euler on the part of the arm proximal to joint i (the base link and links
1..i-1), everything at Bo in B (Drake order [τ; f]): the sensor pushes on the arm with
-F_B (F_B is the arm's wrench on the sensor), gravity adds G_k on each proximal link, the
distal part pulls with -W_i, and the sum changes the proximal links' momentum, D_k:

    W_i = -F_B + Σ_{k<i} (G_k - D_k),        τ_i = a_i · (moment of W_i about joint i)

W_i is what joint i transmits to the distal chain, so τ_i is the torque the joint
actually applies to its child link, whatever produced it: motor torque less joint
friction. No friction model enters (it is internal to the joint), which is why an
integral loop on τ_i cancels friction.

Modes:
- ``dynamic`` (eq. 21): D_k from q, q̇, q̈ (q̈ from the encoders by filtered differentiation,
  or exact in tests);
- ``quasi_static``: D_k = 0 (gravity only);
- ``static_offset`` (eq. 23, the simplified BSC): τ = τ_static + A(q)(F_B - F_B,static) with
  A(q) the axis projections at the current pose (BSC 2000 §2: "a simple kinematic calculation
  represented by A(q)", the Jacobian's transpose at Bo), i.e. only changes of the base wrench since a
  reading taken at rest. It misreads the proximal links' own gravity change once the pose moves (joint 3
  sees link 2's moment change when joint 2 turns). With ``pose_correction`` the model removes that part,
  and only that part:
  τ = τ_static + A(q)(F_B - F_B,static) - [A(q)(F_model(q) - F_model(q_s)) - (τ_model(q) - τ_model(q_s))],
  so model errors enter in proportion to the pose change, not in full. (Until 2026-12-17 A was frozen
  at the rest pose q_s: a wrench change read at a pose q was projected on the axes of q_s, an error of
  (A(q_s) - A(q)) ΔF_B, the size of the pose change times the wrench change.)

The robot model is the estimator's own (``systems/arm_model.py``); the base sensor frame
B is taken as the world (its tilt under load is neglected).

Examples:
    >>> import numpy as np
    >>> from basesense.systems.arm_model import ArmModel
    >>> from basesense.systems.base_sensor_joint_torques import JointTorquesFromBaseWrench
    >>> m = ArmModel("tx90l")
    >>> tau = JointTorquesFromBaseWrench(m, np.zeros(6), np.r_[0, 0, 0, 0, 0, -1177.2])
    >>> tau.shape
    (6,)
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from basesense.systems.arm_model import ArmModel

GRAVITY_W = np.array([0.0, 0.0, -9.81])


def BodyWrenches(model: ArmModel, body, accelerations) -> tuple[np.ndarray, np.ndarray]:
    """(gravity wrench, momentum rate) of one body at Bo (= world origin) in W, [τ; f].

    Args:
        model: With its state set (``set_state``).
        body: A body of the model.
        accelerations: The list from ``CalcSpatialAccelerationsFromVdot``.
    """
    ctx = model.context
    X = body.EvalPoseInWorld(ctx)
    V = body.EvalSpatialVelocityInWorld(ctx)
    M = body.CalcSpatialInertiaInBodyFrame(ctx)  # the model's own (possibly perturbed) values
    m = M.get_mass()
    R = X.rotation().matrix()
    r = R @ M.get_com()  # p_BoBcm_W
    p_c = X.translation() + r
    A = accelerations[int(body.index())]
    w, alpha, a_o = V.rotational(), A.rotational(), A.translational()
    a_c = a_o + np.cross(alpha, r) + np.cross(w, np.cross(w, r))
    I_c = R @ M.Shift(M.get_com()).CalcRotationalInertia().CopyToFullMatrix3() @ R.T  # about the COM
    f_g = m * GRAVITY_W
    f_d = m * a_c
    gravity = np.concatenate([np.cross(p_c, f_g), f_g])
    momentum_rate = np.concatenate([np.cross(p_c, f_d) + I_c @ alpha + np.cross(w, I_c @ w), f_d])
    return gravity, momentum_rate


def Accelerations(model: ArmModel, vdot) -> list:
    """Spatial accelerations of every body for joint accelerations vdot [rad/s²] (zero if None)."""
    vdot = np.zeros(6) if vdot is None else np.asarray(vdot, float)
    return model.plant.CalcSpatialAccelerationsFromVdot(model.context, vdot)


def JointTorquesFromBaseWrench(model: ArmModel, q, F_B, *, v=None, vdot=None, dynamic: bool = True) -> np.ndarray:
    """τ_i [N·m] from the arm's wrench on the sensor F_B = [τ; f] at Bo in B (see the module docstring).

    Args:
        model: The estimator's arm model.
        q, v, vdot: Joint angles [rad], speeds [rad/s], accelerations [rad/s²] (v, vdot zero if None).
        F_B: Base wrench, Drake order [τ (N·m); f (N)].
        dynamic: Include the proximal links' momentum rate (eq. 21); False is quasi-static.
    """
    model.set_state(q, v)
    acc = Accelerations(model, vdot if dynamic else None)
    F_B = np.asarray(F_B, float)
    tau = np.zeros(6)
    parts = {}  # per proximal body: its gravity less (dynamic) its momentum rate, once
    for i in range(1, 7):
        W = -F_B.copy()
        for body in model.proximal_bodies(i):
            if int(body.index()) not in parts:
                g, d = BodyWrenches(model, body, acc)
                parts[int(body.index())] = g - d if dynamic else g
            W += parts[int(body.index())]
        axis, origin = model.joint_axis_W(i)
        tau[i - 1] = axis @ (W[:3] - np.cross(origin, W[3:]))
    return tau


def AxisProjection(model: ArmModel, q) -> np.ndarray:
    """A(q) of eq. (23) (6 x 6): the joint torque change Δτ = A ΔF_B for a base wrench change ΔF_B [τ; f] at rest."""
    model.set_state(q)
    A = np.zeros((6, 6))
    for i in range(1, 7):
        a, p = model.joint_axis_W(i)
        # τ_i = a · (W_τ - p × W_f) with W = -ΔF_B.
        A[i - 1, :3] = -a
        A[i - 1, 3:] = -np.cross(p, a)
    return A


class BaseSensorJointTorqueEstimator(LeafSystem):
    """All joint torques from the base wrench, direct feedthrough.

    Args:
        model: The estimator's arm model.
        mode: "dynamic", "quasi_static" or "static_offset" (module docstring).
        static_q, static_base_wrench, static_torques: The rest reading for "static_offset".
        pose_correction: "static_offset" only: subtract the model's proximal-gravity change (above).

    Input ports:
        base_wrench: F_Bo_B, the arm's wrench on the sensor [τ (N·m); f (N)] (6).
        joint_state: [q (rad); v (rad/s)] (12).
        joint_acceleration: q̈ [rad/s²] (6); zero if unconnected (dynamic mode).

    Output ports:
        joint_torque_estimate: τ̂ transmitted by each joint to its child link [N·m] (6).

    Examples:
        >>> from basesense.systems.arm_model import ArmModel
        >>> from basesense.systems.base_sensor_joint_torques import BaseSensorJointTorqueEstimator
        >>> est = BaseSensorJointTorqueEstimator(ArmModel("puma560"), "quasi_static")
        >>> est.GetOutputPort("joint_torque_estimate").size()
        6
    """

    def __init__(
        self,
        model: ArmModel,
        mode: str = "dynamic",
        static_q=None,
        static_base_wrench=None,
        static_torques=None,
        pose_correction: bool = False,
    ):
        super().__init__()
        if mode not in ("dynamic", "quasi_static", "static_offset"):
            raise ValueError(f"mode: '{mode}' is not one of dynamic, quasi_static, static_offset")
        if mode == "static_offset" and (static_q is None or static_base_wrench is None or static_torques is None):
            raise ValueError("static_offset needs static_q, static_base_wrench and static_torques (the rest reading)")
        self._model, self._mode = model, mode
        if mode == "static_offset":
            self._F0 = np.asarray(static_base_wrench, float)
            self._tau0 = np.asarray(static_torques, float)
            self._pose_correction = bool(pose_correction)
            self._model_rest = model.inverse_dynamics(np.asarray(static_q, float))
        self._F = self.DeclareVectorInputPort("base_wrench", 6)
        self._x = self.DeclareVectorInputPort("joint_state", 12)
        self._a = self.DeclareVectorInputPort("joint_acceleration", 6)
        self.DeclareVectorOutputPort("joint_torque_estimate", 6, self._calc)

    def _calc(self, context, output) -> None:
        F = self._F.Eval(context)
        if self._mode == "static_offset":
            q = self._x.Eval(context)[:6]
            A = AxisProjection(self._model, q)  # A(q) of eq. 23, at the current pose
            tau = self._tau0 + A @ (F - self._F0)
            if self._pose_correction:
                F_m, tau_m = self._model.inverse_dynamics(q)
                F_m0, tau_m0 = self._model_rest
                tau = tau - (A @ (F_m - F_m0) - (tau_m - tau_m0))
            output.SetFromVector(tau)
            return
        x = self._x.Eval(context)
        vdot = self._a.Eval(context) if self._a.HasValue(context) else None
        # Fast form of JointTorquesFromBaseWrench: the model's own torques for this motion, corrected
        # by the measured-minus-modelled base wrench projected on the joint axes (both proximal sums cancel).
        if self._mode == "dynamic":
            F_model, tau_model = self._model.inverse_dynamics(x[:6], x[6:], vdot)
        else:
            F_model, tau_model = self._model.inverse_dynamics(x[:6])
        output.SetFromVector(tau_model + AxisProjection(self._model, x[:6]) @ (F - F_model))
