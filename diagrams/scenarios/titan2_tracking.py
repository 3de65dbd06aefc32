"""Slow, small motions of the hydraulic Titan II: PI control against BSC-based P control (BSC 2000 §4).

The Schilling Titan II (``arm="titan2"``, ungeared, seal friction with stiction from
``plants/config/titan2_friction.yaml``) stands on the six-axis base sensor; its joints are
the valve-controlled actuators of ``plants/hydraulic_actuator.py`` (``Titan2Hydraulics``).
Its resolvers reach the controller as quadrature counts of 0.0873° (the paper's figure), and
the controller runs at 300 Hz on the PUMA's hardware (the paper: "identical"). The paper's two laws and
a reference:

- ``pi``, the conventional controller: u S = Kp e + Ki ∫e;
- ``bsc``, BSC-based P control (Fig. 7 without its derivative): the outer P loop gives the
  desired torque change τ_d = Kp e, and the inner integral torque loop (eq. 26) the command
  u S = τ_d + K_I ∫(τ_d − Δτ̂), with Δτ̂ = A(q)(w_b − w_static) the joint torque's change from
  the rest, from the noisy base wrench by the simplified eq. 23;
- ``p``, plain P (the reference without an integral or the torque loop): u S = Kp e, the valve's null
  trimmed as on the held joints, at the rule's Kp (the P loop's, shared by both laws).

u ∈ [-1, 1] is the valve opening and S = D P_s the joint's rated torque: the PUMA hardware's
torque command scaled so that the rated torque opens the valve fully.

**The valve is a flow valve, no pressure loop closed around it** [EST]. The paper names no
pressure sensing on the Titan and says its control hardware was the PUMA's; the Titan's joints
have servo valves (``Titan2Hydraulics``: the orifice law, a 100 Hz spool, a servo valve's null
leakage). So the command sets a flow: a valve held open drives the joint (u S = Kp e alone is
already the classic hydraulic position servo, type 1, whose velocity gain the lightly damped oil
column bounds, K_v < 2 ζ ω_h: the "structural oscillation" of the paper's rule), and the pressure
behind a stuck joint rises until the seal breaks away (the leak drains little of it: the leakage
corner C·4β/V is near 1.5 rad/s). The torque loop integrates twice below that corner; the τ_d
feedforward of Fig. 7 (``bsc_feedforward``, kept) passes the P servo through the valve.

The joints the task does not move are held by the P servo with the valve's null trimmed to
the opening that replaces the leakage at the rest pose (u₀ = C P₀ / (K_q √(1 − |P₀|/P_s)), P₀ the
holding pressure): what a technician's null adjustment does. Every run starts from that rest: the
arm settled on its mount, the actuators at P₀, the spools at u₀, integrals at u₀ S (bumpless).

Tasks (joint 3 is index 2): ``triangle`` (Table 2: 1.5° triangle at 0.1 Hz, "17 counts"),
``small_triangle`` (Table 3: 0.5°), ``circle`` (Table 4: the TCP on a 15 mm radius circle in
the plane of joints 2 and 3 at 0.166 rpm, one turn in 361 s) and ``payload`` (Fig. 13: a 1°
sine at 0.1 Hz on joint 3 with 210 N at the tool: in the plant, its rest and its seals' friction, not in the
controller's model nor in its gains, tuned on the unloaded arm: ``TuningScenario``).

Gains by the paper's rule (``Titan2Gains``, ``GainLimits``): "tuned to 75 % of the level causing
structural oscillation", that level the lower of the sampled linear loop's limit (friction,
quantization and noise off) and the onset of oscillation in simulation of the arm as it is (more
than one encoder count of motion above 0.5 Hz on the task, away from its reversals: ``Oscillates``):
Kp at 75 % of the P loop's level; then, with that Kp, PI's Ki and BSC's K_I at 75 % of theirs. The
moved joints are raised together.

Units: rad, deg (metrics), N·m, mm (circle), s.

Examples:
    >>> from basesense.diagrams.scenarios.titan2_tracking import RunTitan2Tracking, HydraulicTracking
    >>> s = HydraulicTracking(task="small_triangle", controller="bsc")
    >>> s.validate()
    >>> s.moved_joints(), s.task_duration(), round(float(s.task_amplitude()), 5)  # joint 3, two periods, 0.5° [rad]
    ([2], 20.0, 0.00873)
    >>> s.kp, s.bsc_ki = 3617.52, 14.086  # the rule's gains (RECORDED_RULE_GAINS); None searches them (minutes)
    >>> run = RunTitan2Tracking(s)  # doctest: +SKIP
    >>> run.metrics["joints"]["3"]["rms_error_deg"] < 0.0873  # within one count  # doctest: +SKIP
    True
"""

import copy
import functools
import json
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import ClassVar

import numpy as np
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial
from scipy.signal import butter, sosfiltfilt

from basesense.diagrams.analysis.divergence import DivergenceError
from basesense.diagrams.analysis.json_output import StrictJson
from basesense.diagrams.analysis.registry import ScenarioSpec
from basesense.diagrams.analysis.stability import BisectStabilityLimit
from basesense.diagrams.scenarios import tracking_loop as loop
from basesense.diagrams.scenarios.tracking_plots import PlotJointTracking, PlotTitan2Circle
from basesense.diagrams.scenarios.tracking_tasks import Task, TaskNames
from basesense.plants.hydraulic_actuator import (
    TITAN2_REFERENCE_POSE,
    TITAN2_SEAL_PRESSURE_FRICTION,
    AddHydraulicActuators,
    HydraulicConfig,
    Titan2Hydraulics,
)
from basesense.plants.station import StationConfig
from basesense.plants.validation import (
    MAX_SIMULATED_TIME,
    ConfigError,
    check_choice,
    check_duration,
    check_scalar,
    field_prefix,
    show,
)
from basesense.systems.arm_model import ArmModel
from basesense.systems.base_sensor_joint_torques import AxisProjection
from basesense.systems.bsc_torque_loop import BSCTorqueLoop
from basesense.systems.joint_pd_controller import JointPdController
from basesense.systems.quantized_encoder import QuantizedEncoder

TASKS = TaskNames("hydraulic")
CONTROLLERS = ("pi", "bsc", "p")
#: The paper's controllers (Tables 2-4): what the tables and ``--controller all`` run.
PAPER_CONTROLLERS = ("pi", "bsc")
#: The paper's rule: gains at 75 % of the level causing structural oscillation.
GAIN_RULE = 0.75
#: The Titan II's resolvers as quadrature counts [rad/count]: "an effective resolution of 0.0873°" [PUB].
TITAN2_ENCODER_RESOLUTION = float(np.radians(0.0873))
#: Standard gravity [m/s²]: the 210 N payload as a mass.
GRAVITY = 9.81
#: Tables 2-4 of BSC 2000 [deg; circle mm]: RMS and maximum tracking errors (``tracking_tasks.TRACKING_TASKS``).
PAPER_TABLES = {
    t.name: {"table": t.table, "unit": t.unit, **{c: {"rms": f.rms, "max": f.max} for c, f in t.figures.items()}}
    for t in map(lambda name: Task("hydraulic", name), TASKS)
    if t.figures
}
#: What the paper says of each task where it gives no table (Fig. 13) and of the times to zero error (§4).
PAPER_REMARKS = {name: Task("hydraulic", name).remark for name in TASKS}


#: The rule's gains on joint 3 as ``basesense track --arm titan2 --task ...`` found them (2026-12-25: the actuators'
#: pressure step alternating with the plant's; the onset measure over the task's 20 s above 0.5 Hz away from its
#: reversals), for the short runs of the notebook and the demo report, whose budget the search (minutes per task)
#: does not fit:
#: Kp [N·m/rad], PI's Ki [N·m/(rad·s)], BSC's K_I [1/s].
RECORDED_RULE_GAINS = {
    "triangle": {"kp": 3617.52, "pi_ki": 51849.7, "bsc_ki": 17.0145},
    "small_triangle": {"kp": 3617.52, "pi_ki": 37507.8, "bsc_ki": 14.086},
}


