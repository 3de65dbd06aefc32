"""The physical world of every scenario: an arm on an instrumented, compliant base.

``MakeStation(config)`` returns a Diagram holding the MultibodyPlant (arm, optional tool,
mount), the joint friction and the drives, and exports ground truth next to the
signals a controller may use.

Exported input ports (by name):
    motor_torque_command: Motor-side torque command per joint [N·m] (actuation "drive").
    speed_reference: The drives' speed references θ̇_ref, joint units [rad/s] (actuation "servo"; from
        ``plants/servo.py``'s ``ServoPositionLoop``).
    torque_feedforward: The drives' torque feedforward τ_ff, joint side [N·m] (actuation "servo").
    desired_position, desired_velocity: q_d (6) [rad] and v_d (6) [rad/s] for Drake's built-in joint PD
        (actuation "builtin_pd").
    applied_spatial_force: Optional external wrenches on bodies (Drake's abstract
        list of ExternallyAppliedSpatialForce), e.g. a known load on the EE.

Exported output ports:
    joint_state: Arm joint [q (rad); v (rad/s)] (12), link side.
    motor_state: The encoders [θ (rad); θ̇ (rad/s)] (12): motor side over the gear ratio with
        elastic joints (``plants/elastic_joints.py``), else equal to joint_state.
    true_motor_state: The motor side's true state [θ (rad); θ̇ (rad/s)] (12), motor_state before any encoder
        fault: what an actuator outside the station (``plants/hydraulic_actuator.py``) moves with.
    spring_torque: Elastic joints only: the torque each joint spring puts on its link [N·m].
    measured_motor_torque: Drive's motor torque readout, motor side [N·m] (drive and servo; the servo's is
        noise-free).
    saturated: 1.0 per joint where the drive clamped the command (drive only; a Python output).
    saturation_excess: Command minus applied motor torque [N·m] per joint, nonzero where the drive
        clamped (drive and servo; Drake primitives or a state, what a per-tick logger should read).
    true_base_wrench: F_Bo_B, wrench the arm exerts on the sensor, [τ (N·m); f (N)].
    true_joint_torque: Torque each arm joint transmits to its child link [N·m].
    true_sensor_wrench, mount_deflection, true_cell_forces, true_gauge_strains: see
        ``plants/ground_truth.py`` (mount dependent).
    plant_state: Full plant state (mount joints first, then the arm) [m, rad, m/s, rad/s].
    contact_results, body_poses: The plant's (abstract), for contact ground truth.

Examples:
    >>> from basesense.plants.station import MakeStation, StationConfig
    >>> station = MakeStation(StationConfig(arm="puma560", mount="six_axis"))
    >>> station.diagram.HasOutputPort("true_base_wrench")
    True
"""

import contextlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np
from pydrake.geometry import Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import PdControllerGains, SpatialInertia
from pydrake.systems.framework import Context, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, MatrixGain, Multiplexer, PassThrough, Saturation

from basesense.plants.arm_profile import BUILTIN_ARMS, LoadArm
from basesense.plants.chain_sensor import InsertChainSensor
from basesense.plants.compliant_mount import AddCompliantMount, MountHandles
from basesense.plants.drive import Drive, DriveConfig
from basesense.plants.elastic_joints import SPRING_EFFORT_LIMIT, ElasticJointConfig, ElasticJointMotors
from basesense.plants.encoder_faults import EncoderFault, FaultyEncoders
from basesense.plants.friction import ExplicitFrictionTorque, FrictionAnchor, FrictionConfig, LoadFrictionConfig
from basesense.plants.ground_truth import GroundTruth
from basesense.plants.mount_load_cells import LoadCellMountConfig
from basesense.plants.mounts import MOUNT_TYPES, MountConfig, MountName
from basesense.plants.servo import IndustrialServoConfig
from basesense.plants.validation import ConfigError, KindShorthand, check_choice, check_scalar, check_vector, show

#: The built-in arms (``StationConfig.arm`` also takes a profile's path: ``plants/arm_profile.py``).
ARMS = BUILTIN_ARMS
ACTUATIONS = ("drive", "builtin_pd", "servo")
#: The longest plant step accepted [s]: ten steps per period of the load cells' lowest mount mode (9 Hz) need
#: <= 11 ms; every controller of the papers runs at 4 ms or faster.
MAX_TIME_STEP = 1e-2


@dataclass
class ToolConfig:
    """Optional payload or tool rigidly attached at the TCP frame.

    Attributes:
        mass: Tool mass [kg]; 0 means no tool (2-5 kg typical).
        p_TcpToolcm: COM of the tool in the TCP frame [m].
        radius: Radius of the solid sphere used for its inertia [m].
    """

    mass: float = 0.0
    p_TcpToolcm: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.05])
    radius: float = 0.04

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        check_scalar("tool.mass", self.mass, nonnegative=True)
        check_vector("tool.p_TcpToolcm", self.p_TcpToolcm, size=3)
        check_scalar("tool.radius", self.radius, positive=True)


