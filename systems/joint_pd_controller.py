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
integrates in continuous state) for continuous-time analysis builds.

The gains Kp, Kd and (with ``ki``) Ki are numeric parameters of the Context (the constructor's values are
their defaults): a gain search or a sweep builds the loop once and sets each point's gains in a fresh
Context with ``SetGains``, as Drake's own systems keep their parameters. Written as a
TemplateSystem so a loop containing it converts to AutoDiffXd for linearization.
``SampledJointPdController`` is the sampled PD without integral in Drake primitives (no Python
per tick), what the loops use when they have no integral action.

Examples:
    >>> import numpy as np
    >>> from basesense.systems.joint_pd_controller import JointPdController
    >>> pd = JointPdController(kp=np.full(6, 100.0), kd=np.full(6, 5.0),
    ...                        gear_ratio=np.full(6, 50.0), period=4e-4)
    >>> pd.get_output_port().get_name()
    'motor_torque_command'
"""

import numpy as np
from pydrake.systems.framework import BasicVector_, Diagram, DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import LinearSystem, Multiplexer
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
            for name, x in (("kp", self._kp), ("kd", self._kd)):
                if not np.all(np.isfinite(x) & (x >= 0)):
                    raise ValueError(f"JointPdController: {name} must be finite and >= 0 per joint, got {x.tolist()}")
            if not np.all(np.isfinite(self._G) & (self._G != 0)):
                raise ValueError(
                    f"JointPdController: gear_ratio must be finite and non-zero per joint (it divides "
                    f"the joint torque into motor torque), got {self._G.tolist()}"
                )
            self._ki = None if ki is None else np.asarray(ki, dtype=float).ravel()
            self._limit = (
                np.full(n, np.inf) if integral_limit is None else np.asarray(integral_limit, dtype=float).ravel()
            )
            if self._ki is not None and (self._ki.size != n or np.any(self._ki < 0)):
                raise ValueError(f"JointPdController: ki needs one entry >= 0 per joint ({n})")
            if self._limit.size != n or np.any(~(self._limit > 0)):
                raise ValueError(f"JointPdController: integral_limit needs one entry > 0 per joint ({n})")
            self._n = n
            self._period = float(period)
            if not self._period >= 0:
                raise ValueError(f"JointPdController: period must be >= 0, got {period}")
            self._kp_param = self.DeclareNumericParameter(BasicVector_[T](self._kp))
            self._kd_param = self.DeclareNumericParameter(BasicVector_[T](self._kd))
            if self._ki is not None:
                self._ki_param = self.DeclareNumericParameter(BasicVector_[T](self._ki))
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
            Impl._construct(
                self,
                other._kp,
                other._kd,
                other._G,
                other._period,
                other._ki,
                None if np.all(np.isinf(other._limit)) else other._limit,
                converter,
            )

        def _error(self, context):
            n = self._n
            x = self._state_in.Eval(context)
            xd = self._desired_in.Eval(context)
            return xd[:n] - x[:n], xd[n:] - x[n:]

        def SetGains(self, context, *, kp=None, kd=None, ki=None) -> None:
            """Sets the gains in this system's ``context`` (n each, >= 0; None keeps one): Kp [N·m/rad], Kd
            [N·m·s/rad], Ki [N·m/(rad·s)] (only when built with ``ki``). Raises ValueError naming the gain."""
            for name, values, index in (
                ("kp", kp, self._kp_param),
                ("kd", kd, self._kd_param),
                ("ki", ki, getattr(self, "_ki_param", None)),
            ):
                if values is None:
                    continue
                if index is None:
                    raise ValueError("JointPdController: ki is set only on a controller built with ki (a PID)")
                x = np.asarray(values, dtype=float).ravel()
                if x.size != self._n or not np.all(np.isfinite(x) & (x >= 0)):
                    raise ValueError(f"JointPdController: {name} needs {self._n} finite entries >= 0, got {x.tolist()}")
                context.get_mutable_numeric_parameter(index).SetFromVector(x)

        def Gains(self, context) -> dict:
            """{"kp", "kd"[, "ki"]}: the gains in this system's ``context`` (units as ``SetGains``)."""
            out = {
                "kp": context.get_numeric_parameter(self._kp_param).CopyToVector(),
                "kd": context.get_numeric_parameter(self._kd_param).CopyToVector(),
            }
            if self._ki is not None:
                out["ki"] = context.get_numeric_parameter(self._ki_param).CopyToVector()
            return out

        def _clamp(self, integral, ki):
            bound = self._limit / np.where(ki > 0, ki, 1.0)
            return np.array(
                [min(max(i, -b), b) if k > 0 else 0.0 * i for i, b, k in zip(integral, bound, ki, strict=True)]
            )

        def _command(self, context, integral=None):
            e, de = self._error(context)
            kp = context.get_numeric_parameter(self._kp_param).CopyToVector()
            kd = context.get_numeric_parameter(self._kd_param).CopyToVector()
            tau = kp * e + kd * de
            if integral is not None:
                tau = tau + context.get_numeric_parameter(self._ki_param).CopyToVector() * integral
            if self._ff_in.HasValue(context):
                tau = tau + self._ff_in.Eval(context)
            return tau / self._G

        def _update(self, context, discrete_state):
            integral = None
            if self._ki is not None:
                e, _ = self._error(context)
                previous = context.get_discrete_state(self._integral_index).CopyToVector()
                ki = context.get_numeric_parameter(self._ki_param).CopyToVector()
                integral = self._clamp(previous + self._period * e, ki)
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


