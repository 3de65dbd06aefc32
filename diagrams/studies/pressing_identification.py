"""Identifying the TX90L's joint and table compliance from pressing data (Lange et al. §II-E, eqs. 18, 22).

The arm, with elastic joints (``plants/elastic_joints.py``), stands on an ideal base and presses on
the table of ``diagrams/scenarios/stiff_contact.py`` under pure position control, as the paper does: at each
posture the TCP is moved vertically by Cartesian steps below the contact, and once each step has
settled the TCP position computed from the *motor-side* encoders (before the joint springs) and the
sensed force are recorded. Eq. (18) then gives the local compliance c_z and the contact height at
each posture; eq. (22) over the postures separates the joint compliances C_q from the table's c_e.

The truth is known here: C_q = K⁻¹ (the joint springs) and c_e = the table's vertical compliance.
The ideal base is deliberate: eq. (22) has no term for a base compliance, which would otherwise be
attributed to the joints and the table.

Examples:
    >>> from basesense.diagrams.studies.pressing_identification import (
    ...     IdentifyArmCompliance, PressingIdentificationScenario)
    >>> r = IdentifyArmCompliance(PressingIdentificationScenario())  # doctest: +SKIP
    >>> r["joint_compliance_relative_error"]  # doctest: +SKIP
"""

import copy
from dataclasses import dataclass, field

import numpy as np

from basesense.diagrams.analysis.divergence import AdvanceChecked, MonitorDivergence
from basesense.diagrams.scenarios.insertion import R_WTCP
from basesense.diagrams.scenarios.stiff_contact import (
    MakeStiffContactDiagram,
    StartPressing,
    StiffContactScenario,
    WithElasticJoints,
)
from basesense.plants.validation import ConfigError, check_scalar, check_vector, field_prefix
from basesense.systems.arm_model import ArmModel
from basesense.systems.compliance_identification import IdentifyContactCompliance, IdentifyJointCompliance
from basesense.systems.differential_ik import SolvePose
from basesense.systems.tcp_path import TcpPath

#: Joints whose compliance vertical pressing with the TCP pointing down excites: 2 and 3 (0-based; the
#: paper: "only joints 2 and 3 are involved"). Joint 5 sits right above the TCP and only moves it sideways.
PRESSED_JOINTS = (1, 2)


def _pressing() -> StiffContactScenario:
    s = WithElasticJoints(StiffContactScenario(start_height=0.002))
    s.station.mount = "ideal"
    return s


@dataclass
class PressingIdentificationScenario:
    """Pressing steps at several postures.

    Attributes:
        pressing: The arm, table and joint loop (``StiffContactScenario``; its force law is unused).
        tcp_x: x of the contact at each posture [m] (W; y from ``pressing.tcp_xy``).
        depths: Motor-side steps below the predicted contact [m].
        step_time: Time per step [s]; the last ``average_time`` of it is averaged.
        average_time: Averaging window [s].
    """

    pressing: StiffContactScenario = field(default_factory=_pressing)
    tcp_x: list[float] = field(default_factory=lambda: [0.55, 0.7, 0.85])
    depths: list[float] = field(default_factory=lambda: [5e-5, 1e-4, 2e-4, 3e-4, 4e-4])
    step_time: float = 0.6
    average_time: float = 0.05

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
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


def _contact_height_motor_side(s: StiffContactScenario, model: ArmModel, q: np.ndarray) -> float:
    """Motor-side TCP height at which the real TCP touches: the links hang K⁻¹ τ_g below the motors."""
    K, _ = s.station.elastic_joints.resolved(s.station.arm)
    tau_g = -model.inverse_dynamics(q)[1]  # the gravity generalized force (inverse dynamics holds −τ_g)
    model.set_q(q)
    sag = model.jacobian()[3:] @ (tau_g / K)
    return s.table_height - sag[2]


