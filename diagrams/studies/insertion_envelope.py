"""The misalignment envelope: the largest misalignment per axis below which every insertion succeeds.

Gattringer et al. 2021 §7.2 report it as ±0.25 mm / ±0.2° under position control and
±1 mm / ±1° with admittance, over 287 cycles with random displacements. Here, per axis
(``lateral``: a displacement of magnitude a in a random direction of the TCP's xy plane;
``tilt``: a tilt ±a about the TCP x axis), a magnitude is inside the envelope when every one
of ``samples`` seeded cycles at it succeeds (``diagrams/scenarios/insertion.py``'s criterion), and the
boundary is found by bisection between a magnitude inside and one outside. Each magnitude's
cycles run through the analysis engine's sweep runner (``OUT/a_<magnitude>/results.csv``,
resumable, one process per core). A cycle is, by default, the tool change's subtasks 5 and 6
restored from the cached state after the lift (``diagrams/scenarios/tool_change.py``): the paper's
Monte Carlo, which displaced the tool in subtask 5 of each of its 287 cycles.

Examples:
    >>> from basesense.diagrams.studies.insertion_envelope import EnvelopeCases, EnvelopeStudyConfig, RunEnvelopeStudy
    >>> [sorted(c) for c in EnvelopeCases("lateral", 1e-3, samples=2, seed=0)]
    [['dx', 'dy'], ['dx', 'dy']]
    >>> config = EnvelopeStudyConfig(sensors=["ee_ft"], axes=["lateral"], samples=2)
    >>> config.validate()
    >>> r = RunEnvelopeStudy(config, "out/envelope")  # doctest: +SKIP
"""

import functools
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from basesense.diagrams.analysis.configs import ApplyOverrides, DumpConfig
from basesense.diagrams.analysis.json_output import StrictJson
from basesense.diagrams.analysis.plots import SaveFigure
from basesense.diagrams.analysis.registry import StudySpec
from basesense.diagrams.analysis.stability import BisectEnvelope
from basesense.diagrams.analysis.sweep import (
    ClaimStudyFolder,
    RunConcurrently,
    RunSweep,
    StudyExecutor,
    SweepExecution,
    SweepSpec,
)
from basesense.diagrams.scenarios.insertion import FORCE_LIMIT_N, SENSORS, InsertionScenario, MountForSensor
from basesense.diagrams.scenarios.tool_change import ToolChangeScenario
from basesense.diagrams.studies.paper_chain import PAPER_CHAIN_SENSORS, PaperChainOverrides
from basesense.plants.validation import ConfigError, check_choice, check_scalar, field_prefix, show

AXES = ("lateral", "tilt")


def SampledCases(axis: str, largest: float, cycles: int, seed: int) -> tuple[list[dict], np.ndarray]:
    """``cycles`` misalignments with magnitudes uniform in [0, largest] and random directions (lateral) or
    signs (tilt), seeded: (sweep cases, their magnitudes [m or rad])."""
    check_choice("axis", axis, AXES)
    rng = np.random.default_rng([int(seed), 287])
    a = rng.uniform(0.0, largest, cycles)
    if axis == "lateral":
        phi = rng.uniform(0.0, 2 * np.pi, cycles)
        return [{"dx": float(m * np.cos(p)), "dy": float(m * np.sin(p))} for m, p in zip(a, phi, strict=True)], a
    sign = rng.choice([-1.0, 1.0], cycles)
    return [{"dtheta": float(m * g), "dx": 0.0} for m, g in zip(a, sign, strict=True)], a


def EnvelopeFromSamples(magnitudes, succeeded) -> tuple[float, float]:
    """(largest magnitude below every failure that succeeded, smallest failing magnitude; inf if none failed)."""
    a, ok = np.asarray(magnitudes, float), np.asarray(succeeded, bool)
    first_failure = float(a[~ok].min()) if np.any(~ok) else np.inf
    below = a[ok & (a < first_failure)]
    return (float(below.max()) if below.size else 0.0), first_failure


