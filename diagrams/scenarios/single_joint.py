"""Single joint under PD, PID or BSC: the analysis engine's closed-form reference scenario.

One revolute joint about the vertical axis (gravity does no work on it) with inertia J
[kg·m²] and viscous damping b [N·m·s/rad], driven by a torque u [N·m]:

    J q̈ = -b q̇ + u + d,     u = Kp (q_d - q) + Kd (v_d - v) [+ Ki ∫(q_d - q)] + τ_ff,

``controller``: ``pd``, ``pid`` (the integral term, ``ki``), or ``bsc``: the PD output τ_d
(continuous, plus τ_ff) is the reference of the sampled integral torque loop of
``systems/bsc_torque_loop.py`` (gain ``bsc_ki``), fed back with the torque the joint
transmits to its link past the viscous friction, τ̂ = u - b q̇ = J q̈ (what a base sensor
reads of this joint; no rotor inertia).

with the PD sampled and held at ``period`` [s] (``systems/joint_pd_controller.py``) and
d an exported disturbance torque. With ``plant_time_step = 0`` the plant is continuous,
so the sampled loop is the zero-order-hold discretization of the plant closed through
the controller, and the continuous loop (``period = 0``) has the textbook poles of
J s² + (b + Kd) s + Kp: both have closed forms the tests compare against. With
``plant_time_step = period`` the plant is Drake's discrete SAP plant.

Exported inputs: desired_state [q_d rad, v_d rad/s], disturbance_torque [N·m],
feedforward_torque τ_ff [N·m].
Exported outputs: joint_state [q rad, v rad/s], motor_torque_command [N·m].

Examples:
    >>> from basesense.diagrams.scenarios.single_joint import SingleJointScenario, RunSingleJoint
    >>> metrics = RunSingleJoint(SingleJointScenario(duration=0.2))
    >>> abs(metrics["final_error_rad"]) < 1e-3
    True
"""

import copy
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import RevoluteJoint, RotationalInertia, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, LogVectorOutput, MatrixGain, Multiplexer

from basesense.diagrams.analysis.divergence import AdvanceChecked, MonitorDivergence
from basesense.diagrams.analysis.registry import ScenarioSpec
from basesense.plants.validation import ConfigError, check_choice, check_duration, check_scalar
from basesense.systems.bsc_torque_loop import BSCTorqueLoop
from basesense.systems.joint_pd_controller import JointPdController

#: Units of the exported ports, per element.
PORT_UNITS = {
    "desired_state": ["rad", "rad/s"],
    "disturbance_torque": ["N·m"],
    "feedforward_torque": ["N·m"],
    "joint_state": ["rad", "rad/s"],
    "motor_torque_command": ["N·m"],
}


@dataclass
class SingleJointScenario:
    """A step response of one joint under PD.

    Attributes:
        inertia: J [kg·m²].
        damping: Viscous joint damping b [N·m·s/rad].
        kp: Proportional gain [N·m/rad].
        kd: Derivative gain [N·m·s/rad].
        controller: ``pd``, ``pid`` or ``bsc``.
        ki: PID integral gain [N·m/(rad·s)] (``pid``).
        bsc_ki: Integral gain of the BSC torque loop [1/s] (``bsc``).
        bsc_feedforward: The BSC loop's τ_d feedforward (eq. 25).
        period: Controller period [s]; 0 for a continuous PD (analysis builds).
        plant_time_step: 0 for a continuous plant, else the SAP plant's step [s].
        q_ref: Reference angle [rad] (a step from q = 0 at t = 0).
        duration: Simulated time [s] (at most ``MAX_SIMULATED_TIME``, 3600 s).
        divergence_limit: |state| above which the run is called unstable [rad, rad/s].
    """

    inertia: float = 0.05
    damping: float = 0.1
    kp: float = 200.0
    kd: float = 4.0
    controller: str = "pd"
    ki: float = 0.0
    bsc_ki: float = 0.0
    bsc_feedforward: bool = True
    period: float = 4e-4
    plant_time_step: float = 0.0
    q_ref: float = 0.01
    duration: float = 1.0
    divergence_limit: float = 1e3

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        check_scalar("inertia", self.inertia, positive=True)
        check_scalar("damping", self.damping, nonnegative=True)
        check_scalar("kp", self.kp, nonnegative=True)
        check_scalar("kd", self.kd, nonnegative=True)
        check_choice("controller", self.controller, ("pd", "pid", "bsc"))
        check_scalar("ki", self.ki, nonnegative=True)
        check_scalar("bsc_ki", self.bsc_ki, nonnegative=True)
        if self.controller == "bsc" and not self.period > 0:
            raise ConfigError("period: the BSC torque loop is sampled; give a period > 0")
        check_scalar("period", self.period, nonnegative=True)
        check_scalar("plant_time_step", self.plant_time_step, nonnegative=True)
        check_scalar("q_ref", self.q_ref)
        check_duration("duration", self.duration)
        check_scalar("divergence_limit", self.divergence_limit, positive=True)


