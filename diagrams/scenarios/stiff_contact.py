"""An industrial arm pressing on a table under position-based force control (Lange et al. §III, §VI).

The TX90L on its base (six_axis by default: stiff), its TCP pointing down, approaches a table
at ``approach_speed`` (20 mm/s, the paper's) and presses with f_d. The table is a unilateral
spring on the TCP, vertical ``compliance`` (0.003 mm/N, the KR16's vertical figure, here all in
the contact) and lateral ``lateral_compliance`` (0.030 mm/N, anchored where it touched down);
a stiff EE sensor reads its force exactly, at the instant the encoders are read (condition 2).
``PositionBasedForceControl`` updates its state at ``force_period`` (4 ms, an RSI cycle) on the vertical
axis only (eq. 33: x, y position-controlled), x from the model's kinematics of the joint
encoders (the mount's deflection is then part of the compliance, as the paper's joint
compliance is); its x_d goes through damped-least-squares IK to the joint position loop at
400 µs: the real position loop G(z), a lag of ~1/ik_gain. The encoders are the station's
``motor_state``: with ``station.elastic_joints.enabled`` they sit before the joint springs (the
paper's KR16 case, the joint compliance then part of C), else on the joints.

The force law's x_d is held for its 4 ms period, as a real RSI cycle holds it (``hold_force_law``):
the law acts at every tenth plant tick, inside a 400 µs update (its ``tick``), so that its instants
are exactly the loop's; the IK, sampling at the same instant, reads the previous x_d there and the
new one from its next tick on. ``hold_force_law: false`` gives the loop as first built: x_d direct
feedthrough, re-read by the IK every 400 µs on that instant's x and f, which leaks the law at
2.5 kHz and raised the arm's Ĉ/C limit from 7.3 to 19 (``diagrams/studies/stiff_contact_stability.py``).

Metrics: the force's overshoot over f_d, its settling time (last exit from ±2 % of f_d after
the first contact) and its steady-state error; impact peak; diverged.

Examples:
    >>> from basesense.diagrams.scenarios.stiff_contact import StiffContactScenario, RunStiffContact
    >>> m = RunStiffContact(StiffContactScenario(ratio=1.0)).metrics  # doctest: +SKIP
    >>> abs(m["steady_state_error_N"]) < 0.5  # doctest: +SKIP
    True
"""

import copy
from dataclasses import dataclass, field

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource,
    Demultiplexer,
    LogVectorOutput,
    Multiplexer,
    TrajectorySource,
)

from basesense.diagrams.analysis.divergence import AdvanceChecked, DivergenceError, MonitorDivergence
from basesense.diagrams.analysis.linearize import _discrete_vector, _set_discrete_vector
from basesense.diagrams.analysis.plots import SaveFigure
from basesense.diagrams.analysis.run_result import RunResult
from basesense.diagrams.analysis.stability import BisectEnvelope
from basesense.diagrams.scenarios.insertion import R_WTCP, TX90L_START_GUESS
from basesense.plants.arm_profile import LoadArm
from basesense.plants.station import MakeStation, StationConfig
from basesense.plants.table_contact import AddTableContact, TableContactConfig
from basesense.plants.validation import ConfigError, check_duration, check_scalar, check_vector, field_prefix
from basesense.systems.arm_model import ArmModel, ModelTcpPosition
from basesense.systems.differential_ik import DampedLeastSquaresIK, SolvePose
from basesense.systems.joint_pd_controller import JointPdController
from basesense.systems.position_based_force_control import PositionBasedForceControl
from basesense.systems.tcp_path import TcpPath


def _station() -> StationConfig:
    return StationConfig(arm="tx90l", mount="six_axis")