def _station() -> StationConfig:
    return StationConfig(arm="titan2", mount="six_axis", q0=list(TITAN2_REFERENCE_POSE))


@dataclass
class HydraulicFamily:
    """The hydraulic family's settings of a tracking task (``diagrams/scenarios/tracking_scenario.py`` holds them
    as its ``family``; ``HydraulicTracking`` is a run's whole config).

    Attributes:
        hydraulics: The actuators (``Titan2Hydraulics()``: the servo valves' mechanisms, each [EST] reasoned
            there; ``Titan2Hydraulics(**TITAN2_FITTED_VALVE)``: the earlier, fitted valve).
        duration: Simulated time [s]; None: the task's own (two periods; the circle one turn); either at most
            ``MAX_SIMULATED_TIME`` (3600 s).
        amplitude_deg: Triangle or sine amplitude [deg]; None: the task's (1.5, 0.5, -, 1.0).
        circle_radius: [m] (15 mm).
        circle_rpm: Turns per minute of the circle (0.166).
        payload_force: Weight at the tool in the payload task [N] (210).
        kp: Kp [N·m/rad] on the moved joints; None: the rule.
        ki: PI's Ki [N·m/(rad·s)] on the moved joints; None: the rule.
        bsc_ki: BSC's K_I [1/s] on the moved joints; None: the rule.
        hold_kv: Velocity gain of the held joints' P servo [1/s] (Kp = hold_kv · S): 1, below the most lightly
            damped held joint's oil-column limit (the azimuth's: at 10 1/s the loop at rest is unstable).
        seal_pressure_friction: Seal friction's rise with the held load pressure, a fraction of each joint's
            holding torque |g(q0)| (with the payload) added to its static and Coulomb levels [-]
            (``TITAN2_SEAL_PRESSURE_FRICTION``); quasi-static: the small motions change the pressure little.
        encoder_resolution: Per joint [rad/count]; 0 = unquantized (the resolvers' 0.0873° counts by default).
    """

    KIND: ClassVar[str] = "hydraulic"

    hydraulics: HydraulicConfig = field(default_factory=Titan2Hydraulics)
    duration: float | None = None
    amplitude_deg: float | None = None
    circle_radius: float = 0.015
    circle_rpm: float = 0.166
    payload_force: float = 210.0
    kp: float | None = None
    ki: float | None = None
    bsc_ki: float | None = None
    hold_kv: float = 1.0
    seal_pressure_friction: float = TITAN2_SEAL_PRESSURE_FRICTION
    encoder_resolution: list[float] = field(default_factory=lambda: [TITAN2_ENCODER_RESOLUTION] * 6)


@dataclass
class HydraulicTracking(HydraulicFamily, loop.LoopConfig):
    """A tracking task on the Titan II under one controller: the loop's fields (``tracking_loop.LoopConfig``) and
    the hydraulic family's (``HydraulicFamily``).

    Attributes:
        station: The physical world (Titan II on six_axis at the reference pose; seal friction from the file).
        task: triangle, small_triangle, circle or payload (module docstring).
        reference: ``task`` or ``hold`` (q_d = q0; with ``kick``: stability runs).
        controller: pi, bsc, or p (plain P, the reference: module docstring).
        control_period: Controller and encoder period [s] (1/300: the PUMA hardware's).
        plant_substeps: Plant (and actuator) steps per control period.
        period_s: Triangle or sine period [s] (0.1 Hz).
        bsc_feedforward: The τ_d term of eq. 26 (the P servo through the valve; module docstring).
        sensor_noise: Base sensor noise std [N·m (3), N (3)].
        noise_seed: Seeds the base sensor noise.
        kick: Initial velocity of the moved joints [rad/s] (stability runs).
        divergence_limit: |q - q_d| of a moved joint [rad] above which the run is reported diverged.
        (the others): ``HydraulicFamily``'s.
    """

    station: StationConfig = field(default_factory=_station)

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        loop.ValidateLoop(self, TASKS, CONTROLLERS)
        if self.station.arm != "titan2":
            raise ConfigError("station.arm: these are the Titan II experiments; use titan2")
        with field_prefix("hydraulics."):
            self.hydraulics.validate()
        for name in ("duration", "amplitude_deg", "kp", "ki", "bsc_ki"):
            if getattr(self, name) is not None:
                check_scalar(
                    name, getattr(self, name), positive=name in ("duration", "amplitude_deg", "kp"), nonnegative=True
                )
        for name in ("period_s", "circle_radius", "circle_rpm", "hold_kv"):
            check_scalar(name, getattr(self, name), positive=True)
        check_scalar("seal_pressure_friction", self.seal_pressure_friction, nonnegative=True)
        if self.duration is not None:
            check_duration("duration", self.duration)
        elif self.task_duration() > MAX_SIMULATED_TIME:
            name = "circle_rpm" if self.task == "circle" else "period_s"
            raise ConfigError(
                f"{name}: {show(getattr(self, name))} makes the task's own run (one turn; two periods) "
                f"{self.task_duration():.4g} s, longer than {MAX_SIMULATED_TIME:g} s of simulated time"
            )
        check_scalar("payload_force", self.payload_force, nonnegative=True)

    def moved_joints(self) -> list[int]:
        """Indices (0-based) of the joints the task moves (``tracking_tasks``): joint 3, and joint 2 on the circle."""
        return [j - 1 for j in Task("hydraulic", self.task).joints]

    def task_duration(self) -> float:
        """``duration``, or the task's own [s]: two periods; the circle one turn (60 / rpm)."""
        if self.duration is not None:
            return float(self.duration)
        return 60.0 / self.circle_rpm if self.task == "circle" else 2.0 * self.period_s

    def task_amplitude(self) -> float:
        """``amplitude_deg`` or the task's [rad]."""
        a = (
            self.amplitude_deg
            if self.amplitude_deg is not None
            else {"triangle": 1.5, "small_triangle": 0.5, "payload": 1.0}.get(self.task, 0.0)
        )
        return float(np.radians(a))

    def payload_mass(self) -> float:
        """The tool mass [kg]: the payload task's weight over g, else 0."""
        return self.payload_force / GRAVITY if self.task == "payload" else 0.0

    def hydraulic_config(self) -> HydraulicConfig:
        """The actuators' parameters (``hydraulics``)."""
        return self.hydraulics

    def plant_config(self) -> StationConfig:
        """The station config with the plant step, (payload task) the payload at the tool, and the seals' friction
        raised by ``seal_pressure_friction`` of each joint's holding torque."""
        st = loop.LoopPlantConfig(self, self.payload_mass())
        g = np.abs(PlantModel(self).inverse_dynamics(np.asarray(self.station.q0, float))[1])
        added = np.zeros(6) if st.friction_added is None else np.asarray(st.friction_added, float)
        st.friction_added = (added + self.seal_pressure_friction * g).tolist()
        return st


def ControllerModel(scenario: HydraulicTracking) -> ArmModel:
    """The controller's arm model: the arm alone, the payload not declared (the paper's is a load the controller
    is not told about)."""
    return ArmModel("titan2")


def PlantModel(scenario: HydraulicTracking) -> ArmModel:
    """The arm as the plant has it (the payload at the tool in the payload task): for its rest, not for control."""
    return ArmModel("titan2", tool_mass=scenario.payload_mass())


def RestHolding(scenario: HydraulicTracking) -> dict:
    """The rest at q0 of the actuators: {"gravity": g(q0) [N·m], "pressure": P₀ = g / D [Pa],
    "null_opening": u₀ = C P₀ / K_q [-] (the orifice law: over √(1 − |P₀| / P_s), the leak fed against the load;
    plus the valve's deadband, with the sign of P₀), "rated_torque": S = D P_s [N·m]} per joint."""
    hyd = scenario.hydraulic_config()
    g = PlantModel(scenario).inverse_dynamics(np.asarray(scenario.station.q0, float))[1]
    D = np.asarray(hyd.displacement, float)
    P0 = g / D
    u0 = np.asarray(hyd.leakage) * P0 / np.asarray(hyd.valve_gain)
    if hyd.flow_law == "orifice":
        u0 = u0 / np.sqrt(1.0 - np.minimum(np.abs(P0) / hyd.supply_pressure, 1.0 - 1e-6))
    u0 = u0 + np.sign(u0) * hyd.deadband  # past the spool's overlap
    return {"gravity": g, "pressure": P0, "null_opening": u0, "rated_torque": hyd.torque_limit()}


