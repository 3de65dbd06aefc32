"""Static scenario: an arm under joint PD settles at a pose on its mount.

The measured (true) base wrench is compared with an independent computation: numpy
forward kinematics of the deflected pose (``plants/chain_kinematics.py``, from the
published tables, not from Drake), total mass and COM, gravity 9.81 m/s².

Examples:
    >>> from basesense.diagrams.scenarios.static import StaticScenario, RunStatic
    >>> from basesense.plants.station import StationConfig
    >>> s = StaticScenario(station=StationConfig(arm="puma560", mount="six_axis"))
    >>> s.settle_time = 0.5
    >>> run = RunStatic(s)
    >>> run.metrics["base_wrench_relative_error"] < 1e-3
    True
"""

import copy
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from basesense.diagrams.analysis.divergence import AdvanceChecked, CheckFinite, MonitorDivergence
from basesense.diagrams.analysis.linearize import RefineFixedPoint
from basesense.diagrams.analysis.plots import SaveFigure
from basesense.diagrams.analysis.registry import ScenarioSpec
from basesense.diagrams.analysis.run_result import RunResult
from basesense.plants.arm_profile import BUILTIN_ARMS, LoadArm
from basesense.plants.chain_kinematics import arm_com, rot_axis, transform
from basesense.plants.drive import SaturationFlags
from basesense.plants.mount_modes import MountModes
from basesense.plants.station import MakeStation, StationConfig
from basesense.plants.validation import ConfigError, check_duration, check_scalar, check_vector, field_prefix
from basesense.systems.joint_pd_controller import JointPdController, SampledJointPdController

GRAVITY = 9.81


class _HoldGains(Mapping):
    """Default joint PD gains per arm (joint side) [N·m/rad, N·m·s/rad]: ``DEFAULT_GAINS[arm]`` is (kp, kd) from the
    arm's profile (``hold_kp``, ``hold_kd``); ``arm`` is a built-in name or a profile's path."""

    def __getitem__(self, arm: str) -> tuple[list[float], list[float]]:
        profile = LoadArm(arm).profile
        return list(profile.hold_kp), list(profile.hold_kd)

    def __iter__(self):
        return iter(BUILTIN_ARMS)

    def __len__(self) -> int:
        return len(BUILTIN_ARMS)


DEFAULT_GAINS = _HoldGains()


@dataclass
class StaticScenario:
    """Settle at a pose and compare the base wrench with an independent computation.

    Attributes:
        station: The arm, mount, pose (station.q0) and parameters.
        kp: Joint PD stiffness [N·m/rad]; None: the arm's default (its profile's ``hold_kp``).
        kd: Joint PD damping [N·m·s/rad]; None: the arm's default.
        kp_scale: Factor on every kp (a loop-gain knob for sweeps) [-].
        kd_scale: Factor on every kd [-].
        settle_time: Simulated time before the readout [s] (at most ``MAX_SIMULATED_TIME``, 3600 s).
        log_period: Sampling period of the logged signals [s].
        speed_limit: A joint faster than this [rad/s] means the hold has diverged
            (the drives saturate before the state blows up, so a norm limit alone
            would miss an unstable hold).
        state_limit: Any state element beyond this magnitude (SI units) is divergence.
        stop_on_saturation: A drive saturating while holding means the loop has lost
            control (an unstable hold ends in a bounded, saturated limit cycle, which
            neither limit above would see): report it as divergence.
    """

    station: StationConfig = field(default_factory=StationConfig)
    kp: list[float] | None = None
    kd: list[float] | None = None
    kp_scale: float = 1.0
    kd_scale: float = 1.0
    settle_time: float = 4.0
    log_period: float = 4e-3
    speed_limit: float = 0.5
    state_limit: float = 1e3
    stop_on_saturation: bool = True

    def gains(self) -> tuple[np.ndarray, np.ndarray]:
        """The PD gains in use (defaults filled in, scales applied) [N·m/rad, N·m·s/rad]."""
        kp0, kd0 = DEFAULT_GAINS[self.station.arm]
        kp = check_vector("kp", kp0 if self.kp is None else self.kp, size=6, nonnegative=True)
        kd = check_vector("kd", kd0 if self.kd is None else self.kd, size=6, nonnegative=True)
        kps = check_scalar("kp_scale", self.kp_scale, nonnegative=True)
        kds = check_scalar("kd_scale", self.kd_scale, nonnegative=True)
        return kp * kps, kd * kds

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        with field_prefix("station."):
            self.station.validate()
        if self.station.time_step <= 0:
            raise ConfigError(
                "station.time_step: the hold's controller is sampled at the plant step, so it needs one > 0 "
                "(linearize --continuous builds the continuous plant itself)"
            )
        self.gains()
        check_duration("settle_time", self.settle_time)
        check_scalar("log_period", self.log_period, positive=True)
        check_scalar("speed_limit", self.speed_limit, positive=True)
        check_scalar("state_limit", self.state_limit, positive=True)


