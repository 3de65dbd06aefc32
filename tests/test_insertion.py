"""Tool-change insertion, subtask 6: DLS IK and the closed loop against contact."""

import numpy as np
import pytest
from pydrake.math import RotationMatrix

from basesense.diagrams.analysis.stability import BisectEnvelope
from basesense.diagrams.scenarios.insertion import R_WTCP, InsertionScenario, RunInsertion
from basesense.diagrams.scenarios.static import RunStatic, StaticScenario
from basesense.diagrams.studies.insertion_envelope import EnvelopeCases
from basesense.plants.station import StationConfig
from basesense.plants.validation import ConfigError
from basesense.systems.arm_model import ArmModel
from basesense.systems.differential_ik import DampedLeastSquaresIK, RotationError, RotationFromVector, SolvePose
from basesense.systems.strain_gauge_plate import PlateModelCalibration, StrainGaugePlateConfig


def test_solve_pose_and_dls_steps_reach_the_pose():
    model = ArmModel("tx90l")
    q = SolvePose(model, [0.7, 0.1, 0.3], R_WTCP, [0.0, 0.6, 1.6, 0.0, 0.9, 0.0])
    model.set_q(q)
    X = model.plant.CalcRelativeTransform(model.context, model.plant.world_frame(), model.tcp)
    np.testing.assert_allclose(X.translation(), [0.7, 0.1, 0.3], atol=1e-9)
    assert np.linalg.norm(RotationError(R_WTCP.matrix(), X.rotation().matrix())) < 1e-9
    # The sampled DLS loop pulls a 5 mm / 0.01 rad offset in at rate k (error ~ exp(-k t)).
    h, k = 4e-4, 100.0
    ik = DampedLeastSquaresIK(model, R_WTCP, q, h, damping=1e-3, gain=k)
    ctx = ik.CreateDefaultContext()
    ik.GetInputPort("position_desired").FixValue(ctx, [0.705, 0.1, 0.3])
    ik.GetInputPort("rotation_offset").FixValue(ctx, [0.0, 0.01, 0.0])
    for _ in range(int(0.1 / h)):
        ctx.SetDiscreteState(ik.EvalUniquePeriodicDiscreteUpdate(ctx))
    model.set_q(ik.GetOutputPort("joint_desired_state").Eval(ctx)[:6])
    X = model.plant.CalcRelativeTransform(model.context, model.plant.world_frame(), model.tcp)
    bound = 0.005 * np.exp(-k * 0.1) * 2  # first-order decay, twice for the discretization and λ
    assert np.linalg.norm(X.translation() - [0.705, 0.1, 0.3]) < bound
    R_d = RotationFromVector([0.0, 0.01, 0.0]) @ R_WTCP.matrix()
    assert np.linalg.norm(RotationError(R_d, X.rotation().matrix())) < 0.01 * np.exp(-k * 0.1) * 2
    np.testing.assert_allclose(
        RotationFromVector([0, 0, np.pi / 2]), RotationMatrix.MakeZRotation(np.pi / 2).matrix(), atol=1e-12
    )


def _short(**kw):
    return InsertionScenario(gap=5e-4, speed=0.02, hold=0.05, **kw)


@pytest.mark.slow
def test_misalignment_loads_position_control_and_admittance_relieves_it():
    # 0.5 mm off, five times the clearance: the opening must push the tool over (the load cells in the loop
    # are tested by tests/test_tool_change.py's cycle).
    stiff = RunInsertion(_short(sensor="none", dx=5e-4)).metrics
    soft = RunInsertion(_short(sensor="ee_ft", dx=5e-4)).metrics
    assert stiff["seated"] and soft["seated"]
    # Seated, the position-controlled robot stays pushed 0.4 mm beyond the clearance: at the servo's 0.16 N/µm
    # lateral stiffness at the TCP (tests/test_servo.py) ~64 N, less what the joints' friction and the tool's
    # tilt take up (measured 52 N); admittance moves the commanded TCP over and leaves a fraction of it.
    assert stiff["final_lateral_force_N"] > 0.5 * 0.16e6 * (5e-4 - 1e-4)
    assert soft["final_lateral_force_N"] < 0.5 * stiff["final_lateral_force_N"]
    assert soft["final_offset_m"][0] < -2e-4  # the commanded TCP moved over towards the bore


