"""Identifying the TX90L's joint and table compliance from pressing data (Lange et al. §II-E, eqs. 18, 22).

The arm, with elastic joints (``plants/elastic_joints.py``), stands on an ideal base and presses on
the table of ``diagrams/scenarios/stiff_contact.py`` under pure position control, as the paper does: at each
posture the TCP is moved vertically by Cartesian steps below the contact, and once each step has
settled the TCP position computed from the *motor-side* encoders (before the joint springs) and the
sensed force are recorded. Eq. (18) then gives the local compliance c_z and the contact height at
each posture; eq. (22) over the postures separates the joint compliances C_q from the table's c_e.

The truth is known here: C_q = K⁻¹ (the joint springs) and c_e = the table's vertical compliance.
The ideal base is deliberate: eq. (22) has no term for a base compliance, which would otherwise be
attributed to the joints and the table. So is the joints' friction off (``friction_enabled``): the
paper's identification assumes friction in the gears "is not significant", and the model's friction sits
on the link side of the springs (``plants/elastic_joints.py``), where a stuck joint's friction torque τ_f
moves each settled sample by r_z J K⁻¹ τ_f, anything up to Σ_j |J_z,j| e_j / K_j (e_j the breakaway): 12-18 µm
over the three postures, against 0.13-0.21 mm of joint deflection at the largest force. Joint 3 reverses during
the pressing and stays stuck, so no branch of the steps holds its friction constant. With the friction on, eq.
18's local compliances still come out within 2 % (the slope through a posture's steps), but eq. 22's joint
compliances do not (joint 2 5.8x its spring's, joint 3 negative, for 3.4 µm of residual), and its standard
deviations say so (the errors are 1.5 of them).

Examples:
    >>> from basesense.diagrams.studies.pressing_identification import (
    ...     IdentifyArmCompliance, PressingIdentificationScenario)
    >>> r = IdentifyArmCompliance(PressingIdentificationScenario())  # doctest: +SKIP
    >>> r["joint_compliance_relative_error"]  # doctest: +SKIP
"""

import copy
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from basesense.diagrams.analysis.configs import ChangedFields
from basesense.diagrams.analysis.divergence import AdvanceChecked, MonitorDivergence
from basesense.diagrams.analysis.json_output import StrictJson
from basesense.diagrams.analysis.registry import ScenarioSpec
from basesense.diagrams.scenarios.insertion import R_WTCP, TX90L_START_GUESS
from basesense.diagrams.scenarios.stiff_contact import (
    MakeStiffContactDiagram,
    StartPressing,
    StiffContactScenario,
    WithElasticJoints,
)
from basesense.diagrams.studies.log_table import CheckLog
from basesense.diagrams.studies.pressing_log import PressingPosture, PressingStep, ReadPressingLog, WritePressingLog
from basesense.plants.arm_profile import LoadArm
from basesense.plants.validation import ConfigError, check_scalar, check_vector, field_prefix
from basesense.systems.arm_model import ArmModel
from basesense.systems.compliance_identification import IdentifyContactCompliance, IdentifyJointCompliance
from basesense.systems.differential_ik import SolvePose
from basesense.systems.tcp_path import TcpPath

#: Joints whose compliance vertical pressing with the TCP pointing down excites on the TX90L: 2 and 3 (the
#: paper: "only joints 2 and 3 are involved"). Joint 5 sits right above the TCP and only moves it sideways.
PRESSED_JOINTS = (2, 3)


def _check_joints(joints: list[int], field: str = "joints") -> None:
    """Refuses a joint list that is empty, repeats a joint or names one outside 1-6."""
    if not joints:
        raise ConfigError(f"{field}: name at least one joint (1-6) whose compliance is identified")
    for j in joints:
        if isinstance(j, bool) or not isinstance(j, int) or not 1 <= j <= 6:
            raise ConfigError(f"{field}: {j!r} is not a joint number 1-6")
    if len(set(joints)) != len(joints):
        raise ConfigError(f"{field}: {list(joints)} names a joint twice")


