"""One calibration measurement: drive the arm to a pose, settle, average the sensor readings.

The TX90L (or PUMA) on its instrumented mount starts ``approach_offset`` away from the
target on joints 2 and 3 (below it for ``approach = -1``, above for ``+1``, at it for 0),
moves there under the joint PD in ``move_time``, settles, and averages over the last
``average_time``: the bridge voltages (load cells or plate, through their electronics),
the measured joint-2 motor torque, and the ground truth next to them (true reduced base
wrench about the sensing point Bs the sensor's moments are about, in B; true transmitted
joint-2 torque, TCP position in B). Approaching a pose from
both sides and averaging is how a real calibration handles the friction that makes the
held motor torque differ from the gravity torque.

The base starts loaded (``mount_at_rest``): a robot stands deflected on its mount before any
measurement. Started undeflected, the mount drops under the arm's weight and its lateral modes
(8.3 Hz on the plate, 10.3 Hz on the cells, about 3 % damping) still ring in the averaging
window: at q2 = 0 the window's mean lateral moment was 3.8-4.4 N·m off its settled value on the
plate, and it was most of the plate's first-run calibration floor (2.7 N·m, 0.5 N·m since;
``tests/test_calibration.py``).

Registered as the ``calibration_pose`` scenario, so the sweep engine runs the many poses
of a calibration in parallel, resumably (``diagrams/studies/calibration_run.py``).

Examples:
    >>> from basesense.diagrams.scenarios.calibration_pose import CalibrationPoseScenario, RunCalibrationPose
    >>> s = CalibrationPoseScenario(q=[0.0, 0.5, 0.0, 0.0, 0.0, 0.0], settle_time=0.2)
    >>> m = RunCalibrationPose(s)  # doctest: +SKIP
    >>> m["true_f_Bz"] < 0  # doctest: +SKIP
    True
"""

import copy
import functools
import operator
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from basesense.diagrams.analysis.divergence import AdvanceChecked, MonitorDivergence
from basesense.diagrams.analysis.registry import ScenarioSpec
from basesense.diagrams.analysis.window_log import LogOnDemand, RecordInWindow
from basesense.diagrams.scenarios.static import DEFAULT_GAINS
from basesense.plants.station import MakeStation, StationConfig
from basesense.plants.validation import ConfigError, KindShorthand, check_scalar, check_vector, field_prefix
from basesense.systems.base_sensors import BASE_SENSORS, CalibrationName, CheckSourceFitsMount, SensorFor
from basesense.systems.joint_pd_controller import JointPdController
from basesense.systems.wrench_sources import LoadCellSource

#: Scalar results of one measurement (the sweep's CSV columns); u_4 is NaN for load cells.
METRICS = (
    "u_1",
    "u_2",
    "u_3",
    "u_4",
    "motor_torque_2",
    "true_joint_torque_2",
    "q1",
    "q2",
    "true_f_Bz",
    "true_M_Bx",
    "true_M_By",
    "tcp_x",
    "tcp_y",
    "tcp_z",
    "saturated",
)
#: The base sensors Gattringer's identification calibrates (``systems/base_sensors.py``'s ``calibration``).
SENSORS = tuple(t.KIND for t, sensor in BASE_SENSORS.items() if sensor.calibration is not None)
#: Their wrench source config types: the alternatives of ``CalibrationPoseScenario.sensor``.
SENSOR_TYPES = tuple(sensor.source_type for sensor in BASE_SENSORS.values() if sensor.calibration is not None)
#: The typed variant of ``CalibrationPoseScenario.sensor``.
CalibrationSensorConfig = functools.reduce(operator.or_, SENSOR_TYPES)


def _default_station() -> StationConfig:
    return StationConfig(arm="tx90l", mount="load_cells")


