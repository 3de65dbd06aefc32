"""A known EE wrench during motion, estimated from base sensors (issue 5 acceptance, short runs)."""

import numpy as np
import pytest

from diagrams.estimation_scenario import EstimationScenario, RunEstimation


def _run(mount="six_axis", motion="slow", compensation="dynamic", friction=True, duration=2.0):
    s = EstimationScenario(motion=motion, compensation=compensation, duration=duration)
    s.station.mount = mount
    s.station.friction_enabled = friction
    return RunEstimation(s)


def test_static_arm_ideal_sensor_exact_model_is_exact():
    m = _run(mount="ideal", motion="static")
    assert np.max(np.abs(m["ee_force_error_mean_N"])) < 1e-2 and np.max(m["ee_force_error_std_N"]) < 1e-2
    assert np.max(np.abs(m["joint_torque_error_mean_Nm"])) < 1e-3


def test_slow_motion_on_load_cells_at_10_hz():
    m = _run(mount="load_cells", motion="slow")
    assert m["max_joint_speed_deg_s"] <= 10.0
    assert np.max(m["ee_force_error_std_N"]) < 2.0


@pytest.mark.slow
def test_fast_motion_static_models_fail_and_the_dynamic_one_does_not():
    dyn = _run(motion="fast", compensation="dynamic")
    quasi = _run(motion="fast", compensation="quasi_static")
    assert np.max(quasi["ee_force_error_std_N"]) > 3 * np.max(dyn["ee_force_error_std_N"])


def test_friction_changes_motor_torques_not_the_estimated_joint_torques():
    on, off = _run(friction=True), _run(friction=False)
    for m in (on, off):
        assert np.max(m["joint_torque_error_std_Nm"]) < 1.0 and np.max(np.abs(m["joint_torque_error_mean_Nm"])) < 0.5
    friction_gap = np.max(on["motor_torque_minus_transmitted_rms_Nm"])
    assert friction_gap > 3 * np.max(off["motor_torque_minus_transmitted_rms_Nm"])
