"""The iCub arm paper's experiments on the iCub right arm: the proximal F/T sensor against joint torque sensors.

The arm (``arm="icub"``: the iCubGenova04 model, six joints, its six-axis F/T sensor between the
shoulder and the elbow) stands on a rigid stand under Drake's joint PD (the iCub's position
control). From the logs, offline at the observer's rate:

- **The joint torque sensors** (§II-B, ``systems/strain_gauge_bridges.py``). The shoulder pitch, roll and the
  elbow carry strain-gauge half-bridges, each channel raw s_i = g_i r_i + o_i + noise, r_i its share of the torque
  of the part it is glued on: the elbow's one bridge on its spokes (eq. 5), the roll's two on its pulley's beams
  after the cable coupling (eq. 7), the pitch's two on motor 0's shaft ahead of it, which carries τ_pitch + τ_roll
  (eq. 4), so that the pitch reads the shaft less the calibrated roll (eq. 8). τ is the torque each joint
  transmits to its link. The shoulder yaw has none: its torque is the F/T reading's moment about the yaw axis
  (eq. 6), as on the robot.
- **Fig. 7c, joint torque sensor calibration** (§III), of the five half-bridges. Method A fits each channel's
  g, o against its share of known torques (the paper's known weights on a cylinder of known mass; here the
  plant's true torque) at static poses with 0, 0.5 and 1 kg at the hand. Method B fits them against their
  shares of the F/T-based estimate at static poses with no weight (§III-B). Reported: the largest difference
  between the joint torques of the two calibrations over method A's range (the paper: within 0.1 N·m).
- **Fig. 8 and Fig. 10, a pushed arm held in place** (§IV-A, §IV-C). A smooth random wrench (a hand
  pushing) acts on the hand while the joint PD holds the pose. An EE F/T sensor measures it, w_e.
  Compared per joint 1-4, mean and standard deviation: the calibrated joint sensors τ_j against the
  F/T-based τ_ft (``systems/chain_sensor_estimator.py``) and against the model's gravity torque plus
  the EE wrench projected by the Jacobian, τ_m + τ_e = g(q) - Jᵀ F_E; and the EE wrench estimated
  from the F/T sensor, w_ft, against w_e (in the TCP frame).
- **Fig. 9, fast elbow motion with 1 kg at the hand** (§IV-B). The elbow alone swings, q4 = c + A
  sin(ω t), at peak speeds of 90 and 180 deg/s. τ_ft uses the static information only (the sub-chains
  between the sensor and the shoulder and elbow joints stand still, so it needs none); τ_m + τ_e
  uses the model's inverse dynamics at q̇, q̈ differentiated from the encoders (``DifferentiateLog``),
  plus Jᵀ of the weight's wrench as the EE sensor measures it. Reported: RMS error per joint and speed.
- **Observability** (§I, §IV-C): at the Fig. 8 pose the four joint torque sensors see a rank-4 map
  of the six EE wrench components, the F/T sensor all six; a pure force is hidden from the joint
  sensors as the elbow straightens.

Every error source is fixed here, before any run, with its reasoning (``ICubStudyConfig``), and can
be switched off one at a time (``sources``), so that each figure's difference from the paper is
attributed to a source, not guessed.

Examples:
    >>> from basesense.diagrams.studies.icub_arm import ICubStudyConfig, RunICubStudy
    >>> m = RunICubStudy(ICubStudyConfig(push_duration=2.0, motion_duration=1.5, calibration_poses=4))
    >>> sorted(m)  # doctest: +NORMALIZE_WHITESPACE
    ['config', 'fig10_ee_wrench', 'fig7c_calibration', 'fig8_joint_torques', 'fig9_elbow_motion', 'observability',
     'paper']
"""

import copy
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from basesense.diagrams.analysis.configs import DumpConfig
from basesense.diagrams.analysis.json_output import StrictJson
from basesense.diagrams.analysis.registry import ScenarioSpec
from basesense.diagrams.analysis.sweep import RunSweep, StudyExecutor, SweepExecution, SweepSpec
from basesense.diagrams.scenarios.static import DEFAULT_GAINS
from basesense.plants.applied_wrench import WrenchOnBody
from basesense.plants.arm_specs import arm_spec
from basesense.plants.station import MakeStation, StationConfig, ToolConfig
from basesense.plants.validation import ConfigError, check_duration, check_scalar, check_vector, field_prefix, show
from basesense.systems.arm_model import ArmModel
from basesense.systems.chain_sensor_estimator import FromChainSensor
from basesense.systems.encoder_differentiator import DifferentiateLog
from basesense.systems.joint_torque_sensors import CalibrateJointTorqueSensors
from basesense.systems.observability import EEWrenchObservability, MeasurementMap
from basesense.systems.strain_gauge_bridges import ICUB_SHOULDER_AND_ELBOW as BRIDGES

#: The joints with a torque sensor on the paper's arm (three at the shoulder, the elbow).
SENSED = (1, 2, 3, 4)
#: Those with strain gauges of their own (§II-B): the shoulder pitch and roll, the elbow. The shoulder yaw's
#: torque is read from the F/T sensor itself, eq. (6), its axis parallel to the sensor's z axis.
STRAIN_GAUGED = (1, 2, 4)
#: The error sources ``ICubStudyConfig.sources`` may list.
SOURCES = ("ft_noise", "ee_noise", "joint_sensor_noise", "model", "delay", "encoders")
#: Fig. 9's errors are read from this time of each swing on [s]: its amplitude ramps up over the first second, and
#: the encoder differentiator settles in the half second after.
MOTION_SETTLE_S = 1.5
#: The paper's figures (iCub paper Figs. 7c, 8, 9, 10).
PAPER = {
    "fig7c_max_difference_Nm": 0.1,
    "fig8_ft_mean_Nm": [0.127, -0.049, -0.002, -0.032],
    "fig8_ft_std_Nm": [0.186, 0.131, 0.013, 0.042],
    "fig8_model_mean_Nm": [0.075, -0.098, -0.006, 0.006],
    "fig8_model_std_Nm": [0.191, 0.173, 0.020, 0.032],
    "fig8_bound_Nm": 0.2,
    "fig10_mean": [0.181, -0.465, -0.154, -0.079, -0.024, -0.024],
    "fig10_std": [0.384, 0.426, 0.469, 0.149, 0.048, 0.059],
    "fig10_max_force_N": 0.48,
    "fig10_max_moment_Nm": 0.16,
    "fig9_speeds_deg_s": [90.0, 180.0],
}
STAND = "ideal"
GRAVITY_W = np.array([0.0, 0.0, -9.81])