def EnvelopeCases(axis: str, magnitude: float, samples: int, seed: int) -> list[dict]:
    """``samples`` misalignments of the given magnitude [m or rad], seeded: sweep cases (field -> value)."""
    check_choice("axis", axis, AXES)
    rng = np.random.default_rng([int(seed), int(round(magnitude * 1e7))])
    if axis == "lateral":
        phi = rng.uniform(0.0, 2 * np.pi, samples)
        return [{"dx": float(magnitude * np.cos(p)), "dy": float(magnitude * np.sin(p))} for p in phi]
    return [{"dtheta": float(magnitude * s), "dx": 0.0} for s in rng.choice([-1.0, 1.0], samples)]


#: What one cycle is: ``tool_change`` (subtasks 5-6 from the cached state after the lift, the default) or
#: ``insertion`` (subtask 6 alone from a settled start, the tool misplaced in the gripper; cheaper to set up).
CYCLES = ("tool_change", "insertion")


@dataclass
class EnvelopeStudyConfig:
    """The envelope study: per wrench source and axis, the largest misalignment every cycle survives.

    Attributes:
        sensors: Wrench sources (``SENSORS``: ee_ft, load_cells, spoke_plate, none = position control); on the base
            ``MountForSensor`` picks the mount.
        axes: ``lateral`` [m] and/or ``tilt`` [rad].
        lateral: The lateral search's bracket [m]: a magnitude inside the envelope and one outside.
        tilt: The tilt search's bracket [rad].
        samples: Cycles per magnitude the bisection tries (seeded directions).
        cycles: Monte Carlo cycles at magnitudes uniform in [0, outside] before the bisection (the paper ran 287).
        cycle: One of ``CYCLES``.
        chain: ``ideal`` or ``paper``, the base sensor's chain (``InsertionScenario.chain``); None: the cycle's own,
            ``paper`` for insertion cycles (identified calibration and the eq. 20 model; no effect on none and
            ee_ft), ``ideal`` for the tool change (its payload switch needs the quasi-static model).
        rel_tol: The bisection stops at this bracket width over its outer end.
        seed: Seeds the directions and the sampled magnitudes.
        overrides: ``key=value`` overrides of every cycle's scenario (ToolChangeScenario: the insertion's fields
            under ``insertion.``; InsertionScenario for ``cycle: insertion``).
        execution: Where its cycles run: a local process pool (``workers`` of them; None: one per core) or a Dask
            cluster (``executor: dask``, ``scheduler: tcp://HOST:PORT``), one client for the whole study.
    """

    sensors: list[str] = field(default_factory=lambda: ["none", "ee_ft", "load_cells"])
    axes: list[str] = field(default_factory=lambda: ["lateral", "tilt"])
    lateral: list[float] = field(default_factory=lambda: [2e-4, 2e-3])
    tilt: list[float] = field(default_factory=lambda: [1e-3, 3e-2])
    samples: int = 4
    cycles: int = 0
    cycle: str = "insertion"
    chain: str | None = None
    rel_tol: float = 0.1
    seed: int = 0
    overrides: list[str] = field(default_factory=list)
    execution: SweepExecution = field(default_factory=SweepExecution)

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field (before anything runs)."""
        if not self.sensors:
            raise ConfigError("sensors: name at least one wrench source")
        for k, sensor in enumerate(self.sensors):
            check_choice(f"sensors[{k}]", sensor, SENSORS)
        if not self.axes:
            raise ConfigError("axes: name at least one of lateral, tilt")
        for k, axis in enumerate(self.axes):
            check_choice(f"axes[{k}]", axis, AXES)
        for axis, unit in (("lateral", "m"), ("tilt", "rad")):
            bracket = getattr(self, axis)
            ok = (
                isinstance(bracket, list | tuple)
                and len(bracket) == 2
                and all(isinstance(x, int | float) for x in bracket)
            )
            if not (ok and np.isfinite(bracket).all() and 0 < bracket[0] < bracket[1]):
                raise ConfigError(
                    f"{axis}: the bracket {show(bracket)} {unit} needs two finite numbers, "
                    "0 < in < out (a magnitude inside the envelope, one outside)"
                )
        if not isinstance(self.samples, int) or self.samples < 1:
            raise ConfigError(f"samples: {show(self.samples)} must be an integer >= 1 (cycles per magnitude)")
        if not isinstance(self.cycles, int) or self.cycles < 0:
            raise ConfigError(f"cycles: {show(self.cycles)} must be an integer >= 0")
        check_choice("cycle", self.cycle, CYCLES)
        if self.chain is not None:
            check_choice("chain", self.chain, ("ideal", "paper"))
        if self.resolved_chain() == "paper" and self.cycle != "insertion":
            raise ConfigError(
                "chain: 'paper' fits the eq. 20 model along the insertion's path; use cycle insertion "
                "(the tool change's payload switch needs the quasi-static model)"
            )
        if not (isinstance(self.rel_tol, int | float) and np.isfinite(self.rel_tol) and 0 < self.rel_tol < 1):
            raise ConfigError(
                f"rel_tol: {show(self.rel_tol)} must lie in (0, 1) (the bisection's bracket width / outer end)"
            )
        check_scalar("seed", self.seed, nonnegative=True)
        with field_prefix("execution."):
            self.execution.validate()
        if not all(isinstance(o, str) and "=" in o for o in self.overrides):
            raise ConfigError(f"overrides: {show(self.overrides)} must be key=value strings")
        for sensor in self.sensors:
            self.cycle_config(sensor)  # an override of an unknown field or of a wrong type is refused here

    def resolved_chain(self) -> str:
        """``chain``, or the cycle's own when it is None."""
        if self.chain is not None:
            return self.chain
        return "paper" if self.cycle == "insertion" else "ideal"

    def cycle_config(self, sensor: str):
        """The scenario one cycle of ``sensor`` runs (before the paper chain's identified calibration), with the
        overrides applied and validated."""
        if self.cycle == "tool_change":
            config = ToolChangeScenario(stop_after=6)
            config.insertion.sensor, config.insertion.station.mount = sensor, MountForSensor(sensor)
        else:
            config = InsertionScenario(sensor=sensor)
            config.station.mount = MountForSensor(sensor)
        try:
            ApplyOverrides(config, self.overrides)
            config.validate()
        except ConfigError as e:
            raise ConfigError(f"overrides: {e}", field="overrides") from None
        return config


