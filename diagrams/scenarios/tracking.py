"""Friction-dominated tracking on the PUMA: PD, PID and BSC + PD (BSC 2000 §3, Morel & Dubowsky 1996 §4).

The same tasks and controllers run on any electric arm (``station.arm`` a built-in name or a profile's path,
e.g. ``ur10``: give its pose and encoder resolution, as ``basesense track --arm`` does from the profile); the
papers' figures are compared on the PUMA only.

A PUMA 560 on the ``six_axis`` base sensor with the foundation's joint friction
(``plants/config/puma560_friction.yaml``: joint 1 breaks away at 5.2/5.8 N·m) follows
tiny, slow references under one of three controllers, every one sampled at
``control_period`` (300 Hz as in the papers) on quantized encoders:

- ``pd``: τ = Kp e + Kd ė + g(q0), the conventional baseline;
- ``pid``: the same plus Ki ∫e;
- ``bsc``: the PD output τ_d (plus g(q0)) is the reference of the integral torque loop
  τ_cmd = τ_d + K_I ∫(τ_d - τ̂) (eq. 25), τ̂ the joint torque from the noisy base wrench by
  the simplified eq. 23, τ̂ = τ_static + A(q0)(w_b - w_static);
- ``open`` (torque task only): τ_cmd = τ_d, no feedback.

g(q0) is the gravity torque of the controller's arm model (with the declared payload) at
the start pose: every motion here is below 0.2°. Joints the task does not move are held by
the same controller without an integral (PD + g).

Tasks: ``triangle`` (joint 1, ±0.1°, 10 s period), ``circle`` (a 350 µm radius horizontal
circle of the TCP with joints 1-3, wrist locked; BSC 2000 Fig. 9: max error < 30 µm. Flagged: at
this circle's pose one encoder count moves the TCP 27.9, 22.2 and 50.6 µm on joints 1-3, with
joint 1's count the paper's 0.00583° and joints 2-3 the PUMA 560's Trident scales; the paper's
arm is a Puma 550 at a pose it does not give. Our floor, 57-85 µm, is 1.1-1.7 joint-3 counts; the
paper's < 30 µm is 0.6 of one here, so its encoders or its pose must have been finer), ``payload``
(the triangle on joint 2 with a payload at the tool), ``torque`` (the papers' torque-tracking test: a ±3 N·m triangle of
desired torque on joint 1 against > 5 N·m friction, starting at its peak so that the
free link's velocity reverses every half period). With ``reference: hold`` the arm
instead stays at q0 after an initial velocity ``kick`` of the task's joints: the stability
runs that confirm the computed gain limits (``RunTracking`` raises DivergenceError when the
motion grows).

Gains by the papers' rules (``TrackingGains``): PD for a ``bandwidth_hz`` natural frequency
and ``damping_ratio`` from the model's mass matrix diagonal (rotor inertia included); the
PID integral gain at 80 % of the smallest unstable value and the BSC integral gain at 75 %
of the value at which the loop oscillates, both found on the sampled linearization of the
loop at rest (``IntegralGainLimit``; friction, quantization and noise off, since the limits
are those of the linear loop). ``pid_ki_factor`` or ``bsc_ki`` left None means "by the
rule"; PID gains are given as a factor of each joint's continuous Routh limit Kp·Kd/J. The gains are
Context parameters of the controllers: a run that differs from a built one only in its gains reuses it.

Examples:
    >>> from basesense.diagrams.scenarios.tracking import RunTracking, ElectricTracking
    >>> run = RunTracking(ElectricTracking(controller="bsc", bsc_ki=200.0, duration=2.0))  # doctest: +SKIP
    >>> run.metrics["joints"]["1"]["rms_error_deg"] < 0.0058  # doctest: +SKIP
    True
"""

import copy
import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import ClassVar

import numpy as np
from pydrake.systems.primitives import Adder, ConstantVectorSource, LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from basesense.diagrams.analysis.divergence import DivergenceError
from basesense.diagrams.analysis.linearize import LinearizeSampled
from basesense.diagrams.analysis.stability import BisectStabilityLimit
from basesense.diagrams.scenarios import tracking_loop as loop
from basesense.diagrams.scenarios.tracking_plots import PlotCircle, PlotJointTracking, PlotTorqueTracking
from basesense.diagrams.scenarios.tracking_tasks import Task, TaskNames
from basesense.plants.arm_profile import IsHydraulic
from basesense.plants.drive import SaturationFlags
from basesense.plants.station import StationConfig
from basesense.plants.validation import ConfigError, check_choice, check_duration, check_scalar
from basesense.systems.arm_model import ArmModel
from basesense.systems.bsc_torque_loop import BSCTorqueLoop
from basesense.systems.joint_pd_controller import JointPdController
from basesense.systems.quantized_encoder import PUMA_ENCODER_RESOLUTION, QuantizedEncoder

TASKS = TaskNames("electric")
CONTROLLERS = ("pd", "pid", "bsc", "open")
#: The papers' rules: PID integral gain at 80 % of the smallest unstable value, BSC's at 75 %.
PID_RULE, BSC_RULE = 0.8, 0.75
#: Units of the exported signals (per element), for the analysis engine.
PORT_UNITS = loop.PORT_UNITS


def _station() -> StationConfig:
    # A bent-arm pose away from singularities: upper arm 30° up, elbow bent, wrist bent.
    return StationConfig(arm="puma560", mount="six_axis", q0=[0.0, -0.5, 0.9, 0.0, 0.5, 0.0])


