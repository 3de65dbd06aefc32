"""The base-sensor calibration of Gattringer et al. 2021 §4.4, run on the simulated TX90L.

1. Poses. The paper's grid (q1 in {-135, -90, ..., 135} deg; for each, q2 from 90 to -5
   deg in 5 deg steps; other joints 0), each approached from both sides on joints 2 and
   3, plus the poses correction (b) needs: known payloads at the tool (0, 2.5, 5 kg) and
   elbow and wrist angles, which change f_Bz and the bridge pattern independently of q1,
   q2. Held-out validation poses (seeded, all six joints and payloads) are never fitted.
2. Measurements: ``calibration_pose`` through the sweep engine (parallel, resumable).
3. Identification (``systems/calibration.py``) with the corrected eq. (15) and, for
   comparison, the uncorrected one on the same data; beside them (``tilt_aware`` in the
   metrics) the tilt-aware reference on the grid and extension poses, with the mount's
   compliance identified and with its design value.
4. Validation against the plant's true base wrench on the held-out poses; the error
   predicted from the injected noise alone (bridge noise and quantization, motor-torque
   noise), propagated through the fit; the friction bias of the held motor torque.
5. The eq. (20) static model (with intercept) along a quasi-static path and its error.

Examples:
    >>> from basesense.diagrams.studies.calibration_run import CalibrationRunConfig, RunCalibration
    >>> cfg = CalibrationRunConfig(sensor="load_cells", short=True)
    >>> report = RunCalibration(cfg, "out/calibration")  # doctest: +SKIP
    >>> report["validation"]["rms_error"]["f_Bz"] < 5.0  # doctest: +SKIP
    True
"""

import copy
import json
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from basesense.diagrams.analysis.configs import ChangedFields, DumpConfig
from basesense.diagrams.analysis.json_output import StrictJson
from basesense.diagrams.analysis.registry import StudySpec
from basesense.diagrams.analysis.sweep import RunSweep, StudyExecutor, SweepExecution, SweepSpec
from basesense.diagrams.scenarios.calibration_pose import CalibrationPoseScenario
from basesense.diagrams.studies.calibration_log import ReadCalibrationLog, WriteCalibrationLog
from basesense.diagrams.studies.log_table import CheckLog, LogError
from basesense.plants.arm_specs import TX90L_DH, arm_spec
from basesense.plants.chain_kinematics import arm_com, link_poses
from basesense.plants.mount_load_cells import LoadCellMountConfig
from basesense.plants.mounts import MountConfig, ResolveMount
from basesense.plants.station import MakeStation, StationConfig
from basesense.plants.validation import ConfigError, check_choice, check_scalar, field_prefix
from basesense.systems.base_sensors import BASE_SENSORS, CalibrationName
from basesense.systems.calibration import (
    GRAVITY,
    TILT_NAMES,
    FitStaticPathModel,
    IdentifySensor,
    IdentifySensorTiltAware,
    LoadCellRegressor,
    PlateRegressor,
    PlateSaddleConstraints,
    PredictStaticPathModel,
    ReferenceWrench,
)

COMPONENTS = ("f_Bz", "M_Bx", "M_By")

#: The tilt-aware reference's design compliance (the mount's ``design_compliance``: the plate's FE model, the cells'
#: datasheet) taken 20 % off either way (``tilt_aware``'s ``design_compliance_x0.8_rms_error`` and ``_x1.2_``): the
#: floor's sensitivity to a compliance the design gets wrong.
DESIGN_COMPLIANCE_OFF = (0.8, 1.2)


@dataclass
class CalibrationRunConfig:
    """A calibration run.

    Attributes:
        sensor: ``load_cells`` or ``spoke_plate``.
        mount: The sensor's mount (a design of ``basesense design``: its geometry, not its kind, may differ); None:
            the sensor's own at its defaults (the paper's).
        seed: The physical sensor (its true gains/offsets/mismatch) and the validation poses.
        q1_deg: Joint-1 angles of the paper's grid [deg].
        q2_deg: Joint-2 angles of the paper's grid [deg], in measurement order.
        payloads: Known payloads of the extension poses [kg].
        validation_poses: Number of held-out poses.
        path_points: Points along the quasi-static path of the eq. (20) model.
        noise: False switches off bridge and motor-torque noise (and ADC rounding stays).
        friction: False removes joint friction.
        motor_torque_noise: σ of the drive's motor-torque readout per sample [N·m, motor side].
        mount_stiffness_scale: Factor on the sensor mount's stiffness [-]: eq. (15) assumes a
            rigid base, and the base's tilt under the arm's moment is its main model error.
        short: A reduced grid (q1 in {-90, 0, 90}, q2 in 15 deg steps) for tests.
        execution: Where the poses run (``SweepExecution``): a local process pool, or a Dask cluster.
        from_log: None, or a recorded log (CSV, ``calibration_log``'s schema; a simulated run leaves one in
            ``calibration_log.csv``) to identify ``sensor`` from instead of simulating (``CalibrateFromLog``); the
            simulated calibration's fields must then keep their defaults (the log replaces them).
    """

    sensor: str = "load_cells"
    mount: MountConfig | None = None
    seed: int = 0
    q1_deg: list[float] = field(default_factory=lambda: [-135.0, -90.0, -45.0, 0.0, 45.0, 90.0, 135.0])
    q2_deg: list[float] = field(default_factory=lambda: [90.0 - 5.0 * k for k in range(20)])
    payloads: list[float] = field(default_factory=lambda: [0.0, 2.5, 5.0])
    validation_poses: int = 24
    path_points: int = 15
    noise: bool = True
    friction: bool = True
    motor_torque_noise: float = 2e-3
    mount_stiffness_scale: float = 1.0
    short: bool = False
    execution: SweepExecution = field(default_factory=SweepExecution)
    from_log: str | None = None

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        check_choice("sensor", self.sensor, tuple(t.KIND for t in BASE_SENSORS))
        CalibrationName(ResolveMount(self.sensor), "sensor")  # refused, with the reason, where there is none
        if self.from_log is not None:
            kept = ("from_log", "sensor")
            changed = [f for f in ChangedFields(self, type(self)()) if f not in kept and not f.startswith("execution")]
            if changed:
                raise ConfigError(
                    f"{changed[0]}: sets the simulated calibration, which from_log's recorded log replaces",
                    field=changed[0],
                )
            CheckLog("from_log", lambda: ReadCalibrationLog(self.from_log, self.sensor))  # before anything is written
        if self.mount is not None:
            if not isinstance(self.mount, type(ResolveMount(self.sensor))):
                raise ConfigError(f"mount: a {self.mount.KIND} mount under the {self.sensor} sensor; give its own kind")
            with field_prefix("mount."):
                self.mount.validate()
        check_scalar("seed", self.seed, nonnegative=True)
        check_scalar("validation_poses", self.validation_poses, positive=True)
        check_scalar("path_points", self.path_points, positive=True)
        check_scalar("motor_torque_noise", self.motor_torque_noise, nonnegative=True)
        check_scalar("mount_stiffness_scale", self.mount_stiffness_scale, positive=True)
        with field_prefix("execution."):
            self.execution.validate()
        if not self.q1_deg or not self.q2_deg:
            raise ConfigError("q1_deg, q2_deg: need at least one angle each")


