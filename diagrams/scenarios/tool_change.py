"""The tool change as the nine subtasks of Gattringer et al. 2021 §7.1, one cycle.

The tool starts seated in the clamp of ``plants/toolholder.py``, a free body held only by its
contacts and weight; the TCP waits ``approach_height`` above its top. Then:

1. approach: down to the tool's top (force control on: the gripper closes on a tool whose
   position the robot only knows from teaching);
2. engage: the gripper grasps (a weld constraint between gripper and tool is switched on;
   the controller's payload model and gravity feedforward switch to the tool);
3. unlock: the clamp releases (a dwell: the clamp's locking mechanism is not modelled, the
   tool sits in the bore on its contacts);
4. lift: up out of the bore to ``gap`` above the holder (force control on: the bore guides
   the tool out and the admittance lets the robot follow it instead of loading it);
5. displace: the robot moves by the misalignment (dx, dy in the TCP frame, a tilt dθ about
   the TCP x axis) while believing it is still at the holder: the paper's "random
   displacement ... that may have occurred when it was grasped" (the relative pose of tool
   and holder is what matters, and it is the same);
6. insert: down to the seat as in ``diagrams/scenarios/insertion.py`` (force control on);
7. lock: a dwell (as 3);
8. release: the weld is switched off, the payload model back to none;
9. return: back to the start pose, the displacement undone.

Force control is on in 1, 4 and 6, as in the paper; elsewhere ``AdmittanceLaw.SetAxes`` holds
the offset it has (bumpless). Everything else (robot, gains, sources, the success limits)
is the insertion's (``InsertionScenario``, embedded as ``insertion``).

The EE wrench the controller and the success criterion see is the holder's wrench on the
tool at the TCP while the tool is held, zero while it is not (the gripper has no contact
geometry of its own; ``ee_ft`` reads it, the base sensors see it through the arm).

Monte Carlo (``stop_after=6``): subtasks 1-4 do not depend on the misalignment, so their end
state (arm, mount, tool, every controller state) is computed once per configuration and
cached on disk (``CacheDir()``, keyed by the configuration without the misalignment); each
cycle restores it and runs 5 and 6, where the verdict is decided.

Examples:
    >>> from basesense.diagrams.scenarios.tool_change import ToolChangeScenario, RunToolChange
    >>> m = RunToolChange(ToolChangeScenario(dx=5e-4)).metrics  # doctest: +SKIP
    >>> m["success"], sorted(m["subtasks"])[:2]  # doctest: +SKIP
    (True, ['1_approach', '2_engage'])
"""

import copy
import hashlib
import json
import os
import tempfile
import time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.geometry import MeshcatVisualizer
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import InitializeParams, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from basesense.diagrams.analysis.configs import DumpConfig
from basesense.diagrams.analysis.divergence import AdvanceChecked, MonitorDivergence
from basesense.diagrams.analysis.registry import ScenarioSpec
from basesense.diagrams.analysis.run_result import RunResult
from basesense.diagrams.analysis.signals import LowPass
from basesense.diagrams.scenarios.insertion import (
    FORCE_LIMIT_N,
    INSERTION_METRICS,
    LATERAL_WATCH_N,
    MOMENT_LIMIT_NM,
    R_WTCP,
    CheckMisalignment,
    EncoderFaultReport,
    InsertionFault,
    InsertionOutcome,
    InsertionScenario,
    LogPeriod,
    PlotInsertion,
    SensorFaultReport,
    TaughtStart,
)
from basesense.plants.drive import SaturationFlags
from basesense.plants.station import MakeStation
from basesense.plants.toolholder import AddTool, AddToolholder, ToolContactWrench
from basesense.plants.validation import ConfigError, check_scalar, field_prefix
from basesense.systems.admittance_inner_loop import AddAdmittanceInnerLoop
from basesense.systems.arm_model import ArmModel
from basesense.systems.base_sensor_wrench_estimate import AddBaseSensorWrenchEstimate
from basesense.systems.differential_ik import SolvePose
from basesense.systems.parameter_switch import ParameterSwitch
from basesense.systems.tcp_path import TcpPath
from basesense.systems.wrench_sources import NoSensor