@dataclass
class ElectricFamily:
    """The electric family's settings of a tracking task (``diagrams/scenarios/tracking_scenario.py`` holds
    them as its ``family``; ``ElectricTracking`` is a run's whole config).

    Attributes:
        duration: Simulated time [s] (at most ``MAX_SIMULATED_TIME``, 3600 s).
        amplitude_deg: Triangle amplitude [deg].
        circle_radius: Circle radius [m].
        payload_mass: Payload of the payload task at the tool [kg] (declared to the controller).
        payload_joint: Joint the payload task moves (2 or 3).
        torque_amplitude: Desired torque amplitude of the torque task [N·m].
        torque_period: Its period [s].
        bandwidth_hz: PD natural frequency [Hz].
        damping_ratio: PD damping ratio.
        pid_ki_factor: PID Ki as a fraction of each moved joint's Routh limit Kp·Kd/J; None: the rule
            (80 % of each joint's own limit).
        bsc_ki: BSC integral gain K_I [1/s] on the moved joints; None: the rule (75 % of each joint's
            own limit).
        bsc_pose_correction: τ̂ by eq. 23 with the model's correction of the proximal links' gravity
            change (``BaseSensorJointTorqueEstimator`` pose_correction); False: eq. 23 as published.
        encoder_resolution: Per joint [rad/count]; 0 = unquantized (the PUMA's by default).
        velocity_cutoff_hz: Encoder velocity low-pass [Hz]. 10 Hz: at 7 counts/s the difference
            velocity is a train of one-count spikes (Δ/h = 1.7 deg/s at 300 Hz); through the
            filter one count moves the D term by ~0.4 N·m, well below the friction.
        model_mass_error, model_com_error, model_seed: Errors of the controller's arm model.
    """

    KIND: ClassVar[str] = "electric"

    duration: float = 20.0
    amplitude_deg: float = 0.1
    circle_radius: float = 350e-6
    payload_mass: float = 4.0
    payload_joint: int = 2
    torque_amplitude: float = 3.0
    torque_period: float = 2.0
    bandwidth_hz: float = 5.0
    damping_ratio: float = 0.5
    pid_ki_factor: float | None = None
    bsc_ki: float | None = None
    bsc_pose_correction: bool = False
    encoder_resolution: list[float] = field(default_factory=lambda: list(PUMA_ENCODER_RESOLUTION))
    velocity_cutoff_hz: float = 10.0
    model_mass_error: float = 0.0
    model_com_error: float = 0.0
    model_seed: int = 0


@dataclass
class ElectricTracking(ElectricFamily, loop.LoopConfig):
    """A tracking task on an electric arm under one controller: the loop's fields (``tracking_loop.LoopConfig``)
    and the electric family's (``ElectricFamily``).

    Attributes:
        station: The physical world (PUMA on six_axis by default; friction from the foundation).
        task: triangle, circle, payload or torque (module docstring).
        reference: ``task`` (the task's reference) or ``hold`` (q_d = q0: stability runs).
        controller: pd, pid, bsc, or open (torque task only).
        control_period: Controller and encoder period [s] (1/300 as in the papers; 4e-4 works too).
        plant_substeps: Plant steps per control period (plant time_step = control_period / this).
        period_s: Triangle and circle period [s].
        bsc_feedforward: The τ_d feedforward of eq. (25).
        sensor_noise: Base sensor noise std [N·m (3), N (3)].
        noise_seed: Seeds the base sensor noise.
        kick: Initial velocity of the moved joints [rad/s].
        divergence_limit: |q - q_d| [rad] above which the run is reported diverged.
        (the others): ``ElectricFamily``'s.
    """

    station: StationConfig = field(default_factory=_station)

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        loop.ValidateLoop(self, TASKS, CONTROLLERS)
        if self.controller == "open" and self.task != "torque":
            raise ConfigError("controller: 'open' (no feedback) is for the torque task only")
        for name in (
            "duration",
            "amplitude_deg",
            "period_s",
            "circle_radius",
            "torque_period",
            "bandwidth_hz",
            "damping_ratio",
            "velocity_cutoff_hz",
        ):
            check_scalar(name, getattr(self, name), positive=True)
        check_duration("duration", self.duration)
        for name in ("payload_mass", "torque_amplitude", "model_mass_error", "model_com_error"):
            check_scalar(name, getattr(self, name), nonnegative=True)
        for name in ("pid_ki_factor", "bsc_ki"):
            if getattr(self, name) is not None:
                check_scalar(name, getattr(self, name), nonnegative=True)
        check_choice("payload_joint", self.payload_joint, (2, 3))
        if IsHydraulic(self.station.arm):
            raise ConfigError(
                f"station.arm: {self.station.arm!r} has hydraulic drives; its tracking is "
                "diagrams/scenarios/titan2_tracking.py (basesense track --arm titan2)"
            )

    def moved_joints(self) -> list[int]:
        """Indices (0-based) of the joints the task moves (``tracking_tasks``; the payload's ``payload_joint``)."""
        if self.task == "payload":
            return [self.payload_joint - 1]
        return [j - 1 for j in Task("electric", self.task).joints]

    def plant_config(self) -> StationConfig:
        """The station config with the plant step and (payload task) the payload."""
        return loop.LoopPlantConfig(self, self.payload_mass if self.task == "payload" else 0.0)


def ControllerModel(scenario: ElectricTracking) -> ArmModel:
    """The controller's arm model (its own errors; the payload declared in the payload task)."""
    payload = scenario.payload_mass if scenario.task == "payload" else 0.0
    return ArmModel(
        scenario.station.arm,
        scenario.model_mass_error,
        scenario.model_com_error,
        scenario.model_seed,
        tool_mass=payload,
    )


