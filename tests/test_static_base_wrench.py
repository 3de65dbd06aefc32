"""Static base wrench equals weight and gravity moment from an independent computation."""

import numpy as np
import pytest

from basesense.diagrams.scenarios.static import ExpectedBaseWrench, RunStatic, SensorPoseInWorld, StaticScenario
from basesense.plants.mount_load_cells import LoadCellMountConfig
from basesense.plants.station import MakeStation, StationConfig

POSES = {
    "puma560": [[0.3, 0.5, -0.4, 0.2, 0.6, 0.1], [-0.8, 1.2, -1.0, 0.0, -0.5, 0.3]],
    "tx90l": [[0.3, 0.52, 0.3, 0.2, 0.6, 0.1], [-1.2, 1.2, -0.6, 0.5, -0.9, 0.0]],
}
MOUNTS = ["six_axis", "load_cells", "spoke_plate", "ideal"]


def _settle(arm, mount, q, t=6.0):
    s = StaticScenario(station=StationConfig(arm=arm, mount=mount, q0=q))
    s.settle_time = t
    return RunStatic(s, with_modes=False).metrics


@pytest.mark.parametrize("mount", MOUNTS)
@pytest.mark.parametrize("arm", ["puma560", "tx90l"])
@pytest.mark.parametrize("pose", [0, 1])
def test_base_wrench_matches_independent_computation(arm, mount, pose):
    m = _settle(arm, mount, POSES[arm][pose])
    assert not m["saturated_any"]
    assert m["max_joint_speed_at_readout_rad_s"] < 1e-6
    measured = np.array(m["base_wrench_measured"])
    expected = np.array(m["base_wrench_expected"])
    assert np.max(np.abs(measured - expected)) <= 1e-6 * np.max(np.abs(expected))
    # At rest f_z = -m g (the arm pushes down on the sensor); gravity is along -z of W.
    assert measured[5] < 0


@pytest.mark.parametrize("mount", ["six_axis", "load_cells", "spoke_plate"])
def test_mount_readout_agrees(mount):
    m = _settle("tx90l", mount, POSES["tx90l"][0])
    station = MakeStation(StationConfig(arm="tx90l", mount=mount))
    cfg = station.config.mount_config()
    base = np.array(m["base_wrench_measured"])
    sensor = np.array(m["true_sensor_wrench"])
    # The elements carry the arm plus the top body's weight (COM 1 cm below Bo on the axis).
    X_WB = SensorPoseInWorld(station, m["mount_deflection"])
    f_top_B = X_WB[:3, :3].T @ np.array([0.0, 0.0, -cfg.top_mass * 9.81])
    top = np.concatenate([np.cross([0.0, 0.0, -0.01], f_top_B), f_top_B])
    np.testing.assert_allclose(sensor, base + top, atol=1e-6 * np.max(np.abs(base)))
    if mount == "load_cells":
        cells = np.array(m["true_cell_forces"]).reshape(3, 3)
        reduced = LoadCellMountConfig().theta1() @ cells[:, 0]
        # Eq. (2) ignores lateral forces at cell depth (|f_xy| ~ 1e-3 of f_z here).
        np.testing.assert_allclose(reduced, sensor[[5, 0, 1]], rtol=0, atol=2e-4 * abs(sensor[5]))
        # Cells are bolted: under the arm's tilt moment one may pull (tension < 0), but
        # together they carry the weight of arm and plate.
        assert cells[:, 0].sum() == pytest.approx(-sensor[5], rel=1e-9)


def test_expected_wrench_is_not_trivially_equal():
    # The independent computation responds to the pose: a wrong q gives a different wrench.
    station = MakeStation(StationConfig(arm="tx90l", mount="ideal"))
    a = ExpectedBaseWrench(station, np.array(POSES["tx90l"][0]), np.eye(4))
    b = ExpectedBaseWrench(station, np.array(POSES["tx90l"][0]) + 0.01, np.eye(4))
    assert np.max(np.abs(a - b)) > 1e-3 * np.max(np.abs(a))