def _reference(scenario: HydraulicTracking) -> PiecewisePolynomial:
    """Desired joint angles q_d(t) [rad] (6), with their derivative."""
    q0 = np.asarray(scenario.station.q0, float)
    dur, T, A = scenario.task_duration(), scenario.period_s, scenario.task_amplitude()
    if scenario.reference == "hold":
        return loop.HoldReference(q0, dur)
    if scenario.task in ("triangle", "small_triangle"):
        return loop.TriangleReference(q0, joint=2, amplitude=A, period=T, duration=dur)
    t = np.linspace(
        0.0, dur, max(int(dur / (T if scenario.task == "payload" else 60 / scenario.circle_rpm) * 200), 2) + 1
    )
    if scenario.task == "payload":
        Q = np.repeat(q0[:, None], t.size, axis=1)
        Q[2] += A * np.sin(2 * np.pi * t / T)
    else:
        Q = CircleJointPath(scenario, t)
    return PiecewisePolynomial.CubicShapePreserving(t, Q, True)


def CirclePlane(scenario: HydraulicTracking) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(p0, e1, e2): the TCP at q0 in B [m] and two unit vectors spanning the plane the circle lies in
    (perpendicular to the parallel axes of joints 2 and 3): e1 along the TCP's reach, e2 up within the plane."""
    model = ControllerModel(scenario)
    model.set_q(scenario.station.q0)
    axis = model.jacobian()[:3, 1]
    axis = axis / np.linalg.norm(axis)
    up = np.array([0.0, 0.0, 1.0])
    e2 = up - axis * (axis @ up)
    e2 /= np.linalg.norm(e2)
    return model.p_BoEo(), np.cross(e2, axis), e2


def CircleTcpPath(scenario: HydraulicTracking, t: np.ndarray) -> np.ndarray:
    """Desired TCP positions in B [m] (N x 3): the circle through the start point, counter-clockwise in (e1, e2)."""
    p0, e1, e2 = CirclePlane(scenario)
    th = 2 * np.pi * np.asarray(t) * scenario.circle_rpm / 60.0
    r = scenario.circle_radius
    return p0 + r * ((np.cos(th) - 1)[:, None] * e1 + np.sin(th)[:, None] * e2)


def CircleJointPath(scenario: HydraulicTracking, t: np.ndarray) -> np.ndarray:
    """Joint angles (6 x N) [rad] putting the TCP on the circle with joints 2 and 3 (the others at q0), by Newton."""
    _, e1, e2 = CirclePlane(scenario)
    return loop.SolveJointPath(
        ControllerModel(scenario), scenario.station.q0, CircleTcpPath(scenario, t), [1, 2], plane=np.stack([e1, e2])
    )


@dataclass
class Titan2Handles:
    """What ``MakeTitan2Diagram`` built and the constants it used."""

    station: object
    hydraulics: object
    encoder: object
    controller: object
    bsc_loop: object | None
    valve_null: object
    rest: dict
    kp: np.ndarray
    ki: np.ndarray
    static_wrench: np.ndarray
    rest_state: list
    logs: dict


def MakeTitan2Diagram(scenario: HydraulicTracking, gains: dict | None = None):
    """Builds station, hydraulics, encoders, base sensor chain and controller; returns (diagram, handles).

    ``gains`` overrides the rule: {"kp": per joint [N·m/rad], "ki": per joint (PI [N·m/(rad·s)], BSC [1/s])}.
    """
    b, station, sd = loop.StartLoopDiagram(scenario)
    h = scenario.control_period
    hyd = AddHydraulicActuators(b, sd, station, config=scenario.hydraulic_config())
    rest = RestHolding(scenario)
    S = rest["rated_torque"]
    moved = scenario.moved_joints()
    if gains is None:
        gains = Titan2Gains(scenario)
    kp, ki = np.asarray(gains["kp"], float), np.asarray(gains["ki"], float)
    bias = NullBias(rest, ki)
    encoder = b.AddNamedSystem("encoder", QuantizedEncoder(scenario.encoder_resolution, h, 10.0))
    # The resolvers sit at the joints: with the structure's elastic joints they read the actuator side θ.
    b.Connect(sd.GetOutputPort("motor_state"), encoder.get_input_port())
    src = b.AddNamedSystem("reference", TrajectorySource(_reference(scenario), output_derivative_order=1))
    null = b.AddNamedSystem("valve_null", ConstantVectorSource(bias))
    rest_state, static_wrench = SettledRest(scenario, rest["gravity"])
    bsc_loop = estimator = None
    if scenario.controller in ("pi", "p"):  # plain P: the PI law with no integral gain (``Titan2Gains``)
        ctrl = b.AddNamedSystem("joint_controller", JointPdController(kp, np.zeros(6), S, h, ki=ki, integral_limit=S))
        command = ctrl.get_output_port()
    else:
        ctrl = b.AddNamedSystem("outer_p", JointPdController(kp, np.zeros(6), np.ones(6), 0.0))
        passes = np.ones(6)
        passes[moved] = float(scenario.bsc_feedforward)
        bsc_loop = b.AddNamedSystem("bsc_torque_loop", BSCTorqueLoop(ki, S, h, passes, torque_limit=S))
        estimator, static_wrench = loop.AddBscEstimate(
            b,
            sd,
            station,
            model=ControllerModel(scenario),
            scenario=scenario,
            encoder=encoder,
            static_wrench=static_wrench,
            static_torques=np.zeros(6),
        )
        b.Connect(ctrl.get_output_port(), bsc_loop.GetInputPort("desired_torque"))
        b.Connect(estimator.get_output_port(), bsc_loop.GetInputPort("estimated_torque"))
        command = bsc_loop.GetOutputPort("motor_torque_command")
    b.Connect(encoder.get_output_port(), ctrl.GetInputPort("joint_state"))
    b.Connect(src.get_output_port(), ctrl.GetInputPort("desired_state"))
    b.Connect(null.get_output_port(), ctrl.GetInputPort("feedforward_torque"))
    b.Connect(command, hyd.GetInputPort("valve_command"))
    logs = loop.AddLoopLogs(
        b, sd, encoder=encoder, reference=src, period=h, station_ports=("joint_state", "true_joint_torque")
    )
    logs["valve_command"] = LogVectorOutput(command, b, h)
    logs["valve_saturated"] = LogVectorOutput(hyd.GetOutputPort("valve_saturated"), b, h)
    logs["load_pressure"] = LogVectorOutput(hyd.GetOutputPort("load_pressure"), b, h)
    if bsc_loop is not None:
        logs["estimated_torque"] = LogVectorOutput(estimator.get_output_port(), b, h)
        logs["desired_torque"] = LogVectorOutput(ctrl.get_output_port(), b, h)
    diagram = b.Build()
    diagram.set_name(f"titan2_{scenario.task}_{scenario.controller}")
    return diagram, Titan2Handles(
        station, hyd, encoder, ctrl, bsc_loop, null, rest, kp, ki, static_wrench, rest_state, logs
    )


def NullBias(rest: dict, ki) -> np.ndarray:
    """The trimmed valve null of the joints without integral, as a torque-scaled command [N·m] (the held joints; a
    joint with an integral starts it there instead): u₀ S where ``ki`` is 0, else 0."""
    return np.where(np.asarray(ki, float) > 0, 0.0, rest["null_opening"] * rest["rated_torque"])