def PdGains(scenario: ElectricTracking) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Kp [N·m/rad], Kd [N·m·s/rad], J [kg·m²]) per joint: ω_n = 2π·bandwidth_hz, ζ = damping_ratio.

    J is the diagonal of the model's mass matrix at q0, reflected rotor inertia included.
    """
    model = ControllerModel(scenario)
    model.set_q(scenario.station.q0)
    J = np.diag(model.plant.CalcMassMatrix(model.context)).copy()
    w = 2 * np.pi * scenario.bandwidth_hz
    return J * w**2, 2 * scenario.damping_ratio * w * J, J


def _reference(scenario: ElectricTracking) -> PiecewisePolynomial:
    """Desired joint angles q_d(t) [rad] (6), with their derivative."""
    q0 = scenario.station.q0
    T, dur = scenario.period_s, scenario.duration
    if scenario.reference == "hold" or scenario.task == "torque":
        return loop.HoldReference(q0, dur)
    if scenario.task in ("triangle", "payload"):
        amplitude = np.radians(scenario.amplitude_deg)
        return loop.TriangleReference(q0, joint=scenario.moved_joints()[0], amplitude=amplitude, period=T, duration=dur)
    if scenario.task == "circle":
        t = np.linspace(0.0, dur, max(int(dur / T * 200), 2) + 1)
        return PiecewisePolynomial.CubicShapePreserving(t, CircleJointPath(scenario, t), True)
    raise ConfigError(f"task: '{scenario.task}' has no position reference")


def CircleTcpPath(scenario: ElectricTracking, t: np.ndarray) -> np.ndarray:
    """Desired TCP positions in B [m] (N x 3): a horizontal circle through the start point."""
    model = ControllerModel(scenario)
    model.set_q(scenario.station.q0)
    p0 = model.p_BoEo()
    th = 2 * np.pi * np.asarray(t) / scenario.period_s
    r = scenario.circle_radius
    return p0 + r * np.stack([np.cos(th) - 1, np.sin(th), np.zeros_like(th)], axis=1)


def CircleJointPath(scenario: ElectricTracking, t: np.ndarray) -> np.ndarray:
    """Joint angles (6 x N) [rad] putting the TCP on the circle with joints 1-3 (wrist at q0), by Newton."""
    return loop.SolveJointPath(ControllerModel(scenario), scenario.station.q0, CircleTcpPath(scenario, t), [0, 1, 2])


@dataclass
class TrackingHandles:
    """What ``MakeTrackingDiagram`` built (systems by role) and the constants it used."""

    station: object
    encoder: object
    controller: object
    bsc_loop: object | None
    gravity: np.ndarray
    kp: np.ndarray
    kd: np.ndarray
    ki: np.ndarray
    static_wrench: np.ndarray | None
    rest_state: list
    logs: dict


def _integral_gains(scenario: ElectricTracking, kp, kd, J) -> np.ndarray:
    ki = np.zeros(6)
    moved = scenario.moved_joints()
    if scenario.controller == "pid":
        ki[moved] = (PidFactor(scenario) * kp * kd / J)[moved]
    elif scenario.controller == "bsc":
        ki[moved] = BscGain(scenario)[moved]
    return ki


def MakeTrackingDiagram(scenario: ElectricTracking, ki: np.ndarray | None = None):
    """Builds station, encoders, base sensor chain and controller; returns (diagram, handles).

    ``ki`` overrides the integral gains per joint (PID [N·m/(rad·s)], BSC [1/s]).
    """
    b, station, sd = loop.StartLoopDiagram(scenario)
    h = scenario.control_period
    G = station.gear_ratios()
    effort = station.effort_limits()
    model = ControllerModel(scenario)
    q0 = np.asarray(scenario.station.q0, float)
    gravity = model.inverse_dynamics(q0)[1]
    kp, kd, J = PdGains(scenario)
    if scenario.task == "torque":
        kp[0] = kd[0] = 0.0  # joint 1 follows the desired torque alone
    if ki is None:
        ki = _integral_gains(scenario, kp, kd, J)
    ki = np.asarray(ki, float)
    encoder = b.AddNamedSystem("encoder", QuantizedEncoder(scenario.encoder_resolution, h, scenario.velocity_cutoff_hz))
    b.Connect(sd.GetOutputPort("joint_state"), encoder.get_input_port())
    src = b.AddNamedSystem("reference", TrajectorySource(_reference(scenario), output_derivative_order=1))
    ff = b.AddNamedSystem("gravity_feedforward", ConstantVectorSource(gravity))
    feedforward = ff.get_output_port()
    if scenario.task == "torque" and scenario.reference == "task":
        # From +A at t = 0: the link's velocity then swings about zero (reversing every half period)
        # instead of drifting one way.
        t = np.arange(0.0, scenario.duration + scenario.torque_period / 2, scenario.torque_period / 2)
        levels = scenario.torque_amplitude * np.array([1, -1] * (t.size // 2 + 1))[: t.size]
        tau = np.zeros((6, t.size))
        tau[0] = levels
        tau_src = b.AddNamedSystem("desired_torque", TrajectorySource(PiecewisePolynomial.FirstOrderHold(t, tau)))
        total = b.AddNamedSystem("feedforward_sum", Adder(2, 6))
        b.Connect(ff.get_output_port(), total.get_input_port(0))
        b.Connect(tau_src.get_output_port(), total.get_input_port(1))
        feedforward = total.get_output_port()
    bsc_loop, static_wrench, rest_state = None, None, None
    if scenario.controller in ("pd", "pid"):
        ctrl = b.AddNamedSystem(
            "joint_controller",
            JointPdController(kp, kd, G, h, ki=ki if scenario.controller == "pid" else None, integral_limit=effort),
        )
        command = ctrl.get_output_port()
    else:
        ctrl = b.AddNamedSystem("outer_pd", JointPdController(kp, kd, np.ones(6), 0.0))
        passes = np.ones(6)  # the joints the task does not move: τ_d passes (PD + g)
        passes[scenario.moved_joints()] = float(scenario.bsc_feedforward or scenario.controller == "open")
        bsc_loop = b.AddNamedSystem(
            "bsc_torque_loop",
            BSCTorqueLoop(ki if scenario.controller == "bsc" else np.zeros(6), G, h, passes, torque_limit=effort),
        )
        rest_state, static_wrench = loop.SettledRest(scenario, gravity)
        estimator, static_wrench = loop.AddBscEstimate(
            b,
            sd,
            station,
            model=model,
            scenario=scenario,
            encoder=encoder,
            static_wrench=static_wrench,
            static_torques=gravity,
            pose_correction=scenario.bsc_pose_correction,
        )
        b.Connect(ctrl.get_output_port(), bsc_loop.GetInputPort("desired_torque"))
        b.Connect(estimator.get_output_port(), bsc_loop.GetInputPort("estimated_torque"))
        command = bsc_loop.GetOutputPort("motor_torque_command")
    b.Connect(encoder.get_output_port(), ctrl.GetInputPort("joint_state"))
    b.Connect(src.get_output_port(), ctrl.GetInputPort("desired_state"))
    b.Connect(feedforward, ctrl.GetInputPort("feedforward_torque"))
    b.Connect(command, sd.GetInputPort("motor_torque_command"))
    logs = loop.AddLoopLogs(
        b,
        sd,
        encoder=encoder,
        reference=src,
        period=h,
        station_ports=("joint_state", "true_joint_torque", "measured_motor_torque"),
    )
    logs["saturated"] = LogVectorOutput(sd.GetOutputPort("saturation_excess"), b, h)  # flags: _saturation
    logs["feedforward"] = LogVectorOutput(feedforward, b, h)
    if bsc_loop is not None:
        logs["bsc_saturated"] = LogVectorOutput(bsc_loop.GetOutputPort("saturated"), b, h)
        logs["estimated_torque"] = LogVectorOutput(estimator.get_output_port(), b, h)
        logs["desired_torque"] = LogVectorOutput(ctrl.get_output_port(), b, h)
    diagram = b.Build()
    diagram.set_name(f"tracking_{scenario.task}_{scenario.controller}")
    if rest_state is None:
        rest_state, _ = loop.SettledRest(scenario, gravity)
    return diagram, TrackingHandles(
        station, encoder, ctrl, bsc_loop, gravity, kp, kd, ki, static_wrench, rest_state, logs
    )


def _initialize(diagram, handles: TrackingHandles, scenario: ElectricTracking, context) -> None:
    """The settled rest (``SettledRest``; moved joints with ``kick``), encoders at rest, commands = g(q0)."""
    loop.StartAtRest(context, handles, scenario)
    G = handles.station.gear_ratios()
    if handles.bsc_loop is not None:
        loop_ctx = handles.bsc_loop.GetMyMutableContextFromRoot(context)
        if not scenario.bsc_feedforward:  # the moved joints' integrals start on the held torque (bumpless)
            z = np.zeros(6)
            z[scenario.moved_joints()] = handles.gravity[scenario.moved_joints()]
            loop_ctx.SetDiscreteState(handles.bsc_loop.integral_state_index(), z)
        loop_ctx.SetDiscreteState(handles.bsc_loop.command_state_index(), handles.gravity / G)
    else:
        handles.controller.GetMyMutableContextFromRoot(context).SetDiscreteState(0, handles.gravity / G)


def TrackingOperatingPoint(scenario: ElectricTracking, ki: np.ndarray | None = None):
    """(diagram, context) of the loop at rest at q0 for linearization: friction, quantization and noise off."""
    s = loop.QuietLoop(scenario)
    diagram, handles = MakeTrackingDiagram(s, ki)
    context = diagram.CreateDefaultContext()
    _initialize(diagram, handles, s, context)
    return diagram, context


def LoopSpectralRadius(scenario: ElectricTracking, ki: np.ndarray) -> float:
    """max|z| of the sampled loop at rest with integral gains ``ki`` (central-difference Jacobian), built for these
    gains (``LoopAtRest`` builds once for many)."""
    return loop.SpectralRadius(*TrackingOperatingPoint(scenario, ki))


def SetIntegralGains(handles: TrackingHandles, context, ki) -> None:
    """Sets the loop's integral gains per joint (PID [N·m/(rad·s)], BSC [1/s]) in the root ``context``: the
    Context parameters of the PID controller or of the BSC torque loop."""
    if handles.bsc_loop is not None:
        handles.bsc_loop.SetKi(handles.bsc_loop.GetMyMutableContextFromRoot(context), ki)
    else:
        handles.controller.SetGains(handles.controller.GetMyMutableContextFromRoot(context), ki=ki)


class LoopAtRest:
    """The sampled loop at rest (``TrackingOperatingPoint``) of one controller, built once: its spectral radius at
    any integral gains, set as Context parameters in a fresh Context (no rebuild, no new settle).

    Examples:
        >>> loop_at_rest = LoopAtRest(ElectricTracking(), "bsc")  # doctest: +SKIP
        >>> loop_at_rest.radius([200.0, 0, 0, 0, 0, 0]) < 1.0  # doctest: +SKIP
        True
    """

    def __init__(self, scenario: ElectricTracking, controller: str):
        check_choice("controller", controller, ("pid", "bsc"))
        s = copy.deepcopy(scenario)
        s.controller = controller
        self.scenario = loop.QuietLoop(s)
        self.diagram, self.handles = MakeTrackingDiagram(self.scenario, np.zeros(6))

    def radius(self, ki) -> float:
        """max|z| with integral gains ``ki`` per joint (PID [N·m/(rad·s)], BSC [1/s])."""
        context = self.diagram.CreateDefaultContext()
        _initialize(self.diagram, self.handles, self.scenario, context)
        SetIntegralGains(self.handles, context, ki)
        return loop.SpectralRadius(self.diagram, context)


#: Computed limits, per (loop, controller): a bisection costs ~10-20 linearizations.
_LIMITS: dict = {}


def _loop_key(scenario: ElectricTracking) -> str:
    """What the linear loop at rest depends on (not the reference, noise, quantization or gains)."""
    s = loop.LoopAtRestFields(scenario, also=("controller", "pid_ki_factor", "torque_amplitude", "torque_period"))
    s["moved"] = scenario.moved_joints()
    return json.dumps(s, sort_keys=True)


def IntegralGainLimit(scenario: ElectricTracking, controller: str, rel_tol: float = 2e-3) -> np.ndarray:
    """Per joint (6), the integral gain at which the sampled loop at rest loses stability (0 where not moved).

    Each moved joint is bisected alone (the others without integral), as the papers tune each
    joint's controller. PID: as a factor of the joint's Routh limit Kp·Kd/J; BSC: K_I [1/s].
    Bisection on the spectral radius of ``LinearizeSampled`` (``diagrams/analysis/stability.py``) of one build of
    the loop (``LoopAtRest``: each gain a Context parameter); cached per loop.
    """
    check_choice("controller", controller, ("pid", "bsc"))
    if scenario.task == "torque":  # joint 1 has no position loop there: its gain is the triangle loop's
        scenario = _as_triangle(scenario)
    key = (_loop_key(scenario), controller, rel_tol)
    if key not in _LIMITS:
        s = copy.deepcopy(scenario)
        s.controller = controller
        kp, kd, J = PdGains(s)
        unit = kp * kd / J if controller == "pid" else np.ones(6)
        # Brackets: PID in units of the continuous Routh limit; BSC in 1/s (the bare loop's limit is
        # (1 + e^{bh/J})/(h α), α the link's share of the joint inertia).
        lo, hi = (0.05, 3.0) if controller == "pid" else (10.0, 8.0 / s.control_period)
        limits = np.zeros(6)
        at_rest = LoopAtRest(s, controller)
        for j in s.moved_joints():

            def radius(x, j=j):
                ki = np.zeros(6)
                ki[j] = x * unit[j]
                return at_rest.radius(ki)

            name = f"{'pid_ki_factor' if controller == 'pid' else 'bsc_ki'} (joint {j + 1})"
            limits[j] = BisectStabilityLimit(radius, lo, hi, rel_tol=rel_tol, name=name).value
        _LIMITS[key] = limits
    return _LIMITS[key].copy()


def LimitPole(scenario: ElectricTracking, controller: str, factor: float = 1.05) -> dict:
    """The least stable pole of joint 1's loop at ``factor`` times its integral-gain limit: {"magnitude",
    "frequency_hz"}. It says what sets the limit: at the sampling's Nyquist frequency (150 Hz at 300 Hz, a
    real pole at z < 0) a sampling limit; at a structural mode (the gears' two-mass mode with elastic joints,
    ``station.elastic_joints``) the structural oscillation the papers tuned K_I against."""
    limit = IntegralGainLimit(scenario, controller)
    kp, kd, J = PdGains(scenario)
    ki = np.zeros(6)
    ki[0] = factor * limit[0] * (kp[0] * kd[0] / J[0] if controller == "pid" else 1.0)
    s = copy.deepcopy(scenario)
    s.controller = controller
    diagram, context = TrackingOperatingPoint(s, ki)
    lin = LinearizeSampled(diagram, context, [], [], units=PORT_UNITS, jacobian="central_difference")
    w = np.linalg.eigvals(lin.A)
    top = w[np.argmax(np.abs(w))]
    return {"magnitude": float(abs(top)), "frequency_hz": float(abs(np.angle(top)) / (2 * np.pi * lin.time_step))}


def PidFactor(scenario: ElectricTracking) -> np.ndarray:
    """Per joint: pid_ki_factor, or the rule's 80 % of each joint's limit when it is None."""
    if scenario.pid_ki_factor is not None:
        return np.full(6, scenario.pid_ki_factor)
    return PID_RULE * IntegralGainLimit(scenario, "pid")


def BscGain(scenario: ElectricTracking) -> np.ndarray:
    """Per joint: bsc_ki [1/s], or the rule's 75 % of each joint's limit when it is None."""
    if scenario.bsc_ki is not None:
        return np.full(6, scenario.bsc_ki)
    return BSC_RULE * IntegralGainLimit(scenario, "bsc")


#: The scenario's gain fields: they set Context parameters of its controllers (Kp, Kd, Ki, K_I), so a run that
#: differs from a built one only in these reuses that build (``BuiltTracking``).
GAIN_FIELDS = ("bandwidth_hz", "damping_ratio", "pid_ki_factor", "bsc_ki")


def TrackingGains(scenario: ElectricTracking) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Kp [N·m/rad], Kd [N·m·s/rad], Ki (PID [N·m/(rad·s)], BSC [1/s])) per joint, by the scenario's rules; the
    torque task's joint 1 without position gains (it follows the desired torque alone)."""
    kp, kd, J = PdGains(scenario)
    if scenario.task == "torque":
        kp[0] = kd[0] = 0.0
    return kp, kd, _integral_gains(scenario, kp, kd, J)


