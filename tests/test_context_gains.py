"""Gains as Context parameters: the controllers' laws read them from the Context (against the closed form), a loop
built once and re-gained in a fresh Context runs exactly as one built for those gains, and the caches that reuse
a build key on what the build depends on."""

import copy

import numpy as np
import pytest

from basesense.diagrams.analysis.sweep import PointSeed, SweepSpec
from basesense.diagrams.scenarios import titan2_tracking as titan
from basesense.diagrams.scenarios import tracking
from basesense.systems.bsc_torque_loop import BSCTorqueLoop
from basesense.systems.joint_pd_controller import JointPdController


def _fixed(system, values: dict):
    ctx = system.CreateDefaultContext()
    for name, v in values.items():
        system.GetInputPort(name).FixValue(ctx, v)
    return ctx


def test_pid_law_reads_its_gains_from_the_context():
    """τ_motor = (Kp e + Kd ė + Ki I) / G after one tick, I = h e (the sampled integral), with the gains set
    in the Context, not those it was built with."""
    n, h = 3, 1e-3
    pid = JointPdController(np.ones(n), np.ones(n), np.full(n, 2.0), h, ki=np.zeros(n))
    q, qd = np.array([0.1, -0.2, 0.3]), np.zeros(2 * n)
    x = np.concatenate([q, [0.5, 0.0, -1.0]])
    ctx = _fixed(pid, {"joint_state": x, "desired_state": qd, "feedforward_torque": np.zeros(n)})
    kp, kd, ki = np.array([10.0, 20.0, 30.0]), np.array([1.0, 2.0, 3.0]), np.array([100.0, 0.0, 50.0])
    pid.SetGains(ctx, kp=kp, kd=kd, ki=ki)
    e, de = -q, -x[n:]
    expected = (kp * e + kd * de + ki * (h * e)) / 2.0
    cmd = pid.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector(0).CopyToVector()
    np.testing.assert_allclose(cmd, expected, rtol=1e-15)
    assert np.array_equal(pid.Gains(ctx)["ki"], ki)
    with pytest.raises(ValueError, match="kp"):
        pid.SetGains(ctx, kp=[1.0, -1.0, 1.0])
    with pytest.raises(ValueError, match="ki"):
        JointPdController(np.ones(n), np.ones(n), np.ones(n), h).SetGains(ctx, ki=np.ones(n))


def test_bsc_loop_reads_its_integral_gain_from_the_context():
    """z[1] = h K_I (τ_d - τ̂), command (τ_d + z[1]) / G, with K_I from the Context."""
    h, G = 1 / 300, np.array([10.0, 20.0])
    loop = BSCTorqueLoop(ki=[0.0, 0.0], gear_ratio=G, period=h)
    tau_d, tau_hat = np.array([2.0, -1.0]), np.array([0.5, 0.5])
    ctx = _fixed(loop, {"desired_torque": tau_d, "estimated_torque": tau_hat})
    loop.SetKi(ctx, [200.0, 50.0])
    update = loop.EvalUniquePeriodicDiscreteUpdate(ctx)
    z = h * np.array([200.0, 50.0]) * (tau_d - tau_hat)
    np.testing.assert_allclose(update.get_vector(loop.integral_state_index()).CopyToVector(), z, rtol=1e-15)
    np.testing.assert_allclose(
        update.get_vector(loop.command_state_index()).CopyToVector(), (tau_d + z) / G, rtol=1e-15
    )


def _same_logs(a: dict, b: dict) -> bool:
    return all(np.array_equal(a[k][1], b[k][1]) for k in a)


def test_a_reused_tracking_build_runs_exactly_as_a_fresh_build_for_its_gains():
    """BSC on the PUMA: the process's build of one scenario, re-gained for another bandwidth and K_I, gives the
    run a build for those gains gives (bit for bit), and a different one from the first gains'."""
    first = tracking.ElectricTracking(controller="bsc", bsc_ki=200.0, duration=0.5)
    second = copy.deepcopy(first)
    second.bandwidth_hz, second.bsc_ki = 4.0, 120.0
    logs_first, _ = tracking.SimulateTracking(first)  # builds
    reused, handles = tracking.SimulateTracking(second)  # reuses the build
    fresh, _ = tracking.SimulateTracking(second, ki=tracking.TrackingGains(second)[2])  # its own build
    assert _same_logs(reused, fresh)
    assert not _same_logs(reused, logs_first)
    assert handles.ki[0] == 120.0 and handles.kp[0] == pytest.approx(tracking.PdGains(second)[0][0], rel=1e-15)


def test_the_puma_gain_search_on_one_build_equals_rebuilding_per_point():
    """The integral-gain limit's radius on the build-once loop equals a build per gain, at two gains."""
    s = tracking.ElectricTracking()
    at_rest = tracking.LoopAtRest(s, "bsc")
    bsc = copy.deepcopy(s)
    bsc.controller = "bsc"
    for k in (200.0, 900.0):
        ki = np.zeros(6)
        ki[0] = k
        assert at_rest.radius(ki) == tracking.LoopSpectralRadius(bsc, ki)


def test_a_reused_titan2_build_runs_exactly_as_a_fresh_build_for_its_gains():
    """PI on the Titan II: a loop built at the holding gains and re-gained (Kp, Ki and the held joints' valve
    null, which depends on which joints integrate) equals a build for the gains."""
    s = titan.HydraulicTracking(task="small_triangle", controller="pi", duration=0.5)
    kp, ki = titan._hold_gains(s)
    kp[2], ki[2] = 3617.52, 37507.8
    gains = {"kp": kp, "ki": ki}
    fresh_diagram, fresh_handles = titan.MakeTitan2Diagram(s, gains)
    from basesense.diagrams.scenarios import tracking_loop as loop

    fresh = loop.SimulateLoop(
        fresh_diagram, fresh_handles, s, lambda c: titan._initialize(fresh_diagram, fresh_handles, s, c), 0.5, 1e9
    )
    assert _same_logs(titan.Titan2Loop(s).simulate(gains), fresh)


def test_the_titan2_linear_limit_cache_tells_the_payload_from_the_triangle():
    """The payload task's loop carries 210 N at the tool: its cached limits are not the triangle's."""
    triangle = titan.HydraulicTracking(task="triangle")
    payload = titan.HydraulicTracking(task="payload")
    assert titan._loop_key(triangle, "kp") != titan._loop_key(payload, "kp")
    assert titan._loop_key(triangle, "kp") == titan._loop_key(titan.HydraulicTracking(task="small_triangle"), "kp")


def test_a_common_seed_sweep_gives_every_point_the_sweeps_seed():
    spec = SweepSpec(scenario="single_joint", grid={"kd": [1.0, 2.0, 3.0]}, seed=7, common_seed=True)
    assert [spec.point_seed(i) for i in range(3)] == [7, 7, 7]
    spec.common_seed = False
    assert [spec.point_seed(i) for i in range(3)] == [PointSeed(7, i) for i in range(3)]
