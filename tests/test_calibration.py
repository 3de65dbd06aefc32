"""Calibration (Gattringer et al. 2021 §4): identification algebra, the corrections, bridges, reconstruction.

The noise-free checks use an independent forward model: numpy forward kinematics of the
TX90L tables on a rigid base (``plants/chain_kinematics.py``, no Drake), the static load
sharing of the cells and the beam-theory strains of the plate, and the bridges' analog
outputs. The simulated run (Drake) is checked against the plant's ground truth.
"""

import json
import warnings

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from basesense.diagrams.analysis.sweep import SweepExecution
from basesense.diagrams.cli import main
from basesense.diagrams.scenarios.calibration_pose import CalibrationPoseScenario, RunCalibrationPose
from basesense.diagrams.studies.calibration_run import (
    BaseStaticMoment,
    CalibrationRunConfig,
    PayloadLateralOffset,
    ReachSign,
    TiltHeights,
)
from basesense.diagrams.studies.paper_chain import CachedCalibrationRun
from basesense.plants.arm_specs import TX90L_DH, arm_spec
from basesense.plants.chain_kinematics import arm_com, rot_axis
from basesense.plants.mount_load_cells import LoadCellMountConfig, cell_forces
from basesense.plants.mount_spoke_plate import SpokePlateMountConfig
from basesense.plants.station import MakeStation
from basesense.systems.base_wrench_reconstruction import BaseWrenchReconstruction
from basesense.systems.calibration import (
    GRAVITY,
    CalibrationError,
    FitStaticPathModel,
    IdentifySensor,
    IdentifySensorTiltAware,
    IllConditionedWarning,
    PredictStaticPathModel,
    ReferenceWrench,
    SolveLeastSquares,
    TiltColumns,
)
from basesense.systems.load_cell_bridges import LoadCellBridgeConfig, LoadCellBridges
from basesense.systems.strain_gauge_plate import StrainGaugePlate, StrainGaugePlateConfig

SPEC = arm_spec("tx90l")
A1 = float(TX90L_DH[0, 2])
TOOL_COM = np.array([0.0, 0.0, 0.05])


def _rigid_base(q, payload=0.0):
    """(h_B (τ, f) at Bo in B, holding torque of joint 2) of the arm on a rigid base, numpy only."""
    extra = [("tcp", payload, TOOL_COM)] if payload > 0 else None

    def com(qq):
        return arm_com(SPEC, qq, np.eye(4), extra)

    m, p = com(q)
    f = np.array([0.0, 0.0, -m * GRAVITY])
    h = 1e-6
    e2 = np.array([0, h, 0, 0, 0, 0])
    tau2 = m * GRAVITY * (com(q + e2)[1][2] - com(q - e2)[1][2]) / (2 * h)
    return np.concatenate([np.cross(p, f), f]), tau2


def _paper_grid(step=15.0):
    return [np.radians([a, b, 0, 0, 0, 0]) for a in (-135.0, -45.0, 0.0, 90.0) for b in np.arange(90.0, -6.0, -step)]


def _extension():
    return [
        (np.radians([a, b, c, 0, e, 0]), mp)
        for mp in (0.0, 2.5, 5.0)
        for a in (-90.0, 30.0)
        for b, c, e in ((20.0, 30.0, 0.0), (45.0, -30.0, 40.0))
    ]


def _cells_voltages(h_B, bridges: LoadCellBridgeConfig, mount: LoadCellMountConfig):
    tau_B, f_B = h_B[:3], h_B[3:]
    r = -mount.p_BoCo_B()  # p_CoBo
    f_C, tau_C = -f_B, -(tau_B + np.cross(r, f_B))  # elastic wrench on the plate at Co
    return bridges.bridge_voltages(cell_forces(mount, tau_C, f_C))[0]


def _plate_voltages(h_B, bridges: StrainGaugePlateConfig, plate: SpokePlateMountConfig):
    tau_B, f_B = h_B[:3], h_B[3:]
    r = -plate.p_BoCo_B()
    load = np.concatenate([f_B, tau_B + np.cross(r, f_B)])  # arm on hub, at Co
    k = plate.stiffness()
    twist = load / np.concatenate([k.translational, k.rotational])
    return bridges.bridge_voltages(plate.gauge_strain_matrix() @ twist)[0]