def BuiltTracking(scenario: ElectricTracking) -> tuple:
    """(diagram, handles) of the scenario, built once per process for every scenario that differs from it only in
    ``GAIN_FIELDS`` (``tracking_loop.BuildCache``): a gain sweep's or search's points reuse it, each setting its gains
    in a fresh Context (``SetTrackingGains``)."""
    return _BUILT.get(scenario)


_BUILT = loop.BuildCache(GAIN_FIELDS, lambda scenario: MakeTrackingDiagram(scenario))


def SetTrackingGains(handles: TrackingHandles, context) -> None:
    """Sets ``handles``' Kp, Kd and Ki in the root ``context`` (the Context parameters of its controllers)."""
    ctrl = handles.controller
    ctrl_ctx = ctrl.GetMyMutableContextFromRoot(context)
    ctrl.SetGains(ctrl_ctx, kp=handles.kp, kd=handles.kd)
    if handles.bsc_loop is not None or "ki" in ctrl.Gains(ctrl_ctx):
        SetIntegralGains(handles, context, handles.ki)


def SimulateTracking(scenario: ElectricTracking, ki: np.ndarray | None = None) -> tuple[dict, TrackingHandles]:
    """Runs the scenario; returns (logs: name -> (times [s], data), handles).

    With ``ki`` None the run reuses the process's build of the scenario (``BuiltTracking``) with its own gains set
    in a fresh Context; ``ki`` (per joint: PID [N·m/(rad·s)], BSC [1/s]) builds the loop for those integral gains.

    Raises:
        DivergenceError: a state leaves its range, or |q - q_d| of a moved joint exceeds
            ``divergence_limit``, naming the signal and the time.
    """
    if ki is None:
        scenario.validate()
        diagram, built = BuiltTracking(scenario)
        kp, kd, gains_ki = TrackingGains(scenario)
        handles = replace(built, kp=kp, kd=kd, ki=gains_ki)
    else:
        diagram, handles = MakeTrackingDiagram(scenario, ki)

    def initialize(context):
        _initialize(diagram, handles, scenario, context)
        SetTrackingGains(handles, context)

    logs = loop.SimulateLoop(diagram, handles, scenario, initialize, scenario.duration, 1e6)
    if scenario.task == "torque" and scenario.reference == "task":
        run = np.max(np.abs(logs["joint_state"][1][0] - scenario.station.q0[0]))
        if run > 1.0:
            raise DivergenceError(
                f"torque task: joint 1 ran {run:.2f} rad from q0 (the desired torque moves the free "
                "link; shorten duration)"
            )
    else:
        loop.CheckLoopRun(scenario, logs)
    return logs, handles


