"""Linearization against closed forms, Drake's own Linearize, and its exports."""

import numpy as np
import pytest
import scipy.io
import scipy.linalg
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import PdControllerGains, PrismaticJoint, RotationalInertia, SpatialInertia
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Linearize as DrakeLinearize
from pydrake.systems.primitives import ZeroOrderHold
from scipy.optimize import brentq

from basesense.diagrams.analysis.linearize import (
    LinearizationError,
    LinearizeContinuous,
    LinearizeSampled,
    LoadNpz,
    RefineFixedPoint,
)
from basesense.diagrams.analysis.registry import GetScenario, MakeConfig
from basesense.diagrams.analysis.stability import StabilityLimit
from basesense.diagrams.scenarios.single_joint import (
    PORT_UNITS,
    MakeSingleJointDiagram,
    SingleJointOperatingPoint,
    SingleJointScenario,
)

INPUTS = ["desired_state[0]", "disturbance_torque"]
OUTPUTS = ["joint_state", "motor_torque_command"]


def _zoh_closed_form(s: SingleJointScenario):
    """x = [q, v, u]: u⁺ = K_r q_d - K x_c; x_c⁺ = Φ x_c + Γ (u⁺ + d) (Drake: update, then flow)."""
    J, b, h = s.inertia, s.damping, s.period
    Ac = np.array([[0, 1], [0, -b / J]])
    Bc = np.array([[0], [1 / J]])
    M = scipy.linalg.expm(np.block([[Ac, Bc], [np.zeros((1, 3))]]) * h)
    Phi, Gam = M[:2, :2], M[:2, 2:]
    K = np.array([[s.kp, s.kd]])
    A = np.block([[Phi - Gam @ K, np.zeros((2, 1))], [-K, np.zeros((1, 1))]])
    B = np.block([[Gam * s.kp, Gam], [np.array([[s.kp, 0.0]])]])
    C = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    D = np.zeros((3, 2))
    return A, B, C, D


def test_sampled_single_joint_matches_zero_order_hold_closed_form():
    s = SingleJointScenario(inertia=0.05, damping=0.1, kp=200.0, kd=4.0, period=4e-4)
    diagram, context = SingleJointOperatingPoint(s)
    lin = LinearizeSampled(diagram, context, INPUTS, OUTPUTS, units=PORT_UNITS)
    A, B, C, D = _zoh_closed_form(s)
    assert lin.time_step == pytest.approx(4e-4)
    assert lin.operating_point["jacobian_method"] == "autodiff"
    for got, want in ((lin.A, A), (lin.B, B), (lin.C, C), (lin.D, D)):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * max(1.0, np.abs(want).max()))
    assert [c.units for c in lin.inputs] == ["rad", "N·m"]
    assert lin.state_names[0].endswith("joint_q") and lin.state_names[2].startswith("single_joint/joint_pd")
    assert lin.equilibrium_residual < 1e-15


def test_continuous_single_joint_matches_closed_form():
    s = SingleJointScenario(inertia=0.05, damping=0.1, kp=200.0, kd=4.0, period=0.0)
    diagram, context = SingleJointOperatingPoint(s)
    lin = LinearizeContinuous(
        diagram, context, ["desired_state[0]", "disturbance_torque"], ["joint_state[0]"], units=PORT_UNITS
    )
    J = s.inertia
    np.testing.assert_allclose(lin.A, [[0, 1], [-s.kp / J, -(s.damping + s.kd) / J]], atol=1e-9)
    np.testing.assert_allclose(lin.B, [[0, 0], [s.kp / J, 1 / J]], atol=1e-9)
    np.testing.assert_allclose(lin.C, [[1, 0]], atol=1e-12)
    # Poles of J s² + (b + kd) s + kp.
    poles = np.sort_complex(np.roots([J, s.damping + s.kd, s.kp]))
    np.testing.assert_allclose(np.sort_complex(lin.eigenvalues()), poles, atol=1e-9)
    assert lin.stability()["verdict"] == "stable"