def _pressing() -> StiffContactScenario:
    s = WithElasticJoints(StiffContactScenario(start_height=0.002))
    s.station.mount = "ideal"
    s.station.friction_enabled = False  # the paper's assumption (the module docstring)
    return s


@dataclass
class PressingIdentificationScenario:
    """Pressing steps at several postures.

    Attributes:
        pressing: The arm, table and joint loop (``StiffContactScenario``; its force law is unused).
        tcp_x: x of the contact at each posture [m] (W; y from ``pressing.tcp_xy``).
        depths: Motor-side steps below the predicted contact [m].
        step_time: Time per step [s]; the last ``average_time`` of it is averaged. The joint loop's integral still
            creeps the motors along the contact for seconds (1-5 µm per 50 ms at 0.6 s), and each step must have
            settled: eq. 22's joint compliances come out -2.8 / +5.6 % at 0.6 s, -1.5 / +2.8 % at 1.2 s, -1.1 /
            +1.8 % at 2.4 s (joints 2 / 3, the default depths).
        average_time: Averaging window [s].
        joints: The joints (1-based) whose compliance eq. 22 identifies; the others are taken as rigid.
        from_log: None, or a recorded pressing log (CSV, ``pressing_log``'s schema; a simulated run leaves one in
            ``pressing_log.csv``) to identify from instead of simulating, read through ``pressing.station.arm``'s
            model; the simulated pressing's other fields must then keep their defaults (the log replaces them).
    """

    pressing: StiffContactScenario = field(default_factory=_pressing)
    tcp_x: list[float] = field(default_factory=lambda: [0.55, 0.7, 0.85])
    depths: list[float] = field(default_factory=lambda: [5e-5, 1e-4, 2e-4, 3e-4, 4e-4])
    step_time: float = 2.0
    average_time: float = 0.05
    joints: list[int] = field(default_factory=lambda: list(PRESSED_JOINTS))
    from_log: str | None = None

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        if self.from_log is not None:
            _check_joints(self.joints)
            LoadArm(self.pressing.station.arm)
            kept = ("from_log", "joints", "pressing.station.arm", "pressing.station.q0")
            changed = [f for f in ChangedFields(self, type(self)()) if f not in kept]
            if changed:
                raise ConfigError(
                    f"{changed[0]}: sets the simulated pressing, which from_log's recorded log replaces",
                    field=changed[0],
                )
            CheckLog("from_log", lambda: ReadPressingLog(self.from_log))  # its schema, before anything is written
            return
        if self.pressing.station.arm != _pressing().station.arm:
            raise ConfigError(
                "pressing.station.arm: the simulated pressing is the TX90L's (its elastic joints and retuned loop); "
                "another arm's model reads a recorded log (from_log)"
            )
        with field_prefix("pressing."):
            self.pressing.validate()
        if not self.pressing.station.elastic_joints.enabled:
            raise ConfigError(
                "pressing.station.elastic_joints.enabled: the identification needs motor-side "
                "encoders before a joint compliance"
            )
        if len(self.tcp_x) < 2:
            raise ConfigError("tcp_x: eq. 22 needs at least two postures")
        check_vector("tcp_x", self.tcp_x, size=len(self.tcp_x))
        if len(self.depths) < 2:
            raise ConfigError("depths: eq. 18 needs at least two steps per posture")
        check_vector("depths", self.depths, size=len(self.depths), positive=True)
        check_scalar("step_time", self.step_time, positive=True)
        check_scalar("average_time", self.average_time, positive=True)
        if self.average_time >= self.step_time:
            raise ConfigError("average_time: must be shorter than step_time")
        _check_joints(self.joints)


def _contact_height_motor_side(s: StiffContactScenario, model: ArmModel, q: np.ndarray) -> float:
    """Motor-side TCP height at which the real TCP touches: the links hang K⁻¹ τ_g below the motors."""
    K, _ = s.station.elastic_joints.resolved(s.station.arm)
    tau_g = -model.inverse_dynamics(q)[1]  # the gravity generalized force (inverse dynamics holds −τ_g)
    model.set_q(q)
    sag = model.jacobian()[3:] @ (tau_g / K)
    return s.table_height - sag[2]


