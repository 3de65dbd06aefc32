"""An industrial joint servo: a position loop with integral action around a fast speed loop in the drive.

An industrial robot's joint servo is a cascade (Gattringer et al. 2021 §2: a B&R controller at 400 µs
connected to servo drives; DESIGN.md, Servo): the robot controller closes a position loop on the motor
encoders at its cycle T, with integral action, and sends a speed reference to the drive; the drive
closes a speed loop on the motor far faster than T (its current loop is taken as ideal). Per joint,
in joint units (θ = motor angle / G, the encoder of ``plants/elastic_joints.py``):

    position loop (controller, every T, one tick of delay):
        e = q_d − θ,   z[k+1] = z[k] + T e,   θ̇_ref[k+1] = q̇_d + K_p e + K_i z[k+1]
    speed loop (drive, implicit in the motor's plant step):
        G τ_m = clamp(K_v (θ̇_ref − θ̇) + τ_ff, ±τ_max)

The integral holds the motor angles exactly at rest, so the static stiffness the TCP shows is the
gearboxes' (the joint springs K) in series with the base: C_E = J K⁻¹ Jᵀ + C_base (the test
``tests/test_servo.py`` checks it by simulation), not the position gain's. For the TX90L with its [EST]
joint stiffnesses on the load cells that is 0.16 N/µm (6.3 µm/N) laterally at the insertion's pose, inside
the range Lange et al. report for the KUKA KR16 of the same payload class under its own servo: 0.003 mm/N
with a vertical tip, 0.030 mm/N with a horizontal one. The servo therefore needs
elastic joints (``StationConfig(actuation="servo", elastic_joints=ElasticJointConfig(enabled=True))``);
with rigid joints and integral action the arm would be infinitely stiff.

Figures (physical reasoning; no manufacturer publishes the TX90L's drive tuning):

- Speed loop: K_v = 2π f_v (B + M_ii(q0)), the gain a drive's autotuning sets from the axis' total
  inertia (rotor B = G² J_m plus the link's M_ii at the station's start pose q0), so f_v is the
  rigid-load speed-loop bandwidth. In a cascade each loop is 5-10x slower than the one inside it
  (current loops of servo drives run at 1-2 kHz, so their speed loops at 100-300 Hz); the default
  f_v = 50 Hz sits below that range because the link hangs on a 20-30 Hz gear spring (the TX90L's
  axes 1-3 with their [EST] stiffnesses): above that antiresonance the motor sees only its rotor, so
  the loop gain is (B + M_ii)/B times what f_v suggests (72x on axis 1 with the URDF's rotor inertias
  [EST]): the motor is held nearly rigidly and the link rings on its gear spring with the spring's own
  damping, as on a real robot. A real drive's current loop (1-2 kHz) would cap that loop gain; the model's
  speed loop has no such cap, and the implicit step keeps it stable at any gain.
- Position loop: f_p = f_v / 5 = 10 Hz, K_p = 2π f_p ≈ 63 1/s (machine tools and robots run
  "K_v factors" of 1-4 m/min/mm, i.e. 17-67 1/s); K_i = K_p² / 4 ≈ 990 1/s² puts the double pole of
  s² + K_p s + K_i (ideal speed loop) at K_p / 2, critically damped; the PI's zero at K_i / K_p still
  gives a step ~15 % of overshoot (the two-mass cascade test in ``tests/test_servo.py``: 18 % on axis 1).

Examples:
    >>> from basesense.plants.servo import IndustrialServoConfig, ServoPositionLoop
    >>> loop = ServoPositionLoop(IndustrialServoConfig(), period=4e-4)
    >>> loop.GetOutputPort("speed_reference").size()
    6
"""

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LinearSystem, Multiplexer

from basesense.plants.validation import ConfigError, check_scalar


