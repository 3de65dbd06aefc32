"""The admittance inner loop of Gattringer et al. 2021 §6: admittance law -> differential IK -> joint loop.

The admittance law (eq. 32, ``systems/admittance_law.py``) turns the measured EE wrench into a
pose offset on its compliant axes; the offset is added to the nominal TCP reference (position
[m] and, optionally, a rotation vector [rad]); damped-least-squares differential IK
(``systems/differential_ik.py``) turns the TCP reference into joint references about the fixed
TCP orientation ``R_WE``; the joint position loop drives the station: on a station with
``actuation: servo`` the industrial servo's position loop (``plants/servo.py``: integral action on the
motor encoders, the drives' speed loops in the station), else ``systems/joint_pd_controller.py``'s sampled
PD with one tick of delay (optional integral action) on the motor torque command.
All three run at the station's time step (the paper's 400 µs controller cycle).

Examples:
    >>> import numpy as np
    >>> from pydrake.math import RollPitchYaw, RotationMatrix
    >>> from pydrake.systems.framework import DiagramBuilder
    >>> from pydrake.systems.primitives import ConstantVectorSource
    >>> from basesense.plants.station import MakeStation, StationConfig
    >>> from basesense.systems.admittance_inner_loop import AddAdmittanceInnerLoop, AdmittanceInnerLoopConfig
    >>> from basesense.systems.arm_model import ArmModel
    >>> station = MakeStation(StationConfig(arm="tx90l", mount="six_axis"))
    >>> b = DiagramBuilder()
    >>> sd = b.AddNamedSystem("station", station.diagram)
    >>> wrench = b.AddSystem(ConstantVectorSource(np.zeros(6)))
    >>> p_ref = b.AddSystem(ConstantVectorSource([0.75, 0.0, 0.3]))
    >>> ff = b.AddSystem(ConstantVectorSource(np.zeros(6)))
    >>> loop = AddAdmittanceInnerLoop(b, sd, station, model=ArmModel("tx90l"), config=AdmittanceInnerLoopConfig(),
    ...     measured_wrench=wrench.get_output_port(), position_reference=p_ref.get_output_port(),
    ...     feedforward_torque=ff.get_output_port(), R_WE=RotationMatrix(RollPitchYaw(np.pi, 0, 0)),
    ...     q_start=[0.0, 0.6, 1.6, 0.0, 0.9, 0.0])
    >>> loop.law.GetOutputPort("pose_offset").size()
    6
"""

from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.primitives import Adder, ConstantVectorSource, Demultiplexer, Multiplexer

from basesense.plants.servo import ServoPositionLoop
from basesense.plants.validation import ConfigError, check_scalar, check_vector
from basesense.systems.admittance_law import AdmittanceLaw
from basesense.systems.arm_model import ArmModel
from basesense.systems.differential_ik import DampedLeastSquaresIK
from basesense.systems.encoder_monitor import EncoderMonitor
from basesense.systems.joint_pd_controller import JointPdController, SampledJointPdController