def CycleBase(config: EnvelopeStudyConfig, sensor: str, *, progress: bool = False) -> str:
    """The YAML of the scenario every cycle of ``sensor`` starts from: ``config.cycle_config(sensor)``, on the paper's
    chain (identified calibration, eq. 20) where ``config`` asks for it; the calibration is run once and cached."""
    scenario = config.cycle_config(sensor)
    if config.resolved_chain() == "paper" and sensor in PAPER_CHAIN_SENSORS:
        ApplyOverrides(scenario, PaperChainOverrides(scenario, progress=progress))
    return DumpConfig(scenario)


def InsertionEnvelope(
    config: EnvelopeStudyConfig,
    sensor: str,
    axis: str,
    out,
    *,
    progress: bool = False,
    resume: bool = False,
    executor=None,
    base: str | None = None,
) -> dict:
    """The envelope of one wrench source along one axis, by sampling plus bisection; JSON-ready.

    With ``config.cycles`` > 0 a Monte Carlo stage comes first: that many cycles at magnitudes uniform in
    [0, outside] (``SampledCases``); its largest success below the smallest failure and that failure
    (``EnvelopeFromSamples``) narrow the bracket the bisection then refines. Its points are returned for
    the success scatter.

    Args:
        config: The study (its bracket for ``axis``, samples, cycle, chain, overrides, workers).
        sensor: A wrench source of ``SENSORS``.
        axis: lateral [m] or tilt [rad].
        out: Output folder (one sweep per magnitude tried).
        resume: Reuse the magnitudes already recorded under ``out`` by an interrupted run of the same study (their
            sweeps resume; the cycles they finished are not run again).
        executor: What ``StudyExecutor(config.execution)`` yields, when a study shares one; None opens its own.
        base: ``CycleBase(config, sensor)``, when the caller has it; None computes it.
    """
    config.validate()
    check_choice("sensor", sensor, SENSORS)
    check_choice("axis", axis, AXES)
    if executor is None:
        with StudyExecutor(config.execution) as executor:
            return InsertionEnvelope(
                config, sensor, axis, out, progress=progress, resume=resume, executor=executor, base=base
            )
    inside, outside = getattr(config, axis)
    samples, seed, cycle, cycles = config.samples, config.seed, config.cycle, config.cycles
    out = Path(out)
    tried, known_out = {}, False
    base_yaml = CycleBase(config, sensor, progress=progress) if base is None else base

    def run(cases, folder):
        spec = SweepSpec(scenario=cycle, cases=cases, base=base_yaml, seed=seed)
        again = resume and (out / folder / "sweep.json").exists()
        rows = RunSweep(
            spec, out / folder, executor=executor, workers=config.execution.workers, progress=progress, resume=again
        ).rows
        return rows, [r["status"] == "ok" and r.get("success") == 1.0 for r in rows]

    sampled = []
    if cycles > 0:
        cases, mags = SampledCases(axis, outside, cycles, seed)
        rows, ok = run(cases, "sampled")
        sampled = [
            {
                "magnitude": float(a),
                **c,
                "success": bool(k),
                "status": r["status"],
                "max_force_N": float(r.get("max_force_N", np.nan)),
            }
            for a, c, k, r in zip(mags, cases, ok, rows, strict=True)
        ]
        lo_s, hi_s = EnvelopeFromSamples(mags, ok)
        known_out = hi_s < np.inf  # a sampled failure is a failure: no need to confirm it
        outside = hi_s if known_out else outside

    def succeeds(a: float) -> bool:
        if a in tried:  # a magnitude is run once (its sweep folder is its record)
            return tried[a]["succeeded"] == tried[a]["cycles"]
        rows, ok = run(EnvelopeCases(axis, a, samples, seed), f"a_{a:.6g}")
        tried[a] = {
            "cycles": len(ok),
            "succeeded": int(sum(ok)),
            "max_force_N": max(float(r.get("max_force_N", np.nan)) for r in rows),
            **FailureModes(rows),
        }
        return all(ok)

    if cycles > 0 and lo_s > inside:
        # The sampled cycles' largest success below their first failure narrows the bracket from inside, but only
        # if the bisection's own directions at that magnitude succeed too; else it is a failure, the outer end.
        if succeeds(lo_s):
            inside = lo_s
        else:
            outside, known_out = lo_s, True
    lo, hi, n = BisectEnvelope(
        succeeds, inside, outside, rel_tol=config.rel_tol, check_outside=not (cycles > 0 and known_out)
    )
    return {
        "sensor": sensor,
        "axis": axis,
        "cycle": cycle,
        "unit": "m" if axis == "lateral" else "rad",
        "envelope": lo,
        "first_failure": hi,
        "magnitudes_tried": n,
        "samples_per_magnitude": samples,
        "cycles": sum(v["cycles"] for v in tried.values()) + len(sampled),
        "sampled": sampled,
        "tried": {f"{k:.6g}": v for k, v in sorted(tried.items())},
    }


