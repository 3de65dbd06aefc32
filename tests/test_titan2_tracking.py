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
    ONSET_CUTOFF_HZ,
    ONSET_DURATION,
    ONSET_REL_TOL,
    RECORDED_RULE_GAINS,
    TITAN2_ENCODER_RESOLUTION,
    CircleJointPath,
    CirclePlane,
    CircleStaticStandOff,
    CircleTcpPath,
    ControllerModel,
    HydraulicTracking,
    JointHuntCounts,
    LinearKpLimit,
    OscillationAmplitude,
    PlantModel,
    RestHolding,
    RunTitan2Tracking,
    SimulateTitan2,
    TuningScenario,
    VelocityReversals,
    _onset,
)
from basesense.diagrams.scenarios.tracking_loop import TcpError
from basesense.plants.friction import LoadFrictionConfig
from basesense.plants.hydraulic_actuator import TITAN2_SEAL_PRESSURE_FRICTION
from basesense.plants.titan2_structure import Titan2Structure
from basesense.plants.validation import ConfigError
from basesense.systems.arm_model import ArmModel


def _linear(s: HydraulicTracking) -> HydraulicTracking:
    """Friction, quantization and noise off: the loop the closed forms and the linearization describe."""
    s = copy.deepcopy(s)
    s.station.friction_enabled = False
    s.encoder_resolution = [0.0] * 6
    s.sensor_noise = [0.0] * 6
    return s


@pytest.mark.parametrize("controller", ["p", "pi"])
def test_the_p_servo_follows_a_ramp_with_the_flow_balance_error(controller):
    """A servo valve under P control (the plain-P reference, and PI with no integral gain): at a steady ramp the
    valve passes the piston's flow D q̇ plus the leakage C P at the pressure P the pose needs, through its metering
    edge's square root: K_q (Kp e / S + u₀) √(1 − sign(u) P / P_s) = D q̇ + C P, u₀ the trimmed null. Checked on
    joint 3 near the ramp's end (6 time constants 1/Kv of the servo); 2 %: the oil's compression flow (V / 4β) Ṗ,
    the link's inertia, the spool's 1.6 ms lag, each below 1 % at this speed."""
    kv = 2.5  # [1/s], below the oil column's limit (about 4.9)
    ki = 0.0 if controller == "pi" else None  # plain P takes no integral gain
    s = _linear(HydraulicTracking(task="triangle", controller=controller, kp=kv * 610.0, ki=ki, duration=2.45))
    logs, handles = SimulateTitan2(s)
    assert handles.bsc_loop is None and not np.any(handles.ki)
    t, x = logs["joint_state"]
    _, ref = logs["reference"]
    k = int(np.searchsorted(t, 2.4))
    hyd = s.hydraulic_config()
    D, Kq, C, Ps = hyd.displacement[2], hyd.valve_gain[2], hyd.leakage[2], hyd.supply_pressure
    rest = RestHolding(s)
    S, u0 = rest["rated_torque"][2], rest["null_opening"][2]
    model = PlantModel(s)
    P = model.inverse_dynamics(x[:6, k])[1][2] / D  # the pressure that holds the pose (quasi-static)
    flow = D * ref[8, k] + C * P
    expected = S / (kv * S) * (flow / (Kq * np.sqrt(1 - np.sign(flow) * P / Ps)) - u0)
    assert ref[8, k] > 0.01  # the 1.5 deg / 2.5 s ramp [rad/s]
    assert ref[2, k] - x[2, k] == pytest.approx(expected, rel=0.02)


