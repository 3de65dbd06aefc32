"""Compliance identification from pressing data (Lange et al. eqs. 18, 22)."""

import json

import numpy as np
import pytest

from basesense.diagrams.cli import main
from basesense.diagrams.scenarios.press_loop import PressLoopPoles, PressLoopScenario, SimulatePressLoop
from basesense.diagrams.studies.pressing_identification import IdentifyArmCompliance, PressingIdentificationScenario
from basesense.systems.compliance_identification import IdentifyContactCompliance, IdentifyJointCompliance


def test_eq18_recovers_the_local_compliance_and_contact_height_within_its_noise():
    rng = np.random.default_rng(4)
    c, z_e, sigma = 3e-6, 0.25, 2e-7  # 0.003 mm/N, 0.2 µm encoder-level noise
    fz = np.linspace(10.0, 200.0, 25)
    f = np.column_stack([rng.normal(0, 0.5, fz.size), rng.normal(0, 0.5, fz.size), fz])
    z = z_e - c * fz + rng.normal(0, sigma, fz.size)
    fit = IdentifyContactCompliance(z, f)
    assert abs(fit["c_z"][2] - c) < 4 * fit["std"][1] and fit["std"][1] < 0.01 * c
    assert abs(fit["z_e"] - z_e) < 4 * fit["std"][0]
    assert fit["residual_rms_m"] == pytest.approx(sigma, rel=0.4)


def _posture_data(rng, c_q, c_e, n_samples=6):
    J = rng.normal(0, 0.5, (6, 6))
    r_z = np.array([0.0, 0.0, 1.0])
    z_e = rng.uniform(0.1, 0.3)
    F = np.column_stack(
        [rng.normal(0, 0.5, (n_samples, 3)), rng.normal(0, 1.0, (n_samples, 2)), np.linspace(20.0, 120.0, n_samples)]
    )
    z = np.array([z_e - r_z @ (J[3:] @ (c_q * (J.T @ Fj)) + np.r_[0, 0, c_e * Fj[5]]) for Fj in F])
    return {"z": z, "f": F, "J": J, "r_z": r_z}, z_e


def test_eq22_separates_joint_and_environment_compliance_over_postures():
    rng = np.random.default_rng(7)
    c_q = np.array([2e-7, 4e-7, 5e-7, 3e-6, 4e-6, 6e-6])  # rad/(N·m), distal joints softer
    c_e = 1e-6
    data = [_posture_data(rng, c_q, c_e) for _ in range(10)]
    fit = IdentifyJointCompliance([d for d, _ in data])
    np.testing.assert_allclose(fit["c_q"], c_q, rtol=1e-6)
    assert fit["c_e_z"] == pytest.approx(c_e, rel=1e-6)
    np.testing.assert_allclose(fit["z_e"], [z for _, z in data], atol=1e-12)
    with pytest.raises(ValueError, match="rank deficient"):
        IdentifyJointCompliance([data[0][0]])  # one posture cannot separate six joints


def test_identified_compliance_makes_the_pressing_loop_deadbeat():
    # Press with a cautious Ĉ = 0.3 C at three force levels, record the loop's (x, f) at rest, identify C by eq. 18,
    # and use it: behind G = z⁻¹ the loop's pole moves to 1 − Ĉ/C = 0, the force reached in one tick.
    C = 3e-6
    z, f = [], []
    for fd in (20.0, 50.0, 90.0):
        m = SimulatePressLoop(PressLoopScenario(compliance=[C], ratio=[0.3], force_desired=[fd], duration=1.0)).metrics
        f.append(m["final_force_N"][0])
        z.append(m["final_pose_m"][0])  # where the simulated position loop holds the TCP
    fit = IdentifyContactCompliance(np.array(z), np.column_stack([np.zeros(3), np.zeros(3), f]))
    assert fit["c_z"][2] == pytest.approx(C, rel=1e-9)
    poles = PressLoopPoles(PressLoopScenario(compliance=[C], ratio=[fit["c_z"][2] / C]))
    assert np.max(np.abs(poles)) < 1e-6


#: Motor-side steps below the contact of the tests' pressing [m] (three, the fewest eq. 18 takes).
SHORT_DEPTHS = [1e-4, 2e-4, 4e-4]