#: Table 1 of BSC 2000 and Table I of Morel & Dubowsky 1996: the ±0.1° triangle on joint 1 [deg]
#: (``tracking_tasks.TRACKING_TASKS``).
PAPER_TRIANGLE = {
    c: {"rms_error_deg": f.rms, "max_error_deg": f.max} for c, f in Task("electric", "triangle").figures.items()
}


def _reversals(scenario: ElectricTracking) -> np.ndarray:
    """Times [s] where the reference velocity changes sign (triangle corners; circle: per joint below)."""
    T = scenario.period_s
    return np.arange(T / 4, scenario.duration, T / 2)


def RecoveryTime(t: np.ndarray, error: np.ndarray, t_reversal: float, t_next: float, band: float) -> float:
    """Seconds after ``t_reversal`` until |error| is back within ``band`` (0 if it never left it) [s].

    When it has not returned by ``t_next``, that whole interval is returned.
    """
    w = (t >= t_reversal) & (t < t_next)
    tw, ew = t[w], np.abs(error[w])
    out = np.nonzero(ew > band)[0]
    if out.size == 0:
        return 0.0
    back = np.nonzero(ew[out[0] :] <= band)[0]
    return float(tw[out[0] + back[0]] - t_reversal) if back.size else float(t_next - t_reversal)