SUBTASKS = ("1_approach", "2_engage", "3_unlock", "4_lift", "5_displace", "6_insert", "7_lock", "8_release", "9_return")
#: Subtasks with force control (the paper's 1, 4 and 6).
FORCE_CONTROLLED = ("1_approach", "4_lift", "6_insert")
#: Subtasks with the tool in the gripper.
GRASPED = ("2_engage", "3_unlock", "4_lift", "5_displace", "6_insert", "7_lock")


@dataclass
class ToolChangeScenario:
    """One tool-change cycle (module docstring).

    Attributes:
        insertion: Robot, base, wrench source, gains, holder, insertion speed and limits (its own
            dx, dy, dtheta must stay 0: the misalignment here is the one below).
        dx, dy: Displacement of subtask 5 in the TCP frame [m].
        dtheta: Tilt of subtask 5 about the TCP x axis [rad].
        approach_height: Start height of the TCP above the seated tool's top [m].
        approach_speed: Speed of the approach [m/s].
        return_speed: Speed of the return [m/s].
        engage_time, unlock_time, lock_time, release_time: Dwell of subtasks 2, 3, 7, 8 [s].
        displace_time: Duration of the displacement move [s].
        dwell: Rest at the end of the moving subtasks 1, 4, 5 [s].
        stop_after: Last subtask simulated (1-9); 6 for the Monte Carlo.
        cache: Restore subtasks 1-4 from the on-disk cache when it has them (and store them).
    """

    insertion: InsertionScenario = field(default_factory=InsertionScenario)
    dx: float = 0.0
    dy: float = 0.0
    dtheta: float = 0.0
    approach_height: float = 0.01
    approach_speed: float = 0.02
    return_speed: float = 0.05
    engage_time: float = 0.1
    unlock_time: float = 0.05
    lock_time: float = 0.05
    release_time: float = 0.05
    displace_time: float = 0.2
    dwell: float = 0.05
    stop_after: int = 9
    cache: bool = True

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        with field_prefix("insertion."):
            self.insertion.validate()
        for name in ("dx", "dy", "dtheta"):
            if getattr(self.insertion, name) != 0.0:
                raise ConfigError(f"insertion.{name}: the tool change displaces in subtask 5; set {name} instead")
        CheckMisalignment(self.dx, self.dy, self.dtheta, self.insertion.toolholder.tool_radius)
        for name in ("approach_height", "approach_speed", "return_speed", "displace_time"):
            check_scalar(name, getattr(self, name), positive=True)
        for name in ("engage_time", "unlock_time", "lock_time", "release_time", "dwell"):
            check_scalar(name, getattr(self, name), nonnegative=True)
        if self.stop_after not in range(1, 10):
            raise ConfigError(f"stop_after: {self.stop_after!r} is not a subtask number 1-9")


@dataclass
class Subtask:
    """One subtask's time span [s] and the nominal TCP pose it ends at (position [m], rotation vector [rad])."""

    name: str
    t_start: float
    t_end: float
    p_end: np.ndarray
    theta_end: np.ndarray


