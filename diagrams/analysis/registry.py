"""The registry of scenarios the analysis engine (linearize, sweep) can drive.

A scenario is a config dataclass plus three functions: ``run`` (simulate; return scalar
metrics; raise DivergenceError if it diverges), ``operating_point`` (a diagram and its
context at the point to linearize about; ``continuous=True`` for a ``time_step = 0``
build) and the units of its exported ports. Later scenarios register themselves here
with ``RegisterScenario``; ``basesense linearize`` and ``basesense sweep`` then work on
them without change.

Registered now:
    hold: the static scenario's joint PD holding a pose on its mount
        (``diagrams/scenarios/static.py``).
    single_joint: one joint under sampled PD, the closed-form reference
        (``diagrams/scenarios/single_joint.py``).
    calibration_pose: one base-sensor calibration measurement
        (``diagrams/scenarios/calibration_pose.py``; no operating point to linearize).
    tracking: the PUMA under PD, PID or BSC on a friction-dominated task
        (``diagrams/scenarios/tracking.py``; linearized at rest, friction off).
    insertion: one tool insertion with a misalignment (``diagrams/scenarios/insertion.py``; no
        operating point to linearize yet);
    tool_change: the nine subtasks of the tool change (``diagrams/scenarios/tool_change.py``).

Example:
    >>> from basesense.diagrams.analysis.registry import GetScenario, MakeConfig
    >>> spec = GetScenario("single_joint")
    >>> config = MakeConfig(spec, ["kd=2.0", "duration=0.1"])
    >>> sorted(spec.run(config))[:2]
    ['final_error_rad', 'max_abs_angle_rad']
"""

import copy
from collections.abc import Callable
from dataclasses import dataclass, field

from basesense.diagrams.analysis.config_overrides import ApplyOverride, SetField
from basesense.plants.validation import ConfigError


@dataclass(frozen=True)
class ScenarioSpec:
    """How the analysis engine drives one scenario.

    Attributes:
        name: Registry key.
        description: One line.
        config_type: The scenario's config dataclass (defaults = embedded defaults).
        run: config -> {metric name: float}; raises DivergenceError when it diverges.
        operating_point: (config, continuous) -> (diagram, context) to linearize about.
        units: Exported port name -> per-element units.
        metrics: Names of the scalar metrics ``run`` returns (the sweep's CSV columns).
        default_inputs, default_outputs: Channels ``basesense linearize`` uses by default.
        seed_fields: Dotted config paths that take each sweep point's seed.
    """

    name: str
    description: str
    config_type: type
    run: Callable
    operating_point: Callable
    units: dict
    metrics: tuple
    default_inputs: tuple = ()
    default_outputs: tuple = ()
    seed_fields: tuple = field(default_factory=tuple)


_REGISTRY: dict[str, ScenarioSpec] = {}


def RegisterScenario(spec: ScenarioSpec) -> None:
    """Adds (or replaces) a scenario in the registry."""
    _REGISTRY[spec.name] = spec


def ScenarioNames() -> list[str]:
    """Registered scenario names, sorted."""
    _register_builtin()
    return sorted(_REGISTRY)


def GetScenario(name: str) -> ScenarioSpec:
    """The registered scenario ``name``, or ``package.module:ATTRIBUTE`` naming a ScenarioSpec.

    The second form lets a user's own scenario run in sweep workers (which import it)
    without registering it. ConfigError listing the known names otherwise.
    """
    _register_builtin()
    if ":" in name:
        import importlib

        module, _, attr = name.partition(":")
        try:
            spec = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as e:
            raise ConfigError(f"scenario: cannot import '{name}' ({e})") from None
        if not isinstance(spec, ScenarioSpec):
            raise ConfigError(f"scenario: '{name}' is not a ScenarioSpec")
        return spec
    if name not in _REGISTRY:
        raise ConfigError(f"scenario: '{name}' is not one of {', '.join(sorted(_REGISTRY))}")
    return _REGISTRY[name]