@dataclass
class CalibrationPoseScenario(KindShorthand):
    """One pose of a calibration.

    Attributes:
        station: Arm and mount (``load_cells`` or ``spoke_plate``); ``station.q0`` is
            replaced by the approach start.
        q: Target joint angles [rad].
        payload_mass: Known payload at the TCP [kg] (replaces station.tool.mass).
        approach: -1 (from below on joints 2 and 3), +1 (from above) or 0 (start there).
        approach_offset: Start distance from the target on joints 2 and 3 [rad].
        move_time: Time to reach the target [s].
        settle_time: Time held at the target before and during the average [s].
        average_time: Averaging window at the end [s].
        period: Sampling period of the bridges [s]; None: the plant's time step.
        sensor: The station mount's sensor with its electronics' settings (``LoadCellSource`` or
            ``SpokePlateSource`` of ``systems/wrench_sources.py``: ``bridges.seed`` = the physical sensor); a kind's
            name is shorthand for it at its defaults. It must be the mount's.
        speed_limit: Joint speed [rad/s] that means divergence.
        mount_at_rest: Start the mount deflected to its static equilibrium at the start pose (see
            above); False starts it undeflected (the first runs' protocol).
    """

    KIND_FIELDS: ClassVar[dict] = {"sensor": SENSOR_TYPES}  # a kind's name is shorthand for that source
    station: StationConfig = field(default_factory=_default_station)
    q: list[float] = field(default_factory=lambda: [0.0] * 6)
    payload_mass: float = 0.0
    approach: float = 0.0
    approach_offset: float = float(np.radians(2.0))
    move_time: float = 0.3
    settle_time: float = 0.5
    average_time: float = 0.15
    period: float | None = None
    sensor: CalibrationSensorConfig = field(default_factory=LoadCellSource)
    speed_limit: float = 2.0
    mount_at_rest: bool = True

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        CalibrationName(self.station.mount, "station.mount")  # a sensor Gattringer's identification calibrates
        CheckSourceFitsMount(self.sensor, self.station.mount, "sensor")
        check_vector("q", self.q, size=6)
        check_scalar("payload_mass", self.payload_mass, nonnegative=True)
        if self.approach not in (-1.0, 0.0, 1.0):
            raise ConfigError(f"approach: expected -1, 0 or 1, got {self.approach}")
        check_scalar("approach_offset", self.approach_offset, nonnegative=True)
        check_scalar("move_time", self.move_time, positive=True)
        check_scalar("settle_time", self.settle_time, positive=True)
        check_scalar("average_time", self.average_time, positive=True)
        if self.average_time > self.settle_time:
            raise ConfigError("average_time: longer than settle_time")
        if self.period is not None:
            check_scalar("period", self.period, positive=True)
        check_scalar("speed_limit", self.speed_limit, positive=True)
        with field_prefix("sensor."):
            self.sensor.validate()
        with field_prefix("station."):
            self.station_config().validate()

    def start(self) -> np.ndarray:
        """Joint angles at t = 0 [rad]."""
        q0 = np.array(self.q, dtype=float)
        q0[1:3] += self.approach * self.approach_offset
        return q0

    def station_config(self) -> StationConfig:
        """The station with the approach start and the payload."""
        st = copy.deepcopy(self.station)
        st.q0 = [float(v) for v in self.start()]
        st.tool.mass = float(self.payload_mass)
        return st


def MakeCalibrationPoseDiagram(scenario: CalibrationPoseScenario):
    """Station + PD on a ramp to the pose + bridges; returns (diagram, handles: "station", "log").

    The "log" loggers other than "voltages" record only when forced (``RecordInWindow``, which
    ``RunCalibrationPose`` installs for the averaging window)."""
    scenario.validate()
    st_cfg = scenario.station_config()
    builder = DiagramBuilder()
    station = MakeStation(st_cfg)
    builder.AddNamedSystem("station", station.diagram)
    st = station.diagram
    kp, kd = DEFAULT_GAINS[st_cfg.arm]
    G = np.array([station.plant.GetJointActuatorByName(f"joint_{i + 1}_motor").default_gear_ratio() for i in range(6)])
    pd = builder.AddNamedSystem("joint_pd", JointPdController(kp, kd, G, st_cfg.time_step))
    ramp = PiecewisePolynomial.FirstOrderHold(
        [0.0, scenario.move_time], np.column_stack([scenario.start(), scenario.q])
    )
    q_ref = builder.AddNamedSystem("reference", TrajectorySource(ramp, output_derivative_order=1))
    builder.Connect(q_ref.get_output_port(), pd.GetInputPort("desired_state"))
    builder.Connect(st.GetOutputPort("joint_state"), pd.GetInputPort("joint_state"))
    builder.Connect(pd.get_output_port(), st.GetInputPort("motor_torque_command"))
    zero = builder.AddNamedSystem("no_feedforward", ConstantVectorSource(np.zeros(6)))
    builder.Connect(zero.get_output_port(), pd.GetInputPort("feedforward_torque"))
    period = scenario.period if scenario.period is not None else st_cfg.time_step
    voltages, saturated = SensorFor(st_cfg.mount).add_electronics(
        lambda name, system: builder.AddNamedSystem("bridges", system), builder, st, scenario.sensor, period
    )
    # The voltages are logged at every sample; the rest only in the averaging window, at the same instants
    # (RecordInWindow in RunCalibrationPose): the true base wrench alone was 40 % of a pose's run.
    log = {
        "voltages": LogVectorOutput(voltages, builder, period),
        "sensor_saturated": LogOnDemand(saturated, builder),
        "measured_motor_torque": LogOnDemand(st.GetOutputPort("measured_motor_torque"), builder),
        "true_base_wrench": LogOnDemand(st.GetOutputPort("true_base_wrench"), builder),
        "true_joint_torque": LogOnDemand(st.GetOutputPort("true_joint_torque"), builder),
        "joint_state": LogOnDemand(st.GetOutputPort("joint_state"), builder),
        "drive_saturated": LogOnDemand(st.GetOutputPort("saturated"), builder),
    }
    diagram = builder.Build()
    diagram.set_name("calibration_pose")
    return diagram, {"station": station, "log": log}