def test_plate_model_calibration_reads_the_plants_true_plate_wrench():
    # Independent of the calibration's algebra: the plant exports the gauge strains and the plate wrench
    # separately; the bridges (noise-free) and S_m must turn the first into the second.

    cfg = StationConfig(arm="tx90l", mount="spoke_plate", q0=[0.3, 0.6, 1.6, 0.2, 0.9, 0.0])
    m = RunStatic(StaticScenario(station=cfg, settle_time=3.0), with_modes=False).metrics  # settled under joint PD
    eps, w = np.array(m["true_gauge_strains"]), np.array(m["true_sensor_wrench"])  # w: [τ; f] at Bo in B
    gauges = StrainGaugePlateConfig(seed=3)
    cal = PlateModelCalibration(cfg.mount, gauges)
    u = gauges.bridge_voltages(eps)[0]
    h_red = cal["S_m"] @ u - cal["h_off"]
    assert h_red[0] == pytest.approx(w[5], rel=1e-6)
    # The moments carry the plate's one cross-talk the four bridges cannot separate: the lateral force (the
    # weight seen in the tilted plate frame) acts at Bo, half the thickness above the elastic centre.
    cross = 0.5 * cfg.mount.thickness * np.hypot(w[3], w[4])
    assert cross > 0 and np.all(np.abs(h_red[1:] - w[:2]) <= 1.05 * cross + 1e-6 * np.abs(w[:2]))
    assert abs(w[0]) > 10 and abs(w[1]) > 10  # a bent, turned pose: both moments are there


@pytest.mark.slow
def test_logging_every_second_tick_scores_the_same_insertion():
    # The loop is the same (only the loggers sample less often): the same seated tool and saturation, and
    # the same quasi-static lateral force at the end, to what the 2 ms low-pass leaves of the contact's
    # sub-millisecond ringing (1 %). The peaks are not compared: sampled at 0.8 ms, a contact spike is held
    # twice as long through the filter (seen: 40.7 against 33.4 N), the aliasing a coarser log accepts.
    every = RunInsertion(_short(sensor="load_cells", dx=5e-4)).metrics
    second = RunInsertion(_short(sensor="load_cells", dx=5e-4, log_period=8e-4)).metrics
    assert every["seated"] and second["seated"] and every["saturated"] == second["saturated"]
    assert every["tool_bottom_above_seat_m"] == second["tool_bottom_above_seat_m"]  # the same run
    assert second["final_lateral_force_N"] == pytest.approx(every["final_lateral_force_N"], rel=0.01)


def test_bad_input():
    with pytest.raises(ConfigError, match="sensor: 'spoke_plate' needs station.mount spoke_plate"):
        InsertionScenario(sensor="spoke_plate").validate()
    with pytest.raises(ConfigError, match="log_period: 0.0005 s is not a whole multiple"):
        InsertionScenario(log_period=5e-4).validate()
    with pytest.raises(ConfigError, match="contact_model"):
        s = InsertionScenario()
        s.station.contact_model = "hydroelastic"
        s.validate()


def test_envelope_bisection_and_cases():

    calls = []

    def succeeds(a):
        calls.append(a)
        return a < 0.37e-3

    inside, outside, n = BisectEnvelope(succeeds, 0.1e-3, 2e-3, rel_tol=0.05)
    assert inside < 0.37e-3 <= outside and outside - inside <= 0.05 * outside and n == len(calls)
    with pytest.raises(ConfigError, match="inner end"):
        BisectEnvelope(succeeds, 1e-3, 2e-3)
    cases = EnvelopeCases("lateral", 1e-3, 6, seed=2)
    assert cases == EnvelopeCases("lateral", 1e-3, 6, seed=2)  # seeded
    np.testing.assert_allclose([np.hypot(c["dx"], c["dy"]) for c in cases], 1e-3)
    assert {abs(c["dtheta"]) for c in EnvelopeCases("tilt", 0.01, 5, seed=1)} == {0.01}