def ReachSign(arm: str = "tx90l") -> float:
    """s of ``basesense.systems.calibration.ReferenceWrench``: joint-2 holding torque vs the reach moment.

    From numpy forward kinematics (no Drake): the reach moment T = m g x' of the rotating
    links changes with q2 by -s times the change of the holding torque ∂V/∂q2.
    """
    spec = arm_spec(arm)

    def reach_and_torque(q2):
        q = np.array([0.0, q2, 0.0, 0.0, 0.0, 0.0])
        m, p = arm_com(spec, q, np.eye(4))
        h = 1e-6
        dz = (
            arm_com(spec, q + [0, h, 0, 0, 0, 0], np.eye(4))[1][2]
            - arm_com(spec, q - [0, h, 0, 0, 0, 0], np.eye(4))[1][2]
        ) / (2 * h)
        return m * GRAVITY * p[0], m * GRAVITY * dz

    (T1, t1), (T2, t2) = reach_and_torque(0.2), reach_and_torque(0.9)
    return float(np.sign((T2 - T1) / (t2 - t1)))


def BaseStaticMoment(arm: str = "tx90l") -> np.ndarray:
    """(M_Bx, M_By) [N·m] of the arm's base link weight about Bo, in B (numpy, from the arm spec)."""
    spec = arm_spec(arm)
    p = spec.base.p_LoLcm_L
    return spec.base.mass * GRAVITY * np.array([-p[1], p[0]])


def PayloadLateralOffset(arm: str = "tx90l", p_TcpPayload=(0.0, 0.0, 0.05)) -> float:
    """y' of a payload at the TCP in the frame turning with q1, for q4 = q6 = 0 [m] (numpy FK).

    Constant over q2, q3, q5 (they turn about axes normal to the arm's plane); checked here.
    """
    spec = arm_spec(arm)
    ys = []
    for q in ([0, 0.3, 0.2, 0, 0.4, 0], [0, 1.2, -0.5, 0, -0.6, 0]):
        X = link_poses(spec, np.array(q, float), np.eye(4))[spec.tcp]
        ys.append((X[:3, :3] @ np.asarray(p_TcpPayload) + X[:3, 3])[1])
    if abs(ys[0] - ys[1]) > 1e-9:
        raise ConfigError(f"{arm}: the TCP leaves the arm's plane as q2, q3, q5 change ({ys})")
    return float(ys[0])


def TiltHeights(
    poses: list,
    p_BoBs_B,
    top_mass: float = 0.0,
    *,
    p_BoTopcm_B=(0.0, 0.0, 0.0),
    arm: str = "tx90l",
    p_TcpPayload=(0.0, 0.0, 0.05),
) -> np.ndarray:
    """(Z_lat, Z_reach) [kg·m] of the tilt-aware reference per pose (``basesense.systems.calibration``).

    From the arm spec (numpy forward kinematics, as ``ReachSign``): Z_lat = Σ m z over the links, the gripper,
    the pose's payload and the mount's top body, heights z above the sensing point Bs; Z_reach the same sum with
    every body beyond joint 2 taken at the height of the joint-2 axis.

    Args:
        poses: Entries {"q": 6 angles [rad], "payload_mass": kg}.
        p_BoBs_B: The sensing point from Bo [m].
        top_mass, p_BoTopcm_B: The mount's top body above the sensing element [kg, m].
        p_TcpPayload: The payload's COM in the TCP frame [m].
    """
    spec = arm_spec(arm)
    z_s = float(np.asarray(p_BoBs_B, float)[2])
    proximal = {spec.base.name, spec.links[0].name}
    proximal |= {f.name for f in spec.fixed_frames if f.parent in proximal}
    bodies = [(spec.base.name, spec.base)] + [(link.name, link) for link in spec.links]
    bodies += [(f.name, f.link) for f in spec.fixed_frames if f.link is not None]
    z_top = top_mass * (float(np.asarray(p_BoTopcm_B, float)[2]) - z_s)
    out = []
    for e in poses:
        X = link_poses(spec, np.asarray(e["q"], float), np.eye(4))
        z_j2 = X[spec.links[1].name][2, 3] - z_s  # the joint-2 axis passes through link 2's origin
        z_lat = z_reach = z_top
        for name, link in bodies:
            z = (X[name][:3, :3] @ link.p_LoLcm_L + X[name][:3, 3])[2] - z_s
            z_lat += link.mass * z
            z_reach += link.mass * (z if name in proximal else z_j2)
        mp = float(e.get("payload_mass", 0.0))
        if mp:
            X_t = X[spec.tcp]
            z_lat += mp * ((X_t[:3, :3] @ np.asarray(p_TcpPayload, float) + X_t[:3, 3])[2] - z_s)
            z_reach += mp * z_j2
        out.append((z_lat, z_reach))
    return np.array(out)


