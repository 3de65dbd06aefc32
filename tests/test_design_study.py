"""The base-sensor design study: its figures against independent computations (the simulated bridges' noise, the
closed-form TCP compliance, statics), the notch in the online estimate against the base's ringing, the Pareto
front, a small study end to end, and bad design grids refused by name before anything is written."""

import csv

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource, LogVectorOutput, Sine

from basesense.diagrams.analysis.signals import LowPass
from basesense.diagrams.cli import main
from basesense.diagrams.scenarios.static import DEFAULT_GAINS
from basesense.diagrams.studies.design_study import DesignStudyConfig, ParetoFront, RunDesignStudy
from basesense.diagrams.studies.mount_design import MountDesignConfig, ScoreDesign, StretchedPose, TaskPose
from basesense.plants.applied_wrench import WrenchOnBody
from basesense.plants.mount_load_cells import LoadCellMountConfig
from basesense.plants.mount_modes import MountModes
from basesense.plants.mount_spoke_plate import SpokePlateMountConfig
from basesense.plants.station import MakeStation, StationConfig
from basesense.systems.arm_model import ArmModel
from basesense.systems.base_sensor_wrench_estimate import AddBaseSensorWrenchEstimate, BaseSensorWrenchEstimateConfig
from basesense.systems.base_sensors import SensorFor
from basesense.systems.joint_pd_controller import JointPdController
from basesense.systems.notch_filter import NotchFilterConfig, NotchResponse
from basesense.systems.strain_gauge_plate import PlateModelCalibration, StrainGaugePlate
from basesense.systems.wrench_sources import LoadCellSource, SpokePlateSource

H = 4e-4  # the stations' control period [s]
QUICK = {"insertion": False, "dynamic": False}  # the figures that need no simulation


def test_noise_floor_is_what_the_simulated_bridges_give():
    """The plate's bridges (Drake's StrainGaugePlate, seeded noise and the ADC) sampled 20 000 times at rest, read
    through the exact model calibration: the sample std of f_Bz and M_Bx matches the design's floor (its closed-form
    propagation of the channel's noise); 20 000 samples give the std to 0.5 % (1σ), so 3 %. The EE floor, after
    the library's first-order low-pass at 10 Hz, over the TCP height: ~500 independent samples in 8 s, 10 %."""
    config = MountDesignConfig(**QUICK)
    figures = ScoreDesign(config)
    gauges = SpokePlateSource().bridges
    b = DiagramBuilder()
    plate = b.AddSystem(StrainGaugePlate(gauges, H))
    rest = b.AddSystem(ConstantVectorSource(np.full(8, 1e-4)))
    b.Connect(rest.get_output_port(), plate.GetInputPort("gauge_strains"))
    log = LogVectorOutput(plate.GetOutputPort("bridge_voltages"), b, H)
    sim = Simulator(b.Build())
    sim.AdvanceTo(8.0)
    v = log.FindLog(sim.get_context()).data()[:, 1:]
    h = PlateModelCalibration(config.mount, gauges)["S_m"] @ v
    assert h[0].std() == pytest.approx(figures["noise_f_z_N"], rel=0.03)
    assert h[1].std() == pytest.approx(figures["noise_M_Nm"], rel=0.03)
    model = ArmModel("tx90l")  # the insertion's start pose (the tool's mass moves no frame)
    model.set_q(TaskPose(config)[0])
    height = model.p_BoEo()[2] - config.mount.p_BoBs_B()[2]
    filtered = LowPass(h[1:2], H, 1 / (2 * np.pi * config.noise_bandwidth_hz))[0, 2500:]
    assert filtered.std() / height == pytest.approx(figures["ee_force_floor_N"], rel=0.10)