def PressPosture(
    s: StiffContactScenario, depths, step_time: float, average_time: float, *, posture: int = 0
) -> tuple[PressingPosture, float]:
    """Steps the TCP down by ``depths`` [m] below the contact at ``s.tcp_xy``. Returns the posture's settled
    samples (each step's last ``average_time`` [s]: motor-side joint positions [rad] and the table's force on the
    TCP [N], W = B), as a log records them, and the motor-side TCP height at which the contact was predicted [m]."""
    model = ArmModel(s.station.arm)
    x_t, y_t = s.tcp_xy
    z0 = s.table_height + s.start_height
    q_start = SolvePose(model, [x_t, y_t, z0], R_WTCP, TX90L_START_GUESS)
    z_c = _contact_height_motor_side(s, model, q_start)
    path = TcpPath(np.r_[x_t, y_t, z0, 0, 0, 0])
    path.move_to(np.r_[x_t, y_t, z_c + 5e-5, 0, 0, 0], s.approach_speed, 0.5).dwell(0.05)
    t_steps = []
    for d in depths:
        path.move_to(np.r_[x_t, y_t, z_c - d, 0, 0, 0], s.approach_speed, 0.5).dwell(step_time)
        t_steps.append(path.time)
    t = copy.deepcopy(s)
    t.duration = path.time
    diagram, hd = MakeStiffContactDiagram(t, path=path, sensed=(0, 0, 0))
    sim = StartPressing(diagram, hd)
    ctx = sim.get_mutable_context()
    AdvanceChecked(sim, MonitorDivergence(sim, diagram, 1e6, check_every=25), t.duration)
    lg = hd["log"].FindLog(ctx)
    time, data = lg.sample_times(), lg.data()
    steps = []
    for k, t_end in enumerate(t_steps):
        w = (time > t_end - average_time) & (time <= t_end)
        steps.append(PressingStep(step=k, time=time[w], q=data[6:12, w].T.copy(), f_B=data[0:3, w].T.copy()))
    return PressingPosture(posture, steps), z_c


def _tcp_height(model: ArmModel, q: np.ndarray) -> float:
    """The model's TCP height [m] (B) at joint positions ``q`` [rad]."""
    model.set_q(q)
    return float(model.p_BoEo()[2])


def IdentifyFromPressing(model: ArmModel, postures: list[PressingPosture], joints: list[int]) -> dict:
    """Eqs. 18 and 22 on recorded (or simulated) pressing steps, with the fits' own checks; no truth.

    Args:
        model: The arm's model: the TCP height and the Jacobian from the motor-side joint positions.
        postures: Two or more postures of three or more settled steps each (``pressing_log``: MIN_POSTURES, MIN_STEPS).
        joints: The joints (1-based) whose compliance eq. 22 identifies; the others are taken as rigid.

    Returns:
        (JSON-ready; m/N, rad/(N·m), m) ``postures``: per posture the eq. 18 fit (``c_zz_identified_m_per_N``,
        ``z_e_m``, its ``residual_rms_m``), the largest force [N] and ``c_zz_eq22_m_per_N``, the local
        compliance r_z (J C_q Jᵀ + C_e) that the eq. 22 fit predicts at the posture (eq. 18 against it is the
        model's consistency); ``c_q_identified_rad_per_Nm`` and ``c_e_identified_m_per_N`` with their standard
        deviations from the residual, and the eq. 22 ``residual_rms_m``.

    Raises:
        ValueError: the data do not separate the parameters (names why).
    """
    idx = [j - 1 for j in joints]
    local, fits = [], []
    for p in postures:
        z = np.array([np.mean([_tcp_height(model, q) for q in step.q]) for step in p.steps])
        f_B = np.array([step.mean_force() for step in p.steps])
        model.set_q(p.held_q())
        X = model.plant.CalcRelativeTransform(model.context, model.plant.world_frame(), model.tcp)
        R_TB = X.rotation().matrix().T
        J_B = model.jacobian()
        J_T = np.vstack([R_TB @ J_B[:3], R_TB @ J_B[3:]])
        F_T = np.array([np.r_[np.zeros(3), R_TB @ f] for f in f_B])
        fit = IdentifyContactCompliance(z, f_B)
        local.append(
            {
                "posture": p.posture,
                "steps": len(p.steps),
                "c_zz_identified_m_per_N": float(fit["c_z"][2]),
                "z_e_m": fit["z_e"],
                "max_force_N": float(f_B[:, 2].max()),
                "residual_rms_m": fit["residual_rms_m"],
            }
        )
        fits.append({"z": z, "f": F_T, "J": J_T, "r_z": X.rotation().matrix()[2], "J_B": J_B})
    fit = IdentifyJointCompliance(fits, joints=idx)
    c_q = np.zeros(model.plant.num_velocities())
    c_q[idx] = fit["c_q"][idx]
    for entry, posture in zip(local, fits, strict=True):
        Jp = posture["J_B"][3:]
        entry["c_zz_eq22_m_per_N"] = float((Jp @ np.diag(c_q) @ Jp.T)[2, 2] + fit["c_e_z"])
    k = len(postures)
    return {
        "postures": local,
        "joints": list(joints),
        "c_q_identified_rad_per_Nm": fit["c_q"][idx].tolist(),
        "c_q_std_rad_per_Nm": fit["std"][k:][idx].tolist(),
        "c_e_identified_m_per_N": fit["c_e_z"],
        "c_e_std_m_per_N": float(fit["std"][-1]),
        "residual_rms_m": fit["residual_rms_m"],
    }