def CalibrationPoses(config: CalibrationRunConfig) -> dict:
    """The pose lists: {"grid": [...], "extension": [...], "validation": [...], "path": [...]},
    each entry {"q": 6 angles [rad], "payload_mass": kg}."""
    q1s = [-90.0, 0.0, 90.0] if config.short else config.q1_deg
    q2s = [90.0 - 15.0 * k for k in range(7)] if config.short else config.q2_deg
    grid = [
        {"q": [float(np.radians(a)), float(np.radians(b)), 0.0, 0.0, 0.0, 0.0], "payload_mass": 0.0}
        for a in q1s
        for b in q2s
    ]
    ext = []
    ext_q1 = [-90.0, 0.0, 90.0] if config.short else [-135.0, -45.0, 45.0, 135.0]
    for mp in config.payloads:
        for a in ext_q1:
            for b, c, e in ((20.0, 30.0, 0.0), (45.0, -30.0, 40.0), (50.0, 20.0, -30.0)):
                ext.append({"q": [float(np.radians(v)) for v in (a, b, c, 0.0, e, 0.0)], "payload_mass": float(mp)})
    rng = np.random.default_rng([int(config.seed), 7])
    lo = np.radians([-150.0, -5.0, -60.0, -90.0, -60.0, -90.0])
    hi = np.radians([150.0, 75.0, 80.0, 90.0, 60.0, 90.0])
    n_val = min(config.validation_poses, 8) if config.short else config.validation_poses
    val = [
        {"q": [float(v) for v in rng.uniform(lo, hi)], "payload_mass": float(rng.uniform(0, 5))} for _ in range(n_val)
    ]
    n_path = min(config.path_points, 6) if config.short else config.path_points
    # A quasi-static tool-change approach: the arm reaches out and down in front of it.
    path = []
    for s in np.linspace(0.0, 1.0, n_path):
        q = np.radians([20.0, 35.0 + 20.0 * s, 40.0 + 15.0 * s, 0.0, 15.0 - 35.0 * s, 0.0])
        path.append({"q": [float(v) for v in q], "payload_mass": 3.0})
    return {"grid": grid, "extension": ext, "validation": val, "path": path}


def _mount(config: CalibrationRunConfig):
    """The mount config the run stands on (``mount``, or the sensor's own at its defaults), a copy."""
    return copy.deepcopy(config.mount) if config.mount is not None else ResolveMount(config.sensor)


def _base_scenario(config: CalibrationRunConfig) -> CalibrationPoseScenario:
    s = CalibrationPoseScenario()
    s.sensor = config.sensor
    s.station.mount = _mount(config)
    s.station.friction_enabled = bool(config.friction)
    s.station.drive.motor_torque_noise = float(config.motor_torque_noise if config.noise else 0.0)
    s.sensor.bridges.seed = int(config.seed)
    if not config.noise:
        s.sensor.bridges.channel.noise_density = 0.0
    k, mount = float(config.mount_stiffness_scale), s.station.mount
    for name in ("vertical_stiffness", "transverse_stiffness", "youngs_modulus", "shear_modulus"):  # the cells', the
        if hasattr(mount, name):  # plate's
            setattr(mount, name, getattr(mount, name) * k)
    return s


def _measure(config: CalibrationRunConfig, poses: dict, out: Path, progress: bool, executor) -> dict:
    """Runs every pose (calibration poses from both sides) through the sweep engine, on ``executor``
    (``StudyExecutor(config.execution)``)."""
    cases, keys = [], []
    for group, entries in poses.items():
        approaches = (-1.0, 1.0) if group in ("grid", "extension") and config.friction else (0.0,)
        for i, e in enumerate(entries):
            for a in approaches:
                cases.append({"q": e["q"], "payload_mass": e["payload_mass"], "approach": a})
                keys.append((group, i))
    spec = SweepSpec(
        scenario="calibration_pose", cases=cases, base=DumpConfig(_base_scenario(config)), seed=int(config.seed)
    )
    try:  # a run into the same folder continues its measurements
        result = RunSweep(
            spec,
            out / "measurements",
            executor=executor,
            workers=config.execution.workers,
            resume=True,
            progress=progress,
        )
    except ConfigError as e:
        if not str(e).startswith("--resume:"):
            raise
        raise ConfigError(
            f"out: {out} holds the measurements of another calibration (sensor, seed or options "
            "differ); choose another folder or delete it"
        ) from None
    data: dict = {g: [dict() for _ in poses[g]] for g in poses}
    excluded = []
    for (group, i), row in zip(keys, result.rows, strict=True):
        if row["status"] != "ok" or row["saturated"] > 0:
            why = row["message"] or "a drive or a sensor channel saturated"
            if group in ("grid", "extension"):
                raise ConfigError(f"calibration pose {group}[{i}] (point {row['point_id']}): {why}")
            excluded.append({"group": group, "index": i, "reason": why})
            data[group][i]["excluded"] = True
        data[group][i].setdefault("runs", []).append(row)
    for group in ("validation", "path"):
        data[group] = [e for e in data[group] if not e.get("excluded")]
    data["excluded"] = excluded
    return data