def SetTitan2Gains(handles: Titan2Handles, context, gains: dict) -> None:
    """Sets {"kp", "ki"} per joint (units as ``MakeTitan2Diagram``) in the root ``context``: the controllers' Context
    parameters and the held joints' valve null that depends on which joints integrate."""
    kp, ki = np.asarray(gains["kp"], float), np.asarray(gains["ki"], float)
    handles.controller.SetGains(handles.controller.GetMyMutableContextFromRoot(context), kp=kp)
    if handles.bsc_loop is not None:
        handles.bsc_loop.SetKi(handles.bsc_loop.GetMyMutableContextFromRoot(context), ki)
    else:
        handles.controller.SetGains(handles.controller.GetMyMutableContextFromRoot(context), ki=ki)
    null_ctx = handles.valve_null.GetMyMutableContextFromRoot(context)
    handles.valve_null.get_mutable_source_value(null_ctx).SetFromVector(NullBias(handles.rest, ki))


_RESTS: dict = {}


def SettledRest(scenario: HydraulicTracking, gravity: np.ndarray) -> tuple[list, np.ndarray]:
    """The PUMA scenario's ``SettledRest`` (the station at rest at q0 held by ``gravity`` [N·m]: its discrete state
    groups and the base sensor's static reading [τ (N·m); f (N)]) on the Titan, whose gear ratios of 1 make the
    motor command the joint torque; cached per station and noise."""
    key = json.dumps(
        [asdict(scenario.plant_config()), scenario.sensor_noise, scenario.noise_seed, scenario.control_period],
        sort_keys=True,
    )
    if key not in _RESTS:
        _RESTS[key] = loop.SettledRest(scenario, gravity)
    state, w_static = _RESTS[key]
    return [x.copy() for x in state], w_static.copy()


def _initialize(diagram, handles: Titan2Handles, scenario: HydraulicTracking, context, ki=None) -> None:
    """The settled rest; actuators at the holding pressure; integrals at the null opening (bumpless) for the
    integral gains ``ki`` (None: those the diagram was built with)."""
    ki = handles.ki if ki is None else np.asarray(ki, float)
    loop.StartAtRest(context, handles, scenario)
    rest = handles.rest
    hctx = handles.hydraulics.GetMyMutableContextFromRoot(context)
    S, u0 = rest["rated_torque"], rest["null_opening"]
    hctx.SetDiscreteState(handles.hydraulics.state_index(), handles.hydraulics.rest_state(rest["gravity"], u0))
    # The joints with an integral start it at the null opening (the others have it as their valve_null bias).
    start = np.where(ki > 0, u0 * S, 0.0)
    if handles.bsc_loop is not None:
        loop_ctx = handles.bsc_loop.GetMyMutableContextFromRoot(context)
        loop_ctx.SetDiscreteState(handles.bsc_loop.integral_state_index(), start)
        loop_ctx.SetDiscreteState(handles.bsc_loop.command_state_index(), u0)
    else:
        ctx = handles.controller.GetMyMutableContextFromRoot(context)
        ctx.SetDiscreteState(0, u0)
        ctx.SetDiscreteState(1, start / np.where(ki > 0, ki, 1.0))


def Titan2OperatingPoint(scenario: HydraulicTracking, gains: dict):
    """(diagram, context) of the loop at rest at q0 for linearization: friction, quantization and noise off."""
    s = loop.QuietLoop(scenario)
    diagram, handles = MakeTitan2Diagram(s, gains)
    context = diagram.CreateDefaultContext()
    _initialize(diagram, handles, s, context)
    return diagram, context


#: The plant velocity offset of the central differences [rad/s, m/s]. The default 1e-5 moves the six-axis mount
#: enough that, through the base wrench and a high K_I, one period's command leaves the valve's ±1 (clamped): the
#: Jacobian then misses the loop and a K_I of 1e4 1/s, which oscillates in simulation, read stable.
SAP_VELOCITY_OFFSET = 1e-8


def LoopSpectralRadius(scenario: HydraulicTracking, gains: dict) -> float:
    """max|z| of the sampled loop at rest with ``gains`` (central-difference Jacobian), built for these gains
    (``Titan2Loop`` builds once for many)."""
    return loop.SpectralRadius(*Titan2OperatingPoint(scenario, gains), sap_velocity_offset=SAP_VELOCITY_OFFSET)


class Titan2Loop:
    """One controller's loop on one task, built once; each gain point set as Context parameters in a fresh Context
    (``SetTitan2Gains``): the gain searches' linearizations (``quiet``: the loop at rest, friction, quantization and
    noise off) or simulations, without a rebuild or a new settle per point.

    Examples:
        >>> s = HydraulicTracking(task="small_triangle", controller="pi")
        >>> at_rest = Titan2Loop(s, quiet=True)  # doctest: +SKIP
        >>> at_rest.radius({"kp": ..., "ki": ...})  # doctest: +SKIP
    """

    def __init__(self, scenario: HydraulicTracking, quiet: bool = False):
        self.scenario = loop.QuietLoop(scenario) if quiet else copy.deepcopy(scenario)
        kp, ki = _hold_gains(self.scenario)
        self.diagram, self.handles = MakeTitan2Diagram(self.scenario, {"kp": kp, "ki": ki})

    def _initialize(self, context, gains: dict) -> None:
        _initialize(self.diagram, self.handles, self.scenario, context, gains["ki"])
        SetTitan2Gains(self.handles, context, gains)

    def radius(self, gains: dict) -> float:
        """max|z| of the sampled loop with ``gains`` (central-difference Jacobian)."""
        context = self.diagram.CreateDefaultContext()
        self._initialize(context, gains)
        return loop.SpectralRadius(self.diagram, context, sap_velocity_offset=SAP_VELOCITY_OFFSET)

    def simulate(self, gains: dict) -> dict:
        """The run with ``gains`` (``SimulateTitan2``'s logs and checks). Raises DivergenceError."""
        logs = loop.SimulateLoop(
            self.diagram,
            self.handles,
            self.scenario,
            lambda c: self._initialize(c, gains),
            self.scenario.task_duration(),
            1e9,
        )
        loop.CheckLoopRun(self.scenario, logs)
        return logs


_LIMITS: dict = {}


def _loop_key(scenario: HydraulicTracking, what: str) -> str:
    s = loop.LoopAtRestFields(scenario, also=("circle_rpm", "kp", "ki"))
    s["task"] = "circle" if scenario.task == "circle" else "joint3"
    s["tool_mass"] = scenario.payload_mass()  # the payload task's loop carries the payload (M_33 10.9 -> 24.1 kg·m²)
    s["what"] = what
    if what == "kp":
        s.pop("controller")
    return json.dumps(s, sort_keys=True, default=str)


def _hold_gains(scenario: HydraulicTracking) -> tuple[np.ndarray, np.ndarray]:
    kp = scenario.hold_kv * RestHolding(scenario)["rated_torque"]
    return kp, np.zeros(6)


def LinearKpLimit(scenario: HydraulicTracking, rel_tol: float = 5e-3) -> np.ndarray:
    """The sampled linear P loop's Kp limit per moved joint [N·m/rad] (0 elsewhere), the moved joints raised together
    at one velocity gain Kp / S (the circle's joints 2 and 3 couple); cached per loop."""
    key_kp = _loop_key(scenario, "kp")
    if key_kp not in _LIMITS:
        S = RestHolding(scenario)["rated_torque"]
        moved = scenario.moved_joints()
        s = copy.deepcopy(scenario)
        s.controller = "pi"
        at_rest = Titan2Loop(s, quiet=True)

        @functools.cache  # the bracket's ends, found below, are not linearized again by the bisection
        def radius(kv):
            kp, ki = _hold_gains(scenario)
            kp[moved] = kv * S[moved]
            return at_rest.radius({"kp": kp, "ki": ki})

        limits = np.zeros(6)
        name = f"kp (joints {[j + 1 for j in moved]}, as Kp/S [1/s])"
        lo, hi = 5.0, 2000.0  # a hydraulic servo's velocity gains; a lightly damped oil column's limit lies lower:
        r = radius(lo)
        while lo > 0.01 and r >= 1.0:  # the bracket stepped down by 4x until its stable end is stable
            lo, hi = lo / 4.0, lo
            r = radius(lo)
        if r >= 1.0:  # unstable whatever the moved joints' gain: the held joints' servo is
            raise ConfigError(
                f"hold_kv: the loop at rest is unstable with the moved joints at {lo:.3g} 1/s (spectral radius "
                f"{r:.6g}): the held joints' P servo at {scenario.hold_kv:g} 1/s is past their own limit "
                "(a lightly damped oil column, or a plant step too long for it: plant_substeps); lower hold_kv"
            )
        limits[moved] = BisectStabilityLimit(radius, lo, hi, rel_tol=rel_tol, name=name).value * S[moved]
        _LIMITS[key_kp] = limits
    return _LIMITS[key_kp].copy()


