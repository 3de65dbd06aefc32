"""Tool-change insertion with admittance control (Gattringer et al. 2021 §6-§7), subtask 6.

The TX90L on its base sensor holds a tool (the gripper's grasp is a weld) above the clamp
of ``plants/toolholder.py`` and inserts it vertically: the vertical TCP position follows a
straight-line reference at ``speed`` down to the seated height (position control), while
the admittance law (``systems/admittance_law.py``) lets the horizontal position (and, where
the wrench source sees moments, the tilt) give way to the contact wrench, so the opening
guides the tool in. The commanded pose goes through damped-least-squares differential IK
(``systems/differential_ik.py``) to the industrial joint position loop at 400 µs.

The tool sits in the gripper displaced by the misalignment (dx, dy in the TCP frame, a tilt
dθ about the TCP x axis): the robot does not know it, and aims the nominal tool at the bore.

Wrench sources (``sensor``: a typed variant of ``systems/wrench_sources.py`` with its electronics' settings; a
kind's name is shorthand for it at its defaults):
- ``ee_ft``: an ideal EE force/torque sensor (the paper's ATI reference): the true contact
  wrench at the TCP; admittance in x, y and the two tilts;
- ``load_cells``: the three cells' true forces through their bridges (noise, offsets, ADC;
  ``systems/load_cell_bridges.py``), the reconstruction with that sensor's exact calibration
  (the calibration run reaches it to 0.04 N), the arm's own wrench removed by the
  quasi-static model (with the tool) and the result tared at rest before the motion (so the
  model only has to get the change of the arm's wrench over the insertion right, and the
  plate's weight and offsets drop out), then the EE solver's pure force through the tool's tip;
  admittance in x, y only (the reduced sensor sees no EE moment);
- ``none``: position control only.
- ``spoke_plate``: the plate's eight gauges through its four half bridges
  (``systems/strain_gauge_plate.py``), the reconstruction with the plate's exact model
  calibration (``PlateModelCalibration``), then the same compensation, tare and EE solver as the
  load cells; admittance in x, y only. Needs ``station.mount`` spoke_plate.

Robot stiffness: the arm runs under the industrial servo of ``plants/servo.py`` (integral action on
the motor encoders, the drives' speed loops) with elastic joints, so its static TCP stiffness is the
gearboxes' in series with the base, (J K⁻¹ Jᵀ + C_base)⁻¹: 0.16 N/µm along x at the insertion pose
with the TX90L's [EST] joint stiffnesses on the load cells (``tests/test_servo.py`` measures it). Under
position control a misalignment the opening must absorb beyond the clearance then costs ~0.15 N per µm.
``station.actuation: drive`` brings back the sampled joint PD of the first studies (``joint_kp``,
``joint_kd``: capped by a limit cycle on the load-cell base's 9 Hz modes, 0.04-0.07 N/µm laterally).

Success (per cycle): the tool reaches its seat (bottom within ``seat_tolerance``) and, after
a ``filter_ms`` low-pass on the true contact wrench at the TCP, |F| < 100 N and |M| < 20 N·m
throughout; also reported: the peak lateral force, the time it spends above 25 N and the lateral
force left at the end (the preload a stiff robot keeps on the seated tool).

Examples:
    >>> from basesense.diagrams.scenarios.insertion import InsertionScenario, RunInsertion
    >>> run = RunInsertion(InsertionScenario(sensor="ee_ft", dx=5e-4))  # doctest: +SKIP
    >>> run.metrics["success"]  # doctest: +SKIP
    True
"""

import copy
import functools
import operator
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import ClassVar

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from pydrake.geometry import MeshcatVisualizer
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource,
    Demultiplexer,
    LogVectorOutput,
    TrajectorySource,
)

from basesense.diagrams.analysis.divergence import AdvanceChecked, MonitorDivergence
from basesense.diagrams.analysis.plots import SaveFigure
from basesense.diagrams.analysis.registry import ScenarioSpec
from basesense.diagrams.analysis.run_result import RunResult
from basesense.diagrams.analysis.signals import LowPass
from basesense.plants.arm_profile import IsHydraulic, LoadArm
from basesense.plants.drive import SaturationFlags
from basesense.plants.elastic_joints import ElasticJointConfig
from basesense.plants.station import MakeStation, StationConfig
from basesense.plants.toolholder import AddTool, AddToolholder, ToolContactWrench, ToolholderConfig
from basesense.plants.validation import (
    ConfigError,
    KindShorthand,
    check_choice,
    check_scalar,
    check_vector,
    field_prefix,
    resolve_kind,
    show,
)
from basesense.systems.admittance_inner_loop import AddAdmittanceInnerLoop, AdmittanceInnerLoopConfig
from basesense.systems.arm_model import ArmModel
from basesense.systems.base_sensor_wrench_estimate import AddBaseSensorWrenchEstimate, BaseSensorWrenchEstimateConfig
from basesense.systems.base_sensors import SOURCE_TYPES, IsBaseSource, SensorFor
from basesense.systems.differential_ik import SolvePose
from basesense.systems.notch_filter import NotchFilterConfig
from basesense.systems.tcp_path import TcpPath
from basesense.systems.wrench_sources import EeFtSource, NoSensor

