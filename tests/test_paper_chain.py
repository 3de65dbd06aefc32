"""The paper's chain in the insertion loop (diagrams/studies/paper_chain.py, InsertionScenario.chain)."""

import json

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from basesense.diagrams.analysis.configs import ApplyOverride
from basesense.diagrams.scenarios.insertion import (
    R_WTCP,
    ControllerModel,
    InsertionScenario,
    MakeInsertionDiagram,
    RunInsertion,
    TcpHeights,
)
from basesense.diagrams.studies.paper_chain import FitInsertionStaticModel
from basesense.plants.validation import ConfigError
from basesense.systems.base_wrench_reconstruction import BaseWrenchReconstruction
from basesense.systems.calibration import PredictStaticPathModel
from basesense.systems.differential_ik import SolvePose
from basesense.systems.strain_gauge_plate import PlateModelCalibration
from basesense.systems.wrench_sources import LoadCellCalibration, SpokePlateSource


def _scenario(sensor: str) -> tuple[InsertionScenario, dict]:
    """The insertion on ``sensor`` and the sensor's true calibration (the cells' gains and offsets, the plate's
    exact model inverse): the identified one stands in for it, which takes minutes to identify."""
    s = InsertionScenario(sensor=sensor)
    s.station.mount = sensor
    if sensor == "load_cells":
        return s, s.sensor.bridges.true_calibration()
    return s, PlateModelCalibration(s.station.mount, s.sensor.bridges)


def _reading_at(s: InsertionScenario, cal: dict, dp) -> tuple[np.ndarray, np.ndarray]:
    """(h_B,red read through the bridges and ``cal`` [N, N·m], model TCP [m]) at rest with the TCP at the start
    point plus ``dp`` [m]: the plant's own static equilibrium, computed apart from the fit."""
    diagram, hd = MakeInsertionDiagram(s)
    model = ControllerModel(s)
    q = SolvePose(model, np.r_[s.holder_position[:2], TcpHeights(s)[0]] + hd["taught"] + dp, R_WTCP, hd["q_start"])
    sim = Simulator(diagram)
    hd["station"].SetInitialState(sim.get_mutable_context(), q0=q, mount_at_rest=True)
    sim.Initialize()
    sd = diagram.GetSubsystemByName("station")
    sd_ctx = sd.GetMyContextFromRoot(sim.get_context())
    if s.sensor.KIND == "load_cells":
        rec = BaseWrenchReconstruction.ForLoadCells(cal["k_w"], cal["d_w"], s.station.mount.theta1())
        u = s.sensor.bridges.bridge_model()(sd.GetOutputPort("true_cell_forces").Eval(sd_ctx))[0]
    else:
        rec = BaseWrenchReconstruction.ForPlate(cal["S_m"], cal["h_off"])
        u = s.sensor.bridges.bridge_voltages(sd.GetOutputPort("true_gauge_strains").Eval(sd_ctx))[0]
    ctx = rec.CreateDefaultContext()
    rec.GetInputPort("voltages").FixValue(ctx, u)
    model.set_q(q)
    return rec.GetOutputPort("h_B_red").Eval(ctx), model.p_BoEo()


@pytest.mark.parametrize("sensor", ["load_cells", "spoke_plate"])
def test_the_eq20_path_model_predicts_the_sensor_at_a_pose_it_was_not_fitted_on(sensor):
    s, cal = _scenario(sensor)
    fit = FitInsertionStaticModel(s, cal)
    # 0.05 N, 0.05 N·m: the arm's wrench is linear in the TCP position to that over a ±2 mm, 20 mm tall region
    # (its second-order terms: m g · (2 mm)² / 1 m ~ 1e-3 N·m); the fit's own residual was 0.003.
    assert fit.residual_rms < 0.05
    h, r = _reading_at(s, cal, [2e-3, -2e-3, 7e-3])  # off the fitted cross, between its heights
    np.testing.assert_allclose(PredictStaticPathModel(fit, r)[0], h, atol=0.05)
    h_start, _ = _reading_at(s, cal, [0.0, 0.0, 0.0])
    assert np.linalg.norm((h - h_start)[1:]) > 0.5  # a pose where the arm's own moments have changed


