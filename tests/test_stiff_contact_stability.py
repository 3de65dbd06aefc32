"""The arm's pressing loop linearized: Ĉ/C's limit with the real position
loop and the force law held for its 4 ms period, the analysis engine's verdict against simulation from the
equilibrium 5 % either side, and which limit holds once the stuck joints leave presliding."""

import copy

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource, ZeroOrderHold
from pydrake.trajectories import PiecewisePolynomial

from basesense.diagrams.analysis.linearize import _discrete_vector, _set_discrete_vector
from basesense.diagrams.scenarios.stiff_contact import MakeStiffContactDiagram, StartPressing, StiffContactScenario
from basesense.diagrams.studies.stiff_contact_stability import (
    ArmLimitScenario,
    CompareWithSimulation,
    JointsAtBreakaway,
    PressingOperatingPoint,
    PressingPoles,
    PressingStabilityLimit,
    SimulateFromOperatingPoint,
    SimulatorAtOperatingPoint,
)
from basesense.systems.position_based_force_control import PositionBasedForceControl


def _radius(s, ratio, op):
    return float(np.max(np.abs(PressingPoles(s, ratio, op))))


@pytest.mark.slow
def test_the_held_law_limit_is_confirmed_by_simulation_either_side():
    """The law's x_d held for 4 ms (the default). On the commit before, the loop linearized as built (x_d fed
    through, re-read every 400 µs) and a probe with a 4 ms hold linearized to 7.0 while simulation converged at
    1.05x (the CLI printed DISAGREES): the simulation re-zeroed the friction anchors and ordered the 4 ms and
    400 µs events by rounding. Here both sides agree."""
    s = StiffContactScenario()
    assert s.hold_force_law
    op = PressingOperatingPoint(s)
    assert op["force_N"] == pytest.approx(s.force_desired, rel=0.02)
    limit = PressingStabilityLimit(s, 2.0, 40.0, rel_tol=1e-2, op=op)
    assert limit.radius_stable < 1 < limit.radius_unstable
    check = CompareWithSimulation(s, limit.value, op)
    assert check.inside.detail["verdict"] == "converging" and check.outside.detail["verdict"] == "diverging", check
    assert check.agree
    # The unstable pair is an oscillation (not a drift): complex, between 25 and 125 Hz at the 4 ms force rate.
    p = PressingPoles(s, 1.05 * limit.value, op)
    top = p[np.argmax(np.abs(p))]
    assert abs(top) > 1 and 25 < abs(np.angle(top)) / (2 * np.pi * s.force_period) <= 125
    # The leak the hold removes: fed through, the same loop is still stable 5 % beyond the held limit.
    fed = copy.deepcopy(s)
    fed.hold_force_law = False
    assert _radius(fed, 1.05 * limit.value, PressingOperatingPoint(fed)) < 1


@pytest.mark.slow
def test_beyond_presliding_the_friction_free_limit_holds():
    """Linearized with friction, stuck joints are presliding springs (~2e-5 rad). Between the friction-free
    limit and the locked one (here 6.4: free joints unstable, locked stable, by the poles) a 2 % step of f_d
    (1 N) stays inside presliding and settles; a 20 % step (10 N) makes the joints slide and the loop diverges:
    the limit a user meets after an impact is the friction-free one."""
    s = StiffContactScenario()
    op = PressingOperatingPoint(s)
    free = copy.deepcopy(s)
    free.station.friction_enabled = False
    ratio = 6.4
    assert _radius(s, ratio, op) < 1 < _radius(free, ratio, PressingOperatingPoint(free))
    assert SimulateFromOperatingPoint(s, ratio, op, step=0.02)["verdict"] == "converging"
    assert SimulateFromOperatingPoint(s, ratio, op, step=0.2)["verdict"] == "diverging"


def test_with_elastic_joints_the_pressing_reaches_the_operating_point_the_limits_linearize_about():
    """The elastic-joint variant of the arm's limits (``ArmLimitScenario``, also the stability table's row): its
    settle run ends within 2 % of f_d (``PressingOperatingPoint`` refuses it otherwise). With the joint loop's
    integral within its Routh bound the force settles in 2.1 s (±2 %), so a run of 1.5 s, as before that retune,
    ends 4 % short (47.97 N) and the demo's stability table failed on it."""
    s = ArmLimitScenario("elastic", "held", "locked")
    op = PressingOperatingPoint(s)
    assert op["force_N"] == pytest.approx(50.0, rel=0.02)
    # At that equilibrium joint 3's friction holds its breakaway (it slid into the contact), which the
    # friction-locked linearization does not describe. Checked by the statics, independently of the net
    # actuation JointsAtBreakaway reads: at rest the friction actuator holds what the springs, gravity, the
    # explicit bias and the table's force leave, τ_f = −(τ_s + τ_g + c + Jᵀ f).
    assert JointsAtBreakaway(s, op) == [3]
    diagram, hd = MakeStiffContactDiagram(s)
    ctx = diagram.CreateDefaultContext()
    ctx.SetTime(op["time"])
    _set_discrete_vector(ctx, op["state"])
    st = hd["station"]
    pc = st.plant.GetMyContextFromRoot(ctx)
    assert np.abs(st.plant.GetVelocities(pc, st.arm_instance)).max() < 1e-4  # [rad/s] at rest
    W, arm = st.plant.world_frame(), slice(st.arm_joints[0].velocity_start(), st.arm_joints[0].velocity_start() + 6)
    J = st.plant.CalcJacobianTranslationalVelocity(pc, JacobianWrtVariable.kV, st.tcp_frame, np.zeros(3), W, W)
    table = diagram.GetSubsystemByName("table")
    f = table.GetOutputPort("force").Eval(table.GetMyContextFromRoot(ctx))
    tau_s = st.elastic_motors.GetOutputPort("spring_torque").Eval(st.elastic_motors.GetMyContextFromRoot(ctx))
    e, c = st.friction.limit_and_bias()
    tau_f = -(tau_s + st.plant.CalcGravityGeneralizedForces(pc)[arm] + c + J[:, arm].T @ f)
    # 0.1 % of the breakaway: the residual motion's inertia and viscous forces at 1e-4 rad/s are below 1e-3 N·m.
    assert abs(tau_f[2]) == pytest.approx(e[2], rel=1e-3)
    assert np.all(np.abs(tau_f[[0, 1, 3, 4, 5]]) < 0.99 * e[[0, 1, 3, 4, 5]])