#: The wrench source config types of ``InsertionScenario.sensor``: the EE sensor, none (position control), or a
#: base sensor (its mount's).
SENSOR_TYPES = (EeFtSource, NoSensor, *(t for t in SOURCE_TYPES if t is not EeFtSource))
#: The typed variant of ``InsertionScenario.sensor``.
InsertionSensorConfig = functools.reduce(operator.or_, SENSOR_TYPES)
#: Their kinds' names.
SENSORS = tuple(t.KIND for t in SENSOR_TYPES)
CHAINS = ("ideal", "paper")
#: The largest tilt of the tool in the gripper accepted [rad].
MAX_TILT = np.pi / 6
#: The paper's success criterion (§7.2).
FORCE_LIMIT_N, MOMENT_LIMIT_NM, LATERAL_WATCH_N = 100.0, 20.0, 25.0


def CheckLogPeriod(name: str, log_period: float | None, tick: float) -> None:
    """Raises ConfigError unless ``log_period`` [s] is None or a positive whole multiple of ``tick`` [s]."""
    if log_period is None:
        return
    check_scalar(name, log_period, positive=True)
    k = log_period / tick
    if abs(k - round(k)) > 1e-9 * max(k, 1.0):
        raise ConfigError(f"{name}: {log_period!r} s is not a whole multiple of the control tick ({tick!r} s)")


def LogPeriod(log_period: float | None, tick: float) -> float:
    """The log period in use [s]: ``log_period``, or the control tick when it is None."""
    return tick if log_period is None else round(log_period / tick) * tick


def MountForSensor(sensor) -> str:
    """The base a wrench source (a source config or a kind's name) needs: its own mount for a base sensor, the load
    cells for the others."""
    source = resolve_kind("sensor", sensor, SENSOR_TYPES)
    return source.KIND if IsBaseSource(source) else "load_cells"


def _station() -> StationConfig:
    return StationConfig(
        arm="tx90l",
        mount="load_cells",
        contact_model="point",
        actuation="servo",
        elastic_joints=ElasticJointConfig(enabled=True),
    )


def _holder() -> ToolholderConfig:
    # [EST] The paper gives no dimensions (its Fig. 13 is a drawing). Clearance 0.1 mm radial: a locating fit of a
    # tool changer, below the paper's own position-only envelope (±0.25 mm bounds c from above). A 10 mm deep clamp
    # keeps a cycle short: the lateral envelope does not move with the depth (x0.3-x3, the sensitivity study's
    # table) and the tilt's limit is the seat (tests/test_insertion_tilt.py).
    return ToolholderConfig(
        bore_depth=0.01, tool_length=0.04, band_length=0.004, clearance=1e-4, chamfer_radius=0.002, friction=0.2
    )


def CheckMisalignment(dx, dy, dtheta, tool_radius: float) -> None:
    """Refuses a misalignment the insertion cannot start from: a lateral offset ``dx``, ``dy`` [m] not below the
    tool's radius [m] (the tool would land beside the bore) or a tilt ``dtheta`` [rad] not below ``MAX_TILT``.

    Raises:
        ConfigError: naming the fields.
    """
    for name, value in (("dx", dx), ("dy", dy), ("dtheta", dtheta)):
        check_scalar(name, value)
    if np.hypot(dx, dy) >= tool_radius:
        raise ConfigError(
            f"dx, dy: a misalignment of {np.hypot(dx, dy):.4g} m is not below the tool's radius {show(tool_radius)} m: "
            "the tool would land beside the bore, not in it"
        )
    if abs(dtheta) >= MAX_TILT:
        raise ConfigError(
            f"dtheta: {show(dtheta)} rad is not below {MAX_TILT:g} rad (30°): the tool's rim would meet the holder's "
            "top before its bottom reaches the bore"
        )


