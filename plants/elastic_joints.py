"""Elastic joints: a motor with its encoder, a joint spring, then the link (Lange et al. eqs. 2-5).

With ``StationConfig.elastic_joints.enabled`` each arm joint becomes the two-mass model of an
elastic-joint robot (Spong's): the motor, of reflected inertia B = G² J_m about the joint axis,
turns at θ (link-side units, θ = motor angle / G); the link follows at q through a torsional
spring and damper,

    τ_s = K (θ − q) + D (θ̇ − q̇),      B θ̈ = G τ_m − τ_s,      M(q) q̈ + ... = τ_s + τ_friction + ...

so the static joint deflection under a TCP wrench f is Δq = K⁻¹ Jᵀ f (eq. 2 with C_q = K⁻¹) and
the TCP moves J K⁻¹ Jᵀ f (eqs. 4-5) while the motor encoders stand still: the encoders measure
θ, before the joint compliance, as the paper's identification (eq. 18) needs.

How it is built (a stiff spring must be implicit in the discrete SAP plant, CONVENTIONS.md): the
spring is the joint's motor actuator turned into a PD actuator with gains (K, D) whose desired
state is the motor's state at the end of the step [θ⁺; θ̇⁺]; SAP integrates it implicitly in q. The
motor is this module's ``ElasticJointMotors``, a discrete system at the plant step h. It takes its
step in its ``spring_reference`` output, implicit Euler in its own spring against the link carried
on at its present speed (q + h q̇, the link's own position at the step's end to first order):

    (B + h D + h² K) θ̇⁺ = B θ̇ + h (G τ_m − K (θ − q − h q̇) + D q̇),      θ⁺ = θ + h θ̇⁺

and its update stores that output (the pattern of ``plants/hydraulic_actuator.py``). A motion of the
joint as a whole (θ̇ = q̇, the spring at rest) then passes through the step unchanged, and the pair's
step is stable for every B, M, K, D (checked over B 0.01-1 kg·m², M 0.001-50 kg·m², K 1e4-1e7
N·m/rad, D 0-100 N·m·s/rad, h 0.1-1 ms). The earlier split, in which the motor and the plant each
held the other at its value at the step's start, was also stable but was a damper to ground of
about K h on each side (the spring, anchored where the partner was, drags it back by K h q̇): 120
N·m·s/rad on the TX90L's joint 1 at 0.4 ms; on the Titan II's structure it stopped a coasting joint
within 1 s and hid the loop's real gain limit. Like any implicit Euler the step damps the joint's
own mode numerically, by about ω h / 2 in damping ratio, so ``damping`` is the physical part
only. The rotor inertia moves from the joint (Drake's reflected inertia, rigid mode) to the motor.
Joint friction stays on the link side of the spring (the friction actuator of
``plants/friction.py``), i.e. it is the gearbox's output friction. So a stuck joint's friction torque τ_f
offsets the link from the motor by K⁻¹ τ_f, which the pressing identification cannot tell from compliance (it
runs with the friction off, ``diagrams/studies/pressing_identification.py``).

Default stiffnesses are estimates [EST]: neither Stäubli nor the PUMA literature publishes the
TX90L's; industrial arms of the 15-20 kg payload class (the KR16 of Lange et al.) identify
around 1e5-1e6 N·m/rad on axes 1-3 and 1e4-1e5 on the wrist. The TX90L's [3e5, 3e5, 1.5e5, 3e4,
3e4, 1e4] N·m/rad put its lowest locked-motor mode near 20 Hz, and give about 1 µm/N of joint
compliance at the TCP in the pressing pose, a third of the paper's 0.003 mm/N total.

Examples:
    >>> from basesense.plants.station import MakeStation, StationConfig
    >>> from basesense.plants.elastic_joints import ElasticJointConfig
    >>> st = MakeStation(StationConfig(arm="tx90l", mount="six_axis",
    ...                                elastic_joints=ElasticJointConfig(enabled=True)))
    >>> st.diagram.HasOutputPort("motor_state")
    True
"""

from dataclasses import dataclass

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from basesense.plants.arm_profile import LoadArm
from basesense.plants.validation import ConfigError, check_vector

# The arms' default joint springs [N·m/rad], [EST] and their structural damping [N·m·s/rad] (about 2 % of critical
# against the reflected rotor inertia) are the profiles' ``joint_stiffness`` and ``joint_damping``.
#: Effort limit of the spring actuator [N·m]: far above any torque a gear transmits, so Drake never
#: clamps the spring (the drive's clamp is the motor's, in ``plants/drive.py``).
SPRING_EFFORT_LIMIT = 1e7