def _arrays(entries: list, sensor: str, gear2: float) -> dict:
    n_u = 3 if sensor == "load_cells" else 4
    out = {k: [] for k in ("u", "tau2", "tau2_true", "q1", "truth", "tcp", "tau2_runs")}
    for e in entries:
        runs = e["runs"]
        out["u"].append(np.mean([[r[f"u_{i + 1}"] for i in range(n_u)] for r in runs], axis=0))
        taus = [gear2 * r["motor_torque_2"] for r in runs]
        out["tau2"].append(np.mean(taus))
        out["tau2_runs"].append(taus)
        out["tau2_true"].append(np.mean([r["true_joint_torque_2"] for r in runs]))
        out["q1"].append(np.mean([r["q1"] for r in runs]))
        out["truth"].append(np.mean([[r["true_f_Bz"], r["true_M_Bx"], r["true_M_By"]] for r in runs], axis=0))
        out["tcp"].append(np.mean([[r["tcp_x"], r["tcp_y"], r["tcp_z"]] for r in runs], axis=0))
    return {k: np.array(v) for k, v in out.items()}


def _noise_prediction(cal, sets: dict, sigma_u: float, sigma_tau: float, theta1, sensor) -> np.ndarray:
    """Per-component RMS error on the validation poses predicted from the injected noise only."""
    u_cal = sets["cal"]["u"]
    A_fit = LoadCellRegressor(u_cal, theta1) if sensor == "load_cells" else PlateRegressor(u_cal)
    n_sensor = A_fit.shape[1]
    p = cal.fit.parameters
    # The fitted regressor (sensor part and offset columns) and its constrained pseudo-inverse.
    Q, cols = ReferenceWrench(sets["cal"]["q1"], sets["cal"]["tau2"], 1.0, 0.0, payload_mass=None, reach_sign=1.0)
    full = np.hstack([A_fit, -cols[:, : len(p) - n_sensor]])
    N = _free_basis(cal, len(p))
    pinv = N @ np.linalg.pinv(full @ N)
    # Reference noise: τ2 noise enters the moment rows as (-sin q1, cos q1) σ_τ.
    q1 = sets["cal"]["q1"]
    J_tau = np.zeros((3 * q1.size, q1.size))
    J_tau[1::3, np.arange(q1.size)] = -np.sin(q1)
    J_tau[2::3, np.arange(q1.size)] = np.cos(q1)
    # Voltage noise moves Θ p by (∂h/∂u) δu per pose.
    H = _dh_du(cal, sets["cal"]["u"], theta1, sensor)
    cov_Q = sigma_tau**2 * J_tau @ J_tau.T + sigma_u**2 * H @ H.T
    cov_p = pinv @ cov_Q @ pinv.T
    # Validation: reading noise plus parameter error.
    uv = sets["val"]["u"]
    Hv = _dh_du(cal, uv, theta1, sensor)
    Jp = np.hstack(
        [
            LoadCellRegressor(uv, theta1) if sensor == "load_cells" else PlateRegressor(uv),
            np.zeros((3 * len(uv), len(p) - n_sensor)),
        ]
    )
    var = np.diag(sigma_u**2 * Hv @ Hv.T + Jp @ cov_p @ Jp.T).reshape(-1, 3)
    return np.sqrt(var.mean(axis=0))


def _free_basis(cal, n):

    if cal.sensor != "spoke_plate":
        return np.eye(n)
    C = PlateSaddleConstraints()[0][:, :n]
    _, s, vt = np.linalg.svd(C)
    return vt[int(np.sum(s > 1e-12)) :].T


def _dh_du(cal, u, theta1, sensor) -> np.ndarray:
    """Block-diagonal ∂h_B,red/∂u over the poses (3N x n_u N)."""
    p = cal.fit.parameters
    if sensor == "load_cells":
        J = theta1 @ np.diag(p[0:6:2])
    else:
        J = np.vstack([p[0:4], p[5:9], p[10:14]])
    n = len(u)
    return np.kron(np.eye(n), J)


def _ReferenceModel(sensor: str, mount=None) -> tuple:
    """What the reference wrench (eq. 16) and the reconstruction take from the TX90L's model: m_rob [kg], a1 [m],
    the reach sign, the base's static moment [N·m] (2), the payload's lateral offset [m], and the cells' Θ1
    (None for the plate)."""
    spec = arm_spec("tx90l")
    m_rob, a1, s = spec.total_mass(), float(TX90L_DH[0, 2]), ReachSign("tx90l")
    m0, y_pay = BaseStaticMoment("tx90l"), PayloadLateralOffset("tx90l")
    theta1 = (mount if mount is not None else LoadCellMountConfig()).theta1() if sensor == "load_cells" else None
    return m_rob, a1, s, m0, y_pay, theta1