@dataclass
class AdmittanceInnerLoopConfig:
    """Gains of the three stages (defaults: the insertion's, TX90L on load cells).

    Attributes:
        mass, damping, stiffness: The admittance's M, D, K per axis (rx, ry, rz, x, y, z)
            [kg·m², N·m·s/rad, N·m/rad; kg, N·s/m, N/m].
        axes: 1 where the axis is compliant (admittance), 0 where it is position-controlled; None: the
            scenario's own choice (the insertion's: by its wrench source), which it fills in before it builds.
        deadband: Per-component deadband of the measured wrench [N·m, N].
        filter_hz: Low-pass of the measured wrench [Hz] (0: none).
        ik_gain: The differential IK's pull-in gain [1/s].
        joint_kp, joint_kd: The joint position loop's gains (joint side) [N·m/rad, N·m·s/rad].
        joint_ki: Integral gains [N·m/(rad·s)]; all zero: a PD loop.
        encoder_stuck_samples: With the servo, an encoder whose reading repeats this many ticks running has
            stopped: every drive gets zero speed (``systems/encoder_monitor.py``); 0: no monitor.
    """

    mass: list[float] = field(default_factory=lambda: [0.5, 0.5, 0.5, 10.0, 10.0, 10.0])
    damping: list[float] = field(default_factory=lambda: [200.0, 200.0, 200.0, 2e4, 2e4, 2e4])
    stiffness: list[float] = field(default_factory=lambda: [0.0] * 6)
    axes: list[float] | None = field(default_factory=lambda: [0.0, 0.0, 0.0, 1.0, 1.0, 0.0])
    deadband: list[float] = field(default_factory=lambda: [0.2, 0.2, 0.2, 2.0, 2.0, 2.0])
    filter_hz: float = 100.0
    ik_gain: float = 100.0
    joint_kp: list[float] = field(default_factory=lambda: [1.2e5, 1.2e5, 6e4, 6e3, 6e3, 1.6e3])
    joint_kd: list[float] = field(default_factory=lambda: [800.0, 3000.0, 1000.0, 40.0, 30.0, 8.0])
    joint_ki: list[float] = field(default_factory=lambda: [0.0] * 6)
    encoder_stuck_samples: int = 50

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        check_vector("mass", self.mass, size=6, positive=True)
        if self.axes is None:
            raise ConfigError("axes: None leaves the compliant axes to a scenario; the inner loop needs 6 of 0 or 1")
        for name in ("damping", "stiffness", "axes", "deadband", "joint_kp", "joint_kd", "joint_ki"):
            check_vector(name, getattr(self, name), size=6, nonnegative=True)
        check_scalar("filter_hz", self.filter_hz, nonnegative=True)
        check_scalar("ik_gain", self.ik_gain, positive=True)
        if not isinstance(self.encoder_stuck_samples, int) or self.encoder_stuck_samples < 0:
            raise ConfigError(f"encoder_stuck_samples: {self.encoder_stuck_samples!r} must be an integer >= 0")


@dataclass
class AdmittanceInnerLoop:
    """The systems ``AddAdmittanceInnerLoop`` added: the admittance ``law`` (its ``pose_offset`` output is
    [θ (rad, 3); p (m, 3)]), the differential ``ik``, the ``joint_loop`` and, with the servo, the
    ``encoder_monitor`` (else None)."""

    law: AdmittanceLaw
    ik: DampedLeastSquaresIK
    joint_loop: object
    encoder_monitor: EncoderMonitor | None = None

    def SetHoldingTorque(self, station, root_context, joint_torque) -> None:
        """Starts the joint loop holding ``joint_torque`` [N·m] (joint side, e.g. the gravity feedforward): the
        sampled PD's held command becomes joint_torque / G; the servo (the feedforward reaches its drives
        directly) starts from its zero state."""
        if station.config.actuation == "servo":
            return
        self.joint_loop.GetMyMutableContextFromRoot(root_context).SetDiscreteState(
            0, np.asarray(joint_torque, float) / station.gear_ratios()
        )