def _continuous_p_limit(s: HydraulicTracking) -> tuple[float, float]:
    """Joint 3's velocity-gain limit [1/s] of the whole arm's continuous linear model at the rest, and the frequency
    [Hz] of the mode that loses stability there: M(q0) and the gravity stiffness from the arm's model, per joint the
    oil spring with the leakage and the orifice's slope at the trimmed null, the seals' viscous friction, the spool's
    first-order lag, the P servos (joint 3 at K_v, the others at ``hold_kv``). With ``s.station.elastic_joints``
    enabled (the structure), each joint's actuator side θ (inertia B, the oil's piston, read by the resolver and
    servoed) drives the link q (M(q0), gravity, the seals) through the spring K and damper D. Formed with numpy, not
    the diagram."""
    hyd, rest = s.hydraulic_config(), RestHolding(s)
    q0 = np.asarray(s.station.q0, float)
    model = ArmModel("titan2")
    model.set_q(q0)
    M = model.plant.CalcMassMatrix(model.context)[-6:, -6:]
    g = lambda q: model.inverse_dynamics(q)[1]  # noqa: E731
    Kg = np.column_stack([(g(q0 + 1e-6 * e) - g(q0 - 1e-6 * e)) / 2e-6 for e in np.eye(6)])
    b = np.asarray(LoadFrictionConfig("titan2").viscous)
    D, Kq, C = (np.asarray(v, float) for v in (hyd.displacement, hyd.valve_gain, hyd.leakage))
    c, Ps = 4 * hyd.bulk_modulus / np.asarray(hyd.volume, float), hyd.supply_pressure
    P0, u0 = rest["pressure"], rest["null_opening"]
    r0 = np.sqrt(1 - np.sign(u0) * P0 / Ps)
    kc = Kq * np.abs(u0) / (2 * Ps * r0)
    ws, Mi, Z, eye = 2 * np.pi * hyd.spool_bandwidth, np.linalg.inv(M), np.zeros((6, 6)), np.eye(6)
    structure = s.station.elastic_joints
    if structure.enabled:
        Ks, Ds = (np.diag(v) for v in structure.resolved("titan2"))
        Bi = np.diag(1 / np.asarray(structure.motor_inertia, float))

    def eigenvalues(kv3: float) -> np.ndarray:
        kv = np.full(6, s.hold_kv)
        kv[2] = kv3
        servo, oil = [-np.diag(ws * kv), -ws * eye], [-np.diag(c * (C + kc)), np.diag(c * Kq * r0)]
        if not structure.enabled:  # x = [q, q̇, P, spool]
            A = [
                [Z, eye, Z, Z],
                [-Mi @ Kg, -Mi @ np.diag(b), Mi @ np.diag(D), Z],
                [Z, -np.diag(c * D), *oil],
                [servo[0], Z, Z, servo[1]],
            ]
        else:  # x = [θ, q, θ̇, q̇, P, spool]
            A = [
                [Z, Z, eye, Z, Z, Z],
                [Z, Z, Z, eye, Z, Z],
                [-Bi @ Ks, Bi @ Ks, -Bi @ Ds, Bi @ Ds, Bi @ np.diag(D), Z],
                [Mi @ Ks, -Mi @ (Kg + Ks), Mi @ Ds, -Mi @ (np.diag(b) + Ds), Z, Z],
                [Z, Z, -np.diag(c * D), Z, *oil],
                [servo[0], Z, Z, Z, Z, servo[1]],
            ]
        return np.linalg.eigvals(np.block(A))

    lo, hi = 0.5, 50.0
    for _ in range(50):
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if np.max(eigenvalues(mid).real) < 0 else (lo, mid)
    ev = eigenvalues(hi)
    return lo, float(abs(ev[np.argmax(ev.real)].imag) / (2 * np.pi))


def test_the_rules_p_limit_is_the_oil_columns_and_where_the_simulated_arm_starts_to_oscillate():
    """The linearization's Kp limit against an independent linear model and against simulation (friction and
    quantization off). A flow servo on lightly damped oil columns loses stability where one of the arm's coupled
    oil-column modes does (here joints 2 and 3 together, 7.2 Hz: not joint 3's own 11.7 Hz on M_33); the whole
    arm's continuous linear model (``_continuous_p_limit``) puts it at K_v = 7.98 1/s. To 3 %: the diagram samples
    the controller at 300 Hz, whose hold and one-period delay cost 1 % here (measured 7.91), and its bisection
    stops at 2 %. The pressure's step alternating with the plant's is what holds it there: the earlier
    forward-Euler coupling read 4.92 at the 417 µs plant step (``bench_titan2 --part plant_step``). The fitted
    valve's ζ = 0.3 put it at 67 1/s. A kicked joint 3 settles at the rule's 75 % and oscillates with growing
    amplitude 20 % above the limit."""
    s = _linear(HydraulicTracking(task="triangle", controller="pi"))
    limit = LinearKpLimit(s, rel_tol=0.02)[2]
    S = RestHolding(s)["rated_torque"][2]
    expected, hz = _continuous_p_limit(s)
    assert hz == pytest.approx(7.2, abs=0.1)
    assert limit / S == pytest.approx(expected, rel=0.03)
    run = copy.deepcopy(s)
    run.reference, run.kick, run.duration, run.ki = "hold", 0.01, 3.0, 0.0
    run.kp = GAIN_RULE * limit
    SimulateTitan2(run)  # settles: no DivergenceError
    run.kp = 1.2 * limit
    with pytest.raises(DivergenceError, match="grows"):
        SimulateTitan2(run)