#: Units of the static diagram's exported ports, per element.
PORT_UNITS = {
    "desired_state": ["rad"] * 6 + ["rad/s"] * 6,
    "feedforward_torque": ["N·m"] * 6,
    "joint_state": ["rad"] * 6 + ["rad/s"] * 6,
    "motor_torque_command": ["N·m"] * 6,
    "measured_motor_torque": ["N·m"] * 6,
    "saturated": ["-"] * 6,
    "true_base_wrench": ["N·m"] * 3 + ["N"] * 3,
    "true_sensor_wrench": ["N·m"] * 3 + ["N"] * 3,
    "true_joint_torque": ["N·m"] * 6,
    "mount_deflection": ["m"] * 3 + ["rad"] * 3,
    "true_cell_forces": ["N"] * 9,
    "true_gauge_strains": ["-"] * 8,
    "true_chain_sensor_wrench": ["N·m"] * 3 + ["N"] * 3,
}


def MakeStaticDiagram(scenario: StaticScenario, continuous: bool = False):
    """Station + joint PD holding station.q0; returns (diagram, handles: "station", "loggers").

    Exported inputs: ``desired_state`` [q_d rad, v_d rad/s] (12) and
    ``feedforward_torque`` (joint side, N·m, 6): fix them (``FixHoldInputs``) before
    simulating. Exported outputs: the station's, plus ``motor_torque_command``.

    Args:
        scenario: Validated here.
        continuous: Build for continuous-time analysis: plant ``time_step = 0``, static
            friction off, the PD continuous (no sample, no delay), no loggers.
    """
    scenario.validate()
    builder = DiagramBuilder()
    station_config = scenario.station
    if continuous:
        station_config = copy.deepcopy(scenario.station)
        station_config.time_step = 0.0
        station_config.friction_enabled = False
    station = MakeStation(station_config)
    builder.AddNamedSystem("station", station.diagram)
    kp, kd = scenario.gains()
    G = np.array([station.plant.GetJointActuatorByName(f"joint_{i + 1}_motor").default_gear_ratio() for i in range(6)])
    period = 0.0 if continuous else scenario.station.time_step
    pd = builder.AddNamedSystem(
        "joint_pd", JointPdController(kp, kd, G, period) if continuous else SampledJointPdController(kp, kd, G, period)
    )
    st = station.diagram
    builder.Connect(st.GetOutputPort("joint_state"), pd.GetInputPort("joint_state"))
    builder.Connect(pd.get_output_port(), st.GetInputPort("motor_torque_command"))
    builder.ExportInput(pd.GetInputPort("desired_state"), "desired_state")
    builder.ExportInput(pd.GetInputPort("feedforward_torque"), "feedforward_torque")
    for i in range(st.num_output_ports()):
        port = st.get_output_port(i)
        if port.get_name() != "plant_state":
            builder.ExportOutput(port, port.get_name())
    builder.ExportOutput(pd.get_output_port(), "motor_torque_command")
    loggers = {}
    if not continuous:
        for name in ("true_base_wrench", "joint_state", "saturation_excess"):
            loggers[name] = LogVectorOutput(st.GetOutputPort(name), builder, scenario.log_period)
    diagram = builder.Build()
    diagram.set_name("static_scenario")
    return diagram, {"station": station, "loggers": loggers}


