"""Estimates against truth: a known EE wrench during a motion, seen through the base sensor.

The arm (PD on a joint trajectory: ``static`` hold, ``slow`` ≤ 10 deg/s, ``fast``) carries
a known external wrench on its TCP from ``t_on``. From the sensor's signals and the
encoders, offline at the control rate:

1. q̇, q̈ by the encoder differentiator's recursion (``encoder_bandwidth_hz``);
2. the base wrench: the 6-axis sensor (``six_axis``/``ideal``: the plant's true base wrench)
   or the load cells' reduced wrench (their true cell forces through Θ1, less the top
   plate's weight, i.e. a perfectly calibrated cell set);
3. the arm's own wrench by the chosen compensation (dynamic, quasi_static, static_offset
   read at rest before t_on), from the estimator's own (optionally perturbed) model;
4. the external part low-passed at ``bandwidth_hz`` (first order), then the EE solver
   (exact for six-axis; a pure force at the TCP for the reduced sensor);
5. joint torques by BSC from the six-axis base wrench, against the transmitted torques,
   the latter low-passed alike.

Errors are taken after ``t_on + settle`` and reported as mean and standard deviation per
component (the iCub paper's Fig. 10 layout).

Example:
    >>> from diagrams.estimation_scenario import EstimationScenario, RunEstimation
    >>> m = RunEstimation(EstimationScenario(duration=1.0))  # doctest: +SKIP
    >>> m["ee_force_error_std_N"][2] < 1.0  # doctest: +SKIP
    True
"""

import copy
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from diagrams.static_scenario import DEFAULT_GAINS
from plants.station import MakeStation, StationConfig
from plants.validation import ConfigError, check_choice, check_scalar, check_vector
from systems.arm_model import ArmModel
from systems.base_sensor_joint_torques import AxisProjection
from systems.ee_wrench_solver import ContactForceEEWrench, FullEEWrench
from systems.joint_pd_controller import JointPdController

MOTIONS = ("static", "slow", "fast")
COMPENSATIONS = ("dynamic", "quasi_static", "static_offset")
#: Joint amplitude [rad] and frequency [Hz] of each motion, all six joints (reference peaks: slow
#: 0.05 rad at 0.3 Hz, 5.4 deg/s, which the PD tracks below 10 deg/s; fast 0.2 rad at 0.8 Hz, 58 deg/s).
MOTION_PARAMETERS = {"static": (0.0, 0.0), "slow": (0.05, 0.3), "fast": (0.2, 0.8)}


def _station() -> StationConfig:
    return StationConfig(arm="tx90l", mount="six_axis", q0=[0.3, 0.5, 0.4, 0.2, 0.6, 0.1])


@dataclass
class EstimationScenario:
    """A known EE wrench during a motion.

    Attributes:
        station: Arm, mount (six_axis, ideal or load_cells), friction.
        motion: static, slow or fast.
        compensation: dynamic, quasi_static or static_offset.
        ee_wrench: The environment's wrench on the EE from t_on, [τ (N·m); f (N)] in W at the TCP.
        t_on: When the load comes on [s].
        settle: Time after t_on before errors count [s].
        duration: Simulated time [s].
        bandwidth_hz: First-order low-pass of the estimate [Hz].
        encoder_bandwidth_hz: Differentiator bandwidth [Hz].
        model_mass_error, model_com_error, model_seed: The estimator model's seeded errors.
    """

    station: StationConfig = field(default_factory=_station)
    motion: str = "slow"
    compensation: str = "dynamic"
    ee_wrench: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 15.0, -10.0, -30.0])
    t_on: float = 0.5
    settle: float = 0.5
    duration: float = 3.0
    bandwidth_hz: float = 10.0
    encoder_bandwidth_hz: float = 20.0
    model_mass_error: float = 0.0
    model_com_error: float = 0.0
    model_seed: int = 0

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        self.station.validate()
        check_choice("station.mount", self.station.mount, ("six_axis", "ideal", "load_cells"))
        check_choice("motion", self.motion, MOTIONS)
        check_choice("compensation", self.compensation, COMPENSATIONS)
        check_vector("ee_wrench", self.ee_wrench, size=6)
        for name in ("t_on", "settle", "bandwidth_hz", "encoder_bandwidth_hz"):
            check_scalar(name, getattr(self, name), positive=True)
        check_scalar("duration", self.duration, positive=True)
        if self.duration <= self.t_on + self.settle:
            raise ConfigError("duration: must exceed t_on + settle")