def test_failure_modes_tell_a_stall_from_the_force_limit():
    from basesense.diagrams.studies.insertion_envelope import EnvelopeMarkdown, FailureModes

    rows = [
        {"status": "ok", "seated": 0.0, "success": 0.0, "saturated": 0.0},  # stopped short: a stall
        {"status": "ok", "seated": 1.0, "success": 0.0, "saturated": 0.0},  # seated over 100 N
        {"status": "ok", "seated": 1.0, "success": 0.0, "saturated": 1.0},  # a drive clamped
        {"status": "ok", "seated": 1.0, "success": 1.0, "saturated": 0.0},
        {"status": "unstable", "message": "diverged"},
    ]
    assert FailureModes(rows) == {"unseated": 1, "over_limit": 1, "saturated": 1, "errors": 1}
    result = {
        "none/lateral": {
            "envelope": 7e-4,
            "first_failure": 8e-4,
            "cycles": 8,
            "tried": {"0.0008": {"cycles": 4, "succeeded": 0, **FailureModes(rows)}},
        }
    }
    table = EnvelopeMarkdown(result)
    assert "| none | lateral | ±0.70 mm | 0.80 mm | 1 / 1 / 1 | 8 | ±0.25 mm |" in table


def test_a_sampled_success_the_bisections_directions_do_not_share_ends_the_bracket(tmp_path, monkeypatch):
    """A cycle succeeds below 1 mm, and above it only within 30° of +x (a direction-dependent envelope). The
    Monte Carlo's largest success below its first failure may lie in that lucky sector, where the bisection's
    own directions at the same magnitude fail: that magnitude is then the bracket's failing end, not an error
    ("the inner end already fails"), and the envelope comes out below 1 mm."""
    from types import SimpleNamespace

    import basesense.diagrams.studies.insertion_envelope as E

    def fake_sweep(spec, out, **kwargs):
        rows = []
        for c in spec.cases:
            a, phi = np.hypot(c["dx"], c["dy"]), np.arctan2(c["dy"], c["dx"])
            ok = a < 1e-3 or (a < 1.5e-3 and abs(phi) < np.radians(30))
            rows.append({"status": "ok", "success": float(ok), "seated": 1.0, "saturated": 0.0, "max_force_N": 50.0})
        return SimpleNamespace(rows=rows)

    monkeypatch.setattr(E, "RunSweep", fake_sweep)
    # Seed 4, 60 cycles: the sampled cycles' largest success below their first failure is a +x one above 1 mm,
    # where the bisection's four directions at that magnitude are not all lucky.
    cases, mags = E.SampledCases("lateral", 2e-3, 60, 4)
    ok = [fake_sweep(SimpleNamespace(cases=[c]), None).rows[0]["success"] == 1.0 for c in cases]
    assert E.EnvelopeFromSamples(mags, ok)[0] > 1e-3
    config = E.EnvelopeStudyConfig(
        lateral=[2e-4, 2e-3], samples=4, seed=4, cycle="insertion", cycles=60, rel_tol=0.05, chain="ideal"
    )
    r = E.InsertionEnvelope(config, "none", "lateral", tmp_path)
    # The bisection's answer lies below the sampled lucky success; its directions at 1-1.05 mm are seeded per
    # magnitude, so only "below the lucky sample, within its own 5 % bracket" is what the fake makes certain.
    assert r["envelope"] < E.EnvelopeFromSamples(mags, ok)[0] and r["first_failure"] - r["envelope"] <= 0.05 * 2e-3