def Schedule(s: ToolChangeScenario, taught=(0.0, 0.0, 0.0)) -> tuple[list[Subtask], PiecewisePolynomial]:
    """The nine subtasks in order after the insertion's settle, and the TCP reference [p; θ] through them
    (``systems/tcp_path.py``: straight legs, trapezoidal speed; positions shifted by the ``taught`` offset)."""
    ins, h = s.insertion, s.insertion.toolholder
    x_h, y_h, top = ins.holder_position
    z_grasp = top - h.bore_depth + h.tool_length + ins.standoff  # the seated tool's top (+ the standoff)
    z_start = z_grasp + s.approach_height
    z_lifted = top + ins.gap + h.tool_length
    taught = np.r_[np.asarray(taught, float), 0.0, 0.0, 0.0]
    shift = np.r_[R_WTCP.matrix() @ np.array([s.dx, s.dy, 0.0]), R_WTCP.matrix() @ np.array([s.dtheta, 0.0, 0.0])]

    def pose(z, displaced=False):
        return np.r_[x_h, y_h, z, 0.0, 0.0, 0.0] + (shift if displaced else 0.0) + taught

    path = TcpPath(pose(z_start), t0=ins.settle)
    fast, slow, acc = s.approach_speed, ins.speed, ins.acceleration
    legs = [
        ("1_approach", lambda: path.move_to(pose(z_grasp), fast, acc).dwell(s.dwell)),
        ("2_engage", lambda: path.dwell(s.engage_time)),
        ("3_unlock", lambda: path.dwell(s.unlock_time)),
        ("4_lift", lambda: path.move_to(pose(z_lifted), slow, acc).dwell(s.dwell)),
        ("5_displace", lambda: path.move_to(pose(z_lifted, True), duration=s.displace_time).dwell(s.dwell)),
        ("6_insert", lambda: path.move_to(pose(z_grasp, True), slow, acc).dwell(ins.hold)),
        ("7_lock", lambda: path.dwell(s.lock_time)),
        ("8_release", lambda: path.dwell(s.release_time)),
        ("9_return", lambda: path.move_to(pose(z_start), s.return_speed, acc).dwell(s.dwell)),
    ]
    out = []
    for name, leg in legs:
        t0 = path.time
        leg()
        out.append(Subtask(name, t0, path.time, path.pose[:3] - taught[:3], path.pose[3:]))
    return out, path.trajectory()


def _models(s: ToolChangeScenario) -> tuple[ArmModel, ArmModel]:
    h = s.insertion.toolholder
    arm = s.insertion.station.arm
    return ArmModel(arm), ArmModel(arm, tool_mass=h.tool_mass, p_TcpToolcm=(0.0, 0.0, h.tool_length / 2))


def NominalTcpTool(s: ToolChangeScenario) -> RigidTransform:
    """The tool in the gripper as grasped: its top at the TCP, its z axis back to the gripper."""
    return RigidTransform(RotationMatrix.MakeXRotation(np.pi), [0.0, 0.0, s.insertion.toolholder.tool_length / 2])