def test_with_the_structure_the_p_limit_is_the_continuous_models_and_the_oil_column_still_sets_it():
    """The structure (``Titan2Structure``: 10 mm sag under the rated load, joint 3's locked-actuator mode at 22 Hz)
    in the same comparison: the sampled loop's Kp limit against the continuous model with the elastic joints
    (``_continuous_p_limit``: K_v 9.69 1/s, the mode that goes unstable still the oil columns' at 6.3 Hz, not the
    structure's). The resolver and the actuator sit on the actuator side, so the structure raises the limit above
    the rigid arm's 7.98 rather than lowering it. To 7 %: the elastic joints' step is first order in the plant step
    (measured 10.13 at 8 plant steps a period, 9.82 at 16), and the bisection stops at 2 %. The elastic joints' old
    split step, a damper to ground of K h, read 77.5 here."""
    rigid = _linear(HydraulicTracking(task="triangle", controller="pi"))
    s = copy.deepcopy(rigid)
    s.station.elastic_joints = Titan2Structure()
    expected, hz = _continuous_p_limit(s)
    assert hz == pytest.approx(6.3, abs=0.1)
    assert expected > 1.15 * _continuous_p_limit(rigid)[0]
    assert LinearKpLimit(s, rel_tol=0.02)[2] / RestHolding(s)["rated_torque"][2] == pytest.approx(expected, rel=0.07)


def test_bsc_holds_joint_3_against_seal_friction_better_than_plain_p():
    """The first 4 s of the 1.5 deg triangle (Table 2's task: the ramp up and the first reversal) at the rule's
    gains (``RECORDED_RULE_GAINS``, from ``basesense track --arm titan2``, whose search takes minutes) against plain P
    at the same Kp, the loop without its torque integral. At the velocity gain the oil column allows (5.9 1/s) the
    P servo trails the ramp by its flow balance, v / K_v ≈ 0.10 deg, and the seal's friction holds it at the
    reversal; BSC's torque loop removes both. BSC's RMS error must come out below two thirds of plain P's (measured
    0.044 against 0.114 deg; with the torque integral removed the two runs are the same, ratio 1), plain P's above
    the following error's two thirds; the valve never saturates."""
    g = RECORDED_RULE_GAINS["triangle"]
    runs = {
        c: RunTitan2Tracking(
            HydraulicTracking(task="triangle", controller=c, duration=4.0, kp=g["kp"], **extra)
        ).metrics
        for c, extra in (("bsc", {"bsc_ki": g["bsc_ki"]}), ("p", {}))
    }
    bsc, p = runs["bsc"]["joints"]["3"], runs["p"]["joints"]["3"]
    assert bsc["rms_error_deg"] < 2 / 3 * p["rms_error_deg"]
    following = 0.6 / (g["kp"] / RestHolding(HydraulicTracking(task="triangle"))["rated_torque"][2])  # [deg]
    assert p["rms_error_deg"] > 2 / 3 * following
    for m in runs.values():
        j3 = m["joints"]["3"]
        assert not m["valve_saturated"]["any"]
        # Read through the resolver (the tables' first figure, the paper's measurement), each sample is off the
        # true angle by less than one count: the two max errors differ by at most that.
        assert abs(j3["encoder_max_error_deg"] - j3["max_error_deg"]) <= j3["encoder_count_deg"]