def test_tcp_compliance_and_sag_from_the_mount_stiffness_by_hand():
    """A lateral force f at the TCP (at r from the elastic centre) loads the mount with (f, r × f); with a diagonal
    stiffness the TCP moves f (1/k_x + r_z²/k_ry + r_y²/k_rz) along x and f (1/k_y + r_z²/k_rx + r_x²/k_rz) along y
    (small angles). The sag at the stretched pose: the TCP's shift for the mount's static equilibrium there."""
    cells = LoadCellMountConfig()
    config = MountDesignConfig(mount=cells, sensor=LoadCellSource(), **QUICK)
    figures = ScoreDesign(config)
    k = np.r_[cells.stiffness().translational, cells.stiffness().rotational]
    model = ArmModel("tx90l")  # no tool without the insertion
    model.set_q(TaskPose(config)[0])
    r = model.p_BoEo() - cells.p_BoCo_B()
    c_x = 1 / k[0] + r[2] ** 2 / k[4] + r[1] ** 2 / k[5]
    c_y = 1 / k[1] + r[2] ** 2 / k[3] + r[0] ** 2 / k[5]
    assert figures["tcp_lateral_compliance_um_per_N"] == pytest.approx(1e6 * max(c_x, c_y), rel=1e-9)
    q = np.array(StretchedPose("tx90l"))
    x = MountModes("tx90l", cells, q).equilibrium
    model.set_q(q)
    r = model.p_BoEo() - cells.p_BoCo_B()
    shift = x[:3] + np.cross(x[3:], r)
    assert figures["tcp_sag_stretched_mm"] == pytest.approx(1e3 * np.linalg.norm(shift), rel=1e-9)


def test_stretched_pose_is_the_largest_gravity_moment():
    """No pose of joints 2 and 3 (200 random ones, the others at zero) loads the base more than the stretched pose
    (to the 31 x 31 grid's resolution); its moment is the arm's weight times its COM's horizontal distance from Bo
    (Drake's centre of mass, not the inverse dynamics the pose was found with). The TX90L's: 372 N·m, its COM 0.32 m
    out, where Gattringer et al. estimated "almost 600 N·m" with the gripper, its COM 0.5 m out (their figure is an
    estimate; the 700 N·m load case holds either way)."""
    model = ArmModel("tx90l")
    q = np.array(StretchedPose("tx90l"))
    best = np.hypot(*model.base_wrench(q)[:2])
    rng = np.random.default_rng(0)
    for _ in range(200):
        p = np.zeros(6)
        p[1:3] = rng.uniform(-np.pi, np.pi, 2)
        assert np.hypot(*model.base_wrench(p)[:2]) <= best * (1 + 1e-3)
    model.set_q(q)
    com = model.plant.CalcCenterOfMassPositionInWorld(model.context)
    weight = model.plant.CalcTotalMass(model.context) * 9.81
    assert best == pytest.approx(weight * np.linalg.norm(com[:2]), rel=1e-6)


def _held_on_the_plate():
    """(station config, station, builder, its diagram in the builder): the TX90L on the spoke plate, friction off,
    held at the estimation scenario's pose by its default joint PD."""
    st = StationConfig(arm="tx90l", mount="spoke_plate", q0=[0.3, 0.5, 0.4, 0.2, 0.6, 0.1], friction_enabled=False)
    station = MakeStation(st)
    b = DiagramBuilder()
    sd = b.AddNamedSystem("station", station.diagram)
    kp, kd = DEFAULT_GAINS["tx90l"]
    pd = b.AddSystem(JointPdController(kp, kd, station.gear_ratios(), H))
    hold = b.AddSystem(ConstantVectorSource(np.r_[st.q0, np.zeros(6)]))
    b.Connect(hold.get_output_port(), pd.GetInputPort("desired_state"))
    b.Connect(sd.GetOutputPort("joint_state"), pd.GetInputPort("joint_state"))
    b.Connect(pd.get_output_port(), sd.GetInputPort("motor_torque_command"))
    return st, station, b, sd