@dataclass
class StationConfig(KindShorthand):
    """Everything that defines the physical world of a scenario.

    Attributes:
        arm: ``puma560``, ``tx90l``, ``icub`` (the iCub right arm; its F/T sensor is built into the upper
            arm and exported as ``true_chain_sensor_wrench``; stand it on the ``ideal`` mount, a rigid stand) or
            ``titan2`` (the Schilling Titan II: ungeared, its ``motor_torque_command`` is the joint torque,
            from ``plants/hydraulic_actuator.py``), ``ur10``, or the path of any arm's profile (a URDF and its
            drive data: ``plants/arm_profile.py``).
        mount: The base: a mount config of ``plants/mounts.py`` (``SixAxisMountConfig``, ``LoadCellMountConfig``,
            ``SpokePlateMountConfig``, ``IdealMountConfig``: a weld read through its reaction force,
            ``ForcePlateMountConfig``, ...), in
            YAML by its tag; a kind's name (``"load_cells"``) assigned here or written in YAML is that config
            at its defaults.
        time_step: Plant discrete step [s]; 0 builds a continuous plant for analysis
            (mount springs as force elements, no static friction).
        q0: Initial joint angles [rad].
        tool: Optional tool at the TCP.
        friction_file: Friction YAML; None: the arm's packaged default (its profile's).
        friction_scale: Multiplies the static (breakaway) and Coulomb levels of every joint
            (1: the file's values; 2: "friction doubled"); viscous friction unchanged.
        friction_added: Added to each joint's static and Coulomb levels, after ``friction_scale`` [N·m] (6), e.g.
            the seal friction a held load pressure adds (``diagrams/scenarios/titan2_tracking.py``); None: nothing.
        friction_enabled: False removes static, Coulomb and Stribeck friction (viscous
            friction stays as joint damping).
        actuation: ``drive`` (motor torque command through basesense.plants.drive.Drive),
            ``builtin_pd`` (Drake's PD on the motor actuators, no Python system) or ``servo`` (the
            industrial drive's speed loop of ``plants/servo.py``: a speed reference in, needs elastic joints).
        builtin_pd_kp: Joint-side PD stiffness for builtin_pd [N·m/rad].
        builtin_pd_kd: Joint-side PD damping for builtin_pd [N·m·s/rad].
        drive: Drive electronics.
        servo: The drives' speed loop (and the tuning of the controller's position loop) for ``servo``.
        chain_sensor_link: 0, or k in 1..6 to put a six-axis F/T sensor between joint k and
            link k (``plants/chain_sensor.py``; exported as ``true_chain_sensor_wrench``).
        contact_model: Drake's ``point``, ``hydroelastic`` or ``hydroelastic_with_fallback``
            (only geometry added through ``MakeStation(before_finalize=...)`` collides).
        encoder_faults: Encoders that stop counting (``plants/encoder_faults.py``): what ``motor_state``
            reports; none by default.
        elastic_joints: Elastic joints with motor-side encoders (``plants/elastic_joints.py``);
            needs the drive actuation and a discrete plant.
    """

    KIND_FIELDS: ClassVar[dict] = {"mount": MOUNT_TYPES}  # a kind's name is shorthand for that mount
    arm: str = "tx90l"
    mount: MountConfig = field(default_factory=LoadCellMountConfig)
    time_step: float = 4e-4
    q0: list[float] = field(default_factory=lambda: [0.0] * 6)
    tool: ToolConfig = field(default_factory=ToolConfig)
    friction_file: str | None = None
    friction_scale: float = 1.0
    friction_added: list[float] | None = None
    friction_enabled: bool = True
    actuation: str = "drive"
    builtin_pd_kp: list[float] = field(default_factory=lambda: [0.0] * 6)
    builtin_pd_kd: list[float] = field(default_factory=lambda: [0.0] * 6)
    drive: DriveConfig = field(default_factory=DriveConfig)
    servo: IndustrialServoConfig = field(default_factory=IndustrialServoConfig)
    chain_sensor_link: int = 0
    encoder_faults: list[EncoderFault] = field(default_factory=list)
    contact_model: str = "hydroelastic_with_fallback"
    elastic_joints: ElasticJointConfig = field(default_factory=ElasticJointConfig)

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        loaded = LoadArm(self.arm)  # refuses an unknown arm or a bad profile, naming the field
        check_choice("actuation", self.actuation, ACTUATIONS)
        check_scalar("time_step", self.time_step, nonnegative=True)
        if self.time_step > MAX_TIME_STEP:
            raise ConfigError(
                f"time_step: {show(self.time_step)} s is longer than {MAX_TIME_STEP:g} s; the mounts' "
                "lowest modes (9 Hz on the load cells) need ten steps per period or more"
            )
        check_scalar("friction_scale", self.friction_scale, nonnegative=True)
        if self.friction_added is not None:
            check_vector("friction_added", self.friction_added, size=6, nonnegative=True)
        q0 = check_vector("q0", self.q0, size=6)
        spec = loaded.spec
        for i, (qi, j) in enumerate(zip(q0, spec.joints, strict=True)):
            if not j.lower <= qi <= j.upper:
                raise ConfigError(
                    f"q0: joint {i + 1} at {np.degrees(qi):.1f} deg is outside its limits "
                    f"[{np.degrees(j.lower):.1f}, {np.degrees(j.upper):.1f}] deg"
                )
        self.tool.validate()
        self.drive.validate()
        check_vector("builtin_pd_kp", self.builtin_pd_kp, size=6, nonnegative=True)
        check_vector("builtin_pd_kd", self.builtin_pd_kd, size=6, nonnegative=True)
        if self.actuation == "builtin_pd" and self.time_step == 0:
            raise ConfigError("actuation: builtin_pd needs a discrete plant (time_step > 0)")
        self.mount.validate()
        check_choice("contact_model", self.contact_model, ("point", "hydroelastic", "hydroelastic_with_fallback"))
        if self.chain_sensor_link not in range(7):
            raise ConfigError(f"chain_sensor_link: {self.chain_sensor_link} is not 0 or in 1..6")
        if self.chain_sensor_link and spec.ft_sensor:
            raise ConfigError(
                f"chain_sensor_link: the {self.arm} arm has its F/T sensor built in (in its "
                f"{spec.ft_sensor}); leave it 0"
            )
        if (
            self.elastic_joints.enabled
            and loaded.profile.joint_stiffness is None
            and (self.elastic_joints.stiffness is None or self.elastic_joints.damping is None)
        ):
            raise ConfigError(
                f"elastic_joints.stiffness: the {self.arm} arm has no default joint stiffness and "
                "damping; give six values of each [N·m/rad, N·m·s/rad]"
            )
        self.elastic_joints.validate()
        if (
            self.elastic_joints.enabled
            and self.elastic_joints.motor_inertia is None
            and np.any(loaded.reflected_rotor_inertia() <= 0)
        ):
            raise ConfigError(
                f"elastic_joints.motor_inertia: the {self.arm} arm's joints have no rotor inertia "
                f"({loaded.reflected_rotor_inertia().tolist()} kg·m²); give the motor side's inertia of each "
                "spring (six values > 0 [kg·m²])"
            )
        if self.elastic_joints.enabled and (self.actuation == "builtin_pd" or self.time_step == 0):
            raise ConfigError(
                "elastic_joints.enabled: needs actuation 'drive' or 'servo' and a discrete plant (time_step > 0)"
            )
        self.servo.validate()
        if self.actuation == "servo" and not self.elastic_joints.enabled:
            raise ConfigError(
                "actuation: 'servo' holds the motor angles, so it needs elastic joints "
                "(elastic_joints.enabled: true); a rigid arm under it would be infinitely stiff"
            )
        if self.actuation == "servo" and self.drive.motor_torque_noise > 0:
            raise ConfigError("drive.motor_torque_noise: the servo's motor torque readout has no noise model; set 0")
        for i, fault in enumerate(self.encoder_faults):
            fault.validate(f"encoder_faults[{i}].")
        if self.encoder_faults and self.time_step <= 0:
            raise ConfigError("encoder_faults: a faulty encoder is sampled; it needs a discrete plant (time_step > 0)")
        if self.friction_file is not None and not Path(self.friction_file).is_file():
            raise ConfigError(f"friction_file: {self.friction_file!r} is not a file")
        _ResolveFriction(self)  # the friction file's fields, and friction against a continuous build

    def mount_config(self):
        """The mount's config (the variant ``mount`` holds)."""
        return self.mount

    def mount_name(self) -> str:
        """The mount's kind (``load_cells``, ...), for reports and names."""
        return MountName(self.mount)

    def use_arm(self, arm: str) -> None:
        """Puts ``arm`` (a built-in name or a profile's path) on this station, in place: an arm other than the one
        it holds stands at its profile's home pose where the profile gives one (else ``q0`` stays)."""
        if arm == self.arm:
            return
        home = LoadArm(arm).profile.home
        self.arm = arm
        if home is not None:
            self.q0 = list(home)