@dataclass
class InsertionScenario(KindShorthand):
    """One insertion (subtask 6).

    Attributes:
        station: The arm on its base (TX90L on load cells under the industrial servo with elastic joints;
            point contact, as the toolholder's default).
        toolholder: Geometry, clearance, friction of tool and clamp.
        sensor: The wrench source (``SENSOR_TYPES``: ``EeFtSource``, ``NoSensor``, ``LoadCellSource``, ...) with
            its electronics' settings (a base sensor's ``bridges.seed`` = the physical sensor); a kind's name (ee_ft,
            none, load_cells, spoke_plate, ...) is shorthand for it at its defaults (module docstring).
        dx, dy: Tool displacement in the gripper, TCP frame [m].
        dtheta: Tool tilt in the gripper about the TCP x axis [rad].
        holder_position: Holder top centre in W [m].
        gap: Start height of the tool bottom above the holder top [m].
        speed: Vertical insertion speed [m/s].
        acceleration: The trajectory generator's path acceleration [m/s²] (``systems/tcp_path.py``).
        hold: Time held at the seated height at the end [s].
        standoff: The reference stops this far above the seat [m] (the vertical axis is
            position-controlled: driving the stiff robot into the seat would only measure the
            robot's stiffness).
        admittance: The inner loop (``AdmittanceInnerLoopConfig``: the admittance's M, D, K and deadband per axis
            [rx, ry, rz, x, y, z], its wrench low-pass, the differential IK's gain, the sampled joint PD's gains,
            used only with ``station.actuation: drive``, the servo's tuning being ``station.servo``). Its
            ``axes`` (1 where an axis is compliant) None, the default: the sensor's choice (``axes()``); ignored
            without a sensor.
        filter_ms: Low-pass of the true contact wrench for the success criterion [ms].
        seat_tolerance: Tool bottom above the seat at the end that still counts as seated [m].
        settle: Rest before the motion [s]: the start is not quite an equilibrium (the friction
            model's presliding springs take up their constant torques) and the load cells'
            mount rings at 9-80 Hz; the base sensor is tared at 5/6 of it.
        chain: The base sensors' chain: ``ideal`` (the sensor's true calibration, or the identified one where
            ``sensor.calibration`` holds one; quasi-static compensation, a tare at rest, a pure force through the
            tool's tip) or ``paper`` (Gattringer et al. 2021 as run: the
            calibration identified by eqs. 8/14/17, the source's ``sensor.calibration``; the eq. 20 static model
            along the path, ``static_model``; the weighted minimum-norm solver of eqs. 25-27 with the paper's W; no
            tare). Admittance on x and y (the paper's horizontal axes) either way. ``diagrams/studies/paper_chain.py``
            identifies and fits both (``PaperChainOverrides``). ``ee_ft`` and ``none`` have no chain.
        static_model: The eq. 20 model's 12 parameters (``BaseSensorWrenchEstimateConfig.static_model``; ``paper``);
            None: not fitted.
        notch: A base sensor's notch on its compensated wrench (``BaseSensorWrenchEstimateConfig.notch``); None: none.
        log_period: Sampling of the logged and scored signals (the true contact wrench, the estimate, the
            pose offset, the joint state) [s]: None = every control tick (``station.time_step``), else a
            whole multiple of it. The drives' saturation is logged every tick regardless (a clamp between
            samples must not go unseen; it is a C++ port).
    """

    KIND_FIELDS: ClassVar[dict] = {"sensor": SENSOR_TYPES}  # a kind's name is shorthand for that source
    station: StationConfig = field(default_factory=_station)
    toolholder: ToolholderConfig = field(default_factory=_holder)
    sensor: InsertionSensorConfig = field(default_factory=EeFtSource)
    dx: float = 0.0
    dy: float = 0.0
    dtheta: float = 0.0
    holder_position: list[float] = field(default_factory=lambda: [0.75, 0.0, 0.25])
    gap: float = 1e-3
    speed: float = 0.01
    acceleration: float = 0.1
    hold: float = 0.2
    standoff: float = 1e-4
    admittance: AdmittanceInnerLoopConfig = field(default_factory=lambda: AdmittanceInnerLoopConfig(axes=None))
    filter_ms: float = 2.0
    seat_tolerance: float = 3e-4
    settle: float = 0.3
    log_period: float | None = None
    chain: str = "ideal"
    static_model: list[float] | None = None
    notch: NotchFilterConfig | None = None

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        with field_prefix("station."):
            self.station.validate()
        CheckLogPeriod("log_period", self.log_period, self.station.time_step)
        with field_prefix("toolholder."):
            self.toolholder.validate()
        if IsBaseSource(self.sensor) and MountForSensor(self.sensor) != self.station.mount_name():
            raise ConfigError(
                f"sensor: '{self.sensor.KIND}' needs station.mount {self.sensor.KIND} (it is "
                f"{self.station.mount_name()!r})"
            )
        with field_prefix("sensor."):
            self.sensor.validate()
        if self.notch is not None:
            with field_prefix("notch."):
                self.notch.validate(self.station.time_step)
        if IsHydraulic(self.station.arm):
            raise ConfigError(
                f"station.arm: {self.station.arm!r} has hydraulic drives; the insertion runs an "
                "electric arm's industrial servo"
            )
        if self.station.contact_model != self.toolholder.contact:
            raise ConfigError(
                f"station.contact_model: toolholder.contact {self.toolholder.contact!r} needs the "
                f"station's contact_model {self.toolholder.contact!r} (it is "
                f"{self.station.contact_model!r}; see plants/toolholder.py)"
            )
        CheckMisalignment(self.dx, self.dy, self.dtheta, self.toolholder.tool_radius)
        check_vector("holder_position", self.holder_position, size=3)
        for name in ("gap", "speed", "acceleration", "filter_ms", "seat_tolerance"):
            check_scalar(name, getattr(self, name), positive=True)
        check_scalar("hold", self.hold, nonnegative=True)
        check_choice("chain", self.chain, CHAINS)
        if self.admittance.axes is not None:
            axes = check_vector("admittance.axes", self.admittance.axes, size=6)
            if not np.all((axes == 0) | (axes == 1)):
                raise ConfigError(
                    f"admittance.axes: {[float(a) for a in axes]} must be 0 or 1 per axis [rx, ry, rz, x, y, z]"
                )
        with field_prefix("admittance."):
            self.inner_loop_config().validate()
        check_scalar("admittance.ik_gain", self.admittance.ik_gain, positive=True)
        check_scalar("admittance.filter_hz", self.admittance.filter_hz, positive=True)
        if self._paper_chain():
            if SensorFor(self.station.mount).identified_calibration(self.sensor) is None:
                raise ConfigError(
                    "sensor.calibration: chain 'paper' reconstructs with the sensor's identified calibration; "
                    "none is set (diagrams/studies/paper_chain.py's PaperChainOverrides identifies it)"
                )
            if self.static_model is None:
                raise ConfigError(
                    "static_model: chain 'paper' compensates with the eq. 20 model along the path; none is set "
                    "(PaperChainOverrides fits it)"
                )
            check_vector("static_model", self.static_model, size=12)
        elif self.static_model is not None:
            check_vector("static_model", self.static_model, size=12)

    def _paper_chain(self) -> bool:
        """Whether a base sensor runs through the paper's chain (``chain: paper``; ``ee_ft``/``none`` have none)."""
        return self.chain == "paper" and IsBaseSource(self.sensor)

    def axes(self) -> list[float]:
        """Compliant admittance axes [rx, ry, rz, x, y, z]: ``admittance.axes`` if given; else none without a
        sensor, x and y from the base sensors (the paper's horizontal axes), the tilts too from the EE sensor."""
        if isinstance(self.sensor, NoSensor):
            return [0.0] * 6
        if self.admittance.axes is not None:
            return [float(a) for a in self.admittance.axes]
        if IsBaseSource(self.sensor):
            return [0.0, 0.0, 0.0, 1.0, 1.0, 0.0]
        return [1.0, 1.0, 0.0, 1.0, 1.0, 0.0]

    def wrench_estimate_config(self) -> BaseSensorWrenchEstimateConfig:
        """The wrench source as ``AddBaseSensorWrenchEstimate`` builds it: the sensor's true calibration,
        quasi-static compensation, a tare at 5/6 of the settle, a pure force through the tool's tip (L below
        the TCP: the tool hangs along -z of W). ``none`` reads the (unused) ideal EE sensor. With ``chain: paper``:
        the eq. 20 model, no tare, the minimum-norm solver (the calibration goes to the builder, ``calibration()``)."""
        if self._paper_chain():
            return BaseSensorWrenchEstimateConfig(
                source=self.sensor,
                compensation="linear_model",
                static_model=list(self.static_model),
                tare_time=None,
                solver="min_norm",
                notch=self.notch,
            )
        return BaseSensorWrenchEstimateConfig(
            source=self.sensor if IsBaseSource(self.sensor) else EeFtSource(),
            compensation="quasi_static",
            tare_time=5 * self.settle / 6,
            solver="contact_point",
            contact_point=[0.0, 0.0, -self.toolholder.tool_length],
            notch=self.notch if IsBaseSource(self.sensor) else None,
        )

    def calibration(self) -> dict | None:
        """The identified calibration the base sensor reconstructs with (the source's ``sensor.calibration``, which
        ``AddBaseSensorWrenchEstimate`` reads: the cells' {"k_w", "d_w"}, the plate's {"S_m", "h_off"}), or None
        (the true one; no base sensor, or one without an identification here)."""
        if not IsBaseSource(self.sensor) or SensorFor(self.station.mount).calibration is None:
            return None
        return SensorFor(self.station.mount).identified_calibration(self.sensor)

    def inner_loop_config(self) -> AdmittanceInnerLoopConfig:
        """The admittance inner loop's gains (``AddAdmittanceInnerLoop``), on the compliant ``axes()``."""
        return replace(self.admittance, axes=self.axes())

    def X_TcpTool(self) -> RigidTransform:
        """The tool in the gripper: its top at the TCP, hanging along the TCP z axis (its own z axis
        pointing back to the gripper, so its bottom rim leads), displaced by the misalignment."""
        h = self.toolholder
        return RigidTransform(RotationMatrix.MakeXRotation(self.dtheta), [self.dx, self.dy, 0.0]) @ RigidTransform(
            RotationMatrix.MakeXRotation(np.pi), [0.0, 0.0, h.tool_length / 2]
        )