def SampledJointPdController(kp, kd, gear_ratio, period: float) -> Diagram:
    """``JointPdController`` without integral action, sampled (``period`` > 0), in Drake primitives: a
    discrete ``LinearSystem`` holding τ_motor[k+1] = (Kp (q_d - q) + Kd (v_d - v) + τ_ff) / G, so that no
    Python runs per tick (the same ports, the same one tick of delay; converts to AutoDiffXd).

    Input ports: joint_state [q; v] (2n), desired_state [q_d; v_d] (2n), feedforward_torque (n, joint side,
    N·m; must be connected or fixed). Output port: motor_torque_command [N·m] (n), the held state.

    Examples:
        >>> import numpy as np
        >>> from basesense.systems.joint_pd_controller import JointPdController, SampledJointPdController
        >>> fast = SampledJointPdController(np.full(6, 100.0), np.full(6, 5.0), np.full(6, 50.0), 4e-4)
        >>> ref = JointPdController(np.full(6, 100.0), np.full(6, 5.0), np.full(6, 50.0), 4e-4)
        >>> x, xd, ff = np.linspace(-1, 1, 12), np.linspace(0.5, -0.3, 12), np.arange(6.0)
        >>> outs = []
        >>> for system in (fast, ref):
        ...     ctx = system.CreateDefaultContext()
        ...     for name, value in (("joint_state", x), ("desired_state", xd), ("feedforward_torque", ff)):
        ...         _ = system.GetInputPort(name).FixValue(ctx, value)
        ...     update = system.EvalUniquePeriodicDiscreteUpdate(ctx)
        ...     outs.append(update.get_vector(0).CopyToVector())
        >>> bool(np.allclose(outs[0], outs[1], rtol=1e-14, atol=1e-14))
        True
    """
    kp, kd = np.asarray(kp, float).ravel(), np.asarray(kd, float).ravel()
    G = np.asarray(gear_ratio, float).ravel()
    n = kp.size
    if kd.size != n or G.size != n:
        raise ValueError(f"SampledJointPdController: kp, kd, gear_ratio need one entry per joint ({n})")
    if not period > 0:
        raise ValueError(f"SampledJointPdController: period must be > 0, got {period}")
    Ginv = np.diag(1.0 / G)
    B = Ginv @ np.hstack([-np.diag(kp), -np.diag(kd), np.diag(kp), np.diag(kd), np.eye(n)])
    b = DiagramBuilder()
    inputs = b.AddNamedSystem("inputs", Multiplexer([2 * n, 2 * n, n]))
    law = b.AddNamedSystem("pd_law", LinearSystem(np.zeros((n, n)), B, np.eye(n), np.zeros((n, 5 * n)), float(period)))
    b.Connect(inputs.get_output_port(), law.get_input_port())
    for i, name in enumerate(("joint_state", "desired_state", "feedforward_torque")):
        b.ExportInput(inputs.get_input_port(i), name)
    b.ExportOutput(law.get_output_port(), "motor_torque_command")
    return b.Build()