def test_the_paper_chain_needs_its_identified_parts():
    s = InsertionScenario(sensor="load_cells", chain="paper")
    with pytest.raises(ConfigError, match="^sensor.calibration: chain 'paper' reconstructs with"):
        s.validate()
    s.sensor.calibration = LoadCellCalibration(k_w=[1.0e3] * 3, d_w=[0.0] * 3)
    with pytest.raises(ConfigError, match="^static_model: chain 'paper' compensates"):
        s.validate()
    s.sensor.calibration.k_w = [1.0e3, 0.0, 1.0e3]
    with pytest.raises(ConfigError, match=r"^sensor\.calibration\.k_w: "):  # a gain of 0 reads no force
        s.validate()
    with pytest.raises(ConfigError, match="chain"):
        InsertionScenario(sensor="load_cells", chain="exact").validate()
    plate = InsertionScenario(sensor="spoke_plate", chain="paper", static_model=[0.0] * 12)
    plate.station.mount = "spoke_plate"
    ApplyOverride(plate, "sensor.calibration=[1.0, 2.0]")
    with pytest.raises(ConfigError, match="^sensor.calibration: "):  # the plate's calibration is its 15 parameters
        plate.validate()
    with pytest.raises(ConfigError, match="^sensor.calibration: expected list"):  # nor the cells' format
        ApplyOverride(plate, "sensor.calibration={k_w: [1, 1, 1], d_w: [0, 0, 0]}")


@pytest.mark.slow
@pytest.mark.parametrize("sensor", ["load_cells", "spoke_plate"])
def test_admittance_through_the_paper_chain_yields_to_the_opening(sensor):
    """0.5 mm off, the base sensor through the eq. 20 model and the minimum-norm solver (with the true calibration
    standing in for the identified one, which takes minutes): the tool goes in and the preload is relieved."""
    s, cal = _scenario(sensor)
    # The plate relaxes slower through the minimum-norm solver (measured: 9.6 N left after a 0.05 s hold, 1.6 N
    # after 0.4 s; the cells 0.05 s): the hold is long enough for the relaxation, the bound is the physics's.
    s.dx, s.gap, s.speed, s.hold = 5e-4, 5e-4, 0.02, (0.05 if sensor == "load_cells" else 0.4)
    s.static_model = list(FitInsertionStaticModel(s, cal).parameters)
    s.chain = "paper"
    if sensor == "load_cells":
        s.sensor.calibration = LoadCellCalibration(k_w=list(cal["k_w"]), d_w=list(cal["d_w"]))
    else:
        S, off = cal["S_m"], cal["h_off"]
        s.sensor.calibration = [float(v) for r in range(3) for v in [*S[r], off[r]]]  # PLATE_NAMES order
    m = RunInsertion(s).metrics
    assert m["success"] and m["seated"]
    # Position control keeps ~52 N on the seated tool (tests/test_insertion.py); yielding leaves a few N.
    assert m["final_lateral_force_N"] < 5.0 and m["final_offset_m"][0] < -2e-4


def test_the_identified_calibration_is_read_back_from_its_cache(tmp_path):
    """A calibration run's metrics under the key of (sensor, seed, the identification's source) is reused, not run
    again (the gains and offsets are the fit's first six parameters, alternating)."""
    from basesense.diagrams.studies.calibration_run import CalibrationRunConfig
    from basesense.diagrams.studies.paper_chain import CalibrationKey, IdentifiedCalibration

    key = CalibrationKey(CalibrationRunConfig(sensor="load_cells", seed=7))
    folder = tmp_path / f"load_cells_seed7_{key}"
    folder.mkdir()
    fit = [1.5e5, -20.0, 1.6e5, 30.0, 1.7e5, 5.0, 0.1, 0.2]
    (folder / "metrics.json").write_text(
        json.dumps({"fit": {"parameters": fit}, "validation": {"rms_error": {"f_Bz": 0.05}}})
    )
    cal = IdentifiedCalibration("load_cells", 7, cache_dir=tmp_path)
    np.testing.assert_array_equal(cal["k_w"], [1.5e5, 1.6e5, 1.7e5])
    np.testing.assert_array_equal(cal["d_w"], [-20.0, 30.0, 5.0])
    assert CalibrationKey(CalibrationRunConfig(sensor="load_cells", seed=8)) != key  # another sensor, another run


