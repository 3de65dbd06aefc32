"""The registry of scenarios the analysis engine (linearize, sweep, run) can drive.

A scenario is a config dataclass plus the functions of a ``ScenarioSpec``: ``run`` (simulate;
return scalar metrics; raise DivergenceError if it diverges), ``operating_point`` (a diagram
and its context at the point to linearize about; ``continuous=True`` for a ``time_step = 0``
build), the units of its exported ports and, optionally, ``report`` (run with logs, write
plots, return the full metrics). Each scenario module declares its own ``SPEC``; the registry
maps names to ``module:SPEC`` strings and imports a module only when its scenario is asked
for, so the engine never imports a scenario (the layers point one way: scenarios import the
engine, not the other way round). A user's own scenario is named the same way,
``package.module:SPEC``, and runs in sweep workers without registering it;
``RegisterScenario`` adds one under a short name.

Configs are built as Drake's YAML tools build them: ``MakeConfig`` loads a YAML ``base``
(a whole config or the minimal diff ``yaml_dump_typed(config, defaults=type(config)())``)
on top of the type's defaults, then sets single fields by dotted path.

Examples:
    >>> from basesense.diagrams.analysis.registry import GetScenario, MakeConfig
    >>> spec = GetScenario("single_joint")
    >>> config = MakeConfig(spec, "duration: 0.1", {"kd": 2.0})
    >>> sorted(spec.run(config))[:2]
    ['final_error_rad', 'max_abs_angle_rad']
"""

import copy
import importlib
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field

from basesense.diagrams.analysis.configs import HeldVariantLacks, LoadConfig, SetField
from basesense.plants.validation import ConfigError

#: The built-in scenarios: name -> ``module:SPEC``, imported on demand.
BUILTIN_SCENARIOS = {
    "static": "basesense.diagrams.scenarios.static:STATIC_SPEC",
    "hold": "basesense.diagrams.scenarios.static:SPEC",
    "single_joint": "basesense.diagrams.scenarios.single_joint:SPEC",
    "calibration_pose": "basesense.diagrams.scenarios.calibration_pose:SPEC",
    "estimation": "basesense.diagrams.scenarios.estimation:SPEC",
    "tracking": "basesense.diagrams.scenarios.tracking_scenario:SPEC",
    "insertion": "basesense.diagrams.scenarios.insertion:SPEC",
    "tool_change": "basesense.diagrams.scenarios.tool_change:SPEC",
    "press_loop": "basesense.diagrams.scenarios.press_loop:SPEC",
    "admittance_contact_loop": "basesense.diagrams.scenarios.admittance_contact_loop:SPEC",
    "stiff_contact": "basesense.diagrams.studies.stiff_contact_stability:SPEC",
    "mount_design": "basesense.diagrams.studies.mount_design:SPEC",
}
#: The built-in studies (many runs behind one config, writing their tables and plots into a folder).
BUILTIN_STUDIES = {
    "insertion_envelope": "basesense.diagrams.studies.insertion_envelope:SPEC",
    "insertion_sensitivity": "basesense.diagrams.studies.insertion_sensitivity:SPEC",
    "calibration_run": "basesense.diagrams.studies.calibration_run:SPEC",
    "icub_study": "basesense.diagrams.studies.icub_arm:SPEC",
    "titan2_tables": "basesense.diagrams.scenarios.titan2_tracking:TABLES_SPEC",
    "base_sensor_design": "basesense.diagrams.studies.design_study:SPEC",
    "arm_limits": "basesense.diagrams.studies.stiff_contact_stability:ARM_LIMITS_SPEC",
    "pressing_identification": "basesense.diagrams.studies.pressing_identification:SPEC",
}


@dataclass(frozen=True)
class ScenarioSpec:
    """How the analysis engine drives one scenario.

    Attributes:
        name: Registry key.
        description: One line (``basesense scenarios`` prints it).
        config_type: The scenario's config dataclass (defaults = embedded defaults).
        run: config -> {metric name: float}; raises DivergenceError when it diverges.
        operating_point: (config, continuous) -> (diagram, context) to linearize about, or None.
        units: Exported port name -> per-element units.
        metrics: Names of the scalar metrics ``run`` returns (the sweep's CSV columns).
        default_inputs, default_outputs: Channels ``basesense linearize`` uses by default.
        seed_fields: Dotted config paths that take each sweep point's seed; a path under a typed variant applies
            where the alternative the config holds has it (``sensor.noise_seed``: not with the EE sensor).
        report: Optional (config, out_dir) -> JSON-ready metrics: runs with logs and writes the
            scenario's plots into out_dir (``basesense run``); without it ``run``'s metrics are written.
        study: A study (many runs behind one config; ``run`` gives its headline scalars, ``report`` writes its
            tables and plots) rather than one scenario run; ``basesense scenarios`` lists the two apart.
        metric_units: A metric's unit where its name does not end in one (``settling_time_s`` does): the
            sweep's plots label their axes with it.
        summary: Optional (config, metrics) -> str: what ``basesense run`` (and the command presetting the
            scenario) prints of ``report``'s metrics; without it the ``metrics`` scalars are listed.
        failure: Optional (config, metrics) -> str or None: the line a run that ended in a fault prints on stderr
            (exit code 1); without it a run whose metrics say ``diverged`` fails.
        viewable: Draws one arm in this process (``--meshcat``); a study's runs, in worker processes, do not.
    """

    name: str
    description: str
    config_type: type
    run: Callable
    operating_point: Callable | None
    units: dict
    metrics: tuple
    default_inputs: tuple = ()
    default_outputs: tuple = ()
    seed_fields: tuple = field(default_factory=tuple)
    report: Callable | None = None
    study: bool = False
    metric_units: dict = field(default_factory=dict)
    summary: Callable | None = None
    failure: Callable | None = None
    viewable: bool = True

    def write_report(self, config, out, *, progress: bool = True, resume: bool = False) -> dict:
        """``report``'s metrics of a run into the folder ``out`` (``run``'s where there is no report); a study
        runs with a progress bar if ``progress`` and, if ``resume``, reuses what an interrupted run left in
        ``out``."""
        if self.report is None:
            return self.run(config)
        if self.study:
            return self.report(config, out, progress=progress, resume=resume)
        return self.report(config, out)

    def summarize(self, config, metrics: dict) -> str:
        """The lines ``basesense run`` prints of a run's ``metrics`` (``summary``, or its scalars)."""
        if self.summary is not None:
            return self.summary(config, metrics)
        shown = ", ".join(f"{k} {metrics[k]:.4g}" for k in self.metrics if isinstance(metrics.get(k), int | float))
        return f"run {self.name}: {shown or 'done'}"

    def failed(self, config, metrics: dict) -> str | None:
        """The stderr line of a run that ended in a fault or diverged (``failure``), else None."""
        if self.failure is not None:
            return self.failure(config, metrics)
        if metrics.get("diverged") is True:  # a report that records divergence instead of raising it
            return f"simulation diverged ({self.name})"
        return None