def IdentifyArmCompliance(s: PressingIdentificationScenario, out: str | Path | None = None) -> dict:
    """Presses at every posture, identifies eqs. 18 and 22 (``IdentifyFromPressing``) and compares with the
    model's truth; with ``out``, writes the pressing's samples there as a user's log (``pressing_log.csv``).

    Returns:
        ``IdentifyFromPressing``'s report, with the truth beside it (m/N, rad/(N·m), m): per posture its
        ``tcp_x_m``, ``predicted_contact_z_m`` and ``c_zz_true_m_per_N`` (r_z (J K⁻¹ Jᵀ + C_e) at the posture);
        ``c_q_true_rad_per_Nm``, ``c_e_true_m_per_N`` and the relative errors.
    """
    s.validate()
    K, _ = s.pressing.station.elastic_joints.resolved(s.pressing.station.arm)
    model = ArmModel(s.pressing.station.arm)
    c_e = s.pressing.compliance
    postures, predicted = [], []
    for k, x in enumerate(s.tcp_x):
        p = copy.deepcopy(s.pressing)
        p.tcp_xy = [float(x), p.tcp_xy[1]]
        posture, z_c = PressPosture(p, s.depths, s.step_time, s.average_time, posture=k)
        postures.append(posture)
        predicted.append(z_c)
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
        WritePressingLog(Path(out) / "pressing_log.csv", postures)
    r = IdentifyFromPressing(model, postures, s.joints)
    for entry, posture, x, z_c in zip(r["postures"], postures, s.tcp_x, predicted, strict=True):
        model.set_q(posture.held_q())
        Jp = model.jacobian()[3:]
        entry["tcp_x_m"] = float(x)
        entry["predicted_contact_z_m"] = z_c
        entry["c_zz_true_m_per_N"] = float((Jp @ np.diag(1 / K) @ Jp.T)[2, 2] + c_e)  # eq. 5 plus the table, z row
    idx = [j - 1 for j in s.joints]
    c_q_true = 1.0 / K[idx]
    r["c_q_true_rad_per_Nm"] = c_q_true.tolist()
    r["joint_compliance_relative_error"] = (np.array(r["c_q_identified_rad_per_Nm"]) / c_q_true - 1.0).tolist()
    r["c_e_true_m_per_N"] = c_e
    r["c_e_relative_error"] = r["c_e_identified_m_per_N"] / c_e - 1.0
    return r


