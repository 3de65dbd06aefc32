"""The Titan II's tracking loops (BSC 2000 §4): the hydraulic P servo against its flow balance, the gain rule's
limit against simulation, and the CLI's refusals.

The tables themselves (seconds to minutes per run) are ``basesense track --arm titan2 --task ...``.
"""

import copy

import numpy as np
import pytest

from basesense.diagrams.analysis.divergence import DivergenceError
from basesense.diagrams.cli import main
from basesense.diagrams.scenarios.titan2_tracking import (
    GAIN_RULE,
    CircleJointPath,
    CirclePlane,
    ControllerModel,
    HydraulicTracking,
    LinearKpLimit,
    OscillationAmplitude,
    RestHolding,
    RunTitan2Tracking,
    SimulateTitan2,
)


def _linear(s: HydraulicTracking) -> HydraulicTracking:
    """Friction, quantization and noise off: the loop the closed forms and the linearization describe."""
    s = copy.deepcopy(s)
    s.station.friction_enabled = False
    s.encoder_resolution = [0.0] * 6
    s.sensor_noise = [0.0] * 6
    return s


@pytest.mark.parametrize("controller", ["p", "pi"])
def test_the_p_servo_follows_a_ramp_with_the_flow_balance_error(controller):
    """A flow valve under P control (the plain-P reference, and PI with no integral gain): at a steady ramp the valve
    passes the piston's flow D q̇ plus the leakage of the pressure change the pose needs, K_q (Kp e / S + u₀) =
    D q̇ + C P, so e = S (D q̇ + C Δg / D) / (K_q Kp). Checked mid-ramp on joint 3 (after 6 time constants 1/Kv of
    the servo); 2 %: the oil's compression flow (V / 4β) Ṗ and the link's inertia, both below 1 % at this speed."""
    kv = 20.0
    ki = 0.0 if controller == "pi" else None  # plain P takes no integral gain
    s = _linear(HydraulicTracking(task="triangle", controller=controller, kp=kv * 610.0, ki=ki, duration=2.2))
    logs, handles = SimulateTitan2(s)
    assert handles.bsc_loop is None and not np.any(handles.ki)
    t, x = logs["joint_state"]
    _, ref = logs["reference"]
    k = int(np.searchsorted(t, 2.0))
    hyd = s.hydraulic_config()
    D, Kq, C = hyd.displacement[2], hyd.valve_gain[2], hyd.leakage[2]
    S = RestHolding(s)["rated_torque"][2]
    model = ControllerModel(s)
    dg = model.inverse_dynamics(x[:6, k])[1][2] - model.inverse_dynamics(np.asarray(s.station.q0))[1][2]
    expected = S * (D * ref[8, k] + C * dg / D) / (Kq * kv * S)
    assert ref[8, k] > 0.01  # the 1.5 deg / 2.5 s ramp [rad/s]
    assert ref[2, k] - x[2, k] == pytest.approx(expected, rel=0.02)


def test_the_rules_p_limit_is_where_the_simulated_arm_starts_to_oscillate():
    """The linearization's Kp limit against the nonlinear simulation (friction and quantization off): a kicked joint 3
    settles at the rule's 75 % and oscillates with growing amplitude 20 % above the limit."""
    s = _linear(HydraulicTracking(task="triangle", controller="pi"))
    limit = LinearKpLimit(s, rel_tol=0.02)[2]
    assert 20.0 < limit / RestHolding(s)["rated_torque"][2] < 200.0  # a velocity gain [1/s] of a hydraulic servo
    run = copy.deepcopy(s)
    run.reference, run.kick, run.duration, run.ki = "hold", 0.01, 1.5, 0.0
    run.kp = GAIN_RULE * limit
    SimulateTitan2(run)  # settles: no DivergenceError
    run.kp = 1.2 * limit
    with pytest.raises(DivergenceError, match="grows"):
        SimulateTitan2(run)


def test_bsc_holds_joint_3_against_seal_friction_better_than_plain_p():
    """A short BSC run of the 0.5 deg triangle (6 counts) at the rule's gains (recorded from ``basesense track --arm
    titan2``, whose search takes minutes) against plain P at the same Kp, the loop without its torque integral: the
    seal's 36.6 N·m Coulomb friction holds the P-controlled joint at every reversal until the valve's pressure beats
    it, which the torque loop removes. BSC's RMS error must come out below two thirds of plain P's (measured 0.020°
    against 0.044°; with the torque integral removed the two runs are the same, ratio 1); both stay within two
    encoder counts, and the valve never saturates."""
    runs = {
        c: RunTitan2Tracking(
            HydraulicTracking(task="small_triangle", controller=c, duration=3.0, kp=30656.0, **extra)
        ).metrics
        for c, extra in (("bsc", {"bsc_ki": 2660.0}), ("p", {}))
    }
    bsc, p = runs["bsc"]["joints"]["3"], runs["p"]["joints"]["3"]
    assert bsc["rms_error_deg"] < 2 / 3 * p["rms_error_deg"]
    for m in runs.values():
        j3 = m["joints"]["3"]
        assert j3["max_error_deg"] < 2 * j3["encoder_count_deg"]
        assert not m["valve_saturated"]["any"]
        # Read through the resolver (the tables' first figure, the paper's measurement), each sample is off the
        # true angle by less than one count: the two max errors differ by at most that.
        assert abs(j3["encoder_max_error_deg"] - j3["max_error_deg"]) <= j3["encoder_count_deg"]