@dataclass
class StiffContactScenario:
    """Pressing on a table.

    Attributes:
        station: The arm on its base.
        table_height: z of the table's surface [m].
        tcp_xy: Where the TCP presses [m] (W).
        start_height: TCP height above the table at the start [m].
        approach_speed: Approach speed [m/s].
        approach_depth: How far below the table the reference goes [m] (so that contact is certain, §IV-B).
        compliance: Vertical compliance of the contact [m/N].
        lateral_compliance: Lateral compliance of the contact [m/N].
        force_desired: f_d, the table's push on the TCP (up) [N].
        ratio: Ĉ/C on the vertical axis [-].
        lag: 1: the force one force-control tick late.
        force_period: Period of the force law [s].
        hold_force_law: The law's x_d held for ``force_period`` (a real controller cycle); False: direct
            feedthrough, re-read by the IK every plant step (the loop as first built, module docstring).
        contact_threshold: |f| above which the TCP is in contact [N].
        joint_kp, joint_kd, joint_ki: Joint position loop gains (joint side) [N·m/rad, N·m·s/rad, N·m/(rad·s)]:
            the integral makes the loop reach its command under load (G(1) = I, which eq. 27 needs; zero
            gives the PD loop's bias). With elastic joints the loop acts on the rotor alone at first, and
            its damping must stay below B/h (B = G² J_m, h the step; ``ELASTIC_JOINT_KD`` is B/(2h)).
        ik_gain: Differential IK gain [1/s].
        duration: Simulated time [s] (at most ``MAX_SIMULATED_TIME``, 3600 s).
        settle_band: Band around f_d for the settling time [-] (0.02: ±2 %).
        limit: None, or a bracket [stable, unstable] of Ĉ/C: the run's report (``basesense press --limit``,
            ``basesense run stiff_contact``) also bisects the linearized loop's Ĉ/C limit between them and checks
            it by simulation from the equilibrium (``diagrams/studies/stiff_contact_stability.py``).
    """

    station: StationConfig = field(default_factory=_station)
    table_height: float = 0.2
    tcp_xy: list[float] = field(default_factory=lambda: [0.7, 0.0])
    start_height: float = 0.004
    approach_speed: float = 0.02
    approach_depth: float = 0.002
    compliance: float = 3e-6
    lateral_compliance: float = 3e-5
    force_desired: float = 50.0
    ratio: float = 1.0
    lag: int = 0
    force_period: float = 4e-3
    hold_force_law: bool = True
    contact_threshold: float = 2.0
    joint_kp: list[float] = field(default_factory=lambda: [1.2e5, 1.2e5, 6e4, 6e3, 6e3, 1.6e3])
    joint_kd: list[float] = field(default_factory=lambda: [800.0, 3000.0, 1000.0, 40.0, 30.0, 8.0])
    joint_ki: list[float] = field(default_factory=lambda: [1.2e6, 1.2e6, 6e5, 6e4, 6e4, 1.6e4])
    ik_gain: float = 100.0
    duration: float = 1.0
    settle_band: float = 0.02
    limit: list[float] | None = None

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        with field_prefix("station."):
            self.station.validate()
        if self.limit is not None:
            check_vector("limit", self.limit, size=2, positive=True)
            if not self.limit[0] < self.limit[1]:
                raise ConfigError(
                    f"limit: STABLE {self.limit[0]:g} and UNSTABLE {self.limit[1]:g} need 0 < STABLE < UNSTABLE"
                )
        check_vector("tcp_xy", self.tcp_xy, size=2)
        for name in (
            "start_height",
            "approach_speed",
            "compliance",
            "lateral_compliance",
            "force_desired",
            "ratio",
            "force_period",
            "ik_gain",
            "duration",
            "settle_band",
        ):
            check_scalar(name, getattr(self, name), positive=True)
        check_duration("duration", self.duration)
        for name in ("approach_depth", "contact_threshold"):
            check_scalar(name, getattr(self, name), nonnegative=True)
        check_scalar("table_height", self.table_height)
        for name in ("joint_kp", "joint_kd", "joint_ki"):
            check_vector(name, getattr(self, name), size=6, nonnegative=True)
        if self.station.elastic_joints.enabled:
            bound = RotorInertia(self.station.arm) / self.station.time_step
            if np.any(np.asarray(self.joint_kd) >= bound):
                raise ConfigError(
                    f"joint_kd: with elastic joints (station.elastic_joints.enabled) the motor-side damping must stay "
                    f"below B/h = "
                    f"{np.round(bound, 1).tolist()} N·m·s/rad (the delayed derivative on the rotor "
                    f"alone diverges beyond); ELASTIC_JOINT_KD is B/(2h)"
                )


def RotorInertia(arm: str) -> np.ndarray:
    """Reflected rotor inertia G² J_m per joint [kg·m²] of ``arm`` (a built-in name or a profile's path)."""
    return LoadArm(arm).reflected_rotor_inertia()