@dataclass
class ICubStudyConfig:
    """The experiments and their error sources (SI units; each [EST] or [PUB] with its reasoning).

    Attributes:
        pose: The Fig. 8 pose [rad]: the upper arm forward and out, the elbow bent to 69 deg [EST: a
            pose where every sensed joint carries gravity].
        time_step: Plant step and the joint sensors' rate [s], [PUB: §V, the torque sensors on the CAN
            bus every millisecond].
        estimate_period: The observer's period, and its latency [s], [PUB: §II-D, about ten milliseconds].
        ft_force_noise, ft_torque_noise: The arm's F/T sensor, white, per axis [N, N·m], [EST: a 16-bit
            ADC over ±100 N and ±3 N·m resolves 3 mN and 0.1 mN·m; strain-gauge bridges of this size
            show 0.05-0.1 N and 2-5 mN·m noise].
        ee_force_noise, ee_torque_noise: The EE F/T sensor of Fig. 6e [N, N·m], [EST: the same class].
        joint_sensor_noise: Each sensorised part's torque as its half-bridges read it, white [N·m], [PUB: §III-A,
            "about 0.02 Nm"], split evenly over a part's bridges (each of two: 0.02/√2 of the part's torque); the
            shoulder pitch's reading, the shaft's less the roll's (eq. 8), carries both: √2 x this.
        joint_sensor_gain_spread, joint_sensor_offset_spread: Each half-bridge's raw gain and offset before
            calibration, uniform ± these [-, N·m], [EST: what calibration must remove; any values do; the paper's
            "small mismatch in sensitivity due to the manual gluing" of a joint's two bridges among them].
        model_mass_error, model_com_error: The estimator model's link mass (relative) and COM (m)
            errors, uniform ± these [EST: a CAD model against the built arm, cables and covers
            missing: 10 % and 5 mm].
        encoder_counts: Counts per joint revolution of the encoders the observer differentiates
            [EST: 1024-line motor encoders, x4, through 100:1 gears].
        differentiator_hz: Bandwidth of the encoder differentiator [Hz], [EST: the project's default].
        push_force, push_moment: RMS of each component of the pushing wrench [N, N·m], [EST: a person
            pushing a 2.6 kg arm's hand].
        push_band_hz: Frequency band of the push [Hz], [EST: hand motion, 0.1-1 Hz].
        push_duration: Length of the Fig. 8 experiment [s] (1 s to ``MAX_SIMULATED_TIME``, 3600 s).
        payload: The weight at the hand in Fig. 9 [kg], [PUB: 1 kg].
        elbow_center, elbow_amplitude: The elbow's swing [rad], [EST: within its 15-106 deg range].
        elbow_speeds_deg_s: Peak elbow speeds [deg/s], [PUB: 90 and 180].
        motion_duration: Length of each Fig. 9 run [s] (``MOTION_SETTLE_S``, 1.5 s, to ``MAX_SIMULATED_TIME``, 3600 s).
        calibration_poses: Static poses per weight in the calibration (Fig. 7c).
        calibration_weights: The known weights of method A [kg], [EST: the paper's are not given].
        settle: Time each calibration pose settles before its 0.2 s average [s].
        sources: The error sources switched on (``SOURCES``); the rest are off.
        seed: Seeds the noise, the sensors' raw gains, the model's errors and the push.
        execution: Where the attribution's runs go (``AttributeSources``, ``basesense icub --attribute``): a local
            process pool, or a Dask cluster (``SweepExecution``); the study's own run is one process.
        attribute: The report also runs each error source alone (``AttributeSources``: 7 more runs, in
            ``attribution/``).
    """

    pose: list[float] = field(default_factory=lambda: [-0.5, 0.6, 0.3, 1.2, 0.0, -0.3])
    time_step: float = 1e-3
    estimate_period: float = 1e-2
    ft_force_noise: float = 0.1
    ft_torque_noise: float = 0.005
    ee_force_noise: float = 0.1
    ee_torque_noise: float = 0.005
    joint_sensor_noise: float = 0.02
    joint_sensor_gain_spread: float = 0.2
    joint_sensor_offset_spread: float = 0.5
    model_mass_error: float = 0.1
    model_com_error: float = 0.005
    encoder_counts: int = 409600
    differentiator_hz: float = 20.0
    push_force: float = 3.0
    push_moment: float = 0.15
    push_band_hz: list[float] = field(default_factory=lambda: [0.1, 1.0])
    push_duration: float = 20.0
    payload: float = 1.0
    elbow_center: float = 1.0
    elbow_amplitude: float = 0.5
    elbow_speeds_deg_s: list[float] = field(default_factory=lambda: [90.0, 180.0])
    motion_duration: float = 6.0
    calibration_poses: int = 12
    calibration_weights: list[float] = field(default_factory=lambda: [0.0, 0.5, 1.0])
    settle: float = 0.8
    sources: list[str] = field(default_factory=lambda: list(SOURCES))
    seed: int = 0
    execution: SweepExecution = field(default_factory=SweepExecution)
    attribute: bool = False

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field, before any simulation."""
        try:
            StationConfig(arm="icub", mount=STAND, q0=list(check_vector("pose", self.pose, size=6))).validate()
        except ConfigError as e:  # the pose is the station's q0: say so under its own name
            if e.field != "q0":
                raise
            raise ConfigError(f"pose: {e.reason}", field="pose") from None
        check_scalar("time_step", self.time_step, positive=True)
        if not 0 < check_scalar("estimate_period", self.estimate_period, positive=True) <= 0.1:
            raise ConfigError(f"estimate_period: {show(self.estimate_period)} s must lie in (0, 0.1]")
        if self.time_step > self.estimate_period:
            raise ConfigError(
                f"time_step: {show(self.time_step)} s is longer than estimate_period {show(self.estimate_period)} s "
                "(the plant steps at least once an estimate)"
            )
        if abs(self.estimate_period / self.time_step - round(self.estimate_period / self.time_step)) > 1e-9:
            raise ConfigError(
                f"estimate_period: {show(self.estimate_period)} s must be a whole number of time_step "
                f"({show(self.time_step)} s)"
            )
        for name in (
            "ft_force_noise",
            "ft_torque_noise",
            "ee_force_noise",
            "ee_torque_noise",
            "joint_sensor_noise",
            "joint_sensor_offset_spread",
            "model_com_error",
            "push_force",
            "push_moment",
        ):
            check_scalar(name, getattr(self, name), nonnegative=True)
        if not 0 <= check_scalar("joint_sensor_gain_spread", self.joint_sensor_gain_spread) < 0.9:
            raise ConfigError(f"joint_sensor_gain_spread: {show(self.joint_sensor_gain_spread)} must lie in [0, 0.9)")
        if not 0 <= check_scalar("model_mass_error", self.model_mass_error) < 1:
            raise ConfigError(f"model_mass_error: {show(self.model_mass_error)} must lie in [0, 1)")
        if int(self.encoder_counts) != self.encoder_counts or self.encoder_counts < 16:
            raise ConfigError(f"encoder_counts: {show(self.encoder_counts)} must be a whole number >= 16")
        check_scalar("differentiator_hz", self.differentiator_hz, positive=True)
        if 2 * np.pi * self.differentiator_hz * self.time_step > 0.5:
            raise ConfigError("differentiator_hz: too close to the sampling rate (2π f h > 0.5)")
        lo, hi = check_vector("push_band_hz", self.push_band_hz, size=2, positive=True)
        if lo >= hi or hi >= 0.5 / self.estimate_period:
            raise ConfigError(
                f"push_band_hz: [{lo:g}, {hi:g}] must rise and stay below the observer's Nyquist "
                f"frequency {0.5 / self.estimate_period:g} Hz"
            )
        for name in ("push_duration", "motion_duration"):
            if check_duration(name, getattr(self, name)) < 1.0:
                raise ConfigError(f"{name}: {show(getattr(self, name))} s is too short; give 1 s or more")
        if self.motion_duration < MOTION_SETTLE_S:
            raise ConfigError(
                f"motion_duration: {show(self.motion_duration)} s leaves no sample to score: the swing ramps up over "
                f"1 s and Fig. 9's errors are read after {MOTION_SETTLE_S:g} s"
            )
        check_scalar("payload", self.payload, nonnegative=True)
        spec = arm_spec("icub")
        elbow = spec.joints[3]
        a = check_scalar("elbow_amplitude", self.elbow_amplitude, positive=True)
        c = check_scalar("elbow_center", self.elbow_center)
        if c - a < elbow.lower or c + a > elbow.upper:
            raise ConfigError(
                f"elbow_center, elbow_amplitude: the swing [{np.degrees(c - a):.1f}, "
                f"{np.degrees(c + a):.1f}] deg leaves the elbow's limits [{np.degrees(elbow.lower):.1f},"
                f" {np.degrees(elbow.upper):.1f}] deg"
            )
        speeds = np.atleast_1d(np.asarray(self.elbow_speeds_deg_s, float))
        if speeds.size == 0 or not np.all(np.isfinite(speeds)) or np.any(speeds <= 0):
            raise ConfigError(f"elbow_speeds_deg_s: {show(self.elbow_speeds_deg_s)} must be positive speeds")
        if np.any(np.radians(speeds) > elbow.velocity):
            raise ConfigError(
                f"elbow_speeds_deg_s: above the elbow's speed limit {np.degrees(elbow.velocity):.0f} deg/s"
            )
        if int(self.calibration_poses) != self.calibration_poses or self.calibration_poses < 2:
            raise ConfigError(f"calibration_poses: {show(self.calibration_poses)} must be a whole number >= 2")
        w = np.atleast_1d(np.asarray(self.calibration_weights, float))
        if w.size < 2 or not np.all(np.isfinite(w)) or np.any(w < 0):
            raise ConfigError(f"calibration_weights: {show(self.calibration_weights)} needs two or more weights >= 0")
        check_scalar("settle", self.settle, positive=True)
        for s in self.sources:
            if s not in SOURCES:
                raise ConfigError(f"sources: '{s}' is not one of {', '.join(SOURCES)}")
        check_scalar("seed", self.seed, nonnegative=True)
        with field_prefix("execution."):
            self.execution.validate()

    def on(self, source: str) -> bool:
        """Whether error ``source`` is switched on."""
        return source in self.sources


# --------------------------------------------------------------------------------------------- simulation


def _simulate(config: ICubStudyConfig, q_traj, duration: float, payload: float = 0.0, wrench=None) -> dict:
    """The arm under joint PD following ``q_traj`` (a PiecewisePolynomial of q [rad]), with ``payload`` [kg] at the
    TCP and ``wrench`` (a PiecewisePolynomial of F_E_W [τ; f] at the TCP in W) on the hand. Logs every time step:
    t [s], joint state, true joint torques [N·m], the F/T sensor's true reading [τ; f]."""
    kp, kd = DEFAULT_GAINS["icub"]
    q0 = q_traj.value(0.0).ravel()
    station = MakeStation(
        StationConfig(
            arm="icub",
            mount=STAND,
            q0=[float(v) for v in q0],
            time_step=config.time_step,
            actuation="builtin_pd",
            builtin_pd_kp=kp,
            builtin_pd_kd=kd,
            tool=ToolConfig(mass=payload, radius=0.04) if payload > 0 else ToolConfig(),
        )
    )
    b = DiagramBuilder()
    sd = b.AddNamedSystem("station", station.diagram)
    ref = b.AddSystem(TrajectorySource(q_traj, output_derivative_order=1))
    split = b.AddSystem(Demultiplexer([6, 6]))
    b.Connect(ref.get_output_port(), split.get_input_port())
    b.Connect(split.get_output_port(0), sd.GetInputPort("desired_position"))
    b.Connect(split.get_output_port(1), sd.GetInputPort("desired_velocity"))
    if wrench is not None:
        tcp = station.tcp_frame
        push = b.AddSystem(WrenchOnBody(tcp.body().index(), tcp.GetFixedPoseInBodyFrame().translation()))
        source = b.AddSystem(TrajectorySource(wrench))
        b.Connect(source.get_output_port(), push.GetInputPort("F_W"))
        b.Connect(push.GetOutputPort("spatial_forces"), sd.GetInputPort("applied_spatial_force"))
    names = ("joint_state", "true_joint_torque", "true_chain_sensor_wrench")
    loggers = {n: LogVectorOutput(sd.GetOutputPort(n), b, publish_period=config.time_step) for n in names}
    diagram = b.Build()
    sim = Simulator(diagram)
    station.SetInitialState(sim.get_mutable_context())
    sim.AdvanceTo(duration)
    ctx = sim.get_context()
    logs = {n: lg.FindLog(ctx).data() for n, lg in loggers.items()}
    logs["t"] = loggers["joint_state"].FindLog(ctx).sample_times()
    if not all(np.all(np.isfinite(x)) for x in logs.values()):
        raise FloatingPointError("icub study: the simulation diverged (a log holds NaN or inf)")
    return logs


