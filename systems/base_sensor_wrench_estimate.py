"""The EE wrench estimated from a base sensor: the project's central pipeline, as one builder.

Gattringer et al. 2021 §3-§5: the sensor's electronics, the reconstruction of the base wrench
with the sensor's calibration, the arm's own wrench removed with the robot model, a tare at rest,
and the EE wrench solver. ``AddBaseSensorWrenchEstimate`` adds that chain to a builder beside a
station for any of the wrench sources (``source``: a typed variant of ``systems/wrench_sources.py``,
each holding its own electronics' settings; a kind's name is shorthand for it at its defaults):

- ``load_cells``: the three cells' forces through their bridges (``LoadCellBridges``: noise,
  offsets, ADC, saturation), the reconstruction h_B,red = (f_Bz, M_Bx, M_By) with the cells'
  calibration (the source's identified one, ``source.calibration``, where it holds one, else the physical
  sensor's true one; or one passed to the builder), then the reduced compensation, tare and solver;
- ``spoke_plate``: the plate's eight gauges through its four half bridges (``StrainGaugePlate``),
  the reconstruction with the plate's identified calibration where the source holds one, else its exact model
  calibration (``PlateModelCalibration``), then as for the load cells;
- ``six_axis``: the six-axis sensor's wrench (the station's ``true_base_wrench``) with its noise
  (``SixAxisSensorNoise``), the full compensation, tare and the exact solver (no contact point
  needed: the sensor sees all six components);
- ``ee_ft``: an ideal EE force/torque sensor: the caller's true contact wrench port, passed on.

The reduced sources read (f_Bz, M_Bx, M_By) about their own point Bs (``ReducedSensingPoint``: the load
cells' plane 0.05 m below Bo, the plate's mid-plane), and the compensation and the solver take their lever
arms from there. They fix only three combinations of the EE wrench; the solver
takes a pure force through ``contact_point`` (the paper's eq. 22 with a known contact), or the
weighted minimum-norm solution of eqs. 24-27 (``solver="min_norm"``). Every stage between the
sampled electronics and the solver is direct feedthrough, so the estimate has the electronics'
sample and hold as its only delay.

Frames and sign: the estimate ``F_E_B`` is the wrench of the environment on the EE at Eo,
expressed in B (Drake order [τ (N·m); f (N)]); with the arm's base frame aligned with W (all the
stations here) it is also expressed in W.

Examples:
    >>> from pydrake.systems.framework import DiagramBuilder
    >>> from basesense.plants.station import MakeStation, StationConfig
    >>> from basesense.systems.arm_model import ArmModel
    >>> from basesense.systems.base_sensor_wrench_estimate import (
    ...     AddBaseSensorWrenchEstimate, BaseSensorWrenchEstimateConfig)
    >>> station = MakeStation(StationConfig(arm="tx90l", mount="load_cells"))
    >>> b = DiagramBuilder()
    >>> sd = b.AddNamedSystem("station", station.diagram)
    >>> est = AddBaseSensorWrenchEstimate(b, sd, station, model=ArmModel("tx90l"),
    ...                                   config=BaseSensorWrenchEstimateConfig(source="load_cells", tare_time=0.1))
    >>> est.wrench.size(), est.valid.size()
    (6, 1)
"""

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import ConstantVectorSource

from basesense.plants.station import Station
from basesense.plants.validation import (
    ConfigError,
    KindShorthand,
    check_choice,
    check_scalar,
    check_vector,
    field_prefix,
)
from basesense.systems.arm_model import ArmModel, ModelTcpPosition
from basesense.systems.base_sensors import (
    SOURCE_TYPES,
    CheckSourceFitsMount,
    IsBaseSource,
    SensorFor,
    SensorOfSource,
    WrenchSourceConfig,
)
from basesense.systems.base_wrench_compensator import BaseWrenchCompensator
from basesense.systems.calibration import StaticPathModel
from basesense.systems.ee_wrench_solver import PAPER_WEIGHTS_FORCE_FIRST, EEWrenchSolver
from basesense.systems.notch_filter import NotchFilter, NotchFilterConfig
from basesense.systems.parameter_switch import ParameterSwitch
from basesense.systems.tare import Tare
from basesense.systems.wrench_sources import LoadCellSource

COMPENSATIONS = ("quasi_static", "dynamics", "linear_model")
SOLVERS = ("contact_point", "min_norm")


def ReducedSensingPoint(station_config, source) -> np.ndarray:
    """p_BoBs_B [m]: the point a base source (a source config) reads its moments about, from Bo, in B (zero for
    the full ones and for ``ee_ft``).

    Examples:
        >>> from basesense.plants.station import StationConfig
        >>> from basesense.systems.wrench_sources import LoadCellSource
        >>> ReducedSensingPoint(StationConfig(mount="load_cells"), LoadCellSource()).tolist()
        [0.0, 0.0, -0.05]
    """
    if not IsBaseSource(source):
        return np.zeros(3)
    return SensorFor(station_config.mount).sensing_point(station_config.mount)