def _dataset(poses, voltages, payloads=None):
    payloads = payloads or [0.0] * len(poses)
    hs, t2 = zip(*[_rigid_base(q, mp) for q, mp in zip(poses, payloads, strict=True)], strict=True)
    u = np.array([voltages(h) for h in hs])
    q1 = np.array([q[0] for q in poses])
    truth = np.array([[h[5], h[0], h[1]] for h in hs])
    return u, q1, np.array(t2), np.array(payloads), truth


def test_least_squares_identifies_names_rank_deficiency_and_warns():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((40, 3))
    p = np.array([1.0, -2.0, 0.5])
    fit = SolveLeastSquares(A, A @ p + 1e-3 * rng.standard_normal(40), ["a", "b", "c"])
    assert fit.rank == 3 and np.all(np.abs(fit.parameters - p) < 5 * fit.standard_errors + 1e-12)
    assert 1e-4 < fit.standard_errors[0] < 1e-3  # σ/√N scale
    B = np.column_stack([A[:, 0], A[:, 0], A[:, 2]])
    with pytest.raises(CalibrationError, match=r"2 of 3.*a - 1·b|2 of 3.*b - 1·a"):
        SolveLeastSquares(B, B @ p, ["a", "b", "c"])
    C = np.column_stack([A[:, 0], A[:, 0] + 1e-8 * A[:, 1], A[:, 2]])
    with pytest.warns(IllConditionedWarning):
        SolveLeastSquares(C, C @ p, ["a", "b", "c"])


def test_reach_moment_is_the_joint2_torque_plus_a_constant_that_eq15_misses():
    """Correction (a), physics first: T = m g x' of the turning links = s τ2 + M_y,off, M_y,off ≠ 0."""
    s = ReachSign("tx90l")
    base = SPEC.base
    E = []
    for q in _paper_grid(5.0):
        q0 = q.copy()
        q0[0] = 0.0  # the frame turning with q1
        m, p = arm_com(SPEC, q0, np.eye(4))
        turning = m * GRAVITY * p[0] - base.mass * GRAVITY * base.p_LoLcm_L[0]
        E.append(turning - s * _rigid_base(q0)[1])
    E = np.array(E)
    assert np.ptp(E) < 1e-6 * np.max(np.abs(E))
    assert abs(E[0]) > 10.0  # tens of N·m: the 50 mm shoulder offset and link 1's COM


def test_load_cells_recovered_exactly_with_the_corrections_and_biased_without():
    bridges = LoadCellBridgeConfig(seed=4, cross_sensitivity=0.0)
    mount = LoadCellMountConfig()
    poses = _paper_grid(5.0)
    u, q1, t2, mp, _ = _dataset(poses, lambda h: _cells_voltages(h, bridges, mount))
    s, m0 = ReachSign("tx90l"), BaseStaticMoment("tx90l")
    Q, cols = ReferenceWrench(q1, t2, SPEC.total_mass(), A1, payload_mass=mp, reach_sign=s, static_moment=m0)
    cal = IdentifySensor("load_cells", u, Q, cols, theta1=mount.theta1())
    truth = bridges.true_calibration()
    k, d = cal.fit.parameters[0:6:2], cal.fit.parameters[1:6:2]
    np.testing.assert_allclose(k, truth["k_w"], rtol=1e-6)
    np.testing.assert_allclose(d, truth["d_w"], rtol=1e-6, atol=1e-6 * np.max(np.abs(truth["k_w"])) * 1e-5)
    # M_x,off and M_y,off against the numpy model: lateral and reach moments of the turning links.
    q0 = np.radians([0, 40, 0, 0, 0, 0])
    m, p = arm_com(SPEC, q0, np.eye(4))
    lateral = -(m * GRAVITY * p[1] - SPEC.base.mass * GRAVITY * SPEC.base.p_LoLcm_L[1])
    reach = m * GRAVITY * p[0] - SPEC.base.mass * GRAVITY * SPEC.base.p_LoLcm_L[0] - s * _rigid_base(q0)[1]
    assert cal.parameter("M_x_off") == pytest.approx(lateral, rel=1e-6)
    assert cal.parameter("M_y_off") == pytest.approx(reach, rel=1e-6)
    # The paper's eq. 15 as printed (no M_y,off column) on the same data: gains visibly off.
    bad = IdentifySensor("load_cells", u, Q, cols, theta1=mount.theta1(), corrected=False)
    assert np.max(np.abs(bad.fit.parameters[0:6:2] / truth["k_w"] - 1)) > 0.01