def AddAdmittanceInnerLoop(
    builder,
    station_system,
    station,
    *,
    model: ArmModel,
    config: AdmittanceInnerLoopConfig,
    measured_wrench,
    position_reference,
    feedforward_torque,
    R_WE,
    q_start,
    rotation_reference=None,
    wrench_valid=None,
    prefix: str = "",
) -> AdmittanceInnerLoop:
    """Adds admittance law -> DLS IK -> joint position loop and connects it to the station's motor command.

    Args:
        builder: The DiagramBuilder holding the station.
        station_system: The station's diagram inside ``builder`` (``joint_state`` in,
            ``motor_torque_command`` out of the controller).
        station: The ``Station`` (time step, gear ratios).
        model: The controller's arm model (with its payload) for the IK.
        config: The gains; validated here.
        measured_wrench: Output port of the wrench the law yields to ([τ; f] at the TCP, in W), e.g.
            ``AddBaseSensorWrenchEstimate(...).wrench``.
        position_reference: Output port of the nominal TCP position in W [m] (3).
        feedforward_torque: Output port of the joint-side torque feedforward [N·m] (6), e.g. gravity.
        R_WE: The TCP orientation the IK holds (a RotationMatrix).
        q_start: The joint angles the IK starts from [rad] (6).
        rotation_reference: Optional output port of a reference rotation vector [rad] (3) added to the law's.
        wrench_valid: Optional output port (1) saying whether ``measured_wrench`` may be used, e.g.
            ``AddBaseSensorWrenchEstimate(...).valid``: on an invalid tick the law latches a sensor fault and the
            robot stops where it is commanded (``systems/admittance_law.py``). A non-finite wrench stops it too.
        prefix: Prepended to the added systems' names.

    Returns:
        AdmittanceInnerLoop.
    """
    config.validate()
    h = station.config.time_step
    b = builder

    def add(name, system):
        return b.AddNamedSystem(prefix + name, system)

    law = add(
        "admittance",
        AdmittanceLaw(
            config.mass,
            config.damping,
            config.stiffness,
            config.axes,
            h,
            deadband=config.deadband,
            filter_hz=config.filter_hz,
        ),
    )
    b.Connect(measured_wrench, law.GetInputPort("measured_wrench"))
    if wrench_valid is not None:
        b.Connect(wrench_valid, law.GetInputPort("wrench_valid"))
    # The nominal pose [θ; p] the law's stop on a sensor fault holds the commanded pose against.
    nominal = add("nominal_pose", Multiplexer([3, 3]))
    if rotation_reference is None:
        rotation_reference = add("no_rotation_reference", ConstantVectorSource(np.zeros(3))).get_output_port()
    b.Connect(rotation_reference, nominal.get_input_port(0))
    b.Connect(position_reference, nominal.get_input_port(1))
    b.Connect(nominal.get_output_port(), law.GetInputPort("nominal_pose"))
    ik = add("differential_ik", DampedLeastSquaresIK(model, R_WE, np.asarray(q_start, float), h, gain=config.ik_gain))
    split = add("offset_split", Demultiplexer([3, 3]))
    b.Connect(law.GetOutputPort("pose_offset"), split.get_input_port())
    p_sum = add("position_sum", Adder(2, 3))
    b.Connect(position_reference, p_sum.get_input_port(0))
    b.Connect(split.get_output_port(1), p_sum.get_input_port(1))
    b.Connect(p_sum.get_output_port(), ik.GetInputPort("position_desired"))
    if rotation_reference is None:
        b.Connect(split.get_output_port(0), ik.GetInputPort("rotation_offset"))
    else:
        theta_sum = add("rotation_sum", Adder(2, 3))
        b.Connect(rotation_reference, theta_sum.get_input_port(0))
        b.Connect(split.get_output_port(0), theta_sum.get_input_port(1))
        b.Connect(theta_sum.get_output_port(), ik.GetInputPort("rotation_offset"))
    if station.config.actuation == "servo":
        # The industrial servo (plants/servo.py): the position loop on the motor encoders, the drives' speed
        # loops in the station; the feedforward goes to the drives. The joint_* gains are not used.
        servo = add("joint_position_loop", ServoPositionLoop(station.config.servo, h))
        b.Connect(ik.GetOutputPort("joint_desired_state"), servo.GetInputPort("desired_state"))
        b.Connect(station_system.GetOutputPort("motor_state"), servo.GetInputPort("motor_state"))
        speed_reference, monitor = servo.GetOutputPort("speed_reference"), None
        if config.encoder_stuck_samples > 0:  # a stopped encoder zeroes every drive's speed reference
            monitor = add("encoder_monitor", EncoderMonitor(config.encoder_stuck_samples, h))
            b.Connect(station_system.GetOutputPort("motor_state"), monitor.GetInputPort("motor_state"))
            b.Connect(speed_reference, monitor.GetInputPort("speed_reference"))
            speed_reference = monitor.GetOutputPort("speed_reference")
        b.Connect(speed_reference, station_system.GetInputPort("speed_reference"))
        b.Connect(feedforward_torque, station_system.GetInputPort("torque_feedforward"))
        return AdmittanceInnerLoop(law, ik, servo, monitor)
    ki = config.joint_ki if any(k > 0 for k in config.joint_ki) else None
    pd = add(
        "joint_position_loop",
        JointPdController(config.joint_kp, config.joint_kd, station.gear_ratios(), h, ki=ki)
        if ki is not None
        else SampledJointPdController(config.joint_kp, config.joint_kd, station.gear_ratios(), h),
    )
    b.Connect(ik.GetOutputPort("joint_desired_state"), pd.GetInputPort("desired_state"))
    b.Connect(station_system.GetOutputPort("joint_state"), pd.GetInputPort("joint_state"))
    b.Connect(feedforward_torque, pd.GetInputPort("feedforward_torque"))
    b.Connect(pd.get_output_port(), station_system.GetInputPort("motor_torque_command"))
    return AdmittanceInnerLoop(law, ik, pd)