def _Reference(model: tuple, q1, tau2, payload=None) -> tuple:
    """(Q, offset columns) of eq. (16) for poses of joint-1 angles q1 [rad], held joint-2 torques τ2 [N·m] and
    payloads [kg] (None: none), with the arm's figures of ``_ReferenceModel`` (``model``)."""
    m_rob, a1, s, m0, y_pay, _ = model
    return ReferenceWrench(
        q1, tau2, m_rob, a1, payload_mass=payload, reach_sign=s, static_moment=m0, payload_lateral_offset=y_pay
    )


def RunCalibration(config: CalibrationRunConfig, out, progress: bool = True) -> dict:
    """Measures, identifies, validates; writes metrics.json and plots to ``out``; returns the metrics.

    Raises:
        ConfigError: bad config, a pose that diverged or saturated.
        CalibrationError: the data do not identify the model (names what).
    """
    config.validate()
    out = Path(out)
    with StudyExecutor(config.execution) as executor:  # a scheduler is reached (or refused) before ``out`` is made
        out.mkdir(parents=True, exist_ok=True)
        poses = CalibrationPoses(config)
        data = _measure(config, poses, out, progress, executor)
    st = MakeStation(StationConfig(arm="tx90l", mount=_mount(config)))
    gear2 = st.plant.GetJointActuatorByName("joint_2_motor").default_gear_ratio()
    model = _ReferenceModel(config.sensor, _mount(config))
    m_rob, a1, s, m0, y_pay, theta1 = model
    sets = {
        "grid": _arrays(data["grid"], config.sensor, gear2),
        "extension": _arrays(data["extension"], config.sensor, gear2),
        "val": _arrays(data["validation"], config.sensor, gear2),
        "path": _arrays(data["path"], config.sensor, gear2),
    }
    use = ["grid"] if config.sensor == "load_cells" else ["grid", "extension"]
    payload_of = {
        "grid": [e["payload_mass"] for e in poses["grid"]],
        "extension": [e["payload_mass"] for e in poses["extension"]],
    }
    WriteCalibrationLog(out / "calibration_log.csv", _LogEntries(data, use), config.sensor, gear2)
    cal_set = {k: np.concatenate([sets[g][k] for g in use]) for k in ("u", "tau2", "q1", "truth")}
    cal_payload = np.concatenate([payload_of[g] for g in use])
    sets["cal"] = cal_set
    Q, cols = _Reference(model, cal_set["q1"], cal_set["tau2"], cal_payload)
    cal = IdentifySensor(config.sensor, cal_set["u"], Q, cols, theta1=theta1, corrected=True)
    report: dict = {
        "excluded_poses": data["excluded"],
        "sensor": config.sensor,
        "seed": config.seed,
        "noise": config.noise,
        "friction": config.friction,
        "poses": {g: len(v) for g, v in poses.items()},
        "calibration_sets": use,
        "reach_sign": s,
        "shoulder_offset_m": a1,
        "robot_mass_kg": m_rob,
        "base_static_moment_Nm": m0.tolist(),
        "payload_lateral_offset_m": y_pay,
        "fit": cal.fit.as_dict(),
        "M_x_off_Nm": cal.parameter("M_x_off"),
        "M_y_off_Nm": cal.parameter("M_y_off"),
    }
    try:
        uncorrected = IdentifySensor(config.sensor, cal_set["u"], Q, cols, theta1=theta1, corrected=False)
        report["uncorrected_fit"] = uncorrected.fit.as_dict()
    except Exception as e:  # the uncorrected model may not even be identifiable
        uncorrected = None
        report["uncorrected_fit"] = {"error": str(e)}
    if config.sensor == "spoke_plate":  # correction (b): the paper's grid alone cannot identify the plate
        try:
            g = sets["grid"]
            Qg, cg = _Reference(model, g["q1"], g["tau2"])
            IdentifySensor("spoke_plate", g["u"], Qg, cg)
            report["paper_grid_only"] = "identifiable"
        except Exception as e:
            report["paper_grid_only"] = str(e)
    report["true_sensor"] = _true_sensor(config)
    tilt = _tilt_aware(config, poses, sets, payload_of, st, model)
    # Validation against the plant's truth on held-out poses.
    val = sets["val"]
    pred = cal.reduced_wrench(val["u"], theta1)
    err = pred - val["truth"]
    allcal = np.concatenate([sets[g]["truth"] for g in ("grid", "extension")])
    rng_comp = allcal.max(axis=0) - allcal.min(axis=0)
    report["validation"] = {
        "rms_error": dict(zip(COMPONENTS, np.sqrt(np.mean(err**2, axis=0)).tolist(), strict=True)),
        "max_error": dict(zip(COMPONENTS, np.max(np.abs(err), axis=0).tolist(), strict=True)),
        "range_over_grid": dict(zip(COMPONENTS, rng_comp.tolist(), strict=True)),
        "rms_error_percent_of_range": dict(
            zip(COMPONENTS, (100 * np.sqrt(np.mean(err**2, axis=0)) / rng_comp).tolist(), strict=True)
        ),
    }
    report["tilt_aware"] = {k: v for k, v in tilt.items() if k not in ("cal", "rigid", "design", "design_off")}
    fits = [
        ("rms_error", tilt["cal"]),
        ("rigid_rms_error", tilt["rigid"]),
        ("design_compliance_rms_error", tilt["design"]),
    ]
    fits += [(f"design_compliance_x{scale:g}_rms_error", fit) for scale, fit in tilt["design_off"].items()]
    for key, fit in fits:
        e_t = fit.reduced_wrench(val["u"], theta1) - val["truth"]
        report["tilt_aware"][key] = dict(zip(COMPONENTS, np.sqrt(np.mean(e_t**2, axis=0)).tolist(), strict=True))
    if uncorrected is not None:
        e_unc = uncorrected.reduced_wrench(val["u"], theta1) - val["truth"]
        rms_unc = np.sqrt(np.mean(e_unc**2, axis=0)).tolist()
        report["validation"]["uncorrected_rms_error"] = dict(zip(COMPONENTS, rms_unc, strict=True))
    base = _base_scenario(config)
    period = base.station.time_step
    ch = base.sensor.bridges.channel
    k_avg = int(round(base.average_time / period)) + 1
    runs = 2 if config.friction else 1
    sigma_u = (
        ch.reading_sigma(period) / np.sqrt(k_avg * runs) if config.noise else ch.lsb_at_bridge() / np.sqrt(12.0 * runs)
    )
    sigma_tau = gear2 * base.station.drive.motor_torque_noise / np.sqrt(k_avg * runs)
    predicted = _noise_prediction(cal, sets, sigma_u, sigma_tau, theta1, config.sensor)
    report["validation"]["predicted_rms_from_noise"] = dict(zip(COMPONENTS, predicted.tolist(), strict=True))
    report["noise_model"] = {
        "reading_sigma_per_sample_V": ch.reading_sigma(period),
        "samples_averaged": k_avg,
        "runs_per_pose": runs,
        "sigma_u_per_pose_V": sigma_u,
        "sigma_tau2_per_pose_Nm": sigma_tau,
    }
    # Friction bias of the held motor torque (joint side).
    b = np.concatenate([sets[g]["tau2"] - sets[g]["tau2_true"] for g in ("grid", "extension")])
    report["friction_bias_Nm"] = {
        "mean_of_both_approaches": float(np.mean(b)),
        "rms": float(np.sqrt(np.mean(b**2))),
        "max_abs": float(np.max(np.abs(b))),
    }
    if config.friction:
        runs_t = np.concatenate([np.array([r for r in sets[g]["tau2_runs"]]) for g in ("grid", "extension")])
        true_t = np.concatenate([sets[g]["tau2_true"] for g in ("grid", "extension")])
        report["friction_bias_Nm"]["from_below_mean"] = float(np.mean(runs_t[:, 0] - true_t))
        report["friction_bias_Nm"]["from_above_mean"] = float(np.mean(runs_t[:, 1] - true_t))
    # Eq. (20) along the quasi-static path (measured with the calibrated sensor).
    path = sets["path"]
    h_path = cal.reduced_wrench(path["u"], theta1)
    static = FitStaticPathModel(path["tcp"], h_path)
    e_path = PredictStaticPathModel(static, path["tcp"]) - path["truth"]
    report["static_path_model"] = {
        "rms_error": dict(zip(COMPONENTS, np.sqrt(np.mean(e_path**2, axis=0)).tolist(), strict=True)),
        "max_error": dict(zip(COMPONENTS, np.max(np.abs(e_path), axis=0).tolist(), strict=True)),
        "points": len(path["tcp"]),
        "fit": static.as_dict(),
    }
    (out / "metrics.json").write_text(StrictJson(report, indent=1))
    _plots(out, config, poses, sets, cal, model)
    _plot_path(out, h_path, PredictStaticPathModel(static, path["tcp"]), path["truth"])
    return report