#: Joint loop damping for the TX90L with elastic joints at the 400 µs step: B/(2h) [N·m·s/rad].
ELASTIC_JOINT_KD = [250.0, 250.0, 187.5, 40.0, 40.0, 15.6]
#: Joint loop stiffness with elastic joints: a fifth of the rigid default, so that the motor-side damping
#: still damps the links [N·m/rad].
ELASTIC_JOINT_KP = [2.4e4, 2.4e4, 1.2e4, 1.2e3, 1.2e3, 320.0]
#: Ki / Kp of the joint loop with elastic joints [1/s]. A PID on an axis of inertia M is stable only while
#: Ki / Kp < Kd / M (Routh on M s³ + Kd s² + Kp s + Ki); with Kd capped at B/(2h) that is 17.7 1/s on joint 2 at the
#: pressing pose (M₂₂ 14.1 kg·m²), so 8 1/s leaves a margin of 2.2. The 20 1/s used before held only because the
#: motors' step then dragged the joints to ground (``plants/elastic_joints.py``).
ELASTIC_JOINT_KI_RATE = 8.0
#: A pressing run with elastic joints long enough to settle [s]: at that integral the force settles to ±2 % in
#: 2.1 s from the 20 mm/s approach (Ĉ = 3 C; 1.7 s while the friction anchor let loaded elastic joints slide), and
#: the operating point must lie within 2 % of f_d.
ELASTIC_JOINT_PRESS_DURATION = 3.0


def WithElasticJoints(s: "StiffContactScenario") -> "StiffContactScenario":
    """A copy of ``s`` on elastic joints (``plants/elastic_joints.py``) with the joint loop retuned for them
    (``ELASTIC_JOINT_KP``, ``ELASTIC_JOINT_KD``, Ki = ``ELASTIC_JOINT_KI_RATE`` · Kp): the compliance C then has a
    joint part J K⁻¹ Jᵀ besides the table's (Ĉ/C stays relative to the table's, ``compliance``)."""
    t = copy.deepcopy(s)
    t.station.elastic_joints.enabled = True
    t.joint_kp, t.joint_kd = list(ELASTIC_JOINT_KP), list(ELASTIC_JOINT_KD)
    t.joint_ki = [ELASTIC_JOINT_KI_RATE * k for k in ELASTIC_JOINT_KP]
    return t