def LinearGainLimits(scenario: HydraulicTracking, rel_tol: float = 5e-3) -> dict:
    """Where the sampled linear loop at rest (friction, quantization, noise off) loses stability, per moved joint
    (0 elsewhere): "kp" [N·m/rad] of the P loop (``LinearKpLimit``; the same for both controllers, BSC with K_I = 0
    being P control); "ki" with Kp at the rule's (``GainLimits``): PI's Ki [N·m/(rad·s)] at one Ki / Kp on every
    moved joint, or BSC's K_I [1/s], one for all. The other joints are held by their P servo. Cached per loop."""
    out = {"kp": LinearKpLimit(scenario, rel_tol)}
    kp_rule = GAIN_RULE * _kp_limit(scenario)
    key_ki = _loop_key(scenario, "ki") + json.dumps(kp_rule.tolist())
    if key_ki not in _LIMITS:
        moved = scenario.moved_joints()
        unit = kp_rule if scenario.controller == "pi" else np.ones(6)
        at_rest = Titan2Loop(scenario, quiet=True)

        def radius(x):
            kp, ki = _hold_gains(scenario)
            kp[moved] = kp_rule[moved]
            ki[moved] = x * unit[moved]
            return at_rest.radius({"kp": kp, "ki": ki})

        lo, hi = (1e-2, 1e3) if scenario.controller == "pi" else (1.0, 1e5)
        name = f"{'ki (as Ki/Kp [1/s])' if scenario.controller == 'pi' else 'bsc_ki [1/s]'} (joints {moved})"
        limits = np.zeros(6)
        limits[moved] = BisectStabilityLimit(radius, lo, hi, rel_tol=rel_tol, name=name).value * unit[moved]
        _LIMITS[key_ki] = limits
    out["ki"] = _LIMITS[key_ki].copy()
    return out


#: The simulated onset of oscillation (``GainLimits``): runs of ONSET_DURATION [s] on the task's reference (the
#: triangle tasks' own run, two periods), the error above ONSET_CUTOFF_HZ [Hz] (above the 0.1 Hz references'
#: fundamental, below the hunts the rule must see: PI's on the circle at 1.2 Hz, BSC's on the triangle at 1.1-2.2 Hz)
#: over the run's second half, less ONSET_REVERSAL_WINDOW [s] (before, after) about each of the reference's velocity
#: reversals: the loop's own response to a reversal, a transient, not a hunt (a first-order loop at K_v = 2.5 1/s
#: on the 1.5 deg triangle reads 0.14 counts beyond these windows and 1.2 without them; the zero-phase filter reaches
#: before the reversal too).
#: "Oscillating" past one encoder count of amplitude, a motion the encoder shows.
ONSET_DURATION, ONSET_CUTOFF_HZ, ONSET_REVERSAL_WINDOW = 20.0, 0.5, (0.5, 1.5)
#: Bisection of the onset: on log(gain), down to a bracket this wide (ratio) [-].
ONSET_REL_TOL = 0.05
_ONSETS: dict = {}


def OscillationAmplitude(
    t: np.ndarray,
    error: np.ndarray,
    reversals=(),
    cutoff_hz: float = ONSET_CUTOFF_HZ,
    reversal_window: tuple[float, float] = ONSET_REVERSAL_WINDOW,
) -> float:
    """Half the peak-to-peak of ``error`` through a zero-phase second-order Butterworth high-pass at ``cutoff_hz``
    [Hz] (``sosfiltfilt``: gain r⁴ / (1 + r⁴) at r = f / cutoff), over the record's second half less its last
    1 / cutoff (the filter's end transient) and less ``reversal_window`` (before, after) [s] about each time in
    ``reversals`` [s] (the reference's velocity reversals: the loop's response to them is not a hunt); ``error``
    sampled uniformly at times ``t`` [s], the result in its unit. 0 if nothing of the record is left."""
    sos = butter(2, cutoff_hz, "highpass", fs=1.0 / (t[1] - t[0]), output="sos")
    keep = (t >= t[-1] / 2) & (t <= t[-1] - 1.0 / cutoff_hz)
    for r in reversals:
        keep &= ~((t > r - reversal_window[0]) & (t < r + reversal_window[1]))
    if not np.any(keep):
        return 0.0
    z = sosfiltfilt(sos, error)[keep]
    return float(0.5 * (z.max() - z.min()))


def JointHuntCounts(scenario: HydraulicTracking, logs: dict, j: int) -> float:
    """Joint ``j``'s (0-based) hunt in a run's ``logs``: ``OscillationAmplitude`` of its true error about its
    reference's velocity reversals, in encoder counts (``encoder_resolution``; the resolvers' when unquantized)."""
    t, x = logs["joint_state"]
    _, ref = logs["reference"]
    count = scenario.encoder_resolution[j] or TITAN2_ENCODER_RESOLUTION
    return OscillationAmplitude(t, ref[j] - x[j], VelocityReversals(t, ref[6 + j])) / count


def OnsetLoop(scenario: HydraulicTracking) -> Titan2Loop:
    """The loop ``Oscillates`` simulates, built once: ONSET_DURATION of the task, no kick."""
    s = copy.deepcopy(scenario)
    s.duration, s.reference, s.kick = ONSET_DURATION, "task", 0.0
    return Titan2Loop(s)


def Oscillates(scenario: HydraulicTracking, gains: dict, onset_loop: Titan2Loop | None = None) -> tuple[bool, float]:
    """(oscillating, amplitude [counts]) over ONSET_DURATION of the task with ``gains``, friction, quantization and
    noise as the scenario has them: the largest ``JointHuntCounts`` of the moved joints; oscillating past one
    count. A diverging run oscillates (amplitude inf). ``onset_loop``: the scenario's ``OnsetLoop``, when a search
    has built it."""
    try:
        logs = (onset_loop or OnsetLoop(scenario)).simulate(gains)
    except DivergenceError:
        return True, float("inf")
    a = max(JointHuntCounts(scenario, logs, j) for j in scenario.moved_joints())
    return a > 1.0, float(a)


def _onset(oscillates, lo: float, hi: float, name: str) -> float:
    """The fraction f in [lo, hi] of a linear limit where ``oscillates(f)`` turns true, bisected on log(f) to
    ONSET_REL_TOL; ``hi`` when even ``hi`` is quiet. Raises ConfigError if ``lo`` already oscillates (names
    ``name``)."""
    if not oscillates(hi):
        return hi
    if oscillates(lo):
        raise ConfigError(
            f"{name}: the arm oscillates already at {lo:g} of the linear limit, the bottom of the "
            "search; its onset is lower (or what the search reads as oscillation is stick-slip: give "
            "the gains)"
        )
    while hi / lo > 1.0 + ONSET_REL_TOL:
        mid = float(np.sqrt(lo * hi))
        if oscillates(mid):
            hi = mid
        else:
            lo = mid
    return float(np.sqrt(lo * hi))


def _onset_key(scenario: HydraulicTracking, what: str) -> str:
    s = asdict(scenario)
    for k in ("reference", "duration", "kp", "ki", "bsc_ki", "kick", "divergence_limit"):
        s.pop(k)
    s["what"] = what
    if what == "kp":
        s.pop("controller")
    return json.dumps(s, sort_keys=True, default=str)