def test_the_oscillation_measure_reads_a_hunt_and_ignores_the_reference():
    """The onset criterion's measure. A 1.2 Hz, 0.1 deg oscillation (the circle's PI hunt) reads 0.1 deg times the
    filter's closed-form gain r⁴ / (1 + r⁴) at r = 1.2 / 0.5 (to 1 %: the record's ends). A first-order loop's error
    on the 1.5 deg triangle (ė = v_ref − K_v e, stepped exactly) at K_v = 2.5 1/s, the slowest loop the rule gives
    (the circle's), reads under 0.2 counts beyond the reversals' windows: the loop's response to a reversal is not a
    hunt. Measured without the windows it reads over one count (a false onset). The same error with a one-count,
    1.1 Hz hunt on it (BSC's at 13.5 1/s) reads that hunt within the filter's gain and 0.2 counts. A run's joint
    (``JointHuntCounts``, what the search reads) finds the windows from its reference's speed."""
    dt = 1 / 300
    t = np.arange(0.0, ONSET_DURATION, dt)
    r = 1.2 / ONSET_CUTOFF_HZ
    assert OscillationAmplitude(t, 0.1 * np.sin(2 * np.pi * 1.2 * t)) == pytest.approx(
        0.1 * r**4 / (1 + r**4), rel=0.01
    )
    tri = 1.5 * (2 / np.pi) * np.arcsin(np.sin(2 * np.pi * 0.1 * t))  # [deg]
    v = np.where(np.cos(2 * np.pi * 0.1 * t) >= 0, 1.0, -1.0) * 4 * 1.5 * 0.1  # its speed [deg/s]
    reversals = VelocityReversals(t, v)
    kv, count = 2.5, np.degrees(TITAN2_ENCODER_RESOLUTION)
    decay = np.exp(-kv * dt)
    e = np.zeros_like(t)
    for k in range(1, t.size):
        e[k] = decay * e[k - 1] + (1 - decay) * v[k - 1] / kv
    assert OscillationAmplitude(t, e, reversals) / count < 0.2
    assert OscillationAmplitude(t, e) / count > 1.0
    assert OscillationAmplitude(t, tri, reversals) < 0.02 * 1.5  # the reference itself: its corners' tails
    hunt = count * np.sin(2 * np.pi * 1.1 * t)
    r = 1.1 / ONSET_CUTOFF_HZ
    assert OscillationAmplitude(t, e + hunt, reversals) / count == pytest.approx(r**4 / (1 + r**4), abs=0.2)
    # A run's logs [rad] read through JointHuntCounts, which finds the reversals from the reference's speed itself:
    # the loop without its hunt stays quiet there too.
    x, ref = np.zeros((12, t.size)), np.zeros((12, t.size))
    ref[2], ref[8], x[2] = np.radians(tri), np.radians(v), np.radians(tri - e)
    logs = {"joint_state": (t, x), "reference": (t, ref)}
    assert JointHuntCounts(HydraulicTracking(task="triangle"), logs, 2) < 0.2


def test_the_onset_search_finds_where_oscillation_starts_and_refuses_a_bottom_that_oscillates():
    """The rule's search for the onset (``_onset``, bisection on log of the gain's fraction of the linear limit)
    against arms whose onset is known: quiet below f* = 0.3 and oscillating above, it returns f* to its stated
    ONSET_REL_TOL (ratio of the last bracket); an arm quiet up to the linear limit gives the linear limit; one that
    oscillates at the bottom of the search is refused by the gain's name (its onset is below what was searched). Each
    simulated point costs a 20 s run, so the search is also checked to take no more points than its bracket
    needs."""
    calls = []

    def arm(f_star):
        def oscillates(f):
            calls.append(f)
            return f > f_star

        return oscillates

    f = _onset(arm(0.3), 0.05, 1.0, "kp")
    assert 1 / (1 + ONSET_REL_TOL) <= f / 0.3 <= 1 + ONSET_REL_TOL
    assert len(calls) <= 2 + int(np.ceil(np.log2(np.log(1.0 / 0.05) / np.log(1 + ONSET_REL_TOL))))
    assert _onset(arm(2.0), 0.05, 1.0, "kp") == 1.0
    with pytest.raises(ConfigError, match="bsc_ki"):
        _onset(arm(0.01), 0.05, 1.0, "bsc_ki")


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