def _hold_watch(diagram, scenario: StaticScenario) -> dict:
    watch = {"joint speed": (diagram.GetOutputPort("joint_state"), slice(6, 12), scenario.speed_limit)}
    if scenario.stop_on_saturation and diagram.HasOutputPort("saturated"):
        watch["drive saturation"] = (diagram.GetOutputPort("saturated"), slice(0, 6), 0.5)
    return watch


def FixHoldInputs(diagram, context, scenario: StaticScenario) -> None:
    """Fixes the hold reference (q_d = station.q0, v_d = 0) and zero feedforward."""
    q0 = np.asarray(scenario.station.q0, dtype=float)
    diagram.GetInputPort("desired_state").FixValue(context, np.concatenate([q0, np.zeros(6)]))
    diagram.GetInputPort("feedforward_torque").FixValue(context, np.zeros(6))


def StaticOperatingPoint(scenario: StaticScenario, continuous: bool = False):
    """(diagram, context) at the hold equilibrium, for linearization.

    With static friction, the pose is where the arm sticks after ``settle_time`` of
    simulation (friction makes the equilibrium a set, and the one that matters is the
    one reached). Then, and directly from q0 without friction, Newton's method puts the
    state on the fixed point of the sampled loop (``RefineFixedPoint``), which works for
    gains past the stability limit too. A continuous build takes the plant positions of
    that fixed point, at rest.

    Raises:
        DivergenceError: if the settling simulation diverges.
    """
    discrete, hd = MakeStaticDiagram(scenario)
    station = hd["station"]
    sim = Simulator(discrete)
    ctx = sim.get_mutable_context()
    FixHoldInputs(discrete, ctx, scenario)
    station.SetInitialState(ctx)
    sim.Initialize()
    if np.any(station.friction.has_friction()):
        monitor = MonitorDivergence(sim, discrete, scenario.state_limit, watch=_hold_watch(discrete, scenario))
        AdvanceChecked(sim, monitor, scenario.settle_time)
    ctx.SetTime(0.0)
    RefineFixedPoint(discrete, ctx)
    if not continuous:
        return discrete, ctx
    diagram, chd = MakeStaticDiagram(scenario, continuous=True)
    cstation = chd["station"]
    context = diagram.CreateDefaultContext()
    FixHoldInputs(diagram, context, scenario)
    p0, p1 = station.plant, cstation.plant
    p1.SetPositions(p1.GetMyMutableContextFromRoot(context), p0.GetPositions(p0.GetMyContextFromRoot(ctx)))
    return diagram, context


def SensorPoseInWorld(station, mount_deflection) -> np.ndarray:
    """X_WB (4x4) from the six mount coordinates, in numpy (rest pose: B = W).

    The chain is translation (x, y, z) then rotations about x, y, z taken in turn, with
    its origin at the elastic centre Co.
    """
    if station.mount is None:
        return np.eye(4)
    d = np.asarray(mount_deflection, dtype=float)
    p_BoCo = station.mount.p_BoCo_B
    R = rot_axis([1, 0, 0], d[3]) @ rot_axis([0, 1, 0], d[4]) @ rot_axis([0, 0, 1], d[5])
    X_WC = transform(R, p_BoCo + d[:3])
    return X_WC @ transform(np.eye(3), -p_BoCo)