#: The inverse kinematics' first guess for the TX90L's start pose (elbow up, wrist down) [rad]; another arm starts
#: from its profile's home pose.
TX90L_START_GUESS = [0.0, 0.6, 1.6, 0.0, 0.9, 0.0]

#: TCP orientation for the insertion: its z axis straight down.
R_WTCP = RotationMatrix(RollPitchYaw(np.pi, 0.0, 0.0))


def TcpHeights(s: InsertionScenario) -> tuple[float, float]:
    """(start, seated) TCP heights in W [m] for the nominal tool."""
    top = s.holder_position[2]
    L = s.toolholder.tool_length
    return top + s.gap + L, top - s.toolholder.bore_depth + L + s.standoff


def ControllerModel(s: InsertionScenario) -> ArmModel:
    """The controller's arm model: the station's arm (the TX90L by default) with the nominal tool (its mass at half
    its length below the TCP)."""
    h = s.toolholder
    return ArmModel(s.station.arm, tool_mass=h.tool_mass, p_TcpToolcm=(0.0, 0.0, h.tool_length / 2))


def InsertionStartPose(s: InsertionScenario, model: ArmModel | None = None) -> np.ndarray:
    """The joint angles [rad] that put the nominal tool above the bore at the start height, the TCP pointing down
    (the arm's profile home pose, or the TX90L's guess, as the solver's start); ``model``: the controller's."""
    model = model if model is not None else ControllerModel(s)
    z0, _ = TcpHeights(s)
    x_h, y_h = s.holder_position[:2]
    home = LoadArm(s.station.arm).profile.home
    return SolvePose(model, [x_h, y_h, z0], R_WTCP, home if home is not None else TX90L_START_GUESS)


