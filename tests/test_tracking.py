"""Friction-dominated tracking on the PUMA (BSC 2000 §3): the papers' ordering, robustness, limits confirmed.

Short versions (one 10 s triangle period instead of two); ``basesense track`` and ``make bench``
run the full 20 s tasks.
"""

import copy

import numpy as np
import pytest

from basesense.diagrams.scenarios.tracking import (
    BreakawayDelay,
    ControllersFor,
    ElectricTracking,
    IntegralGainLimit,
    LimitPole,
    PidBreakawayTime,
    RunControllers,
    RunTracking,
)
from basesense.diagrams.studies.limit_confirmation import ConfirmIntegralGainLimit
from basesense.plants.arm_specs import arm_spec
from basesense.plants.elastic_joints import ElasticJointConfig
from basesense.plants.friction import LoadFrictionConfig
from basesense.plants.validation import ConfigError
from basesense.systems.arm_model import ArmModel
from basesense.systems.bsc_torque_loop import BSCTorqueLoop
from basesense.systems.quantized_encoder import QuantizedEncoder
from basesense.systems.six_axis_sensor_noise import SixAxisSensorNoise

COUNT_DEG = 0.00583  # joint 1 encoder count


@pytest.fixture(scope="module")
def triangle():
    return {c: run.metrics for c, run in RunControllers(ElectricTracking(task="triangle", duration=10.0)).items()}


def _j1(m):
    return m["joints"]["1"]


@pytest.mark.slow
def test_triangle_pd_barely_moves_bsc_beats_pid_below_one_count(triangle):
    pd, pid, bsc = (_j1(triangle[c]) for c in ("pd", "pid", "bsc"))
    assert pd["max_error_deg"] > 0.8 * 0.1  # stuck for most of the ±0.1° stroke
    assert bsc["rms_error_deg"] < COUNT_DEG
    assert pid["rms_error_deg"] > 4 * bsc["rms_error_deg"] and pid["max_error_deg"] > 4 * bsc["max_error_deg"]
    # BSC compensates friction at the reversals at once; PID needs its integral to wind up first.
    assert max(bsc["recovery_times_s"]) < 0.1 < max(pid["recovery_times_s"])
    # The papers' measure, how long friction holds the joint behind its reference at a reversal: BSC frees it
    # before PID's integral does, PD not at all (measured on 20 s: BSC 0.09-0.10 s, PID 0.33-0.64 s, PD the
    # whole half period; BSC 2000 §3: about 50 ms and 2.5 s).
    assert max(bsc["breakaway_delay_s"]) < min(pid["breakaway_delay_s"]) < max(pid["breakaway_delay_s"]) < 1.0
    assert min(pd["breakaway_delay_s"]) > 1.0
    for m in triangle.values():
        assert not m["saturation"]["saturated"]["any"]


@pytest.mark.slow
def test_bsc_keeps_its_accuracy_with_friction_doubled_and_with_a_payload(triangle):
    doubled = RunTracking(
        ElectricTracking(task="triangle", controller="bsc", duration=10.0, station=_station_with(friction_scale=2.0))
    ).metrics
    assert _j1(doubled)["rms_error_deg"] < COUNT_DEG
    assert _j1(doubled)["max_error_deg"] < 2 * _j1(triangle["bsc"])["max_error_deg"] + COUNT_DEG
    payload = RunTracking(ElectricTracking(task="payload", controller="bsc", duration=10.0)).metrics
    j2 = payload["joints"]["2"]
    assert j2["rms_error_deg"] < j2["encoder_count_deg"]


def _station_with(**fields):
    s = copy.deepcopy(ElectricTracking().station)
    for k, v in fields.items():
        setattr(s, k, v)
    return s


@pytest.mark.slow
def test_linearized_bsc_limit_is_confirmed_by_simulation(tmp_path):
    s = ElectricTracking(task="triangle", controller="bsc")
    result = ConfirmIntegralGainLimit(s, "bsc", tmp_path, factors=(0.975, 1.025))
    assert [c.detail["status"] for c in result.checks] == ["ok", "unstable"] and result.agree
    # The bare torque loop's closed form bounds it: K_I h α < 1 + e^{-bh/J} with α the link's share
    # of joint 1's inertia (reflected rotor excluded from what the base sensor sees).
    assert 0.5 / s.control_period < IntegralGainLimit(s, "bsc")[0] < 2.0 / s.control_period / 0.7