def _tilt_aware(config, poses, sets, payload_of, st, model: tuple) -> dict:
    """The tilt-aware reference on the grid and the extension poses: the compliance identified, and taken from the
    mount's design (its 1/k_rx, 1/k_ry); beside them the rigid reference on the same poses.

    On the load cells' paper grid alone the compliance is barely identified (on the first runs its standard errors
    exceeded the values): there the payload is 0, so Z_reach is the same in every pose and f_Bz is constant, and
    the lean is close to a scale of the reach moment. The extension poses vary both. What limits it even then is
    the held joint-2 torque's friction scatter (0.23-0.33 N·m RMS after averaging both approaches, the size of
    the lean itself over the grid).
    """
    use = ["grid", "extension"]
    cal_set = {k: np.concatenate([sets[g][k] for g in use]) for k in ("u", "tau2", "q1")}
    payload = np.concatenate([payload_of[g] for g in use])
    Q, cols = _Reference(model, cal_set["q1"], cal_set["tau2"], payload)
    theta1 = model[-1]
    mount = _base_scenario(config).station.mount
    top = st.mount.top_body
    heights = TiltHeights(
        [e for g in use for e in poses[g]], mount.p_BoBs_B(), top.default_mass(), p_BoTopcm_B=top.default_com()
    )
    p_CoBs_B = mount.p_BoBs_B() - mount.p_BoCo_B()
    rigid = IdentifySensor(config.sensor, cal_set["u"], Q, cols, theta1=theta1)
    cal = IdentifySensorTiltAware(
        config.sensor, cal_set["u"], Q, cols, cal_set["q1"], heights, theta1=theta1, p_CoBs_B=p_CoBs_B
    )
    k_rot = mount.stiffness().diagonal()[3:5]
    # The design's compliance is the designer's computation, not the plant's spring (``design_compliance``: the
    # plate's FE model, the cells' datasheet deflection); 20 % off either way is the floor's sensitivity to it.
    design_compliance = mount.design_compliance()

    def design_fit(scale: float):
        return IdentifySensorTiltAware(
            config.sensor,
            cal_set["u"],
            Q,
            cols,
            cal_set["q1"],
            heights,
            theta1=theta1,
            p_CoBs_B=p_CoBs_B,
            compliance=scale * design_compliance,
        )

    design = design_fit(1.0)
    design_off = {scale: design_fit(scale) for scale in DESIGN_COMPLIANCE_OFF}
    i = [cal.fit.names.index(n) for n in TILT_NAMES]
    return {
        "calibration_sets": use,
        "fit": cal.fit.as_dict(),
        "cal": cal,
        "rigid": rigid,
        "design": design,
        "design_off": design_off,
        "compliance_rad_per_Nm": {
            "identified": cal.fit.parameters[i].tolist(),
            "standard_error": cal.fit.standard_errors[i].tolist(),
            "mount_true": (1.0 / k_rot).tolist(),
            "design": design_compliance.tolist(),
            "design_source": type(mount).DESIGN_COMPLIANCE_SOURCE,
        },
        "heights_kg_m": {
            "Z_lat_range": [float(heights[:, 0].min()), float(heights[:, 0].max())],
            "Z_reach_range": [float(heights[:, 1].min()), float(heights[:, 1].max())],
        },
    }