def MakeToolChangeDiagram(s: ToolChangeScenario, meshcat=None):
    """(diagram, handles) of one cycle; handles: station, systems to switch, logs, schedule, ..."""
    s.validate()
    ins = s.insertion
    st_cfg = copy.deepcopy(ins.station)
    free_model, tool_model = _models(s)
    schedule = Schedule(s)[0]
    p_start = schedule[0].p_end + [0, 0, s.approach_height]
    q_start = SolvePose(free_model, p_start, R_WTCP, [0.0, 0.6, 1.6, 0.0, 0.9, 0.0])
    st_cfg.q0 = q_start.tolist()
    h = st_cfg.time_step
    X_TcpTool = NominalTcpTool(s)

    def fixtures(plant, arm_instance, tcp_frame):
        tool = AddTool(plant, ins.toolholder, plant.AddModelInstance("tool"))  # a free body of its own
        AddToolholder(plant, ins.toolholder, RigidTransform(list(ins.holder_position)))
        grasp = plant.AddWeldConstraint(
            tcp_frame.body(), tcp_frame.GetFixedPoseInBodyFrame() @ X_TcpTool, tool, RigidTransform()
        )
        return {"tool": tool, "grasp": grasp}

    station = MakeStation(st_cfg, before_finalize=fixtures)
    plant, tool = station.plant, station.extras["tool"]
    q_start, taught = TaughtStart(station, free_model, p_start, q_start)
    b = DiagramBuilder()
    sd = b.AddNamedSystem("station", station.diagram)
    truth = b.AddNamedSystem("contact_truth", ToolContactWrench(plant, tool, X_TcpTool.inverse().translation()))
    b.Connect(sd.GetOutputPort("contact_results"), truth.GetInputPort("contact_results"))
    b.Connect(sd.GetOutputPort("body_poses"), truth.GetInputPort("body_poses"))
    # The EE wrench: the holder's on the tool while it is held.
    ee = b.AddNamedSystem("grasp_switch", ParameterSwitch(6))
    b.Connect(
        b.AddNamedSystem("no_wrench", ConstantVectorSource(np.zeros(6))).get_output_port(), ee.GetInputPort("off")
    )
    b.Connect(truth.get_output_port(), ee.GetInputPort("on"))
    # The wrench source (``none``: the unused ideal EE sensor); a base sensor's compensation follows the grasp.
    estimate = AddBaseSensorWrenchEstimate(
        b,
        sd,
        station,
        model=tool_model,
        config=ins.wrench_estimate_config(),
        free_model=free_model,
        true_ee_wrench=ee.get_output_port(),
    )
    measured, payload = estimate.wrench, estimate.payload_switch
    ff = b.AddNamedSystem("feedforward_switch", ParameterSwitch(6))
    for port, model in (("off", free_model), ("on", tool_model)):
        src = b.AddNamedSystem(f"gravity_{port}", ConstantVectorSource(model.inverse_dynamics(q_start)[1]))
        b.Connect(src.get_output_port(), ff.GetInputPort(port))
    ref = b.AddNamedSystem("tcp_reference", TrajectorySource(Schedule(s, taught)[1]))
    split = b.AddNamedSystem("reference_split", Demultiplexer([3, 3]))
    b.Connect(ref.get_output_port(), split.get_input_port())
    G = station.gear_ratios()
    loop = AddAdmittanceInnerLoop(
        b,
        sd,
        station,
        model=tool_model,
        config=ins.inner_loop_config(),
        measured_wrench=measured,
        position_reference=split.get_output_port(0),
        feedforward_torque=ff.get_output_port(),
        R_WE=R_WTCP,
        q_start=q_start,
        rotation_reference=split.get_output_port(1),
        wrench_valid=estimate.valid if not isinstance(ins.sensor, NoSensor) else None,
    )
    law, pd = loop.law, loop.joint_loop
    p = LogPeriod(ins.log_period, h)
    logs = {
        "ee_wrench": LogVectorOutput(ee.get_output_port(), b, p),
        "measured_wrench": LogVectorOutput(measured, b, p),
        "pose_offset": LogVectorOutput(law.GetOutputPort("pose_offset"), b, p),
        "saturated": LogVectorOutput(sd.GetOutputPort("saturation_excess"), b, h),
        "sensor_fault": LogVectorOutput(law.GetOutputPort("sensor_fault"), b, h),
    }
    if "reconstruction" in estimate.systems:  # every tick: a fault between samples must not go unseen
        logs["channel_fault"] = LogVectorOutput(estimate.systems["reconstruction"].GetOutputPort("channel_fault"), b, h)
    if loop.encoder_monitor is not None:
        logs["encoder_fault"] = LogVectorOutput(loop.encoder_monitor.GetOutputPort("encoder_fault"), b, h)
    if meshcat is not None:  # watch it: pydrake.geometry.StartMeshcat()
        MeshcatVisualizer.AddToBuilder(b, sd.GetOutputPort("query_object"), meshcat)
    diagram = b.Build()
    switches = [x for x in (ee, ff, payload) if x is not None]
    return diagram, {
        "station": station,
        "law": law,
        "pd": pd,
        "loop": loop,
        "switches": switches,
        "grasp": station.extras["grasp"],
        "tool": tool,
        "logs": logs,
        "schedule": schedule,
        "q_start": q_start,
        "taught": taught,
        "gravity": free_model.inverse_dynamics(q_start)[1],
        "G": G,
    }


def CacheDir() -> Path:
    """Where the pre-insertion states are cached (the system's temporary folder)."""
    return Path(tempfile.gettempdir()) / "basesense_tool_change"


def _cache_key(s: ToolChangeScenario) -> str:
    """The configuration without the misalignment, and the library's source (a changed model is a new key). The
    configuration as ``DumpConfig`` writes it: every typed variant with its tag, so two alternatives without fields
    (the EE sensor, none) are two keys."""
    keyed, defaults = copy.deepcopy(s), ToolChangeScenario()
    for k in ("dx", "dy", "dtheta", "stop_after", "cache"):
        setattr(keyed, k, getattr(defaults, k))
    digest = hashlib.sha256(DumpConfig(keyed).encode())
    root = Path(__file__).resolve().parents[2]  # the folder holding plants/, systems/, diagrams/
    for path in sorted(p for pkg in ("plants", "systems", "diagrams") for p in (root / pkg).rglob("*.py")):
        digest.update(path.read_bytes())
    return digest.hexdigest()[:20]