def _smooth_push(config: ICubStudyConfig, rng, duration: float) -> PiecewisePolynomial:
    """A smooth random wrench at the TCP in W, band-limited to ``push_band_hz``, each component with the RMS of
    ``push_moment`` (moments) or ``push_force`` (forces), ramped in over the first and out over the last second."""
    t = np.arange(0.0, duration + 1e-9, 0.02)
    lo, hi = config.push_band_hz
    freqs = np.linspace(lo, hi, 12)
    F = np.zeros((6, t.size))
    for i in range(6):
        phases = rng.uniform(0, 2 * np.pi, freqs.size)
        x = np.sin(2 * np.pi * freqs[:, None] * t[None, :] + phases[:, None]).sum(axis=0)
        F[i] = x / np.sqrt(np.mean(x**2)) * (config.push_moment if i < 3 else config.push_force)
    ramp = np.clip(np.minimum(t, duration - t), 0.0, 1.0)
    return PiecewisePolynomial.CubicShapePreserving(t, F * ramp, zero_end_point_derivatives=True)


# --------------------------------------------------------------------------------------------- measurement


class _Instruments:
    """The sensors and the estimator's model of one study, seeded once."""

    def __init__(self, config: ICubStudyConfig):
        self.config = config
        self.rng = np.random.default_rng([int(config.seed), 2011])
        g, o = config.joint_sensor_gain_spread, config.joint_sensor_offset_spread
        n = len(BRIDGES.channels)
        self.raw_gain = 1.0 + self.rng.uniform(-g, g, n)
        self.raw_offset = self.rng.uniform(-o, o, n)
        on = config.on("model")
        self.model = ArmModel(
            "icub",
            mass_error=config.model_mass_error if on else 0.0,
            com_error=config.model_com_error if on else 0.0,
            seed=config.seed,
        )
        self.truth_model = ArmModel("icub")  # for the EE sensor's own kinematics (a real sensor needs none)
        self.spec = arm_spec("icub")

    def noise(self, source: str, sigma, shape) -> np.ndarray:
        sigma = np.asarray(sigma, float).reshape(-1, *([1] * (len(shape) - 1)))  # per row
        return self.rng.normal(0.0, 1.0, shape) * sigma if self.config.on(source) else np.zeros(shape)

    def ft_reading(self, F_S: np.ndarray) -> np.ndarray:
        """The arm's F/T sensor (6 x N) [τ; f]."""
        c = self.config
        return F_S + self.noise("ft_noise", [c.ft_torque_noise] * 3 + [c.ft_force_noise] * 3, F_S.shape)

    def raw_joint_sensors(self, tau: np.ndarray) -> np.ndarray:
        """The raw half-bridge channels (5 x N, ``BRIDGES.channels``) from the transmitted torques (6 x N)."""
        r = BRIDGES.channel_torques(tau[[j - 1 for j in STRAIN_GAUGED]])
        sigma = self.config.joint_sensor_noise * np.sqrt([c.share for c in BRIDGES.channels])  # referred to torque
        return (
            self.raw_gain[:, None] * (r + self.noise("joint_sensor_noise", sigma, r.shape)) + self.raw_offset[:, None]
        )

    def joint_sensors(self, cal, tau: np.ndarray, F_S: np.ndarray, q: np.ndarray) -> np.ndarray:
        """τ_j (4 x N): the calibrated half-bridges combined by eqs. 5, 7, 8, and the shoulder yaw from the F/T
        reading F_S (eq. 6: its moment about the yaw axis, no model terms) at the encoder angles q."""
        out = np.empty((4, tau.shape[1]))
        out[[j - 1 for j in STRAIN_GAUGED]] = BRIDGES.joint_torques(cal.apply(self.raw_joint_sensors(tau).T).T)
        out[2] = [_moment_about_joint(self.model, 3, q[:, k], F_S[:, k]) for k in range(tau.shape[1])]
        return out

    def encoders(self, q: np.ndarray) -> np.ndarray:
        if not self.config.on("encoders"):
            return q
        quantum = 2 * np.pi / self.config.encoder_counts
        return np.round(q / quantum) * quantum