def RunEnvelopeStudy(
    config: EnvelopeStudyConfig, out, *, progress: bool = False, resume: bool = False, echo=None
) -> dict:
    """Every source and axis of ``config`` (``InsertionEnvelope`` each, in ``out/<sensor>_<axis>``); writes
    ``envelope.json``, ``envelope.md`` and ``envelope_scatter.png`` into ``out``; returns the results keyed
    ``sensor/axis``. ``echo(line)`` (optional) is told each envelope as it is found."""
    config.validate()
    out = Path(out)
    ClaimStudyFolder(out, "insertion_envelope", resume, write=False)  # before a cluster is reached
    with StudyExecutor(config.execution) as executor:
        ClaimStudyFolder(out, "insertion_envelope", resume)
        bases = {sensor: CycleBase(config, sensor, progress=progress) for sensor in config.sensors}
        jobs = {
            f"{sensor}/{axis}": functools.partial(
                InsertionEnvelope,
                config,
                sensor,
                axis,
                out / f"{sensor}_{axis}",
                progress=progress,
                resume=resume,
                executor=executor,
                base=bases[sensor],
            )
            for sensor in config.sensors
            for axis in config.axes
        }

        def found(key: str, r: dict) -> None:
            if echo is not None:
                sensor, axis = key.split("/")
                unit, scale = ("mm", 1e3) if axis == "lateral" else ("deg", np.degrees(1.0))
                echo(
                    f"  {sensor:10s} {axis:7s} envelope ±{r['envelope'] * scale:.3g} {unit} (first failure at "
                    f"{r['first_failure'] * scale:.3g} {unit}; {r['cycles']} cycles)"
                )

        results = RunConcurrently(jobs, executor, found)
    out.mkdir(parents=True, exist_ok=True)
    (out / "envelope.json").write_text(StrictJson(results, indent=2))
    (out / "envelope.md").write_text(EnvelopeMarkdown(results) + "\n")
    PlotEnvelope(results, out / "envelope_scatter.png")
    return results