def MakeInsertionDiagram(s: InsertionScenario, meshcat=None):
    """(diagram, handles) of one insertion; handles: station, ik, law, q_start, logs, seated height."""
    s.validate()
    st_cfg = copy.deepcopy(s.station)
    model = ControllerModel(s)
    z0, z1 = TcpHeights(s)
    x_h, y_h = s.holder_position[:2]
    q_start = InsertionStartPose(s, model)
    st_cfg.q0 = q_start.tolist()
    h = st_cfg.time_step

    def fixtures(plant, arm_instance, tcp_frame):
        tool = AddTool(plant, s.toolholder, arm_instance)
        plant.WeldFrames(tcp_frame, tool.body_frame(), s.X_TcpTool())
        AddToolholder(plant, s.toolholder, RigidTransform(list(s.holder_position)))
        return {"tool": tool}

    station = MakeStation(st_cfg, before_finalize=fixtures)
    q_start, taught = TaughtStart(station, model, np.array([x_h, y_h, z0]), q_start)
    b = DiagramBuilder()
    sd = b.AddNamedSystem("station", station.diagram)
    plant, tool = station.plant, station.extras["tool"]
    # Ground truth: the holder's wrench on the tool at the TCP (the tool's top centre), in W.
    truth = b.AddNamedSystem("contact_truth", ToolContactWrench(plant, tool, s.X_TcpTool().inverse().translation()))
    b.Connect(sd.GetOutputPort("contact_results"), truth.GetInputPort("contact_results"))
    b.Connect(sd.GetOutputPort("body_poses"), truth.GetInputPort("body_poses"))
    # Reference: down at `speed` (trapezoidal, ``systems/tcp_path.py``), then held.
    path = TcpPath(np.r_[np.array([x_h, y_h, z0]) + taught, 0, 0, 0], t0=s.settle)
    path.move_to(np.r_[np.array([x_h, y_h, z1]) + taught, 0, 0, 0], s.speed, s.acceleration).dwell(s.hold)
    times = [0.0, path.time]
    ref = b.AddNamedSystem("tcp_reference", TrajectorySource(path.trajectory()))
    estimate = AddBaseSensorWrenchEstimate(
        b,
        sd,
        station,
        model=model,
        config=s.wrench_estimate_config(),
        true_ee_wrench=truth.get_output_port(),
    )
    measured = estimate.wrench
    gravity = model.inverse_dynamics(q_start)[1]
    ff = b.AddNamedSystem("gravity_feedforward", ConstantVectorSource(gravity))
    ref_split = b.AddNamedSystem("reference_split", Demultiplexer([3, 3]))
    b.Connect(ref.get_output_port(), ref_split.get_input_port())
    G = station.gear_ratios()
    loop = AddAdmittanceInnerLoop(
        b,
        sd,
        station,
        model=model,
        config=s.inner_loop_config(),
        measured_wrench=measured,
        position_reference=ref_split.get_output_port(0),
        feedforward_torque=ff.get_output_port(),
        R_WE=R_WTCP,
        q_start=q_start,
        wrench_valid=estimate.valid if not isinstance(s.sensor, NoSensor) else None,
    )
    law, ik, pd = loop.law, loop.ik, loop.joint_loop
    p = LogPeriod(s.log_period, h)
    logs = {
        "contact_wrench": LogVectorOutput(truth.get_output_port(), b, p),
        "joint_state": LogVectorOutput(sd.GetOutputPort("joint_state"), b, p),
        "pose_offset": LogVectorOutput(law.GetOutputPort("pose_offset"), b, p),
        "measured_wrench": LogVectorOutput(measured, b, p),
        "saturated": LogVectorOutput(sd.GetOutputPort("saturation_excess"), b, h),
        "tcp_reference": LogVectorOutput(ref.get_output_port(), b, p),
        "sensor_fault": LogVectorOutput(law.GetOutputPort("sensor_fault"), b, h),
    }
    if "reconstruction" in estimate.systems:  # every tick: a fault between samples must not go unseen
        logs["channel_fault"] = LogVectorOutput(estimate.systems["reconstruction"].GetOutputPort("channel_fault"), b, h)
    if loop.encoder_monitor is not None:
        logs["encoder_fault"] = LogVectorOutput(loop.encoder_monitor.GetOutputPort("encoder_fault"), b, h)
    if meshcat is not None:  # watch it: pydrake.geometry.StartMeshcat()
        MeshcatVisualizer.AddToBuilder(b, sd.GetOutputPort("query_object"), meshcat)
    diagram = b.Build()
    return diagram, {
        "station": station,
        "ik": ik,
        "law": law,
        "pd": pd,
        "loop": loop,
        "q_start": q_start,
        "gravity": gravity,
        "G": G,
        "logs": logs,
        "tool": tool,
        "duration": times[-1],
        "model": model,
        "taught": taught,
    }