@dataclass
class ElasticJointConfig:
    """Elastic joints option of the arm models.

    Attributes:
        enabled: False: rigid joints (the encoder reads the link; rotor inertia reflected on the joint).
        stiffness: Joint spring K per joint [N·m/rad]; None: the arm's default (its profile's
            ``joint_stiffness``).
        damping: Joint spring damping D per joint [N·m·s/rad]; None: the arm's default.
        motor_inertia: The inertia B on the motor side of each spring, joint units [kg·m²]; None: the motors'
            reflected rotor inertia G² J_m. An arm without motors (a hydraulic arm, whose rotor inertias are 0)
            must give it: its actuators' side of the structure (``plants/titan2_structure.py``).
    """

    enabled: bool = False
    stiffness: list[float] | None = None
    damping: list[float] | None = None
    motor_inertia: list[float] | None = None

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        if self.stiffness is not None:
            k = check_vector("elastic_joints.stiffness", self.stiffness, size=6, nonnegative=True)
            if np.any(k <= 0):
                raise ConfigError("elastic_joints.stiffness: every joint spring needs K > 0 [N·m/rad]")
        if self.damping is not None:
            check_vector("elastic_joints.damping", self.damping, size=6, nonnegative=True)
        if self.motor_inertia is not None:
            b = check_vector("elastic_joints.motor_inertia", self.motor_inertia, size=6, nonnegative=True)
            if np.any(b <= 0):
                raise ConfigError("elastic_joints.motor_inertia: every motor side needs B > 0 [kg·m²]")

    def resolved(self, arm: str) -> tuple[np.ndarray, np.ndarray]:
        """(K [N·m/rad], D [N·m·s/rad]) for ``arm`` (a built-in name or a profile's path), defaults filled in."""
        profile = LoadArm(arm).profile
        k = self.stiffness if self.stiffness is not None else profile.joint_stiffness
        d = self.damping if self.damping is not None else profile.joint_damping
        return np.asarray(k, dtype=float), np.asarray(d, dtype=float)

    def motor_side_inertia(self, reflected_rotor_inertia) -> np.ndarray:
        """B per joint [kg·m²]: ``motor_inertia``, else ``reflected_rotor_inertia`` (G² J_m, the motors')."""
        if self.motor_inertia is not None:
            return np.asarray(self.motor_inertia, dtype=float)
        return np.asarray(reflected_rotor_inertia, dtype=float)