def EnvelopeMetrics(results: dict) -> dict:
    """The study's scalars (a sweep's columns): ``envelope_<sensor>_<axis>`` and ``first_failure_<sensor>_<axis>``
    [m or rad] and the ``cycles`` run."""
    out = {"cycles": float(sum(r["cycles"] for r in results.values()))}
    for key, r in results.items():
        name = key.replace("/", "_")
        out[f"envelope_{name}"], out[f"first_failure_{name}"] = r["envelope"], r["first_failure"]
    return out


def FailureModes(rows: list) -> dict:
    """How a magnitude's cycles failed: ``unseated`` (the tool stopped short of its seat: a stall or jam the force
    criterion does not see), ``over_limit`` (seated, but the contact force or moment passed the limit),
    ``saturated`` (a drive clamped), ``errors`` (a cycle did not finish: diverged or failed)."""
    done = [r for r in rows if r.get("status") == "ok"]
    return {
        "unseated": sum(1 for r in done if r.get("seated") == 0.0),
        "over_limit": sum(
            1 for r in done if r.get("seated") == 1.0 and r.get("success") == 0.0 and not r.get("saturated")
        ),
        "saturated": sum(1 for r in done if r.get("saturated") == 1.0),
        "errors": len(rows) - len(done),
    }


def EnvelopeMarkdown(results: dict) -> str:
    """The envelope table of ``InsertionEnvelope`` results keyed ``sensor/axis``, with how the first failing
    magnitude failed and the paper's envelope beside each (Gattringer et al. 2021 §7.2)."""
    lines = [
        "| source | axis | envelope | first failure | its cycles: unseated / over the limit / saturated | "
        "cycles | paper |",
        "|---|---|---|---|---|---|---|",
    ]
    for key, r in results.items():
        sensor, axis = key.split("/")
        unit, scale, k = ("mm", 1e3, 0) if axis == "lateral" else ("deg", np.degrees(1.0), 1)
        paper = PAPER_ENVELOPE["position" if sensor == "none" else "admittance"][k] * scale
        first = r["tried"].get(f"{r['first_failure']:.6g}", {})
        modes = (
            f"{first.get('unseated', '-')} / {first.get('over_limit', '-')} / {first.get('saturated', '-')}"
            if first
            else "-"
        )
        lines.append(
            f"| {sensor} | {axis} | ±{r['envelope'] * scale:.2f} {unit} | {r['first_failure'] * scale:.2f} "
            f"{unit} | {modes} | {r['cycles']} | ±{paper:.2f} {unit} |"
        )
    return "\n".join(lines)