def test_the_online_notch_takes_the_base_mode_out_of_the_estimate():
    """The TX90L held on the plate, shaken at its TCP by 20 N at the base's lowest mode f₀ on top of a slow 40 N
    sway at f₀/10: the base vibrates at f₀. Two estimates of one run, with and without a notch at f₀ (Q 1): the
    f₀ component of the estimate (a least-squares sine fit over the last second, the notch's transient ~Q/(π f₀)
    long gone) falls more than tenfold through the notch, the sway passes at the section's gain there
    (|H(f₀/10)| = 0.990, to 2 %: the fit's leakage between the two). A step would not do: the notch rings at its
    own poles near f₀ after a step."""
    st, station, b, sd = _held_on_the_plate()
    f0 = MountModes("tx90l", st.mount, np.array(st.q0)).lowest_frequency_hz()
    frame = station.tcp_frame
    push = b.AddSystem(WrenchOnBody(frame.body().index(), frame.GetFixedPoseInBodyFrame().translation()))
    shake = b.AddSystem(Sine(np.array([0, 0, 0, 20.0, 0, 0]), np.full(6, 2 * np.pi * f0), np.zeros(6), 6))
    sway = b.AddSystem(Sine(np.array([0, 0, 0, 40.0, 0, 0]), np.full(6, 0.2 * np.pi * f0), np.zeros(6), 6))
    both = b.AddSystem(Adder(2, 6))
    b.Connect(shake.get_output_port(0), both.get_input_port(0))
    b.Connect(sway.get_output_port(0), both.get_input_port(1))
    b.Connect(both.get_output_port(), push.GetInputPort("F_W"))
    b.Connect(push.get_output_port(), sd.GetInputPort("applied_spatial_force"))
    quiet = SpokePlateSource()
    quiet.bridges.channel.noise_density = 0.0
    logs = {}
    notch = NotchFilterConfig(frequency_hz=f0, quality=1.0)
    for name, chosen in (("plain", None), ("notched", notch)):
        est = AddBaseSensorWrenchEstimate(
            b,
            sd,
            station,
            model=ArmModel("tx90l"),
            config=BaseSensorWrenchEstimateConfig(source=quiet, notch=chosen),
            prefix=name + "_",
        )
        logs[name] = LogVectorOutput(est.wrench, b, H)
    sim = Simulator(b.Build())
    station.SetInitialState(sim.get_mutable_context(), mount_at_rest=True)
    sim.AdvanceTo(2.5)
    fast, slow = {}, {}
    for name, lg in logs.items():
        log = lg.FindLog(sim.get_context())
        t, fx = log.sample_times(), log.data()[3]
        w = t > 1.5
        wt = 2 * np.pi * f0 * t[w]
        A = np.column_stack([np.sin(wt), np.cos(wt), np.sin(wt / 10), np.cos(wt / 10), np.ones(w.sum())])
        c = np.linalg.lstsq(A, fx[w], rcond=None)[0]
        fast[name], slow[name] = np.hypot(c[0], c[1]), np.hypot(c[2], c[3])
    assert fast["plain"] > 5.0  # the estimate does carry the shake (amplified by the base's resonance)
    assert fast["notched"] < 0.1 * fast["plain"], fast
    assert slow["notched"] == pytest.approx(slow["plain"] * abs(NotchResponse(notch, H, f0 / 10)), rel=0.02)


def test_the_plates_offline_reading_is_the_load_it_carries():
    """The plate's noise-free reading (the dynamic figure's input: its gauges' true strains through the exact model
    calibration, less the hub's weight) against the plant's own wrench of the arm on the sensor, moved to the
    plate's sensing point Bs: equal at rest to the settling's residue (the model calibration inverts the beam
    model exactly; no lateral force to leak through its cross-talk)."""
    st, station, b, sd = _held_on_the_plate()
    logs = {n: LogVectorOutput(sd.GetOutputPort(n), b, H) for n in ("true_base_wrench", "true_gauge_strains")}
    sim = Simulator(b.Build())
    station.SetInitialState(sim.get_mutable_context(), mount_at_rest=True)
    sim.AdvanceTo(1.0)
    data = {n: lg.FindLog(sim.get_context()).data()[:, -1:] for n, lg in logs.items()}
    reading = SensorFor(st.mount).truth_reading(st.mount, data)[:, 0]
    tau, f = data["true_base_wrench"][:3, 0], data["true_base_wrench"][3:, 0]
    M_Bs = tau - np.cross(st.mount.p_BoBs_B(), f)
    # A 1177 N, ~360 N·m load; after 1 s the hub still settles by a few mN·m (seen: 0.4 mN, 2.7 mN·m).
    np.testing.assert_allclose(reading, [f[2], M_Bs[0], M_Bs[1]], atol=0.01)


