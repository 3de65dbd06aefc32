"""Estimates against truth: a known EE wrench during a motion, seen through the base sensor.

The arm (PD on a joint trajectory: ``static`` hold, ``slow`` ≤ 10 deg/s, ``fast``) carries
a known external wrench on its TCP from ``t_on``. From the sensor's signals and the
encoders, offline at the control rate:

1. q̇, q̈ by the encoder differentiator's recursion (``encoder_bandwidth_hz``);
2. the base wrench: the 6-axis sensor (``six_axis``/``ideal``: the plant's true base wrench)
   or the load cells' reduced wrench (their true cell forces through Θ1, less the top
   plate's weight, i.e. a perfectly calibrated cell set);
3. the arm's own wrench by every compensation model, from the estimator's own (optionally
   perturbed) model: dynamic, quasi_static, static_offset (read at rest before t_on) and, on
   the reduced wrench, linear (eq. 20 fitted on the estimator model at seeded rest poses
   around q0, as the paper fits it along the task's path);
4. the external part low-passed at ``bandwidth_hz`` (first order), then the EE solver
   (exact for six-axis; a pure force at the TCP for the reduced sensor);
5. joint torques by BSC from the six-axis base wrench (model torques plus A(q) times the
   base wrench the model does not explain), against the torque each joint transmits
   (static_offset: the change of both since the rest reading), low-passed alike.

One simulation serves every model. On a compliant mount the estimator still takes the base
as fixed; ``mount_natural_frequencies_hz`` (at q0, arm held), the lowest mode's shape (x, y, z,
rx, ry, rz) and the unfiltered error std beside the filtered one say what the mount's
modes add and what the low-pass takes out.

Errors are taken after ``t_on + settle`` and reported as mean and standard deviation per
component (the iCub paper's Fig. 10 layout).

Examples:
    >>> from basesense.diagrams.scenarios.estimation import EstimationScenario, RunEstimation
    >>> run = RunEstimation(EstimationScenario(duration=1.0))  # doctest: +SKIP
    >>> run.metrics["models"]["dynamic"]["ee_force_error_std_N"][2] < 1.0  # doctest: +SKIP
    True
"""

import copy
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from basesense.diagrams.analysis.registry import ScenarioSpec
from basesense.diagrams.analysis.run_result import RunResult
from basesense.diagrams.analysis.signals import LowPass
from basesense.diagrams.scenarios.static import DEFAULT_GAINS
from basesense.plants.applied_wrench import StepWrench
from basesense.plants.mount_modes import MountModes
from basesense.plants.station import MakeStation, StationConfig
from basesense.plants.validation import (
    ConfigError,
    check_choice,
    check_duration,
    check_scalar,
    check_vector,
    field_prefix,
    show,
)
from basesense.systems.arm_model import ArmModel
from basesense.systems.base_sensor_joint_torques import AxisProjection
from basesense.systems.base_sensors import HasSensor, SensorFor
from basesense.systems.base_wrench_compensator import REDUCED_ROWS, BaseWrenchCompensator
from basesense.systems.calibration import FitStaticPathModel
from basesense.systems.ee_wrench_solver import ContactForceEEWrench, FullEEWrench
from basesense.systems.encoder_differentiator import DifferentiateLog
from basesense.systems.joint_pd_controller import JointPdController
from basesense.systems.notch_filter import NotchFilterConfig, NotchFilterSignal

MOTIONS = ("static", "slow", "fast")
COMPENSATIONS = ("dynamic", "quasi_static", "static_offset", "linear")
#: Joint amplitude [rad] and frequency [Hz] of each motion, all six joints (reference peaks: slow
#: 0.05 rad at 0.3 Hz, 5.4 deg/s, which the PD tracks below 10 deg/s; fast 0.2 rad at 0.8 Hz, 58 deg/s).
MOTION_PARAMETERS = {"static": (0.0, 0.0), "slow": (0.05, 0.3), "fast": (0.2, 0.8)}


def _station() -> StationConfig:
    return StationConfig(arm="tx90l", mount="six_axis", q0=[0.3, 0.5, 0.4, 0.2, 0.6, 0.1])


