"""Valve-controlled hydraulic joint actuators (the Schilling Titan II of the BSC paper, §4).

Per joint, a servo valve feeds a rotary-equivalent actuator of displacement D [m³/rad] (a cylinder
on a linkage is the same to first order about a pose); the oil between valve and piston is a spring
(bulk modulus β over the trapped volume V):

    x_s = u / (1 + s / (2π f_s))      the spool follows the command u ∈ [-1, 1] (full opening at ±1)
    Q = K_q dz(x_s) r(P)             r = √((P_s − sign(x_s) P) / P_s) (``flow_law="orifice"``), or 1 ("linear")
    Ṗ = (4β / V) (Q − D q̇ − C P)      P the load pressure [Pa], C the leakage and flow-pressure coefficient
    τ = D P                          the torque on the joint [N·m]

The orifice law is the metering edges' turbulent flow (Merritt, ch. 5): a load pressure opposing the motion
throttles it. dz(x) = sign(x) max(|x| − δ, 0) is the spool's overlap δ (``deadband``, 0 by default: a servo valve is
critically lapped; an overlapped proportional valve passes no flow about its null); f_s is
``spool_bandwidth`` (None: no lag). So a held valve
(u = 0) is a torsional spring of stiffness k_h = 4 β D² / V [N·m/rad] with a
leak-off, and an open valve drives the joint at Q / D. The link on that spring is the structure's
lowest mode, ω_h = √(k_h / J): the "structural oscillation" whose onset the paper tunes its gains
by. The load pressure is bounded by the supply, |P| ≤ P_s (a relief); a command beyond ±1 is
clamped and flagged (``valve_saturated``), never silently.

The actuator is a discrete system at the plant step h, outside the station: its torque goes to
the station's ``motor_torque_command`` (the arm's gear ratios are 1 and its rotor inertias 0:
there is no motor), its input is the joint state. The pressure advances implicitly in its own
leak-off over a step h, with the joint speed q̇ now,

    P⁺ = (P + h (4β/V)(K_q u − D q̇)) / (1 + h (4β/V) C)

(with the orifice law its flow linearized about P, the slope K_c = K_q |u| / (2 P_s r) beside C). The
outputs take that step (from the stored P and spool and the speed the plant has now) and the update stores
it, so the plant's step, which reads this torque, and the pressure's alternate as symplectic Euler on the
oil spring: the pressure from the velocity just reached, the next velocity from that pressure. Stable for
ω_h h < 2, and without the growth of forward Euler: an earlier version advanced the pressure with the speed
of the step's start while the plant used the pressure of the step's start (|z| = √(1 + ω_h² h²) per step,
an anti-damping of ω_h h / 2 in damping ratio), which at the Titan's 417 µs plant step cut the P loop's Kp
limit to 62 % of the step-converged one (``tests/benchmarks/bench_titan2.py --part plant_step``). The
spool moves in the update, so the torque does not feed through from the valve command. The state is
kept as the torque D P [N·m], not the pressure: a sampled linearization perturbs each state in
proportion to its own size, and pressures of 10⁷ Pa beside a pressure at 0 would make that step
(1e-9 Pa) fall below the others' rounding, which fills the Jacobian with noise. Seal
friction is the station's joint friction (``plants/friction.py``, with stiction), on the link side.

Units: Pa, m³/rad, m³/s, N·m, rad, s.

Examples:
    >>> import numpy as np
    >>> from basesense.plants.hydraulic_actuator import HydraulicActuators, HydraulicConfig
    >>> cfg = HydraulicConfig(displacement=[1e-4] * 6, volume=[4e-4] * 6, valve_gain=[1e-4] * 6, leakage=[1e-13] * 6)
    >>> act = HydraulicActuators(cfg, period=1e-3)
    >>> round(float(cfg.oil_stiffness()[0]))  # 4 β D² / V [N·m/rad]
    100000
    >>> act.GetOutputPort("joint_torque").size()
    6
"""

from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem

from basesense.plants.arm_specs import arm_spec
from basesense.plants.station import Station
from basesense.plants.validation import ConfigError, check_choice, check_scalar, check_vector

#: The valve's flow laws (``HydraulicConfig.flow_law``).
FLOW_LAWS = ("linear", "orifice")


@dataclass
class HydraulicConfig:
    """The six actuators (joint-side, rotary-equivalent).

    Attributes:
        supply_pressure: P_s [Pa]; the load pressure's bound.
        bulk_modulus: β of the oil with its entrained air and hose compliance [Pa].
        displacement: D per joint [m³/rad] (torque per pressure).
        volume: V, the oil trapped between valve and piston per joint [m³].
        valve_gain: K_q per joint, the flow at full opening [m³/s].
        leakage: C per joint, leakage plus the valve's flow-pressure coefficient [m³/(s·Pa)].
        deadband: δ, the spool's overlap as a fraction of full opening [-] (the same on every joint).
        flow_law: "linear" (Q = K_q u, the valve linearized about its null) or "orifice" (Q = K_q u
            √((P_s − sign(u) P) / P_s): the metering edges' turbulent flow, supply to one chamber and the other to a
            tank at 0, so a load pressure helping the motion speeds it and one opposing it slows it; K_q is the
            no-load flow either way).
        spool_bandwidth: The spool's first-order bandwidth [Hz] (the command reaches the spool through
            1 / (1 + s / (2π f))); None: the spool follows the command at once.
    """

    supply_pressure: float = 20.7e6
    bulk_modulus: float = 1.0e9
    displacement: list[float] = field(default_factory=list)
    volume: list[float] = field(default_factory=list)
    valve_gain: list[float] = field(default_factory=list)
    leakage: list[float] = field(default_factory=list)
    deadband: float = 0.0
    flow_law: str = "linear"
    spool_bandwidth: float | None = None

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        check_scalar("supply_pressure", self.supply_pressure, positive=True)
        check_scalar("bulk_modulus", self.bulk_modulus, positive=True)
        for name in ("displacement", "volume", "valve_gain"):
            check_vector(name, getattr(self, name), size=6, positive=True)
        check_vector("leakage", self.leakage, size=6, nonnegative=True)
        check_scalar("deadband", self.deadband, nonnegative=True)
        if not self.deadband < 1.0:
            raise ConfigError(f"deadband: {self.deadband:g} leaves no opening (it is a fraction of full opening, < 1)")
        check_choice("flow_law", self.flow_law, FLOW_LAWS)
        if self.spool_bandwidth is not None:
            check_scalar("spool_bandwidth", self.spool_bandwidth, positive=True)

    def oil_stiffness(self) -> np.ndarray:
        """k_h = 4 β D² / V per joint [N·m/rad]: the held valve's torsional stiffness."""
        D, V = np.asarray(self.displacement, float), np.asarray(self.volume, float)
        return 4.0 * self.bulk_modulus * D**2 / V

    def torque_limit(self) -> np.ndarray:
        """D P_s per joint [N·m]: the most torque the supply can give."""
        return np.asarray(self.displacement, float) * self.supply_pressure