def MakeConfig(spec: ScenarioSpec, overrides: list[str] | None = None, values: dict | None = None,
               seed: int | None = None):  # fmt: skip
    """Default config of ``spec`` with ``key=value`` overrides, then ``values`` (key -> value), validated.

    ``seed`` (if given) is written into every ``spec.seed_fields`` path.
    """
    config = spec.config_type()
    for assignment in overrides or []:
        ApplyOverride(config, assignment)
    for key, value in (values or {}).items():
        SetField(config, key, copy.deepcopy(value))
    if seed is not None:
        for path in spec.seed_fields:
            SetField(config, path, int(seed))
    config.validate()
    return config


# --- built-in scenarios ------------------------------------------------------------


def _hold_run(config) -> dict:
    from basesense.diagrams.scenarios.static import RunStatic

    metrics, logs = RunStatic(config, with_modes=False)
    return {
        "base_wrench_relative_error": metrics["base_wrench_relative_error"],
        "max_joint_speed_at_readout_rad_s": metrics["max_joint_speed_at_readout_rad_s"],
        "saturated_any": float(metrics["saturated_any"]),
    }


def _hold_operating_point(config, continuous: bool):
    from basesense.diagrams.scenarios.static import StaticOperatingPoint

    return StaticOperatingPoint(config, continuous=continuous)


def _single_joint_run(config) -> dict:
    from basesense.diagrams.scenarios.single_joint import RunSingleJoint

    return RunSingleJoint(config)


def _single_joint_operating_point(config, continuous: bool):
    from basesense.diagrams.scenarios.single_joint import SingleJointOperatingPoint

    if continuous:
        config = copy.deepcopy(config)
        config.period = 0.0
        config.plant_time_step = 0.0
    diagram, context, _ = SingleJointOperatingPoint(config)
    return diagram, context


def _calibration_pose_run(config) -> dict:
    from basesense.diagrams.scenarios.calibration_pose import RunCalibrationPose

    return RunCalibrationPose(config)


def _tracking_run(config) -> dict:
    from basesense.diagrams.scenarios.tracking import RunTracking

    m = RunTracking(config)
    out = {"saturated_any": float(any(v["any"] for v in m["saturation"].values()))}
    if m["joints"]:
        first = m["joints"][str(config.moved_joints()[0] + 1)]
        out.update(rms_error_deg=first["rms_error_deg"], max_error_deg=first["max_error_deg"])
    else:
        out.update(rms_error_deg=float("nan"), max_error_deg=float("nan"))
    return out


def _tracking_operating_point(config, continuous: bool):
    from basesense.diagrams.scenarios.tracking import TrackingOperatingPoint

    if continuous:
        raise ConfigError("tracking: no continuous build (a SAP plant with stiction); use the sampled linearization")
    return TrackingOperatingPoint(config)


def _insertion_run(config) -> dict:
    from basesense.diagrams.scenarios.insertion import RunInsertion

    m = RunInsertion(config)
    keys = ("max_force_N", "max_moment_Nm", "max_lateral_force_N", "time_lateral_above_25N_s")
    return {"success": float(m["success"]), "seated": float(m["seated"]), **{k: m[k] for k in keys}}


def _tool_change_run(config) -> dict:
    from basesense.diagrams.scenarios.tool_change import RunToolChange

    m = RunToolChange(config)
    keys = ("max_force_N", "max_moment_Nm", "max_lateral_force_N", "time_lateral_above_25N_s")
    insert = m["subtasks"].get("6_insert", {})
    return {"success": float(m["success"]), "seated": float(m["seated"]), **{k: m[k] for k in keys},
            "restored": float(m["restored_subtasks_1_to_4"]), "insert_wall_s": insert.get("wall_s", float("nan"))}