def PressPosture(s: StiffContactScenario, depths, step_time: float, average_time: float) -> dict:
    """Steps the TCP down by ``depths`` [m] below the contact at ``s.tcp_xy``; the settled motor-side TCP
    heights [m] and sensed forces [N] (W), with the posture's motor-side joint angles [rad]."""
    model = ArmModel(s.station.arm)
    x_t, y_t = s.tcp_xy
    z0 = s.table_height + s.start_height
    q_start = SolvePose(model, [x_t, y_t, z0], R_WTCP, [0.0, 0.6, 1.6, 0.0, 0.9, 0.0])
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
    z, f = [], []
    for t_end in t_steps:
        w = (time > t_end - average_time) & (time <= t_end)
        f.append(data[0:3, w].mean(axis=1))
        z.append(data[5, w].mean())
    motors = diagram.GetSubsystemByName("station").GetOutputPort("motor_state")
    q = motors.Eval(diagram.GetSubsystemByName("station").GetMyContextFromRoot(ctx))[:6]
    return {"z": np.array(z), "f_W": np.array(f), "q": q, "predicted_contact_z_m": z_c}


def IdentifyArmCompliance(s: PressingIdentificationScenario) -> dict:
    """Presses at every posture, identifies eqs. 18 and 22 and compares with the model's truth.

    Returns (JSON-ready; m/N, rad/(N·m), m): per posture the eq. 18 fit and its truth
    r_z (J K⁻¹ Jᵀ + C_e) at the posture, and the eq. 22 joint and table compliances with their truth.
    """
    s.validate()
    K, _ = s.pressing.station.elastic_joints.resolved(s.pressing.station.arm)
    model = ArmModel(s.pressing.station.arm)
    c_e = s.pressing.compliance
    postures, local = [], []
    for x in s.tcp_x:
        p = copy.deepcopy(s.pressing)
        p.tcp_xy = [float(x), p.tcp_xy[1]]
        run = PressPosture(p, s.depths, s.step_time, s.average_time)
        model.set_q(run["q"])
        X = model.plant.CalcRelativeTransform(model.context, model.plant.world_frame(), model.tcp)
        R_TW = X.rotation().matrix().T
        J_W = model.jacobian()
        J_T = np.vstack([R_TW @ J_W[:3], R_TW @ J_W[3:]])
        F_T = np.array([np.r_[np.zeros(3), R_TW @ fw] for fw in run["f_W"]])
        r_z = X.rotation().matrix()[2]
        fit = IdentifyContactCompliance(run["z"], run["f_W"])
        truth = (J_W[3:] @ np.diag(1 / K) @ J_W[3:].T)[2, 2] + c_e  # eq. 5 plus the table, z row
        local.append(
            {
                "tcp_x_m": float(x),
                "c_zz_identified_m_per_N": float(fit["c_z"][2]),
                "c_zz_true_m_per_N": float(truth),
                "z_e_m": fit["z_e"],
                "predicted_contact_z_m": run["predicted_contact_z_m"],
                "max_force_N": float(run["f_W"][:, 2].max()),
                "residual_rms_m": fit["residual_rms_m"],
            }
        )
        postures.append({"z": run["z"], "f": F_T, "J": J_T, "r_z": r_z})
    fit = IdentifyJointCompliance(postures, joints=PRESSED_JOINTS)
    idx = list(PRESSED_JOINTS)
    c_q_true = 1.0 / K[idx]
    rel = fit["c_q"][idx] / c_q_true - 1.0
    return {
        "postures": local,
        "joints": [i + 1 for i in idx],
        "c_q_identified_rad_per_Nm": fit["c_q"][idx].tolist(),
        "c_q_true_rad_per_Nm": c_q_true.tolist(),
        "joint_compliance_relative_error": rel.tolist(),
        "c_e_identified_m_per_N": fit["c_e_z"],
        "c_e_true_m_per_N": c_e,
        "c_e_relative_error": fit["c_e_z"] / c_e - 1.0,
    }