def _moment_about_joint(model: ArmModel, j: int, q, F_S_L) -> float:
    """The moment about joint j's axis [N·m] of the F/T reading F_S [τ; f] (at the sensor frame, in it), pose q."""
    model.set_q(q)
    sensor = model.plant.GetBodyByName(arm_spec(model.arm).ft_sensor, model.instance)
    X = sensor.EvalPoseInWorld(model.context)
    R, p = X.rotation().matrix(), X.translation()
    tau, f = R @ F_S_L[:3], R @ F_S_L[3:]
    axis, origin = model.joint_axis_W(j)
    return float(axis @ (tau + np.cross(p - origin, f)))


def _observer_samples(config: ICubStudyConfig, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(instants k, the samples their estimates use): every estimate_period, from data one period old (delay on)."""
    step = int(round(config.estimate_period / config.time_step))
    lag = step if config.on("delay") else 0
    k = np.arange(lag + step, n, step)
    return k, k - lag


def _ee_sensor(inst: _Instruments, F: np.ndarray) -> np.ndarray:
    """The EE F/T sensor reading the environment's wrench on the hand F_E [τ; f] at the TCP in W (6 x N)."""
    c = inst.config
    return F + inst.noise("ee_noise", [c.ee_torque_noise] * 3 + [c.ee_force_noise] * 3, F.shape)


def _payload_wrench(inst: _Instruments, logs: dict, payload: float) -> np.ndarray:
    """The weight's wrench on the hand (6 x N) [τ; f] at the TCP in W, from the true motion: m (g - a_c) at its
    COM, plus the sphere's I α (what an EE sensor under it reads)."""
    model, h = inst.truth_model, logs["t"][1] - logs["t"][0]
    x = logs["joint_state"]
    vdot = np.gradient(x[6:], h, axis=1)
    tool = ToolConfig(mass=payload, radius=0.04)
    inertia = 0.4 * payload * tool.radius**2  # a solid sphere about its centre [kg·m²]
    p_Ec = np.asarray(tool.p_TcpToolcm, float)  # the weight's COM in the TCP frame
    out = np.zeros((6, x.shape[1]))
    plant, ctx = model.plant, model.context
    for k in range(x.shape[1]):
        model.set_state(x[:6, k], x[6:, k])
        X_WE = plant.CalcRelativeTransform(ctx, plant.world_frame(), model.tcp)
        p_c = X_WE.multiply(p_Ec)
        W = plant.world_frame()
        J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, model.tcp, p_Ec, W, W)
        Jdot_v = plant.CalcBiasSpatialAcceleration(ctx, JacobianWrtVariable.kV, model.tcp, p_Ec, W, W).get_coeffs()
        A = J @ vdot[:, k] + Jdot_v  # [α; a_c]
        f = payload * (GRAVITY_W - A[3:])
        tau_c = -inertia * A[:3]
        p_E = X_WE.translation()
        out[:, k] = np.concatenate([tau_c + np.cross(p_c - p_E, f), f])
    return out