def test_plate_needs_the_extra_poses_and_reports_what_stays_unidentifiable():
    bridges = StrainGaugePlateConfig(seed=5)
    plate = SpokePlateMountConfig()
    volts = lambda h: _plate_voltages(h, bridges, plate)  # noqa: E731
    s, m0 = ReachSign("tx90l"), BaseStaticMoment("tx90l")
    poses = _paper_grid(5.0)
    u, q1, t2, mp, _ = _dataset(poses, volts)
    Q, cols = ReferenceWrench(q1, t2, SPEC.total_mass(), A1, payload_mass=mp, reach_sign=s, static_moment=m0)
    # On the paper's grid f_Bz never changes: the scale of Σu cannot be told from the offsets.
    with pytest.raises(CalibrationError, match="not identifiable: .*off"):
        IdentifySensor("spoke_plate", u, Q, cols)
    ext_poses, ext_mp = zip(*_extension(), strict=True)
    u2, q12, t22, mp2, _ = _dataset(list(poses) + list(ext_poses), volts, [0.0] * len(poses) + list(ext_mp))
    Q2, cols2 = ReferenceWrench(
        q12,
        t22,
        SPEC.total_mass(),
        A1,
        payload_mass=mp2,
        reach_sign=s,
        static_moment=m0,
        payload_lateral_offset=PayloadLateralOffset("tx90l"),
    )
    cal = IdentifySensor("spoke_plate", u2, Q2, cols2)
    assert cal.fit.rank == 14 and len(cal.fit.fixed) == 3  # 17 parameters, 3 saddle combinations fixed
    # Held-out poses (all joints, payloads) reproduce the rigid-base truth to 1e-6.
    rng = np.random.default_rng(1)
    held = [np.radians(rng.uniform([-150, 0, -50, -80, -50, -80], [150, 70, 70, 80, 50, 80])) for _ in range(10)]
    uh, _, _, _, truth = _dataset(held, volts, list(rng.uniform(0, 5, 10)))
    est = cal.reduced_wrench(uh)
    assert np.all(np.max(np.abs(est - truth), axis=0) < 1e-6 * np.max(np.abs(truth), axis=0))
    lateral = cal.parameter("M_x_off")
    u_cells, Q_cells, cols_cells, theta1 = _cells_args(poses, s, m0)
    load_cell_cal = IdentifySensor("load_cells", u_cells, Q_cells, cols_cells, theta1=theta1)
    assert lateral == pytest.approx(load_cell_cal.parameter("M_x_off"), rel=1e-6)


def _cells_args(poses, s, m0):
    bridges, mount = LoadCellBridgeConfig(seed=4, cross_sensitivity=0.0), LoadCellMountConfig()
    u, q1, t2, mp, _ = _dataset(poses, lambda h: _cells_voltages(h, bridges, mount))
    Q, cols = ReferenceWrench(q1, t2, SPEC.total_mass(), A1, payload_mass=mp, reach_sign=s, static_moment=m0)
    return u, Q, cols, mount.theta1()