def _kp_limit(scenario: HydraulicTracking) -> np.ndarray:
    key = _onset_key(scenario, "kp")
    if key not in _ONSETS:
        linear = LinearKpLimit(scenario)
        moved = scenario.moved_joints()
        s = copy.deepcopy(scenario)
        s.controller = "pi"
        onset_loop = OnsetLoop(s)

        def oscillates(f):
            kp, ki = _hold_gains(scenario)
            kp[moved] = f * linear[moved]
            return Oscillates(s, {"kp": kp, "ki": ki}, onset_loop)[0]

        _ONSETS[key] = _onset(oscillates, 0.05, 1.0, f"kp (joints {[j + 1 for j in moved]})") * linear
    return _ONSETS[key].copy()


def GainLimits(scenario: HydraulicTracking) -> dict:
    """The levels "causing structural oscillation" the rule takes GAIN_RULE of, per moved joint (0 elsewhere):

    - "kp" [N·m/rad]: the P loop's (no integral), the same for both controllers;
    - "ki": with Kp at the rule, PI's Ki [N·m/(rad·s)] or BSC's K_I [1/s];
    - "kp_linear", "ki_linear": the sampled linear loop's limits (``LinearGainLimits``).

    Each is the lower of the linear limit and the simulated onset of oscillation (``Oscillates``: the arm with its
    friction, encoder and noise on the task, more than one count of motion above 0.5 Hz away from its reversals),
    searched as a fraction of the linear limit. The paper's experimenters raised the gain on the real arm until it
    oscillated; stiction and quantization make an arm hunt well below the linear limit of an integral gain (PI's
    onset on the 1.5 deg triangle is at 22 % of its linear limit here). The moved joints are raised together (the
    circle's joints 2 and 3 couple through the arm and, for BSC, through the base wrench); the others are held by
    their P servo. Cached per scenario.
    """
    if scenario.controller == "p":
        raise ConfigError("controller: plain P has no integral gain to limit; its Kp is the P loop's (LinearKpLimit)")
    kp = _kp_limit(scenario)
    kp_rule = GAIN_RULE * kp
    linear = LinearGainLimits(scenario)
    key = _onset_key(scenario, "ki") + json.dumps(kp_rule.tolist())
    if key not in _ONSETS:
        moved = scenario.moved_joints()
        onset_loop = OnsetLoop(scenario)

        def oscillates(f):
            g_kp, g_ki = _hold_gains(scenario)
            g_kp[moved], g_ki[moved] = kp_rule[moved], f * linear["ki"][moved]
            return Oscillates(scenario, {"kp": g_kp, "ki": g_ki}, onset_loop)[0]

        name = f"{'ki' if scenario.controller == 'pi' else 'bsc_ki'} (joints {[j + 1 for j in moved]})"
        _ONSETS[key] = _onset(oscillates, 1e-3, 1.0, name) * linear["ki"]
    return {"kp": kp, "ki": _ONSETS[key].copy(), "kp_linear": linear["kp"], "ki_linear": linear["ki"]}


def TuningScenario(scenario: HydraulicTracking) -> HydraulicTracking:
    """The scenario the rule's gains are found on: the scenario itself, or for the payload task the same task on the
    unloaded arm (the paper tuned its gains once and carried the 210 N with them, "robust to variations in the
    effective load"; retuning on the loaded arm would tell the controller about the payload)."""
    if scenario.task != "payload" or scenario.payload_force == 0.0:
        return scenario
    unloaded = copy.deepcopy(scenario)
    unloaded.payload_force = 0.0
    return unloaded


def Titan2Gains(scenario: HydraulicTracking) -> dict:
    """{"kp", "ki"} per joint: the scenario's given gains on the moved joints, or the rule's GAIN_RULE of
    ``GainLimits`` (on ``TuningScenario``); the held joints' P servo (``hold_kv``) elsewhere."""
    kp, ki = _hold_gains(scenario)
    moved = scenario.moved_joints()
    tuning = TuningScenario(scenario)
    if scenario.controller == "p":  # no integral: the rule's Kp (the P loop's, ``_kp_limit``) or the given one
        kp[moved] = scenario.kp if scenario.kp is not None else GAIN_RULE * _kp_limit(tuning)[moved]
        return {"kp": kp, "ki": ki}
    integral = scenario.ki if scenario.controller == "pi" else scenario.bsc_ki
    if scenario.kp is None or integral is None:
        limits = GainLimits(tuning) if scenario.kp is None else None
        if scenario.kp is None:
            kp[moved] = GAIN_RULE * limits["kp"][moved]
        else:
            kp[moved] = scenario.kp
        if integral is None:
            if limits is None:
                raise ConfigError(
                    "ki: with kp given, give the integral gain too (ki for pi, bsc_ki for bsc): "
                    "the rule's integral limit is found at the rule's Kp"
                )
            ki[moved] = GAIN_RULE * limits["ki"][moved]
        else:
            ki[moved] = integral
    else:
        kp[moved], ki[moved] = scenario.kp, integral
    return {"kp": kp, "ki": ki}


def SimulateTitan2(scenario: HydraulicTracking, gains: dict | None = None) -> tuple[dict, Titan2Handles]:
    """Runs the scenario; returns (logs: name -> (times [s], data), handles).

    Raises:
        DivergenceError: a state leaves its range, |q - q_d| of a moved joint exceeds ``divergence_limit``,
            or (``reference: hold``) the kicked motion grows.
    """
    scenario.validate()
    gains = Titan2Gains(scenario) if gains is None else gains
    built = BuiltTitan2(scenario)
    logs = built.simulate(gains)
    return logs, replace(built.handles, kp=np.asarray(gains["kp"], float), ki=np.asarray(gains["ki"], float))


#: The scenario's gain fields (Context parameters of its controllers): a run that differs from a built one only in
#: these reuses that build (``BuiltTitan2``).
GAIN_FIELDS = ("kp", "ki", "bsc_ki")
_BUILT = loop.BuildCache(GAIN_FIELDS, lambda scenario: Titan2Loop(scenario))


def BuiltTitan2(scenario: HydraulicTracking) -> Titan2Loop:
    """The scenario's loop, built once per process for every scenario that differs from it only in ``GAIN_FIELDS``
    (``tracking_loop.BuildCache``): a gain sweep's points reuse it, each with its gains in a fresh Context."""
    return _BUILT.get(scenario)


def ZeroErrorTimes(t: np.ndarray, error: np.ndarray, reversals: np.ndarray, end: float, band: float) -> list[float]:
    """Seconds from each reversal until |error| [same unit as ``band``] stays within ``band`` up to the next
    reversal (the paper's "time to reach zero-error tracking"); the whole interval if it never settles."""
    edges = list(reversals) + [end]
    out = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        w = (t >= a) & (t < b)
        outside = np.nonzero(np.abs(error[w]) > band)[0]
        out.append(0.0 if outside.size == 0 else float(min(t[w][outside[-1]] + (t[1] - t[0]), b) - a))
    return out