def PidBreakawayTime(kp: float, ki: float, kd: float, speed: float, torque_change: float) -> float:
    """Seconds after a reversal until a PID breaks a stuck joint away [s], in closed form.

    The joint sticks where the reference reverses; the reference leaves it at ``speed`` v [rad/s], so the error
    grows as v t and the PID adds Kp v t + Ki v t²/2 + Kd v [N·m] to the torque that held the sliding joint. It
    breaks away when that sum reaches ``torque_change`` ΔF [N·m]: from the sliding (Coulomb) level one way to the
    breakaway level the other. The root of (Ki v / 2) t² + Kp v t + Kd v − ΔF = 0 (inertia, viscous friction and
    the presliding spring neglected: the joint does not move before it breaks away). BSC 2000 §3.3 reads this time
    off its PUMA's PID as ~2.5 s.

    Args:
        kp, ki, kd: The joint's PID gains [N·m/rad, N·m/(rad·s), N·m·s/rad].
        speed: The reference's speed after the reversal [rad/s] (> 0).
        torque_change: ΔF [N·m] (> 0).

    Examples:
        >>> from basesense.diagrams.scenarios.tracking import PidBreakawayTime
        >>> round(PidBreakawayTime(100.0, 0.0, 0.0, 0.01, 2.0), 6)  # P alone: ΔF / (Kp v)
        2.0
        >>> round(PidBreakawayTime(0.0, 400.0, 0.0, 0.01, 2.0), 6)  # I alone: √(2 ΔF / (Ki v))
        1.0
    """
    a, b, c = ki * speed / 2, kp * speed, kd * speed - torque_change
    if c >= 0:
        return 0.0
    if a == 0:
        return -c / b
    return float((-b + np.sqrt(b * b - 4 * a * c)) / (2 * a))