@dataclass
class Station:
    """The built station.

    Attributes:
        diagram: The Diagram with the exported ports listed in the module docstring.
        plant: Its MultibodyPlant.
        arm_instance: Model instance of the arm.
        arm_joints: The six arm joints.
        mount: Handles of the compliant mount (None for ideal).
        sensor_frame: The sensor frame B.
        tcp_frame: The TCP frame E.
        friction: The friction parameters in use.
        config: The config it was built from.
        extras: What ``before_finalize`` returned.
        elastic_motors: The ``ElasticJointMotors`` system (elastic joints only, else None).
    """

    diagram: object
    plant: object
    arm_instance: object
    arm_joints: list
    mount: MountHandles | None
    sensor_frame: object
    tcp_frame: object
    friction: FrictionConfig
    config: StationConfig
    extras: dict = field(default_factory=dict)
    elastic_motors: object = None

    def gear_ratios(self) -> np.ndarray:
        """G of the six motors (motor torque = joint torque / G)."""
        return np.array(
            [
                self.plant.GetJointActuatorByName(f"joint_{i + 1}_motor", self.arm_instance).default_gear_ratio()
                for i in range(6)
            ]
        )

    def effort_limits(self) -> np.ndarray:
        """The six motors' effort limits, joint side [N·m]."""
        return LoadArm(self.config.arm).effort_limits()  # as in the URDF

    def SetInitialState(
        self, root_context: Context, q0: Sequence[float] | None = None, mount_at_rest: bool = False
    ) -> None:
        """Sets arm joint angles q0 [rad] (default config.q0) and zero velocities.

        With ``mount_at_rest`` the compliant mount starts deflected to its static equilibrium
        under the arm's weight at q0 (else undeflected, and it rings at first). With elastic
        joints q0 is the motors' (the encoders'), and the links start where the springs hold
        them against gravity, q = q0 + K⁻¹ τ_g(q).
        """
        ctx = self.plant.GetMyMutableContextFromRoot(root_context)
        q = np.asarray(self.config.q0 if q0 is None else q0, dtype=float)
        self.plant.SetPositions(ctx, self.arm_instance, q)
        self.plant.SetVelocities(ctx, self.arm_instance, np.zeros(6))
        self._set_mount_and_motors(root_context, ctx, mount_at_rest)

    def _set_mount_and_motors(self, root_context, ctx, mount_at_rest: bool) -> None:
        q0 = self.plant.GetPositions(ctx, self.arm_instance)
        v0 = self.arm_joints[0].velocity_start()
        joints = self.elastic_motors is not None
        K = self.elastic_motors.stiffness() if joints else None
        if not (joints or (mount_at_rest and self.mount is not None)):
            return
        # Static equilibrium by fixed-point iteration (the springs dominate gravity's stiffness):
        # the mount K_m x = τ_g(x); elastic joints: the motors stay at q0 and the links hang at
        # q = q0 + K⁻¹ τ_g(q).
        dofs = [j.velocity_start() for j in self.mount.joints] if mount_at_rest and self.mount is not None else []
        x, q = np.zeros(len(dofs)), q0.copy()
        for _ in range(100):
            for joint, xi in zip(self.mount.joints if dofs else [], x, strict=True):
                joint.set_translation(ctx, xi) if hasattr(joint, "set_translation") else joint.set_angle(ctx, xi)
            self.plant.SetPositions(ctx, self.arm_instance, q)
            tau_g = self.plant.CalcGravityGeneralizedForces(ctx)
            x_new = tau_g[dofs] / self.mount.stiffness if dofs else x
            q_new = q0 + tau_g[v0 : v0 + 6] / K if joints else q
            if max(np.max(np.abs(x_new - x), initial=0.0), np.max(np.abs(q_new - q))) < 1e-15:
                break
            x, q = x_new, q_new
        else:
            raise RuntimeError("static equilibrium (mount, elastic joints): fixed-point iteration did not converge")
        if joints:
            self.elastic_motors.GetMyMutableContextFromRoot(root_context).SetDiscreteState(0, np.r_[q0, np.zeros(6)])