def test_sampled_stability_limit_of_derivative_gain_is_found():
    # Past kd ≈ 2J/h the delayed derivative loop has a pole outside |z| = 1 (closed form above).
    base = dict(inertia=0.05, damping=0.0, kp=0.0, period=4e-4)
    for kd, verdict in ((240.0, "stable"), (260.0, "unstable")):
        s = SingleJointScenario(kd=kd, **base)
        A = _zoh_closed_form(s)[0]
        d, c = SingleJointOperatingPoint(s)
        lin = LinearizeSampled(d, c, [], [], units=PORT_UNITS)
        np.testing.assert_allclose(np.sort(np.abs(lin.eigenvalues())), np.sort(np.abs(np.linalg.eigvals(A))), atol=1e-9)
        # kp = 0: the angle is a free integrator, a pole at z = 1 exactly, so the stable side is "marginal".
        assert lin.stability()["verdict"] == ("marginal" if verdict == "stable" else verdict)
        assert (np.max(np.abs(np.linalg.eigvals(A))) > 1) == (verdict == "unstable")


def test_stability_limit_bisection_matches_the_closed_form_loop():

    s = SingleJointScenario()

    def radius(kd):
        s.kd = kd
        return np.max(np.abs(np.linalg.eigvals(_zoh_closed_form(s)[0]))) - 1

    expected = brentq(radius, 100.0, 400.0, xtol=1e-10)
    found = StabilityLimit("single_joint", "kd", 100.0, 400.0, rel_tol=1e-7)
    assert found.value == pytest.approx(expected, rel=1e-6)
    assert found.radius_stable < 1 < found.radius_unstable


def _sap_pd_plant(kp, kd, m=2.0, h=4e-4):
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=h, discrete_contact_approximation="sap", use_sampled_output_ports=False), builder
    )
    body = plant.AddRigidBody("body", SpatialInertia.MakeFromCentralInertia(m, np.zeros(3), RotationalInertia(1, 1, 1)))
    joint = plant.AddJoint(PrismaticJoint("x", plant.world_frame(), body.body_frame(), [1, 0, 0]))
    act = plant.AddJointActuator("spring", joint)
    act.set_controller_gains(PdControllerGains(p=kp, d=kd))
    plant.Finalize()
    builder.ExportInput(plant.get_actuation_input_port(), "force")
    builder.ExportInput(
        plant.get_desired_state_input_port(plant.GetModelInstanceByName("DefaultModelInstance")), "desired_state"
    )
    builder.ExportOutput(plant.get_state_output_port(), "state")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("force").FixValue(context, [0.0])
    diagram.GetInputPort("desired_state").FixValue(context, [0.0, 0.0])
    return diagram, context