def _set_grasp(ctx, hd, on: bool) -> None:
    plant = hd["station"].plant
    plant.SetConstraintActiveStatus(plant.GetMyMutableContextFromRoot(ctx), hd["grasp"], on)
    for sw in hd["switches"]:
        sw.Set(sw.GetMyMutableContextFromRoot(ctx), on)


def _seat_tool(ctx, s: ToolChangeScenario, hd) -> None:
    ins, h = s.insertion, s.insertion.toolholder
    x_h, y_h, top = ins.holder_position
    pc = hd["station"].plant.GetMyMutableContextFromRoot(ctx)
    hd["station"].plant.SetFreeBodyPose(
        pc, hd["tool"], RigidTransform([x_h, y_h, top - h.bore_depth + h.tool_length / 2 + 1e-6])
    )


def _tool_bottom_above_seat(ctx, s: ToolChangeScenario, hd) -> float:
    ins, h = s.insertion, s.insertion.toolholder
    pc = hd["station"].plant.GetMyContextFromRoot(ctx)
    bottom = hd["tool"].EvalPoseInWorld(pc) @ np.array([0.0, 0.0, -h.tool_length / 2])
    return float(bottom[2] - (ins.holder_position[2] - h.bore_depth))


def _score(Ff, S, h) -> dict:
    """Peaks of the filtered EE wrench ``Ff`` (6 x samples, every ``h`` [s]) and the saturation flags ``S``."""
    f, m, lat = (np.linalg.norm(Ff[3:], axis=0), np.linalg.norm(Ff[:3], axis=0), np.linalg.norm(Ff[3:5], axis=0))
    return {
        "max_force_N": float(f.max(initial=0.0)),
        "max_moment_Nm": float(m.max(initial=0.0)),
        "max_lateral_force_N": float(lat.max(initial=0.0)),
        "time_lateral_above_25N_s": float(np.sum(lat > LATERAL_WATCH_N) * h),
        "final_lateral_force_N": float(lat[-1]) if lat.size else 0.0,
        "saturated": bool(np.any(S > 0.5)),
    }


