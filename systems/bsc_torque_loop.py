"""Base sensor control's inner loop: integral control of the base-sensed joint torque.

Morel & Dubowsky 1996 eq. (11), BSC 2000 eq. (25): with τ_d the desired joint torque
(from the PD outer loop, eq. 27 / eq. 13, plus any gravity feedforward) and τ̂ the joint
torque estimated from the base wrench (``systems/base_sensor_joint_torques.py``),

    τ_cmd = f·τ_d + K_I ∫(τ_d - τ̂) dt,        f = 1 with feedforward, 0 without (per joint),

sampled every ``period`` [s]: z[k+1] = z[k] + h K_I (τ_d[k] - τ̂[k]), and the command
f·τ_d[k] + z[k+1] is held until the next tick (one sample of delay from the measurement,
as in ``systems/joint_pd_controller.py``). A joint with K_I = 0 has no integral (its state
stays 0: a pass-through of f·τ_d, no dormant integrator). Because τ̂ is the torque the joint transmits
to its link, the integral winds up through a friction torque the motor must overcome:
that is the friction cancellation. Units: torques joint side [N·m], K_I [1/s].

K_I is a numeric parameter of the Context (the constructor's value is its default; ``SetKi``), so a gain
search builds the loop once and sets each K_I in a fresh Context.

Anti-windup: when ``torque_limit`` (joint side, per joint) is given, the integral is held
so that the command never asks for more than the limit (conditional integration by
clamping); ``saturated`` reads 1 where that clamp is active.

Input ports:
    desired_torque: τ_d [N·m] (n).
    estimated_torque: τ̂ [N·m] (n).

Output ports:
    motor_torque_command: τ_cmd / G, motor side [N·m] (n), held.
    saturated: 1.0 per joint where the anti-windup clamp held the integral at the last tick.

Examples:
    >>> import numpy as np
    >>> from basesense.systems.bsc_torque_loop import BSCTorqueLoop
    >>> loop = BSCTorqueLoop(ki=[200.0], gear_ratio=[62.6], period=1 / 300)
    >>> loop.GetOutputPort("motor_torque_command").size()
    1
"""

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem


@TemplateSystem.define("BSCTorqueLoop_", T_list=[float, AutoDiffXd])
def BSCTorqueLoop_(T):
    class Impl(LeafSystem_[T]):
        """Integral torque loop with optional feedforward; see the module docstring.

        Args:
            ki: K_I per joint [1/s] (>= 0).
            gear_ratio: G per joint (motor command = joint torque / G).
            period: Sampling period [s] (> 0).
            feedforward: Adds τ_d to the command (eq. 25); False gives pure integral control. A bool, or
                one per joint.
            torque_limit: Joint-side command bound for anti-windup [N·m] per joint; None: none.
        """

        def _construct(self, ki, gear_ratio, period, feedforward=True, torque_limit=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._ki = np.asarray(ki, dtype=float).ravel()
            n = self._ki.size
            self._G = np.asarray(gear_ratio, dtype=float).ravel()
            self._period = float(period)
            self._ff = np.broadcast_to(np.asarray(feedforward, dtype=float), self._ki.shape).copy()
            self._limit = None if torque_limit is None else np.asarray(torque_limit, dtype=float).ravel()
            if self._G.size != n or np.any(self._ki < 0) or not np.all(np.isfinite(self._ki)):
                raise ValueError(f"BSCTorqueLoop: ki (finite, >= 0) and gear_ratio need one entry per joint ({n})")
            if not self._period > 0:
                raise ValueError(f"BSCTorqueLoop: period must be > 0, got {period}")
            if self._limit is not None and (self._limit.size != n or np.any(~(self._limit > 0))):
                raise ValueError(f"BSCTorqueLoop: torque_limit needs one entry > 0 per joint ({n})")
            self._n = n
            self._ki_param = self.DeclareNumericParameter(BasicVector_[T](self._ki))
            self._desired = self.DeclareVectorInputPort("desired_torque", n)
            self._estimated = self.DeclareVectorInputPort("estimated_torque", n)
            self._command_index = self.DeclareDiscreteState(n)
            self._integral_index = self.DeclareDiscreteState(n)  # z, joint side [N·m]
            self._saturated_index = self.DeclareDiscreteState(n)
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
            self.DeclareStateOutputPort("motor_torque_command", self._command_index)
            self.DeclareStateOutputPort("saturated", self._saturated_index)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._ki, other._G, other._period, other._ff, other._limit, converter)

        def SetKi(self, context, ki) -> None:
            """Sets K_I [1/s] (n, finite, >= 0) in this system's ``context``. Raises ValueError."""
            x = np.asarray(ki, dtype=float).ravel()
            if x.size != self._n or not np.all(np.isfinite(x) & (x >= 0)):
                raise ValueError(f"BSCTorqueLoop: ki needs {self._n} finite entries >= 0, got {x.tolist()}")
            context.get_mutable_numeric_parameter(self._ki_param).SetFromVector(x)

        def Ki(self, context) -> np.ndarray:
            """K_I [1/s] in this system's ``context``."""
            return context.get_numeric_parameter(self._ki_param).CopyToVector()

        def _update(self, context, discrete_state) -> None:
            tau_d = self._desired.Eval(context)
            ki = context.get_numeric_parameter(self._ki_param).CopyToVector()
            z = context.get_discrete_state(self._integral_index).CopyToVector() + self._period * ki * (
                tau_d - self._estimated.Eval(context)
            )
            z = np.array([zi if k > 0 else 0.0 * zi for zi, k in zip(z, ki, strict=True)])
            base = self._ff * tau_d
            saturated = np.zeros(self._n)
            if self._limit is not None:
                clamped = []
                for i in range(self._n):
                    lo, hi = -self._limit[i] - base[i], self._limit[i] - base[i]
                    zi = min(max(z[i], lo), hi)
                    saturated[i] = 0.0 if zi == z[i] else 1.0
                    clamped.append(zi)
                z = np.array(clamped)
            discrete_state.get_mutable_vector(self._integral_index).SetFromVector(z)
            discrete_state.get_mutable_vector(self._command_index).SetFromVector((base + z) / self._G)
            discrete_state.get_mutable_vector(self._saturated_index).SetFromVector(saturated)

        def integral_state_index(self) -> int:
            """Discrete state group of z (set it to start from a held torque, bumpless)."""
            return self._integral_index

        def command_state_index(self) -> int:
            """Discrete state group of the held motor command."""
            return self._command_index

    return Impl


BSCTorqueLoop = BSCTorqueLoop_[None]
