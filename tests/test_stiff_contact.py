"""The TX90L pressing on a table under position-based force control (Lange et al. §IV)."""

import numpy as np
import pytest

from basesense.diagrams.cli import main
from basesense.diagrams.scenarios.insertion import R_WTCP
from basesense.diagrams.scenarios.stiff_contact import (
    ELASTIC_JOINT_PRESS_DURATION,
    RunStiffContact,
    StiffContactScenario,
    WithElasticJoints,
)
from basesense.systems.arm_model import ArmModel
from basesense.systems.differential_ik import SolvePose


@pytest.mark.slow
def test_pressing_with_an_integral_position_loop_settles_at_f_d():
    s = StiffContactScenario(ratio=3.0, duration=1.0)
    m = RunStiffContact(s).metrics
    # Approached at 20 mm/s from 4 mm (0.5 m/s² ramps): the surface is reached after ~0.22 s plus the loop's lag.
    assert m["contact"] and 0.21 < m["touch_time_s"] < 0.26
    assert m["settled"] and not m["diverged"] and abs(m["steady_state_error_N"]) < 0.5
    assert m["impact_peak_N"] < 3 * s.force_desired  # the impact sample was not acted on


@pytest.mark.slow
def test_a_pd_position_loop_leaves_the_bias_its_servo_compliance_predicts():
    # Without integral action the loop does not reach its command under load (G(1) ≠ I): the TCP stands
    # off by C_s f, C_s = J_p K_q⁻¹ J_pᵀ (the joint gains through the model's Jacobian, friction off so the
    # joints are only the PD springs), and with the table's lateral spring on x, y the statics are
    #   (C_s f)_z + Ĉ f_z = Ĉ f_d,   f_xy + k_xy (C_s f)_xy = 0.
    s = StiffContactScenario(ratio=1.0, duration=1.0, joint_ki=[0.0] * 6)
    s.station.friction_enabled = False
    model = ArmModel("tx90l")
    model.set_q(SolvePose(model, [*s.tcp_xy, s.table_height], R_WTCP, [0.0, 0.6, 1.6, 0.0, 0.9, 0.0]))
    Jp = model.jacobian()[3:]
    Cs = Jp @ np.diag(1.0 / np.array(s.joint_kp)) @ Jp.T
    k_xy, C_hat = 1.0 / s.lateral_compliance, s.ratio * s.compliance
    A = np.vstack([np.eye(3)[:2] + k_xy * Cs[:2], Cs[2] + C_hat * np.eye(3)[2]])
    predicted = np.linalg.solve(A, [0.0, 0.0, C_hat * s.force_desired])[2]
    m = RunStiffContact(s).metrics
    assert m["final_force_N"] == pytest.approx(predicted, rel=0.03)
    assert m["final_force_N"] < 0.5 * s.force_desired  # a large bias: the servo is softer than the table


@pytest.mark.slow
def test_with_elastic_joints_the_pressing_still_settles_and_touches_earlier_by_the_gravity_sag():
    """The TX90L pressing with elastic joints (WithElasticJoints' loop: the integral at 8 1/s, within its Routh bound
    Kd / M of 17.7 1/s on joint 2) settles to f_d within 0.5 N in 3 s, and its links, hanging K⁻¹ τ_g below the
    motors, meet the table earlier than the rigid arm's."""
    rigid, elastic = (
        StiffContactScenario(ratio=3.0),
        WithElasticJoints(StiffContactScenario(ratio=3.0, duration=ELASTIC_JOINT_PRESS_DURATION)),
    )
    m = RunStiffContact(elastic).metrics
    assert m["settled"] and not m["diverged"] and abs(m["steady_state_error_N"]) < 0.5
    # The encoders command the motors; the links hang K⁻¹ τ_g lower, so the TCP meets the table sooner
    # (0.49 mm sag over 20 mm/s: ~25 ms).
    assert m["touch_time_s"] < RunStiffContact(rigid).metrics["touch_time_s"] - 0.01
    with pytest.raises(Exception, match="joint_kd"):
        bad = WithElasticJoints(StiffContactScenario())
        bad.joint_kd = list(rigid.joint_kd)  # the rigid loop's damping is beyond B/h on the rotor
        bad.validate()


def test_cli_press_refuses_the_arm_options_on_the_analytic_model(tmp_path, capsys):

    for option in (["--elastic"], ["--limit", "2", "120"]):
        assert main(["press", "--ratio", "1", "--model", "analytic", *option, "--out", str(tmp_path / "x")]) == 2
        assert f"{option[0]}: not an option of press_loop, which --model analytic runs" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