def RunToolChange(s: ToolChangeScenario, meshcat=None) -> RunResult:
    """Simulates the cycle up to ``stop_after`` and scores it: JSON-ready metrics (N, N·m, m, s) and the logs ``t``
    [s] (k) and ``contact_wrench_filtered`` (6 x k: the true EE wrench [τ (N·m); f (N)], filtered as scored).

    ``subtasks[name]`` holds each subtask's wall time and its peaks of the true EE wrench (after
    the insertion's ``filter_ms`` low-pass). ``success``: the tool seated at the end of subtask 6
    and, throughout, |F| < 100 N, |M| < 20 N·m and no drive saturated (from the end of the settle).

    Raises:
        DivergenceError: the simulation diverged (named signal and time).
    """
    diagram, hd = MakeToolChangeDiagram(s, meshcat)
    if meshcat is not None:
        meshcat.StartRecording()
    ins, h = s.insertion, s.insertion.station.time_step
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    law_ctx = hd["law"].GetMyMutableContextFromRoot(ctx)
    schedule = [sub for sub in hd["schedule"] if int(sub.name[0]) <= s.stop_after]
    cache = CacheDir() / f"{_cache_key(s)}.npz"
    subtasks, restored = {}, False
    if s.cache and s.stop_after >= 5 and cache.exists():
        try:  # all of it read and checked before any of it is set
            with np.load(cache, allow_pickle=False) as data:
                saved = {k: data[k] for k in data.files}
            x = [np.asarray(saved[f"x{i}"], float) for i in range(ctx.num_discrete_state_groups())]
            if any(xi.shape != (ctx.get_discrete_state(i).size(),) for i, xi in enumerate(x)):
                raise ValueError("its state does not fit this diagram")
            t_saved, done = float(saved["time"]), json.loads(str(saved["subtasks"]))
        except (OSError, EOFError, KeyError, ValueError, zipfile.BadZipFile) as e:
            raise ConfigError(
                f"{cache}: a corrupt or foreign tool-change cache ({type(e).__name__}: {e}); delete it "
                "(the next run rebuilds it)"
            ) from None
        ctx.SetTime(t_saved)
        for i, xi in enumerate(x):
            ctx.SetDiscreteState(i, xi)
        _set_grasp(ctx, hd, True)
        hd["law"].SetAxes(law_ctx, np.zeros(6))
        subtasks = done
        schedule = [sub for sub in schedule if sub.name not in subtasks]
        restored = True
    else:
        hd["station"].SetInitialState(ctx, q0=hd["q_start"], mount_at_rest=True)
        _seat_tool(ctx, s, hd)
        _set_grasp(ctx, hd, False)
        hd["loop"].SetHoldingTorque(hd["station"], ctx, hd["gravity"])
        hd["law"].SetAxes(law_ctx, np.zeros(6))
    # A restored context is mid-run: its initialization events (the friction's presliding anchors, the
    # bridges' first sample, the noise generators) would reset state the cache carries.
    sim.Initialize(InitializeParams(suppress_initialization_events=restored))
    monitor = MonitorDivergence(sim, diagram, 1e6, check_period=25 * ins.station.time_step)
    if not restored:
        AdvanceChecked(sim, monitor, ins.settle)
    seated_after_insert = None
    for sub in schedule:
        _set_grasp(ctx, hd, sub.name in GRASPED)
        hd["law"].SetAxes(law_ctx, ins.axes() if sub.name in FORCE_CONTROLLED else np.zeros(6))
        wall = time.perf_counter()
        AdvanceChecked(sim, monitor, sub.t_end)
        subtasks[sub.name] = {
            "t_start_s": float(sub.t_start),
            "t_end_s": float(sub.t_end),
            "wall_s": time.perf_counter() - wall,
            "tool_bottom_above_seat_m": _tool_bottom_above_seat(ctx, s, hd),
        }  # at its end
        if sub.name == "6_insert":
            seated_after_insert = _tool_bottom_above_seat(ctx, s, hd)
        if sub.name == "4_lift" and s.cache and not restored and s.stop_after >= 5:
            _score_into(subtasks, hd, ctx, h, ins.filter_ms, ins.settle, LogPeriod(ins.log_period, h))
            cache.parent.mkdir(parents=True, exist_ok=True)
            tmp = cache.with_suffix(f".{os.getpid()}.tmp.npz")
            np.savez(
                tmp,
                time=ctx.get_time(),
                subtasks=json.dumps(subtasks),
                **{f"x{i}": ctx.get_discrete_state(i).value() for i in range(ctx.num_discrete_state_groups())},
            )
            tmp.replace(cache)  # atomic: parallel workers may race to write it
    _score_into(subtasks, hd, ctx, h, ins.filter_ms, ins.settle, LogPeriod(ins.log_period, h))
    height = _tool_bottom_above_seat(ctx, s, hd) if seated_after_insert is None else seated_after_insert
    seated = s.stop_after >= 6 and height < ins.seat_tolerance
    peaks = {k: max(v[k] for v in subtasks.values()) for k in ("max_force_N", "max_moment_Nm", "max_lateral_force_N")}
    sat = any(v["saturated"] for v in subtasks.values())
    faults = {
        k: (lg.FindLog(ctx).sample_times(), lg.FindLog(ctx).data())
        for k, lg in hd["logs"].items()
        if k in ("sensor_fault", "channel_fault", "encoder_fault")
    }
    fault = {**SensorFaultReport(faults), **EncoderFaultReport(faults)}
    metrics = {
        "sensor": ins.sensor.KIND,
        "dx_m": s.dx,
        "dy_m": s.dy,
        "dtheta_rad": s.dtheta,
        "stop_after": s.stop_after,
        "restored_subtasks_1_to_4": restored,
        "seated": bool(seated),
        "tool_bottom_above_seat_m": height,
        **peaks,
        "time_lateral_above_25N_s": float(sum(v["time_lateral_above_25N_s"] for v in subtasks.values())),
        "final_lateral_force_N": list(subtasks.values())[-1]["final_lateral_force_N"] if subtasks else 0.0,
        "saturated": sat,
        "filter_ms": ins.filter_ms,
        "success": bool(
            seated
            and peaks["max_force_N"] < FORCE_LIMIT_N
            and peaks["max_moment_Nm"] < MOMENT_LIMIT_NM
            and not sat
            and not fault["sensor_fault"]
            and not fault["encoder_fault"]
        ),
        "within_force_limit": bool(peaks["max_force_N"] < FORCE_LIMIT_N and peaks["max_moment_Nm"] < MOMENT_LIMIT_NM),
        **fault,
        "subtasks": subtasks,
    }
    if meshcat is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()  # replay it in the browser
    lg = hd["logs"]["ee_wrench"].FindLog(ctx)
    logs = {
        "t": np.array(lg.sample_times()),
        "contact_wrench_filtered": LowPass(lg.data(), LogPeriod(ins.log_period, h), ins.filter_ms * 1e-3),
    }
    return RunResult(metrics, logs)


