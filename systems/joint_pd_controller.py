"""Discrete joint PD position controller producing motor torque commands.

Every ``period`` [s] it samples the joint state and the reference and holds

    τ_joint = Kp (q_d - q) + Kd (v_d - v) + τ_ff,    τ_motor = τ_joint / G,

so the command reaches the drive one tick after the measurement it is computed from
(one sample of delay, as a real controller has). Written as a TemplateSystem so a loop
containing it converts to AutoDiffXd for linearization.

Example:
    >>> import numpy as np
    >>> from systems.joint_pd_controller import JointPdController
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
        """PD on six joints; ports as in the module docstring.

        Input ports:
            joint_state: [q (rad); v (rad/s)] (12).
            desired_state: [q_d (rad); v_d (rad/s)] (12).
            feedforward_torque: Joint-side feedforward τ_ff [N·m] (6); zero if unconnected.

        Output ports:
            motor_torque_command: Motor-side torque [N·m] (6), held between ticks.
        """

        def _construct(self, kp, kd, gear_ratio, period, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._kp = np.asarray(kp, dtype=float)
            self._kd = np.asarray(kd, dtype=float)
            self._G = np.asarray(gear_ratio, dtype=float)
            self._period = float(period)
            self._state_in = self.DeclareVectorInputPort("joint_state", 12)
            self._desired_in = self.DeclareVectorInputPort("desired_state", 12)
            self._ff_in = self.DeclareVectorInputPort("feedforward_torque", 6)
            index = self.DeclareDiscreteState(6)
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
            self.DeclareStateOutputPort("motor_torque_command", index)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._kp, other._kd, other._G, other._period, converter)

        def _update(self, context, discrete_state):
            x = self._state_in.Eval(context)
            xd = self._desired_in.Eval(context)
            tau = self._kp * (xd[:6] - x[:6]) + self._kd * (xd[6:] - x[6:])
            if self._ff_in.HasValue(context):
                tau = tau + self._ff_in.Eval(context)
            discrete_state.get_mutable_vector(0).SetFromVector(tau / self._G)

    return Impl


JointPdController = JointPdController_[None]