def _tilted_base(q, payload, compliance, depth):
    """(h_B at Bo in B, τ2, M about Bs in B) of the arm on a base that turns by θ = C ⊙ M_Bs, numpy only.

    The exact lean, solved by fixed-point iteration: the arm's weight is taken in the turned base frame and the
    joint-2 holding torque from the potential energy there; nothing of the tilt-aware reference's first-order
    model (its heights Z_lat, Z_reach) is used.
    """
    extra = [("tcp", payload, TOOL_COM)] if payload > 0 else None
    theta, X = np.zeros(3), np.eye(4)
    for _ in range(60):
        a = np.linalg.norm(theta)
        X[:3, :3] = rot_axis(theta / a, a) if a > 0 else np.eye(3)
        m, p = arm_com(SPEC, q, X, extra)
        weight = np.array([0.0, 0.0, -m * GRAVITY])
        f_B, tau_B = X[:3, :3].T @ weight, X[:3, :3].T @ np.cross(p, weight)
        M_Bs = tau_B + np.cross([0.0, 0.0, depth], f_B)
        new = np.array([compliance[0] * M_Bs[0], compliance[1] * M_Bs[1], 0.0])
        if np.max(np.abs(new - theta)) < 1e-15:
            break
        theta = new
    h, e2 = 1e-6, np.array([0, 1e-6, 0, 0, 0, 0])
    tau2 = m * GRAVITY * (arm_com(SPEC, q + e2, X, extra)[1][2] - arm_com(SPEC, q - e2, X, extra)[1][2]) / (2 * h)
    return np.concatenate([tau_B, f_B]), tau2, M_Bs


def test_the_tilt_aware_reference_recovers_the_cells_and_the_compliance_of_a_tilting_base():
    """On a base that turns under the arm's moment by the cells' own compliance (2.3 and 1.7 µrad/(N·m)), the rigid
    eq. (15) biases the gains by 0.1 % and misreads held-out poses by 0.4 N·m; the tilt-aware reference recovers
    gains and compliance and leaves the second-order rest (θ² ~ 1e-6 of M)."""
    bridges, mount = LoadCellBridgeConfig(seed=4, cross_sensitivity=0.0), LoadCellMountConfig()
    compliance, depth = 1.0 / mount.stiffness().diagonal()[3:5], -mount.p_BoBs_B()[2]
    assert np.allclose(mount.p_BoCo_B(), mount.p_BoBs_B())  # the cells tilt about Bs itself

    def dataset(poses):
        data = [_tilted_base(q, mp, compliance, depth) for q, mp in poses]
        u = np.array([_cells_voltages(h, bridges, mount) for h, _, _ in data])
        return u, np.array([q[0] for q, _ in poses]), np.array([d[1] for d in data]), data

    poses = [(q, 0.0) for q in _paper_grid(5.0)] + list(_extension())
    u, q1, t2, _ = dataset(poses)
    mp = np.array([m for _, m in poses])
    Q, cols = ReferenceWrench(
        q1,
        t2,
        SPEC.total_mass(),
        A1,
        payload_mass=mp,
        reach_sign=ReachSign("tx90l"),
        static_moment=BaseStaticMoment("tx90l"),
        payload_lateral_offset=PayloadLateralOffset("tx90l"),
    )
    rigid = IdentifySensor("load_cells", u, Q, cols, theta1=mount.theta1())
    heights = TiltHeights([{"q": q, "payload_mass": m} for q, m in poses], mount.p_BoBs_B())
    tilt = IdentifySensorTiltAware("load_cells", u, Q, cols, q1, heights, theta1=mount.theta1())
    k_true = bridges.true_calibration()["k_w"]
    assert np.max(np.abs(rigid.fit.parameters[0:6:2] / k_true - 1)) > 5e-4
    np.testing.assert_allclose(tilt.fit.parameters[0:6:2], k_true, rtol=1e-5)
    np.testing.assert_allclose([tilt.parameter("C_Bx"), tilt.parameter("C_By")], compliance, rtol=5e-3)
    rng = np.random.default_rng(1)
    held = [
        (np.radians(rng.uniform([-150, 0, -50, -80, -50, -80], [150, 70, 70, 80, 50, 80])), m)
        for m in rng.uniform(0, 5, 10)
    ]
    uh, _, _, data = dataset(held)
    truth = np.array([[h[5], M[0], M[1]] for h, _, M in data])
    assert np.max(np.abs(rigid.reduced_wrench(uh, mount.theta1()) - truth)) > 0.2
    assert np.max(np.abs(tilt.reduced_wrench(uh, mount.theta1()) - truth)) < 2e-3


