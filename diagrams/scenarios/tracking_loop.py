"""The loop every tracking scenario closes, whatever drives the arm: its checks, reference, rest, run and scores.

A tracking scenario is a controller family on this loop: ``tracking.py`` for electric arms (PD, PID,
BSC + PD, open loop; BSC 2000 §3) and ``titan2_tracking.py`` for the hydraulic Titan II (PI, BSC-based
P; BSC 2000 §4). What they share lives here, once: the config checks of the station, the sampling,
the encoders and the base sensor's noise; the triangle and hold references and the Newton solve that
puts the TCP on a circle; the settled rest every run starts from; the simulation with its divergence
checks; the per-joint errors, the TCP error and the summaries. A family adds its controller, its gain
rule and the paper's figures it is compared with.

A family's config extends ``LoopConfig`` (the fields every family has) and adds the methods
``moved_joints()`` (0-based) and ``plant_config()``.

Examples:
    >>> import numpy as np
    >>> from basesense.diagrams.scenarios.tracking_loop import TriangleReference
    >>> q_d = TriangleReference(np.zeros(6), joint=0, amplitude=0.01, period=4.0, duration=8.0)
    >>> round(float(q_d.value(1.0)[0, 0]), 6), round(float(q_d.value(3.0)[0, 0]), 6)
    (0.01, -0.01)
"""

import copy
import json
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput
from pydrake.trajectories import PiecewisePolynomial

from basesense.diagrams.analysis.divergence import AdvanceChecked, DivergenceError, MonitorDivergence
from basesense.diagrams.analysis.linearize import LinearizeSampled
from basesense.diagrams.analysis.run_result import RunResult
from basesense.plants.station import MakeStation, StationConfig, ToolConfig
from basesense.plants.validation import ConfigError, check_choice, check_scalar, check_vector, field_prefix
from basesense.systems.base_sensor_joint_torques import BaseSensorJointTorqueEstimator
from basesense.systems.base_sensors import AddBscReading, FullWrenchMounts, QuietMount, ReadsFullWrench
from basesense.systems.six_axis_sensor_noise import DEFAULT_SIGMA, SixAxisSensorNoise

#: Units of the signals a tracking loop exports (per element), for the analysis engine.
PORT_UNITS = {"joint_state": ["rad"] * 6 + ["rad/s"] * 6}
#: Simulated rest before every run [s]: the friction model's presliding springs take up the
#: constant asymmetry torques and the mount settles; the last SETTLE_AVERAGE of it is the static reading.
SETTLE_TIME, SETTLE_AVERAGE = 0.6, 0.2


@dataclass
class LoopConfig:
    """What every tracking family's config has (a family redeclares a field to change its default); each family
    adds its own settings, the encoders' resolution among them.

    Attributes:
        station: The physical world: the arm on its mount at q0 (the mount must read the full base wrench).
        task: The family's task names (its module docstring).
        reference: ``task`` (the task's reference) or ``hold`` (q_d = q0, with ``kick``: stability runs).
        controller: The family's controller names.
        control_period: Controller and encoder period [s] (1/300 as in the papers).
        plant_substeps: Plant steps per control period (plant time_step = control_period / this).
        period_s: The reference's period [s] (the triangle's, the sine's; 0.1 Hz as in the papers).
        bsc_feedforward: The τ_d feedforward of the BSC torque loop (BSC 2000 eqs. 25-26).
        sensor_noise: Base sensor noise std [N·m (3), N (3)].
        noise_seed: Seeds the base sensor noise.
        kick: Initial velocity of the moved joints [rad/s] (stability runs).
        divergence_limit: |q - q_d| of a moved joint [rad] above which the run is reported diverged.
    """

    station: StationConfig = field(default_factory=StationConfig)
    task: str = "triangle"
    reference: str = "task"
    controller: str = "bsc"
    control_period: float = 1.0 / 300.0
    plant_substeps: int = 8
    period_s: float = 10.0
    bsc_feedforward: bool = True
    sensor_noise: list[float] = field(default_factory=lambda: list(DEFAULT_SIGMA))
    noise_seed: int = 0
    kick: float = 0.0
    divergence_limit: float = 0.05