def _register_builtin() -> None:
    names = ("hold", "single_joint", "calibration_pose", "tracking", "insertion", "tool_change")
    if all(n in _REGISTRY for n in names):
        return
    from basesense.diagrams.scenarios.calibration_pose import METRICS as CALIBRATION_METRICS
    from basesense.diagrams.scenarios.calibration_pose import CalibrationPoseScenario
    from basesense.diagrams.scenarios.insertion import InsertionScenario
    from basesense.diagrams.scenarios.single_joint import PORT_UNITS as SINGLE_UNITS
    from basesense.diagrams.scenarios.single_joint import SingleJointScenario
    from basesense.diagrams.scenarios.static import PORT_UNITS as HOLD_UNITS
    from basesense.diagrams.scenarios.static import StaticScenario
    from basesense.diagrams.scenarios.tool_change import ToolChangeScenario
    from basesense.diagrams.scenarios.tracking import PORT_UNITS as TRACKING_UNITS
    from basesense.diagrams.scenarios.tracking import TrackingScenario

    RegisterScenario(ScenarioSpec(
        name="hold", description="joint PD holds station.q0 on the compliant mount (static scenario)",
        config_type=StaticScenario, run=_hold_run, operating_point=_hold_operating_point, units=HOLD_UNITS,
        metrics=("base_wrench_relative_error", "max_joint_speed_at_readout_rad_s", "saturated_any"),
        default_inputs=("feedforward_torque",), default_outputs=("joint_state[0:6]", "true_base_wrench"),
        seed_fields=("station.drive.seed",),
    ))  # fmt: skip
    RegisterScenario(ScenarioSpec(
        name="single_joint", description="one joint under sampled PD (closed-form reference)",
        config_type=SingleJointScenario, run=_single_joint_run, operating_point=_single_joint_operating_point,
        units=SINGLE_UNITS, metrics=("final_error_rad", "overshoot", "max_abs_angle_rad"),
        default_inputs=("desired_state[0]", "disturbance_torque"), default_outputs=("joint_state",),
    ))  # fmt: skip
    RegisterScenario(ScenarioSpec(
        name="calibration_pose", description="settle at a pose, average bridge voltages and joint-2 motor torque",
        config_type=CalibrationPoseScenario, run=_calibration_pose_run, operating_point=None, units={},
        metrics=CALIBRATION_METRICS,
        seed_fields=("station.drive.seed", "load_cell_bridges.noise_seed", "strain_gauge_plate.noise_seed"),
    ))  # fmt: skip
    RegisterScenario(ScenarioSpec(
        name="tracking", description="PUMA on six_axis under PD, PID or BSC+PD (friction-dominated tracking)",
        config_type=TrackingScenario, run=_tracking_run, operating_point=_tracking_operating_point,
        units=TRACKING_UNITS, metrics=("rms_error_deg", "max_error_deg", "saturated_any"),
        seed_fields=("noise_seed",),
    ))  # fmt: skip
    RegisterScenario(ScenarioSpec(
        name="insertion", description="one tool insertion (subtask 6) with a misalignment, admittance or position",
        config_type=InsertionScenario, run=_insertion_run, operating_point=None, units={},
        metrics=("success", "seated", "max_force_N", "max_moment_Nm", "max_lateral_force_N",
                 "time_lateral_above_25N_s"),
        seed_fields=("load_cell_bridges.noise_seed",),
    ))  # fmt: skip
    RegisterScenario(ScenarioSpec(
        name="tool_change", description="the nine tool-change subtasks (stop_after=6: the Monte Carlo's insertion "
                                        "from the cached state after the lift)",
        config_type=ToolChangeScenario, run=_tool_change_run, operating_point=None, units={},
        metrics=("success", "seated", "max_force_N", "max_moment_Nm", "max_lateral_force_N",
                 "time_lateral_above_25N_s", "restored", "insert_wall_s"),
        seed_fields=(),  # the noise seeds are part of the cached state's key: one realization per configuration
    ))  # fmt: skip