#: The paper's envelopes (§7.2): (lateral [m], tilt [rad]) without and with admittance control.
PAPER_ENVELOPE = {"position": (2.5e-4, np.radians(0.2)), "admittance": (1e-3, np.radians(1.0))}


def PlotEnvelope(results: dict, path=None) -> Figure:
    """Success scatter over the misalignment magnitude (one row per axis, one colour per source), with each
    source's envelope and the paper's two envelopes as vertical lines; ``results`` as InsertionEnvelope's,
    keyed ``sensor/axis``."""
    axes_present = [a for a in AXES if any(k.endswith("/" + a) for k in results)]
    fig, axs = plt.subplots(len(axes_present), 1, figsize=(9, 3.2 * len(axes_present)), squeeze=False)
    for ax, axis in zip(axs[:, 0], axes_present, strict=True):
        scale, unit = (1e3, "mm") if axis == "lateral" else (np.degrees(1.0), "deg")
        for i, (key, r) in enumerate(k for k in results.items() if k[0].endswith("/" + axis)):
            colour = f"C{i}"
            pts = [(float(a), v["succeeded"] == v["cycles"], v["max_force_N"]) for a, v in r["tried"].items()]
            pts += [(p["magnitude"], p["success"], p["max_force_N"]) for p in r.get("sampled", [])]
            for ok, marker in ((True, "o"), (False, "x")):
                sel = [(a * scale, f) for a, k, f in pts if k == ok]
                if sel:
                    ax.scatter(
                        *zip(*sel, strict=True),
                        c=colour,
                        marker=marker,
                        s=18,
                        label=f"{key.split('/')[0]} {'success' if ok else 'failure'}",
                    )
            ax.axvline(r["envelope"] * scale, color=colour, lw=1.0, label=f"{key.split('/')[0]} envelope")
        for name, ls in (("position", ":"), ("admittance", "--")):
            ax.axvline(
                PAPER_ENVELOPE[name][0 if axis == "lateral" else 1] * scale,
                color="k",
                ls=ls,
                lw=0.8,
                label=f"paper, {name}",
            )
        ax.axhline(FORCE_LIMIT_N, color="r", ls="--", lw=0.6, label=f"force limit, {FORCE_LIMIT_N:g} N (§7.2)")
        # A failed cycle's force reaches thousands of newtons where the cycles that matter stay near 100 N: a
        # logarithmic axis shows both.
        ax.set_yscale("log")
        ax.set_xlabel(f"{axis} misalignment [{unit}]")
        ax.set_ylabel("peak |F| at the TCP [N]")
        ax.set_title(f"Insertion envelope, {axis}: each cycle's peak force (o success, x failure)")
        ax.legend(fontsize=7, ncol=3, loc="upper left")
        ax.grid(alpha=0.3, which="both")
    return SaveFigure(fig, path)


SPEC = StudySpec(
    name="insertion_envelope",
    description="the misalignment envelope per wrench source and axis (Gattringer §7.2)",
    config_type=EnvelopeStudyConfig,
    study=lambda config, out, progress, resume: RunEnvelopeStudy(
        config, out, progress=progress, resume=resume, echo=print if progress else None
    ),
    scalars=EnvelopeMetrics,
    result_key="envelopes",
    summary=lambda config, results: (
        f"insert-envelope ({config.cycle} cycles, {config.resolved_chain()} chain):\n{EnvelopeMarkdown(results)}"
    ),
    metrics=(
        "cycles",
        "envelope_none_lateral",
        "envelope_none_tilt",
        "envelope_ee_ft_lateral",
        "envelope_ee_ft_tilt",
        "envelope_load_cells_lateral",
        "envelope_load_cells_tilt",
    ),
)