def test_the_simulation_starts_from_the_equilibrium_the_linearization_sees():
    """The friction anchors keep their presliding preload (their initialization event would set them to the
    joint angles, a jolt of the friction torque they hold) and the law keeps its bookkeeping."""
    s = StiffContactScenario(duration=0.3)
    op = _settled(s)
    sim, _, _ = SimulatorAtOperatingPoint(s, s.ratio, op)
    np.testing.assert_array_equal(_discrete_vector(sim.get_context()), op["state"])
    # What a plain initialization does there (as SimulateFromOperatingPoint did on the commit before): the anchors
    # move by the presliding displacement their preload stands for.
    plain = Simulator(sim.get_system())
    plain.get_mutable_context().SetTimeStateAndParametersFrom(sim.get_context())
    plain.Initialize()
    anchor = sim.get_system().GetSubsystemByName("station").GetSubsystemByName("friction_anchor")
    kept = anchor.GetMyContextFromRoot(sim.get_context()).get_discrete_state(0).CopyToVector()[:6]
    reset = anchor.GetMyContextFromRoot(plain.get_context()).get_discrete_state(0).CopyToVector()[:6]
    assert np.abs(kept - reset).max() > 1e-6  # rad: the preload of a stuck joint (presliding ~2e-5 rad)


def _settled(s):
    """A pressing state after 0.3 s (touch-down at ~0.2 s): the friction anchors carry a preload there."""
    diagram, hd = MakeStiffContactDiagram(s)
    sim = StartPressing(diagram, hd)
    sim.AdvanceTo(s.duration)
    state = _discrete_vector(sim.get_context())
    return {"time": sim.get_context().get_time(), "state": state}


def test_the_held_law_acts_at_its_instants_inside_the_loops_tick():
    """With ``tick`` the law updates inside the fast loop's own event (one period for both, so the simulator
    never orders them by rounding: 10 n · 4e-4 != n · 4e-3 in floating point at 19 % of the instants) and acts
    every tenth tick; a loop sampling at the same instant reads the previous x_d there, the new one next tick."""
    law = PositionBasedForceControl(np.array([[1e-5]]), 4e-3, x0=[0.0], held_output=True, tick=4e-4)
    assert law.TicksPerCycle() == 10
    b = DiagramBuilder()
    pbfc = b.AddSystem(law)
    clock = b.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold([0.0, 1.0], [[0.0, 1.0]])))
    b.Connect(clock.get_output_port(), pbfc.GetInputPort("pose"))  # the pose x = t [m]: a new value every tick
    b.Connect(b.AddSystem(ConstantVectorSource([30.0])).get_output_port(), pbfc.GetInputPort("wrench"))
    b.Connect(b.AddSystem(ConstantVectorSource([20.0])).get_output_port(), pbfc.GetInputPort("wrench_desired"))
    loop = b.AddSystem(ZeroOrderHold(4e-4, 1))  # the fast loop's sample of x_d
    b.Connect(pbfc.GetOutputPort("pose_desired"), loop.get_input_port())
    sim = Simulator(b.Build())
    ctx = sim.get_mutable_context()
    sampled = []
    for k in range(1, 25):
        sim.AdvanceTo(k * 4e-4 + 1e-6)
        sampled.append(loop.get_output_port().Eval(loop.GetMyContextFromRoot(ctx))[0])
    # The law (x + Ĉ (f - f_d) = t + 1e-4) acts at t = 0, 4 ms, 8 ms only; the loop reads it one tick on.
    expected = [1e-4] * 10 + [4.1e-3] * 10 + [8.1e-3] * 4
    np.testing.assert_allclose(sampled, expected, atol=1e-15)
    with pytest.raises(ValueError, match="tick"):
        PositionBasedForceControl(np.array([[1e-5]]), 4e-3, x0=[0.0], tick=3e-4)