def ValidateLoop(config, tasks: tuple, controllers: tuple) -> None:
    """Checks the fields every family has: the station (its mount must read the full base wrench, which
    BSC needs), the task, reference and controller among the family's, the sampling, the kick, the
    encoders and the base sensor's noise. Raises ConfigError naming the first bad field."""
    with field_prefix("station."):
        config.station.validate()
    if not ReadsFullWrench(config.station.mount):
        raise ConfigError(
            f"station.mount: BSC reads the full base wrench; the {config.station.mount_name()} "
            f"sensor reads a reduced one ({', '.join(FullWrenchMounts())} do)"
        )
    check_choice("task", config.task, tasks)
    check_choice("reference", config.reference, ("task", "hold"))
    check_choice("controller", config.controller, controllers)
    check_scalar("control_period", config.control_period, positive=True)
    if not (isinstance(config.plant_substeps, int) and config.plant_substeps >= 1):
        raise ConfigError(f"plant_substeps: {config.plant_substeps!r} is not an integer >= 1")
    check_scalar("kick", config.kick)
    check_scalar("divergence_limit", config.divergence_limit, positive=True)
    check_vector("encoder_resolution", config.encoder_resolution, size=6, nonnegative=True)
    check_vector("sensor_noise", config.sensor_noise, size=6, nonnegative=True)


def LoopPlantConfig(config, tool_mass: float = 0.0) -> StationConfig:
    """``config.station`` with the plant step control_period / plant_substeps [s] and, when ``tool_mass``
    [kg] is positive, that payload at the tool."""
    st = copy.deepcopy(config.station)
    st.time_step = config.control_period / config.plant_substeps
    if tool_mass > 0.0:
        st.tool = ToolConfig(mass=tool_mass)
    return st


def HoldReference(q0, duration: float) -> PiecewisePolynomial:
    """q_d(t) = q0 [rad] (6) over 0 <= t <= duration [s]."""
    q0 = np.asarray(q0, float)
    return PiecewisePolynomial.FirstOrderHold([0.0, duration], np.repeat(q0[:, None], 2, axis=1))