#: Callables ``hook(builder, scene_graph, config)`` that MakeStation calls for each station it builds, after the
#: wiring and before the station's diagram is built: how a recording (``basesense.diagrams.analysis.recording``)
#: draws every arm a command simulates without each scenario taking a visualizer. Use ``StationHook``.
_STATION_HOOKS: list = []


@contextlib.contextmanager
def StationHook(hook):
    """While the ``with`` block runs, ``hook(builder, scene_graph, config)`` is called for each station
    ``MakeStation`` builds (``builder``: the one the station's systems are in; ``config``: its StationConfig).

    Examples:
        >>> from basesense.plants.station import MakeStation, StationConfig, StationHook
        >>> seen = []
        >>> with StationHook(lambda builder, scene_graph, config: seen.append(config.arm)):
        ...     _ = MakeStation(StationConfig(arm="tx90l"))
        >>> seen
        ['tx90l']
    """
    _STATION_HOOKS.append(hook)
    try:
        yield hook
    finally:
        _STATION_HOOKS.remove(hook)


def MakeStation(
    config: StationConfig,
    builder: DiagramBuilder | None = None,
    before_finalize: Callable[[MultibodyPlant], None] | None = None,
) -> Station:
    """Builds the arm-on-mount world described by ``config``.

    The steps, each a function below: the friction in use (``_ResolveFriction``); the plant, the mount
    and the arm on it (``_AddArmOnMount``); the arm's joints and motors (``_ConfigureMotors``); the
    friction actuators (``_AddFrictionActuators``); the caller's fixtures and Finalize; then the wiring:
    actuation through the drive (``_WireActuation``), the actuators' desired states and the friction
    anchor (``_WireDesiredStates``), the mount's rest (``_WireMount``), the ground truth
    (``_AddGroundTruth``) and the exported ports (``_ExportPorts``).

    Args:
        config: Validated here.
        builder: Optional; when given, systems are added to it and its ports are not
            exported (``Station.diagram`` is then None and the caller wires by name).
        before_finalize: Optional ``f(plant, arm_instance, tcp_frame) -> dict`` called before
            the plant is finalized (tools, fixtures, contact geometry); its result is
            ``Station.extras``.

    Returns:
        Station.

    Examples:
        >>> from basesense.plants.station import MakeStation, StationConfig
        >>> st = MakeStation(StationConfig(arm="tx90l", mount="spoke_plate"))
        >>> st.plant.num_positions()
        12
    """
    config.validate()
    friction = _ResolveFriction(config)
    own_builder = builder is None
    builder = builder or DiagramBuilder()
    plant_config = MultibodyPlantConfig(
        time_step=config.time_step,
        discrete_contact_approximation="sap",
        use_sampled_output_ports=False,
        contact_model=config.contact_model,
    )
    plant, scene_graph = AddMultibodyPlant(plant_config, builder)
    arm = _AddArmOnMount(plant, config)
    elastic = _ConfigureMotors(plant, config, arm, friction)
    anchor = _AddFrictionActuators(plant, config, arm, friction)
    extras = before_finalize(plant, arm.instance, arm.tcp_frame) if before_finalize else {}
    plant.Finalize()

    wiring = _WireActuation(builder, plant, config, arm, elastic)
    motor_des = _WireDesiredStates(builder, plant, config, arm, friction, anchor, wiring)
    _WireMount(builder, plant, config, arm.mount)
    truth = _AddGroundTruth(builder, plant, config, arm)
    for hook in list(_STATION_HOOKS):
        hook(builder, scene_graph, config)

    diagram = None
    if own_builder:
        diagram = _ExportPorts(builder, plant, scene_graph, config, wiring, motor_des, truth)
    station = Station(
        diagram,
        plant,
        arm.instance,
        arm.joints,
        arm.mount,
        arm.sensor_frame,
        arm.tcp_frame,
        friction,
        config,
        extras,
        wiring.elastic_motors,
    )
    if diagram is not None:
        plant.SetDefaultPositions(arm.instance, np.asarray(config.q0, dtype=float))
    return station


