"""One-at-a-time sensitivity of the insertion envelope to the estimated figures that set it.

Each parameter below is an [EST] of the model (or a geometry chosen to keep cycles short) that the study's outcome
rests on. ``InsertionSensitivity`` (a ``SensitivityStudyConfig``) scales one at a time by each factor (default
x0.3, x1, x3) and computes the
lateral (or tilt) envelope per wrench source (default: position only, ``none``, and admittance from the load cells) with
``InsertionEnvelope`` (sampling plus bisection), everything else at its default. The x1 row is the study's own.

Parameters (the scenario field each scales, from its default):

- ``cell_transverse_stiffness``: ``station.mount.transverse_stiffness`` (the load cells', 1e6 N/m [EST]); it sets
  the load-cell base's 9-12 Hz modes and part of the TCP compliance.
- ``joint_stiffness``: ``station.elastic_joints.stiffness`` (the TX90L's [EST] gear stiffnesses, all six scaled):
  with the servo's integral action it is most of the TCP compliance.
- ``servo_bandwidth``: the whole cascade, ``station.servo.speed_bandwidth_hz`` and ``position_gain`` by the factor,
  ``position_integral_gain`` by its square (the same damping).
- ``clearance``: ``toolholder.clearance`` (0.1 mm, the paper's kind of fit).
- ``bore_depth``: ``toolholder.bore_depth`` (10 mm, short to keep cycles cheap; the tool stays 40 mm long); the
  tool's two contact bands shrink with a bore too shallow for them (``band_length`` at most half the bore below
  its opening), so x0.3 is a 3 mm clamp with 0.5 mm bands.

Examples:
    >>> from basesense.diagrams.studies.insertion_sensitivity import PARAMETERS, SensitivityOverrides
    >>> SensitivityOverrides("clearance", 3.0)
    ['toolholder.clearance=0.0003']
    >>> sorted(PARAMETERS)[:2]
    ['bore_depth', 'cell_transverse_stiffness']
"""

import functools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from basesense.diagrams.analysis.configs import ApplyOverrides
from basesense.diagrams.analysis.json_output import StrictJson
from basesense.diagrams.analysis.registry import StudySpec
from basesense.diagrams.analysis.sweep import ClaimStudyFolder, RunConcurrently, StudyExecutor, SweepExecution
from basesense.diagrams.scenarios.insertion import SENSORS, InsertionScenario, MountForSensor
from basesense.diagrams.studies.insertion_envelope import (
    AXES,
    PAPER_ENVELOPE,
    CycleBase,
    EnvelopeStudyConfig,
    InsertionEnvelope,
)
from basesense.plants.validation import ConfigError, check_choice, check_scalar, show

#: The parameters and what each scales (module docstring).
PARAMETERS = {
    "cell_transverse_stiffness": "load cells' transverse stiffness",
    "joint_stiffness": "joint (gear) stiffnesses",
    "servo_bandwidth": "servo bandwidth (speed and position loops)",
    "clearance": "tool-holder clearance",
    "bore_depth": "bore depth",
}
FACTORS = (0.3, 1.0, 3.0)


def _default() -> InsertionScenario:
    return InsertionScenario()


def SensitivityOverrides(parameter: str, factor: float) -> list[str]:
    """The ``key=value`` overrides that scale ``parameter`` by ``factor`` from the insertion's default."""
    check_choice("parameter", parameter, tuple(PARAMETERS))
    if not (np.isfinite(factor) and factor > 0):
        raise ConfigError(f"factor: {factor} must be a finite number > 0")
    s = _default()
    if parameter == "cell_transverse_stiffness":
        return [f"station.mount.transverse_stiffness={s.station.mount.transverse_stiffness * factor:.6g}"]
    if parameter == "joint_stiffness":
        k = s.station.elastic_joints.resolved(s.station.arm)[0] * factor
        return ["station.elastic_joints.stiffness=[" + ", ".join(f"{x:.6g}" for x in k) + "]"]
    if parameter == "servo_bandwidth":
        v = s.station.servo
        return [
            f"station.servo.speed_bandwidth_hz={v.speed_bandwidth_hz * factor:.6g}",
            f"station.servo.position_gain={v.position_gain * factor:.6g}",
            f"station.servo.position_integral_gain={v.position_integral_gain * factor**2:.6g}",
        ]
    if parameter == "clearance":
        return [f"toolholder.clearance={s.toolholder.clearance * factor:.6g}"]
    h = s.toolholder
    depth = h.bore_depth * factor
    band = min(h.band_length, (depth - h.chamfer_radius) / 2)
    return [f"toolholder.bore_depth={depth:.6g}"] + (
        [f"toolholder.band_length={band:.6g}"] if band < h.band_length else []
    )