def BreakawayDelay(
    t: np.ndarray, q_deg: np.ndarray, t_reversal: float, t_next: float, direction: float, count_deg: float
) -> float:
    """Seconds after the reference reverses at ``t_reversal`` until the joint has moved one encoder count
    ``count_deg`` [deg] in the new ``direction`` (+1 or -1) from the farthest point it reached the old way: how long
    friction holds it at the reversal, the BSC papers' measure (BSC 2000 §3: PID "requires a long time (2.5 s) to
    compensate for the friction", BSC "rapidly (≈50 ms)"). The whole interval to ``t_next`` if it never moves.

    Examples:
        >>> import numpy as np
        >>> from basesense.diagrams.scenarios.tracking import BreakawayDelay
        >>> t = np.linspace(0.0, 1.0, 101)
        >>> q = np.where(t < 0.3, -0.01 * t, -0.003 + 0.1 * (t - 0.3))  # still going down until 0.3 s, then up
        >>> round(BreakawayDelay(t, q, 0.0, 1.0, +1.0, 0.0058), 2)  # 0.3 s, then 0.058 s for one count
        0.36
    """
    w = (t >= t_reversal) & (t < t_next)
    tw, qw = t[w], direction * np.asarray(q_deg, float)[w]
    moved = np.nonzero(qw - np.minimum.accumulate(qw) >= count_deg)[0]
    return float(tw[moved[0]] - t_reversal) if moved.size else float(t_next - t_reversal)


def _saturation(logs: dict) -> dict:
    out = {}
    for name in ("saturated", "bsc_saturated"):
        if name in logs:
            t, x = logs[name]
            x = SaturationFlags(x) if name == "saturated" else x
            out[name] = {**loop.FirstFlag(t, x), "joints": [int(i) + 1 for i in np.nonzero(np.any(x > 0.5, axis=1))[0]]}
    return out


def RunTracking(scenario: ElectricTracking) -> loop.TrackingRun:
    """Simulates and scores one controller on one task: its JSON-ready metrics (degrees, N·m, µm, s) and its logs.

    Per moved joint: RMS, max and integral-square error of the true angle (and of the encoder
    reading), recovery time after each reference velocity reversal (back within two encoder
    counts) and the breakaway delay after it (``BreakawayDelay``: until the joint has moved one count the new
    way, less the reference's own time to move one count). Circle: the TCP's Cartesian error (model kinematics of
    the true angles, in B). Torque task: error of the transmitted joint-1 torque against the desired one, peak
    motor torque.

    Raises:
        DivergenceError: the run diverged (named signal and time).
    """
    logs, handles = SimulateTracking(scenario)
    t, x = logs["joint_state"]
    h = scenario.control_period
    metrics = {
        "task": scenario.task,
        "controller": scenario.controller,
        "reference": scenario.reference,
        "control_period_s": h,
        "plant_time_step_s": h / scenario.plant_substeps,
        "duration_s": scenario.duration,
        "friction_scale": scenario.station.friction_scale,
        "kp": handles.kp.tolist(),
        "kd": handles.kd.tolist(),
        "ki": handles.ki.tolist(),
        "ki_units": "N·m/(rad·s) (pid), 1/s (bsc)",
        "saturation": _saturation(logs),
        "joints": {},
    }
    if scenario.task == "torque":
        t_tau, tau = logs["true_joint_torque"]
        _, desired = logs["desired_torque"] if "desired_torque" in logs else logs["feedforward"]
        e = tau[0] - desired[0]
        _, motor = logs["measured_motor_torque"]
        G = handles.station.plant.GetJointActuatorByName("joint_1_motor").default_gear_ratio()
        metrics["torque"] = {
            "rms_error_Nm": float(np.sqrt(np.mean(e**2))),
            "max_error_Nm": float(np.max(np.abs(e))),
            "gear_ratio": float(G),
            "peak_motor_torque_joint_side_Nm": float(np.max(np.abs(G * motor[0]))),
            "desired_amplitude_Nm": scenario.torque_amplitude,
            "recovery_band_Nm": 0.1 * scenario.torque_amplitude,
            "recovery_times_s": [
                RecoveryTime(t_tau, e, a, a + scenario.torque_period / 2, 0.1 * scenario.torque_amplitude)
                for a in np.arange(scenario.torque_period / 2, scenario.duration, scenario.torque_period / 2)
            ],
            "joint1_breakaway_Nm": [
                float(handles.station.friction.breakaway_pos[0]),
                float(handles.station.friction.breakaway_neg[0]),
            ],
        }
    else:
        _, ref = logs["reference"]
        for j in scenario.moved_joints():
            count = np.degrees(scenario.encoder_resolution[j])
            e, joint = loop.JointErrors(logs, j, count)
            band = 2 * count if count > 0 else 0.002
            rev = _reversals(scenario) if scenario.task != "circle" else _joint_reversals(t, ref[6 + j])
            edges = list(rev) + [scenario.duration]
            recovery = [RecoveryTime(t, e, a, b, band) for a, b in zip(edges[:-1], edges[1:], strict=True)]
            # The joint's breakaway delay less the reference's own (one count at the reference's speed, 73 ms on
            # the ±0.1° triangle): the time friction holds the joint behind its reference at each reversal.
            q_deg, q_ref_deg, v_ref = np.degrees(x[j]), np.degrees(ref[j]), ref[6 + j]
            breakaway = []
            for a, b in zip(edges[:-1], edges[1:], strict=True):
                direction = float(np.sign(v_ref[np.searchsorted(t, (a + b) / 2)]))
                delay = BreakawayDelay(t, q_deg, a, b, direction, band / 2)
                breakaway.append(delay - BreakawayDelay(t, q_ref_deg, a, b, direction, band / 2))
            metrics["joints"][str(j + 1)] = {
                **joint,
                "ise_deg2_s": float(np.sum(e**2) * h),
                "recovery_band_deg": float(band),
                "recovery_times_s": recovery,
                "breakaway_delay_s": breakaway,
            }
        if scenario.task == "circle":
            metrics["circle"] = _circle_metrics(scenario, t, x)
    return loop.TrackingRun(metrics, logs)