@pytest.mark.slow
@pytest.mark.parametrize("sensor", ["load_cells", "spoke_plate"])
def test_the_tilt_aware_reference_explains_the_plants_reach_moment(sensor):
    """Reaching out from q2 = 0 to 1.4 rad (q1 = 0) raises the reach moment by ~313 N·m. On the plant's compliant
    mount its change differs from s Δτ2 (the rigid eq. 15, offsets cancel) by the lean: 0.28 N·m on the cells,
    0.66 N·m on the plate. The tilt-aware columns with the mount's true compliance (1/k_rx, 1/k_ry of its design)
    account for it to 0.01 N·m (the rest: the 0.5 s window's residual sway, below the calibration's noise floor)."""
    runs = []
    for q2 in (0.0, 1.4):
        s = CalibrationPoseScenario(q=[0.0, q2, 0.0, 0.0, 0.0, 0.0], settle_time=1.2, average_time=0.5)
        s.station.mount, s.sensor, s.station.friction_enabled = sensor, sensor, False
        runs.append(RunCalibrationPose(s))
    mount = s.station.mount
    top = MakeStation(s.station_config()).mount.top_body
    poses = [{"q": [0.0, q2, 0.0, 0.0, 0.0, 0.0], "payload_mass": 0.0} for q2 in (0.0, 1.4)]
    heights = TiltHeights(poses, mount.p_BoBs_B(), top.default_mass(), p_BoTopcm_B=top.default_com())
    M = np.array([[r["true_M_Bx"], r["true_M_By"]] for r in runs])
    lean = TiltColumns([0.0, 0.0], M, heights) @ (1.0 / mount.stiffness().diagonal()[3:5])
    change = M[1, 1] - M[0, 1]
    rigid = ReachSign("tx90l") * (runs[1]["true_joint_torque_2"] - runs[0]["true_joint_torque_2"])
    assert change == pytest.approx(313.0, abs=2.0)
    assert abs(rigid - change) > 0.2
    assert abs(rigid + lean[5] - lean[2] - change) < 0.01


@pytest.mark.slow
def test_a_calibration_pose_starts_on_a_loaded_base_and_reads_it_settled():
    """The measurement window (0.5 s after a 0.3 s approach) reads the base at rest: averaged over the two
    approaches, as the calibration does, the window's true lateral and reach moments are within 0.1 N·m of
    those 3 s later (about the injected noise's share of the fitted moments, 0.06 N·m). Started on an undeflected
    mount, the plate's 8 Hz lateral sway was still 4 N·m off in that window."""
    diff = []
    for approach in (-1.0, 1.0):
        read = []
        for settle in (0.5, 3.0):
            s = CalibrationPoseScenario(q=[0.3, 0.0, 0.2, 0.0, 0.0, 0.0], approach=approach, settle_time=settle)
            s.station.mount = s.sensor = "spoke_plate"
            m = RunCalibrationPose(s)
            read.append([m["true_M_Bx"], m["true_M_By"]])
        diff.append(np.subtract(*read))
    assert np.all(np.abs(np.mean(diff, axis=0)) < 0.1)


def test_static_path_model_with_intercept_is_exact_on_an_affine_field():
    rng = np.random.default_rng(2)
    r = rng.uniform(-0.5, 1.0, (12, 3))
    S, h0 = rng.standard_normal((3, 3)) * 100, np.array([-1177.0, 20.0, -30.0])
    fit = FitStaticPathModel(r, r @ S.T + h0)
    np.testing.assert_allclose(PredictStaticPathModel(fit, r), r @ S.T + h0, atol=1e-8)
    np.testing.assert_allclose(fit.parameters.reshape(3, 4)[:, 3], h0, atol=1e-8)


def _sample(system, port_in, value, steps, period=4e-4):

    b = DiagramBuilder()
    sys_ = b.AddSystem(system)
    src = b.AddSystem(ConstantVectorSource(value))
    b.Connect(src.get_output_port(), sys_.GetInputPort(port_in))
    logs = [LogVectorOutput(sys_.get_output_port(i), b, period) for i in range(2)]
    d = b.Build()
    sim = Simulator(d)
    sim.AdvanceTo(steps * period)
    return [lg.FindLog(sim.get_context()).data() for lg in logs]