def IdentifyComplianceFromLog(
    log: str | Path, out: str | Path, *, arm: str = "tx90l", joints: tuple | list = PRESSED_JOINTS
) -> dict:
    """Eqs. 18 and 22 on a user's recorded pressing (``pressing_log``: the schema), read through ``arm``'s model
    (a built-in arm's name or a profile's path); writes ``metrics.json`` into ``out``.

    Returns:
        ``IdentifyFromPressing``'s report, with ``log`` and ``arm``.

    Raises:
        LogError: the log breaks its schema (names the row or the column).
        ConfigError: ``joints`` are not joints of the arm, or the log's postures do not separate them (names why).

    Examples:
        >>> from basesense.diagrams.studies.pressing_identification import IdentifyComplianceFromLog
        >>> r = IdentifyComplianceFromLog("my_pressing.csv", "out/ident", joints=[2, 3])  # doctest: +SKIP
        >>> r["c_q_identified_rad_per_Nm"], r["c_q_std_rad_per_Nm"]  # doctest: +SKIP
    """
    joints = list(joints)
    _check_joints(joints)
    postures = ReadPressingLog(log)
    try:
        r = IdentifyFromPressing(ArmModel(arm), postures, joints)
    except ValueError as e:
        raise ConfigError(f"from_log: {log}: {e}", field="from_log") from None
    report = {"log": str(log), "arm": str(arm), **r}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(StrictJson(report, indent=2))
    return report


def _report(config: PressingIdentificationScenario, out, *, progress: bool = True, resume: bool = False) -> dict:
    config.validate()
    if config.from_log is not None:
        return IdentifyComplianceFromLog(config.from_log, out, arm=config.pressing.station.arm, joints=config.joints)
    return IdentifyArmCompliance(config, out=out)


def _scalars(report: dict) -> dict:
    return {
        **{
            f"c_q_joint{j}_rad_per_Nm": float(c)
            for j, c in zip(report["joints"], report["c_q_identified_rad_per_Nm"], strict=True)
        },
        "c_e_identified_m_per_N": float(report["c_e_identified_m_per_N"]),
        "residual_rms_m": float(report["residual_rms_m"]),
    }


def _run(config: PressingIdentificationScenario) -> dict:
    with tempfile.TemporaryDirectory(prefix="basesense-pressing-") as folder:
        return _scalars(_report(config, folder))


def _summary(config: PressingIdentificationScenario, r: dict) -> str:
    if config.from_log is not None:
        c_q = ", ".join(
            f"{1e6 * c:.4f} ± {1e6 * d:.4f}"
            for c, d in zip(r["c_q_identified_rad_per_Nm"], r["c_q_std_rad_per_Nm"], strict=True)
        )
        return (
            f"identify-compliance from {config.from_log}: joints {r['joints']} c_q {c_q} µrad/(N·m); the environment "
            f"{1e3 * r['c_e_identified_m_per_N']:.6f} ± {1e3 * r['c_e_std_m_per_N']:.6f} mm/N; eq. 22 residual "
            f"{1e9 * r['residual_rms_m']:.2f} nm RMS over {len(r['postures'])} postures"
        )
    return (
        f"identify-compliance: joints {r['joints']} c_q {np.round(1e6 * np.array(r['c_q_identified_rad_per_Nm']), 4)}"
        f" µrad/(N·m) (true {np.round(1e6 * np.array(r['c_q_true_rad_per_Nm']), 4)}); table "
        f"{1e3 * r['c_e_identified_m_per_N']:.6f} mm/N (true {1e3 * r['c_e_true_m_per_N']:.6f}); its samples as a "
        "log: pressing_log.csv"
    )


#: Lange's eqs. 18 and 22 from the elastic arm's pressing, or from a recorded log (``basesense identify-compliance``).
SPEC = ScenarioSpec(
    name="pressing_identification",
    description="joint and table compliance from the elastic arm's pressing at several postures (Lange eqs. 18, "
    "22), or from a recorded log (from_log)",
    config_type=PressingIdentificationScenario,
    run=_run,
    operating_point=None,
    units={},
    metrics=(*(f"c_q_joint{j}_rad_per_Nm" for j in PRESSED_JOINTS), "c_e_identified_m_per_N", "residual_rms_m"),
    report=_report,
    study=True,
    summary=_summary,
    viewable=False,
)