def VelocityReversals(t: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """Times [s] where ``velocity`` changes sign, a sample at exactly zero (a sine's extremum on a knot of its
    spline) taking the sign before it."""
    s = np.sign(velocity)
    for k in range(1, s.size):
        if s[k] == 0:
            s[k] = s[k - 1]
    k = np.nonzero((s[1:] != s[:-1]) & (s[:-1] != 0))[0]
    return t[k + 1]


def RunTitan2Tracking(scenario: HydraulicTracking) -> loop.TrackingRun:
    """Simulates and scores one controller on one task; JSON-ready metrics (deg, mm, s).

    Per moved joint: RMS and max error of the true angle and of the encoder reading; from each
    reference reversal, the time until the true error stays within one encoder count. Circle: the TCP's
    error (model kinematics of the true angles, in B) [mm]. ``valve_saturated``: a command beyond full
    opening (clamped) anywhere in the run, and when first; ``full_opening_fraction``: the share of control ticks
    with some valve fully open, where the controllers' anti-windup holds their commands (at ±1, not beyond).

    Raises:
        DivergenceError: the run diverged (named signal and time).
    """
    logs, handles = SimulateTitan2(scenario)
    t, x = logs["joint_state"]
    _, ref = logs["reference"]
    metrics = {
        "task": scenario.task,
        "controller": scenario.controller,
        "reference": scenario.reference,
        "duration_s": scenario.task_duration(),
        "control_period_s": scenario.control_period,
        "amplitude_deg": float(np.degrees(scenario.task_amplitude())),
        "payload_N": scenario.payload_mass() * GRAVITY,
        "kp_Nm_per_rad": handles.kp.tolist(),
        "ki": handles.ki.tolist(),
        "ki_units": "N·m/(rad·s) (pi; 0 under p), 1/s (bsc)",
        "kp_velocity_gain_per_s": (handles.kp / handles.rest["rated_torque"]).tolist(),
        "gain_limits": (
            {k: v.tolist() for k, v in GainLimits(TuningScenario(scenario)).items()}  # the limits the rule used
            if scenario.kp is None and scenario.controller != "p"
            else None
        ),
        "valve_saturated": loop.FirstFlag(*logs["valve_saturated"]),
        "peak_valve_opening": float(np.max(np.abs(logs["valve_command"][1]))),
        "full_opening_fraction": float(np.mean(np.any(np.abs(logs["valve_command"][1]) >= 1.0 - 1e-9, axis=0))),
        "joints": {},
    }
    count = np.degrees(TITAN2_ENCODER_RESOLUTION)
    for j in scenario.moved_joints():
        e, joint = loop.JointErrors(logs, j, count)
        reversals = np.concatenate([[0.0], VelocityReversals(t, ref[6 + j])])
        metrics["joints"][str(j + 1)] = {
            **joint,
            "zero_error_band_deg": float(count),
            "zero_error_times_s": ZeroErrorTimes(t, e, reversals, scenario.task_duration(), count),
        }
    if scenario.task == "circle":
        metrics["circle"] = _circle_metrics(scenario, t, x, logs["measured_joint_state"][1])
    return loop.TrackingRun(metrics, logs)


def _circle_metrics(scenario: HydraulicTracking, t: np.ndarray, x: np.ndarray, x_measured: np.ndarray) -> dict:
    desired = CircleTcpPath(scenario, t)
    p, err = loop.TcpError(ControllerModel(scenario), x, desired)
    err = err * 1e3
    _, err_resolver = loop.TcpError(ControllerModel(scenario), x_measured, desired)  # as the arm's resolvers read it
    err_resolver = err_resolver * 1e3
    p0, e1, e2 = CirclePlane(scenario)
    c = p0 - scenario.circle_radius * e1
    plane = np.stack([e1, e2], axis=1)
    return {
        "rms_error_mm": float(np.sqrt(np.mean(err**2))),
        "max_error_mm": float(np.max(err)),
        "resolver_rms_error_mm": float(np.sqrt(np.mean(err_resolver**2))),
        "resolver_max_error_mm": float(np.max(err_resolver)),
        "radius_mm": scenario.circle_radius * 1e3,
        "plane_actual_mm": ((p - c) @ plane * 1e3).tolist(),
        "plane_desired_mm": ((desired - c) @ plane * 1e3).tolist(),
    }


def CircleStaticStandOff(scenario: HydraulicTracking, kp, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The TCP's static stand-off [mm] of BSC-based P at times ``t`` [s] of the circle (``CircleStaticPError``), with
    per time the moved joints' true torque change and eq. 23's misreading of it [N·m] (rows: times; columns: the
    moved joints). ``kp``: per joint [N·m/rad]."""
    Q = CircleJointPath(scenario, np.asarray(t, float))
    model = ControllerModel(scenario)
    q0 = np.asarray(scenario.station.q0, float)
    F0, tau0 = model.inverse_dynamics(q0)
    kp = np.asarray(kp, float)
    moved = scenario.moved_joints()
    err, need, misread = [], [], []
    for q in Q.T:
        F, tau = model.inverse_dynamics(q)
        read = AxisProjection(model, q) @ (F - F0)
        e = np.zeros(6)
        e[moved] = read[moved] / kp[moved]
        model.set_q(q)
        err.append(np.linalg.norm(model.jacobian()[3:, :] @ e) * 1e3)
        need.append(np.abs(tau - tau0)[moved])
        misread.append(np.abs(read - (tau - tau0))[moved])
    return np.asarray(err), np.asarray(need), np.asarray(misread)


def CircleStaticPError(scenario: HydraulicTracking, kp, samples: int = 721) -> dict:
    """The TCP error [mm] BSC-based P must leave on the circle with no friction, no noise and exact counts: it has
    no position integral, so each joint stands off by τ_d / Kp, τ_d = Δτ̂ the torque change eq. 23 reads off the
    static base wrench along the path (the model's, independent of the simulation; at 0.166 rpm the dynamics are
    negligible). Joint 3's reading carries link 2's gravity change as joint 2 turns (the published eq. 23's
    simplification): {"rms_error_mm", "max_error_mm", "max_needed_Nm" (the joints' true torque change, joints 2-3),
    "max_misread_Nm" (Δτ̂ minus it)}. ``kp``: per joint [N·m/rad]."""
    err, need, misread = CircleStaticStandOff(scenario, kp, np.linspace(0.0, scenario.task_duration(), samples))
    return {
        "rms_error_mm": float(np.sqrt(np.mean(err**2))),
        "max_error_mm": float(np.max(err)),
        "max_needed_Nm": np.max(need, axis=0).tolist(),
        "max_misread_Nm": np.max(misread, axis=0).tolist(),
    }


def RunTitan2Controllers(scenario: HydraulicTracking, controllers=CONTROLLERS) -> dict:
    """{controller: RunTitan2Tracking's TrackingRun} for the scenario under each controller (gain limits cached)."""
    return loop.RunEachController(scenario, controllers, RunTitan2Tracking)


def Titan2Summary(scenario: HydraulicTracking, runs: dict) -> dict:
    """JSON-ready: per controller its headline errors (no logs), the paper's table beside them, the gain limits."""
    out = {
        "task": scenario.task,
        "rule": GAIN_RULE,
        "controllers": {},
        "paper": PAPER_TABLES.get(scenario.task),
        "paper_remark": PAPER_REMARKS[scenario.task],
    }
    for name, m in runs.items():
        out["controllers"][name] = loop.WithoutSeries(m, "plane")
    return out


def Headline(summary: dict, controller: str, *, resolver: bool = False) -> tuple[float, float, str]:
    """(RMS, max, unit) of a controller's run: the circle's TCP error [mm], else joint 3's [deg]; of the true angles,
    or with ``resolver`` as the arm's resolvers read them (the paper's measurement: its arm had no other)."""
    m = summary["controllers"][controller]
    if "circle" in m:
        c, k = m["circle"], "resolver_" if resolver else ""
        return c[f"{k}rms_error_mm"], c[f"{k}max_error_mm"], "mm"
    j, k = m["joints"]["3"], "encoder_" if resolver else ""
    return j[f"{k}rms_error_deg"], j[f"{k}max_error_deg"], "deg"


def Titan2Markdown(summaries: dict) -> str:
    """A markdown table of {task: Titan2Summary}: ours beside the paper's, per controller."""
    lines = [
        "| task | controller | RMS ours, resolver (true) | RMS paper | max ours, resolver (true) | max paper | "
        "zero-error time per reversal [s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for task, summ in summaries.items():
        paper = summ.get("paper") or {}
        for name in summ["controllers"]:
            rms, mx, unit = Headline(summ, name)
            rms_r, mx_r, _ = Headline(summ, name, resolver=True)
            p = paper.get(name, {})
            times = summ["controllers"][name]["joints"]["3"]["zero_error_times_s"]
            pr = f"{p['rms']:g} {unit}" if p else "-"
            pm = f"{p['max']:g} {unit}" if p else "-"
            lines.append(
                f"| {task} | {name} | {rms_r:.4g} ({rms:.4g}) {unit} | {pr} | {mx_r:.4g} ({mx:.4g}) {unit} | {pm} | "
                f"{', '.join(f'{x:.2f}' for x in times)} |"
            )
    lines += [
        "",
        "Resolver: the error as the arm's resolvers read it (0.0873° counts), the paper's measurement; true: of the "
        "plant's angles.",
        "",
        "Zero-error time: the seconds after each reversal until joint 3's error stays within one resolver count "
        f"({np.degrees(TITAN2_ENCODER_RESOLUTION):.4f}°) up to the next; 0.00 where it never leaves that band (the "
        "paper gives, on the 1.5° triangle of Table 2: PI about 6 s, BSC about 0.5 s).",
    ]
    return "\n".join(lines) + "\n"


def PaperJointFigures(task: str) -> dict | None:
    """The paper's table for ``task`` as the joint plots label it ({controller: {"rms_error_deg", "max_error_deg"}}),
    or None where the paper gives none in degrees (the circle's is in mm, the payload's a figure)."""
    paper = PAPER_TABLES.get(task)
    if paper is None or paper["unit"] != "deg":
        return None
    return {c: {"rms_error_deg": paper[c]["rms"], "max_error_deg": paper[c]["max"]} for c in PAPER_CONTROLLERS}


def PlotTitan2Runs(scenario: HydraulicTracking, runs: dict, out, *, prefix: str = "") -> None:
    """Writes the runs' plots into ``out``: ``<prefix>tracking_joint<j>.png`` per moved joint (the paper's figures
    in the legend) and, on the circle, ``<prefix>circle_plane.png``."""
    out = Path(out)
    for j in scenario.moved_joints():
        PlotJointTracking(
            runs, out / f"{prefix}tracking_joint{j + 1}.png", joint=j + 1, paper=PaperJointFigures(scenario.task)
        )
    if scenario.task == "circle":
        PlotTitan2Circle(runs, out / f"{prefix}circle_plane.png")


def _scalars(summary: dict, controller: str) -> dict:
    """The sweep's metrics of one run: its headline RMS and max (joint 3 [deg]; the circle's TCP [mm]), and
    whether a valve command passed full opening."""
    rms, mx, _ = Headline(summary, controller)
    return {
        "rms_error": rms,
        "max_error": mx,
        "saturated_any": float(summary["controllers"][controller]["valve_saturated"]["any"]),
    }


def _run_scalars(config: HydraulicTracking, run: loop.TrackingRun) -> dict:
    return _scalars(Titan2Summary(config, {config.controller: run}), config.controller)


def WriteTitan2Tracking(scenario: HydraulicTracking, runs: dict, summary: dict, out) -> None:
    """Writes ``report.md`` (the task's table beside the paper's) and the runs' plots into ``out``."""
    out = Path(out)
    text = Titan2Markdown({scenario.task: summary})
    (out / "report.md").write_text(f"# Titan II, {scenario.task}\n\n{text}\n{summary['paper_remark']}\n")
    PlotTitan2Runs(scenario, runs, out)


def Titan2TrackingLines(scenario: HydraulicTracking, summary: dict) -> list[str]:
    """The lines ``basesense track`` prints of a summary (``Titan2Summary``): the task's table beside the paper's."""
    head = f"track titan2 {scenario.task} ({scenario.task_duration():g} s at {1 / scenario.control_period:g} Hz):"
    return [head, Titan2Markdown({scenario.task: summary})]


def _operating_point(config: HydraulicTracking):
    return Titan2OperatingPoint(config, Titan2Gains(config))


#: The hydraulic family: PI, BSC-based P and plain P on the Titan II's valve-controlled joints (BSC 2000 §4).
FAMILY = loop.TrackingFamily(
    settings=HydraulicFamily,
    config=HydraulicTracking,
    name="the Titan II",
    paper_arm="titan2",
    tasks=TASKS,
    controllers=CONTROLLERS,
    each=lambda task: CONTROLLERS,
    run_each=RunTitan2Controllers,
    summary=Titan2Summary,
    scalars=_run_scalars,
    write=WriteTitan2Tracking,
    lines=Titan2TrackingLines,
    operating_point=_operating_point,
)


@dataclass
class Titan2TablesConfig:
    """BSC 2000 Tables 2-4 and Fig. 13: every task under every controller on the Titan II.

    Attributes:
        scenario: The runs' common config (its ``task`` and ``controller`` are set per run); its gains None
            search the paper's rule per task (minutes a task), given they are used as they are.
        tasks: The tasks (``TASKS``): triangle (Table 2), small_triangle (Table 3), circle (Table 4), payload.
        controllers: The controllers (``CONTROLLERS``: the paper's two and plain P, the reference without an
            integral or the torque loop).
    """

    scenario: HydraulicTracking = field(default_factory=HydraulicTracking)
    tasks: list[str] = field(default_factory=lambda: list(TASKS))
    controllers: list[str] = field(default_factory=lambda: list(CONTROLLERS))

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field (every task's and controller's run checked)."""
        if not self.tasks:
            raise ConfigError(f"tasks: name at least one of {', '.join(TASKS)}")
        if not self.controllers:
            raise ConfigError(f"controllers: name at least one of {', '.join(CONTROLLERS)}")
        for k, task in enumerate(self.tasks):
            check_choice(f"tasks[{k}]", task, TASKS)
        for k, controller in enumerate(self.controllers):
            check_choice(f"controllers[{k}]", controller, CONTROLLERS)
        for task in self.tasks:
            for controller in self.controllers:
                with field_prefix("scenario."):
                    self.run_config(task, controller).validate()

    def run_config(self, task: str, controller: str | None = None) -> HydraulicTracking:
        """The scenario of one task (and controller)."""
        s = copy.deepcopy(self.scenario)
        s.task = task
        if controller is not None:
            s.controller = controller
        return s


def RunTitan2Tables(config: Titan2TablesConfig, out=None) -> dict:
    """{task: Titan2Summary} of every task under every controller; with ``out``, writes there ``report.md`` (the
    tables beside the paper's, ``Titan2Markdown``), ``metrics.json`` and each task's plots (``<task>_...png``)."""
    config.validate()
    summaries = {}
    for task in config.tasks:
        scenario = config.run_config(task)
        runs = RunTitan2Controllers(scenario, config.controllers)
        summaries[task] = Titan2Summary(scenario, runs)
        if out is not None:
            PlotTitan2Runs(scenario, runs, out, prefix=f"{task}_")
    if out is not None:
        out = Path(out)
        remarks = "".join(f"- {task}: {s['paper_remark']}\n" for task, s in summaries.items() if s["paper_remark"])
        (out / "report.md").write_text(f"# Titan II, BSC 2000 §4\n\n{Titan2Markdown(summaries)}\n{remarks}")
        (out / "metrics.json").write_text(StrictJson(summaries, indent=2))
    return summaries


def _tables_scalars(summaries: dict) -> dict:
    return {
        f"{name}_{task}_{c}": v
        for task, s in summaries.items()
        for c in s["controllers"]
        for name, v in zip(("rms", "max"), Headline(s, c)[:2], strict=True)
    }


def _tables_report(config: Titan2TablesConfig, out, *, progress: bool = True, resume: bool = False) -> dict:
    summaries = RunTitan2Tables(config, out)
    return {**_tables_scalars(summaries), "tables": summaries}


TABLES_SPEC = ScenarioSpec(
    name="titan2_tables",
    description="the Titan II's Tables 2-4 and Fig. 13: every task under PI, BSC and plain P",
    config_type=Titan2TablesConfig,
    run=lambda config: _tables_scalars(RunTitan2Tables(config)),
    operating_point=None,
    units={},
    metrics=tuple(f"{n}_{t}_{c}" for t in TASKS for c in CONTROLLERS for n in ("rms", "max")),
    seed_fields=("scenario.noise_seed",),
    report=_tables_report,
    study=True,
    summary=lambda config, metrics: Titan2Markdown(metrics["tables"]),
    viewable=False,
)