@dataclass
class BaseSensorWrenchEstimateConfig(KindShorthand):
    """What the estimate is made of.

    Attributes:
        source: The station mount's base sensor (``LoadCellSource``, ``SpokePlateSource``, ``SixAxisSource``,
            ...: every sensor of ``systems/base_sensors.py``) or ``EeFtSource``, with its electronics' settings;
            a kind's name (``"load_cells"``) is shorthand for it at its defaults (module docstring).
        compensation: The arm's own wrench by ``quasi_static`` (gravity), ``dynamics`` (gravity and
            momentum; needs a ``joint_acceleration`` port passed to the builder) or ``linear_model`` (the
            paper's eq. 20 static model along the task's path, ``static_model``; reduced sources only).
        static_model: The eq. 20 model's 12 parameters (``systems/calibration.py``'s ``FitStaticPathModel``
            order: per component f_Bz, M_Bx, M_By its S_i [N/m, N·m/m] (3) and intercept [N, N·m]); None: not
            fitted (``linear_model`` needs it).
        tare_time: When the tare reads the compensated wrench at rest [s]; None: no tare.
        solver: Reduced sources: ``contact_point`` (a pure force through ``contact_point``) or
            ``min_norm`` (eqs. 24-27 with the paper's weights).
        contact_point: p_EoC_B, the contact from Eo in B [m] (3) (``contact_point`` solver).
        notch: A notch on the compensated base wrench, before the tare (``systems/notch_filter.py``: tune it to
            the base's lowest mode, ``plants/mount_modes.py``), where a dynamic use excites the base; None: none.
    """

    KIND_FIELDS: ClassVar[dict] = {"source": SOURCE_TYPES}  # a kind's name is shorthand for that source
    source: WrenchSourceConfig = field(default_factory=LoadCellSource)
    compensation: str = "quasi_static"
    tare_time: float | None = None
    solver: str = "contact_point"
    contact_point: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    static_model: list[float] | None = None
    notch: NotchFilterConfig | None = None

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        with field_prefix("source."):
            self.source.validate()
        if self.notch is not None:
            with field_prefix("notch."):
                self.notch.validate()
        check_choice("compensation", self.compensation, COMPENSATIONS)
        check_choice("solver", self.solver, SOLVERS)
        if self.tare_time is not None:
            check_scalar("tare_time", self.tare_time, nonnegative=True)
        check_vector("contact_point", self.contact_point, size=3)
        if self.compensation == "linear_model" and self.static_model is None:
            raise ConfigError("static_model: compensation 'linear_model' needs the eq. 20 model's 12 parameters")
        if self.static_model is not None:
            check_vector("static_model", self.static_model, size=12)
        if self.compensation == "linear_model":
            if not (IsBaseSource(self.source) and SensorOfSource(self.source).reduced):
                raise ConfigError(
                    f"compensation: 'linear_model' (eq. 20) models the reduced base wrench; source "
                    f"{self.source.KIND!r} is not a reduced sensor"
                )


@dataclass
class BaseSensorWrenchEstimate:
    """What ``AddBaseSensorWrenchEstimate`` added.

    Attributes:
        wrench: Output port of F_E_B, the environment's wrench on the EE at Eo in B [N·m (3), N (3)].
        valid: Output port (1): 1 while every channel is live and unsaturated (the reconstruction's
            flag; the six-axis and ideal sources have no fault model and are always 1).
        base_wrench: Output port of the measured base wrench: h_B,red (f_Bz [N], M_Bx, M_By [N·m]) for
            the reduced sources, F_Bo_B [τ; f] for six_axis, None for ee_ft.
        payload_switch: The ``ParameterSwitch`` choosing the compensation with or without the payload
            (only with ``free_model``), else None.
        systems: The systems added, by name.
    """

    wrench: object
    valid: object
    base_wrench: object
    payload_switch: object = None
    systems: dict = field(default_factory=dict)