def TaughtStart(station, model: ArmModel, p_nominal, q_guess) -> tuple[np.ndarray, np.ndarray]:
    """The start joint angles [rad] and the taught offset [m] of a TCP position ``p_nominal`` (W).

    The robot stands deflected on its base (mount tilt, joint sag): the positions it was taught
    are where its TCP actually was, so its model-frame references carry the static offset
    ``taught = p_nominal - p_actual`` (measured once at the settled pose ``q_guess``). The start
    pose solves the model for ``p_nominal + taught``, so that the robot starts where its own
    reference is: with the offset stepped in at t = 0 instead, the IK would move 0.4 mm at once
    and the joint loop's damping term kick the base into ringing at its 9-12 Hz modes (seen:
    ±35 N on the load-cell EE estimate at rest).
    """
    ctx = station.diagram.CreateDefaultContext()
    station.SetInitialState(ctx, q0=q_guess, mount_at_rest=True)
    p_actual = station.tcp_frame.CalcPoseInWorld(station.plant.GetMyContextFromRoot(ctx)).translation()
    taught = np.asarray(p_nominal, float) - p_actual
    return SolvePose(model, p_nominal + taught, R_WTCP, q_guess), taught


def RunInsertion(s: InsertionScenario, meshcat=None) -> RunResult:
    """Simulates one insertion and scores it: JSON-ready metrics (N, N·m, m, s) and the logs ``t`` [s] (k),
    ``contact_wrench_filtered`` (6 x k: the TCP's contact wrench [τ (N·m); f (N)], filtered as scored) and
    ``estimate`` (6 x k: the wrench source's estimate the admittance reads, unfiltered).

    Raises:
        DivergenceError: the simulation diverged (named signal and time).
    """
    diagram, hd = MakeInsertionDiagram(s, meshcat)
    if meshcat is not None:
        meshcat.StartRecording()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    station = hd["station"]
    station.SetInitialState(ctx, q0=hd["q_start"], mount_at_rest=True)
    hd["loop"].SetHoldingTorque(hd["station"], ctx, hd["gravity"])
    sim.Initialize()
    monitor = MonitorDivergence(sim, diagram, 1e6, check_period=25 * s.station.time_step)
    AdvanceChecked(sim, monitor, hd["duration"])
    h = s.station.time_step
    p = LogPeriod(s.log_period, h)
    data = {k: (lg.FindLog(ctx).sample_times(), lg.FindLog(ctx).data()) for k, lg in hd["logs"].items()}
    t, F = data["contact_wrench"]
    Ff = LowPass(F, p, s.filter_ms * 1e-3)
    f_abs, m_abs = np.linalg.norm(Ff[3:], axis=0), np.linalg.norm(Ff[:3], axis=0)
    lateral = np.linalg.norm(Ff[3:5], axis=0)
    plant = station.plant
    pc = plant.GetMyContextFromRoot(ctx)
    X_WT = hd["tool"].EvalPoseInWorld(pc)
    bottom = X_WT @ np.array([0.0, 0.0, -s.toolholder.tool_length / 2])  # the leading rim (tool frame -z)
    seat_z = s.holder_position[2] - s.toolholder.bore_depth
    height = float(bottom[2] - seat_z)
    seated = height < s.seat_tolerance
    # Saturation counts from the end of the settle: the first ticks of every start kick joint 2 (the drives and
    # the friction's presliding springs take up the holding torques), which on the soft spoke plate touches
    # its effort limit for a tick or two before anything moves. That is reported, not scored.
    t_sat, S = data["saturated"][0], SaturationFlags(data["saturated"][1])
    moving = t_sat >= s.settle
    sat = bool(np.any(S[:, moving] > 0.5))
    sat_settle = bool(np.any(S[:, ~moving] > 0.5))
    fault = {**SensorFaultReport(data), **EncoderFaultReport(data)}
    metrics = {
        "sensor": s.sensor.KIND,
        "dx_m": s.dx,
        "dy_m": s.dy,
        "dtheta_rad": s.dtheta,
        "seated": bool(seated),
        "tool_bottom_above_seat_m": height,
        "max_force_N": float(f_abs.max()),
        "max_moment_Nm": float(m_abs.max()),
        "max_lateral_force_N": float(lateral.max()),
        "time_lateral_above_25N_s": float(np.sum(lateral > LATERAL_WATCH_N) * p),
        "final_lateral_force_N": float(lateral[-1]),
        "filter_ms": s.filter_ms,
        "saturated": sat,
        "saturated_during_settle": sat_settle,
        "success": bool(
            seated
            and f_abs.max() < FORCE_LIMIT_N
            and m_abs.max() < MOMENT_LIMIT_NM
            and not sat
            and not fault["sensor_fault"]
            and not fault["encoder_fault"]
        ),
        "within_force_limit": bool(f_abs.max() < FORCE_LIMIT_N and m_abs.max() < MOMENT_LIMIT_NM),
        **EstimateErrorReport(s, data),
        "final_offset_m": data["pose_offset"][1][3:6, -1].tolist(),
        "taught_offset_m": hd["taught"].tolist(),
        **fault,
    }
    if meshcat is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()  # replay it in the browser
    return RunResult(
        metrics, {"t": np.asarray(t), "contact_wrench_filtered": np.asarray(Ff), "estimate": data["measured_wrench"][1]}
    )