class HydraulicActuators(LeafSystem):
    """Six valve-controlled actuators, discrete at ``period`` [s]; see the module docstring.

    Input ports:
        valve_command: u per joint [-] (6), full opening at ±1.
        joint_state: [q (rad); q̇ (rad/s)] (12).

    Output ports:
        joint_torque: τ = D P [N·m] (6).
        load_pressure: P [Pa] (6).
        valve_saturated: 1.0 per joint where the last command was beyond ±1 (6).

    Examples:
        >>> import numpy as np
        >>> from basesense.plants.hydraulic_actuator import HydraulicActuators, HydraulicConfig
        >>> cfg = HydraulicConfig(displacement=[1e-4] * 6, volume=[4e-4] * 6, valve_gain=[1e-4] * 6,
        ...                       leakage=[0.0] * 6)
        >>> HydraulicActuators(cfg, 1e-3).GetInputPort("valve_command").size()
        6
    """

    def __init__(self, config: HydraulicConfig, period: float, initial_pressure=None):
        super().__init__()
        config.validate()
        if not period > 0:
            raise ConfigError(f"period: {period!r} s must be positive")
        self._h = h = float(period)
        self._c = 4.0 * config.bulk_modulus / np.asarray(config.volume, float)
        self._D = np.asarray(config.displacement, float)
        self._Kq = np.asarray(config.valve_gain, float)
        self._C = np.asarray(config.leakage, float)
        self._deadband = float(config.deadband)
        self._Ps = float(config.supply_pressure)
        self._orifice = config.flow_law == "orifice"
        # The spool's step response per period h: 1 - exp(-2π f h) of the way to the command (1: no lag).
        self._spool_step = 1.0 if config.spool_bandwidth is None else -np.expm1(-2 * np.pi * config.spool_bandwidth * h)
        P0 = np.zeros(6) if initial_pressure is None else check_vector("initial_pressure", initial_pressure, size=6)
        self._u = self.DeclareVectorInputPort("valve_command", 6)
        self._x = self.DeclareVectorInputPort("joint_state", 12)
        # State: [τ = D P (6) [N·m], saturated flags (6), spool position (6) [-]]: the pressure before this step's
        # joint speed is taken in (module docstring: the step is the outputs', the update stores it).
        self._state = self.DeclareDiscreteState(self.rest_state(self._D * np.clip(P0, -self._Ps, self._Ps)))
        self.DeclarePeriodicDiscreteUpdateEvent(self._h, 0.0, self._update)
        # The torque and the pressure depend on the state and the joint speed now, not on the valve command (the
        # spool moves in the update): no algebraic loop through a controller that reads the plant.
        now = {self.xd_ticket(), self._x.ticket()}
        self._torque = self.DeclareVectorOutputPort(
            "joint_torque", 6, lambda c, o: o.SetFromVector(self._D * self._stepped_pressure(c)), now
        )
        # The pressure is the torque's (cached) step over D, not a second evaluation of it.
        self.DeclareVectorOutputPort(
            "load_pressure", 6, lambda c, o: o.SetFromVector(self._torque.Eval(c) / self._D), now
        )
        self.DeclareVectorOutputPort(
            "valve_saturated",
            6,
            lambda c, o: o.SetFromVector(c.get_discrete_state(self._state).get_value()[6:12]),
            {self.xd_ticket()},
        )

    def _P(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).get_value()[:6] / self._D

    def state_index(self) -> int:
        """Discrete state group [τ = D P (6) [N·m]; saturated flags (6); spool position (6) [-]]: set it with
        ``rest_state`` to start from a holding pressure."""
        return int(self._state)

    def rest_state(self, torque, spool=None) -> np.ndarray:
        """The discrete state of a rest: joint torques ``torque`` = D P [N·m] (6), the spool at ``spool`` [-] (6;
        None: at its null), no saturation."""
        spool = np.zeros(6) if spool is None else np.clip(np.asarray(spool, float), -1.0, 1.0)
        return np.concatenate([np.asarray(torque, float), np.zeros(6), spool])

    def _stepped_pressure(self, context) -> np.ndarray:
        """P⁺ [Pa]: the stored pressure advanced one step h by the stored spool's flow and the joint speed now."""
        spool = context.get_discrete_state(self._state).get_value()[12:]
        u = np.sign(spool) * np.maximum(np.abs(spool) - self._deadband, 0.0)
        qdot = self._x.Eval(context)[6:]
        h, c, P = self._h, self._c, self._P(context)
        if self._orifice:
            # Q = K_q u √((P_s − sign(u) P) / P_s), linearized about the stored P so that its flow-pressure slope
            # K_c = K_q |u| / (2 P_s √·) enters implicitly beside the leakage (the root floored where the load
            # pressure reaches the supply, whose flow is zero).
            root = np.sqrt(np.maximum((self._Ps - np.sign(u) * P) / self._Ps, 1e-6))
            kc = self._Kq * np.abs(u) / (2.0 * self._Ps * root)
            P = (P + h * c * (self._Kq * u * root + kc * P - self._D * qdot)) / (1.0 + h * c * (self._C + kc))
        else:
            P = (P + h * c * (self._Kq * u - self._D * qdot)) / (1.0 + h * c * self._C)
        return np.clip(P, -self._Ps, self._Ps)

    def _update(self, context, state) -> None:
        u_cmd = self._u.Eval(context)
        spool = context.get_discrete_state(self._state).get_value()[12:]
        spool = spool + self._spool_step * (np.clip(u_cmd, -1.0, 1.0) - spool)
        flags = (np.abs(u_cmd) > 1.0).astype(float)
        state.get_mutable_vector(self._state).SetFromVector(np.concatenate([self._torque.Eval(context), flags, spool]))