def StudySpec(
    *,
    name: str,
    description: str,
    config_type: type,
    study: Callable,
    scalars: Callable,
    metrics: tuple,
    result_key: str,
    seed_fields: tuple = ("seed",),
    summary: Callable | None = None,
) -> ScenarioSpec:
    """The ``ScenarioSpec`` of a study that writes into a folder: ``study(config, out_dir, progress, resume)`` runs
    it and returns its result, ``scalars(result)`` its headline figures (the sweep's columns, ``metrics``). Its
    ``run`` runs the study in a temporary folder and gives the scalars; its ``report`` runs it into the run's folder
    and gives the scalars with the whole result under ``result_key``; ``summary(config, result)`` the lines it
    prints."""

    def run(config) -> dict:
        with tempfile.TemporaryDirectory(prefix=f"basesense-{name}-") as folder:
            return scalars(study(config, folder, False, False))

    def report(config, out, *, progress: bool = True, resume: bool = False) -> dict:
        result = study(config, out, progress, resume)
        return {**scalars(result), result_key: result}

    return ScenarioSpec(
        name=name,
        description=description,
        config_type=config_type,
        run=run,
        operating_point=None,
        units={},
        metrics=metrics,
        seed_fields=seed_fields,
        report=report,
        study=True,
        summary=None if summary is None else lambda config, metrics: summary(config, metrics[result_key]),
        viewable=False,
    )


_REGISTRY: dict[str, str | ScenarioSpec] = {**BUILTIN_SCENARIOS, **BUILTIN_STUDIES}


def RegisterScenario(spec: ScenarioSpec) -> None:
    """Adds (or replaces) a scenario in the registry under ``spec.name`` (this process only: a sweep's
    workers find a scenario of a user's own module by its ``module:SPEC`` name)."""
    _REGISTRY[spec.name] = spec


def ScenarioNames() -> list[str]:
    """Registered scenario names, sorted."""
    return sorted(_REGISTRY)


def _resolve(name: str) -> ScenarioSpec:
    module, _, attr = name.partition(":")
    try:
        spec = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as e:
        raise ConfigError(f"scenario: cannot import '{name}' ({e})") from None
    if not isinstance(spec, ScenarioSpec):
        raise ConfigError(f"scenario: '{name}' is not a ScenarioSpec")
    return spec


def GetScenario(name: str) -> ScenarioSpec:
    """The registered scenario ``name``, or ``package.module:ATTRIBUTE`` naming a ScenarioSpec.

    Raises:
        ConfigError: listing the known names, or saying why ``module:ATTRIBUTE`` does not resolve.
    """
    if ":" in name:
        return _resolve(name)
    if name not in _REGISTRY:
        raise ConfigError(f"scenario: '{name}' is not one of {', '.join(sorted(_REGISTRY))}")
    entry = _REGISTRY[name]
    return _resolve(entry) if isinstance(entry, str) else entry


def MakeConfig(spec: ScenarioSpec, base: str | None = None, values: dict | None = None, *, seed: int | None = None):
    """The config of ``spec``: YAML ``base`` on its defaults, then ``values`` (dotted path -> value), validated.

    ``seed`` (if given) is written into every ``spec.seed_fields`` path.
    """
    if base is not None and not isinstance(base, str):
        raise ConfigError(f"base: expected YAML text (DumpConfig(config)), got {type(base).__name__}")
    config = LoadConfig(spec.config_type, base)
    for key, value in (values or {}).items():
        SetField(config, key, copy.deepcopy(value))
    if seed is not None:
        for path in spec.seed_fields:
            if not HeldVariantLacks(config, path):  # the EE sensor has no noise seed
                SetField(config, path, int(seed))
    config.validate()
    return config