def _true_sensor(config: CalibrationRunConfig) -> dict:
    base = _base_scenario(config)
    if config.sensor == "load_cells":
        t = base.sensor.bridges.true_calibration()
        return {
            "k_w": t["k_w"].tolist(),
            "d_w_from_bridge_offsets_only": t["d_w"].tolist(),
            "note": "identified d_w also absorb the plate's weight and the arm base's constant moment",
        }
    dev = base.sensor.bridges.true_deviations()
    return {
        "gauge_factors": dev["gauge_factors"].tolist(),
        "bridge_offsets_V_per_V": dev["offset"].tolist(),
        "note": "S_m is identifiable only off the saddle pattern u1 - u2 + u3 - u4 (fixed at 0)",
    }


def _plots(out, config, poses, sets, cal, model: tuple) -> None:

    # Fig. 9 analogue: calibrated estimate minus eq. (15) reference, and minus plant truth.
    g = sets["grid"]
    Q, cols = _Reference(model, g["q1"], g["tau2"])
    theta1 = model[-1]
    ref = (Q + cols @ [cal.parameter("M_x_off"), cal.parameter("M_y_off")]).reshape(-1, 3)
    est = cal.reduced_wrench(g["u"], theta1)
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for k, (ax, name) in enumerate(zip(axes, ("e_f [N]", "e_Mx [N·m]", "e_My [N·m]"), strict=True)):
        ax.plot(est[:, k] - ref[:, k], ".-", label="estimate - reference (eq. 15 corrected)")
        ax.plot(est[:, k] - g["truth"][:, k], ".", label="estimate - plant truth")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("calibration pose, q1 sweeps of q2 [index]")
    axes[0].set_title(f"{config.sensor}: calibration errors over the paper's grid (Fig. 9 analogue)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "calibration_errors.png", dpi=110)
    plt.close(fig)
    # Fig. 8 analogue: voltages and motor torque along one q1 sweep.
    q1_target = np.array([e["q"][0] for e in poses["grid"]])
    pick = np.argmin(np.abs(q1_target - np.radians(-45.0 if not config.short else -90.0)))
    sel = np.isclose(q1_target, q1_target[pick])
    q2 = np.degrees([e["q"][1] for e, m in zip(poses["grid"], sel, strict=True) if m])
    fig, (a1x, a2x) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i in range(g["u"].shape[1]):
        a1x.plot(q2, 1e3 * g["u"][sel, i], "o-", label=f"u{i + 1}")
    a1x.set_ylabel("bridge voltage [mV]")
    a1x.legend(fontsize=8)
    a2x.plot(q2, g["tau2"][sel], "o-", label="i_G2 M_mot,2 (mean of both approaches)")
    a2x.plot(q2, g["tau2_true"][sel], "x", label="true joint-2 torque")
    a2x.set_ylabel("joint-2 torque [N·m]")
    a2x.set_xlabel("q2 [deg]")
    a2x.legend(fontsize=8)
    a1x.set_title(f"calibration motion at q1 = {np.degrees(q1_target[pick]):.0f} deg (Fig. 8 analogue)", fontsize=9)
    for a in (a1x, a2x):
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "calibration_motion.png", dpi=110)
    plt.close(fig)


