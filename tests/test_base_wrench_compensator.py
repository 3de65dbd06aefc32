"""Robot-wrench compensation (Gattringer eqs. 18-21) and encoder differentiation."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from basesense.systems.arm_model import ArmModel
from basesense.systems.base_wrench_compensator import BaseWrenchCompensator, RobotBaseWrench
from basesense.systems.calibration import FitStaticPathModel
from basesense.systems.encoder_differentiator import EncoderDifferentiator
from tests.test_base_sensor_joint_torques import Q0, _run


def test_dynamic_model_removes_the_moving_arms_own_wrench():
    r = _run(friction=False, amplitude=0.3)
    x, F = r["joint_state"], r["true_base_wrench"]
    exact = ArmModel("tx90l")
    residual = F - RobotBaseWrench(exact, x[:6], x[6:], vdot=r["vdot"])
    assert np.max(np.abs(residual)) < 1e-5 * np.max(np.abs(F))
    quasi = F - RobotBaseWrench(exact, x[:6], dynamic=False)
    assert np.max(np.abs(quasi)) > 5.0  # the inertial part gravity cannot account for
    # The estimator's own model is never exact: 3 % masses and 5 mm COMs leave a residual.
    wrong = ArmModel("tx90l", mass_error=0.03, com_error=0.005, seed=1)
    off = F - RobotBaseWrench(wrong, x[:6], x[6:], vdot=r["vdot"])
    assert 1.0 < np.max(np.abs(off)) < 0.1 * np.max(np.abs(F))


def test_compensator_system_modes():
    model = ArmModel("tx90l")
    x = np.concatenate([Q0, np.zeros(6)])
    F_rob = RobotBaseWrench(model, Q0)
    F_ext = np.array([0.0, 0.0, 0.0, 0.0, 0.0, -20.0])
    for kind, reduced, kwargs in (
        ("quasi_static", False, {}),
        ("dynamics", True, {}),
        ("static_offset", False, {"static_base_wrench": F_rob}),
    ):
        comp = BaseWrenchCompensator(model, kind, reduced=reduced, **kwargs)
        ctx = comp.CreateDefaultContext()
        measured = F_rob + F_ext
        comp.GetInputPort("base_wrench").FixValue(ctx, measured[[5, 0, 1]] if reduced else measured)
        comp.GetInputPort("joint_state").FixValue(ctx, x)
        expected = F_ext[[5, 0, 1]] if reduced else F_ext
        np.testing.assert_allclose(comp.GetOutputPort("external_base_wrench").Eval(ctx), expected, atol=1e-9)
    # Eq. (20) along a path: an affine fit of the static wrench against the EE position.
    qs = [Q0 + np.array([0, 0.05 * k, -0.03 * k, 0, 0.02 * k, 0]) for k in range(8)]
    r_BE, h = [], []
    for q in qs:
        model.set_q(q)
        r_BE.append(model.p_BoEo())
        h.append(RobotBaseWrench(model, q)[[5, 0, 1]])
    fit = FitStaticPathModel(np.array(r_BE), np.array(h))
    comp = BaseWrenchCompensator(model, "linear_model", reduced=True, linear_fit=fit)
    ctx = comp.CreateDefaultContext()
    comp.GetInputPort("base_wrench").FixValue(ctx, h[3])
    comp.GetInputPort("joint_state").FixValue(ctx, np.concatenate([qs[3], np.zeros(6)]))
    assert np.max(np.abs(comp.GetOutputPort("external_base_wrench").Eval(ctx))) < 1.0  # N, N·m on the path
    with pytest.raises(ValueError, match="static_offset needs"):
        BaseWrenchCompensator(model, "static_offset")


@pytest.mark.parametrize("order", [1, 2])
def test_differentiator_recovers_ramp_speed_and_parabola_acceleration(order):
    """Steady state of the filter: a ramp gives its slope in v̂, a parabola its curvature in â."""
    c, h, wc = 0.3, 4e-4, 2 * np.pi * 20
    t = np.array([0.0, 2.0])
    q = np.array([[0.0, c * 2.0]]) if order == 1 else None
    traj = (
        PiecewisePolynomial.FirstOrderHold(t, q)
        if order == 1
        else PiecewisePolynomial.CubicHermite(t, [[0.0, 0.5 * c * 4.0]], [[0.0, 2 * c]])
    )
    b = DiagramBuilder()
    src = b.AddSystem(TrajectorySource(traj))
    diff = b.AddSystem(EncoderDifferentiator(1, h, wc))
    b.Connect(src.get_output_port(), diff.get_input_port())
    sim = Simulator(b.Build())
    sim.AdvanceTo(1.0)
    ctx = diff.GetMyContextFromRoot(sim.get_context())
    v = diff.GetOutputPort("joint_velocity").Eval(ctx)[0]
    a = diff.GetOutputPort("joint_acceleration").Eval(ctx)[0]
    if order == 1:
        assert v == pytest.approx(c, rel=1e-4) and abs(a) < 1e-3
    else:
        assert a == pytest.approx(c, rel=1e-3)
        assert v == pytest.approx(c * 1.0, abs=c * 2.5 / wc)  # lags by about 2/ω_c
    with pytest.raises(ValueError, match="too close"):
        EncoderDifferentiator(1, 4e-4, 2000.0)


def test_inverse_dynamics_base_wrench_equals_the_newton_euler_sum():
    model = ArmModel("tx90l", mass_error=0.03, com_error=0.005, seed=1)
    q, v, a = Q0, 0.4 * np.ones(6), np.array([0.5, -1.0, 2.0, 0.3, -0.7, 1.1])
    np.testing.assert_allclose(model.base_wrench(q, v, a), RobotBaseWrench(model, q, v, vdot=a), atol=1e-9)
    np.testing.assert_allclose(model.base_wrench(q), RobotBaseWrench(model, q, dynamic=False), atol=1e-9)