def _score_into(subtasks: dict, hd, ctx, h: float, filter_ms: float, settle: float, p: float) -> None:
    """Fills each simulated subtask's peaks from the logs (the ones not scored yet); ``h`` the control tick
    (the saturation log's period), ``p`` the other logs' [s]."""
    lg = hd["logs"]["ee_wrench"].FindLog(ctx)
    t, F = lg.sample_times(), lg.data()
    if t.size == 0:
        return
    Ff = LowPass(F, p, filter_ms * 1e-3)
    sat = hd["logs"]["saturated"].FindLog(ctx)
    t_sat, S = sat.sample_times(), SaturationFlags(sat.data())
    f_meas = np.linalg.norm(hd["logs"]["measured_wrench"].FindLog(ctx).data()[3:], axis=0)
    for v in subtasks.values():
        if "max_force_N" in v:
            continue
        sel = (t >= v["t_start_s"]) & (t < v["t_end_s"] + 0.5 * p) & (t >= settle)
        sel_sat = (t_sat >= v["t_start_s"]) & (t_sat < v["t_end_s"] + 0.5 * h) & (t_sat >= settle)
        v.update(_score(Ff[:, sel], S[:, sel_sat], p))
        v["max_measured_force_N"] = float(f_meas[sel].max(initial=0.0))  # what the law saw (unfiltered)


def _run(config: ToolChangeScenario) -> dict:
    m = RunToolChange(config).metrics
    insert = m["subtasks"].get("6_insert", {})
    return {
        **{k: float(m[k]) for k in INSERTION_METRICS},
        "restored": float(m["restored_subtasks_1_to_4"]),
        "insert_wall_s": insert.get("wall_s", float("nan")),
    }


def _report(config: ToolChangeScenario, out) -> dict:
    run = RunToolChange(config)
    PlotInsertion(run, Path(out) / "tool_change_wrench.png", subtasks=run.metrics["subtasks"])
    return run.metrics


def _summary(config: ToolChangeScenario, m: dict) -> str:
    lines = [
        f"tool change ({config.insertion.sensor.KIND}, dx {config.dx * 1e3:g} mm, dy {config.dy * 1e3:g} mm, "
        f"dθ {np.degrees(config.dtheta):g}°): {InsertionOutcome(m)}"
    ]
    for name, v in m["subtasks"].items():
        lines.append(
            f"  {name:11s} {v['t_end_s'] - v['t_start_s']:5.2f} s simulated, {v['wall_s']:6.1f} s wall, "
            f"peak |F| {v['max_force_N']:6.1f} N"
        )
    return "\n".join(lines)


SPEC = ScenarioSpec(
    name="tool_change",
    description="the nine tool-change subtasks (stop_after=6: the Monte Carlo's insertion "
    "from the cached state after the lift)",
    config_type=ToolChangeScenario,
    run=_run,
    operating_point=None,
    units={},
    metrics=(*INSERTION_METRICS, "restored", "insert_wall_s"),
    seed_fields=(),  # the noise seeds are part of the cached state's key: one realization per configuration
    report=_report,
    summary=_summary,
    failure=InsertionFault,
)
