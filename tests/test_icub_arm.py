"""The iCub right arm: its model against robotology's file, its built-in F/T sensor against the plant's truth,
the joint torque sensors' blind force, and the iCub paper's experiments with every error source off."""

import numpy as np
import pytest
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.analysis import Simulator

from basesense.diagrams.cli import main
from basesense.diagrams.studies.icub_arm import (
    SENSED,
    AttributeSources,
    ICubStudyConfig,
    RunICubStudy,
    _Instruments,
)
from basesense.plants.arm_specs import arm_spec
from basesense.plants.station import MakeStation, StationConfig
from basesense.plants.validation import ConfigError
from basesense.systems.arm_model import ArmModel
from basesense.systems.base_sensor_joint_torques import JointTorquesFromBaseWrench
from basesense.systems.chain_sensor_estimator import FromChainSensor
from basesense.systems.joint_torque_sensors import JointTorqueSensorCalibration
from basesense.systems.observability import MeasurementMap
from basesense.systems.strain_gauge_bridges import BridgeLayout, HalfBridge

Q = np.array([-0.5, 0.6, 0.3, 1.2, 0.2, -0.3])


def test_the_icub_model_is_robotologys_icubgenova04():
    """Computed with Drake on robotology/icub-models ``iCub/robots/iCubGenova04/model.urdf`` (meshes stripped,
    welded at root_link, torso and wrist yaw at zero, the six right-arm joints at Q): the palm frame
    r_hand_dh_frame, the F/T sensor frame r_upper_arm and the gravity torques. Our URDF, written from our own
    tables, must reproduce them to the 10 digits they were printed with."""
    model = ArmModel("icub")  # our URDF, welded at its base, no errors
    plant, ctx = model.plant, model.context
    plant.SetPositions(ctx, Q)
    np.testing.assert_allclose(
        plant.GetFrameByName("tcp").CalcPoseInWorld(ctx).translation(),
        [-0.3135127272, 0.1630400072, 0.0826662087],
        atol=1e-9,
    )
    np.testing.assert_allclose(
        plant.GetFrameByName("upper_arm").CalcPoseInWorld(ctx).translation(),
        [-0.0655149612, 0.1408403181, 0.1239032121],
        atol=1e-9,
    )
    np.testing.assert_allclose(
        -plant.CalcGravityGeneralizedForces(ctx),
        [-2.3695097311, 1.6648021715, -0.6056331389, 0.916159813, 0.0237810158, -0.11069009],
        atol=1e-8,
    )
    arm = plant.CalcTotalMass(ctx) - plant.GetBodyByName("base_link").default_mass()
    assert arm == pytest.approx(2.6444115, abs=1e-9)  # the eight right-arm bodies of the file


def _locked_icub(q=Q):
    st = MakeStation(StationConfig(arm="icub", mount="ideal", friction_enabled=False, q0=[float(v) for v in q]))
    sim = Simulator(st.diagram)
    ctx = sim.get_mutable_context()
    st.diagram.GetInputPort("motor_torque_command").FixValue(ctx, np.zeros(6))
    st.SetInitialState(ctx)
    plant_ctx = st.plant.GetMyMutableContextFromRoot(ctx)
    for joint in st.arm_joints:
        joint.Lock(plant_ctx)

    def apply(F_E_W):
        force = ExternallyAppliedSpatialForce()
        force.body_index = st.tcp_frame.body().index()
        force.p_BoBq_B = st.tcp_frame.GetFixedPoseInBodyFrame().translation()
        force.F_Bq_W = SpatialForce(np.asarray(F_E_W[:3], float), np.asarray(F_E_W[3:], float))
        st.diagram.GetInputPort("applied_spatial_force").FixValue(sim.get_mutable_context(), [force])
        sim.AdvanceTo(sim.get_context().get_time() + 0.01)
        d_ctx = st.diagram.GetMyContextFromRoot(sim.get_context())
        return {
            n: st.diagram.GetOutputPort(n).Eval(d_ctx).copy()
            for n in ("true_chain_sensor_wrench", "true_joint_torque", "true_base_wrench")
        }

    return apply