def _model_torques(model: ArmModel, q, v, vdot, F_E) -> np.ndarray:
    """τ_m + τ_e: the model's inverse dynamics of the links (gravity only when v, vdot are None) less Jᵀ F_E [N·m]."""
    tau_m = model.inverse_dynamics(q, v, vdot)[1]
    model.set_q(q)
    return tau_m - model.jacobian().T @ F_E


def _to_tcp_frame(model: ArmModel, q, F_W) -> np.ndarray:
    model.set_q(q)
    R = model.plant.CalcRelativeTransform(model.context, model.plant.world_frame(), model.tcp).rotation().matrix()
    return np.concatenate([R.T @ F_W[:3], R.T @ F_W[3:]])


# --------------------------------------------------------------------------------------------- experiments


def _calibration(config: ICubStudyConfig, inst: _Instruments) -> tuple[dict, object]:
    """Fig. 7c: methods A (known torques, with weights) and B (F/T estimates, no weight). Returns (metrics, cal A)."""
    rng = np.random.default_rng([int(config.seed), 7])
    spec = inst.spec
    lo = np.array([max(j.lower, -1.2) for j in spec.joints])
    hi = np.array([min(j.upper, 1.5) for j in spec.joints])
    lo[3], hi[3] = max(lo[3], 0.4), min(hi[3], 1.6)
    poses = rng.uniform(lo, hi, (int(config.calibration_poses), 6))
    n_settle = int(round(config.settle / config.time_step))
    n_avg = int(round(0.2 / config.time_step))
    readings = {w: [] for w in config.calibration_weights}
    truth, ft_estimate = {w: [] for w in config.calibration_weights}, []
    for w in config.calibration_weights:
        for q in poses:
            traj = PiecewisePolynomial.ZeroOrderHold([0.0, 1.0], np.column_stack([q, q]))
            logs = _simulate(config, traj, config.settle + 0.2, payload=w)
            window = slice(n_settle, n_settle + n_avg)
            readings[w].append(inst.raw_joint_sensors(logs["true_joint_torque"][:, window]).mean(axis=1))
            truth[w].append(logs["true_joint_torque"][[j - 1 for j in STRAIN_GAUGED], window].mean(axis=1))
            if w == 0.0:
                F_S = inst.ft_reading(logs["true_chain_sensor_wrench"][:, window]).mean(axis=1)
                q_enc = inst.encoders(logs["joint_state"][:6, window]).mean(axis=1)
                tau_ft = FromChainSensor(inst.model, spec.ft_sensor, q_enc, F_S)[0]
                ft_estimate.append(tau_ft[[j - 1 for j in STRAIN_GAUGED]])
    s_all = np.vstack([np.array(readings[w]) for w in config.calibration_weights])
    known = np.vstack([np.array(truth[w]) for w in config.calibration_weights])  # the sensed joints' torques
    # Each half-bridge is fitted against its share of its part's torque, formed from the joints' (eq. 4's coupling)
    cal_A = CalibrateJointTorqueSensors(s_all, BRIDGES.channel_torques(known.T).T)

    def joints(cal) -> np.ndarray:  # every calibration pose's joint torques through ``cal`` (N x 3)
        return BRIDGES.joint_torques(cal.apply(s_all).T).T

    metrics = {
        "method_A_gain_error": (cal_A.gains / inst.raw_gain - 1).tolist(),
        "method_A_rms_residual_Nm": cal_A.rms_residual.tolist(),
    }
    if 0.0 in readings:
        cal_B = CalibrateJointTorqueSensors(np.array(readings[0.0]), BRIDGES.channel_torques(np.array(ft_estimate).T).T)
        diff = np.abs(joints(cal_A) - joints(cal_B))
        metrics.update(
            {
                "method_B_gain_error": (cal_B.gains / inst.raw_gain - 1).tolist(),
                "method_B_rms_residual_Nm": cal_B.rms_residual.tolist(),
                "max_difference_Nm": diff.max(axis=0).tolist(),
                "range_A_Nm": np.ptp(known, axis=0).tolist(),
                "range_B_Nm": np.ptp(np.array(ft_estimate), axis=0).tolist(),
            }
        )
    else:
        metrics["max_difference_Nm"] = None  # method B needs the poses without a weight
    return metrics, cal_A


def _pushed_arm(config: ICubStudyConfig, inst: _Instruments, cal_A) -> tuple[dict, dict]:
    """Figs. 8 and 10: the arm held at ``pose`` while a hand pushes it."""
    q0 = np.asarray(config.pose, float)
    rng = np.random.default_rng([int(config.seed), 8])
    push = _smooth_push(config, rng, config.push_duration)
    hold = PiecewisePolynomial.ZeroOrderHold([0.0, 1.0], np.column_stack([q0, q0]))
    logs = _simulate(config, hold, config.push_duration, wrench=push)
    F_push = np.column_stack([push.value(t).ravel() for t in logs["t"]])
    w_e = _ee_sensor(inst, F_push)
    F_S = inst.ft_reading(logs["true_chain_sensor_wrench"])
    q = inst.encoders(logs["joint_state"][:6])
    tau_j = inst.joint_sensors(cal_A, logs["true_joint_torque"], F_S, q)
    k, d = _observer_samples(config, logs["t"].size)
    keep = logs["t"][k] >= 1.0  # past the settling of the hold
    k, d = k[keep], d[keep]
    err_ft, err_model, err_w = [], [], []
    for ki, di in zip(k, d, strict=True):
        tau_ft, w_ft = FromChainSensor(inst.model, inst.spec.ft_sensor, q[:, di], F_S[:, di])
        err_ft.append(tau_j[:, ki] - tau_ft[:4])
        err_model.append(tau_j[:, ki] - _model_torques(inst.model, q[:, di], None, None, w_e[:, di])[:4])
        err_w.append(_to_tcp_frame(inst.model, q[:, di], w_e[:, ki] - w_ft))
    err_ft, err_model, err_w = np.array(err_ft), np.array(err_model), np.array(err_w)
    fig8 = {
        "ft_mean_Nm": err_ft.mean(axis=0).tolist(),
        "ft_std_Nm": err_ft.std(axis=0).tolist(),
        "model_mean_Nm": err_model.mean(axis=0).tolist(),
        "model_std_Nm": err_model.std(axis=0).tolist(),
        "ft_max_abs_Nm": np.abs(err_ft).max(axis=0).tolist(),
        "torque_range_Nm": np.ptp(tau_j[:, k], axis=1).tolist(),
        "torque_std_Nm": tau_j[:, k].std(axis=1).tolist(),  # what the push loads each joint with
        "samples": int(k.size),
    }
    fig10 = {
        "mean": err_w.mean(axis=0).tolist(),
        "std": err_w.std(axis=0).tolist(),
        "max_force_N": float(np.max(np.abs(err_w[:, 3:].mean(axis=0)) + err_w[:, 3:].std(axis=0))),  # |E| + σ
        "max_moment_Nm": float(np.max(np.abs(err_w[:, :3].mean(axis=0)) + err_w[:, :3].std(axis=0))),
        "push_rms": np.sqrt(np.mean(F_push[:, k] ** 2, axis=1)).tolist(),
    }
    return fig8, fig10