def test_pareto_front_by_inspection():
    rows = [
        {"name": "a", "lowest_mode_hz": 10.0, "ee_force_floor_N": 0.05},
        {"name": "b", "lowest_mode_hz": 12.0, "ee_force_floor_N": 0.04},  # beats a on both
        {"name": "c", "lowest_mode_hz": 15.0, "ee_force_floor_N": 0.08},
        {"name": "d", "lowest_mode_hz": 8.0, "ee_force_floor_N": 0.02},
        {"name": "e", "lowest_mode_hz": float("nan"), "ee_force_floor_N": 0.01},  # no mode: left out
    ]
    assert ParetoFront(rows, "lowest_mode_hz", True) == ["d", "b", "c"]
    assert ParetoFront(rows, "lowest_mode_hz", False) == ["d"]


def test_small_study_end_to_end(tmp_path):
    """Two plate thicknesses and the paper's three references, quick figures: the table's units, the references
    scored by the same figures as a grid design of the same plate, the stiffness t³ law across the grid, the
    paper's 8 mm plate's task-pose mode the same as ``MountModes`` gives there (today's figure), the report
    naming the fronts."""
    config = DesignStudyConfig(grid={"thickness": [0.008, 0.012]})
    config.design.insertion, config.design.dynamic = False, False
    config.execution.workers = 1
    result = RunDesignStudy(config, tmp_path, progress=False)
    rows = {r["name"]: r for r in result["rows"]}
    assert set(rows) == {"design 1", "design 2", "paper 8 mm plate", "10 mm plate", "paper load cells"}
    assert all(r["status"] == "ok" for r in rows.values())
    for key in ("lowest_mode_hz", "ee_force_floor_N", "peak_stress_MPa", "tcp_sag_stretched_mm"):
        assert rows["design 1"][key] == rows["paper 8 mm plate"][key]
    assert rows["design 2"]["k_z"] == pytest.approx(rows["design 1"]["k_z"] * 1.5**3)
    q_task, tool_mass = TaskPose(MountDesignConfig(insertion=False))
    modes = MountModes("tx90l", SpokePlateMountConfig(), q_task, tool_mass)
    assert rows["paper 8 mm plate"]["lowest_mode_task_hz"] == modes.lowest_frequency_hz()
    with open(tmp_path / "results.csv") as f:
        header = next(csv.reader(f))
    assert "lowest_mode_hz [Hz]" in header and "ee_force_floor_N [N]" in header and "thickness [m]" in header
    report = (tmp_path / "report.md").read_text()
    assert all(name in report for name in result["fronts"]["lowest_mode_hz"])
    assert (tmp_path / "pareto.png").stat().st_size > 0


@pytest.mark.parametrize(
    "argv, names",
    [
        (["--grid", "thickness=-0.002,0.008"], "grid.thickness"),
        (["--grid", "spoke_length=0.1,0.25"], "grid.spoke_length"),
        (["--grid", "gauge_distance=0.15"], "grid.gauge_distance"),
        (["--grid", "b_B=0.2,0.3"], "grid.b_B: a design field of load_cells, not of spoke_plate"),
        (["--mount", "load_cells", "--grid", "thickness=0.01"], "grid.thickness: a design field of spoke_plate"),
        (["--grid", "thickness=0.01", "--random", "3", "--range", "thickness=0.006:0.012"], "not both"),
    ],
)
def test_bad_design_grids_exit_2_naming_the_field(capsys, tmp_path, argv, names):
    out = tmp_path / "o"
    assert main(["design", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err and names in err, err
    assert not out.exists()