def test_the_upper_arm_sensor_gives_every_joint_torque_and_the_hand_wrench():
    """The built-in sensor splits the chain between the shoulder (proximal: joints 1-3 carry links 1-3 and the
    sensor) and the elbow (distal: it carries less than the sensor by the upper arm). With an exact model, every
    transmitted torque and the external wrench come back from the plant's sensor reading to 1e-6 (the locked
    joints' constraint solve; the torques are ~1 N·m, the wrench ~10 N). The base wrench route, whose proximal
    set now includes the upper arm welded to link 3, gives the same torques."""
    F_E = np.array([0.3, -0.2, 0.1, 4.0, -3.0, 5.0])
    truth = _locked_icub()(F_E)
    model = ArmModel("icub")
    tau, F_est = FromChainSensor(model, "upper_arm", Q, truth["true_chain_sensor_wrench"])
    np.testing.assert_allclose(F_est, F_E, atol=1e-6)
    np.testing.assert_allclose(tau, truth["true_joint_torque"], atol=1e-6)
    np.testing.assert_allclose(
        JointTorquesFromBaseWrench(model, Q, truth["true_base_wrench"]), truth["true_joint_torque"], atol=1e-6
    )


def test_the_four_joint_sensors_barely_see_a_force_the_ft_sensor_reads():
    """iCub paper §I: a pure force whose line of action meets the four sensed axes loads none of them. At the
    elbow's 15 deg stop, the force direction the four joint sensors see worst moves their torques by σ_min·|f|
    (the map's smallest singular value, 6.5 mm of lever), against 0.09 m at 90 deg; the plant agrees with the
    map (τ = -Jᵀ F, with a sign) to 1e-6, and the F/T sensor reads the whole force."""
    q = Q.copy()
    q[3] = arm_spec("icub").joints[3].lower  # 15 deg
    model = ArmModel("icub")
    A = MeasurementMap("joint_torques", model, q, joints=list(SENSED))[:, 3:]
    _, s, vt = np.linalg.svd(A)
    f = 10.0 * vt[-1]
    apply = _locked_icub(q)
    before, after = apply(np.zeros(6)), apply(np.r_[0.0, 0.0, 0.0, f])
    d_tau = after["true_joint_torque"][:4] - before["true_joint_torque"][:4]
    np.testing.assert_allclose(d_tau, -A @ f, atol=1e-6)  # the joints hold against it: τ = -Jᵀ F
    assert np.linalg.norm(d_tau) == pytest.approx(10.0 * s[-1], abs=1e-6) and s[-1] < 0.01
    q90 = q.copy()
    q90[3] = np.pi / 2
    assert (
        np.linalg.svd(MeasurementMap("joint_torques", model, q90, joints=list(SENSED))[:, 3:], compute_uv=False)[-1]
        > 0.08
    )
    _, F_est = FromChainSensor(model, "upper_arm", q, after["true_chain_sensor_wrench"])
    np.testing.assert_allclose(F_est[3:], f, atol=1e-6)


def test_the_pitch_reads_motor_0s_shaft_less_the_roll_so_it_scatters_root_two_more():
    """Eqs. 4, 5, 7, 8 through the study's own instruments, joint-sensor noise alone, the raw gains and offsets
    undone exactly: every part reads its torque with σ = joint_sensor_noise (the elbow's one bridge, the roll's
    two), and the pitch, the shaft's τ_pitch + τ_roll less the calibrated roll, with √2 σ: the paper's
    σ_pitch / σ_roll (0.186 / 0.131 N·m = 1.42). No bias under a large roll torque: the subtraction takes the roll
    out of the shaft's reading. 3 %: the sampling error of a standard deviation over 20 000 samples is 0.5 %."""
    inst = _Instruments(ICubStudyConfig(sources=["joint_sensor_noise"]))
    n = 20000
    tau = np.zeros((6, n))
    tau[0], tau[1], tau[3] = 1.0, 3.0, -0.5  # pitch, roll, elbow [N·m]: the roll large, to expose a missed coupling
    exact = JointTorqueSensorCalibration(gains=inst.raw_gain, offsets=inst.raw_offset, rms_residual=None)
    err = inst.joint_sensors(exact, tau, np.zeros((6, n)), np.zeros((6, n)))[[0, 1, 3]] - tau[[0, 1, 3]]
    sigma = inst.config.joint_sensor_noise
    np.testing.assert_allclose(err.std(axis=1), [np.sqrt(2) * sigma, sigma, sigma], rtol=0.03)
    np.testing.assert_allclose(err.mean(axis=1), 0.0, atol=5 * np.sqrt(2) * sigma / np.sqrt(n))


