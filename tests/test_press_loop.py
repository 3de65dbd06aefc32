"""Lange et al.'s stability claims for position-based force control (§III)."""

import numpy as np
import pytest

from basesense.diagrams.analysis.stability import BisectStabilityLimit
from basesense.diagrams.scenarios.press_loop import AnalyticLimit, PressLoopPoles, PressLoopScenario, SimulatePressLoop
from basesense.plants.validation import ConfigError
from basesense.systems.position_based_force_control import PositionBasedForceControl

CASES = [
    {"position_loop": "delay"},
    {"position_loop": "first_order", "pole": 0.8},
    {"position_loop": "delay", "lag": 1},
]
PAPER = {"delay": 2.0, "first_order": 10.0, "delay_lag": 1.0}


def _radius(ratio, **kw):
    return float(np.max(np.abs(PressLoopPoles(PressLoopScenario(ratio=[ratio], **kw)))))


@pytest.mark.parametrize("case", CASES, ids=["ideal_loop", "first_order_0.8", "force_one_tick_late"])
def test_the_linearized_poles_reach_the_unit_circle_at_the_papers_limit(case):
    limit = AnalyticLimit(case["position_loop"], case.get("pole", 0.8), case.get("lag", 0))
    assert limit == pytest.approx(PAPER[case["position_loop"] + ("_lag" if case.get("lag") else "")])
    assert _radius(limit, **case) == pytest.approx(1.0, abs=1e-6)
    found = BisectStabilityLimit(lambda r: _radius(r, **case), 0.5 * limit, 1.5 * limit, rel_tol=1e-7)
    assert found.value == pytest.approx(limit, rel=1e-6)
    # Simulation agrees on both sides, 5 % from the limit; inside, the force settles at f_d (G(1) = 1).
    inside = SimulatePressLoop(PressLoopScenario(ratio=[0.95 * limit], duration=4.0, **case)).metrics
    outside = SimulatePressLoop(PressLoopScenario(ratio=[1.05 * limit], duration=4.0, **case)).metrics
    assert inside["converged"] and not inside["diverged"] and outside["diverged"]
    assert inside["final_force_N"][0] == pytest.approx(50.0, rel=1e-6)


def test_several_axes_are_stable_while_the_spectral_radius_of_I_minus_Chat_Cinv_is_below_one():
    # KR16-like: 0.003 mm/N vertical, 0.030 mm/N lateral, coupled; Ĉ identified diagonal and a bit stiff.
    C = np.array([[3.0e-5, 0.0, 4.0e-6], [0.0, 3.0e-5, 0.0], [4.0e-6, 0.0, 3.0e-6]])
    C_hat = np.diag([2.5e-5, 2.5e-5, 2.0e-6])
    base = dict(
        compliance_matrix=C.tolist(),
        contact_pose=[0.0] * 3,
        force_desired=[5.0, -5.0, 40.0],
        start_force=[0.0, 0.0, 10.0],
    )

    def scenario(k):
        return PressLoopScenario(C_hat_matrix=(k * C_hat).tolist(), **base)

    for k in (0.5, 1.0, 1.7):
        expected = np.sort(np.abs(np.linalg.eigvals(np.eye(3) - k * C_hat @ np.linalg.inv(C))))
        got = np.sort(np.abs(PressLoopPoles(scenario(k))))[-3:]
        np.testing.assert_allclose(got, expected, atol=1e-9)
    # The scale at which ρ(I - k Ĉ C⁻¹) = 1, and the simulation on both sides of it.
    rho = lambda k: float(np.max(np.abs(np.linalg.eigvals(np.eye(3) - k * C_hat @ np.linalg.inv(C)))))  # noqa: E731
    k_lim = BisectStabilityLimit(rho, 1.0, 5.0, rel_tol=1e-9).value
    assert SimulatePressLoop(scenario(0.95 * k_lim)).metrics["converged"]
    assert SimulatePressLoop(scenario(1.05 * k_lim)).metrics["diverged"]
    m = SimulatePressLoop(scenario(1.0)).metrics
    np.testing.assert_allclose(m["final_force_N"], base["force_desired"], rtol=1e-6)


def test_final_value_is_f_d_when_G1_is_one_and_carries_the_eq27_bias_when_not():
    exact = SimulatePressLoop(PressLoopScenario(ratio=[0.5], position_loop="first_order")).metrics
    assert exact["final_force_N"][0] == pytest.approx(50.0, rel=1e-9)
    biased = SimulatePressLoop(PressLoopScenario(ratio=[0.5], static_gain=0.9)).metrics
    # x_∞ = (1 - g C̃)⁻¹ g (r x_e - Ĉ f_d) with x_e = 0, C̃ = 1 - r: f_∞ = g r f_d / (1 - g (1 - r)).
    g, r = 0.9, 0.5
    assert biased["final_force_N"][0] == pytest.approx(g * r * 50.0 / (1 - g * (1 - r)), rel=1e-9)
    assert biased["final_force_N"][0] < 45.0  # a visible bias, not f_d