def AddBaseSensorWrenchEstimate(
    builder: DiagramBuilder,
    station_system: Diagram,
    station: Station,
    *,
    model: ArmModel,
    config: BaseSensorWrenchEstimateConfig,
    free_model: ArmModel | None = None,
    true_ee_wrench: OutputPort | None = None,
    joint_acceleration: OutputPort | None = None,
    calibration: dict | None = None,
    prefix: str = "",
) -> BaseSensorWrenchEstimate:
    """Adds the estimate of the EE wrench from the station's base sensor to ``builder``.

    Args:
        builder: The DiagramBuilder holding the station.
        station_system: The station's diagram inside ``builder`` (``MakeStation(...).diagram``).
        station: The ``Station`` (its config gives the mount and the time step, the sampling period).
        model: The estimator's arm model (with the payload it carries, if any).
        config: The chain; validated here.
        free_model: The arm without the payload: both models compensate and ``payload_switch`` picks
            (set it on while the payload is held).
        true_ee_wrench: Output port of the true contact wrench at the TCP ([τ; f], W): the ``ee_ft``
            source's reading.
        joint_acceleration: Output port of q̈ [rad/s²] (6) for ``compensation="dynamics"``.
        calibration: The sensor's identified calibration: the load cells' {"k_w", "d_w"} (per-cell gains [N/V]
            and offsets [N]) or the plate's {"S_m", "h_off"} (eq. 10's 3 x 4 sensor matrix [N/V, N·m/V] and
            offsets [N, N·m]); default: the one ``config.source.calibration`` holds, else the physical sensor's
            true calibration (the plate's exact model inverse).
        prefix: Prepended to the added systems' names (two estimates in one diagram).

    Returns:
        BaseSensorWrenchEstimate (its ``wrench`` port feeds a controller, e.g. the admittance law).

    Raises:
        ConfigError: a bad config, a source the station's mount cannot feed, or a missing port.
    """
    config.validate()
    st = station.config
    h = st.time_step
    CheckSourceFitsMount(config.source, st.mount)
    if config.compensation == "dynamics" and joint_acceleration is None:
        raise ConfigError("compensation: 'dynamics' needs the joint_acceleration port")
    if h <= 0:
        raise ConfigError("station.time_step: the sensor electronics sample at the plant step; it must be > 0")
    b, sd, systems = builder, station_system, {}
    encoders = sd.GetOutputPort("motor_state")  # what the controller knows: the motor side with elastic joints

    def add(name, system):
        systems[name] = b.AddNamedSystem(prefix + name, system)
        return systems[name]

    if not IsBaseSource(config.source):
        if true_ee_wrench is None:
            raise ConfigError("source: 'ee_ft' (an ideal EE sensor) needs the true_ee_wrench port")
        valid = add("ee_ft_valid", ConstantVectorSource([1.0]))
        return BaseSensorWrenchEstimate(true_ee_wrench, valid.get_output_port(), None, None, systems)
    sensor = SensorFor(st.mount)  # the mount's electronics and reconstruction (systems/base_sensors.py)
    reduced = sensor.reduced
    if calibration is None and sensor.calibration is not None:  # a sensor with an identification here
        calibration = sensor.identified_calibration(config.source)  # None where the source holds none
    reading = sensor.add(add, b, sd, station, config.source, calibration, model)
    measured, valid = reading.measured, reading.valid

    # A reduced sensor reads its moments about its own point Bs (the cells' plane, the plate's mid-plane).
    p_BoBs_B = ReducedSensingPoint(st, config.source)

    def compensator(name, arm_model):
        fit = StaticPathModel(config.static_model) if config.compensation == "linear_model" else None
        comp = add(
            name,
            BaseWrenchCompensator(arm_model, config.compensation, reduced=reduced, linear_fit=fit, p_BoBs_B=p_BoBs_B),
        )
        b.Connect(measured, comp.GetInputPort("base_wrench"))
        b.Connect(encoders, comp.GetInputPort("joint_state"))
        if joint_acceleration is not None:
            b.Connect(joint_acceleration, comp.GetInputPort("joint_acceleration"))
        return comp.GetOutputPort("external_base_wrench")

    # The arm's own wrench by its model, then (optionally) the tare: what is left is the contact, and the
    # model only has to be right about the change of the arm's wrench since the tare.
    external, switch = compensator("compensator", model), None
    if free_model is not None and config.compensation == "linear_model":
        raise ConfigError(
            "compensation: 'linear_model' (eq. 20) is fitted with one payload; a payload switch "
            "(free_model) needs quasi_static or dynamics"
        )
    if free_model is not None:  # the controller's model follows the grasp: with the payload while it is held
        free = compensator("compensator_without_tool", free_model)
        switch = add("payload_switch", ParameterSwitch(3 if reduced else 6))
        b.Connect(free, switch.GetInputPort("off"))
        b.Connect(external, switch.GetInputPort("on"))
        external = switch.get_output_port()
    if config.notch is not None:
        with field_prefix("notch."):
            notch = add("notch", NotchFilter(config.notch, 3 if reduced else 6, h))
        b.Connect(external, notch.get_input_port())
        external = notch.get_output_port()
    if config.tare_time is not None:
        tare = add("tare", Tare(3 if reduced else 6, h, config.tare_time))
        b.Connect(external, tare.get_input_port())
        external = tare.get_output_port()
    if not reduced:
        solver = add("ee_wrench_solver", EEWrenchSolver("full"))
        b.Connect(external, solver.GetInputPort("base_wrench"))
    else:
        solver = add(
            "ee_wrench_solver",
            EEWrenchSolver(
                config.solver,
                PAPER_WEIGHTS_FORCE_FIRST,
                p_EoC_B=np.asarray(config.contact_point, float),
                p_BoBs_B=p_BoBs_B,
            ),
        )
        b.Connect(external, solver.GetInputPort("h_B_red"))
    tcp = add("model_tcp", ModelTcpPosition(model))
    b.Connect(encoders, tcp.get_input_port())
    b.Connect(tcp.get_output_port(), solver.GetInputPort("p_BoEo_B"))
    return BaseSensorWrenchEstimate(solver.GetOutputPort("F_E_B"), valid, measured, switch, systems)