@pytest.mark.parametrize("ki_factor", [0.035, 0.3])
def test_the_pids_breakaway_after_a_reversal_is_the_closed_form(ki_factor):
    """BSC 2000 §3.3's PID recovery: where the ±0.1° triangle reverses, joint 1 sticks, and breaks away when the PID
    has added Kp v t + Ki v t²/2 + Kd v to the torque that held it sliding, the friction's change from its sliding
    level one way to its breakaway level the other (``PidBreakawayTime``, with the levels of the PUMA's friction
    file at the reference's speed, formed by ``FrictionConfig.sliding_torque``). Against the simulated joint with
    exact encoders and no sensor noise (the closed form has neither), at the second reversal (the first follows a
    start from rest): the time until it has moved 60 µrad the new way, past the give of its presliding spring
    (2 x 20 µrad). At Ki = 0.035 Kp·Kd/J it is the paper's 2.5 s; at the rule's 0.897, 0.54 s. 10 %: the closed
    form leaves out the link's inertia, the presliding give before the break and the 300 Hz loop's hold
    (measured: 4-7 % later)."""
    s = ElectricTracking(task="triangle", controller="pid", duration=12.5, pid_ki_factor=ki_factor)
    s.encoder_resolution, s.sensor_noise = [0.0] * 6, [0.0] * 6
    run = RunTracking(s)
    t, x = run.logs["joint_state"]
    _, ref = run.logs["reference"]
    reversals = t[1:][np.diff(np.sign(ref[6])) != 0]
    a = reversals[1]
    direction = float(np.sign(ref[6][np.searchsorted(t, a + 0.5)]))
    v = float(np.max(np.abs(ref[6])))
    friction = LoadFrictionConfig("puma560")
    breakaway = friction.breakaway_pos[0] if direction > 0 else friction.breakaway_neg[0]
    change = abs(friction.sliding_torque(np.full(6, -direction * v))[0]) + breakaway
    m = run.metrics
    expected = PidBreakawayTime(m["kp"][0], m["ki"][0], m["kd"][0], v, change)
    simulated = BreakawayDelay(t, np.degrees(x[0]), a, a + 5.0, direction, np.degrees(60e-6))
    assert simulated == pytest.approx(expected, rel=0.10)


def test_torque_tracking_against_friction_larger_than_the_command():
    runs = RunControllers(ElectricTracking(task="torque", duration=4.0))
    open_loop, bsc = runs["open"].metrics["torque"], runs["bsc"].metrics["torque"]
    # Open loop the motor's ±3 N·m never breaks the joint free: the link receives nothing.
    assert open_loop["rms_error_Nm"] > 0.5 * 3.0 / np.sqrt(3)
    assert bsc["rms_error_Nm"] < 0.1 * 3.0
    assert bsc["peak_motor_torque_joint_side_Nm"] > 3.0 + min(bsc["joint1_breakaway_Nm"])
    assert max(bsc["recovery_times_s"]) < 0.05


def test_circle_pid_error_several_times_bsc():
    base = ElectricTracking(task="circle", duration=5.0, period_s=5.0, bsc_ki=580.0, pid_ki_factor=0.9)
    runs = RunControllers(base, ("pid", "bsc"))
    assert runs["pid"].metrics["circle"]["max_error_um"] > 3 * runs["bsc"].metrics["circle"]["max_error_um"]


def test_bad_input_is_named():
    with pytest.raises(ConfigError, match="controller"):
        ElectricTracking(task="triangle", controller="open").validate()
    with pytest.raises(ConfigError, match="station.arm: 'titan2' has hydraulic drives"):
        ElectricTracking(station=_station_with(arm="titan2", q0=[0.0] * 6)).validate()
    with pytest.raises(ConfigError, match="plant_substeps"):
        ElectricTracking(plant_substeps=0).validate()
    assert ControllersFor("torque") == ("open", "bsc")