def test_load_cell_bridges_gain_noise_and_saturation():
    cfg = LoadCellBridgeConfig(seed=3)
    forces = np.array([1000.0, 5.0, -3.0, 400.0, 0.0, 0.0, 2000.0, 0.0, 1.0])
    v_true, over = cfg.bridge_voltages(forces)
    assert not np.any(over)
    # The datasheet's model, by hand: S V_ex / F_rated = 2 mV/V x 10 V / 2942 N = 6.80 µV/N. With no load a cell
    # reads its zero offset, within ±0.02 mV/V x 10 V; the slope between 0 and the axial load is the nominal one
    # within the ±0.2 % gain tolerance (the offset and the cross-sensitivity cancel in the difference: purely axial).
    axial = np.array([1000.0, 0, 0, 400.0, 0, 0, 2000.0, 0, 0])
    zero, _ = cfg.bridge_voltages(np.zeros(9))
    assert np.all(np.abs(zero) <= 0.02e-3 * 10.0)
    slope = (cfg.bridge_voltages(axial)[0] - zero) / axial[::3]
    nominal = 2e-3 * 10.0 / (300.0 * 9.80665)
    assert np.all(np.abs(slope / nominal - 1) <= 0.004e-3 / 2e-3)
    # The three cells are seeded apart (seed 3: -0.19 %, -0.03 %, -0.03 %): a gain error to calibrate away. A tenth
    # of the tolerance, so that rounding (1e-15) cannot pass for it.
    assert np.ptp(slope / nominal) > 0.1 * 0.004e-3 / 2e-3
    volts, sat = _sample(LoadCellBridges(cfg, 4e-4), "cell_forces", forces, 4000)
    sigma = cfg.channel.reading_sigma(4e-4)
    np.testing.assert_allclose(volts.mean(axis=1), v_true, atol=5 * sigma / np.sqrt(volts.shape[1]))
    np.testing.assert_allclose(volts.std(axis=1), sigma, rtol=0.1)
    assert not sat.any()
    again, _ = _sample(LoadCellBridges(cfg, 4e-4), "cell_forces", forces, 50)
    np.testing.assert_array_equal(again, volts[:, : again.shape[1]])  # same seed, same numbers
    over_rating = forces.copy()
    over_rating[3] = 1.01 * cfg.rated_force
    _, sat = _sample(LoadCellBridges(cfg, 4e-4), "cell_forces", over_rating, 5)
    assert np.all(sat[1] == 1.0) and not sat[0].any() and not sat[2].any()


def test_strain_gauge_plate_half_bridges_and_adc_clip():
    cfg = StrainGaugePlateConfig(seed=1)
    eps = np.array([300e-6, -300e-6, 100e-6, -100e-6, 0.0, 0.0, -200e-6, 200e-6])
    v, _ = cfg.bridge_voltages(eps)
    G, off = cfg.strain_to_bridge()
    # Bending ±ε in a half bridge: V_ex k ε / 2 (within the 1 % gauge-factor mismatch).
    assert (v[0] - off[0]) == pytest.approx(10.0 * 2.0 * 300e-6 / 2, rel=0.011)
    assert abs(v[2] - off[2]) < 1e-12
    big = eps * 9.0  # 2.7 mV/V, 27 mV amplified ×400 leaves the ±10 V ADC
    volts, sat = _sample(StrainGaugePlate(cfg, 4e-4), "gauge_strains", big, 5)
    assert sat[0].all() and not sat[2].any()