def MakeStiffContactDiagram(s: StiffContactScenario, path: TcpPath | None = None, sensed=(0, 0, 1)):
    """(diagram, handles) of the pressing run.

    ``path`` replaces the approach (a TcpPath from the start pose, position [m] and rotation vector
    [rad]); ``sensed`` are the force-controlled axes of W (eq. 33; none: pure position control). The handle
    ``log`` records, each time step, the table's force on the TCP [N] (W, 3), the model's TCP position from the
    encoders [m] (3) and the encoders' state [rad, rad/s] (12: motor side with elastic joints).
    """
    s.validate()
    cfg = copy.deepcopy(s.station)
    model = ArmModel(cfg.arm)
    x_t, y_t = s.tcp_xy
    z0 = s.table_height + s.start_height
    q0 = SolvePose(model, [x_t, y_t, z0], R_WTCP, TX90L_START_GUESS)
    cfg.q0 = q0.tolist()
    station = MakeStation(cfg)
    h = cfg.time_step
    b = DiagramBuilder()
    sd = b.AddNamedSystem("station", station.diagram)
    table = AddTableContact(
        b,
        sd,
        station.tcp_frame,
        config=TableContactConfig(
            height=s.table_height, compliance=s.compliance, lateral_compliance=s.lateral_compliance
        ),
        period=h,
    )
    # Measured pose: the model's TCP from the encoders (condition 2: read in the same tick as the force).
    tcp = b.AddNamedSystem("model_tcp", ModelTcpPosition(model))
    b.Connect(sd.GetOutputPort("motor_state"), tcp.get_input_port())
    if path is None:
        path = TcpPath(np.r_[x_t, y_t, z0, 0, 0, 0])
        path.move_to(np.r_[x_t, y_t, s.table_height - s.approach_depth, 0, 0, 0], s.approach_speed, 0.5)
        path.dwell(max(0.0, s.duration - path.time))
    ref = b.AddNamedSystem("reference", TrajectorySource(path.trajectory()))
    ref_split = b.AddNamedSystem("reference_split", Demultiplexer([3, 3]))
    b.Connect(ref.get_output_port(), ref_split.get_input_port())
    C_hat = np.diag([1e-12, 1e-12, s.ratio * s.compliance])
    pbfc = b.AddNamedSystem(
        "force_control",
        PositionBasedForceControl(
            C_hat,
            s.force_period,
            [x_t, y_t, z0],
            sensed=list(sensed),
            lag=s.lag,
            contact_threshold=s.contact_threshold,
            held_output=s.hold_force_law,
            tick=h,
        ),
    )
    b.Connect(tcp.get_output_port(), pbfc.GetInputPort("pose"))
    b.Connect(table.GetOutputPort("force"), pbfc.GetInputPort("wrench"))
    b.Connect(ref_split.get_output_port(0), pbfc.GetInputPort("reference"))
    fd = b.AddNamedSystem("force_desired", ConstantVectorSource([0.0, 0.0, s.force_desired]))
    b.Connect(fd.get_output_port(), pbfc.GetInputPort("wrench_desired"))
    ik = b.AddNamedSystem("differential_ik", DampedLeastSquaresIK(model, R_WTCP, q0, h, gain=s.ik_gain))
    b.Connect(pbfc.GetOutputPort("pose_desired"), ik.GetInputPort("position_desired"))
    G = station.gear_ratios()
    ki = s.joint_ki if any(k > 0 for k in s.joint_ki) else None
    pd = b.AddNamedSystem("joint_position_loop", JointPdController(s.joint_kp, s.joint_kd, G, h, ki=ki))
    b.Connect(ik.GetOutputPort("joint_desired_state"), pd.GetInputPort("desired_state"))
    b.Connect(sd.GetOutputPort("motor_state"), pd.GetInputPort("joint_state"))
    gravity = model.inverse_dynamics(q0)[1]
    ff = b.AddNamedSystem("gravity_feedforward", ConstantVectorSource(gravity))
    b.Connect(ff.get_output_port(), pd.GetInputPort("feedforward_torque"))
    b.Connect(pd.get_output_port(), sd.GetInputPort("motor_torque_command"))
    both = b.AddNamedSystem("log_mux", Multiplexer([3, 3, 12]))
    b.Connect(table.GetOutputPort("force"), both.get_input_port(0))
    b.Connect(tcp.get_output_port(), both.get_input_port(1))
    b.Connect(sd.GetOutputPort("motor_state"), both.get_input_port(2))
    log = LogVectorOutput(both.get_output_port(), b, h)
    diagram = b.Build()
    return diagram, {"station": station, "pd": pd, "gravity": gravity, "G": G, "q0": q0, "log": log}


def StartPressing(diagram, hd) -> Simulator:
    """A Simulator of ``MakeStiffContactDiagram``'s diagram, initialized at the start pose: the arm (and its
    mount) at rest under gravity, the joint loop's integral already holding the gravity torque."""
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    hd["station"].SetInitialState(ctx, q0=hd["q0"], mount_at_rest=True)
    hd["pd"].GetMyMutableContextFromRoot(ctx).SetDiscreteState(0, hd["gravity"] / hd["G"])
    sim.Initialize()
    return sim


def RunStiffContact(s: StiffContactScenario) -> RunResult:
    """Simulates the approach and the pressing: JSON-ready metrics [N, s, m] (a diverging run is reported in them,
    ``diverged``) and the logs ``t`` [s], ``force_N`` (the table's force on the TCP) and ``tcp_z_m`` (the TCP's
    height from the encoders)."""
    diagram, hd = MakeStiffContactDiagram(s)
    sim = StartPressing(diagram, hd)
    ctx = sim.get_mutable_context()
    monitor = MonitorDivergence(sim, diagram, 1e6, check_every=25)
    diverged = False
    try:
        AdvanceChecked(sim, monitor, s.duration)
    except DivergenceError:
        diverged = True
    lg = hd["log"].FindLog(ctx)
    t, data = lg.sample_times(), lg.data()
    f = data[2]
    touched = np.nonzero(f > s.contact_threshold)[0]
    m = {"ratio": s.ratio, "lag": s.lag, "diverged": diverged or bool(np.any(~np.isfinite(f)) or f.max() > 1e5)}
    logs = {"t": np.array(t), "force_N": np.array(f), "tcp_z_m": np.array(data[5])}
    if touched.size == 0:
        m.update(contact=False)
        return RunResult(m, logs)
    t_touch = float(t[touched[0]])
    after = t >= t_touch
    band = s.settle_band * s.force_desired
    outside = np.nonzero(after & (np.abs(f - s.force_desired) > band))[0]
    settle = float(t[outside[-1]] - t_touch) if outside.size else 0.0
    tail = f[t >= t[-1] - 0.1]
    m.update(
        contact=True,
        touch_time_s=t_touch,
        impact_peak_N=float(f[after][: int(0.02 / (t[1] - t[0]))].max()),
        overshoot=float((f[after].max() - s.force_desired) / s.force_desired),
        settling_time_s=settle,
        settled=bool(outside.size == 0 or t[outside[-1]] < t[-1] - 0.1),
        steady_state_error_N=float(tail.mean() - s.force_desired),
        final_force_N=float(f[-1]),
    )
    return RunResult(m, logs)