def EstimateErrorReport(s: InsertionScenario, data: dict) -> dict:
    """The base sensor's EE force estimate against the true contact force over the motion (from the end of the
    settle), both through the scoring's ``filter_ms`` low-pass: {"estimate_lateral_error_rms_N",
    "estimate_lateral_error_max_N"} (|error| in the horizontal plane, the admittance's axes [N]); NaN without a
    base sensor (the EE sensor reads the truth; position control reads nothing)."""
    if not IsBaseSource(s.sensor):
        return {"estimate_lateral_error_rms_N": float("nan"), "estimate_lateral_error_max_N": float("nan")}
    t, F = data["contact_wrench"]
    _, M = data["measured_wrench"]
    p = LogPeriod(s.log_period, s.station.time_step)
    err = LowPass(M[3:5] - F[3:5], p, s.filter_ms * 1e-3)[:, t >= s.settle]
    norm = np.linalg.norm(err, axis=0)
    return {
        "estimate_lateral_error_rms_N": float(np.sqrt(np.mean(norm**2))),
        "estimate_lateral_error_max_N": float(norm.max()),
    }


def SensorFaultReport(data: dict) -> dict:
    """{"sensor_fault": whether the admittance law stopped on an invalid wrench, "sensor_fault_time_s": when
    (None without one), "sensor_fault_channels": the bridge channels (0-based) faulty then (empty for a source
    without channels)} from a run's logs ``sensor_fault`` and, if present, ``channel_fault``."""
    t, flag = data["sensor_fault"]
    hit = np.flatnonzero(flag[0] > 0.5)
    if hit.size == 0:
        return {"sensor_fault": False, "sensor_fault_time_s": None, "sensor_fault_channels": []}
    # The law latches on the tick after the reading went bad: the channel flags at or just before that tick.
    t_fault = float(t[hit[0]])
    channels = []
    if "channel_fault" in data:
        tc, cf = data["channel_fault"]
        bad = np.flatnonzero(np.any(cf > 0.5, axis=0) & (tc <= t_fault + 1e-12))
        if bad.size:
            channels = [int(c) for c in np.flatnonzero(cf[:, bad[0]] > 0.5)]
            t_fault = float(tc[bad[0]])
    return {"sensor_fault": True, "sensor_fault_time_s": t_fault, "sensor_fault_channels": channels}


def EncoderFaultReport(data: dict) -> dict:
    """{"encoder_fault": whether the encoder monitor stopped the drives, "encoder_fault_time_s": when (None
    without), "encoder_fault_joints": the joints (0-based) whose encoders stopped} from a run's ``encoder_fault``
    log (absent without the servo's monitor: no fault)."""
    if "encoder_fault" not in data:
        return {"encoder_fault": False, "encoder_fault_time_s": None, "encoder_fault_joints": []}
    t, flags = data["encoder_fault"]
    hit = np.flatnonzero(np.any(flags > 0.5, axis=0))
    if hit.size == 0:
        return {"encoder_fault": False, "encoder_fault_time_s": None, "encoder_fault_joints": []}
    return {
        "encoder_fault": True,
        "encoder_fault_time_s": float(t[hit[0]]),
        "encoder_fault_joints": [int(j) for j in np.flatnonzero(flags[:, hit[0]] > 0.5)],
    }