def _step(pbfc, ctx, x, f, f_d, x_r=None):
    pbfc.GetInputPort("pose").FixValue(ctx, np.atleast_1d(x))
    pbfc.GetInputPort("wrench").FixValue(ctx, np.atleast_1d(f))
    pbfc.GetInputPort("wrench_desired").FixValue(ctx, np.atleast_1d(f_d))
    if x_r is not None:
        pbfc.GetInputPort("reference").FixValue(ctx, np.atleast_1d(x_r))
    out = pbfc.GetOutputPort("pose_desired").Eval(ctx).copy()
    ctx.SetDiscreteState(pbfc.EvalUniquePeriodicDiscreteUpdate(ctx))
    return out


def test_impact_sample_is_discarded_then_the_law_and_the_reference_increments_apply():
    C = np.diag([1e-5, 1e-5])
    pbfc = PositionBasedForceControl(C, 4e-3, x0=[0.0, 0.1], sensed=[1, 0], contact_threshold=1.0)
    ctx = pbfc.CreateDefaultContext()
    f_d = np.array([20.0, 0.0])
    # Free motion: x_d follows the reference's increments.
    assert np.allclose(_step(pbfc, ctx, [0.0, 0.1], [0.0, 0.0], f_d, x_r=[0.0, 0.1]), [0.0, 0.1])
    assert np.allclose(_step(pbfc, ctx, [-1e-3, 0.1], [0.0, 0.0], f_d, x_r=[-1e-3, 0.1]), [-1e-3, 0.1])
    # Impact: a 300 N spike is not used; x_d = x on the sensed axis (eq. 28), the other follows x_r.
    out = _step(pbfc, ctx, [-2e-3, 0.1], [300.0, 0.0], f_d, x_r=[-2e-3, 0.101])
    assert np.allclose(out, [-2e-3, 0.101])
    assert pbfc.GetOutputPort("in_contact").Eval(ctx)[0] == 1.0
    # In contact: eq. (23) on the sensed axis, plus the reference's increment (eq. 29); eq. (33) elsewhere.
    out = _step(pbfc, ctx, [-2.1e-3, 0.101], [35.0, 3.0], f_d, x_r=[-2.2e-3, 0.102])
    assert out[0] == pytest.approx(-2.1e-3 + 1e-5 * (35.0 - 20.0) + (-2.2e-3 + 2e-3))
    assert out[1] == pytest.approx(0.102)


def test_contact_search_steps_into_the_surface_and_stops_at_its_maximum():
    # Contact expected at 0; the TCP stands there without feeling it: search along -Ĉ f_d (down).
    pbfc = PositionBasedForceControl(
        np.array([[1e-5]]),
        4e-3,
        x0=[0.0],
        contact_threshold=1.0,
        search_step=1e-4,
        max_search=5e-4,
        expected_contact=[0.0],
    )
    ctx = pbfc.CreateDefaultContext()
    xs = [_step(pbfc, ctx, [x], [0.0], [20.0])[0] for x in (0.0, -1e-4, -2e-4, -3e-4, -4e-4, -5e-4, -5e-4)]
    np.testing.assert_allclose(xs[:5], [-1e-4, -2e-4, -3e-4, -4e-4, -5e-4], atol=1e-12)
    assert xs[-1] == pytest.approx(-5e-4) and pbfc.GetOutputPort("search_exhausted").Eval(ctx)[0] == 1.0
    # Above the expected contact it does not search (eq. 32's condition), it waits for the reference.
    above = PositionBasedForceControl(
        np.array([[1e-5]]),
        4e-3,
        x0=[1e-3],
        contact_threshold=1.0,
        search_step=1e-4,
        max_search=5e-4,
        expected_contact=[0.0],
    )
    assert _step(above, above.CreateDefaultContext(), [1e-3], [0.0], [20.0])[0] == pytest.approx(1e-3)


def test_bad_input():
    with pytest.raises(ConfigError, match="position_loop"):
        PressLoopScenario(position_loop="pid").validate()
    with pytest.raises(ConfigError, match="pole"):
        PressLoopScenario(pole=1.0).validate()
    with pytest.raises(ConfigError, match="compliance"):
        PressLoopScenario(compliance=[-1e-6]).validate()
    with pytest.raises(ValueError, match="sensed"):
        PositionBasedForceControl(np.eye(2), 1e-3, x0=[0, 0], sensed=[1, 2])