def test_sap_pd_actuator_is_linearized_by_its_implicit_closed_form():
    """SAP integrates a PD actuator implicitly: v⁺ = (m v - h kp q + h f)/(m + h² kp + h kd), q⁺ = q + h v⁺.

    Drake 1.51's AutoDiff update drops the constraint's derivative (the check catches it);
    the central differences about a moving state must give the closed form.
    """
    m, h, kp, kd = 2.0, 4e-4, 5e5, 40.0
    diagram, context = _sap_pd_plant(kp, kd, m, h)
    lin = LinearizeSampled(diagram, context, ["force"], ["state"], units={"force": ["N"], "state": ["m", "m/s"]})
    den = m + h * h * kp + h * kd
    dv = np.array([-h * kp, m]) / den
    A = np.array([[1 + h * dv[0], h * dv[1]], dv])
    B = np.array([[h * h / den], [h / den]])
    assert lin.operating_point["jacobian_method"] == "central_difference"
    assert lin.operating_point["jacobian_check_error"] > 1e-3  # AutoDiff alone is wrong here
    np.testing.assert_allclose(lin.A, A, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(lin.B, B, rtol=1e-6, atol=1e-12)
    # Forcing the AutoDiff Jacobian shows what it misses: no spring, no damper.
    bad = LinearizeSampled(diagram, context, ["force"], ["state"], jacobian="autodiff")
    assert abs(bad.A[1, 0]) < 1e-12 and abs(A[1, 0]) > 1e-2


def test_sampled_route_agrees_with_drakes_linearize_on_a_single_group_plant():
    # A discrete plant with one state group and no constraint: Drake's Linearize works on it.
    s = SingleJointScenario(plant_time_step=4e-4)

    plant = MakeSingleJointDiagram(s)[1]["plant"]
    plant_context = plant.CreateDefaultContext()
    plant.get_actuation_input_port().FixValue(plant_context, [0.3])
    plant.SetPositions(plant_context, [0.2])
    drake_lin = DrakeLinearize(
        plant,
        plant_context,
        plant.get_actuation_input_port().get_index(),
        plant.get_state_output_port().get_index(),
        equilibrium_check_tolerance=np.inf,
    )
    ours = LinearizeSampled(plant, plant_context, ["actuation"], ["state"], jacobian="autodiff")
    np.testing.assert_allclose(ours.A, drake_lin.A(), atol=1e-12)
    np.testing.assert_allclose(ours.B, drake_lin.B(), atol=1e-12)
    np.testing.assert_allclose(ours.C, drake_lin.C(), atol=1e-12)


def test_mat_npz_and_python_control_exports_reproduce_the_poles(tmp_path):
    control = pytest.importorskip("control")
    s = SingleJointScenario()
    d, c = SingleJointOperatingPoint(s)
    lin = LinearizeSampled(d, c, INPUTS, OUTPUTS, units=PORT_UNITS, operating_point={"scenario": "single_joint"})
    eig = np.sort_complex(lin.eigenvalues())
    mat = scipy.io.loadmat(lin.to_mat(tmp_path / "lin.mat"))
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(mat["A"])), eig, atol=1e-12)
    assert float(mat["time_step"].squeeze()) == pytest.approx(4e-4)
    assert "discrete-time" in str(mat["description"])
    back = LoadNpz(lin.to_npz(tmp_path / "lin.npz"))
    np.testing.assert_array_equal(back.A, lin.A)
    assert [ch.name for ch in back.outputs] == [ch.name for ch in lin.outputs]
    assert back.operating_point["scenario"] == "single_joint"
    sys = lin.to_control()
    assert sys.dt == pytest.approx(4e-4)
    np.testing.assert_allclose(np.sort_complex(control.poles(sys)), eig, atol=1e-12)
    # Frequency response: ours against python-control's at a few frequencies.
    f = np.array([1.0, 10.0, 100.0])
    ours = lin.frequency_response(f)
    theirs = np.array([sys(np.exp(2j * np.pi * fk * lin.time_step)) for fk in f])
    np.testing.assert_allclose(ours, theirs, rtol=1e-9)


class _PlainPythonGain(LeafSystem):
    """A non-template LeafSystem (cannot be converted to AutoDiffXd)."""

    def __init__(self):
        super().__init__()
        self.DeclareVectorInputPort("u", 1)
        self.DeclareVectorOutputPort("y", 1, lambda c, o: o.SetFromVector(self.get_input_port().Eval(c)))


def test_a_subsystem_that_cannot_convert_is_named():
    builder = DiagramBuilder()
    gain = builder.AddNamedSystem("plain_gain", _PlainPythonGain())
    zoh = builder.AddNamedSystem("hold", ZeroOrderHold(1e-3, 1))
    builder.Connect(gain.get_output_port(), zoh.get_input_port())
    builder.ExportInput(gain.get_input_port(), "u")
    builder.ExportOutput(zoh.get_output_port(), "y")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("u").FixValue(context, [1.0])
    with pytest.raises(LinearizationError, match="plain_gain"):
        LinearizeSampled(diagram, context, ["u"], ["y"], jacobian="autodiff")
    # "auto" falls back to central differences and says why.
    lin = LinearizeSampled(diagram, context, ["u"], ["y"])
    assert lin.operating_point["jacobian_method"] == "central_difference"
    assert "plain_gain" in lin.operating_point["jacobian_note"]
    np.testing.assert_allclose(lin.B, [[1.0]], atol=1e-9)  # the hold takes the input in one period