@dataclass
class EstimationScenario:
    """A known EE wrench during a motion.

    Attributes:
        station: Arm, mount (six_axis, ideal, load_cells or spoke_plate), friction.
        motion: static, slow or fast.
        compensation: The model listed first: dynamic, quasi_static, static_offset or linear (load cells).
        ee_wrench: The environment's wrench on the EE from t_on, [τ (N·m); f (N)] in W at the TCP.
        t_on: When the load comes on [s].
        settle: Time after t_on before errors count [s].
        duration: Simulated time [s] (at most ``MAX_SIMULATED_TIME``, 3600 s).
        bandwidth_hz: First-order low-pass of the estimate [Hz].
        encoder_bandwidth_hz: Differentiator bandwidth [Hz].
        model_mass_error, model_com_error, model_seed: The estimator model's seeded errors.
        notch_quality: With a compliant mount: also score the estimate through a notch (``systems/notch_filter.py``)
            at the base's lowest mode at q0 (``MountModes``), of this Q [-], the notch alone without the low-pass
            (``*_notched``, beside the other scores); None: no notch.
    """

    station: StationConfig = field(default_factory=_station)
    motion: str = "slow"
    compensation: str = "dynamic"
    ee_wrench: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 15.0, -10.0, -30.0])
    t_on: float = 0.5
    settle: float = 0.5
    duration: float = 3.0
    bandwidth_hz: float = 10.0
    encoder_bandwidth_hz: float = 20.0
    model_mass_error: float = 0.0
    model_com_error: float = 0.0
    model_seed: int = 0
    notch_quality: float | None = None

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        with field_prefix("station."):
            self.station.validate()
        mount = self.station.mount
        if HasSensor(mount) and not SensorFor(mount).offline_reading:
            raise ConfigError(
                f"station.mount: the {self.station.mount_name()} sensor has no offline reading here "
                "(the ideal mount and the sensors of systems/base_sensors.py with offline_reading do)"
            )
        check_choice("motion", self.motion, MOTIONS)
        check_choice("compensation", self.compensation, COMPENSATIONS)
        check_vector("ee_wrench", self.ee_wrench, size=6)
        for name in ("t_on", "settle", "bandwidth_hz", "encoder_bandwidth_hz"):
            check_scalar(name, getattr(self, name), positive=True)
        check_duration("duration", self.duration)
        if not 0 <= check_scalar("model_mass_error", self.model_mass_error) < 1:
            raise ConfigError(
                f"model_mass_error: {show(self.model_mass_error)} must lie in [0, 1) (the bound of each "
                "link's relative mass error; at 1 a link's mass may reach zero)"
            )
        check_scalar("model_com_error", self.model_com_error, nonnegative=True)
        check_scalar("model_seed", self.model_seed, nonnegative=True)
        if self.notch_quality is not None:
            check_scalar("notch_quality", self.notch_quality, positive=True)
            if not self.station.mount.COMPLIANT:
                raise ConfigError("notch_quality: a notch at the base's lowest mode needs a compliant mount")
        if self.compensation == "linear" and not (HasSensor(mount) and SensorFor(mount).reduced):
            raise ConfigError(
                "compensation: 'linear' (eq. 20) is a reduced-wrench model; use a reduced sensor's mount (load_cells)"
            )
        if self.duration <= self.t_on + self.settle:
            raise ConfigError("duration: must exceed t_on + settle")


def _lowpass(x: np.ndarray, h: float, f_hz: float) -> np.ndarray:
    return LowPass(x, h, 1.0 / (2 * np.pi * f_hz))


def _linear_fit(model: ArmModel, q0: np.ndarray, amplitude: float, seed: int):
    """Eq. (20) identified on the estimator's model: 60 seeded rest poses within ±1.5·amplitude of q0."""
    rng = np.random.default_rng(seed)
    a = 1.5 * max(amplitude, 0.05)
    poses = q0 + rng.uniform(-a, a, size=(60, 6))
    r, hred = [], []
    for qk in poses:
        model.set_q(qk)
        r.append(model.p_BoEo())
        hred.append(model.base_wrench(qk)[REDUCED_ROWS])
    return FitStaticPathModel(np.array(r), np.array(hred))


def _stats(err: np.ndarray, prefix: str, unit: str) -> dict:
    mean, std = err.mean(axis=1).tolist(), err.std(axis=1).tolist()
    return {f"{prefix}_error_mean_{unit}": mean, f"{prefix}_error_std_{unit}": std}