def AddHydraulicActuators(
    builder: DiagramBuilder, station_system: Diagram, station: Station, *, config: HydraulicConfig
) -> HydraulicActuators:
    """Adds ``HydraulicActuators`` named "hydraulics" between the station's true motor state and its motor torque
    command (the arm must have gear ratio 1: the torque passes as it is). Returns it; its ``valve_command`` input is the
    controller's.

    Raises:
        ConfigError: the arm has a gear (its drive would scale the actuator's torque).
    """
    if not np.allclose(station.gear_ratios(), 1.0):
        raise ConfigError(
            f"hydraulic: the {station.config.arm} arm has gears {station.gear_ratios().tolist()}; "
            "a hydraulic arm's joints are ungeared (gear ratio 1)"
        )
    act = builder.AddNamedSystem("hydraulics", HydraulicActuators(config, station.config.time_step))
    # The actuator drives the motor side: with elastic joints (the structure of ``plants/titan2_structure.py``) the
    # piston moves with θ, before the structure's spring; without them it is the joint state. The true one: an
    # encoder fault changes what the controller reads, not the oil's flow.
    builder.Connect(station_system.GetOutputPort("true_motor_state"), act.GetInputPort("joint_state"))
    builder.Connect(act.GetOutputPort("joint_torque"), station_system.GetInputPort("motor_torque_command"))
    return act


#: The Titan II's reference pose [rad], [EST]: the upper arm raised 30 deg, the forearm 30 deg below it, the wrist
#: level; the pose its actuators' damping is set at and the tracking tasks start from.
TITAN2_REFERENCE_POSE = np.radians([0.0, -30.0, 60.0, -30.0, 0.0, 0.0]).tolist()
#: M_ii of the Titan II model at that pose [kg·m²], [DER: from its URDF; a test recomputes them].
TITAN2_REFERENCE_INERTIA = np.array([50.152, 38.577, 10.894, 0.262, 0.130, 0.005])
#: Damping ratio of each joint's oil-column mode at the reference pose in the earlier, fitted valve
#: (``TITAN2_FITTED_VALVE``), read as the paper's "high inherent damping"; 0.3.
TITAN2_OIL_DAMPING_RATIO = 0.3


#: Seal friction's rise with the load pressure, as a fraction of the load torque D |P| [-] [EST]: a piston seal's
#: friction grows with the pressure across it, μ_s · (contact width b) · (pressure) around the bore, which over the
#: pressure's force on the piston is 4 μ_s b / d: 1.6 % for μ_s = 0.1 on a 2 mm lip in a 50 mm bore; 2 % here.
TITAN2_SEAL_PRESSURE_FRICTION = 0.02
#: The earlier, fitted valve (``Titan2Hydraulics(**TITAN2_FITTED_VALVE)``): linear, no spool lag, a leakage set for
#: a damping ratio of 0.3; kept to compare with (it left friction inert: docs/studies/titan2.md).
TITAN2_FITTED_VALVE = {"flow_law": "linear", "spool_bandwidth": None, "fitted_damping": TITAN2_OIL_DAMPING_RATIO}