def _ResolveFriction(config: StationConfig) -> FrictionConfig:
    """The friction in use: the arm's file, scaled, or viscous only when friction is off."""
    friction = LoadFrictionConfig(config.arm, config.friction_file)
    for name in ("breakaway_pos", "breakaway_neg", "coulomb_pos", "coulomb_neg"):
        added = [0.0] * 6 if config.friction_added is None else config.friction_added
        setattr(
            friction, name, [config.friction_scale * x + a for x, a in zip(getattr(friction, name), added, strict=True)]
        )
    if not config.friction_enabled:
        friction = FrictionConfig(viscous=list(friction.viscous))
    if config.time_step <= 0 and np.any(friction.has_friction()):
        raise ConfigError(
            "friction_enabled: static friction needs a discrete plant; set it false "
            "for a continuous (time_step: 0) build"
        )
    return friction


@dataclass
class _Arm:
    """What ``_AddArmOnMount`` put in the plant."""

    instance: object
    mount: MountHandles | None
    sensor_frame: object
    base_weld: object
    tcp_frame: object
    joints: list
    motors: list
    spec: object


def _AddArmOnMount(plant, config: StationConfig) -> _Arm:
    """The mount (none for ``ideal``), the arm welded on its sensor frame B, and the station's tool sphere."""
    mount = None
    if not config.mount.COMPLIANT:
        sensor_frame = plant.world_frame()
    else:
        mc = config.mount_config()
        mount = AddCompliantMount(
            plant, "mount", mc.stiffness(), top_mass=mc.top_mass, p_BoCo_B=mc.p_BoCo_B(), top_radius=mc.top_radius
        )
        sensor_frame = mount.top_body.body_frame()
    loaded = LoadArm(config.arm)
    text = loaded.urdf_text
    if config.chain_sensor_link:
        text = InsertChainSensor(text, config.chain_sensor_link)
    arm_instance = Parser(plant).AddModelsFromString(text, "urdf")[0]
    base_weld = plant.WeldFrames(sensor_frame, plant.GetFrameByName("base_link", arm_instance))
    spec = loaded.spec
    tcp_frame = plant.GetFrameByName(spec.tcp, arm_instance)
    if config.tool.mass > 0:
        G = SpatialInertia.SolidSphereWithMass(config.tool.mass, config.tool.radius)
        tool = plant.AddRigidBody("tool", arm_instance, G)
        plant.RegisterVisualGeometry(
            tool, RigidTransform(), Sphere(config.tool.radius), "tool_visual", np.array([0.3, 0.5, 0.8, 1.0])
        )
        plant.WeldFrames(tcp_frame, tool.body_frame(), RigidTransform(config.tool.p_TcpToolcm))
    joints = [plant.GetJointByName(f"joint_{i + 1}", arm_instance) for i in range(6)]
    motors = [plant.GetJointActuatorByName(f"joint_{i + 1}_motor", arm_instance) for i in range(6)]
    return _Arm(arm_instance, mount, sensor_frame, base_weld, tcp_frame, joints, motors, spec)


@dataclass
class _ElasticJoints:
    """The joint springs' gains and the rotor inertias moved to the motor side (elastic joints only)."""

    K: np.ndarray
    D: np.ndarray
    rotor_B: np.ndarray


def _ConfigureMotors(plant, config: StationConfig, arm: _Arm, friction: FrictionConfig) -> _ElasticJoints | None:
    """Viscous friction as joint damping; with elastic joints the motor actuators become the joint springs;
    with ``builtin_pd`` actuation the motors get Drake's PD gains."""
    for joint, b in zip(arm.joints, friction.viscous, strict=True):
        joint.set_default_damping(float(b))
    elastic = None
    if config.elastic_joints.enabled:
        # The motor actuator becomes the joint spring (module plants/elastic_joints.py); the rotor
        # inertia moves to ElasticJointMotors.
        K_spring, D_spring = config.elastic_joints.resolved(config.arm)
        rotor_B = config.elastic_joints.motor_side_inertia(
            [m.default_rotor_inertia() * m.default_gear_ratio() ** 2 for m in arm.motors]
        )
        for motor, k, d in zip(arm.motors, K_spring, D_spring, strict=True):
            motor.set_controller_gains(PdControllerGains(p=float(k), d=float(d)))
            motor.set_effort_limit(SPRING_EFFORT_LIMIT)
            motor.set_default_rotor_inertia(0.0)
        elastic = _ElasticJoints(K_spring, D_spring, rotor_B)
    if config.actuation == "builtin_pd":
        for motor, kp, kd in zip(arm.motors, config.builtin_pd_kp, config.builtin_pd_kd, strict=True):
            motor.set_controller_gains(PdControllerGains(p=float(kp), d=float(kd)))
    return elastic