def _dominant_frequency_hz(x: np.ndarray, h: float) -> float:
    """Frequency of the largest spectral peak (mean removed) of the rows of x, sampled every h [Hz]."""
    X = np.abs(np.fft.rfft(x - x.mean(axis=1, keepdims=True), axis=1)).sum(axis=0)
    f = np.fft.rfftfreq(x.shape[1], h)
    return float(f[1 + np.argmax(X[1:])])


def RunEstimation(scenario: EstimationScenario, sample_every: int = 5) -> RunResult:
    """Simulates once and scores every applicable compensation model.

    Returns:
        The run. Its metrics are JSON-ready (SI units): ``metrics["models"][name]`` holds, per compensation, the
        EE force and torque error mean and std per component and (six-axis mounts) the BSC joint torque errors;
        ``scenario.compensation`` is listed first. The estimate is scored at ``bandwidth_hz``; ``*_unfiltered``
        adds the error std before that low-pass, with its dominant frequency. Its logs: ``t`` the sample times
        [s] (N), ``ee_wrench_true`` the applied EE wrench [τ; f] in N·m and N (6), and ``ee_wrench_<model>`` per
        model the estimated EE wrench [τ; f] (6 x N, filtered at ``bandwidth_hz``).
    """
    scenario.validate()
    st_cfg = copy.deepcopy(scenario.station)
    station = MakeStation(st_cfg)
    b = DiagramBuilder()
    b.AddNamedSystem("station", station.diagram)
    kp, kd = DEFAULT_GAINS[st_cfg.arm]
    G = station.gear_ratios()
    h = st_cfg.time_step
    pd = b.AddSystem(JointPdController(kp, kd, G, h))
    amp, freq = MOTION_PARAMETERS[scenario.motion]
    t = np.linspace(0, scenario.duration, max(int(scenario.duration * 50), 2))
    q0 = np.asarray(st_cfg.q0, float)
    Q = np.array([q0 + amp * np.sin(2 * np.pi * freq * ti) * np.ones(6) for ti in t]).T
    src = b.AddSystem(TrajectorySource(PiecewisePolynomial.CubicShapePreserving(t, Q, True), output_derivative_order=1))
    b.Connect(src.get_output_port(), pd.GetInputPort("desired_state"))
    sd = station.diagram
    b.Connect(sd.GetOutputPort("joint_state"), pd.GetInputPort("joint_state"))
    b.Connect(pd.get_output_port(), sd.GetInputPort("motor_torque_command"))
    load = b.AddSystem(
        StepWrench(
            station.tcp_frame.body().index(),
            station.tcp_frame.GetFixedPoseInBodyFrame().translation(),
            scenario.ee_wrench,
            scenario.t_on,
        )
    )
    b.Connect(load.get_output_port(), sd.GetInputPort("applied_spatial_force"))
    names = ["joint_state", "true_base_wrench", "true_joint_torque", "measured_motor_torque"]
    names += list(st_cfg.mount.sensing_outputs())
    logs = {n: LogVectorOutput(sd.GetOutputPort(n), b, h) for n in names}
    sim = Simulator(b.Build())
    station.SetInitialState(sim.get_mutable_context())
    sim.AdvanceTo(scenario.duration)
    data = {n: lg.FindLog(sim.get_context()).data() for n, lg in logs.items()}
    times = logs["joint_state"].FindLog(sim.get_context()).sample_times()
    q = data["joint_state"][:6]
    V, A = DifferentiateLog(q, h, scenario.encoder_bandwidth_hz)
    sensor = SensorFor(st_cfg.mount) if HasSensor(st_cfg.mount) else None  # None: the ideal weld, read exactly
    reduced = sensor is not None and sensor.reduced
    measured = sensor.truth_reading(st_cfg.mount, data) if sensor is not None else data["true_base_wrench"]
    model = ArmModel(st_cfg.arm, scenario.model_mass_error, scenario.model_com_error, scenario.model_seed)
    idx = np.arange(0, times.size, sample_every)
    hs = h * sample_every
    k0 = int(np.searchsorted(times[idx], scenario.t_on - 0.05))  # a rest reading just before the load
    window = times[idx] >= scenario.t_on + scenario.settle
    # The estimator model along the measured path, once: the joint torques dynamic and gravity-only, A(q), p_BoEo.
    tau_dyn, tau_grav, A_q, p_E = [], [], [], []
    for k in idx:
        model.set_q(q[:, k])
        p_E.append(model.p_BoEo())
        if not reduced:
            tau_dyn.append(model.inverse_dynamics(q[:, k], V[:, k], A[:, k])[1])
            tau_grav.append(model.inverse_dynamics(q[:, k])[1])
            A_q.append(AxisProjection(model, q[:, k]))
    p_E = np.array(p_E)
    meas = measured[:, idx]
    p_BoBs = sensor.sensing_point(st_cfg.mount) if sensor is not None else np.zeros(3)  # a reduced sensor: about Bs
    # The robot's own wrench by each model, through the one compensator the diagrams use (BaseWrenchCompensator).
    kinds = {"dynamic": "dynamics", "quasi_static": "quasi_static", "static_offset": "static_offset"}
    extra = {"static_offset": {"static_base_wrench": meas[:, k0]}}
    if reduced:
        kinds["linear"] = "linear_model"
        extra["linear"] = {"linear_fit": _linear_fit(model, q0, amp, scenario.model_seed)}
    robot = {
        name: BaseWrenchCompensator(
            model, kind, reduced=reduced, p_BoBs_B=p_BoBs if reduced else np.zeros(3), **extra.get(name, {})
        ).robot_wrench_along(q[:, idx], V[:, idx], A[:, idx])
        for name, kind in kinds.items()
    }
    order = [scenario.compensation] + [c for c in robot if c != scenario.compensation]
    F_true = np.asarray(scenario.ee_wrench, float)
    if not reduced:
        truth_tau = data["true_joint_torque"][:, idx]
        motor = G[:, None] * data["measured_motor_torque"][:, idx]
        tau_model = {"dynamic": np.array(tau_dyn).T, "quasi_static": np.array(tau_grav).T}
    metrics = {
        "arm": st_cfg.arm,
        "mount": st_cfg.mount_name(),
        "motion": scenario.motion,
        "bandwidth_hz": scenario.bandwidth_hz,
        "encoder_bandwidth_hz": scenario.encoder_bandwidth_hz,
        "model_mass_error": scenario.model_mass_error,
        "model_com_error": scenario.model_com_error,
        "model_seed": scenario.model_seed,
        "friction_enabled": st_cfg.friction_enabled,
        "rest_q_rad": q[:, idx[k0]].tolist(),
        "window_mean_q_rad": q[:, idx][:, window].mean(axis=1).tolist(),
        "max_joint_speed_deg_s": float(np.degrees(np.max(np.abs(data["joint_state"][6:, idx][:, window])))),
        "wrench_order": "[tau_x, tau_y, tau_z, f_x, f_y, f_z]; reduced sensors estimate a pure force at the TCP",
        "joint_torque_truth": "the torque each joint transmits to its child link (motor less friction); "
        "static_offset: its change since the rest reading",
        "models": {},
    }
    logs = {"t": times[idx].copy(), "ee_wrench_true": F_true.copy()}
    modes = MountModes(st_cfg.arm, st_cfg.mount_config(), q0, st_cfg.tool.mass) if st_cfg.mount.COMPLIANT else None
    notch = None
    if scenario.notch_quality is not None:
        notch = NotchFilterConfig(frequency_hz=modes.lowest_frequency_hz(), quality=scenario.notch_quality)
        metrics["notch_frequency_hz"] = notch.frequency_hz
    for name in order:
        raw = meas - robot[name]
        est = {}
        filters = [("", _lowpass(raw, hs, scenario.bandwidth_hz)), ("_unfiltered", raw)]
        if notch is not None:
            filters.append(("_notched", NotchFilterSignal(raw, notch, hs)))
        for tag, ext in filters:
            cols = [
                ContactForceEEWrench(ext[:, j], p_E[j] - p_BoBs, np.zeros(3))
                if reduced
                else FullEEWrench(ext[:, j], p_E[j])
                for j in range(idx.size)
            ]
            est[tag] = np.array(cols).T
            if tag == "":
                logs[f"ee_wrench_{name}"] = est[tag].copy()
            est[tag] = est[tag][:, window] - F_true[:, None]
        m = {**_stats(est[""][3:], "ee_force", "N"), **_stats(est[""][:3], "ee_torque", "Nm")}
        m["ee_force_error_std_unfiltered_N"] = est["_unfiltered"][3:].std(axis=1).tolist()
        m["ee_force_error_dominant_frequency_unfiltered_hz"] = _dominant_frequency_hz(est["_unfiltered"][3:], hs)
        if notch is not None:
            m["ee_force_error_std_notched_N"] = est["_notched"][3:].std(axis=1).tolist()
        if not reduced:
            if name == "static_offset":
                tau = np.array([A_q[j] @ (meas[:, j] - meas[:, k0]) for j in range(idx.size)]).T
                truth = truth_tau - truth_tau[:, k0 : k0 + 1]
            else:
                tau = tau_model[name] + np.array([A_q[j] @ (meas[:, j] - robot[name][:, j]) for j in range(idx.size)]).T
                truth = truth_tau
            e_tau = _lowpass(tau, hs, scenario.bandwidth_hz) - _lowpass(truth, hs, scenario.bandwidth_hz)
            m.update(_stats(e_tau[:, window], "joint_torque", "Nm"))
        metrics["models"][name] = m
    if not reduced:
        gap = _lowpass(motor, hs, scenario.bandwidth_hz) - _lowpass(truth_tau, hs, scenario.bandwidth_hz)
        metrics["motor_torque_minus_transmitted_rms_Nm"] = np.sqrt(np.mean(gap[:, window] ** 2, axis=1)).tolist()
    if modes is not None:
        metrics["mount_natural_frequencies_hz"] = modes.natural_frequencies_hz().tolist()
        metrics["mount_lowest_mode_shape"] = modes.lowest_mode_shape().tolist()
    return RunResult(metrics=metrics, logs=logs)