def _plot_path(out, measured, model, truth) -> None:

    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for k, (ax, name) in enumerate(zip(axes, ("f_Bz [N]", "M_Bx [N·m]", "M_By [N·m]"), strict=True)):
        ax.plot(measured[:, k], "o-", label="measured (calibrated sensor)")
        ax.plot(model[:, k], "x--", label="eq. (20) static model, with intercept")
        ax.plot(truth[:, k], ".", label="plant truth")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("point along the quasi-static path [index]")
    axes[0].set_title("base wrench along the tool-change path (Fig. 10 analogue)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "static_path_model.png", dpi=110)
    plt.close(fig)


def _LogEntries(data: dict, use: list) -> list[dict]:
    """The measurements as a user's log holds them (``calibration_log``): a pose a calibration or held-out pose, a
    row a run (each approach's window mean, at the window's end), the joint-2 motor torque on the motor side."""
    entries = []
    for which, groups in (("calibration", use), ("validation", ["validation"])):
        for group in groups:
            for e in data[group]:
                rows = []
                for r in e["runs"]:
                    q = json.loads(r["q"]) if isinstance(r["q"], str) else list(r["q"])
                    rows.append(
                        {
                            "time": 0.0,
                            "q": [r["q1"], r["q2"], *q[2:]],
                            "payload": r["payload_mass"],
                            "motor_torque_2": r["motor_torque_2"],
                            "u": [r[f"u_{i + 1}"] for i in range(4)],
                        }
                    )
                entries.append({"pose": len(entries), "set": which, "rows": rows})
    return entries


def CalibrateFromLog(sensor: str, log: str | Path, out) -> dict:
    """Identifies ``sensor`` from a recorded log (``calibration_log``: the schema) as ``RunCalibration`` identifies
    it from simulated poses (the corrected eq. 15: the reference wrench from the joint-2 torque and the robot
    model, with both offsets), and validates it on the log's held-out poses against the same model reference
    with the identified offsets: no plant truth, as on a real robot. Writes ``metrics.json`` into ``out``.

    Returns:
        {"sensor", "log", "poses", "rows_per_pose", "fit", "M_x_off_Nm", "M_y_off_Nm",
        "calibration_residual" and "validation" ({"rms_error", "max_error"} per component [N, N·m])}.

    Raises:
        LogError: the log breaks its schema (names the row or the column).
        CalibrationError: the log's poses do not identify the sensor (names what).
    """
    data = ReadCalibrationLog(log, sensor)
    model = _ReferenceModel(sensor)
    theta1 = model[-1]
    cal_set, val_set = data.select("calibration"), data.select("validation")
    if cal_set["u"].shape[0] == 0:
        raise LogError(f"{log}: no pose in set 'calibration'")

    def reference(part) -> tuple:
        return _Reference(model, part["q1"], part["tau2"], part["payload"])

    Q, cols = reference(cal_set)
    cal = IdentifySensor(sensor, cal_set["u"], Q, cols, theta1=theta1, corrected=True)
    offsets = np.array([cal.parameter("M_x_off"), cal.parameter("M_y_off")])

    def errors(part) -> dict:
        q_ref, c_ref = reference(part)
        e = cal.reduced_wrench(part["u"], theta1) - (q_ref + c_ref @ offsets).reshape(-1, 3)
        return {
            "rms_error": dict(zip(COMPONENTS, np.sqrt(np.mean(e**2, axis=0)).tolist(), strict=True)),
            "max_error": dict(zip(COMPONENTS, np.max(np.abs(e), axis=0).tolist(), strict=True)),
        }

    report = {
        "sensor": sensor,
        "log": str(log),
        "poses": {which: int(sum(x == which for x in data.sets)) for which in ("calibration", "validation")},
        "rows_per_pose": {"min": int(min(data.rows)), "max": int(max(data.rows))},
        "fit": cal.fit.as_dict(),
        "M_x_off_Nm": offsets[0],
        "M_y_off_Nm": offsets[1],
        "calibration_residual": errors(cal_set),
        "validation": errors(val_set) if val_set["u"].shape[0] else None,
    }
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(StrictJson(report, indent=2))
    return report


def _metrics(report: dict) -> dict:
    """The study's scalars: the held-out RMS error of each identified component [N, N·m] (NaN: a log without
    held-out poses) and M_x,off [N·m]."""
    rms = (report["validation"] or {}).get("rms_error", dict.fromkeys(("f_Bz", "M_Bx", "M_By"), float("nan")))
    return {**{f"rms_error_{k}": float(v) for k, v in rms.items()}, "M_x_off_Nm": float(report["M_x_off_Nm"])}


def _study(config: CalibrationRunConfig, out, progress: bool, resume: bool) -> dict:
    if config.from_log is not None:
        config.validate()
        return CalibrateFromLog(config.sensor, config.from_log, out)
    return RunCalibration(config, out, progress=progress)


def _summary(config: CalibrationRunConfig, report: dict) -> str:
    def rms(errors: dict) -> str:
        e = errors["rms_error"]
        return f"f_Bz {e['f_Bz']:.3f} N, M_Bx {e['M_Bx']:.3f} N·m, M_By {e['M_By']:.3f} N·m"

    offsets = f"M_x,off {report['M_x_off_Nm']:.2f} N·m"
    if config.from_log is None:
        pred = report["validation"]["predicted_rms_from_noise"]
        return (
            f"calibrate {config.sensor}: held-out RMS {rms(report['validation'])} (noise alone predicts "
            f"{pred['f_Bz']:.3f}, {pred['M_Bx']:.3f}, {pred['M_By']:.3f}); {offsets}"
        )
    parts = [("calibration poses, residual", report["calibration_residual"]), ("held-out", report["validation"])]
    lines = [
        f"calibrate {config.sensor} from {config.from_log}: {what} RMS against the model {rms(errors)}"
        for what, errors in parts
        if errors is not None
    ]
    return "\n".join([*lines, f"  {offsets}, M_y,off {report['M_y_off_Nm']:.2f} N·m"])


SPEC = StudySpec(
    name="calibration_run",
    description="a base sensor's calibration against the robot model (Gattringer §4)",
    config_type=CalibrationRunConfig,
    study=_study,
    scalars=_metrics,
    metrics=("rms_error_f_Bz", "rms_error_M_Bx", "rms_error_M_By", "M_x_off_Nm"),
    result_key="calibration",
    summary=_summary,
)