@dataclass
class SensitivityStudyConfig:
    """The sensitivity study (module docstring).

    Attributes:
        parameters: The parameters scaled, one at a time (``PARAMETERS``).
        factors: The factors each is scaled by [-] (x1 is the study's own row, run once for every parameter).
        sensors: The wrench sources compared (``SENSORS``).
        axis: ``lateral`` [m] or ``tilt`` [rad].
        outside: The bisection's outer start [m or rad]; None: 4 mm lateral, 3 deg tilt. It starts inside from
            half the clearance in use (lateral: a misalignment inside the clearance never touches) or 1 mrad.
        samples: Cycles per magnitude.
        rel_tol: The bisection stops at this bracket width over its outer end.
        seed: Seeds the directions.
        execution: Where its cycles run (``SweepExecution``): a local pool, or a Dask cluster that then holds every
            envelope's cycles at once.
    """

    parameters: list[str] = field(default_factory=lambda: list(PARAMETERS))
    factors: list[float] = field(default_factory=lambda: list(FACTORS))
    sensors: list[str] = field(default_factory=lambda: ["none", "load_cells"])
    axis: str = "lateral"
    outside: float | None = None
    samples: int = 2
    rel_tol: float = 0.15
    seed: int = 0
    execution: SweepExecution = field(default_factory=SweepExecution)

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field; every scaled scenario is validated (before anything runs)."""
        if not self.parameters:
            raise ConfigError("parameters: name at least one of " + ", ".join(PARAMETERS))
        for k, p in enumerate(self.parameters):
            check_choice(f"parameters[{k}]", p, tuple(PARAMETERS))
        if not self.factors or any(not (isinstance(f, int | float) and np.isfinite(f) and f > 0) for f in self.factors):
            raise ConfigError(f"factors: {show(self.factors)} must be finite numbers > 0")
        if not self.sensors:
            raise ConfigError("sensors: name at least one wrench source")
        for k, sensor in enumerate(self.sensors):
            check_choice(f"sensors[{k}]", sensor, SENSORS)
        check_choice("axis", self.axis, AXES)
        if self.outside is not None:
            check_scalar("outside", self.outside, positive=True)
        self.envelope_config(1e-6, 1.0).validate()  # samples, rel_tol, seed, execution
        for p in self.parameters:
            for f in self.factors:
                for sensor in self.sensors:
                    scaled = InsertionScenario(sensor=sensor)
                    scaled.station.mount = MountForSensor(sensor)
                    try:
                        ApplyOverrides(scaled, SensitivityOverrides(p, f))
                        scaled.validate()
                    except ConfigError as e:
                        raise ConfigError(f"{p} x{f:g}: {e}", field="factors") from None

    def outer_start(self) -> float:
        """``outside``, or the axis's default [m or rad]."""
        if self.outside is not None:
            return float(self.outside)
        return 4e-3 if self.axis == "lateral" else float(np.radians(3.0))

    def envelope_config(self, inside: float, outside: float, overrides: list[str] | None = None) -> EnvelopeStudyConfig:
        """One envelope of the study: insertion cycles with the ideal chain, this axis's bracket."""
        bracket = {"lateral": [2e-4, 2e-3], "tilt": [1e-3, 3e-2], self.axis: [inside, outside]}
        return EnvelopeStudyConfig(
            sensors=list(self.sensors),
            axes=[self.axis],
            lateral=bracket["lateral"],
            tilt=bracket["tilt"],
            samples=self.samples,
            cycle="insertion",
            chain="ideal",
            rel_tol=self.rel_tol,
            seed=self.seed,
            overrides=list(overrides or []),
            execution=self.execution,
        )


