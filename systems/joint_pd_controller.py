"""Joint PD (or PID) position controller producing motor torque commands.

For n joints (n = len(kp)), every ``period`` [s] it samples the joint state and the
reference and holds

    τ_joint = Kp (q_d - q) + Kd (v_d - v) + Ki ∫(q_d - q) dt + τ_ff,    τ_motor = τ_joint / G,

so the command reaches the drive one tick after the measurement it is computed from
(one sample of delay, as a real controller has). The integral term is there only when
``ki`` is given (the conventional PID baseline of the BSC papers); a joint with Ki = 0
keeps its integral at 0 (no dormant integrator). Sampled, the integral is a running sum
updated before the command is formed, I[k+1] = I[k] + h e[k]; anti-windup (sampled form)
clamps the integral term Ki·I to ±``integral_limit`` [N·m] (joint side) per joint.
``period = 0`` gives the continuous-time law (direct feedthrough, no state; a PID then
integrates in continuous state) for continuous-time analysis builds. Written as a
TemplateSystem so a loop containing it converts to AutoDiffXd for linearization.

Example:
    >>> import numpy as np
    >>> from basesense.systems.joint_pd_controller import JointPdController
    >>> pd = JointPdController(kp=np.full(6, 100.0), kd=np.full(6, 5.0),
    ...                        gear_ratio=np.full(6, 50.0), period=4e-4)
    >>> pd.get_output_port().get_name()
    'motor_torque_command'
"""

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem


@TemplateSystem.define("JointPdController_")
def JointPdController_(T):
    class Impl(LeafSystem_[T]):
        """PD on n joints; ports as in the module docstring.

        Input ports:
            joint_state: [q (rad); v (rad/s)] (2n).
            desired_state: [q_d (rad); v_d (rad/s)] (2n).
            feedforward_torque: Joint-side feedforward τ_ff [N·m] (n); zero if unconnected.

        Output ports:
            motor_torque_command: Motor-side torque [N·m] (n), held between ticks
                (``period > 0``) or computed continuously (``period = 0``).
        """

        def _construct(self, kp, kd, gear_ratio, period, ki=None, integral_limit=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._kp = np.asarray(kp, dtype=float).ravel()
            n = self._kp.size
            self._kd = np.asarray(kd, dtype=float).ravel()
            self._G = np.asarray(gear_ratio, dtype=float).ravel()
            if self._kd.size != n or self._G.size != n:
                raise ValueError(f"JointPdController: kp, kd, gear_ratio need one entry per joint ({n})")
            self._ki = None if ki is None else np.asarray(ki, dtype=float).ravel()
            self._limit = (np.full(n, np.inf) if integral_limit is None
                           else np.asarray(integral_limit, dtype=float).ravel())  # fmt: skip
            if self._ki is not None and (self._ki.size != n or np.any(self._ki < 0)):
                raise ValueError(f"JointPdController: ki needs one entry >= 0 per joint ({n})")
            if self._limit.size != n or np.any(~(self._limit > 0)):
                raise ValueError(f"JointPdController: integral_limit needs one entry > 0 per joint ({n})")
            self._n = n
            self._period = float(period)
            if not self._period >= 0:
                raise ValueError(f"JointPdController: period must be >= 0, got {period}")
            self._state_in = self.DeclareVectorInputPort("joint_state", 2 * n)
            self._desired_in = self.DeclareVectorInputPort("desired_state", 2 * n)
            self._ff_in = self.DeclareVectorInputPort("feedforward_torque", n)
            if self._period > 0:
                index = self.DeclareDiscreteState(n)
                if self._ki is not None:
                    self._integral_index = self.DeclareDiscreteState(n)  # ∫e [rad·s]
                self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
                self.DeclareStateOutputPort("motor_torque_command", index)
            else:
                if self._ki is not None:
                    self.DeclareContinuousState(n)
                self.DeclareVectorOutputPort("motor_torque_command", n, self._calc_continuous)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._kp, other._kd, other._G, other._period, other._ki,
                            None if np.all(np.isinf(other._limit)) else other._limit, converter)  # fmt: skip

        def _error(self, context):
            n = self._n
            x = self._state_in.Eval(context)
            xd = self._desired_in.Eval(context)
            return xd[:n] - x[:n], xd[n:] - x[n:]

        def _clamp(self, integral):
            bound = self._limit / np.where(self._ki > 0, self._ki, 1.0)
            return np.array([min(max(i, -b), b) if k > 0 else 0.0 * i
                             for i, b, k in zip(integral, bound, self._ki, strict=True)])  # fmt: skip

        def _command(self, context, integral=None):
            e, de = self._error(context)
            tau = self._kp * e + self._kd * de
            if integral is not None:
                tau = tau + self._ki * integral
            if self._ff_in.HasValue(context):
                tau = tau + self._ff_in.Eval(context)
            return tau / self._G

        def _update(self, context, discrete_state):
            integral = None
            if self._ki is not None:
                e, _ = self._error(context)
                previous = context.get_discrete_state(self._integral_index).CopyToVector()
                integral = self._clamp(previous + self._period * e)
                discrete_state.get_mutable_vector(self._integral_index).SetFromVector(integral)
            discrete_state.get_mutable_vector(0).SetFromVector(self._command(context, integral))

        def _calc_continuous(self, context, output):
            with np.errstate(invalid="ignore"):  # Drake probes outputs with NaN inputs while building
                integral = None if self._ki is None else context.get_continuous_state_vector().CopyToVector()
                output.SetFromVector(self._command(context, integral))

        def DoCalcTimeDerivatives(self, context, derivatives):
            if self._ki is not None:
                with np.errstate(invalid="ignore"):
                    e, _ = self._error(context)
                derivatives.get_mutable_vector().SetFromVector(e)

    return Impl


JointPdController = JointPdController_[None]