def ExpectedBaseWrench(station, q, X_WB) -> np.ndarray:
    """Static wrench of the arm (and tool) on the sensor, at Bo, in B, [τ; f].

    Independent of Drake: numpy FK of the arm's URDF read with numpy (``plants/arm_profile.py``; for the
    built-in arms the published tables, checked against them in the tests), total mass and COM.
    """
    cfg = station.config
    extra = [("tcp", cfg.tool.mass, np.asarray(cfg.tool.p_TcpToolcm))] if cfg.tool.mass > 0 else []
    m, p_WCm = arm_com(LoadArm(cfg.arm).spec, q, X_WB, extra)
    f_W = np.array([0.0, 0.0, -m * GRAVITY])
    tau_W = np.cross(p_WCm - X_WB[:3, 3], f_W)
    R_BW = X_WB[:3, :3].T
    return np.concatenate([R_BW @ tau_W, R_BW @ f_W])


def RunStatic(scenario: StaticScenario, with_modes: bool = True) -> RunResult:
    """Runs the static scenario.

    Returns:
        The run: its metrics JSON-ready (lists, SI units); its logs map a signal name to (times [s],
        data [n x samples]).

    Raises:
        DivergenceError: if a logged signal becomes non-finite (names it and the time).
    """
    diagram, hd = MakeStaticDiagram(scenario)
    station, loggers = hd["station"], hd["loggers"]
    sim = Simulator(diagram)
    context = sim.get_mutable_context()
    FixHoldInputs(diagram, context, scenario)
    station.SetInitialState(context)
    monitor = MonitorDivergence(sim, diagram, scenario.state_limit, watch=_hold_watch(diagram, scenario))
    AdvanceChecked(sim, monitor, scenario.settle_time)
    logs = {}
    for name, logger in loggers.items():
        log = logger.FindLog(context)
        logs[name] = (log.sample_times().copy(), log.data().copy())
        CheckFinite(name, *logs[name])
    st_ctx = diagram.GetSubsystemContext(diagram.GetSubsystemByName("station"), context)
    st = station.diagram
    w = st.GetOutputPort("true_base_wrench").Eval(st_ctx)
    x = st.GetOutputPort("joint_state").Eval(st_ctx)
    q = x[:6]
    deflection = st.GetOutputPort("mount_deflection").Eval(st_ctx) if station.mount else np.zeros(6)
    X_WB = SensorPoseInWorld(station, deflection)
    expected = ExpectedBaseWrench(station, q, X_WB)
    err = np.abs(w - expected)
    saturated = SaturationFlags(logs["saturation_excess"][1])
    metrics = {
        "arm": scenario.station.arm,
        "mount": scenario.station.mount_name(),
        "settle_time_s": scenario.settle_time,
        "q_commanded_rad": list(map(float, scenario.station.q0)),
        "q_settled_rad": q.tolist(),
        "max_joint_speed_at_readout_rad_s": float(np.max(np.abs(x[6:]))),
        "wrench_order": "[tau_x, tau_y, tau_z, f_x, f_y, f_z] (N m, N); arm on sensor, at Bo, in B",
        "base_wrench_measured": w.tolist(),
        "base_wrench_expected": expected.tolist(),
        "base_wrench_abs_error": err.tolist(),
        "base_wrench_relative_error": float(np.max(err) / np.max(np.abs(expected))),
        "mount_deflection": deflection.tolist(),
        "saturated_any": bool(np.any(saturated > 0)),
        "saturated_joints": [int(i + 1) for i in np.nonzero(np.any(saturated > 0, axis=1))[0]],
    }
    for name in ("true_sensor_wrench", *scenario.station.mount.sensing_outputs()):  # the sensing elements' truth
        if st.HasOutputPort(name):
            metrics[name] = st.GetOutputPort(name).Eval(st_ctx).tolist()
    if with_modes and station.mount is not None:
        modes = MountModes(scenario.station.arm, scenario.station.mount_config(), q, scenario.station.tool.mass)
        metrics["mount_natural_frequencies_hz"] = modes.natural_frequencies_hz().tolist()
        metrics["mount_lowest_natural_frequency_hz"] = modes.lowest_frequency_hz()
    return RunResult(metrics=metrics, logs=logs)