def test_the_plates_identified_calibration_is_its_sensor_matrix_and_offsets(tmp_path):
    """The plate's 15 parameters (PLATE_NAMES: per row four S_m entries, then the row's offset) come back as the
    S_m and h_off the reconstruction inverts: h = S_m u - h_off (eq. 10)."""
    from basesense.diagrams.studies.calibration_run import CalibrationRunConfig
    from basesense.diagrams.studies.paper_chain import CalibrationKey, IdentifiedCalibration

    folder = tmp_path / f"spoke_plate_seed3_{CalibrationKey(CalibrationRunConfig(sensor='spoke_plate', seed=3))}"
    folder.mkdir()
    p = np.arange(1.0, 18.0)  # 15 sensor parameters, then M_x,off and M_y,off
    (folder / "metrics.json").write_text(
        json.dumps({"fit": {"parameters": p.tolist()}, "validation": {"rms_error": {"f_Bz": 0.1}}})
    )
    cal = IdentifiedCalibration("spoke_plate", 3, cache_dir=tmp_path)
    np.testing.assert_array_equal(cal["S_m"], [[1, 2, 3, 4], [6, 7, 8, 9], [11, 12, 13, 14]])
    np.testing.assert_array_equal(cal["h_off"], [5, 10, 15])
    u = np.array([0.1, -0.2, 0.3, 0.05])
    rec = BaseWrenchReconstruction.ForPlate(cal["S_m"], cal["h_off"])
    ctx = rec.CreateDefaultContext()
    rec.GetInputPort("voltages").FixValue(ctx, u)
    rec.GetInputPort("saturated").FixValue(ctx, np.zeros(4))
    np.testing.assert_allclose(rec.GetOutputPort("h_B_red").Eval(ctx), cal["S_m"] @ u - cal["h_off"])
    s = InsertionScenario(
        sensor=SpokePlateSource(calibration=cal["parameters"].tolist()), chain="paper", static_model=[0.0] * 12
    )
    s.station.mount = "spoke_plate"
    s.validate()
    np.testing.assert_array_equal(s.calibration()["S_m"], cal["S_m"])


def test_a_calibration_asked_for_twice_at_once_runs_once(tmp_path, monkeypatch):
    """CachedCalibrationRun: two askers of one key at the same time (parallel tests, a notebook beside them) take
    turns on the lock file, so the run happens once and both read its result. Without the lock both would see no
    metrics.json and run it (the stand-in run takes 0.5 s, long enough for the second to arrive meanwhile)."""
    import threading
    import time

    from basesense.diagrams.studies import paper_chain
    from basesense.diagrams.studies.calibration_run import CalibrationRunConfig

    runs = []

    def slow_run(config, folder, progress=False):
        runs.append(config.sensor)
        time.sleep(0.5)
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "metrics.json").write_text(json.dumps({"fit": {"parameters": [1.0]}, "run": len(runs)}))

    monkeypatch.setattr(paper_chain, "RunCalibration", slow_run)
    config = CalibrationRunConfig(sensor="load_cells", seed=5, short=True)
    reports = []
    threads = [
        threading.Thread(target=lambda: reports.append(paper_chain.CachedCalibrationRun(config, tmp_path)[0]))
        for _ in range(2)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert runs == ["load_cells"] and [r["run"] for r in reports] == [1, 1]