class _StepWrench(LeafSystem):
    """The known wrench on the TCP body from t_on (abstract output for the plant)."""

    def __init__(self, body_index, p_BoBq_B, F_W, t_on):
        super().__init__()
        self._args = (body_index, np.asarray(p_BoBq_B, float), np.asarray(F_W, float), float(t_on))
        self.DeclareAbstractOutputPort("spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
                                       self._calc)  # fmt: skip

    def _calc(self, context, output) -> None:
        body, p, F, t_on = self._args
        f = ExternallyAppliedSpatialForce()
        f.body_index, f.p_BoBq_B = body, p
        on = context.get_time() >= t_on
        f.F_Bq_W = SpatialForce(F[:3] * on, F[3:] * on)
        output.set_value([f])


def _lowpass(x: np.ndarray, h: float, f_hz: float) -> np.ndarray:
    a = 1.0 - np.exp(-2 * np.pi * f_hz * h)
    y = np.empty_like(x)
    y[:, 0] = x[:, 0]
    for k in range(1, x.shape[1]):
        y[:, k] = y[:, k - 1] + a * (x[:, k] - y[:, k - 1])
    return y


def _differentiate(q: np.ndarray, h: float, f_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """The recursion of ``systems.encoder_differentiator.EncoderDifferentiator`` over a log (n x N)."""
    w = 2 * np.pi * f_hz
    q_hat, v_hat = q[:, 0].copy(), np.zeros(q.shape[0])
    V, A = np.zeros_like(q), np.zeros_like(q)
    for k in range(q.shape[1]):
        a = w * w * (q[:, k] - q_hat) - 2 * w * v_hat
        v_hat = v_hat + h * a
        q_hat = q_hat + h * v_hat
        V[:, k], A[:, k] = v_hat, a
    return V, A


def RunEstimation(scenario: EstimationScenario, sample_every: int = 5) -> dict:
    """Simulates and scores the estimates; returns JSON-ready metrics (SI units)."""
    scenario.validate()
    st_cfg = copy.deepcopy(scenario.station)
    station = MakeStation(st_cfg)
    b = DiagramBuilder()
    b.AddNamedSystem("station", station.diagram)
    kp, kd = DEFAULT_GAINS[st_cfg.arm]
    G = np.array([station.plant.GetJointActuatorByName(f"joint_{i + 1}_motor").default_gear_ratio() for i in range(6)])
    h = st_cfg.time_step
    pd = b.AddSystem(JointPdController(kp, kd, G, h))
    amp, freq = MOTION_PARAMETERS[scenario.motion]
    t = np.linspace(0, scenario.duration, max(int(scenario.duration * 50), 2))
    q0 = np.asarray(st_cfg.q0, float)
    Q = np.array([q0 + amp * np.sin(2 * np.pi * freq * ti) * np.ones(6) for ti in t]).T
    src = b.AddSystem(TrajectorySource(PiecewisePolynomial.CubicShapePreserving(t, Q, True), output_derivative_order=1))
    b.Connect(src.get_output_port(), pd.GetInputPort("desired_state"))
    sd = station.diagram
    b.Connect(sd.GetOutputPort("joint_state"), pd.GetInputPort("joint_state"))
    b.Connect(pd.get_output_port(), sd.GetInputPort("motor_torque_command"))
    load = b.AddSystem(_StepWrench(station.tcp_frame.body().index(),
                                   station.tcp_frame.GetFixedPoseInBodyFrame().translation(),
                                   scenario.ee_wrench, scenario.t_on))  # fmt: skip
    b.Connect(load.get_output_port(), sd.GetInputPort("applied_spatial_force"))
    names = ["joint_state", "true_base_wrench", "true_joint_torque", "measured_motor_torque"]
    if st_cfg.mount == "load_cells":
        names.append("true_cell_forces")
    logs = {n: LogVectorOutput(sd.GetOutputPort(n), b, h) for n in names}
    sim = Simulator(b.Build())
    station.SetInitialState(sim.get_mutable_context())
    sim.AdvanceTo(scenario.duration)
    data = {n: lg.FindLog(sim.get_context()).data() for n, lg in logs.items()}
    times = logs["joint_state"].FindLog(sim.get_context()).sample_times()
    q = data["joint_state"][:6]
    V, A = _differentiate(q, h, scenario.encoder_bandwidth_hz)
    reduced = st_cfg.mount == "load_cells"
    if reduced:
        cells = data["true_cell_forces"].reshape(3, 3, -1)[:, 0, :]  # compressions
        theta1 = st_cfg.load_cells.theta1()
        top = st_cfg.load_cells.top_mass * 9.81
        measured = theta1 @ cells - np.array([[-top], [0.0], [0.0]])  # arm only (the plate's weight removed)
    else:
        measured = data["true_base_wrench"]
    model = ArmModel(st_cfg.arm, scenario.model_mass_error, scenario.model_com_error, scenario.model_seed)
    idx = np.arange(0, times.size, sample_every)
    k0 = int(np.searchsorted(times, scenario.t_on - 0.05))  # a rest reading just before the load
    if scenario.compensation == "static_offset":
        rob = np.repeat(measured[:, k0:k0 + 1], idx.size, axis=1)
    else:
        dynamic = scenario.compensation == "dynamic"
        F = np.array([model.base_wrench(q[:, k], V[:, k], A[:, k]) if dynamic else model.base_wrench(q[:, k])
                      for k in idx]).T  # fmt: skip
        rob = F[[5, 0, 1]] if reduced else F
    ext = _lowpass(measured[:, idx] - rob, h * sample_every, scenario.bandwidth_hz)
    F_true = np.asarray(scenario.ee_wrench, float)
    est = []
    for j, k in enumerate(idx):
        model.set_q(q[:, k])
        p = model.p_BoEo()
        est.append(ContactForceEEWrench(ext[:, j], p, np.zeros(3)) if reduced else FullEEWrench(ext[:, j], p))
    est = np.array(est).T
    window = times[idx] >= scenario.t_on + scenario.settle
    err = est[:, window] - F_true[:, None]
    metrics = {
        "mount": st_cfg.mount, "motion": scenario.motion, "compensation": scenario.compensation,
        "bandwidth_hz": scenario.bandwidth_hz, "encoder_bandwidth_hz": scenario.encoder_bandwidth_hz,
        "max_joint_speed_deg_s": float(np.degrees(np.max(np.abs(data["joint_state"][6:, idx][:, window])))),
        "ee_force_error_mean_N": err[3:].mean(axis=1).tolist(), "ee_force_error_std_N": err[3:].std(axis=1).tolist(),
        "ee_torque_error_mean_Nm": err[:3].mean(axis=1).tolist(),
        "ee_torque_error_std_Nm": err[:3].std(axis=1).tolist(),
        "wrench_order": "[tau_x, tau_y, tau_z, f_x, f_y, f_z]; reduced sensors estimate a pure force at the TCP",
    }  # fmt: skip
    if not reduced:
        # BSC joint torques from the six-axis base wrench (simplified per tick: model torques plus the projection).
        tau = []
        for k in idx:
            F_model, tau_model = model.inverse_dynamics(q[:, k], V[:, k], A[:, k])
            tau.append(tau_model + AxisProjection(model, q[:, k]) @ (measured[:, k] - F_model))
        tau = _lowpass(np.array(tau).T, h * sample_every, scenario.bandwidth_hz)
        truth = _lowpass(data["true_joint_torque"][:, idx], h * sample_every, scenario.bandwidth_hz)
        motor = _lowpass(G[:, None] * data["measured_motor_torque"][:, idx], h * sample_every, scenario.bandwidth_hz)
        e_tau = (tau - truth)[:, window]
        metrics["joint_torque_error_mean_Nm"] = e_tau.mean(axis=1).tolist()
        metrics["joint_torque_error_std_Nm"] = e_tau.std(axis=1).tolist()
        metrics["motor_torque_minus_transmitted_rms_Nm"] = np.sqrt(np.mean((motor - truth)[:, window] ** 2,
                                                                           axis=1)).tolist()  # fmt: skip
    return metrics