def TriangleReference(q0, *, joint: int, amplitude: float, period: float, duration: float) -> PiecewisePolynomial:
    """q_d(t) [rad] (6): q0 with a triangle of ``amplitude`` [rad] and ``period`` [s] on ``joint`` (0-based),
    rising from q0 at t = 0, over ``duration`` [s]."""
    q0 = np.asarray(q0, float)
    corners = np.arange(0.0, duration + period / 4, period / 4)
    offset = amplitude * np.array([0, 1, 0, -1] * (corners.size // 4 + 1))[: corners.size]
    Q = np.repeat(q0[:, None], corners.size, axis=1)
    Q[joint] += offset
    return PiecewisePolynomial.FirstOrderHold(corners, Q)


def SolveJointPath(
    model, q0, tcp_path: np.ndarray, joints: list[int], *, plane: np.ndarray | None = None
) -> np.ndarray:
    """Joint angles (6 x N) [rad] putting the model's TCP on each point of ``tcp_path`` (N x 3, in B [m]) by
    Newton steps on the consecutive ``joints`` (0-based; the others stay at ``q0``), each point starting from
    the last. ``plane`` (2 x 3, orthonormal rows): only the position within that plane is solved for (two
    joints for two coordinates). Raises RuntimeError when a point does not converge in 20 steps."""
    cols = slice(joints[0], joints[-1] + 1)
    q = np.asarray(q0, float).copy()
    out = []
    for p in tcp_path:
        for _ in range(20):
            model.set_q(q)
            e = p - model.p_BoEo()
            if plane is not None:
                e = plane @ e
            if np.linalg.norm(e) < 1e-12:
                break
            Jv = model.jacobian()[3:, cols]
            q[cols] += np.linalg.solve(Jv if plane is None else plane @ Jv, e)
        else:
            raise RuntimeError("circle: inverse kinematics did not converge (singular pose?)")
        out.append(q.copy())
    return np.array(out).T


def TcpError(model, x: np.ndarray, desired: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(p, |p - desired|): the model's TCP in B [m] (N x 3) at the logged joint angles ``x[:6]`` [rad] (one
    column a sample), and its distance [m] (N) from ``desired`` (N x 3)."""
    p = []
    for k in range(x.shape[1]):
        model.set_q(x[:6, k])
        p.append(model.p_BoEo())
    p = np.array(p)
    return p, np.linalg.norm(p - desired, axis=1)


def StartLoopDiagram(scenario) -> tuple:
    """Validates ``scenario`` and starts its diagram: (builder, station, station_system), the station built
    from ``scenario.plant_config()`` and added as ``station``."""
    scenario.validate()
    builder = DiagramBuilder()
    station = MakeStation(scenario.plant_config())
    return builder, station, builder.AddNamedSystem("station", station.diagram)


#: The fields the linear loop at rest does not depend on: the reference and the run's length, the noise, the
#: quantization, the kick, the divergence check, and the integral gain a search varies.
NOT_OF_THE_LOOP_AT_REST = (
    "reference",
    "duration",
    "amplitude_deg",
    "period_s",
    "circle_radius",
    "bsc_ki",
    "encoder_resolution",
    "sensor_noise",
    "noise_seed",
    "kick",
    "divergence_limit",
)


def LoopAtRestFields(config, also: tuple = ()) -> dict:
    """``asdict(config)`` without ``NOT_OF_THE_LOOP_AT_REST``, the family's own such fields (``also``) and the
    station's friction scale (friction is off at rest): what a cached gain limit is keyed on."""
    fields = asdict(config)
    for name in NOT_OF_THE_LOOP_AT_REST + tuple(also):
        fields.pop(name)
    fields["station"].pop("friction_scale")
    return fields


class BuildCache:
    """Per process, the loops built for configs that differ only in their gains (Context parameters of their
    controllers): ``get(config)`` returns the build for ``config`` without its ``gain_fields``, building it with
    ``build(config)`` the first time; the last ``kept`` builds are kept (a sweep worker runs its points one after
    another)."""

    def __init__(self, gain_fields: tuple, build: Callable, kept: int = 2):
        self.gain_fields, self.build, self.kept = tuple(gain_fields), build, int(kept)
        self._builds: dict = {}

    def get(self, config):
        """The build of ``config``'s loop (shared by every config equal to it but in the gain fields)."""
        fields = asdict(config)
        for name in self.gain_fields:
            fields.pop(name)
        key = json.dumps(fields, sort_keys=True, default=str)
        if key not in self._builds:
            while len(self._builds) >= max(self.kept, 1):
                self._builds.pop(next(iter(self._builds)))
            self._builds[key] = self.build(config)
        return self._builds[key]

    def clear(self) -> None:
        """Forgets every build."""
        self._builds.clear()


def SettledRest(scenario, gravity: np.ndarray) -> tuple[list, np.ndarray]:
    """The station at rest at q0, arm held by ``gravity`` [N·m] (joint side), after SETTLE_TIME.

    Returns:
        (state, w_static): the station's discrete state groups (plant, friction anchors, drive),
        to start a run from, and the base sensor's static reading [τ (N·m); f (N)]: the
        mean of the true sensor wrench over the last SETTLE_AVERAGE plus the mean of as many
        noise samples (what averaging the noisy sensor at rest gives).
    """
    station = MakeStation(scenario.plant_config())
    sim = Simulator(station.diagram)
    ctx = sim.get_mutable_context()
    station.SetInitialState(ctx, mount_at_rest=True)
    G = station.gear_ratios()
    holding = np.asarray(gravity, float)
    if station.elastic_motors is not None:
        # The motors held where they start: the springs' torque at the station's equilibrium (the links sagged by
        # K⁻¹ τ_g). The gravity at q0 would leave the pair a small net torque, and a motor with no servo drifts on it.
        holding = station.diagram.GetOutputPort("spring_torque").Eval(station.diagram.GetMyContextFromRoot(ctx))
    station.diagram.GetInputPort("motor_torque_command").FixValue(ctx, holding / G)
    sim.Initialize()
    h = scenario.control_period
    n = max(int(round(SETTLE_AVERAGE / h)), 1)
    sim.AdvanceTo(SETTLE_TIME - n * h)
    port = station.diagram.GetOutputPort("true_sensor_wrench")
    readings = []
    for k in range(1, n + 1):
        sim.AdvanceTo(SETTLE_TIME - (n - k) * h)
        readings.append(port.Eval(ctx).copy())
    noise = SixAxisSensorNoise(scenario.sensor_noise, h, scenario.noise_seed + 7919)
    w_static = np.mean(readings, axis=0) + np.mean([noise.noise_at(k * h) for k in range(n)], axis=0)
    state = [ctx.get_discrete_state(g).CopyToVector() for g in range(ctx.num_discrete_state_groups())]
    return state, w_static


def AddBscEstimate(
    builder,
    station_system,
    station,
    *,
    model,
    scenario,
    encoder,
    static_wrench: np.ndarray,
    static_torques: np.ndarray,
    pose_correction: bool = False,
):
    """Adds the joint-torque estimate of the BSC loops: the base sensor's reading (a sensor with its own chain,
    such as the force plate, adds it; the six-axis sensor is its sensing elements' load plus
    ``SixAxisSensorNoise``) through ``BaseSensorJointTorqueEstimator`` (simplified eq. 23 about the rest
    ``static_wrench`` [N·m, N] and ``static_torques`` [N·m] at q0), fed by ``encoder``. Returns
    (estimator, static_wrench): the sensor's own chain gives its own static reading."""
    b, h = builder, scenario.control_period
    own = AddBscReading(b, station_system, station, model=model)
    if own is None:
        noise = b.AddNamedSystem("base_sensor_noise", SixAxisSensorNoise(scenario.sensor_noise, h, scenario.noise_seed))
        b.Connect(station_system.GetOutputPort("true_sensor_wrench"), noise.get_input_port())
        reading = noise.get_output_port()
    else:
        reading, static_wrench = own
    estimator = b.AddNamedSystem(
        "bsc_estimator",
        BaseSensorJointTorqueEstimator(
            model,
            "static_offset",
            static_q=scenario.station.q0,
            static_base_wrench=static_wrench,
            static_torques=static_torques,
            pose_correction=pose_correction,
        ),
    )
    b.Connect(reading, estimator.GetInputPort("base_wrench"))
    b.Connect(encoder.get_output_port(), estimator.GetInputPort("joint_state"))
    return estimator, static_wrench


def AddLoopLogs(builder, station_system, *, encoder, reference, period: float, station_ports: tuple) -> dict:
    """Loggers at ``period`` [s] of the station's ``station_ports``, the encoder reading
    (``measured_joint_state``) and the reference (``reference``): name -> VectorLogSink."""
    logs = {name: LogVectorOutput(station_system.GetOutputPort(name), builder, period) for name in station_ports}
    logs["measured_joint_state"] = LogVectorOutput(encoder.get_output_port(), builder, period)
    logs["reference"] = LogVectorOutput(reference.get_output_port(), builder, period)
    return logs


def StartAtRest(context, handles, scenario) -> None:
    """Sets the station to the settled rest ``handles.rest_state`` (the moved joints with ``scenario.kick``
    [rad/s]) and the encoders at rest at q0, in the root ``context``."""
    st = handles.station
    st_ctx = st.diagram.GetMyMutableContextFromRoot(context)
    for g, x in enumerate(handles.rest_state):
        st_ctx.SetDiscreteState(g, x)
    if scenario.kick:
        v = np.zeros(6)
        v[scenario.moved_joints()] = scenario.kick
        st.plant.SetVelocities(st.plant.GetMyMutableContextFromRoot(context), st.arm_instance, v)
    handles.encoder.SetAtRest(handles.encoder.GetMyMutableContextFromRoot(context), scenario.station.q0)


def QuietLoop(scenario):
    """A copy of ``scenario`` as the linear loop at rest sees it: reference held, friction, quantization, the
    base sensor's noise (and its own sensor's) and the kick off."""
    s = copy.deepcopy(scenario)
    s.reference = "hold"
    s.station.friction_enabled = False
    s.encoder_resolution = [0.0] * 6
    s.sensor_noise = [0.0] * 6
    s.station.mount = QuietMount(s.station.mount)
    s.kick = 0.0
    return s


def SpectralRadius(diagram, context, **linearize_options) -> float:
    """max|z| of the sampled linearization of ``diagram`` about ``context`` (central-difference Jacobian)."""
    lin = LinearizeSampled(diagram, context, [], [], units=None, jacobian="central_difference", **linearize_options)
    return lin.stability()["spectral_radius"]


def SimulateLoop(diagram, handles, scenario, initialize: Callable, duration: float, state_limit: float) -> dict:
    """Simulates ``diagram`` for ``duration`` [s] from ``initialize(context)`` (applied before and after the
    simulator's initialization events, which would otherwise reset the friction anchors) and checks the run:
    every state within ``state_limit``; with ``reference: hold`` the kicked motion dying out, else the moved
    joints within ``divergence_limit`` of the reference. Returns the logs: name -> (times [s], data).

    Raises:
        DivergenceError: naming the signal or joint and the time.
    """
    sim = Simulator(diagram)
    context = sim.get_mutable_context()
    initialize(context)
    sim.Initialize()
    initialize(context)
    monitor = MonitorDivergence(sim, diagram, state_limit, check_period=10 * scenario.control_period)
    AdvanceChecked(sim, monitor, duration)
    logs = {}
    for name, logger in handles.logs.items():
        log = logger.FindLog(context)
        logs[name] = (log.sample_times().copy(), log.data().copy())
    return logs


def CheckLoopRun(scenario, logs: dict) -> None:
    """The run's check: ``reference: hold`` the kick dies out (``CheckKickDiesOut``), else the moved joints
    track within ``divergence_limit`` (``CheckTrackingError``). Raises DivergenceError."""
    t, x = logs["joint_state"]
    moved = scenario.moved_joints()
    if scenario.reference == "hold":
        CheckKickDiesOut(x, scenario.station.q0, moved)
    else:
        CheckTrackingError(t, x, logs["reference"][1], moved, scenario.divergence_limit)


def CheckKickDiesOut(x: np.ndarray, q0, moved: list[int]) -> None:
    """Stability runs: the kicked motion of the ``moved`` joints (0-based) in the logged joint state ``x`` [rad]
    (rows q then v) must die out; its envelope about ``q0`` [rad] over [0.7, 1] of the run is compared with
    [0.1, 0.4].

    Raises:
        DivergenceError: the late envelope is the larger (the factor named).
    """
    dev = np.max(np.abs(x[moved] - np.asarray(q0)[moved, None]), axis=0)
    n = dev.size
    early, late = np.max(dev[n // 10 : (4 * n) // 10]), np.max(dev[(7 * n) // 10 :])
    if late > early:
        joints = [j + 1 for j in moved]
        raise DivergenceError(
            f"simulation diverged: the motion of joint(s) {joints} after the kick grows "
            f"({late / early:.3g}x from [0.1, 0.4] to [0.7, 1] of the run)"
        )


def CheckTrackingError(t: np.ndarray, x: np.ndarray, ref: np.ndarray, moved: list[int], limit: float) -> None:
    """The ``moved`` joints' |q_d - q| [rad] (``ref`` and ``x`` logged at times ``t`` [s]) must stay within ``limit``.

    Raises:
        DivergenceError: naming the joint (1-based) and the first time past the limit.
    """
    err = np.abs(ref[moved] - x[moved])
    bad = np.nonzero(np.max(err, axis=0) > limit)[0]
    if bad.size:
        k = int(bad[0])
        joint = moved[int(np.argmax(err[:, k]))] + 1
        raise DivergenceError(
            f"simulation diverged: tracking error of joint {joint} exceeds {limit:g} rad at t = {t[k]:.4f} s"
        )


def FirstFlag(t: np.ndarray, flags: np.ndarray) -> dict:
    """{"any", "first_time_s"} of logged 0/1 ``flags`` (rows channels) at times ``t`` [s]."""
    hit = np.nonzero(np.any(flags > 0.5, axis=0))[0]
    return {"any": bool(hit.size), "first_time_s": float(t[hit[0]]) if hit.size else None}


def JointErrors(logs: dict, j: int, count_deg: float) -> tuple[np.ndarray, dict]:
    """(e, metrics) of joint ``j`` (0-based): e = q_d - q of the true angle [deg] over the run, and its RMS and
    max, with those of the encoder reading, and the encoder count ``count_deg`` [deg]."""
    _, x = logs["joint_state"]
    _, ref = logs["reference"]
    _, xm = logs["measured_joint_state"]
    e = np.degrees(ref[j] - x[j])
    em = np.degrees(ref[j] - xm[j])
    return e, {
        "rms_error_deg": float(np.sqrt(np.mean(e**2))),
        "max_error_deg": float(np.max(np.abs(e))),
        "encoder_rms_error_deg": float(np.sqrt(np.mean(em**2))),
        "encoder_max_error_deg": float(np.max(np.abs(em))),
        "encoder_count_deg": float(count_deg),
    }


#: One controller's run on one task: metrics (deg, N·m, µm or mm, s; the family's ``Run...Tracking`` says which)
#: and logs (name -> (times [s] (k), values (n x k))).
TrackingRun = RunResult


def RunEachController(scenario, controllers, run: Callable) -> dict:
    """{controller: run(scenario with that controller)} (TrackingRun each), in the order of ``controllers``."""
    runs = {}
    for name in controllers:
        s = copy.deepcopy(scenario)
        s.controller = name
        runs[name] = run(s)
    return runs


def WithoutSeries(run: TrackingRun, circle_series: str) -> dict:
    """A run's metrics without the circle's point lists (keys starting ``circle_series``)."""
    row = dict(run.metrics)
    if "circle" in row:
        row["circle"] = {k: v for k, v in row["circle"].items() if not k.startswith(circle_series)}
    return row


@dataclass(frozen=True)
class TrackingFamily:
    """One controller family of tracking, as the one tracking scenario (``tracking_scenario.py``) and
    ``basesense track`` drive it; the arm's drive kind picks the family (``settings.KIND``).

    Attributes:
        settings: The family's settings type (``TrackingScenario.family``); its ``KIND`` is the drive kind served.
        config: A run's whole config type: ``LoopConfig``'s fields and the settings'.
        name: The family's arms in messages ("an electric arm").
        paper_arm: The papers' arm of the family.
        tasks, controllers: The names the family takes.
        each: task -> the controllers compared on it (``--controller all``).
        run_each: (config, controllers) -> {controller: TrackingRun}.
        summary: (config, runs) -> the JSON-ready summary (metrics.json).
        scalars: (config, run) -> {"rms_error", "max_error", "saturated_any"} of one run (a sweep's columns).
        write: (config, runs, summary, out): writes the plots (and a report) into ``out``.
        lines: (config, summary) -> the lines ``basesense track`` prints.
        operating_point: config -> (diagram, context) of the sampled loop to linearize about.
    """

    settings: type
    config: type
    name: str
    paper_arm: str
    tasks: tuple
    controllers: tuple
    each: Callable
    run_each: Callable
    summary: Callable
    scalars: Callable
    write: Callable
    lines: Callable
    operating_point: Callable