def _elbow_motion(config: ICubStudyConfig, inst: _Instruments, cal_A) -> dict:
    """Fig. 9: the elbow swings at each peak speed with the payload at the hand."""
    q0 = np.asarray(config.pose, float).copy()
    q0[3] = config.elbow_center
    out = {}
    for speed in config.elbow_speeds_deg_s:
        w = np.radians(speed) / config.elbow_amplitude
        t = np.arange(0.0, config.motion_duration + 1e-9, 0.005)
        ramp = np.clip(t / 1.0, 0.0, 1.0)  # the swing grows over the first second: no step in speed
        Q = np.tile(q0[:, None], (1, t.size))
        Q[3] += config.elbow_amplitude * ramp * np.sin(w * t)
        traj = PiecewisePolynomial.CubicShapePreserving(t, Q, zero_end_point_derivatives=True)
        logs = _simulate(config, traj, config.motion_duration, payload=config.payload)
        w_e = _ee_sensor(inst, _payload_wrench(inst, logs, config.payload))
        F_S = inst.ft_reading(logs["true_chain_sensor_wrench"])
        q = inst.encoders(logs["joint_state"][:6])
        tau_j = inst.joint_sensors(cal_A, logs["true_joint_torque"], F_S, q)
        V, A = DifferentiateLog(q, config.time_step, config.differentiator_hz)
        k, d = _observer_samples(config, logs["t"].size)
        keep = logs["t"][k] >= MOTION_SETTLE_S
        k, d = k[keep], d[keep]
        e_static, e_dyn_ft, e_model = [], [], []
        for ki, di in zip(k, d, strict=True):
            sensor = inst.spec.ft_sensor
            e_static.append(tau_j[:, ki] - FromChainSensor(inst.model, sensor, q[:, di], F_S[:, di])[0][:4])
            e_dyn_ft.append(
                tau_j[:, ki]
                - FromChainSensor(inst.model, sensor, q[:, di], F_S[:, di], v=V[:, di], vdot=A[:, di])[0][:4]
            )
            e_model.append(tau_j[:, ki] - _model_torques(inst.model, q[:, di], V[:, di], A[:, di], w_e[:, di])[:4])
        rms = lambda e: np.sqrt(np.mean(np.array(e) ** 2, axis=0)).tolist()  # noqa: E731
        v_true = logs["joint_state"][9, k]
        out[f"{speed:g}"] = {
            "ft_static_rms_Nm": rms(e_static),
            "ft_dynamic_rms_Nm": rms(e_dyn_ft),
            "model_rms_Nm": rms(e_model),
            "peak_speed_deg_s": float(np.degrees(np.max(np.abs(v_true)))),
            "peak_acceleration_rad_s2": float(np.max(np.abs(np.gradient(logs["joint_state"][9], config.time_step)))),
            "elbow_torque_range_Nm": float(np.ptp(tau_j[3, k])),
        }
    return out


def _observability(config: ICubStudyConfig) -> dict:
    """Ranks at the Fig. 8 pose, and the smallest singular value of the pure-force map as the elbow straightens."""
    model = ArmModel("icub")
    q = np.asarray(config.pose, float)
    joints = EEWrenchObservability("joint_torques", model, q, joints=list(SENSED))
    ft = EEWrenchObservability("in_chain", model, q, link="upper_arm")
    sweep = []
    for elbow_deg in np.arange(90.0, -0.1, -5.0):
        qq = q.copy()
        qq[3] = np.radians(elbow_deg)
        A = MeasurementMap("joint_torques", model, qq, joints=list(SENSED))[:, 3:]  # pure forces at the TCP
        sweep.append(
            {"elbow_deg": float(elbow_deg), "sigma_min_force_m": float(np.linalg.svd(A, compute_uv=False)[-1])}
        )
    return {
        "joint_sensors_rank": joints.rank,
        "ft_rank": ft.rank,
        "joint_sensors_unobservable": joints.unobservable.tolist(),
        "pure_force_sweep": sweep,
    }


def RunICubStudy(config: ICubStudyConfig) -> dict:
    """Runs the calibration, the pushed arm, the elbow motion and the observability; JSON-ready metrics.

    Raises:
        ConfigError: a bad field, before any simulation.
        FloatingPointError: a simulation diverged.
    """
    config.validate()
    inst = _Instruments(config)
    fig7c, cal_A = _calibration(config, inst)
    fig8, fig10 = _pushed_arm(config, inst, cal_A)
    fig9 = _elbow_motion(config, inst, cal_A)
    return {
        "config": asdict(config),
        "paper": PAPER,
        "fig7c_calibration": fig7c,
        "fig8_joint_torques": fig8,
        "fig10_ee_wrench": fig10,
        "fig9_elbow_motion": fig9,
        "observability": _observability(config),
    }


def _row(values, fmt="{:+.3f}") -> str:
    return " | ".join(fmt.format(v) for v in values)


def PaperFig10Largest(paper: dict = PAPER) -> tuple[float, float]:
    """The largest |E| + σ of the paper's own Fig. 10 table (forces [N], moments [N·m]): the measure our
    ``fig10_ee_wrench`` reports, for a like-for-like comparison (the text's "max error" is another figure).

    Examples:
        >>> from basesense.diagrams.studies.icub_arm import PaperFig10Largest
        >>> [round(x, 3) for x in PaperFig10Largest()]
        [0.891, 0.228]
    """
    e = np.abs(paper["fig10_mean"]) + np.asarray(paper["fig10_std"])  # F1-F3, then μ1-μ3
    return float(e[:3].max()), float(e[3:].max())