@TemplateSystem.define("ElasticJointMotors_", T_list=[float, AutoDiffXd])
def ElasticJointMotors_(T):
    class Impl(LeafSystem_[T]):
        """The six motors of elastic joints (module docstring), discrete at ``period``.

        Input ports (torque-driven motors, ``speed_gain`` None):
            joint_torque: Drive torque G τ_m, joint side [N·m] (6) (``Drive``'s output).
            joint_state: Link-side [q (rad); q̇ (rad/s)] (12).

        Input ports (speed-controlled motors, ``speed_gain`` Kv given: the drive's speed loop of
        ``plants/servo.py``, implicit in the motor's step):
            speed_reference: θ̇_ref, joint units [rad/s] (6).
            torque_feedforward: τ_ff, joint side [N·m] (6).
            joint_state: as above.
            The drive applies G τ_m = clamp(Kv (θ̇_ref − θ̇⁺) + τ_ff, ±effort_limit) with θ̇⁺ the motor
            speed at the end of the step (one implicit Euler step of the module docstring with Kv in it).

        Output ports:
            motor_state: [θ (rad); θ̇ (rad/s)] (12), motor angle over the gear ratio: the motor-side
                encoders in joint units (the state: the step's start).
            spring_reference: [θ⁺ (rad); θ̇⁺ (rad/s)] (12), the motor's state at the step's end (the
                module docstring's step, taken with the inputs now): the spring actuators' desired state.
            spring_torque: τ_s = K (θ − q) + D (θ̇ − q̇), the torque the spring puts on the link [N·m] (6).
            drive_torque (speed-controlled only): [G τ_m applied over the last step, joint side (6);
                command minus applied (6), zero inside the limits], [N·m] (12), a state output.

        Examples:
            >>> import numpy as np
            >>> from basesense.plants.elastic_joints import ElasticJointMotors
            >>> m = ElasticJointMotors(np.full(6, 1e5), np.full(6, 5.0), np.full(6, 0.2), 4e-4)
            >>> m.GetOutputPort("motor_state").size()
            12
        """

        def _construct(
            self, stiffness, damping, rotor_inertia, period: float, speed_gain=None, effort_limit=None, converter=None
        ):
            LeafSystem_[T].__init__(self, converter)
            self._K = np.asarray(stiffness, dtype=float)
            self._D = np.asarray(damping, dtype=float)
            self._B = np.asarray(rotor_inertia, dtype=float)
            self._h = float(period)
            if not self._h > 0:
                raise ValueError("ElasticJointMotors: needs a discrete plant (period > 0)")
            if np.any(self._B <= 0):
                raise ValueError("ElasticJointMotors: every motor needs a reflected rotor inertia > 0 [kg·m²]")
            self._Kv = None if speed_gain is None else np.asarray(speed_gain, dtype=float)
            self._limit = None if effort_limit is None else np.asarray(effort_limit, dtype=float)
            self._x = self.DeclareVectorInputPort("joint_state", 12)
            self._state = self.DeclareDiscreteState(12)
            if self._Kv is None:
                self._tau = self.DeclareVectorInputPort("joint_torque", 6)
                self.DeclarePeriodicDiscreteUpdateEvent(self._h, 0.0, self._update)
            else:
                if self._Kv.shape != (6,) or np.any(~(self._Kv > 0)):
                    raise ValueError("ElasticJointMotors: speed_gain needs six gains > 0 [N·m·s/rad]")
                if self._limit is None or self._limit.shape != (6,) or np.any(~(self._limit > 0)):
                    raise ValueError("ElasticJointMotors: a speed loop needs six effort limits > 0 [N·m]")
                self._v_ref = self.DeclareVectorInputPort("speed_reference", 6)
                self._tau_ff = self.DeclareVectorInputPort("torque_feedforward", 6)
                self._drive = self.DeclareDiscreteState(12)
                self.DeclarePeriodicDiscreteUpdateEvent(self._h, 0.0, self._update_speed_loop)
                self.DeclareStateOutputPort("drive_torque", self._drive)
            self.DeclareStateOutputPort("motor_state", self._state)
            self._reference = self.DeclareVectorOutputPort(
                "spring_reference",
                12,
                self._calc_reference,
                {self.xd_ticket(), self.all_input_ports_ticket()},
            )
            self.DeclareVectorOutputPort("spring_torque", 6, self._calc_spring)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._K, other._D, other._B, other._h, other._Kv, other._limit, converter)

        def _spring(self, context) -> np.ndarray:
            s = context.get_discrete_state(self._state).CopyToVector()
            x = self._x.Eval(context)
            return self._K * (s[:6] - x[:6]) + self._D * (s[6:] - x[6:])

        def _free_step(self, context):
            """(θ, B θ̇ + h (−K (θ − q − h q̇) + D q̇), B + h D + h² K): the module docstring's step without the
            drive's torque, against the link carried on at its present speed."""
            s = context.get_discrete_state(self._state).CopyToVector()
            x = self._x.Eval(context)
            th, w = s[:6], s[6:]
            h, K, D, B = self._h, self._K, self._D, self._B
            rest = B * w + h * (-K * (th - x[:6] - h * x[6:]) + D * x[6:])
            return th, rest, B + h * D + h * h * K

        def _speed_step(self, context):
            """(θ̇⁺, applied, command): the speed loop's step, implicit in θ̇⁺ unless the drive is at its limit."""
            _, rest, free = self._free_step(context)
            h, Kv = self._h, self._Kv
            v_ref, tau_ff = self._v_ref.Eval(context), self._tau_ff.Eval(context)
            w_cmd = (rest + h * (Kv * v_ref + tau_ff)) / (free + h * Kv)
            command = Kv * (v_ref - w_cmd) + tau_ff
            applied = np.array(
                [c if -m <= c <= m else T(m if c > 0 else -m) for c, m in zip(command, self._limit, strict=True)]
            )
            clamped = np.array([not (-m <= c <= m) for c, m in zip(command, self._limit, strict=True)])
            return np.where(clamped, (rest + h * applied) / free, w_cmd), applied, command

        def _calc_reference(self, context, output: BasicVector_[T]) -> None:
            th = context.get_discrete_state(self._state).CopyToVector()[:6]
            if self._Kv is None:
                _, rest, free = self._free_step(context)
                w_new = (rest + self._h * self._tau.Eval(context)) / free
            else:
                w_new = self._speed_step(context)[0]
            output.SetFromVector(np.concatenate([th + self._h * w_new, w_new]))

        def _update(self, context, discrete_state) -> None:
            discrete_state.get_mutable_vector(self._state).SetFromVector(self._reference.Eval(context))

        def _update_speed_loop(self, context, discrete_state) -> None:
            _, applied, command = self._speed_step(context)
            discrete_state.get_mutable_vector(self._state).SetFromVector(self._reference.Eval(context))
            discrete_state.get_mutable_vector(self._drive).SetFromVector(np.concatenate([applied, command - applied]))

        def speed_gain(self) -> np.ndarray | None:
            """The drive's speed-loop gains Kv, joint side [N·m·s/rad] (None for torque-driven motors)."""
            return None if self._Kv is None else self._Kv.copy()

        def _calc_spring(self, context, output: BasicVector_[T]) -> None:
            output.SetFromVector(self._spring(context))

        def stiffness(self) -> np.ndarray:
            """K [N·m/rad]."""
            return self._K.copy()

        def rotor_inertia(self) -> np.ndarray:
            """B = G² J_m, joint side [kg·m²]."""
            return self._B.copy()

    return Impl


ElasticJointMotors = ElasticJointMotors_[None]