def test_the_oscillation_measure_reads_a_hunt_and_ignores_the_reference():
    """The onset criterion's measure: a 5 Hz, 0.1 deg oscillation reads 0.1 deg times the filter's closed-form gain
    r⁴ / (1 + r⁴) at r = 5 / 2 (to 1 %: the record's ends); a 1.5 deg, 0.1 Hz triangle with a corner in the window
    reads under 2 % of its amplitude (the corner's transient)."""
    t = np.arange(0.0, 8.0, 1 / 300)
    r = 5.0 / 2.0
    assert OscillationAmplitude(t, 0.1 * np.sin(2 * np.pi * 5.0 * t)) == pytest.approx(
        0.1 * r**4 / (1 + r**4), rel=0.01
    )
    tri = 1.5 * (2 / np.pi) * np.arcsin(np.sin(2 * np.pi * 0.1 * t))
    assert OscillationAmplitude(t, tri) < 0.02 * 1.5


def test_the_circle_is_traced_by_joints_2_and_3_in_their_plane():
    """The circle task's joint path through the model's own kinematics: every point 15 mm from the centre (1e-9 m,
    Newton's tolerance), in the plane normal to the joint-2 axis, with joints 1 and 4-6 still."""
    s = HydraulicTracking(task="circle")
    t = np.linspace(0.0, s.task_duration(), 9)
    Q = CircleJointPath(s, t)
    p0, e1, e2 = CirclePlane(s)
    centre = p0 - s.circle_radius * e1
    model = ControllerModel(s)
    normal = np.cross(e1, e2)
    for q in Q.T:
        model.set_q(q)
        d = model.p_BoEo() - centre
        assert np.linalg.norm(d) == pytest.approx(0.015, abs=1e-9)
        assert abs(d @ normal) < 1e-9
    assert np.allclose(Q[[0, 3, 4, 5]], np.asarray(s.station.q0)[[0, 3, 4, 5], None])
    assert np.ptp(Q[1]) > 1e-3 and np.ptp(Q[2]) > 1e-3


@pytest.mark.parametrize(
    "argv, message",
    [
        (["track", "--arm", "titan2", "--task", "torque"], "--task"),
        (["track", "--arm", "titan2", "--controller", "pid"], "--controller"),
        (["track", "--task", "small_triangle"], "--task"),
        (["track", "--controller", "pi"], "--controller"),
        (["track", "--arm", "titan2", "--set", "family.circle_rpm=-1"], "family.circle_rpm: must be > 0"),
        (["track", "--arm", "titan2", "--set", "family=electric"], "family: ElectricFamily is the electric family's"),
    ],
)
def test_track_refuses_the_other_arms_tasks_and_bad_fields(argv, message, tmp_path, capsys):
    """Exit 2, one line naming the option or field, before any simulation and before --out is made."""
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1, err
    assert not (tmp_path / "o").exists()


def test_the_payload_task_hangs_its_210_N_on_the_tool_of_the_plant_and_of_the_controllers_model():
    """The payload path of Fig. 13: joint 3's holding torque at q0 rises by the weight's moment about its axis,
    -a · ((p_cm − o₃) × F) with F = (0, 0, −210 N) at the tool's COM (``tool.p_TcpToolcm`` from the TCP), formed by
    hand from the joint's axis and origin and the TCP's pose of the unloaded model; both in the plant the task
    builds (its gravity forces at q0) and in the controller's model, which is told of the payload. 1e-9 N·m: rounding
    of the kinematics."""
    from basesense.plants.station import MakeStation
    from basesense.systems.arm_model import ArmModel

    triangle, payload = HydraulicTracking(task="triangle"), HydraulicTracking(task="payload")
    q0 = np.asarray(payload.station.q0, float)

    def plant_holding_torque(s: HydraulicTracking) -> float:
        station = MakeStation(s.plant_config())
        plant = station.plant
        ctx = plant.CreateDefaultContext()
        plant.SetPositions(ctx, station.arm_instance, q0)
        return -plant.GetVelocitiesFromArray(station.arm_instance, plant.CalcGravityGeneralizedForces(ctx))[2]

    model = ArmModel("titan2")
    model.set_q(q0)
    axis, origin = model.joint_axis_W(3)
    X_WT = model.plant.CalcRelativeTransform(model.context, model.plant.world_frame(), model.tcp)
    p_cm = X_WT @ np.asarray(payload.plant_config().tool.p_TcpToolcm, float)
    expected = -axis @ np.cross(p_cm - origin, [0.0, 0.0, -payload.payload_force])
    assert abs(expected) > 10.0  # N·m: the weight has a lever about joint 3 at q0
    plant_rise = plant_holding_torque(payload) - plant_holding_torque(triangle)
    assert plant_rise == pytest.approx(expected, abs=1e-9)
    model_rise = (
        ControllerModel(payload).inverse_dynamics(q0)[1][2] - ControllerModel(triangle).inverse_dynamics(q0)[1][2]
    )
    assert model_rise == pytest.approx(expected, abs=1e-9)