def InsertionSensitivity(config: SensitivityStudyConfig, out, *, progress: bool = False, resume: bool = False) -> dict:
    """The envelope along ``config.axis`` per parameter, factor and wrench source (insertion cycles, subtask 6);
    JSON-ready; also written to ``out/sensitivity.json`` and ``out/sensitivity.md``.

    Returns ``{"rows": [...], "baseline": {...}}``, each row with its parameter, factor, overrides and
    ``envelope`` / ``first_failure`` [m or rad] per sensor. ``resume`` reuses what an interrupted run of the same
    study recorded under ``out``.
    """
    config.validate()
    out = Path(out)
    ClaimStudyFolder(out, "insertion_sensitivity", resume, write=False)  # before a cluster is reached
    clearance0 = _default().toolholder.clearance
    outside = config.outer_start()
    variants = {"baseline": ([], clearance0)}  # folder -> (overrides, clearance); x1 is the baseline's row
    for p in config.parameters:
        for f in config.factors:
            if f != 1.0:
                variants[f"{p}_x{f:g}"] = (
                    SensitivityOverrides(p, f),
                    clearance0 * f if p == "clearance" else clearance0,
                )
    with StudyExecutor(config.execution) as executor:
        ClaimStudyFolder(out, "insertion_sensitivity", resume)
        jobs = {}
        for folder, (overrides, clearance) in variants.items():
            inside = 0.5 * clearance if config.axis == "lateral" else 1e-3
            envelope = config.envelope_config(inside, outside, overrides)
            for sensor in config.sensors:
                jobs[folder, sensor] = functools.partial(
                    InsertionEnvelope,
                    envelope,
                    sensor,
                    config.axis,
                    out / folder / sensor,
                    progress=progress,
                    resume=resume,
                    executor=executor,
                    base=CycleBase(envelope, sensor),
                )
        found = RunConcurrently(jobs, executor)
    envelopes = {
        folder: {
            sensor: {k: found[folder, sensor][k] for k in ("envelope", "first_failure", "cycles")}
            for sensor in config.sensors
        }
        for folder in variants
    }
    baseline = envelopes["baseline"]
    rows = []
    for p in config.parameters:
        for f in config.factors:
            res = baseline if f == 1.0 else envelopes[f"{p}_x{f:g}"]
            overrides = [] if f == 1.0 else variants[f"{p}_x{f:g}"][0]
            rows.append({"parameter": p, "factor": f, "overrides": overrides, **res})
    result = {
        "axis": config.axis,
        "unit": "m" if config.axis == "lateral" else "rad",
        "samples_per_magnitude": config.samples,
        "rel_tol": config.rel_tol,
        "sensors": list(config.sensors),
        "baseline": baseline,
        "rows": rows,
    }
    out.mkdir(parents=True, exist_ok=True)
    (out / "sensitivity.json").write_text(StrictJson(result, indent=2))
    (out / "sensitivity.md").write_text(SensitivityMarkdown(result) + "\n")
    return result


def SensitivityMetrics(result: dict) -> dict:
    """The study's scalars (a sweep's columns): ``envelope_<sensor>_<parameter>_x<factor>`` [m or rad]."""
    return {
        f"envelope_{s}_{r['parameter']}_x{r['factor']:g}": r[s]["envelope"]
        for r in result["rows"]
        for s in result["sensors"]
    }


def SensitivityMarkdown(result: dict) -> str:
    """The table of ``InsertionSensitivity``'s result: one row per parameter and factor, envelope [mm or deg] per
    source, the paper's beside them."""
    sensors, lateral = result["sensors"], result["axis"] == "lateral"
    scale, unit, k = (1e3, "mm", 0) if lateral else (np.degrees(1.0), "deg", 1)
    head = "| parameter | factor | " + " | ".join(f"{s} {result['axis']} envelope [{unit}]" for s in sensors) + " |"
    lines = [head, "|---|---|" + "---|" * len(sensors)]
    for r in result["rows"]:
        cells = " | ".join(
            f"±{r[s]['envelope'] * scale:.2f} (fails {r[s]['first_failure'] * scale:.2f})" for s in sensors
        )
        lines.append(f"| {PARAMETERS[r['parameter']]} | x{r['factor']:g} | {cells} |")
    pos, adm = PAPER_ENVELOPE["position"][k] * scale, PAPER_ENVELOPE["admittance"][k] * scale
    lines += [
        "",
        f"Paper (Gattringer et al. 2021 §7.2): ±{pos:.2f} {unit} position only, ±{adm:.2f} {unit} with admittance.",
    ]
    return "\n".join(lines)


SPEC = StudySpec(
    name="insertion_sensitivity",
    description="the insertion envelope's sensitivity to the estimated figures",
    config_type=SensitivityStudyConfig,
    study=lambda config, out, progress, resume: InsertionSensitivity(config, out, progress=progress, resume=resume),
    scalars=SensitivityMetrics,
    metrics=tuple(f"envelope_{s}_{p}_x{f:g}" for p in PARAMETERS for f in FACTORS for s in ("none", "load_cells")),
    result_key="sensitivity",
    summary=lambda config, result: SensitivityMarkdown(result),
)