def _AddFrictionActuators(plant, config: StationConfig, arm: _Arm, friction: FrictionConfig):
    """Static and Coulomb friction as a second, implicit PD actuator per joint with an effort limit at the
    breakaway torque (CONVENTIONS.md: SAP holds it exactly below breakaway). Returns the FrictionAnchor or None."""
    limit, _ = friction.limit_and_bias()
    anchor = None
    if config.time_step <= 0:
        return anchor
    if not np.any(friction.has_friction()):
        kp_f, kd_f = np.zeros(6), np.zeros(6)
    elif friction.stick_model == "anchor":
        anchor = FrictionAnchor(friction, config.time_step)
        kp_f, kd_f = anchor.friction_gains()
    else:
        kp_f, kd_f = np.zeros(6), np.full(6, friction.damper_gain)
    for joint, motor, e, kp, kd in zip(arm.joints, arm.motors, limit, kp_f, kd_f, strict=True):
        act = plant.AddJointActuator(f"{joint.name()}_friction", joint, max(e, 1e-9))
        # drake 1.51 takes a joint's reflected inertia from the last actuator added to it:
        # repeat the motor's rotor inertia and gear ratio, or the rotor would vanish from
        # the mass matrix (test_discrete_station_keeps_the_reflected_rotor_inertia).
        act.set_default_rotor_inertia(motor.default_rotor_inertia())
        act.set_default_gear_ratio(motor.default_gear_ratio())
        # Every friction actuator must be PD-controlled, even where there is no static
        # friction (e = 0: negligible d, effort 1e-9): in drake 1.51 a joint with two
        # actuators without PD gains (or with p = d = 0) receives no actuation at all,
        # so a frictionless joint would ignore its motor (test_station_actuation).
        act.set_controller_gains(PdControllerGains(p=float(kp), d=float(kd) if e > 0 else 1e-9))
    return anchor


@dataclass
class _Wiring:
    """The systems of the actuation path (``_WireActuation``)."""

    act_mux: object
    arm_state: object
    drive: object = None
    elastic_motors: object = None
    n_arm_act: int = 6
    command: object = None
    excess: object = None
    measured: object = None
    servo_inputs: tuple = ()


def _AxisInertia(plant, config: StationConfig, arm: _Arm, rotor_B: np.ndarray) -> np.ndarray:
    """B + M_ii(q0) per arm joint [kg·m²]: the inertia a drive's speed loop is tuned on (``plants/servo.py``)."""
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, arm.instance, np.asarray(config.q0, dtype=float))
    v0 = arm.joints[0].velocity_start()
    return rotor_B + np.diag(plant.CalcMassMatrix(ctx))[v0 : v0 + 6]


def _WireServo(builder, plant, config: StationConfig, arm: _Arm, elastic: _ElasticJoints, act_mux) -> _Wiring:
    """The servo's drives: the elastic joints' motors with their speed loops (``plants/servo.py``), readouts in
    Drake primitives (applied torque over G, command minus applied over G: motor side)."""
    G = np.array([m.default_gear_ratio() for m in arm.motors])
    effort = np.array([j.effort for j in arm.spec.joints])
    Kv = config.servo.speed_gains(_AxisInertia(plant, config, arm, elastic.rotor_B))
    motors = builder.AddNamedSystem(
        "elastic_joint_motors",
        ElasticJointMotors(elastic.K, elastic.D, elastic.rotor_B, config.time_step, speed_gain=Kv, effort_limit=effort),
    )
    v_ref = builder.AddNamedSystem("servo_speed_reference", PassThrough(6))
    tau_ff = builder.AddNamedSystem("servo_torque_feedforward", PassThrough(6))
    builder.Connect(v_ref.get_output_port(), motors.GetInputPort("speed_reference"))
    builder.Connect(tau_ff.get_output_port(), motors.GetInputPort("torque_feedforward"))
    Ginv = np.diag(1.0 / G)
    measured = builder.AddNamedSystem("servo_measured_motor_torque", MatrixGain(np.hstack([Ginv, np.zeros((6, 6))])))
    excess = builder.AddNamedSystem("servo_saturation_excess", MatrixGain(np.hstack([np.zeros((6, 6)), Ginv])))
    builder.Connect(motors.GetOutputPort("drive_torque"), measured.get_input_port())
    builder.Connect(motors.GetOutputPort("drive_torque"), excess.get_input_port())
    spring_ff = builder.AddNamedSystem("spring_feedforward_zero", ConstantVectorSource(np.zeros(6)))
    builder.Connect(spring_ff.get_output_port(), act_mux.get_input_port(0))
    return _Wiring(act_mux, None, elastic_motors=motors, excess=excess, measured=measured, servo_inputs=(v_ref, tau_ff))


