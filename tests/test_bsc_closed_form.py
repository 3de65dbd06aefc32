"""Closed-form stability checks of the baseline and BSC loops on a viscous-only joint.

The plant is one joint, J q̈ = -b q̇ + u (PUMA joint 1 figures: J = 3.6 kg·m², b = 5.8 N·m·s/rad),
PD gains for 5 Hz and ζ = 0.5. Checked against the analysis engine's linearizations:

- continuous PID: J s³ + (Kd + b) s² + Kp s + Ki is Hurwitz iff Ki < Kp (Kd + b) / J (Routh);
- the sampled BSC torque loop at 300 Hz: the zero-order-hold model of plant, outer PD and
  integral loop written out by hand, its characteristic polynomial put through Jury's test.
"""

import numpy as np
import pytest
from scipy.linalg import expm

from basesense.diagrams.analysis.configs import DumpConfig
from basesense.diagrams.analysis.linearize import LinearizeContinuous, LinearizeSampled
from basesense.diagrams.analysis.stability import StabilityLimit
from basesense.diagrams.scenarios.single_joint import PORT_UNITS, SingleJointOperatingPoint, SingleJointScenario

J, B = 3.6, 5.8
W = 2 * np.pi * 5.0
KP, KD = J * W**2, 2 * 0.5 * W * J
H = 1.0 / 300.0


def JuryStable(coefficients) -> bool:
    """Jury's test in its Schur-Cohn recursion: all roots of the real polynomial (highest power
    first) strictly inside |z| = 1 iff |a_0| < |a_n| and the reduced polynomial
    (a_n p(z) - a_0 z^n p(1/z)) / z passes too."""
    a = np.asarray(coefficients, float)[::-1]  # a[k]: coefficient of z^k
    while a.size > 1:
        n = a.size - 1
        if not abs(a[0]) < abs(a[n]):
            return False
        a = np.array([a[n] * a[k + 1] - a[0] * a[n - k - 1] for k in range(n)])
    return True


def _bsc(ki, kp=KP, kd=KD):
    return SingleJointScenario(
        inertia=J, damping=B, kp=kp, kd=kd, controller="bsc", bsc_ki=ki, period=H, plant_time_step=0.0, q_ref=0.0
    )


def _hand_model(ki, kp=KP, kd=KD, feedforward=True) -> np.ndarray:
    """x[k+1] = M x[k] for x = (q, v, z, c): ZOH plant, PD read at the tick, integral, held command."""
    Ac = np.array([[0.0, 1.0], [0.0, -B / J]])
    Bc = np.array([[0.0], [1.0 / J]])
    E = expm(np.block([[Ac, Bc], [np.zeros((1, 3))]]) * H)
    Phi, Gam = E[:2, :2], E[:2, 2]
    f = 1.0 if feedforward else 0.0
    tau_d = np.array([-kp, -kd, 0.0, 0.0])  # τ_d[k] = -Kp q - Kd v (q_d = 0)
    tau_hat = np.array([0.0, -B, 0.0, 1.0])  # τ̂[k] = c[k] - b v[k]
    z_next = np.array([0.0, 0.0, 1.0, 0.0]) + H * ki * (tau_d - tau_hat)
    c_next = f * tau_d + z_next
    qv_next = Phi @ np.eye(4)[:2] + np.outer(Gam, c_next)
    return np.vstack([qv_next, z_next, c_next])


def test_continuous_pid_limit_is_routh():
    limit = KP * (KD + B) / J
    for factor, stable in ((0.99, True), (1.01, False)):
        s = SingleJointScenario(
            inertia=J,
            damping=B,
            kp=KP,
            kd=KD,
            controller="pid",
            ki=factor * limit,
            period=0.0,
            plant_time_step=0.0,
            q_ref=0.0,
        )
        diagram, context = SingleJointOperatingPoint(s)
        eig = np.linalg.eigvals(LinearizeContinuous(diagram, context, [], [], units=PORT_UNITS).A)
        assert (np.max(eig.real) < 0) == stable
    s = SingleJointScenario(
        inertia=J, damping=B, kp=KP, kd=KD, controller="pid", ki=limit, period=0.0, plant_time_step=0.0, q_ref=0.0
    )
    diagram, context = SingleJointOperatingPoint(s)
    eig = np.linalg.eigvals(LinearizeContinuous(diagram, context, [], [], units=PORT_UNITS).A)
    crossing = eig[np.argmax(eig.real)]
    # On the imaginary axis at ω² = Ki / (Kd + b).
    assert abs(crossing.real) < 1e-6 * abs(crossing)
    np.testing.assert_allclose(abs(crossing.imag), np.sqrt(limit / (KD + B)), rtol=1e-9)


def test_torque_loop_alone_has_the_pole_one_minus_h_ki_times_phi():
    # Without the outer loop: poles 1 (q), 1 (the free velocity of a torque-controlled joint), 0, and
    # (1 - h K_I) e^{-bh/J}; so the closed-form limit is K_I = (1 + e^{bh/J}) / h.
    ki = 350.0
    diagram, context = SingleJointOperatingPoint(_bsc(ki, kp=0.0, kd=0.0))
    eig = np.linalg.eigvals(LinearizeSampled(diagram, context, [], [], units=PORT_UNITS).A)
    expected = (1 - H * ki) * np.exp(-B * H / J)
    assert np.min(np.abs(eig - expected)) < 1e-9
    # The diagram has one more state than the hand model: the loop's saturation flag (an eigenvalue 0).
    hand = np.r_[np.linalg.eigvals(_hand_model(ki, 0, 0)), 0.0]
    np.testing.assert_allclose(np.sort(np.abs(eig)), np.sort(np.abs(hand)), atol=1e-9)


def test_sampled_bsc_loop_matches_the_hand_model_and_jurys_limit():
    ki = 300.0
    diagram, context = SingleJointOperatingPoint(_bsc(ki))
    lin = LinearizeSampled(diagram, context, [], [], units=PORT_UNITS)
    hand = _hand_model(ki)
    expected = np.r_[np.linalg.eigvals(hand), 0.0]  # and the saturation flag
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(lin.A)), np.sort_complex(expected), atol=1e-8)
    # Jury on the hand model's characteristic polynomial: bisect the verdict.
    lo, hi = 100.0, 1000.0
    assert JuryStable(np.poly(_hand_model(lo))) and not JuryStable(np.poly(_hand_model(hi)))
    while hi - lo > 1e-6 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if JuryStable(np.poly(_hand_model(mid))) else (lo, mid)
    jury = 0.5 * (lo + hi)
    base = DumpConfig(
        SingleJointScenario(
            inertia=J, damping=B, kp=KP, kd=KD, controller="bsc", period=H, plant_time_step=0.0, q_ref=0.0
        )
    )
    found = StabilityLimit("single_joint", "bsc_ki", 100.0, 1000.0, base=base, rel_tol=1e-6)
    np.testing.assert_allclose(found.value, jury, rtol=1e-5)


@pytest.mark.parametrize(
    "coefficients, stable",
    [([1, -0.5], True), ([1, 0, 0.81], True), ([1, 0, 1.21], False), ([1, -1.5, 0.56], True), ([1, -2.1, 1.1], False)],
)
def test_jury_criterion_itself(coefficients, stable):
    assert JuryStable(coefficients) == stable
    assert (np.max(np.abs(np.roots(coefficients))) < 1) == stable