def Titan2Hydraulics(
    bulk_modulus: float = 1.0e9,
    deadband: float = 0.0,
    *,
    flow_law: str = "orifice",
    spool_bandwidth: float | None = 100.0,
    null_leakage: float = 0.015,
    fitted_damping: float | None = None,
) -> HydraulicConfig:
    """The Titan II's actuators [EST], each figure's reasoning here, fixed before any table ran (``bulk_modulus``
    [Pa], ``deadband`` [-], ``spool_bandwidth`` [Hz] and ``null_leakage`` [-] for sensitivities; ``fitted_damping``
    [-]: the leakage set for that damping ratio instead, the earlier model, ``TITAN2_FITTED_VALVE``):

    - supply 20.7 MPa (3000 psi, the usual supply of subsea manipulators of this class);
    - displacement D = effort limit / supply (the joint's effort limit is what full pressure gives);
    - trapped volume V = 2 rad × D (the chambers of a ±1 rad stroke; hose volume folded in);
    - bulk modulus 1 GPa (mineral oil 1.4-1.6 GPa, less with entrained air and hose compliance);
    - valve gain: full opening drives the unloaded joint at 1 rad/s;
    - ``flow_law="orifice"``: the metering edges' square-root law (Merritt, Hydraulic Control Systems, ch. 5);
    - ``spool_bandwidth``: 100 Hz, first order: two-stage servo valves of this flow class (tens of L/min) give
      their -90° phase at 100-200 Hz at small input, less at full stroke (x0.5 and x2 span the class);
    - ``null_leakage`` λ: the leakage as the critically lapped spool's flow-pressure coefficient at null,
      C = λ K_q / P_s, of the order of its null leakage over the supply; λ = 1.5 %: a servo valve of this class
      leaks 0.6-1 L/min at 21 MPa beside a no-load flow near 60 L/min (the piston seals' cross-port leakage is an
      order smaller);
    - no deadband (servo valves are critically lapped).

    The held-valve stiffness is then 4βD²/V = 2βD: 1.16e5 N·m/rad on joints 1-2, 5.9e4 on joint 3, whose mode is
    near 12 Hz at the reference pose, damped by the leakage to ζ ≈ 0.01 (``OilDampingRatio``) and by the seals'
    viscous friction: the lightly damped "structural oscillation" that bounds the gains.
    """
    supply, beta = 20.7e6, check_scalar("bulk_modulus", bulk_modulus, positive=True)
    D = np.array([j.effort for j in arm_spec("titan2").joints]) / supply
    V = 2.0 * D
    k_h = 4.0 * beta * D**2 / V
    omega = np.sqrt(k_h / TITAN2_REFERENCE_INERTIA)
    Kq = D * 1.0
    if fitted_damping is None:
        C = check_scalar("null_leakage", null_leakage, nonnegative=True) * Kq / supply
    else:
        C = 2.0 * check_scalar("fitted_damping", fitted_damping, positive=True) * omega / (4.0 * beta / V)
    return HydraulicConfig(
        supply_pressure=supply,
        bulk_modulus=beta,
        displacement=D.tolist(),
        volume=V.tolist(),
        valve_gain=Kq.tolist(),
        leakage=C.tolist(),
        deadband=deadband,
        flow_law=flow_law,
        spool_bandwidth=spool_bandwidth,
    )


def OilDampingRatio(config: HydraulicConfig, inertia: np.ndarray = TITAN2_REFERENCE_INERTIA) -> np.ndarray:
    """ζ = (4β/V) C / (2 ω_h), ω_h = √(k_h / J), of each joint's oil-column mode held at the valve's null with the
    link inertia ``inertia`` [kg·m²] (the Titan II's at its reference pose) [-]: the leakage's damping alone."""
    c = 4.0 * config.bulk_modulus / np.asarray(config.volume, float)
    omega = np.sqrt(config.oil_stiffness() / np.asarray(inertia, float))
    return c * np.asarray(config.leakage, float) / (2.0 * omega)