def test_on_the_circle_bsc_based_p_stands_off_by_what_eq_23_reads_over_kp():
    """BSC-based P has no position integral: on the circle each moved joint stands off by τ_d / Kp with τ_d = Δτ̂,
    the torque change eq. 23 reads off the base wrench (``CircleStaticStandOff``, from the controller's model alone,
    statics). The first 30 s of the circle (friction, quantization and noise off; Kp 2.5 S₃ on joints 2 and 3, K_I
    5 1/s) against it, the TCP error from the plant's true angles: within 15 % over the last 10 s, where the
    stand-off grows from 0.1 to 0.4 mm. The loop lags that growth (1/K_v of 0.4-0.8 s at ~0.04 mm/s: 5-8 % low;
    measured 4-10 %). The tables' circle figure for BSC (6.9x the paper's) is this stand-off."""
    s = _linear(HydraulicTracking(task="circle", controller="bsc", duration=30.0, bsc_ki=5.0))
    s.kp = 2.5 * RestHolding(s)["rated_torque"][2]
    t, x = RunTitan2Tracking(s).logs["joint_state"]
    _, err = TcpError(ControllerModel(s), x, CircleTcpPath(s, t))
    kp = np.zeros(6)
    kp[s.moved_joints()] = s.kp
    at = np.linspace(20.0, 30.0, 6)
    predicted = CircleStaticStandOff(s, kp, at)[0]
    assert predicted[-1] > 3 * predicted[0] > 0.2  # [mm]: a growing stand-off, well above the loop's noise
    assert np.interp(at, t, err * 1e3) == pytest.approx(predicted, rel=0.15)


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


def test_the_payload_task_hangs_its_210_N_on_the_plant_and_not_on_the_controller():
    """The payload path of Fig. 13: joint 3's holding torque at q0 rises by the weight's moment about its axis,
    -a · ((p_cm − o₃) × F) with F = (0, 0, −210 N) at the tool's COM (``tool.p_TcpToolcm`` from the TCP), formed by
    hand from the joint's axis and origin and the TCP's pose of the unloaded model: in the plant the task builds
    (its gravity forces at q0) and in the rest the actuators start from (``PlantModel``), not in the controller's
    model, nor in the gains (tuned on the unloaded arm, ``TuningScenario``): the paper's payload is a load the
    controller is not told about. The seals' friction rises by 2 % of the added holding torque. 1e-9 N·m: rounding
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
    rest_rise = RestHolding(payload)["gravity"][2] - RestHolding(triangle)["gravity"][2]
    assert rest_rise == pytest.approx(expected, abs=1e-9)
    model_rise = (
        ControllerModel(payload).inverse_dynamics(q0)[1][2] - ControllerModel(triangle).inverse_dynamics(q0)[1][2]
    )
    assert model_rise == 0.0
    assert TuningScenario(payload).payload_mass() == 0.0 and TuningScenario(triangle) is triangle
    # The seals' friction in use in each plant (the station's resolved friction, not the config's request).
    coulomb = {
        name: MakeStation(s.plant_config()).friction.coulomb_pos[2] for name, s in (("p", payload), ("t", triangle))
    }
    g0 = RestHolding(triangle)["gravity"][2]
    rise = TITAN2_SEAL_PRESSURE_FRICTION * (abs(g0 + expected) - abs(g0))
    assert coulomb["p"] - coulomb["t"] == pytest.approx(rise, abs=1e-9)


def test_the_rest_is_an_equilibrium_of_the_orifice_valves():
    """From the settled rest (the actuators at the holding pressure P₀, the spools at the trimmed null
    u₀ = C P₀ / (K_q √(1 − |P₀| / P_s)), which replaces the leak through the throttled metering edge), held by plain
    P with friction and noise off, no joint moves: within 1e-5 rad over 2 s (the settle's own residual). The trim
    of the linear law, C P₀ / K_q, would leave the valve short by the root's factor and let the held joints sag by
    Δu₀ S / Kp, about 3e-3 rad at the held joints' 1 1/s."""
    s = _linear(HydraulicTracking(task="triangle", controller="p", reference="hold", duration=2.0))
    logs, _ = SimulateTitan2(s)
    _, x = logs["joint_state"]
    q0 = np.asarray(s.station.q0, float)
    assert np.max(np.abs(x[:6] - q0[:, None])) < 1e-5


def test_a_held_servo_past_its_oil_columns_limit_is_named():
    """The held joints at 10 1/s, past the azimuth's oil-column limit (1-3 1/s): the loop at rest is unstable
    whatever joint 3's gain (spectral radius 1.0136 measured), and the rule's search says which field, not that its
    bracket failed."""
    with pytest.raises(ConfigError, match="hold_kv: the loop at rest is unstable"):
        LinearKpLimit(_linear(HydraulicTracking(task="triangle", controller="pi", hold_kv=10.0)), rel_tol=0.05)
