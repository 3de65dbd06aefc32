"""The Titan II's structure lumped at its joints (``plants/titan2_structure.py``): the stiffness rule against the
rated load's sag, formed with the URDF's Jacobian, and the held arm hanging in its structural springs with the
resolvers on the actuator side; and the actuators' flow taking the true motor-side speed whatever the resolvers
read."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from basesense.diagrams.scenarios.titan2_tracking import (
    RECORDED_RULE_GAINS,
    HydraulicTracking,
    MakeTitan2Diagram,
    RestHolding,
    SimulateTitan2,
    _initialize,
)
from basesense.plants.encoder_faults import EncoderFault
from basesense.plants.hydraulic_actuator import TITAN2_REFERENCE_INERTIA
from basesense.plants.titan2_structure import (
    TITAN2_EXTENDED_LEVER,
    TITAN2_RATED_LOAD,
    TITAN2_RATED_SAG,
    Titan2Structure,
)
from basesense.plants.validation import ConfigError
from basesense.systems.arm_model import ArmModel


def test_the_structures_springs_sag_the_extended_tcp_by_the_stated_sag_under_the_rated_load():
    """At full horizontal extension (q = 0) the rated load W at the TCP deflects it J K⁻¹ Jᵀ W (Lange et al. eq. 4
    with the joint springs alone): formed here with the URDF's translational Jacobian, not the module's lever
    table, which it also checks (to 1e-9 m: the table is the Jacobian's to the printed digit)."""
    model = ArmModel("titan2")
    model.set_q(np.zeros(6))
    Jv = model.jacobian()[3:]
    assert np.abs(Jv[2]) == pytest.approx(TITAN2_EXTENDED_LEVER, abs=1e-9)
    cfg = Titan2Structure()
    f = np.array([0.0, 0.0, -TITAN2_RATED_LOAD])
    deflection = Jv @ np.diag(1.0 / np.asarray(cfg.stiffness)) @ Jv.T @ f
    assert -deflection[2] == pytest.approx(TITAN2_RATED_SAG, rel=1e-9)
    # Twice the sag halves every spring; the damping follows √K, the actuator side does not move.
    soft = Titan2Structure(sag=2 * TITAN2_RATED_SAG)
    assert np.asarray(soft.stiffness) == pytest.approx(np.asarray(cfg.stiffness) / 2, rel=1e-12)
    assert np.asarray(soft.damping) == pytest.approx(np.asarray(cfg.damping) / np.sqrt(2), rel=1e-12)
    assert soft.motor_inertia == cfg.motor_inertia == pytest.approx(0.1 * TITAN2_REFERENCE_INERTIA)


def test_held_with_the_structure_the_link_hangs_below_the_resolver_by_its_springs_deflection():
    """The arm held at q0 with its structure (friction, quantization and noise off): after the rest, the link side
    of joint 3 hangs below the actuator side by the structural spring's static deflection g₃ / K₃ (g₃ the gravity
    torque at the pose: 0.68 mrad), and the resolver reads the actuator side (it sits at the joint). The mean over the
    second half second, to 1 %: the gravity torque moves with the link's own sag (0.1 %), and a structural vibration
    of 2 % of the deflection stays in the samples (measured: 1.5e-5 rad RMS about the mean)."""
    kp = RECORDED_RULE_GAINS["triangle"]["kp"]  # the rigid arm's rule (no search: this is statics)
    s = HydraulicTracking(task="triangle", controller="p", reference="hold", duration=1.0, kp=kp)
    s.station.friction_enabled = False
    s.encoder_resolution = [0.0] * 6
    s.sensor_noise = [0.0] * 6
    s.station.elastic_joints = Titan2Structure()
    logs, _ = SimulateTitan2(s)
    t, q = logs["joint_state"]
    _, resolver = logs["measured_joint_state"]
    late = t >= 0.5
    g3 = RestHolding(s)["gravity"][2]
    expected = g3 / s.station.elastic_joints.stiffness[2]
    assert abs(expected) > 5e-4  # [rad]: a tenth of a resolver count or more, so the reading tells the sides apart
    assert np.mean(resolver[2, late] - q[2, late]) == pytest.approx(expected, rel=0.01)


def test_an_arm_without_rotors_needs_the_motor_side_inertia_of_its_elastic_joints():
    """The Titan II's joints have no motor (rotor inertia 0): elastic joints on it without ``motor_inertia`` are
    refused by name, before anything is built."""
    s = HydraulicTracking(task="triangle")
    s.station.elastic_joints = Titan2Structure()
    s.station.elastic_joints.motor_inertia = None
    with pytest.raises(ConfigError, match="elastic_joints.motor_inertia: the titan2 arm's joints have no rotor"):
        s.station.validate()


@pytest.mark.parametrize("structure", [False, True])
def test_a_frozen_resolver_changes_what_the_controller_reads_not_the_oils_flow(structure):
    """Joint 3's resolver stops counting at once while the joint moves (a kick of 0.01 rad/s): the controller's
    motor_state reads it still, and the actuator's flow takes the true speed of the actuator's side, as the oil does:
    the joint's on the rigid arm; with the structure the elastic joint's motor side θ̇, not the link's q̇, which its
    spring lets differ. Equal to the bit: both are states passed through."""
    s = HydraulicTracking(task="triangle", controller="p", reference="hold", kick=0.01, duration=0.1)
    s.station.encoder_faults = [EncoderFault(joint=2, time=0.0)]
    if structure:
        s.station.elastic_joints = Titan2Structure()
    kp = s.hold_kv * RestHolding(s)["rated_torque"]  # every joint at 1 1/s (no search: a frozen resolver fails it)
    diagram, handles = MakeTitan2Diagram(s, {"kp": kp, "ki": np.zeros(6)})
    sim = Simulator(diagram)
    context = sim.get_mutable_context()
    _initialize(diagram, handles, s, context)
    sim.Initialize()
    _initialize(diagram, handles, s, context)
    sim.AdvanceTo(0.02)
    station_ctx = handles.station.diagram.GetMyContextFromRoot(context)
    link = handles.station.diagram.GetOutputPort("joint_state").Eval(station_ctx)
    read = handles.station.diagram.GetOutputPort("motor_state").Eval(station_ctx)
    flow_speed = handles.hydraulics.GetInputPort("joint_state").Eval(handles.hydraulics.GetMyContextFromRoot(context))
    truth = link
    if structure:
        motors = handles.station.elastic_motors
        truth = motors.GetMyContextFromRoot(context).get_discrete_state(0).CopyToVector()
        assert abs(truth[8] - link[8]) > 1e-6  # [rad/s]: the two sides of joint 3's spring move apart
    assert abs(truth[8]) > 1e-4 and read[8] == 0.0  # [rad/s]: joint 3 moves; its frozen resolver reads no speed
    assert flow_speed[8] == truth[8]
