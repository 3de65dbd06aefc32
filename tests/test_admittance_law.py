"""AdmittanceLaw against the closed-form mass-spring-damper."""

import numpy as np
import pytest

from basesense.systems.admittance_law import AdmittanceLaw

XYZ = [0, 0, 0, 1, 1, 1]


def _law(M=2.0, D=40.0, K=800.0, axes=XYZ, h=1e-4, **kw):
    return AdmittanceLaw(np.full(6, M), np.full(6, D), np.full(6, K), axes, h, **kw)


def _run(law, F, steps, context=None):
    ctx = context or law.CreateDefaultContext()
    law.GetInputPort("measured_wrench").FixValue(ctx, np.asarray(F, float))
    out = []
    for _ in range(steps):
        ctx.SetDiscreteState(law.EvalUniquePeriodicDiscreteUpdate(ctx))
        out.append(law.GetOutputPort("pose_offset").Eval(ctx).copy())
    return np.array(out), ctx


def test_step_response_is_the_mass_spring_damper_and_the_ee_gives_way():
    M, D, K, F, h = 2.0, 40.0, 800.0, 10.0, 1e-4
    law = _law(M, D, K, h=h)
    e, _ = _run(law, [0, 0, 0, F, 0, 0], 20000)
    t = h * np.arange(1, e.shape[0] + 1)
    wn, z = np.sqrt(K / M), D / (2 * np.sqrt(K * M))
    wd = wn * np.sqrt(1 - z**2)
    closed = F / K * (1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / np.sqrt(1 - z**2) * np.sin(wd * t)))
    assert e[:, 3].max() > 0  # pushed in +x, it moves in +x
    np.testing.assert_allclose(e[:, 3], closed, atol=2e-3 * F / K)  # semi-implicit Euler, O(h)
    assert e[-1, 3] == pytest.approx(F / K, rel=1e-6)
    assert np.all(e[:, [0, 1, 2, 4, 5]] == 0)  # unloaded or position-controlled axes stay put


def test_position_controlled_axis_ignores_its_force():
    law = _law(axes=[0, 0, 0, 1, 1, 0])
    e, _ = _run(law, [0, 0, 0, 0, 0, -50.0], 1000)
    assert np.all(e == 0)


def test_deadband_and_filter():
    law = _law(deadband=[0, 0, 0, 2.0, 2.0, 2.0], filter_hz=20.0)
    e, _ = _run(law, [0, 0, 0, 1.9, 0, 0], 2000)
    assert np.all(e == 0)  # inside the deadband
    e, _ = _run(law, [0, 0, 0, 7.0, 0, 0], 40000)
    assert e[-1, 3] == pytest.approx(5.0 / 800.0, rel=1e-6)  # 7 N less the 2 N band
    np.testing.assert_allclose(law.Deadband(np.array([0, 0, 0, -3.0, 1.0, 2.5])), [0, 0, 0, -1.0, 0, 0.5])


def test_velocity_limit_clamps_and_says_so():
    law = _law(K=0.0, D=1.0, velocity_limit=np.full(6, 0.01))
    e, ctx = _run(law, [0, 0, 0, 100.0, 0, 0], 5000)
    v = law.GetOutputPort("offset_velocity").Eval(ctx)
    assert v[3] == pytest.approx(0.01) and law.GetOutputPort("limited").Eval(ctx)[3] == 1.0
    assert e[-1, 3] == pytest.approx(0.01 * 5000 * 1e-4, rel=0.05)


def test_gain_change_is_bumpless():
    law = _law()
    e1, ctx = _run(law, [0, 0, 0, 10.0, 0, 0], 20000)
    law.SetGains(ctx, np.full(6, 2.0), np.full(6, 40.0), np.full(6, 400.0))
    e2, _ = _run(law, [0, 0, 0, 10.0, 0, 0], 40000, context=ctx)
    # No jump: the first step after the change moves only by the new spring force's acceleration, h²·ΔK·e/M.
    assert abs(e2[0, 3] - e1[-1, 3]) <= 1.01 * 1e-4**2 * 400.0 * e1[-1, 3] / 2.0
    assert e2[-1, 3] == pytest.approx(10.0 / 400.0, rel=1e-6)


def test_switching_an_axis_off_holds_its_offset_and_on_again_resumes():
    law = _law()
    e1, ctx = _run(law, [0, 0, 0, 10.0, 0, 0], 20000)
    law.SetAxes(ctx, [0, 0, 0, 0, 1, 1])  # x now position-controlled, under the same load
    e2, _ = _run(law, [0, 0, 0, 10.0, 0, 0], 5000, context=ctx)
    assert np.all(e2[:, 3] == e1[-1, 3])  # held where it was: no jump back to zero
    assert law.GetOutputPort("offset_velocity").Eval(ctx)[3] == 0.0
    law.SetAxes(ctx, XYZ)
    e3, _ = _run(law, [0, 0, 0, 20.0, 0, 0], 40000, context=ctx)
    assert e3[-1, 3] == pytest.approx(20.0 / 800.0, rel=1e-6)  # and the spring carries on from there
    with pytest.raises(ValueError, match="axes"):
        law.SetAxes(ctx, [0, 0, 0, 1, 1, 0.5])


def test_bad_gains_are_refused():
    with pytest.raises(ValueError, match="mass"):
        _law(M=0.0)
    with pytest.raises(ValueError, match="axes"):
        AdmittanceLaw(np.ones(6), np.ones(6), np.ones(6), [0, 0, 0, 1, 1, 2], 1e-3)