@dataclass
class IndustrialServoConfig:
    """The servo's tuning (module docstring for the reasoning behind the defaults).

    Attributes:
        speed_bandwidth_hz: f_v, the drive's speed-loop bandwidth on the axis' total inertia at the station's
            start pose [Hz]: K_v = 2π f_v (B + M_ii(q0)).
        position_gain: K_p, the position loop's proportional gain [1/s] (speed reference per angle error).
        position_integral_gain: K_i [1/s²]; 0: no integral action (the static stiffness is then the
            position loop's, K_v K_p per joint, in series with the gears).
    """

    speed_bandwidth_hz: float = 50.0
    position_gain: float = 2 * np.pi * 10.0
    position_integral_gain: float = (2 * np.pi * 10.0) ** 2 / 4

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        check_scalar("servo.speed_bandwidth_hz", self.speed_bandwidth_hz, positive=True)
        check_scalar("servo.position_gain", self.position_gain, positive=True)
        check_scalar("servo.position_integral_gain", self.position_integral_gain, nonnegative=True)

    def speed_gains(self, total_inertia) -> np.ndarray:
        """K_v per joint [N·m·s/rad] from the axes' total inertia B + M_ii [kg·m²]."""
        J = np.asarray(total_inertia, dtype=float)
        if J.shape != (6,) or np.any(~(J > 0)):
            raise ConfigError("servo: the speed loop needs six axis inertias > 0 [kg·m²]")
        return 2 * np.pi * self.speed_bandwidth_hz * J


def ServoPositionLoop(config: IndustrialServoConfig, period: float, n: int = 6) -> Diagram:
    """The controller's position loop of the module docstring in Drake primitives (a discrete LinearSystem: no
    Python per tick; converts to AutoDiffXd).

    Input ports:
        desired_state: [q_d (rad); q̇_d (rad/s)] (2n), the joint references (e.g. the differential IK's).
        motor_state: [θ (rad); θ̇ (rad/s)] (2n), the motor encoders in joint units (the station's ``motor_state``).

    Output port:
        speed_reference: θ̇_ref [rad/s] (n), held from the last tick (one tick of delay, as a controller cycle);
            to the station's ``speed_reference``. The state is [z (rad·s, n); θ̇_ref (n)], zero by default.

    Examples:
        >>> import numpy as np
        >>> from basesense.plants.servo import IndustrialServoConfig, ServoPositionLoop
        >>> cfg = IndustrialServoConfig(position_gain=50.0, position_integral_gain=600.0)
        >>> loop = ServoPositionLoop(cfg, 4e-4)
        >>> ctx = loop.CreateDefaultContext()
        >>> _ = loop.GetInputPort("desired_state").FixValue(ctx, np.r_[np.full(6, 1e-3), np.zeros(6)])
        >>> _ = loop.GetInputPort("motor_state").FixValue(ctx, np.zeros(12))
        >>> x = loop.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector(0).CopyToVector()
        >>> bool(np.allclose(x[6:], (50.0 + 600.0 * 4e-4) * 1e-3))  # K_p e + K_i T e after one tick
        True
    """
    config.validate()
    if not period > 0:
        raise ValueError(f"ServoPositionLoop: period must be > 0 [s], got {period}")
    T, kp, ki = float(period), config.position_gain, config.position_integral_gain
    eye, zero = np.eye(n), np.zeros((n, n))
    # u = [q_d, q̇_d, θ, θ̇]; x = [z, θ̇_ref].
    A = np.block([[eye, zero], [ki * eye, zero]])
    B = np.block([[T * eye, zero, -T * eye, zero], [(kp + ki * T) * eye, eye, -(kp + ki * T) * eye, zero]])
    C = np.hstack([zero, eye])
    b = DiagramBuilder()
    inputs = b.AddNamedSystem("inputs", Multiplexer([2 * n, 2 * n]))
    law = b.AddNamedSystem("position_pi", LinearSystem(A, B, C, np.zeros((n, 4 * n)), T))
    b.Connect(inputs.get_output_port(), law.get_input_port())
    b.ExportInput(inputs.get_input_port(0), "desired_state")
    b.ExportInput(inputs.get_input_port(1), "motor_state")
    b.ExportOutput(law.get_output_port(), "speed_reference")
    diagram = b.Build()
    diagram.set_name("servo_position_loop")
    return diagram