def StableRatioRange(s: StiffContactScenario, settles: float, fails: float, *, rel_tol: float = 0.05) -> dict:
    """Bisects by simulation the largest Ĉ/C at which the pressing still settles at f_d (the real position
    loop has no closed form): between a ratio that settles and one that does not (rings, bounces off the
    table or diverges). Returns {"largest_settling", "smallest_failing", "runs"}."""

    def ok(r: float) -> bool:
        t = copy.deepcopy(s)
        t.ratio = r
        m = RunStiffContact(t).metrics
        return bool(m.get("contact") and m.get("settled") and not m["diverged"])

    lo, hi, n = BisectEnvelope(ok, settles, fails, rel_tol=rel_tol)
    return {"largest_settling": lo, "smallest_failing": hi, "runs": n}


def PlotStiffContact(run: RunResult, path=None) -> Figure:
    """Contact force and TCP height vs time of a ``RunStiffContact`` run."""

    metrics, t = run.metrics, np.asarray(run.logs["t"])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    a1.plot(t, run.logs["force_N"], lw=0.9)
    a1.set_ylabel("table force on the TCP [N]")
    a2.plot(t, 1e3 * np.asarray(run.logs["tcp_z_m"]), lw=0.9)
    a2.set_ylabel("TCP z from the encoders [mm]")
    a2.set_xlabel("t [s]")
    a1.set_title(
        f"pressing on the table, Ĉ/C = {metrics['ratio']:g}, lag {metrics['lag']}: overshoot "
        f"{100 * metrics.get('overshoot', float('nan')):.0f} %, "
        f"settling {metrics.get('settling_time_s', 0):.2f} s, "
        f"error {metrics.get('steady_state_error_N', float('nan')):.2f} N",
        fontsize=9,
    )
    for a in (a1, a2):
        a.grid(alpha=0.3)
    return SaveFigure(fig, path)


def PressingOperatingPoint(s: StiffContactScenario, settle_ratio: float = 3.0) -> dict:
    """The settled pressing state: {"time" [s], "state" (the diagram's discrete state), "force_N",
    "settle_ratio"}, from a run of ``s`` at Ĉ/C = ``settle_ratio`` (stable) for ``s.duration``."""
    t = copy.deepcopy(s)
    t.ratio = settle_ratio
    diagram, hd = MakeStiffContactDiagram(t)
    sim = StartPressing(diagram, hd)
    ctx = sim.get_mutable_context()
    sim.AdvanceTo(t.duration)
    f = (
        diagram.GetSubsystemByName("table")
        .GetOutputPort("force")
        .Eval(diagram.GetSubsystemByName("table").GetMyContextFromRoot(ctx))
    )
    if abs(f[2] - s.force_desired) > 0.02 * s.force_desired:
        raise RuntimeError(
            f"pressing operating point: the run at Ĉ/C = {settle_ratio:g} ends at {f[2]:.2f} N, "
            f"not at f_d = {s.force_desired:g} N; lengthen duration or lower settle_ratio"
        )
    return {
        "time": ctx.get_time(),
        "state": _discrete_vector(ctx),
        "force_N": float(f[2]),
        "settle_ratio": settle_ratio,
    }


def PressingContext(s: StiffContactScenario, op: dict):
    """(diagram, context) of the pressing run at ``s.ratio`` set to the equilibrium ``op``
    (``PressingOperatingPoint``): what the loop is linearized about."""
    diagram, _ = MakeStiffContactDiagram(s)
    ctx = diagram.CreateDefaultContext()
    ctx.SetTime(op["time"])
    _set_discrete_vector(ctx, op["state"])
    return diagram, ctx