def ICubMarkdown(metrics: dict) -> str:
    """The study's tables, ours beside the paper's (markdown)."""
    p, f8, f10, f7 = (
        metrics["paper"],
        metrics["fig8_joint_torques"],
        metrics["fig10_ee_wrench"],
        metrics["fig7c_calibration"],
    )
    paper_force, paper_moment = PaperFig10Largest(p)
    lines = [
        "### iCub arm: joint torques from the proximal F/T sensor (iCub paper Figs. 7c-10)",
        "",
        f"Error sources on: {', '.join(metrics['config']['sources']) or 'none'}.",
        "",
        "**Fig. 8** (pushed arm held in place), per joint 0-3 (shoulder pitch, roll, yaw, elbow) [N·m]:",
        "",
        "| | joint 0 | joint 1 | joint 2 | joint 3 |",
        "|---|---|---|---|---|",
        f"| E(τ_j − τ_ft), ours | {_row(f8['ft_mean_Nm'])} |",
        f"| paper | {_row(p['fig8_ft_mean_Nm'])} |",
        f"| σ(τ_j − τ_ft), ours | {_row(f8['ft_std_Nm'], '{:.3f}')} |",
        f"| paper | {_row(p['fig8_ft_std_Nm'], '{:.3f}')} |",
        f"| E(τ_j − (τ_m + τ_e)), ours | {_row(f8['model_mean_Nm'])} |",
        f"| paper | {_row(p['fig8_model_mean_Nm'])} |",
        f"| σ(τ_j − (τ_m + τ_e)), ours | {_row(f8['model_std_Nm'], '{:.3f}')} |",
        f"| paper | {_row(p['fig8_model_std_Nm'], '{:.3f}')} |",
        "",
        "**Fig. 10** (EE wrench from the F/T sensor against the EE sensor, TCP frame) [N, N·m]:",
        "",
        "| | F1 | F2 | F3 | μ1 | μ2 | μ3 |",
        "|---|---|---|---|---|---|---|",
        f"| E(w_e − w_ft), ours | {_row(f10['mean'][3:] + f10['mean'][:3])} |",
        f"| paper | {_row(p['fig10_mean'])} |",
        f"| σ(w_e − w_ft), ours | {_row(f10['std'][3:] + f10['std'][:3], '{:.3f}')} |",
        f"| paper | {_row(p['fig10_std'], '{:.3f}')} |",
        "",
        f"Largest |E| + σ: {f10['max_force_N']:.2f} N, {f10['max_moment_Nm']:.3f} N·m; the paper's table by the "
        f'same measure: {paper_force:.2f} N, {paper_moment:.3f} N·m (its text\'s "max error": '
        f"{p['fig10_max_force_N']} N, {p['fig10_max_moment_Nm']} N·m).",
        "",
        "**Fig. 9** (elbow swing, 1 kg at the hand), RMS error, joints 0 / 1 / 2 / 3 [N·m]:",
        "",
        "| peak speed | τ_ft, static information | τ_ft with q̇, q̈ | τ_m + τ_e (q̇, q̈ from the encoders) |",
        "|---|---|---|---|",
    ]
    cell = lambda v: " / ".join(f"{x:.3f}" for x in v)  # noqa: E731
    for speed, m in metrics["fig9_elbow_motion"].items():
        lines.append(
            f"| {speed} deg/s ({m['peak_speed_deg_s']:.0f} reached) | {cell(m['ft_static_rms_Nm'])}"
            f" | {cell(m['ft_dynamic_rms_Nm'])} | {cell(m['model_rms_Nm'])} |"
        )
    if f7.get("max_difference_Nm") is not None:
        lines += [
            "",
            "**Fig. 7c** (joint sensors calibrated with known weights against with the F/T estimates): "
            f"largest difference {_row(f7['max_difference_Nm'], '{:.3f}')} N·m for the shoulder pitch | roll | "
            f"elbow sensors (paper: within "
            f"{p['fig7c_max_difference_Nm']} N·m).",
        ]
    obs = metrics["observability"]
    worst = min(obs["pure_force_sweep"], key=lambda s: s["sigma_min_force_m"])
    lines += [
        "",
        f"**Observability** at the Fig. 8 pose: the four joint torque sensors see rank "
        f"{obs['joint_sensors_rank']} of the six EE wrench components, the F/T sensor rank {obs['ft_rank']}. "
        "Smallest singular value of the joint sensors' pure-force map [m] (the lever arm of the worst-seen "
        "force at the hand) as the elbow straightens: "
        + ", ".join(
            f"{s['elbow_deg']:g} deg: {s['sigma_min_force_m']:.4f}"
            for s in obs["pure_force_sweep"]
            if s["elbow_deg"] % 15 == 0
        )
        + f"; least {worst['sigma_min_force_m']:.4f} m at {worst['elbow_deg']:g} deg (the iCub's elbow stops at "
        "15 deg).",
    ]
    return "\n".join(lines) + "\n"


#: The attribution's figures per run: (its name in ``AttributeSources``' result, the scalar columns that hold it).
ATTRIBUTION_FIGURES = {
    "fig8_ft_std_Nm": tuple(f"fig8_ft_std_joint{j}_Nm" for j in range(4)),
    "fig8_model_std_Nm": tuple(f"fig8_model_std_joint{j}_Nm" for j in range(4)),
    "fig10_max_force_N": ("fig10_max_force_N",),
    "fig10_max_moment_Nm": ("fig10_max_moment_Nm",),
    "fig9_fastest_model_rms_Nm": tuple(f"fig9_fastest_model_rms_joint{j}_Nm" for j in range(4)),
    "fig9_fastest_ft_static_rms_Nm": tuple(f"fig9_fastest_ft_static_rms_joint{j}_Nm" for j in range(4)),
    "fig7c_max_difference_Nm": tuple(f"fig7c_max_difference_sensor{k}_Nm" for k in range(3)),
}


def AttributeSources(config: ICubStudyConfig, out, *, progress: bool = False) -> dict:
    """Each error source of ``config.sources`` alone (the others off), then none: the study's headline figures per
    run, so that a difference from the paper is assigned to a source. The runs are one sweep of this study
    (``out/results.csv``, on ``config.execution``: a local pool or a Dask cluster), every run with ``config.seed``.
    Returns
    {source or "none": figures} (``ATTRIBUTION_FIGURES``: per joint [N·m], Fig. 10's force [N] and moment [N·m]).

    Raises:
        RuntimeError: a run that failed, naming its source.
    """
    config.validate()
    names = [*config.sources, "none"]
    cases = [{"sources": [] if source == "none" else [source]} for source in names]
    execution, base = config.execution, copy.deepcopy(config)
    base.execution = SweepExecution()  # a run's own config: where it runs is not its business
    base.attribute = False
    spec = SweepSpec(scenario="icub_study", cases=cases, base=DumpConfig(base), seed=int(config.seed), common_seed=True)
    with StudyExecutor(execution) as executor:
        rows = RunSweep(spec, out, executor=executor, workers=execution.workers, progress=progress).rows
    result = {}
    for row in sorted(rows, key=lambda r: r["point_id"]):
        source = names[row["point_id"]]
        if row["status"] != "ok":
            raise RuntimeError(f"icub --attribute: the run with {source} alone {row['status']}: {row['message']}")
        figures = {name: [float(row[c]) for c in columns] for name, columns in ATTRIBUTION_FIGURES.items()}
        result[source] = {k: v[0] if len(v) == 1 else v for k, v in figures.items()}
    return result