def test_reconstruction_marks_saturated_samples_invalid():
    theta1 = LoadCellMountConfig().theta1()
    rec = BaseWrenchReconstruction.ForLoadCells(np.full(3, 1.47e5), np.zeros(3), theta1)
    ctx = rec.CreateDefaultContext()
    rec.GetInputPort("voltages").FixValue(ctx, [2.7e-3, 2.7e-3, 2.7e-3])
    rec.GetInputPort("saturated").FixValue(ctx, [0.0, 0.0, 0.0])
    h = rec.GetOutputPort("h_B_red").Eval(ctx)
    assert h[0] == pytest.approx(-3 * 1.47e5 * 2.7e-3) and rec.GetOutputPort("valid").Eval(ctx)[0] == 1.0
    rec.GetInputPort("saturated").FixValue(ctx, [0.0, 1.0, 0.0])
    assert np.all(np.isnan(rec.GetOutputPort("h_B_red").Eval(ctx)))
    assert rec.GetOutputPort("valid").Eval(ctx)[0] == 0.0


@pytest.mark.slow
@pytest.mark.parametrize("sensor", ["load_cells", "spoke_plate"])
def test_simulated_calibration_validates_against_plant_truth(sensor, tmp_path):
    """The reduced grid's run (shared through the calibration cache with notebook 02, which reads the same run:
    the suite's temporary folder is its own, tests/conftest.py, so the run is this code's)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IllConditionedWarning)
        report, folder = CachedCalibrationRun(
            CalibrationRunConfig(sensor=sensor, short=True, execution=SweepExecution(workers=2))
        )
    val = report["validation"]
    for c in ("f_Bz", "M_Bx", "M_By"):
        assert val["rms_error_percent_of_range"][c] < 1.0
        # The moments gain 5x from calibration; f_Bz is not made worse (on the plate the two are equal to
        # ~1e-11 relative, so the comparison allows rounding: 1e-9).
        assert val["uncorrected_rms_error"][c] >= val["rms_error"][c] * (5 if c != "f_Bz" else 1 - 1e-9)
    # The error in the moments falls from the rigid reference (no lean) to the design compliance (the cells'
    # datasheet, the plant's spring too; the plate's FE model, 4.3 % stiffer than the plant's beams): nothing in
    # the plant leans less. A reference between the two, 20 % short of the design, errs more than the design
    # (measured on this grid: 0.19 / 0.18 against 0.15 / 0.14 N·m on the cells, 0.33 / 0.38 against 0.24 / 0.31 on
    # the plate with the beams' compliance).
    tilt = report["tilt_aware"]
    for c in ("M_Bx", "M_By"):
        assert tilt["design_compliance_x0.8_rms_error"][c] > tilt["design_compliance_rms_error"][c]
    fb = report["friction_bias_Nm"]
    assert fb["from_below_mean"] > 0 > fb["from_above_mean"]  # friction holds back each approach
    assert abs(fb["mean_of_both_approaches"]) < 0.25 * abs(fb["from_below_mean"])
    if sensor == "load_cells":
        k = np.array(report["fit"]["parameters"][0:6:2])
        np.testing.assert_allclose(k, report["true_sensor"]["k_w"], rtol=3e-3)
    else:
        assert "not identifiable" in report["paper_grid_only"]
    for name in ("metrics.json", "calibration_errors.png", "calibration_motion.png", "calibration_log.csv"):
        assert (folder / name).stat().st_size > 0
    # The round trip: the run's measurements, written as a user's log, identify the same sensor from the log alone
    # (the log's averages and the run's are the same means, in another order of summation: 1e-9 is rounding).
    out = tmp_path / "from_log"
    assert (
        main(["calibrate", "--sensor", sensor, "--from-log", str(folder / "calibration_log.csv"), "--out", str(out)])
        == 0
    )
    from_log = json.loads((out / "metrics.json").read_text())["calibration"]  # the study's result in the run's
    assert from_log["fit"]["names"] == report["fit"]["names"]
    np.testing.assert_allclose(from_log["fit"]["parameters"], report["fit"]["parameters"], rtol=1e-9, atol=1e-12)
    assert from_log["M_x_off_Nm"] == pytest.approx(report["M_x_off_Nm"], rel=1e-9)
    held_out = report["poses"]["validation"] - sum(e["group"] == "validation" for e in report["excluded_poses"])
    assert from_log["poses"] == {
        "calibration": sum(report["poses"][g] for g in report["calibration_sets"]),
        "validation": held_out,
    }