def test_a_bridge_layout_refuses_shares_that_do_not_add_up_and_parts_that_hide_a_joint():
    with pytest.raises(ValueError, match="shares of part shaft sum to 0.5"):
        BridgeLayout(joints=("a",), parts=((1.0,),), part_names=("shaft",), channels=(HalfBridge(0, 0.5, "s1"),))
    with pytest.raises(ValueError, match="singular parts"):
        BridgeLayout(
            joints=("a", "b"),
            parts=((1.0, 1.0), (1.0, 1.0)),
            part_names=("p", "q"),
            channels=(HalfBridge(0, 1.0, "s1"), HalfBridge(1, 1.0, "s2")),
        )


def test_the_icub_station_refuses_a_second_chain_sensor():
    with pytest.raises(ConfigError, match="chain_sensor_link: the icub arm has its F/T sensor built in"):
        StationConfig(arm="icub", mount="ideal", q0=list(Q), chain_sensor_link=3).validate()


@pytest.fixture(scope="module")
def exact_study():
    return RunICubStudy(ICubStudyConfig(sources=[], push_duration=3.0, motion_duration=3.0, calibration_poses=3))


def test_with_every_error_source_off_the_ft_route_is_exact_and_only_the_differentiated_model_lags(exact_study):
    """With no noise, no model error, no delay and exact encoders:

    - Fig. 8: τ_ft equals the calibrated joint sensors to 2 mN·m (the arm moves a little under the push and
      τ_ft takes it as static), except the shoulder yaw, whose reading by eq. (6) leaves out link 3 between its
      axis and the sensor: a constant 13 mN·m here (the mean), no scatter.
    - Fig. 7c: calibrating the joint sensors against the F/T estimates recovers their raw gains to 1e-3 (the
      residual motion of the settling window), so the two calibrations agree to 1 mN·m.
    - Fig. 9: τ_ft needs no dynamics for an elbow-only motion (the sub-chains between the sensor and joints 1-4
      stand still), while τ_m + τ_e uses q̇, q̈ from the encoder differentiator, whose lag costs more the faster
      the elbow swings: the iCub paper's observation, here with no noise at all."""
    f8 = exact_study["fig8_joint_torques"]
    assert max(f8["ft_std_Nm"]) < 2e-3
    assert max(abs(m) for i, m in enumerate(f8["ft_mean_Nm"]) if i != 2) < 1e-3
    assert 0.005 < f8["ft_mean_Nm"][2] < 0.03
    f7 = exact_study["fig7c_calibration"]
    assert max(abs(g) for g in f7["method_B_gain_error"]) < 1e-3 and max(f7["max_difference_Nm"]) < 1e-3
    slow, fast = (exact_study["fig9_elbow_motion"][k] for k in ("90", "180"))
    for joint in (0, 3):  # shoulder pitch and elbow carry the swing
        assert fast["model_rms_Nm"][joint] > 1.5 * slow["model_rms_Nm"][joint]
        assert fast["ft_static_rms_Nm"][joint] < 0.25 * fast["model_rms_Nm"][joint]
    assert exact_study["observability"]["joint_sensors_rank"] == 4 and exact_study["observability"]["ft_rank"] == 6