def _WireActuation(builder, plant, config: StationConfig, arm: _Arm, elastic: _ElasticJoints | None) -> _Wiring:
    """Arm actuation [motor (6), friction feedforward (6) = 0] from the drive (or the elastic joints' motors,
    or zero for built-in PD), and the arm's state passed through."""
    n_arm_act = plant.num_actuated_dofs(arm.instance)
    act_mux = builder.AddNamedSystem("arm_actuation_mux", Multiplexer([6, n_arm_act - 6] if n_arm_act > 6 else [6]))
    builder.Connect(act_mux.get_output_port(), plant.get_actuation_input_port(arm.instance))
    if n_arm_act > 6:
        zeros = builder.AddNamedSystem("friction_feedforward", ConstantVectorSource(np.zeros(6)))
        builder.Connect(zeros.get_output_port(), act_mux.get_input_port(1))
    drive = elastic_motors = command = excess = None
    wiring = None
    if config.actuation == "servo":
        wiring = _WireServo(builder, plant, config, arm, elastic, act_mux)
        elastic_motors = wiring.elastic_motors
    elif config.actuation == "drive":
        G = np.array([m.default_gear_ratio() for m in arm.motors])
        effort = np.array([j.effort for j in arm.spec.joints])
        # The drive's torque path in Drake primitives (clamp, gear: no Python per step); the Python Drive
        # gives the readouts (measured motor torque, saturation flags), evaluated only where pulled, and the
        # clamp's excess (command - applied) [N·m] flags saturation for a C++ logger.
        drive = builder.AddNamedSystem("drive", Drive(config.drive, G, effort, config.time_step))
        command = builder.AddNamedSystem("drive_command", PassThrough(6))
        clamp = builder.AddNamedSystem("drive_clamp", Saturation(-drive.motor_limit(), drive.motor_limit()))
        gear = builder.AddNamedSystem("drive_gear", MatrixGain(np.diag(G)))
        excess_mux = builder.AddNamedSystem("drive_excess_mux", Multiplexer([6, 6]))
        excess = builder.AddNamedSystem("drive_saturation_excess", MatrixGain(np.hstack([np.eye(6), -np.eye(6)])))
        builder.Connect(command.get_output_port(), drive.GetInputPort("motor_torque_command"))
        builder.Connect(command.get_output_port(), clamp.get_input_port())
        builder.Connect(clamp.get_output_port(), gear.get_input_port())
        builder.Connect(command.get_output_port(), excess_mux.get_input_port(0))
        builder.Connect(clamp.get_output_port(), excess_mux.get_input_port(1))
        builder.Connect(excess_mux.get_output_port(), excess.get_input_port())
        if elastic is not None:
            elastic_motors = builder.AddNamedSystem(
                "elastic_joint_motors", ElasticJointMotors(elastic.K, elastic.D, elastic.rotor_B, config.time_step)
            )
            builder.Connect(gear.get_output_port(), elastic_motors.GetInputPort("joint_torque"))
            spring_ff = builder.AddNamedSystem("spring_feedforward_zero", ConstantVectorSource(np.zeros(6)))
            builder.Connect(spring_ff.get_output_port(), act_mux.get_input_port(0))
        else:
            builder.Connect(gear.get_output_port(), act_mux.get_input_port(0))
    else:
        motor_ff = builder.AddNamedSystem("motor_feedforward_zero", ConstantVectorSource(np.zeros(6)))
        builder.Connect(motor_ff.get_output_port(), act_mux.get_input_port(0))

    arm_state = builder.AddNamedSystem("arm_state_passthrough", MatrixGain(np.eye(12)))
    builder.Connect(plant.get_state_output_port(arm.instance), arm_state.get_input_port())
    if elastic is not None:
        builder.Connect(arm_state.get_output_port(), elastic_motors.GetInputPort("joint_state"))
    if wiring is not None:
        wiring.arm_state, wiring.n_arm_act = arm_state, n_arm_act
        return wiring
    return _Wiring(act_mux, arm_state, drive, elastic_motors, n_arm_act, command, excess)


def _WireDesiredStates(
    builder, plant, config: StationConfig, arm: _Arm, friction: FrictionConfig, anchor, wiring: _Wiring
):
    """Desired state of the arm's actuators [q_d motors, q_d friction, v_d motors, v_d friction] and the
    friction anchor's loop. Returns the built-in PD's desired-state mux (exported) or None."""
    if config.time_step <= 0:
        return None
    nv = plant.num_velocities()
    arm_v0 = arm.joints[0].velocity_start()
    to_generalized = np.zeros((nv, 6))
    to_generalized[arm_v0 : arm_v0 + 6, :] = np.eye(6)
    motor_des = builder.AddNamedSystem("motor_desired_state_mux", Multiplexer([6, 6]))
    fric_des_mux = builder.AddNamedSystem("desired_state_mux", Multiplexer([12, 12]))
    perm = np.zeros((24, 24))
    for k in range(6):
        perm[k, k] = 1  # q_d motor
        perm[6 + k, 12 + k] = 1  # q_d friction
        perm[12 + k, 6 + k] = 1  # v_d motor
        perm[18 + k, 18 + k] = 1  # v_d friction
    permute = builder.AddNamedSystem("desired_state_order", MatrixGain(perm))
    builder.Connect(fric_des_mux.get_output_port(), permute.get_input_port())
    builder.Connect(permute.get_output_port(), plant.get_desired_state_input_port(arm.instance))
    if wiring.elastic_motors is not None:
        builder.Connect(wiring.elastic_motors.GetOutputPort("spring_reference"), fric_des_mux.get_input_port(0))
        builder.RemoveSystem(motor_des)
        motor_des = None
    elif config.actuation == "drive":
        zero12 = builder.AddNamedSystem("motor_desired_zero", ConstantVectorSource(np.zeros(12)))
        builder.Connect(zero12.get_output_port(), fric_des_mux.get_input_port(0))
        builder.RemoveSystem(motor_des)
        motor_des = None
    else:
        builder.Connect(motor_des.get_output_port(), fric_des_mux.get_input_port(0))
    to_gf = builder.AddNamedSystem("friction_to_generalized", MatrixGain(to_generalized))
    builder.Connect(to_gf.get_output_port(), plant.get_applied_generalized_force_input_port())
    if anchor is not None:
        builder.AddNamedSystem("friction_anchor", anchor)
        select = np.zeros((6, wiring.n_arm_act))
        select[:, 6:] = np.eye(6)
        net = plant.get_net_actuation_output_port(arm.instance)
        if wiring.elastic_motors is None:
            fric_effort = builder.AddNamedSystem("friction_effort", MatrixGain(select))
            builder.Connect(net, fric_effort.get_input_port())
        else:
            # On a joint with two actuators Drake 1.51 reports the joint's total actuation (spring plus friction) in
            # both actuators' slots, so the friction's own effort is that total less the spring's torque.
            both = builder.AddNamedSystem("friction_effort_inputs", Multiplexer([wiring.n_arm_act, 6]))
            builder.Connect(net, both.get_input_port(0))
            builder.Connect(wiring.elastic_motors.GetOutputPort("spring_torque"), both.get_input_port(1))
            fric_effort = builder.AddNamedSystem("friction_effort", MatrixGain(np.hstack([select, -np.eye(6)])))
            builder.Connect(both.get_output_port(), fric_effort.get_input_port())
        builder.Connect(fric_effort.get_output_port(), anchor.GetInputPort("friction_effort"))
        builder.Connect(wiring.arm_state.get_output_port(), anchor.GetInputPort("joint_state"))
        builder.Connect(anchor.GetOutputPort("friction_desired_state"), fric_des_mux.get_input_port(1))
        explicit = builder.AddNamedSystem("friction_explicit_torque", ExplicitFrictionTorque(friction))
        builder.Connect(wiring.arm_state.get_output_port(), explicit.get_input_port())
        builder.Connect(explicit.get_output_port(), to_gf.get_input_port())
    else:
        zero = builder.AddNamedSystem("friction_desired_zero", ConstantVectorSource(np.zeros(12)))
        builder.Connect(zero.get_output_port(), fric_des_mux.get_input_port(1))
        bias = builder.AddNamedSystem("friction_bias", ConstantVectorSource(friction.explicit_torque(np.zeros(6))))
        builder.Connect(bias.get_output_port(), to_gf.get_input_port())
    return motor_des