def MakeSingleJointDiagram(scenario: SingleJointScenario):
    """Builds plant + PD; returns (diagram, handles: "plant"). Inputs and outputs as in the module docstring."""
    scenario.validate()
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(
            time_step=scenario.plant_time_step, discrete_contact_approximation="sap", use_sampled_output_ports=False
        ),
        builder,
    )
    J = scenario.inertia
    body = plant.AddRigidBody(
        "link", SpatialInertia.MakeFromCentralInertia(1.0, np.zeros(3), RotationalInertia(J, J, J))
    )
    joint = plant.AddJoint(RevoluteJoint("joint", plant.world_frame(), body.body_frame(), [0, 0, 1], scenario.damping))
    plant.AddJointActuator("motor", joint)
    plant.Finalize()
    add = builder.AddNamedSystem("torque_sum", Adder(2, 1))
    bsc = scenario.controller == "bsc"
    ki = [scenario.ki] if scenario.controller == "pid" else None
    # For BSC the PD is the continuous outer loop (τ_d read at the torque loop's tick).
    pd = builder.AddNamedSystem(
        "joint_pd", JointPdController([scenario.kp], [scenario.kd], [1.0], 0.0 if bsc else scenario.period, ki=ki)
    )
    builder.Connect(plant.get_state_output_port(), pd.GetInputPort("joint_state"))
    command = pd.get_output_port()
    if bsc:
        loop = builder.AddNamedSystem(
            "bsc_torque_loop", BSCTorqueLoop([scenario.bsc_ki], [1.0], scenario.period, scenario.bsc_feedforward)
        )
        # τ̂ = u - b q̇ from [u; q; q̇].
        mux = builder.AddNamedSystem("transmitted_mux", Multiplexer([1, 2]))
        gain = MatrixGain(np.array([[1.0, 0.0, -scenario.damping]]))
        transmitted = builder.AddNamedSystem("transmitted_torque", gain)
        builder.Connect(pd.get_output_port(), loop.GetInputPort("desired_torque"))
        builder.Connect(loop.GetOutputPort("motor_torque_command"), mux.get_input_port(0))
        builder.Connect(plant.get_state_output_port(), mux.get_input_port(1))
        builder.Connect(mux.get_output_port(), transmitted.get_input_port())
        builder.Connect(transmitted.get_output_port(), loop.GetInputPort("estimated_torque"))
        command = loop.GetOutputPort("motor_torque_command")
    builder.Connect(command, add.get_input_port(0))
    builder.Connect(add.get_output_port(), plant.get_actuation_input_port())
    builder.ExportInput(pd.GetInputPort("desired_state"), "desired_state")
    builder.ExportInput(add.get_input_port(1), "disturbance_torque")
    builder.ExportInput(pd.GetInputPort("feedforward_torque"), "feedforward_torque")
    builder.ExportOutput(plant.get_state_output_port(), "joint_state")
    builder.ExportOutput(command, "motor_torque_command")
    logger = LogVectorOutput(plant.get_state_output_port(), builder, max(scenario.period, 1e-3))
    logger.set_name("joint_state_log")
    diagram = builder.Build()
    diagram.set_name("single_joint")
    return diagram, {"plant": plant}


def _fix_inputs(diagram, context, scenario) -> None:
    diagram.GetInputPort("desired_state").FixValue(context, np.array([scenario.q_ref, 0.0]))
    diagram.GetInputPort("disturbance_torque").FixValue(context, np.zeros(1))
    diagram.GetInputPort("feedforward_torque").FixValue(context, np.zeros(1))


def SingleJointOperatingPoint(scenario: SingleJointScenario):
    """(diagram, context) at rest at q = q_ref, for linearization (units: ``PORT_UNITS``)."""
    diagram, hd = MakeSingleJointDiagram(scenario)
    plant = hd["plant"]
    context = diagram.CreateDefaultContext()
    _fix_inputs(diagram, context, scenario)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), [scenario.q_ref])
    return diagram, context


def RunSingleJoint(scenario: SingleJointScenario) -> dict:
    """Step response from q = 0 to q_ref; returns metrics (SI units).

    Raises:
        DivergenceError: if a state leaves ±divergence_limit or becomes non-finite.
    """
    diagram, _ = MakeSingleJointDiagram(scenario)
    sim = Simulator(diagram)
    context = sim.get_mutable_context()
    _fix_inputs(diagram, context, scenario)
    monitor = MonitorDivergence(sim, diagram, scenario.divergence_limit)
    AdvanceChecked(sim, monitor, scenario.duration)
    log = diagram.GetSubsystemByName("joint_state_log").FindLog(context)
    q = log.data()[0]
    return {
        "final_error_rad": float(scenario.q_ref - q[-1]),
        "overshoot": float((np.max(q) - scenario.q_ref) / scenario.q_ref) if scenario.q_ref else 0.0,
        "max_abs_angle_rad": float(np.max(np.abs(q))),
    }


def _operating_point(config: SingleJointScenario, continuous: bool):
    if continuous:
        config = copy.deepcopy(config)
        config.period = 0.0
        config.plant_time_step = 0.0
    return SingleJointOperatingPoint(config)


SPEC = ScenarioSpec(
    name="single_joint",
    description="one joint under sampled PD, PID or BSC (the closed-form reference)",
    config_type=SingleJointScenario,
    run=RunSingleJoint,
    operating_point=_operating_point,
    units=PORT_UNITS,
    metrics=("final_error_rad", "overshoot", "max_abs_angle_rad"),
    default_inputs=("desired_state[0]", "disturbance_torque"),
    default_outputs=("joint_state",),
)