@pytest.mark.slow
def test_pressing_the_elastic_joint_arm_identifies_its_joint_springs_and_the_table(tmp_path):
    """Eqs. 18 and 22 on simulated pressing data (motor-side encoders, elastic joints, three postures):
    joints 2 and 3 come out as K⁻¹ and the table as its compliance; the run's samples, written as a user's log
    and read back by ``identify-compliance --from-log``, identify the same compliances."""

    # The study's short version: three settled steps per posture (the study presses five).
    r = IdentifyArmCompliance(PressingIdentificationScenario(depths=SHORT_DEPTHS), out=tmp_path / "sim")
    assert r["joints"] == [2, 3]
    np.testing.assert_allclose(r["c_q_identified_rad_per_Nm"], r["c_q_true_rad_per_Nm"], rtol=0.03)
    assert r["c_e_identified_m_per_N"] == pytest.approx(r["c_e_true_m_per_N"], rel=0.02)
    for p in r["postures"]:
        assert p["max_force_N"] > 40.0  # really pressed
        # Eq. 18 alone: the local compliance, a few % stiffer than J K⁻¹ Jᵀ + c_e because the table's
        # lateral spring holds the TCP sideways (eq. 22 accounts for the lateral force, eq. 18 does not).
        assert p["c_zz_identified_m_per_N"] == pytest.approx(p["c_zz_true_m_per_N"], rel=0.06)
        assert p["c_zz_identified_m_per_N"] < p["c_zz_true_m_per_N"]
        # Eq. 22's prediction at the posture against the truth J K⁻¹ Jᵀ + c_e: the identified c_q and c_e above
        # (3 % and 2 %) bound it; it is closer because the two errors trade against each other along the data.
        assert p["c_zz_eq22_m_per_N"] == pytest.approx(p["c_zz_true_m_per_N"], rel=0.03)
    # The round trip: the log holds every sample as its exact repr, so the same arithmetic gives the same bits;
    # the comparison allows 1e-12 relative only against a platform's CSV float parsing.
    out = tmp_path / "from_log"
    assert (
        main(["identify-compliance", "--from-log", str(tmp_path / "sim" / "pressing_log.csv"), "--out", str(out)]) == 0
    )
    from_log = json.loads((out / "metrics.json").read_text())
    assert from_log["joints"] == r["joints"]
    for key in ("c_q_identified_rad_per_Nm", "c_q_std_rad_per_Nm", "c_e_identified_m_per_N", "residual_rms_m"):
        np.testing.assert_allclose(from_log[key], r[key], rtol=1e-12, err_msg=key)
    for logged, simulated in zip(from_log["postures"], r["postures"], strict=True):
        assert logged["c_zz_identified_m_per_N"] == pytest.approx(simulated["c_zz_identified_m_per_N"], rel=1e-12)


@pytest.mark.slow
def test_with_the_gears_friction_on_eq22_loses_the_joint_compliances_and_its_deviations_say_so():
    """Lange's identification assumes the gears' friction "not significant"; the model's sits on the link side of
    the springs, so a stuck joint's friction torque τ_f moves every settled sample by r_z J K⁻¹ τ_f. With the
    TX90L's friction on: eq. 22's residual stays below that closed-form bound, Σ_j |J_z,j| e_j / K_j at the
    posture (e_j the breakaway, the most a stuck joint holds); the joint compliances it fits miss the springs by
    more than 10 % (the frictionless pressing: 3 %), and each error lies within three of the standard deviations
    the fit reports from its residual: the identification does not hide the friction. Eq. 18's local compliance,
    the slope through a posture's steps, keeps within 6 % of the truth."""
    from basesense.diagrams.scenarios.insertion import R_WTCP, TX90L_START_GUESS
    from basesense.plants.friction import LoadFrictionConfig
    from basesense.systems.arm_model import ArmModel
    from basesense.systems.differential_ik import SolvePose

    s = PressingIdentificationScenario(depths=SHORT_DEPTHS)
    s.pressing.station.friction_enabled = True
    r = IdentifyArmCompliance(s)
    model = ArmModel("tx90l")
    K, _ = s.pressing.station.elastic_joints.resolved("tx90l")
    e = np.maximum(LoadFrictionConfig("tx90l").breakaway_pos, LoadFrictionConfig("tx90l").breakaway_neg)
    bounds = []
    for p in r["postures"]:
        assert p["c_zz_identified_m_per_N"] == pytest.approx(p["c_zz_true_m_per_N"], rel=0.06)
        p_contact = [p["tcp_x_m"], s.pressing.tcp_xy[1], p["predicted_contact_z_m"]]
        q = SolvePose(model, p_contact, R_WTCP, TX90L_START_GUESS)
        model.set_q(q)
        bounds.append(float(np.abs(model.jacobian()[5]) @ (e / K)))
    assert r["residual_rms_m"] < min(bounds)
    errors = np.array(r["c_q_identified_rad_per_Nm"]) - np.array(r["c_q_true_rad_per_Nm"])
    assert np.max(np.abs(errors) / np.array(r["c_q_true_rad_per_Nm"])) > 0.10
    assert np.all(np.abs(errors) < 3 * np.array(r["c_q_std_rad_per_Nm"]))


def test_a_pressing_log_in_degrees_and_kilonewtons_reads_as_the_same_samples(tmp_path):
    """The header's units convert each column to SI: the same samples written in rad and N, then in deg and kN
    (the numbers rescaled by hand, 180/π and 1/1000), read back to the same arrays (to a few ulp of the scaling)."""
    from basesense.diagrams.studies.pressing_log import PressingPosture, PressingStep, ReadPressingLog, WritePressingLog

    rng = np.random.default_rng(1)
    postures = [
        PressingPosture(
            p, [PressingStep(s, np.arange(2.0), rng.normal(size=(2, 6)), rng.normal(size=(2, 3))) for s in range(3)]
        )
        for p in range(2)
    ]
    si = WritePressingLog(tmp_path / "si.csv", postures)
    lines = si.read_text().splitlines()
    header = lines[0].replace("[rad]", "[deg]").replace("[N]", "[kN]")
    rows = []
    for line in lines[1:]:
        cells = line.split(",")
        cells[3:9] = [repr(float(c) * 180.0 / np.pi) for c in cells[3:9]]
        cells[9:12] = [repr(float(c) / 1000.0) for c in cells[9:12]]
        rows.append(",".join(cells))
    other = tmp_path / "deg_kN.csv"
    other.write_text("\n".join([header, *rows]) + "\n")
    for a, b in zip(ReadPressingLog(si), ReadPressingLog(other), strict=True):
        for sa, sb in zip(a.steps, b.steps, strict=True):
            np.testing.assert_allclose(sb.q, sa.q, rtol=1e-14)
            np.testing.assert_allclose(sb.f_B, sa.f_B, rtol=1e-14)