def PlotInsertion(run: RunResult, path=None, subtasks: dict | None = None) -> Figure:
    """Contact force and moment at the TCP vs time (filtered as scored), with the success limits (Fig. 14
    analogue); ``subtasks`` (name -> t_start_s, t_end_s) shades and labels the tool change's subtasks."""

    metrics = run.metrics
    t = np.asarray(run.logs["t"])
    F = np.asarray(run.logs["contact_wrench_filtered"])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for i, c in enumerate("xyz"):
        a1.plot(t, F[3 + i], lw=0.9, label=f"f_{c}")
        a2.plot(t, F[i], lw=0.9, label=f"τ_{c}")
    a1.plot(t, np.linalg.norm(F[3:], axis=0), "k", lw=0.8, label="|f|")
    a2.plot(t, np.linalg.norm(F[:3], axis=0), "k", lw=0.8, label="|τ|")
    # Each panel's axis is set by its data; a limit far above the data is named in the legend, off scale, rather
    # than squashing the data to the bottom of the panel.
    limits = (
        (
            a1,
            F[3:],
            ((FORCE_LIMIT_N, "r", "--", "force limit [N]"), (LATERAL_WATCH_N, "orange", ":", "lateral watch [N]")),
        ),
        (a2, F[:3], ((MOMENT_LIMIT_NM, "r", "--", "moment limit [N·m]"),)),
    )
    for a, data, lines in limits:
        norms = np.linalg.norm(data, axis=0)
        good = np.isfinite(norms)
        low, high = (float(data[:, good].min()), float(norms[good].max())) if good.any() else (0.0, 1.0)
        for value, colour, style, name in lines:
            shown = value <= 1.5 * high
            a.axhline(
                value, color=colour, ls=style, lw=0.8, label=f"{name}: {value:g}" + ("" if shown else ", off scale")
            )
            high = max(high, value) if shown else high
        span = max(high - min(low, 0.0), 1e-9)
        a.set_ylim(min(low, 0.0) - 0.05 * span, high + 0.08 * span)
        a.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
        a.grid(alpha=0.3)
    for i, (name, v) in enumerate((subtasks or {}).items()):
        for a in (a1, a2):
            a.axvspan(v["t_start_s"], v["t_end_s"], color="0.85" if i % 2 else "0.93", zorder=0)
        a1.text(
            0.5 * (v["t_start_s"] + v["t_end_s"]),
            0.97,
            name.split("_")[0],
            transform=a1.get_xaxis_transform(),
            ha="center",
            va="top",
            fontsize=7,
        )
    a1.set_ylabel("contact force at the TCP [N]")
    a2.set_ylabel("contact moment [N·m]")
    a2.set_xlabel("t [s]")
    what = "tool change" if subtasks else "insertion"
    a1.set_title(
        f"{what}, sensor {metrics['sensor']}, misalignment dx {metrics['dx_m'] * 1e3:.2f} mm, "
        f"dy {metrics['dy_m'] * 1e3:.2f} mm, dθ {np.degrees(metrics['dtheta_rad']):.2f}°: "
        f"{'success' if metrics['success'] else 'failure'}",
        fontsize=9,
    )
    return SaveFigure(fig, path)


#: The scalar metrics of one insertion (the sweep's columns).
INSERTION_METRICS = (
    "success",
    "seated",
    "saturated",
    "max_force_N",
    "max_moment_Nm",
    "max_lateral_force_N",
    "time_lateral_above_25N_s",
    "final_lateral_force_N",
    "sensor_fault",
    "encoder_fault",
)


def _run(config: InsertionScenario) -> dict:
    m = RunInsertion(config).metrics
    return {k: float(m[k]) for k in INSERTION_METRICS}


def _report(config: InsertionScenario, out) -> dict:
    run = RunInsertion(config)
    PlotInsertion(run, Path(out) / "insertion_wrench.png")
    return run.metrics


def InsertionOutcome(metrics: dict) -> str:
    """The one-line outcome of an insertion's (or a tool change's) ``metrics``: success, seated, peak wrench."""
    return (
        f"{'success' if metrics['success'] else 'failure'}; seated {metrics['seated']}, max |F| "
        f"{metrics['max_force_N']:.1f} N, max |M| {metrics['max_moment_Nm']:.2f} N·m"
    )


def InsertionFault(config, metrics: dict) -> str | None:
    """The line an insertion or a tool change that stopped on a sensor or an encoder fault prints (exit code 1), or
    None: which channel or joint, when, and the peak force."""
    if metrics.get("encoder_fault"):
        joints = ", ".join(str(j + 1) for j in metrics["encoder_fault_joints"])
        return (
            f"encoder fault at t = {metrics['encoder_fault_time_s']:.4f} s (joint {joints} stopped counting): the "
            f"drives stopped; peak |F| {metrics['max_force_N']:.1f} N"
        )
    if not metrics.get("sensor_fault"):
        return None
    channels = ", ".join(str(c + 1) for c in metrics["sensor_fault_channels"]) or "the sensor"
    return (
        f"sensor fault at t = {metrics['sensor_fault_time_s']:.4f} s (channel {channels}): the robot stopped where it "
        f"was commanded; peak |F| {metrics['max_force_N']:.1f} N"
    )


def _summary(config: InsertionScenario, m: dict) -> str:
    return (
        f"insert ({config.sensor.KIND}, dx {config.dx * 1e3:g} mm, dy {config.dy * 1e3:g} mm, "
        f"dθ {np.degrees(config.dtheta):g}°): {InsertionOutcome(m)}, lateral peak {m['max_lateral_force_N']:.1f} N, "
        f"{m['time_lateral_above_25N_s']:.3f} s above 25 N"
    )


SPEC = ScenarioSpec(
    name="insertion",
    description="one tool insertion (subtask 6) with a misalignment, admittance or position",
    config_type=InsertionScenario,
    run=_run,
    operating_point=None,
    units={},
    metrics=INSERTION_METRICS,
    seed_fields=("sensor.bridges.noise_seed", "sensor.noise_seed"),
    report=_report,
    summary=_summary,
    failure=InsertionFault,
)