def RunCalibrationPose(scenario: CalibrationPoseScenario) -> dict:
    """Simulates one measurement; returns the METRICS (window averages, SI units).

    Raises:
        DivergenceError: if a joint exceeds ``speed_limit`` or a state blows up.
    """
    diagram, hd = MakeCalibrationPoseDiagram(scenario)
    station, log = hd["station"], hd["log"]
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    station.SetInitialState(ctx, scenario.start(), mount_at_rest=bool(scenario.mount_at_rest))
    speeds = diagram.GetSubsystemByName("station").GetOutputPort("joint_state")
    monitor = MonitorDivergence(
        sim, diagram, 1e3, check_every=10, watch={"joint speed": (speeds, slice(6, 12), scenario.speed_limit)}
    )
    t_end = scenario.move_time + scenario.settle_time
    in_window = [logger for name, logger in log.items() if name != "voltages"]
    RecordInWindow(sim, log["voltages"], in_window, t_start=t_end - scenario.average_time)
    AdvanceChecked(sim, monitor, t_end)

    def window(name):
        lg = log[name].FindLog(ctx)
        t, x = lg.sample_times(), lg.data()
        sel = t >= t_end - scenario.average_time - 1e-12
        return x[:, sel]

    u = window("voltages").mean(axis=1)
    w = window("true_base_wrench").mean(axis=1)
    # The truth about Bs, as the sensor reads it: M_Bs = M_Bo + (Bo - Bs) × f; on the cells the tilted base's
    # horizontal weight (~0.7 N at a 350 N·m reach moment) is 0.035 N·m there.
    d = -scenario.station_config().mount_config().p_BoBs_B()[2]
    w[0], w[1] = w[0] - d * w[4], w[1] + d * w[3]
    x = window("joint_state").mean(axis=1)
    plant = station.plant
    pctx = plant.GetMyContextFromRoot(ctx)
    p_tcp = plant.CalcRelativeTransform(pctx, station.sensor_frame, station.tcp_frame).translation()
    saturated = max(float(np.max(window("sensor_saturated"))), float(np.max(window("drive_saturated"))))
    u4 = float(u[3]) if u.size > 3 else float("nan")
    return {
        "u_1": float(u[0]),
        "u_2": float(u[1]),
        "u_3": float(u[2]),
        "u_4": u4,
        "motor_torque_2": float(window("measured_motor_torque")[1].mean()),
        "true_joint_torque_2": float(window("true_joint_torque")[1].mean()),
        "q1": float(x[0]),
        "q2": float(x[1]),
        "true_f_Bz": float(w[5]),
        "true_M_Bx": float(w[0]),
        "true_M_By": float(w[1]),
        "tcp_x": float(p_tcp[0]),
        "tcp_y": float(p_tcp[1]),
        "tcp_z": float(p_tcp[2]),
        "saturated": saturated,
    }


SPEC = ScenarioSpec(
    name="calibration_pose",
    description="settle at a pose, average bridge voltages and the joint-2 motor torque",
    config_type=CalibrationPoseScenario,
    run=RunCalibrationPose,
    operating_point=None,
    units={},
    metrics=METRICS,
    seed_fields=("station.drive.seed", "sensor.bridges.noise_seed"),
)
