"""A known EE wrench during motion, estimated from base sensors (short runs)."""

import json

import numpy as np
import pytest

from basesense.diagrams.cli import main
from basesense.diagrams.scenarios.estimation import EstimationScenario, RunEstimation
from basesense.systems.arm_model import ArmModel
from basesense.systems.base_sensor_joint_torques import AxisProjection
from basesense.systems.ee_wrench_solver import FullEEWrench


def _run(mount="six_axis", motion="slow", friction=True, duration=2.0, mass_error=0.0):
    s = EstimationScenario(motion=motion, duration=duration, model_mass_error=mass_error, model_com_error=mass_error)
    s.station.mount = mount
    s.station.friction_enabled = friction
    return RunEstimation(s).metrics


def test_static_arm_ideal_sensor_exact_model_is_exact():
    run = _run(mount="ideal", motion="static")
    m = run["models"]
    for name in ("dynamic", "quasi_static", "static_offset"):
        assert np.max(np.abs(m[name]["ee_force_error_mean_N"])) < 1e-2
        assert np.max(m[name]["ee_force_error_std_N"]) < 1e-2
    for name in ("dynamic", "quasi_static"):
        assert np.max(np.abs(m[name]["joint_torque_error_mean_Nm"])) < 1e-3
    # Eq. 23 holds at the rest pose; the load deflects the PD-held arm (q1 != q0), and the error is the
    # proximal links' gravity change that A(q) cannot see: A(q1)(F_g(q1) - F_g(q0)) - (τ_g(q1) - τ_g(q0)).
    q0, q1 = np.asarray(run["rest_q_rad"]), np.asarray(run["window_mean_q_rad"])
    exact = ArmModel("tx90l")
    (F0, tau0), (F1, tau1) = exact.inverse_dynamics(q0), exact.inverse_dynamics(q1)
    predicted = AxisProjection(exact, q1) @ (F1 - F0) - (tau1 - tau0)
    assert np.max(np.abs(predicted)) > 0.1  # N·m: the wrist deflects by several mrad under the load
    np.testing.assert_allclose(m["static_offset"]["joint_torque_error_mean_Nm"], predicted, atol=1e-2)


def test_perturbed_model_error_is_the_models_gravity_error_and_the_offset_reading_is_immune():
    s = EstimationScenario(motion="static", duration=2.0, model_mass_error=0.05, model_com_error=0.05, model_seed=3)
    s.station.mount = "ideal"
    run = RunEstimation(s).metrics
    m = run["models"]
    q1 = np.asarray(run["window_mean_q_rad"])  # the loaded pose
    exact, perturbed = ArmModel("tx90l"), ArmModel("tx90l", 0.05, 0.05, 3)
    exact.set_q(q1)
    # The perturbed model over- or under-explains the arm's gravity wrench by F_exact - F_perturbed.
    expected = FullEEWrench(exact.base_wrench(q1) - perturbed.base_wrench(q1), exact.p_BoEo())
    got = np.r_[m["quasi_static"]["ee_torque_error_mean_Nm"], m["quasi_static"]["ee_force_error_mean_N"]]
    assert np.linalg.norm(expected[3:]) > 1.0  # a visible error, N
    np.testing.assert_allclose(got, expected, atol=2e-2)
    assert np.max(np.abs(m["static_offset"]["ee_force_error_mean_N"])) < 1e-2


def test_slow_motion_on_load_cells_at_10_hz():
    m = _run(mount="load_cells", motion="slow")
    assert m["max_joint_speed_deg_s"] <= 10.0
    assert np.max(m["models"]["dynamic"]["ee_force_error_std_N"]) < 2.0
    assert set(m["models"]) == {"dynamic", "quasi_static", "static_offset", "linear"}
    # The 10 Hz low-pass takes out the mount's ringing (modes from 9 Hz, yaw first, then 26-83 Hz).
    unfiltered = np.max(m["models"]["dynamic"]["ee_force_error_std_unfiltered_N"])
    assert unfiltered > 1.3 * np.max(m["models"]["dynamic"]["ee_force_error_std_N"])


@pytest.mark.slow
def test_fast_motion_static_models_fail_and_the_dynamic_one_does_not():
    m = _run(motion="fast")["models"]
    dyn = np.max(m["dynamic"]["ee_force_error_std_N"])
    for name in ("quasi_static", "static_offset"):
        assert np.max(m[name]["ee_force_error_std_N"]) > 3 * dyn


def test_friction_changes_motor_torques_not_the_estimated_joint_torques():
    on, off = _run(friction=True), _run(friction=False)
    for m in (on["models"]["dynamic"], off["models"]["dynamic"]):
        assert np.max(m["joint_torque_error_std_Nm"]) < 1.0 and np.max(np.abs(m["joint_torque_error_mean_Nm"])) < 0.5
    friction_gap = np.max(on["motor_torque_minus_transmitted_rms_Nm"])
    assert friction_gap > 3 * np.max(off["motor_torque_minus_transmitted_rms_Nm"])


def test_cli_writes_every_model_and_refuses_linear_on_a_six_axis_sensor(tmp_path, capsys):

    args = ["estimate", "--mount", "ideal", "--motion", "static", "--duration", "1.2", "--out", str(tmp_path)]
    assert main(args) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert set(m["models"]) == {"dynamic", "quasi_static", "static_offset"} and m["bandwidth_hz"] == 10.0
    assert main(["estimate", "--compensation", "linear", "--out", str(tmp_path)]) == 2
    assert "compensation" in capsys.readouterr().err