def _WireMount(builder, plant, config: StationConfig, mount: MountHandles | None) -> None:
    """The mount's joints: no actuation, and their PD springs held about the rest state."""
    if mount is None:
        return
    if plant.num_actuated_dofs(mount.instance):
        zero6 = builder.AddNamedSystem("mount_actuation_zero", ConstantVectorSource(np.zeros(6)))
        builder.Connect(zero6.get_output_port(), plant.get_actuation_input_port(mount.instance))
    if config.time_step > 0:
        zero12m = builder.AddNamedSystem("mount_rest_state", ConstantVectorSource(np.zeros(12)))
        builder.Connect(zero12m.get_output_port(), plant.get_desired_state_input_port(mount.instance))


def _AddGroundTruth(builder, plant, config: StationConfig, arm: _Arm):
    """The ground-truth system (true base wrench, joint torques, cell forces, gauge strains, ...)."""
    chain_joint = None
    if config.chain_sensor_link:
        chain_joint = plant.GetJointByName(f"ft_sensor_{config.chain_sensor_link}", arm.instance)
    elif arm.spec.ft_sensor:  # built in (the iCub's upper arm): the weld to the sensor frame's body
        chain_joint = plant.GetJointByName(f"{arm.spec.ft_sensor}_weld", arm.instance)
    truth = builder.AddNamedSystem(
        "ground_truth", GroundTruth(plant, arm.joints, arm.base_weld, arm.mount, config.mount_config(), chain_joint)
    )
    builder.Connect(plant.get_reaction_forces_output_port(), truth.GetInputPort("reaction_forces"))
    builder.Connect(plant.get_state_output_port(), truth.GetInputPort("plant_state"))
    return truth


def _ExportPorts(builder, plant, scene_graph, config: StationConfig, wiring: _Wiring, motor_des, truth):
    """Exports the station's ports (module docstring) and builds its diagram."""
    elastic_motors = wiring.elastic_motors
    builder.ExportOutput(wiring.arm_state.get_output_port(), "joint_state")
    # The encoders: motor-side with elastic joints, else on the joint itself.
    encoders = (
        elastic_motors.GetOutputPort("motor_state")
        if elastic_motors is not None
        else wiring.arm_state.get_output_port()
    )
    builder.ExportOutput(encoders, "true_motor_state")  # for actuators outside the station (the Titan's hydraulics)
    if config.encoder_faults:  # only what the controller reads; the station's own loops see the truth
        faulty = builder.AddNamedSystem("faulty_encoders", FaultyEncoders(config.encoder_faults, config.time_step))
        builder.Connect(encoders, faulty.GetInputPort("motor_state"))
        encoders = faulty.GetOutputPort("motor_state")
    builder.ExportOutput(encoders, "motor_state")
    if elastic_motors is not None:
        builder.ExportOutput(elastic_motors.GetOutputPort("spring_torque"), "spring_torque")
    builder.ExportOutput(plant.get_state_output_port(), "plant_state")
    builder.ExportInput(plant.get_applied_spatial_force_input_port(), "applied_spatial_force")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")  # for visualizers
    for i in range(truth.num_output_ports()):
        port = truth.get_output_port(i)
        builder.ExportOutput(port, port.get_name())
    if wiring.drive is not None:
        builder.ExportInput(wiring.command.get_input_port(), "motor_torque_command")
        builder.ExportOutput(wiring.drive.GetOutputPort("measured_motor_torque"), "measured_motor_torque")
        builder.ExportOutput(wiring.drive.GetOutputPort("saturated"), "saturated")
        builder.ExportOutput(wiring.excess.get_output_port(), "saturation_excess")
    elif wiring.servo_inputs:
        builder.ExportInput(wiring.servo_inputs[0].get_input_port(), "speed_reference")
        builder.ExportInput(wiring.servo_inputs[1].get_input_port(), "torque_feedforward")
        builder.ExportOutput(wiring.measured.get_output_port(), "measured_motor_torque")
        builder.ExportOutput(wiring.excess.get_output_port(), "saturation_excess")
    elif motor_des is not None:
        builder.ExportInput(motor_des.get_input_port(0), "desired_position")
        builder.ExportInput(motor_des.get_input_port(1), "desired_velocity")
    diagram = builder.Build()
    diagram.set_name(f"station_{LoadArm(config.arm).name}_{config.mount_name()}")
    return diagram