def AttributionMarkdown(attribution: dict) -> str:
    """The attribution table (markdown): one row per source alone."""
    lines = [
        "| source alone | Fig. 8 σ(τ_j − τ_ft) [N·m] | Fig. 8 σ(τ_j − (τ_m + τ_e)) | Fig. 10 max [N, N·m] | "
        "Fig. 9 fastest, τ_ft static RMS | Fig. 9 fastest, τ_m + τ_e RMS | Fig. 7c max difference |",
        "|---|---|---|---|---|---|---|",
    ]
    cell = lambda v: " / ".join(f"{x:.3f}" for x in v) if v is not None else "-"  # noqa: E731
    for source, f in attribution.items():
        lines.append(
            f"| {source} | {cell(f['fig8_ft_std_Nm'])} | {cell(f['fig8_model_std_Nm'])} | "
            f"{f['fig10_max_force_N']:.2f}, {f['fig10_max_moment_Nm']:.3f} | "
            f"{cell(f['fig9_fastest_ft_static_rms_Nm'])} | {cell(f['fig9_fastest_model_rms_Nm'])} | "
            f"{cell(f['fig7c_max_difference_Nm'])} |"
        )
    return "\n".join(lines) + "\n"


def PlotICub(metrics: dict, path) -> None:
    """Fig. 8's error standard deviations and Fig. 9's RMS errors per joint, ours beside the paper's (PNG)."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(11, 3.6))
    x = np.arange(4)
    f8, p = metrics["fig8_joint_torques"], metrics["paper"]
    for i, (label, values) in enumerate(
        (
            ("σ(τ_j − τ_ft), ours", f8["ft_std_Nm"]),
            ("σ(τ_j − τ_ft), paper", p["fig8_ft_std_Nm"]),
            ("σ(τ_j − (τ_m + τ_e)), ours", f8["model_std_Nm"]),
            ("σ(τ_j − (τ_m + τ_e)), paper", p["fig8_model_std_Nm"]),
        )
    ):
        ax[0].bar(x + 0.2 * i - 0.3, values, 0.2, label=label)
    ax[0].set_xticks(x, ["sh. pitch", "sh. roll", "sh. yaw", "elbow"])
    ax[0].set_ylabel("error standard deviation [N·m]")
    ax[0].set_title("Fig. 8: pushed arm held in place", fontsize=9)
    ax[0].legend(fontsize=7)
    for speed, m in metrics["fig9_elbow_motion"].items():
        ax[1].plot(x, m["model_rms_Nm"], "o-", label=f"τ_m + τ_e, {speed} deg/s")
        ax[1].plot(x, m["ft_static_rms_Nm"], "s--", label=f"τ_ft static, {speed} deg/s")
    ax[1].set_xticks(x, ["sh. pitch", "sh. roll", "sh. yaw", "elbow"])
    ax[1].set_ylabel("RMS error [N·m]")
    ax[1].set_title("Fig. 9: elbow swing, 1 kg at the hand", fontsize=9)
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def WriteICubStudy(config: ICubStudyConfig, out) -> tuple[dict, str]:
    """Runs the study (and, with ``config.attribute``, each error source alone, ``AttributeSources``, its sweep in
    ``out/attribution`` on ``config.execution``) and writes ``metrics.json``, ``report.md`` and ``icub.png`` into
    ``out``; returns (metrics, the report's markdown)."""
    metrics = RunICubStudy(config)
    if config.attribute:
        metrics["attribution"] = AttributeSources(config, Path(out) / "attribution")
    text = ICubReportText(metrics)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(StrictJson(metrics, indent=2))
    (out / "report.md").write_text(text)
    PlotICub(metrics, out / "icub.png")
    return metrics, text


def ICubReportText(metrics: dict) -> str:
    """The study's markdown report of ``RunICubStudy``'s metrics (with the attribution's table where they hold
    one)."""
    text = ICubMarkdown(metrics)
    if "attribution" in metrics:
        text += "\nEach error source alone (joints 0 / 1 / 2 / 3):\n\n" + AttributionMarkdown(metrics["attribution"])
    return text


def _scalars(metrics: dict) -> dict:
    """The study's scalars (``ATTRIBUTION_FIGURES``' columns): Fig. 8's σ(τ_j − τ_ft) and σ(τ_j − (τ_m + τ_e)) per
    joint 0-3 [N·m], Fig. 10's largest |E| + σ [N, N·m], Fig. 9's RMS errors per joint at the fastest swing [N·m],
    Fig. 7c's largest difference per strain-gauge sensor [N·m]."""
    f8, f10, f9 = metrics["fig8_joint_torques"], metrics["fig10_ee_wrench"], metrics["fig9_elbow_motion"]
    fastest = f9[max(f9, key=float)]
    vectors = {
        "fig8_ft_std_Nm": f8["ft_std_Nm"],
        "fig8_model_std_Nm": f8["model_std_Nm"],
        "fig10_max_force_N": [f10["max_force_N"]],
        "fig10_max_moment_Nm": [f10["max_moment_Nm"]],
        "fig9_fastest_model_rms_Nm": fastest["model_rms_Nm"],
        "fig9_fastest_ft_static_rms_Nm": fastest["ft_static_rms_Nm"],
        "fig7c_max_difference_Nm": metrics["fig7c_calibration"]["max_difference_Nm"],
    }
    return {
        column: float(v)
        for name, columns in ATTRIBUTION_FIGURES.items()
        for column, v in zip(columns, vectors[name], strict=True)
    }


def _report(config: ICubStudyConfig, out, *, progress: bool = True, resume: bool = False) -> dict:
    metrics, _ = WriteICubStudy(config, out)
    return {**_scalars(metrics), **metrics}


SPEC = ScenarioSpec(
    name="icub_study",
    description="the iCub arm: joint torques and the EE wrench from the proximal F/T sensor",
    config_type=ICubStudyConfig,
    run=lambda config: _scalars(RunICubStudy(config)),
    operating_point=None,
    units={},
    metrics=tuple(column for columns in ATTRIBUTION_FIGURES.values() for column in columns),
    seed_fields=("seed",),
    report=_report,
    study=True,
    summary=lambda config, metrics: ICubReportText(metrics),
    viewable=False,
)