def test_quantized_encoder_counts_and_differentiates():
    d = np.radians(COUNT_DEG)
    enc = QuantizedEncoder([d], 1 / 300, velocity_cutoff_hz=10.0)
    ctx = enc.CreateDefaultContext()
    enc.SetAtRest(ctx, [0.0])
    enc.get_input_port().FixValue(ctx, [0.6 * d, 0.0])
    q_m, v_m = enc.get_output_port().Eval(ctx)
    assert q_m == pytest.approx(d)  # rounds to the nearest count
    a = 1 - np.exp(-2 * np.pi * 10.0 / 300)
    assert v_m == pytest.approx(a * d * 300)  # one count in one tick, through the first-order filter


def test_sensor_noise_is_repeatable_with_the_stated_std():
    sigma = [0.02] * 3 + [0.1] * 3
    a, b = SixAxisSensorNoise(sigma, 1 / 300, seed=4), SixAxisSensorNoise(sigma, 1 / 300, seed=4)
    samples = np.array([a.noise_at(k / 300) for k in range(20000)])
    np.testing.assert_array_equal(samples[:50], [b.noise_at(k / 300) for k in range(50)])
    np.testing.assert_allclose(samples.std(axis=0), sigma, rtol=0.03)
    assert np.max(np.abs(samples.mean(axis=0)) / sigma) < 0.03


def test_bsc_loop_anti_windup_holds_the_command_at_the_limit():
    loop = BSCTorqueLoop([300.0], [10.0], 1 / 300, feedforward=True, torque_limit=[5.0])
    ctx = loop.CreateDefaultContext()
    loop.GetInputPort("desired_torque").FixValue(ctx, [2.0])
    loop.GetInputPort("estimated_torque").FixValue(ctx, [0.0])  # stuck: the torque never arrives
    for _ in range(100):
        ctx.SetDiscreteState(loop.EvalUniquePeriodicDiscreteUpdate(ctx))
    assert loop.GetOutputPort("motor_torque_command").Eval(ctx)[0] == pytest.approx(5.0 / 10.0)
    assert loop.GetOutputPort("saturated").Eval(ctx)[0] == 1.0
    # The integral stopped at limit - τ_d: it unwinds at once when the torque arrives.
    assert ctx.get_discrete_state(loop.integral_state_index()).value()[0] == pytest.approx(3.0)


@pytest.mark.slow
def test_the_bsc_gain_limit_is_the_sampling_on_rigid_gears_and_the_gear_mode_on_elastic_ones():
    """The papers raised K_I to the onset of structural oscillation. On rigid gears the sampled loop's limit
    is the sampling's: its unstable pole sits at 150 Hz, Nyquist at 300 Hz (a 100x stiffer six-axis base gave
    788 against 784 1/s). With the gears elastic the limit drops tenfold and the pole moves to the joint's
    two-mass mode, sqrt(K (1/J_link + 1/J_rotor)) / 2π from K, the link inertia about joint 1 and the
    reflected rotor (closed form; 5 %: it leaves out the PD loop, the gear damping and the other links'
    coupling; measured 1.5 %)."""
    rigid = ElectricTracking(task="triangle", controller="bsc")
    assert LimitPole(rigid, "bsc")["frequency_hz"] == pytest.approx(150.0, abs=0.5)
    elastic = copy.deepcopy(rigid)
    elastic.station.elastic_joints.enabled = True
    pole = LimitPole(elastic, "bsc")
    K = ElasticJointConfig().resolved("puma560")[0][0]
    joint = arm_spec("puma560").joints[0]
    J_rotor = joint.gear_ratio**2 * joint.rotor_inertia
    model = ArmModel("puma560")
    model.set_q(elastic.station.q0)
    J_link = model.plant.CalcMassMatrix(model.context)[0, 0] - J_rotor  # the model's M carries the rotor
    f_gear = np.sqrt(K * (1 / J_link + 1 / J_rotor)) / (2 * np.pi)
    assert pole["magnitude"] > 1 and pole["frequency_hz"] == pytest.approx(f_gear, rel=0.05)
    assert IntegralGainLimit(elastic, "bsc")[0] < 0.2 * IntegralGainLimit(rigid, "bsc")[0]