def test_a_noisy_loop_is_refused_rather_than_differentiated():
    hold = GetScenario("hold")
    config = MakeConfig(hold, "station: {friction_enabled: false, drive: {motor_torque_noise: 0.01}}")
    diagram, context = hold.operating_point(config, False)
    with pytest.raises(LinearizationError, match="noise source"):
        LinearizeSampled(diagram, context, [], [], units=hold.units)


def _two_holds(fast, slow):
    builder = DiagramBuilder()
    a = builder.AddNamedSystem("a", ZeroOrderHold(fast, 1))
    b = builder.AddNamedSystem("b", ZeroOrderHold(slow, 1))
    builder.Connect(a.get_output_port(), b.get_input_port())
    builder.ExportInput(a.get_input_port(), "u")
    builder.ExportOutput(b.get_output_port(), "y")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("u").FixValue(context, [0.0])
    return diagram, context


def test_multirate_period_map_of_two_holds():
    # Over one 3 ms period: both holds sample at 0 (b takes a's old value), then a resamples u twice.
    lin = LinearizeSampled(*_two_holds(1e-3, 3e-3), ["u"], ["y"])
    assert lin.time_step == pytest.approx(3e-3)
    np.testing.assert_array_equal(lin.A, [[0.0, 0.0], [1.0, 0.0]])
    np.testing.assert_array_equal(lin.B, [[1.0], [0.0]])
    np.testing.assert_array_equal(lin.C, [[0.0, 1.0]])


def test_incommensurate_periods_and_bad_channels_are_refused():
    with pytest.raises(LinearizationError, match="integer multiples"):
        LinearizeSampled(*_two_holds(1e-3, 2.5e-3), ["u"], ["y"])
    d, c = SingleJointOperatingPoint(SingleJointScenario())
    with pytest.raises(LinearizationError, match="no input port 'torque'"):
        LinearizeSampled(d, c, ["torque"], [], units=PORT_UNITS)
    with pytest.raises(LinearizationError, match="index 5 outside port 'joint_state' of size 2"):
        LinearizeSampled(d, c, [], ["joint_state[5]"], units=PORT_UNITS)


def test_fixed_point_refinement_reaches_the_equilibrium_of_an_unstable_loop():
    # kd past the limit: a simulation cannot settle there, Newton still finds q = q_ref.
    s = SingleJointScenario(kd=400.0, q_ref=0.02)
    d, c = SingleJointOperatingPoint(s)
    plant = d.GetSubsystemByName("plant")
    plant.SetPositions(plant.GetMyMutableContextFromRoot(c), [0.015])
    residual = RefineFixedPoint(d, c)
    assert residual < 1e-12
    assert plant.GetPositions(plant.GetMyContextFromRoot(c))[0] == pytest.approx(0.02, abs=1e-10)
    assert LinearizeSampled(d, c, [], [], units=PORT_UNITS).stability()["verdict"] == "unstable"


@pytest.mark.slow
def test_sampled_and_continuous_hold_linearizations_agree_on_the_slow_arm_modes():
    """Two independent routes (Jacobian of the SAP period map vs Drake Linearize of a continuous build)."""
    hold = GetScenario("hold")
    config = MakeConfig(hold, "station: {friction_enabled: false}")
    sampled = LinearizeSampled(*hold.operating_point(config, False), [], [], units=hold.units)
    continuous = LinearizeContinuous(*hold.operating_point(config, True), [], [], units=hold.units)
    assert sampled.equilibrium_residual < 1e-10
    s = sampled.s_plane_eigenvalues()
    slow_sampled = np.sort(np.abs(s[np.isfinite(s)]))[:5]
    slow_continuous = np.sort(np.abs(continuous.eigenvalues()))[:5]
    # The one-sample delay and SAP's implicit step shift the slow modes by a few per cent only.
    np.testing.assert_allclose(slow_sampled, slow_continuous, rtol=0.05)
    assert sampled.stability()["verdict"] == continuous.stability()["verdict"] == "stable"