def _run(config: EstimationScenario) -> dict:
    return _scalars(config, RunEstimation(config).metrics)


def _scalars(config: EstimationScenario, metrics: dict) -> dict:
    """The sweep's metrics: the listed-first compensation model's largest errors [N, N·m]."""
    m = metrics["models"][config.compensation]
    out = {
        "ee_force_error_std_max_N": max(m["ee_force_error_std_N"]),
        "ee_force_error_mean_max_abs_N": max(abs(x) for x in m["ee_force_error_mean_N"]),
        "ee_torque_error_std_max_Nm": max(m["ee_torque_error_std_Nm"]),
    }
    out["joint_torque_error_std_max_Nm"] = max(m.get("joint_torque_error_std_Nm", [float("nan")]))
    return out


def _report(config: EstimationScenario, out) -> dict:
    metrics = RunEstimation(config).metrics  # every model's errors (no plots: notebook 03 draws them)
    return {**_scalars(config, metrics), **metrics}


def _summary(config: EstimationScenario, metrics: dict) -> str:
    lines = [
        f"estimate {config.station.arm} on {config.station.mount_name()}, {config.motion} motion "
        f"({metrics['max_joint_speed_deg_s']:.1f} deg/s peak), estimate at {config.bandwidth_hz:g} Hz; "
        "error mean ± std:"
    ]
    for name, m in metrics["models"].items():
        pairs = zip(m["ee_force_error_mean_N"], m["ee_force_error_std_N"], strict=True)
        line = f"  {name:13s} EE force [N] " + " ".join(f"{a:+7.2f}±{b:5.2f}" for a, b in pairs)
        if "joint_torque_error_std_Nm" in m:
            line += f"   joint torque std max {max(m['joint_torque_error_std_Nm']):.2f} N·m"
        lines.append(line)
    return "\n".join(lines)


SPEC = ScenarioSpec(
    name="estimation",
    description="a known EE wrench during a motion, estimated from the base sensor against truth",
    config_type=EstimationScenario,
    run=_run,
    operating_point=None,
    units={},
    metrics=(
        "ee_force_error_std_max_N",
        "ee_force_error_mean_max_abs_N",
        "ee_torque_error_std_max_Nm",
        "joint_torque_error_std_max_Nm",
    ),
    seed_fields=("model_seed",),
    report=_report,
    summary=_summary,
)