def test_fig8s_scatter_with_the_sensors_noise_on_is_the_noise_carried_through_the_two_routes():
    """Fig. 8 with the F/T sensor's and the joint sensors' noise on (the other sources off), against the closed
    form: τ_j − τ_ft scatters by √(σ_j² + Σ_k (∂τ_ft,j/∂F_S,k σ_k)²), σ_j the joint reading's noise (the pitch √2
    x the parts' by eq. 8) and ∂τ_ft/∂F_S the estimator's map of the F/T reading at the pose (linear in F_S,
    by differences); the yaw, read from the same F/T reading (eq. 6), carries neither. 15 %: 500 observer samples
    give a standard deviation to 3 % (1σ), and the arm's residual motion under the push adds 2 mN·m (the exact
    study) in quadrature."""
    config = ICubStudyConfig(
        sources=["ft_noise", "joint_sensor_noise"], push_duration=6.0, motion_duration=2.0, calibration_poses=3
    )
    f8 = RunICubStudy(config)["fig8_joint_torques"]
    model, q = ArmModel("icub"), np.asarray(config.pose, float)
    sigma_ft = np.r_[[config.ft_torque_noise] * 3, [config.ft_force_noise] * 3]
    tau_0 = FromChainSensor(model, "upper_arm", q, np.zeros(6))[0][:4]  # affine in F_S: the columns of its map
    A = np.column_stack([FromChainSensor(model, "upper_arm", q, e)[0][:4] - tau_0 for e in np.eye(6)])
    joint = config.joint_sensor_noise * np.array([np.sqrt(2), 1.0, 0.0, 1.0])
    expected = np.sqrt(joint**2 + (A**2) @ sigma_ft**2)
    expected[2] = 0.0  # the yaw: the same reading on both sides
    np.testing.assert_allclose(np.asarray(f8["ft_std_Nm"])[[0, 1, 3]], expected[[0, 1, 3]], rtol=0.15)
    assert f8["ft_std_Nm"][2] < 0.2 * expected[3]  # the residual motion alone
    assert f8["samples"] >= 490


def test_the_attribution_runs_on_the_sweep_engine_each_run_as_the_study_alone(exact_study, tmp_path):
    """``AttributeSources`` runs its study once per source and once with none, as one sweep (a worker process per
    run, each with the config's seed): its run with none is the study run directly with every source off, to the
    last digit, and the F/T sensor's noise alone shows where it should, in Fig. 8's τ_j − τ_ft scatter."""
    config = ICubStudyConfig(sources=["ft_noise"], push_duration=3.0, motion_duration=3.0, calibration_poses=3)
    runs = AttributeSources(config, tmp_path / "attribution")
    assert list(runs) == ["ft_noise", "none"] and (tmp_path / "attribution" / "results.csv").exists()
    f8, f9, f10 = (exact_study[k] for k in ("fig8_joint_torques", "fig9_elbow_motion", "fig10_ee_wrench"))
    assert runs["none"]["fig8_ft_std_Nm"] == f8["ft_std_Nm"] and runs["none"]["fig8_model_std_Nm"] == f8["model_std_Nm"]
    assert runs["none"]["fig9_fastest_model_rms_Nm"] == f9["180"]["model_rms_Nm"]
    assert runs["none"]["fig10_max_force_N"] == f10["max_force_N"]
    assert runs["none"]["fig7c_max_difference_Nm"] == exact_study["fig7c_calibration"]["max_difference_Nm"]
    # Exact without it (< 2 mN·m, above); the noise of the F/T sensor adds scatter on the joints that carry the push.
    assert max(runs["ft_noise"]["fig8_ft_std_Nm"]) > 5 * max(f8["ft_std_Nm"])


def test_the_icub_command_refuses_bad_input_before_running(tmp_path, capsys):
    with pytest.raises(SystemExit, match="2"):  # argparse's choices
        main(["icub", "--without", "nope", "--out", str(tmp_path / "x")])
    assert "argument --without: invalid choice: 'nope'" in capsys.readouterr().err
    for argv, message in (
        (["--set", "elbow_amplitude=1.0"], "elbow_center, elbow_amplitude: the swing"),
        (["--set", "push_band_hz=[1.0, 0.5]"], "push_band_hz: [1, 0.5] must rise"),
        # Fig. 9 is read after the swing's 1 s ramp and the differentiator's settling: 1.2 s left nothing to score
        # (a numpy traceback at the end of the run before).
        (["--set", "motion_duration=1.2"], "motion_duration: 1.2 s leaves no sample to score"),
        (["--executor", "local", "--scheduler", "tcp://127.0.0.1:1"], "--scheduler: a scheduler address needs"),
    ):
        assert main(["icub", *argv, "--out", str(tmp_path / "x")]) == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "x" / "metrics.json").exists()