def _joint_reversals(t: np.ndarray, v_ref: np.ndarray) -> np.ndarray:
    s = np.sign(v_ref)
    k = np.nonzero((s[1:] != s[:-1]) & (s[1:] != 0))[0]
    return t[k + 1]


def _circle_metrics(scenario: ElectricTracking, t: np.ndarray, x: np.ndarray) -> dict:
    desired = CircleTcpPath(scenario, t)
    p, err = loop.TcpError(ArmModel(scenario.station.arm), x, desired)
    err = err * 1e6
    c = desired[0] - np.array([-scenario.circle_radius, 0.0, 0.0])  # centre
    return {
        "max_error_um": float(np.max(err)),
        "rms_error_um": float(np.sqrt(np.mean(err**2))),
        "radius_um": scenario.circle_radius * 1e6,
        "xy_actual_um": ((p[:, :2] - c[:2]) * 1e6).tolist(),
        "xy_desired_um": ((desired[:, :2] - c[:2]) * 1e6).tolist(),
    }


def ControllersFor(task: str) -> tuple[str, ...]:
    """The controllers compared on a task (``all``): PD, PID, BSC; the torque test: open loop and BSC."""
    return ("open", "bsc") if task == "torque" else ("pd", "pid", "bsc")


def RunControllers(scenario: ElectricTracking, controllers=None) -> dict:
    """{controller: RunTracking's TrackingRun} for the scenario under each controller (gain limits cached)."""
    return loop.RunEachController(scenario, controllers or ControllersFor(scenario.task), RunTracking)


def TrackingSummary(scenario: ElectricTracking, runs: dict) -> dict:
    """JSON-ready summary of ``RunControllers``: per controller metrics (no logs), the gain rule's
    limits, and the papers' Table 1 beside the triangle."""
    out = {"task": scenario.task, "controllers": {}, "rules": {"pid": PID_RULE, "bsc": BSC_RULE}}
    for name, m in runs.items():
        out["controllers"][name] = loop.WithoutSeries(m, "xy")
    limits = {}
    for c in ("pid", "bsc"):
        key = (_loop_key(scenario if scenario.task != "torque" else _as_triangle(scenario)), c, 2e-3)
        if key in _LIMITS:
            limits[c] = _LIMITS[key].tolist()
    out["integral_gain_limits"] = limits
    out["integral_gain_limit_units"] = {"pid": "factor of Kp·Kd/J per joint", "bsc": "1/s per joint"}
    if scenario.task == "triangle" and scenario.station.arm == _station().arm:  # the paper's arm (the PUMA) only
        out["paper_table_1"] = PAPER_TRIANGLE
    return out


def _as_triangle(scenario: ElectricTracking) -> ElectricTracking:
    s = copy.deepcopy(scenario)
    s.task = "triangle"
    return s


def _scalars(config: ElectricTracking, run: loop.TrackingRun) -> dict:
    """The sweep's metrics of one run: the first moved joint's RMS and max error [deg] (nan on the torque task),
    and whether a drive saturated."""
    m = run.metrics
    out = {"saturated_any": float(any(v["any"] for v in m["saturation"].values()))}
    if m["joints"]:
        first = m["joints"][str(config.moved_joints()[0] + 1)]
        out.update(rms_error=first["rms_error_deg"], max_error=first["max_error_deg"])
    else:
        out.update(rms_error=float("nan"), max_error=float("nan"))
    return out


def WriteTracking(scenario: ElectricTracking, runs: dict, summary: dict, out) -> None:
    """Writes the runs' plots into ``out``: per moved joint, the paper's Table 1 beside the PUMA's triangle; the
    circle's path; the torque task's torque."""
    out = Path(out)
    if scenario.task == "torque":
        PlotTorqueTracking(runs, out / "torque_tracking.png")
    else:
        for j in scenario.moved_joints():
            PlotJointTracking(runs, out / f"tracking_joint{j + 1}.png", joint=j + 1, paper=summary.get("paper_table_1"))
        if scenario.task == "circle":
            PlotCircle(runs, out / "circle_xy.png")


def TrackingLines(scenario: ElectricTracking, summary: dict) -> list[str]:
    """The lines ``basesense track`` prints of a summary (``TrackingSummary``): each controller's errors."""
    lines = [f"track {scenario.task} ({scenario.duration:g} s at {1 / scenario.control_period:g} Hz):"]
    for name, m in summary["controllers"].items():
        if m["joints"]:
            line = "; ".join(
                f"joint {j}: RMS {v['rms_error_deg']:.4f} deg, max {v['max_error_deg']:.4f} deg"
                for j, v in m["joints"].items()
            )
        else:
            line = f"torque error RMS {m['torque']['rms_error_Nm']:.3f} N·m, max {m['torque']['max_error_Nm']:.3f} N·m"
        if "circle" in m:
            line += f"; TCP max {m['circle']['max_error_um']:.1f} um"
        lines.append(f"  {name:5s} {line}")
    return lines


#: The electric family: PD, PID, BSC + PD and open loop on any electric arm (the papers' PUMA).
FAMILY = loop.TrackingFamily(
    settings=ElectricFamily,
    config=ElectricTracking,
    name="an electric arm",
    paper_arm="puma560",
    tasks=TASKS,
    controllers=CONTROLLERS,
    each=ControllersFor,
    run_each=RunControllers,
    summary=TrackingSummary,
    scalars=_scalars,
    write=WriteTracking,
    lines=TrackingLines,
    operating_point=TrackingOperatingPoint,
)