def PlotBaseWrench(run: RunResult, path=None) -> Figure:
    """The logged true base wrench with the expected values dotted (a ``RunStatic`` run); a matplotlib Figure, also
    written as PNG to ``path`` if given."""
    metrics = run.metrics
    t, w = run.logs["true_base_wrench"]
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i, label in enumerate(["τx", "τy", "τz"]):
        axes[0].plot(t, w[i], label=label)
    for i, label in enumerate(["fx", "fy", "fz"]):
        axes[1].plot(t, w[3 + i], label=label)
    expected = metrics["base_wrench_expected"]
    for i in range(3):
        label = "expected" if i == 0 else "_expected"  # one legend entry for the three dotted lines
        axes[0].axhline(expected[i], ls=":", c="k", lw=0.8, label=label)
        axes[1].axhline(expected[3 + i], ls=":", c="k", lw=0.8, label=label)
    axes[0].set_ylabel("base torque at Bo in B [N·m]")
    axes[1].set_ylabel("base force in B [N]")
    axes[1].set_xlabel("time [s]")
    axes[0].legend(ncol=3)
    axes[1].legend(ncol=3)
    axes[0].set_title(f"{metrics['arm']} on {metrics['mount']}: true base wrench (dotted: expected)")
    return SaveFigure(fig, path, dpi=100)


def _hold_run(config: StaticScenario) -> dict:
    return _hold_run_metrics(RunStatic(config, with_modes=False).metrics)


def _hold_operating_point(config: StaticScenario, continuous: bool):
    return StaticOperatingPoint(config, continuous=continuous)


def _static_run(config: StaticScenario) -> dict:
    metrics = RunStatic(config).metrics
    return {
        **_hold_run_metrics(metrics),
        "mount_lowest_natural_frequency_hz": metrics.get("mount_lowest_natural_frequency_hz", float("nan")),
    }


def _hold_run_metrics(metrics: dict) -> dict:
    return {
        k: float(metrics[k])
        for k in ("base_wrench_relative_error", "max_joint_speed_at_readout_rad_s", "saturated_any")
    }


def _static_report(config: StaticScenario, out) -> dict:
    run = RunStatic(config)
    PlotBaseWrench(run, Path(out) / "base_wrench.png")
    return run.metrics


def _static_summary(config: StaticScenario, metrics: dict) -> str:
    return (
        f"static {metrics['arm']} on {metrics['mount']}: base wrench relative error "
        f"{metrics['base_wrench_relative_error']:.2e}, lowest mount mode "
        f"{metrics.get('mount_lowest_natural_frequency_hz', float('nan')):.1f} Hz"
    )


#: The hold loop for the analysis engine (``basesense linearize hold``, ``basesense sweep hold``).
SPEC = ScenarioSpec(
    name="hold",
    description="joint PD holds station.q0 on the compliant mount (the static scenario's loop)",
    config_type=StaticScenario,
    run=_hold_run,
    operating_point=_hold_operating_point,
    units=PORT_UNITS,
    metrics=("base_wrench_relative_error", "max_joint_speed_at_readout_rad_s", "saturated_any"),
    default_inputs=("feedforward_torque",),
    default_outputs=("joint_state[0:6]", "true_base_wrench"),
    seed_fields=("station.drive.seed",),
    report=_static_report,
    summary=_static_summary,
)

#: The static job: settle, the base wrench against the independent computation, the mount's modes.
STATIC_SPEC = ScenarioSpec(
    name="static",
    description="settle at a pose; base wrench against an independent computation; mount modes",
    config_type=StaticScenario,
    run=_static_run,
    operating_point=_hold_operating_point,
    units=PORT_UNITS,
    metrics=(
        "base_wrench_relative_error",
        "max_joint_speed_at_readout_rad_s",
        "saturated_any",
        "mount_lowest_natural_frequency_hz",
    ),
    default_inputs=("feedforward_torque",),
    default_outputs=("joint_state[0:6]", "true_base_wrench"),
    seed_fields=("station.drive.seed",),
    report=_static_report,
    summary=_static_summary,
)
