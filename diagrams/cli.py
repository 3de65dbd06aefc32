"""The ``basesense`` command line (also ``python -m basesense.diagrams``).

Subcommands (each writes metrics.json and PNG plots to ``--out DIR``):

    basesense static --arm tx90l --mount load_cells --q 0 0.5 0 0 0.6 0 --out out/static
    basesense static --config my.yaml --set station.tool.mass=3.0 --out out/static
    basesense demo --out out          # static job on every mount, report.md with plots
    basesense linearize hold --at station.friction_enabled=false --at kd_scale=2 \
        --inputs feedforward_torque --outputs "joint_state[0:6]" --out out/lin
    basesense sweep hold --grid kd_scale=2.2:3.0:17 --set station.friction_enabled=false \
        --set settle_time=1.5 --workers 2 --linearize --out out/sweep_kd [--resume]
    basesense sweep single_joint --random 50 --seed 3 --range kd=1:300 --executor dask --out out/mc
    basesense calibrate --sensor load_cells --seed 1 --out out/cal     # or spoke_plate, or both
    basesense estimate --mount load_cells --motion slow --set model_mass_error=0.03 --out out/est
    basesense track --task triangle --controller all --out out/track    # or circle, payload, torque
    basesense track --arm titan2 --task small_triangle --out out/titan  # or triangle, circle, payload (Tables 2-4)
    basesense insert --sensor ee_ft --dx 0.0005 --out out/insert        # or --sensor none
    basesense tool-change --sensor load_cells --dx 0.0008 --out out/tool_change   # the nine subtasks
    basesense insert-envelope --sensor none ee_ft --axis lateral --samples 4 --out out/envelope  # the paper's chain
    basesense insert-envelope --cycles 287 --executor dask --scheduler tcp://host:8786 --out out/env  # on a cluster
    basesense press --ratio 1.9 --lag 0 --out out/press   # Lange's position-based force control
    basesense press --ratio 3 --elastic --limit 2 120 --out out/press_arm  # + the linearized Ĉ/C limit
    basesense press --arm-limits --out out/arm_limits  # every variant of the arm, both compliances
    basesense identify-compliance --out out/ident         # eqs. 18/22 from the elastic arm's pressing
    basesense identify-compliance --from-log out/ident/pressing_log.csv --out out/ident_log  # from a recorded log
    basesense icub --out out/icub [--attribute]           # the iCub arm paper's Figs. 7c-10 on the iCub arm
    basesense scenarios                                   # every registered scenario, one line each
    basesense run insertion --config my.yaml --set dx=5e-4 --out out/run   # any scenario, metrics + plots

The named subcommands are presets of the registered scenarios and studies, and every one builds
its config the same way: the preset (the scenario's defaults, or the arm's profile), then
``--config FILE`` (a YAML file of the config's dataclass, unknown keys refused, or a shipped
preset's name), then the few options given (``FIELD_OPTIONS``: one table, each row an option and
the field it sets), then ``--set key=value`` (a field by its dotted path, the value read as YAML).
Options several commands share are declared once (``COMMON_OPTIONS``). ``run`` drives any
registered scenario or study from its config. Bad arguments exit with code 2 and one line saying
what is wrong, naming the option or the field; a diverged simulation exits with code 1.

Examples:
    >>> from basesense.diagrams.cli import main
    >>> main(["static", "--arm", "nope"])  # doctest: +SKIP
    basesense: error: argument --arm: 'nope' is neither a built-in arm (puma560, ...) nor a profile's path
"""

import argparse
import os
import re
import sys
import tempfile
from pathlib import Path

import matplotlib
import numpy as np

from basesense.diagrams.analysis.configs import ApplyOverrides, DumpConfig, LoadConfig
from basesense.diagrams.analysis.divergence import DivergenceError
from basesense.diagrams.analysis.json_output import StrictJson
from basesense.diagrams.analysis.linearize import LinearizationError, LinearizeContinuous, LinearizeSampled
from basesense.diagrams.analysis.plots import PlotBode, PlotEigenvalues, PlotSweep1D, PlotSweep2D
from basesense.diagrams.analysis.recording import CheckRecordPath, MeshcatRecording, WaitForEnter
from basesense.diagrams.analysis.registry import GetScenario, ScenarioNames
from basesense.diagrams.analysis.sweep import (
    EXECUTORS,
    CheckScheduler,
    ClaimStudyFolder,
    ParseGridArgument,
    ParseRangeArgument,
    RunSweep,
    SweepSpec,
)
from basesense.diagrams.field_options import AddFieldOptions, ApplyFieldOptions, FieldOption, OptionError
from basesense.diagrams.report import PlotBaseWrench, WriteDemoReport
from basesense.diagrams.scenarios.calibration_pose import SENSORS as CALIBRATION_SENSORS
from basesense.diagrams.scenarios.estimation import EstimationScenario, RunEstimation
from basesense.diagrams.scenarios.insertion import (
    SENSORS,
    InsertionScenario,
    MountForSensor,
    PlotInsertion,
    RunInsertion,
)
from basesense.diagrams.scenarios.press_loop import (
    AnalyticLimit,
    PlotPressLoop,
    PressLoopPoles,
    PressLoopScenario,
    SimulatePressLoop,
)
from basesense.diagrams.scenarios.static import RunStatic, StaticScenario
from basesense.diagrams.scenarios.stiff_contact import (
    PlotStiffContact,
    RunStiffContact,
    StiffContactScenario,
    WithElasticJoints,
)
from basesense.diagrams.scenarios.tool_change import RunToolChange, ToolChangeScenario
from basesense.diagrams.scenarios.tracking_scenario import FAMILIES, TrackingScenario
from basesense.diagrams.studies.calibration_run import CalibrateFromLog, CalibrationRunConfig, RunCalibration
from basesense.diagrams.studies.design_study import DESIGN_FIELDS, DesignReport, DesignStudyConfig, RunDesignStudy
from basesense.diagrams.studies.icub_arm import SOURCES, ICubStudyConfig, WriteICubStudy
from basesense.diagrams.studies.insertion_envelope import AXES as ENVELOPE_AXES
from basesense.diagrams.studies.insertion_envelope import CYCLES as ENVELOPE_CYCLES
from basesense.diagrams.studies.insertion_envelope import EnvelopeMarkdown, EnvelopeStudyConfig, RunEnvelopeStudy
from basesense.diagrams.studies.insertion_sensitivity import (
    PARAMETERS,
    InsertionSensitivity,
    SensitivityMarkdown,
    SensitivityStudyConfig,
)
from basesense.diagrams.studies.pressing_identification import (
    PRESSED_JOINTS,
    IdentifyArmCompliance,
    IdentifyComplianceFromLog,
    PressingIdentificationScenario,
)
from basesense.diagrams.studies.stiff_contact_stability import (
    ArmLimits,
    ArmLimitsMarkdown,
    CompareWithSimulation,
    PressingOperatingPoint,
    PressingStabilityLimit,
)
from basesense.plants.arm_profile import LoadArm
from basesense.plants.mounts import MOUNTS, ResolveMount
from basesense.plants.station import ARMS
from basesense.plants.validation import ConfigError
from basesense.systems.base_sensors import BASE_SENSORS, SensorFor
from basesense.systems.calibration import CalibrationError


class UsageError(Exception):
    """A bad command-line argument; printed as one line, exit code 2."""


def _configure(scenario, args, validate=None, *, options: tuple = (), apply=None, set_row=None):
    """The config a command runs, the same way for every command: its preset ``scenario``, then ``--config FILE``
    (a path or a shipped preset) loaded over it, then the command's options that were given (``options``, rows of
    ``FieldOption``, and ``apply(config)`` for those that are more than one field), then ``--set key=value``
    (with ``set_row``: appended to that list field instead), validated (``validate(config)`` or
    ``config.validate()``). A ConfigError becomes a UsageError naming the option that set the field (or the
    field). Returns the (new) config."""
    given = tuple(o for o in options if getattr(args, o.dest, None) is not None)
    if set_row is not None and getattr(args, "set", None):
        given += (set_row,)
    try:
        if getattr(args, "config", None):
            scenario = LoadConfig(type(scenario), filename=ConfigFile(args.config), defaults=scenario)
        ApplyFieldOptions(scenario, args, options)
        if apply is not None:
            apply(scenario)
        if set_row is None:
            ApplyOverrides(scenario, getattr(args, "set", None))
        elif getattr(args, "set", None):
            setattr(scenario, set_row.field, [*getattr(scenario, set_row.field), *args.set])
        if validate is None:
            scenario.validate()
        else:
            validate(scenario)
    except ConfigError as e:
        raise UsageError(OptionError(e, given)) from None
    return scenario


#: The presets shipped in the package: YAML configs of registered scenarios and studies, named by their stem.
PRESETS = Path(__file__).parent / "presets"


def PresetNames() -> list[str]:
    """The shipped presets' names (``--config NAME``), sorted."""
    return sorted(p.stem for p in PRESETS.glob("*.yaml"))


def ConfigFile(value: str) -> Path:
    """The YAML file ``--config`` names: a path, or a shipped preset's name (``PresetNames``).

    Raises:
        ConfigError: neither exists (the presets listed).
    """
    path = Path(value).expanduser()
    if path.is_file():
        return path
    if (PRESETS / f"{value}.yaml").is_file():
        return PRESETS / f"{value}.yaml"
    raise ConfigError(f"--config {value}: no such file, nor a preset ({', '.join(PresetNames())})")


def _out_dir(args) -> Path:
    """``--out``, created (``main`` checked it could be)."""
    out = Path(args.out).expanduser()
    out.mkdir(parents=True, exist_ok=True)
    return out


def CheckOutFolder(path: str) -> None:
    """Raises UsageError unless ``--out`` names a folder that exists or can be created and written, without
    creating it: not empty, not an existing file, not under a file, not in a read-only place."""
    if not str(path).strip():
        raise UsageError("--out: an empty path; name a folder")
    p = Path(path).expanduser().absolute()
    if p.exists() and not p.is_dir():
        raise UsageError(f"--out: {path} is an existing file, not a folder")
    parent = p
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise UsageError(f"--out: {path} lies under the file {parent}")
    try:  # a folder made and removed at once: the only sure test (root passes os.access in /sys, say)
        os.rmdir(tempfile.mkdtemp(prefix=".basesense-probe-", dir=parent))
    except OSError as e:
        raise UsageError(f"--out: {path} cannot be written ({parent}: {e.strerror})") from None


def _arm_option(value: str) -> str:
    """``--arm``: a built-in arm or a profile's path, its profile loaded and checked before anything runs."""
    try:
        LoadArm(value)
    except ConfigError as e:
        raise argparse.ArgumentTypeError(str(e).removeprefix("arm: ")) from None
    return value


#: Every preset command's convenience options in one table, a row each: the commands it serves and the option,
#: which sets one field of the command's config (``diagrams/field_options.py``: its type and default come from the
#: field, and a ConfigError naming the field is reported under the option). Any other field is reached with
#: ``--set FIELD=VALUE`` or ``--config FILE``.
FIELD_OPTIONS = (
    (
        ("static", "estimate"),
        FieldOption(
            "--mount",
            "station.mount",
            "the base, at its defaults (--set station.mount.FIELD=VALUE changes one)",
            choices=tuple(MOUNTS),
        ),
    ),
    (("static",), FieldOption("--q", "station.q0", "joint angles [rad]", metavar=("RAD",) * 6)),
    (("estimate",), FieldOption("--motion", "motion", "the arm's motion", choices=("static", "slow", "fast"))),
    (("estimate",), FieldOption("--duration", "duration", "simulated time [s]")),
    (
        ("identify-compliance",),
        FieldOption("--joints", "joints", "the joints (1-based) whose compliance eq. 22 identifies; the others rigid"),
    ),
    (
        ("track",),
        FieldOption(
            "--duration",
            "family.duration",
            "simulated time [s] (default: PUMA 20 s, its torque task 2 periods; Titan II two periods, its circle "
            "one turn, 361 s)",
        ),
    ),
    (
        ("insert",),
        FieldOption(
            "--sensor",
            "sensor",
            "the wrench source: the EE sensor, none (position only) or a base sensor (its mount under the arm)",
            choices=tuple(SENSORS),
        ),
    ),
    (
        ("tool-change",),
        FieldOption(
            "--sensor", "insertion.sensor", "the wrench source (its mount under the arm)", choices=tuple(SENSORS)
        ),
    ),
    (
        ("insert-envelope", "insert-sensitivity"),
        FieldOption("--sensor", "sensors", "wrench sources", choices=tuple(SENSORS)),
    ),
    (
        ("insert", "tool-change"),
        FieldOption("--dx", "dx", "tool displacement in the gripper, TCP x [m] (tool-change: subtask 5's)"),
    ),
    (("insert", "tool-change"), FieldOption("--dtheta", "dtheta", "tool tilt in the gripper about TCP x [rad]")),
    (("insert-envelope",), FieldOption("--axis", "axes", "axes", choices=ENVELOPE_AXES)),
    (("insert-sensitivity",), FieldOption("--axis", "axis", "the axis", choices=ENVELOPE_AXES)),
    (
        ("insert-envelope", "insert-sensitivity"),
        FieldOption("--samples", "samples", "cycles per magnitude tried by the bisection"),
    ),
    (
        ("insert-envelope",),
        FieldOption(
            "--cycles", "cycles", "Monte Carlo cycles at random magnitudes before the bisection (the paper: 287)"
        ),
    ),
    (
        ("insert-envelope",),
        FieldOption(
            "--cycle",
            "cycle",
            "insertion: subtask 6 alone, the tool misplaced in the gripper; tool_change: subtasks 5-6 from the "
            "cached state after the lift (its payload switch needs the ideal chain)",
            choices=ENVELOPE_CYCLES,
        ),
    ),
    (
        ("insert-envelope",),
        FieldOption(
            "--chain",
            "chain",
            "the base sensor's chain (load cells, spoke plate): paper (the default with --cycle insertion: "
            "identified calibration, run once per sensor and cached, ~5 min; eq. 20; minimum norm) or ideal (the "
            "default with --cycle tool_change: true calibration, quasi-static + tare, tip force)",
            choices=("ideal", "paper"),
        ),
    ),
    (
        ("insert-envelope",),
        FieldOption("--lateral", "lateral", "bracket of the lateral search [m]", metavar=("IN", "OUT")),
    ),
    (("insert-envelope",), FieldOption("--tilt", "tilt", "bracket of the tilt search [rad]", metavar=("IN", "OUT"))),
    (
        ("insert-envelope", "insert-sensitivity"),
        FieldOption("--rel-tol", "rel_tol", "bisection stops at this bracket width / outer end"),
    ),
    (
        ("insert-sensitivity",),
        FieldOption("--parameter", "parameters", "the parameters scaled", choices=tuple(PARAMETERS)),
    ),
    (
        ("calibrate", "insert-envelope", "insert-sensitivity", "icub", "design"),
        FieldOption(
            "--seed",
            "seed",
            "the run's seed (calibrate: the physical sensor and the held-out poses; envelope and sensitivity: the "
            "directions; icub: noise, raw sensor gains, model errors, the push; design: the random draw, the noise)",
        ),
    ),
    (
        ("calibrate", "insert-envelope", "insert-sensitivity", "icub", "design"),
        FieldOption(
            "--workers", "execution.workers", "worker processes of the local pool or a LocalCluster (one per core)"
        ),
    ),
    (
        ("calibrate", "insert-envelope", "insert-sensitivity", "icub", "design"),
        FieldOption(
            "--executor",
            "execution.executor",
            "where the runs go: local (a process pool), dask (a cluster: --scheduler, or a LocalCluster) or serial "
            "(this process, one run after another)",
            choices=EXECUTORS,
        ),
    ),
    (
        ("calibrate", "insert-envelope", "insert-sensitivity", "icub", "design"),
        FieldOption("--scheduler", "execution.scheduler", "the Dask scheduler's address, tcp://HOST:PORT"),
    ),
)


def FieldOptions(command: str) -> tuple:
    """The FieldOption rows of ``command`` (its name on the command line) in ``FIELD_OPTIONS``."""
    return tuple(option for commands, option in FIELD_OPTIONS if command in commands)


def _load_scenario(args) -> StaticScenario:
    """The static scenario (``_configure``): the arm's profile as the preset, then --config, the options, --set."""
    scenario = StaticScenario()
    if args.arm:
        scenario.station.use_arm(args.arm)
    return _configure(scenario, args, options=FieldOptions("static"))


def _run_static(args) -> int:
    scenario = _load_scenario(args)
    out = _out_dir(args)
    run = RunStatic(scenario)
    metrics = run.metrics
    (out / "metrics.json").write_text(StrictJson(metrics, indent=2))
    PlotBaseWrench(run, out / "base_wrench.png")
    print(
        f"static {metrics['arm']} on {metrics['mount']}: base wrench relative error "
        f"{metrics['base_wrench_relative_error']:.2e}, lowest mount mode "
        f"{metrics.get('mount_lowest_natural_frequency_hz', float('nan')):.1f} Hz -> {out}"
    )
    return 0


def _scenario_config(args, assignments):
    """(spec, config) of ``args.scenario``: its defaults, ``--config FILE``, then the ``key=value``
    assignments, validated."""
    try:
        spec = GetScenario(args.scenario)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    config = _configure(spec.config_type(), argparse.Namespace(config=args.config, set=assignments))
    return spec, config


def _run_linearize(args) -> int:
    spec, config = _scenario_config(args, (args.at or []) + (args.set or []))
    if spec.operating_point is None:
        raise UsageError(f"linearize: scenario '{spec.name}' has no operating point to linearize about")
    inputs = args.inputs if args.inputs is not None else list(spec.default_inputs)
    outputs = args.outputs if args.outputs is not None else list(spec.default_outputs)
    diagram, context = spec.operating_point(config, args.continuous)
    op = {"scenario": spec.name, "at": list(args.at or []) + list(args.set or []), "config": DumpConfig(config)}
    try:
        if args.continuous:
            lin = LinearizeContinuous(diagram, context, inputs, outputs, units=spec.units, operating_point=op)
        else:
            lin = LinearizeSampled(
                diagram, context, inputs, outputs, units=spec.units, operating_point=op, jacobian=args.jacobian
            )
    except LinearizationError as e:
        raise UsageError(str(e)) from None
    out = _out_dir(args)  # made once the ports and the model are known to be good
    lin.to_npz(out / "linearization.npz")
    lin.to_mat(out / "linearization.mat")
    PlotEigenvalues(lin, out / "eigenvalues.png")
    PlotBode(lin, out / "bode.png")
    summary = {
        "description": lin.description(),
        "stability": lin.stability(),
        "equilibrium_residual": lin.equilibrium_residual,
        "operating_point": lin.operating_point,
        "inputs": [[c.name, c.units] for c in lin.inputs],
        "outputs": [[c.name, c.units] for c in lin.outputs],
        "modes": lin.modes_table(),
    }
    (out / "linearization.json").write_text(StrictJson(summary, indent=1))
    st = lin.stability()
    print(
        f"linearize {spec.name}: {lin.method}, {lin.A.shape[0]} states, {st['verdict']} "
        f"(margin {st['margin']:.3g}) -> {out}"
    )
    return 0


def _run_sweep(args) -> int:
    spec_s, base = _scenario_config(args, args.set)
    try:
        grid = _unique("--grid", [ParseGridArgument(g) for g in args.grid or []])
        ranges = _unique("--range", [ParseRangeArgument(r) for r in args.range or []])
        if args.random is not None and args.random < 1:
            raise ConfigError(f"--random: {args.random} must be at least 1 (random points)")
        if args.random and not ranges:
            raise ConfigError("--random needs at least one --range key=low:high")
        if ranges and not args.random:
            raise ConfigError("--range needs --random N")
        spec = SweepSpec(
            scenario=args.scenario,
            grid=grid,
            random=ranges,
            samples=args.random or 0,
            seed=args.seed,
            base=DumpConfig(base),
            linearize=args.linearize,
            common_seed=args.common_seed,
        )
        result = RunSweep(
            spec,
            args.out,
            executor=args.executor,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            progress=not args.no_progress,
        )
    except ConfigError as e:
        if e.field in ("executor", "scheduler", "workers"):  # RunSweep's own arguments: their options here
            raise UsageError(f"--{e.field}: {e.reason}") from None
        raise UsageError(str(e)) from None
    except KeyboardInterrupt:
        print(
            f"basesense: interrupted; finished points are in {args.out}/results.csv (--resume continues)",
            file=sys.stderr,
        )
        return 130
    out = _out_dir(args)
    keys = spec.keys()
    for metric in spec_s.metrics:
        if len(keys) == 1:
            PlotSweep1D(result, keys[0], metric, path=out / f"sweep_{metric}.png")
        elif len(keys) == 2 and grid:
            PlotSweep2D(result, keys[0], keys[1], metric, path=out / f"heatmap_{metric}.png")
    s = result.summary
    print(
        f"sweep {spec.scenario}: {s['recorded']}/{s['points']} points, ok {s['ok']}, unstable {s['unstable']}, "
        f"failed {s['failed']} -> {out}"
    )
    return 0


def _validate_study(config) -> None:
    """A study's ``validate()``, then its Dask scheduler reached (within seconds, before ``--out`` is made)."""
    config.validate()
    if config.execution.scheduler is not None:
        CheckScheduler(config.execution.scheduler, field="execution.scheduler")


def _RefuseSimulationOptions(args, options: list[str], what: str) -> None:
    """With ``--from-log``, refuses the given ``options`` that set the simulated ``what``, which the log replaces
    (they would be silently ignored)."""
    given = [o for o in options if getattr(args, o.lstrip("-").replace("-", "_"), None) not in (None, False, [])]
    if given:
        raise UsageError(f"--from-log: {', '.join(given)} set the simulated {what}, which the log replaces")


def _calibrate_from_log(args) -> int:
    if args.sensor == "both":
        raise UsageError("--from-log: a log is one sensor's; give --sensor load_cells or spoke_plate")
    options = ["--short", "--config", "--set", *(row.option for row in FieldOptions("calibrate"))]
    _RefuseSimulationOptions(args, options, "calibration")
    try:
        report = CalibrateFromLog(args.sensor, args.from_log, args.out)
    except (ConfigError, CalibrationError) as e:
        raise UsageError(str(e)) from None
    parts = [("calibration poses, residual", report["calibration_residual"]), ("held-out", report["validation"])]
    for what, errors in parts:
        if errors is not None:
            rms = errors["rms_error"]
            print(
                f"calibrate {args.sensor} from {args.from_log}: {what} RMS against the model f_Bz {rms['f_Bz']:.3f} N, "
                f"M_Bx {rms['M_Bx']:.3f} N·m, M_By {rms['M_By']:.3f} N·m"
            )
    print(f"  M_x,off {report['M_x_off_Nm']:.2f} N·m, M_y,off {report['M_y_off_Nm']:.2f} N·m -> {args.out}")
    return 0


def _run_calibrate(args) -> int:
    if args.from_log is not None:
        return _calibrate_from_log(args)
    sensors = list(CALIBRATION_SENSORS) if args.sensor == "both" else [args.sensor]
    out = Path(args.out)

    def short(config):
        if args.short:
            config.short = True

    configs = {
        sensor: _configure(
            CalibrationRunConfig(sensor=sensor), args, _validate_study, options=FieldOptions("calibrate"), apply=short
        )
        for sensor in sensors
    }
    reports = {}
    for sensor, cfg in configs.items():
        try:
            reports[sensor] = RunCalibration(
                cfg, out / sensor if len(sensors) > 1 else out, progress=not args.no_progress
            )
        except (ConfigError, CalibrationError) as e:
            raise UsageError(str(e)) from None
        v = reports[sensor]["validation"]
        rms, pred = v["rms_error"], v["predicted_rms_from_noise"]
        print(
            f"calibrate {sensor}: held-out RMS f_Bz {rms['f_Bz']:.3f} N, M_Bx {rms['M_Bx']:.3f} N·m, "
            f"M_By {rms['M_By']:.3f} N·m (noise alone predicts {pred['f_Bz']:.3f}, {pred['M_Bx']:.3f}, "
            f"{pred['M_By']:.3f}); M_x,off {reports[sensor]['M_x_off_Nm']:.2f} N·m"
        )
    if len(sensors) > 1:
        comparison = {s: reports[s]["validation"] for s in sensors}
        (out / "comparison.json").write_text(StrictJson(comparison, indent=1))
    return 0


def _run_estimate(args) -> int:
    first = "dynamic" if args.compensation == "all" else args.compensation
    scenario = EstimationScenario(compensation=first)
    scenario.station.use_arm(args.arm)
    scenario = _configure(scenario, args, options=FieldOptions("estimate"))
    out = _out_dir(args)
    metrics = RunEstimation(scenario).metrics
    if args.compensation != "all":
        metrics["models"] = {first: metrics["models"][first]}
    (out / "metrics.json").write_text(StrictJson(metrics, indent=2))
    print(
        f"estimate {scenario.station.arm} on {scenario.station.mount_name()}, {scenario.motion} motion "
        f"({metrics['max_joint_speed_deg_s']:.1f} deg/s "
        f"peak), estimate at {scenario.bandwidth_hz:g} Hz; error mean ± std:"
    )
    for name, m in metrics["models"].items():
        pairs = zip(m["ee_force_error_mean_N"], m["ee_force_error_std_N"], strict=True)
        f = " ".join(f"{a:+7.2f}±{b:5.2f}" for a, b in pairs)
        line = f"  {name:13s} EE force [N] {f}"
        if "joint_torque_error_std_Nm" in m:
            line += f"   joint torque std max {max(m['joint_torque_error_std_Nm']):.2f} N·m"
        print(line)
    print(f"-> {out / 'metrics.json'}")
    return 0


def _run_track(args) -> int:
    def options(s):  # after --config, as every option is
        if s.family is None:  # the arm's family at its defaults, held so that the options below can set it
            s.family = s.Family().settings()
        if args.task is not None:
            s.task = args.task
        if args.task == "torque" and args.duration is None and hasattr(s.family, "torque_period"):
            s.family.duration = 2 * s.family.torque_period  # the free link runs off otherwise (the electric task)
        if args.pose_correction and hasattr(s.family, "bsc_pose_correction"):
            s.family.bsc_pose_correction = True

    def controllers_of(s) -> tuple:  # the family of the arm the config ends with (--config may name another)
        return s.Family().each(s.task) if args.controller == "all" else (args.controller,)

    def validate_each(s):  # the options against the configured arm's family, then every controller's run
        family = s.Family()
        other = next(f for f in FAMILIES.values() if f is not family)
        for option, value, known in (
            ("--task", args.task, family.tasks),
            ("--controller", args.controller, family.controllers),
        ):
            if value not in (None, "all") and value not in known:
                takes = value in other.tasks + other.controllers
                where = f"; {other.name} takes it (--arm {other.paper_arm})" if takes else ""
                raise UsageError(f"{option}: '{value}' is not one for {family.name} ({', '.join(known)}){where}")
        if args.pose_correction and family is not FAMILIES["electric"]:
            raise UsageError(
                "--pose-correction: the electric arms' BSC option (eq. 23 with the proximal links' gravity change); "
                "the Titan II's BSC-based P reads the published eq. 23"
            )
        for c in controllers_of(s):
            s.controller = c
            s.validate()

    scenario = _configure(
        TrackingScenario.ForArm(args.arm), args, validate_each, options=FieldOptions("track"), apply=options
    )
    family, controllers = scenario.Family(), controllers_of(scenario)
    config = scenario.resolved()
    out = _out_dir(args)
    runs = family.run_each(config, controllers)
    summary = family.summary(config, runs)
    (out / "metrics.json").write_text(StrictJson(summary, indent=2))
    print("\n".join(family.write(config, runs, summary, out)))
    return 0


def _run_insert(args) -> int:
    scenario = InsertionScenario()
    scenario.station.use_arm(args.arm)

    def mount_of_sensor(s):
        if args.sensor is not None:
            s.station.mount = MountForSensor(s.sensor)

    scenario = _configure(scenario, args, options=FieldOptions("insert"), apply=mount_of_sensor)
    out = _out_dir(args)
    run = RunInsertion(scenario)  # drawn by --meshcat / --meshcat-record (main: MeshcatRecording)
    PlotInsertion(run, out / "insertion_wrench.png")
    m = run.metrics
    (out / "metrics.json").write_text(StrictJson(m, indent=2))
    print(
        f"insert ({scenario.sensor.KIND}, dx {scenario.dx * 1e3:g} mm, dy {scenario.dy * 1e3:g} mm, "
        f"dθ {np.degrees(scenario.dtheta):g}°): "
        f"{'success' if m['success'] else 'failure'}; seated {m['seated']}, max |F| {m['max_force_N']:.1f} N, "
        f"max |M| {m['max_moment_Nm']:.2f} N·m, lateral peak {m['max_lateral_force_N']:.1f} N, "
        f"{m['time_lateral_above_25N_s']:.3f} s above 25 N -> {out}"
    )
    return _report_fault(m)


def _report_fault(m: dict) -> int:
    """Exit code of an insertion or tool change: 1 (with a line on stderr) if the loop stopped on a sensor or an
    encoder fault."""
    if m.get("encoder_fault"):
        joints = ", ".join(str(j + 1) for j in m["encoder_fault_joints"])
        print(
            f"basesense: encoder fault at t = {m['encoder_fault_time_s']:.4f} s (joint {joints} stopped counting): "
            f"the drives stopped; peak |F| {m['max_force_N']:.1f} N",
            file=sys.stderr,
        )
        return 1
    if not m.get("sensor_fault"):
        return 0
    channels = ", ".join(str(c + 1) for c in m["sensor_fault_channels"]) or "the sensor"
    print(
        f"basesense: sensor fault at t = {m['sensor_fault_time_s']:.4f} s (channel {channels}): the robot stopped "
        f"where it was commanded; peak |F| {m['max_force_N']:.1f} N",
        file=sys.stderr,
    )
    return 1


def _run_tool_change(args) -> int:
    def mount_of_sensor(s):
        if args.sensor is not None:
            s.insertion.station.mount = MountForSensor(s.insertion.sensor)

    scenario = _configure(ToolChangeScenario(), args, options=FieldOptions("tool-change"), apply=mount_of_sensor)
    out = _out_dir(args)
    run = RunToolChange(scenario)  # drawn by --meshcat / --meshcat-record (main: MeshcatRecording)
    PlotInsertion(run, out / "tool_change_wrench.png", subtasks=run.metrics["subtasks"])
    m = run.metrics
    (out / "metrics.json").write_text(StrictJson(m, indent=2))
    print(
        f"tool change ({scenario.insertion.sensor.KIND}, dx {scenario.dx * 1e3:g} mm, dy {scenario.dy * 1e3:g} mm, "
        f"dθ {np.degrees(scenario.dtheta):g}°): {'success' if m['success'] else 'failure'}; seated {m['seated']}, "
        f"max |F| {m['max_force_N']:.1f} N, max |M| {m['max_moment_Nm']:.2f} N·m"
    )
    for name, v in m["subtasks"].items():
        print(
            f"  {name:11s} {v['t_end_s'] - v['t_start_s']:5.2f} s simulated, {v['wall_s']:6.1f} s wall, "
            f"peak |F| {v['max_force_N']:6.1f} N"
        )
    print(f"-> {out}")
    return _report_fault(m)


#: insert-envelope's ``--set`` (repeated): an override of every cycle's scenario, appended to ``overrides``.
ENVELOPE_SET = FieldOption("--set", "overrides", "override of every cycle's scenario")


def _claim(out: str, study: str, resume: bool) -> None:
    """``ClaimStudyFolder``'s check before ``--out`` is made (the study marks the folder when it starts)."""
    try:
        ClaimStudyFolder(Path(out).expanduser(), study, resume, write=False)
    except ConfigError as e:
        raise UsageError(str(e)) from None


def _run_insert_envelope(args) -> int:
    config = _configure(
        EnvelopeStudyConfig(), args, _validate_study, options=FieldOptions("insert-envelope"), set_row=ENVELOPE_SET
    )
    _claim(args.out, "insertion_envelope", args.resume)
    out = _out_dir(args)
    print(f"insert-envelope ({config.cycle} cycles, {config.resolved_chain()} chain):")
    try:
        results = RunEnvelopeStudy(config, out, progress=not args.no_progress, resume=args.resume, echo=print)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    print(EnvelopeMarkdown(results))
    print(f"-> {out / 'envelope.json'}")
    return 0


def _run_insert_sensitivity(args) -> int:
    config = _configure(SensitivityStudyConfig(), args, _validate_study, options=FieldOptions("insert-sensitivity"))
    _claim(args.out, "insertion_sensitivity", args.resume)
    out = _out_dir(args)
    try:
        result = InsertionSensitivity(config, out, progress=not args.no_progress, resume=args.resume)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    print(SensitivityMarkdown(result))
    print(f"-> {out / 'sensitivity.json'}")
    return 0


def _run_design(args) -> int:
    config = DesignStudyConfig()
    config.design.arm = args.arm

    def family_and_grid(c):
        if args.mount is not None:
            c.design.mount = ResolveMount(args.mount)
            c.design.sensor = SensorFor(c.design.mount).source_type()
        if args.grid and (args.range or args.random is not None):
            raise ConfigError("--random: give --grid or --random with --range, not both")
        if args.grid:
            c.grid = _unique("--grid", [ParseGridArgument(g) for g in args.grid])
        if args.range or args.random is not None:
            if not (args.range and args.random):
                raise ConfigError("--random: N random designs need --range KEY=LOW:HIGH (and --range needs --random)")
            c.random = _unique("--range", [ParseRangeArgument(r) for r in args.range])
            c.samples, c.grid = args.random, None  # a random sample instead of the (default) grid

    config = _configure(config, args, _validate_study, options=FieldOptions("design"), apply=family_and_grid)
    _claim(args.out, "base_sensor_design", args.resume)
    out = _out_dir(args)
    try:
        result = RunDesignStudy(config, out, progress=not args.no_progress, resume=args.resume)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    print(DesignReport(result))
    print(f"-> {out / 'report.md'}, {out / 'results.csv'}, {out / 'pareto.png'}")
    return 0


def _run_press(args) -> int:
    if args.ratio is None and not args.arm_limits:
        raise UsageError("--ratio: required (the assumed over the true compliance, Ĉ/C)")

    if args.model == "arm":
        return _run_press_arm(args)
    if args.elastic or args.limit or args.arm_limits:
        raise UsageError("--elastic, --limit, --arm-limits: only with --model arm")
    scenario = PressLoopScenario(ratio=[args.ratio], lag=args.lag)
    scenario = _configure(scenario, args)
    out = _out_dir(args)
    poles = PressLoopPoles(scenario)
    run = SimulatePressLoop(scenario)
    m = run.metrics
    m["spectral_radius"] = float(np.max(np.abs(poles)))
    m["poles"] = [[float(p.real), float(p.imag)] for p in poles]
    try:
        m["analytic_limit_ratio"] = AnalyticLimit(scenario.position_loop, scenario.pole, scenario.lag)
    except ConfigError:
        m["analytic_limit_ratio"] = None
    PlotPressLoop(run, scenario, out / "press_force.png")
    (out / "metrics.json").write_text(StrictJson(m, indent=2))
    verdict = "diverged" if m["diverged"] else ("converged" if m["converged"] else "not settled")
    print(
        f"press (Ĉ/C {args.ratio:g}, {scenario.position_loop} loop, lag {scenario.lag}): "
        f"max|z| {m['spectral_radius']:.6f}, {verdict}; final force {np.round(m['final_force_N'], 3).tolist()} N (f_d "
        f"{m['force_desired_N']}) -> {out}"
    )
    if m["diverged"]:
        print(
            f"basesense: simulation diverged (press, Ĉ/C {args.ratio:g}; {out / 'metrics.json'} holds the run)",
            file=sys.stderr,
        )
        return 1
    return 0


def _run_arm_limits(args) -> int:

    out = _out_dir(args)
    rows = ArmLimits()
    (out / "arm_limits.json").write_text(StrictJson(rows, indent=2))
    table = ArmLimitsMarkdown(rows)
    (out / "arm_limits.md").write_text("\n".join(table) + "\n")
    print("\n".join(table))
    print(f"-> {out}")
    return 0


def _run_press_arm(args) -> int:

    if args.arm_limits:
        if args.limit or args.elastic or args.set or getattr(args, "config", None):
            raise UsageError(
                "--arm-limits: runs every variant from its defaults; drop --limit, --elastic, --set and --config"
            )
        return _run_arm_limits(args)
    scenario = StiffContactScenario(ratio=args.ratio, lag=args.lag)
    scenario = _configure(WithElasticJoints(scenario) if args.elastic else scenario, args)
    if args.limit and not (np.all(np.isfinite(args.limit)) and 0 < args.limit[0] < args.limit[1]):
        raise UsageError(
            f"--limit: STABLE {args.limit[0]:g} and UNSTABLE {args.limit[1]:g} need 0 < STABLE < UNSTABLE, both finite"
        )
    out = _out_dir(args)
    run = RunStiffContact(scenario)
    m = run.metrics
    if args.limit:
        op = PressingOperatingPoint(scenario)
        try:
            limit = PressingStabilityLimit(scenario, args.limit[0], args.limit[1], rel_tol=1e-3, op=op)
        except ConfigError as e:
            raise UsageError(f"--limit: {e}") from None
        check = CompareWithSimulation(scenario, limit.value, op)
        m["linearized_limit_ratio"] = limit.value
        m["limit_check"] = check.as_dict()
        print(
            f"press: linearized Ĉ/C limit {limit.value:.3f}; from the equilibrium, simulation at "
            f"{check.inside.value:.3f} {check.inside.detail['verdict']}, at {check.outside.value:.3f} "
            f"{check.outside.detail['verdict']} ({'agrees' if check.agree else 'DISAGREES'})"
        )
    if m.get("contact"):
        PlotStiffContact(run, out / "stiff_contact.png")
    (out / "metrics.json").write_text(StrictJson(m, indent=2))
    if not m.get("contact"):
        print(f"press (arm, Ĉ/C {args.ratio:g}): the TCP never touched the table -> {out}")
        return 0
    print(
        f"press (TX90L on the table, Ĉ/C {args.ratio:g}, lag {args.lag}): "
        f"{'diverged' if m['diverged'] else 'settled' if m['settled'] else 'not settled'}; overshoot "
        f"{100 * m['overshoot']:.0f} %, settling {m['settling_time_s']:.3f} s, steady-state error "
        f"{m['steady_state_error_N']:.3f} N, impact peak {m['impact_peak_N']:.1f} N -> {out}"
    )
    if m["diverged"]:
        print(
            f"basesense: simulation diverged (press, the arm at Ĉ/C {args.ratio:g}; {out / 'metrics.json'} holds "
            "the run)",
            file=sys.stderr,
        )
        return 1
    return 0


def _identify_compliance_from_log(args) -> int:
    _RefuseSimulationOptions(args, ["--config", "--set"], "pressing")
    joints = PRESSED_JOINTS if args.joints is None else args.joints
    try:
        r = IdentifyComplianceFromLog(args.from_log, args.out, arm=args.arm or "tx90l", joints=joints)
    except ConfigError as e:
        raise UsageError(OptionError(e, FieldOptions("identify-compliance"))) from None
    c_q = ", ".join(
        f"{1e6 * c:.4f} ± {1e6 * d:.4f}"
        for c, d in zip(r["c_q_identified_rad_per_Nm"], r["c_q_std_rad_per_Nm"], strict=True)
    )
    print(
        f"identify-compliance from {args.from_log}: joints {r['joints']} c_q {c_q} µrad/(N·m); the environment "
        f"{1e3 * r['c_e_identified_m_per_N']:.6f} ± {1e3 * r['c_e_std_m_per_N']:.6f} mm/N; eq. 22 residual "
        f"{1e9 * r['residual_rms_m']:.2f} nm RMS over {len(r['postures'])} postures -> {args.out}"
    )
    return 0


def _run_identify_compliance(args) -> int:
    if args.from_log is not None:
        return _identify_compliance_from_log(args)
    if args.arm is not None:
        raise UsageError(
            "--arm: reads a log's joint positions (with --from-log); the simulated pressing is the TX90L's "
            "(pressing.station.arm)"
        )
    scenario = _configure(PressingIdentificationScenario(), args, options=FieldOptions("identify-compliance"))
    out = _out_dir(args)
    r = IdentifyArmCompliance(scenario, out=out)
    (out / "metrics.json").write_text(StrictJson(r, indent=2))
    print(
        f"identify-compliance: joints {r['joints']} c_q {np.round(1e6 * np.array(r['c_q_identified_rad_per_Nm']), 4)}"
        f" µrad/(N·m) (true {np.round(1e6 * np.array(r['c_q_true_rad_per_Nm']), 4)}); table "
        f"{1e3 * r['c_e_identified_m_per_N']:.6f} mm/N (true {1e3 * r['c_e_true_m_per_N']:.6f})"
        f" -> {out} (its samples as a log: pressing_log.csv)"
    )
    return 0


def _run_icub(args) -> int:
    config = ICubStudyConfig()
    if args.short:
        config.push_duration, config.motion_duration, config.calibration_poses = 4.0, 3.0, 4
    for source in args.without or []:
        if source not in SOURCES:
            raise UsageError(f"--without: '{source}' is not one of {', '.join(SOURCES)}")
        config.sources = [s for s in config.sources if s != source]
    config = _configure(config, args, _validate_study, options=FieldOptions("icub"))
    out = _out_dir(args)
    _, text = WriteICubStudy(config, out, attribute=args.attribute)
    print(text)
    print(f"-> {out / 'report.md'}")
    return 0


def _run_scenarios(args) -> int:
    specs = [GetScenario(name) for name in ScenarioNames()]
    for title, study in (
        ("scenarios (one run: basesense run, sweep, linearize)", False),
        ("studies (many runs behind one config: basesense run, sweep)", True),
    ):
        print(title + ":")
        for spec in (s for s in specs if s.study == study):
            extras = [
                w
                for w, on in (
                    ("linearize", spec.operating_point is not None),
                    ("report", spec.report is not None and not study),
                )
                if on
            ]
            print(f"  {spec.name:24s} {spec.description}" + (f" [{', '.join(extras)}]" if extras else ""))
    print("presets (--config NAME): " + ", ".join(PresetNames()))
    return 0


def _run_scenario(args) -> int:
    spec, config = _scenario_config(args, args.set)
    out = _out_dir(args)
    (out / "config.yaml").write_text(DumpConfig(config))
    metrics = spec.report(config, out) if spec.report is not None else spec.run(config)
    (out / "metrics.json").write_text(StrictJson(metrics, indent=2))
    shown = ", ".join(f"{k} {metrics[k]:.4g}" for k in spec.metrics if isinstance(metrics.get(k), int | float))
    print(f"run {spec.name}: {shown or 'done'} -> {out}")
    if metrics.get("diverged") is True:  # a report that records divergence instead of raising it
        print(f"basesense: simulation diverged ({spec.name}; {out / 'metrics.json'} holds the run)", file=sys.stderr)
        return 1
    return 0


def _run_demo(args) -> int:
    WriteDemoReport(Path(args.out), short=args.short)
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse that reads ``-1e-3`` as a number (argparse's own pattern knows ``-1`` and ``-.5`` only), so
    ``--dx -1e-3`` works as ``--dx=-1e-3`` does."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def _unique(option: str, pairs: list) -> dict:
    """{key: value} of repeated ``option`` arguments; a key given twice is an error, not the last one winning."""
    seen = {}
    for key, value in pairs:
        if key in seen:
            raise ConfigError(f"{option}: {key} is given twice; give each key once")
        seen[key] = value
    return seen


#: The options several commands share, each declared once here: a command names the ones it takes (``_declare``).
COMMON_OPTIONS = {
    "--arm": {
        "type": _arm_option,
        "help": "a built-in arm (" + ", ".join(ARMS) + ") or a profile's path; another arm than the command's own "
        "stands at its profile's home pose (default %(default)s)",
    },
    "--meshcat": {
        "action": "store_true",
        "help": "watch the run in a browser (Meshcat: its URL is printed; in a terminal it stays up until Enter)",
    },
    "--meshcat-record": {
        "metavar": "FILE.html",
        "help": "write the run as a self-contained animation (Meshcat's static HTML, opens offline in any "
        "browser); a command that simulates several runs keeps the last",
    },
    "--short": {"action": "store_true", "help": "the command's short version (its description says what it cuts)"},
    "--resume": {"action": "store_true", "help": "reuse what an interrupted run recorded in --out"},
    "--no-progress": {"action": "store_true", "help": "no progress bar"},
    "--config": {
        "metavar": "FILE",
        "help": "YAML file (or a shipped preset's name) of the command's config; the options given override it",
    },
    "--set": {
        "action": "append",
        "metavar": "KEY=VALUE",
        "help": "override a config field (dotted path, value read as YAML), after --config and the options",
    },
    "--out": {"required": True, "help": "the folder the run writes into (made if missing)"},
}


def _declare(parser, *names: str, config=None, command: str | None = None, **defaults) -> None:
    """Declares the shared options ``names`` (``COMMON_OPTIONS``) on ``parser``, then, with ``config`` (an
    instance), the ``FIELD_OPTIONS`` rows of ``command``; ``defaults`` are the command's own defaults
    (``arm="tx90l"``)."""
    if config is not None:
        AddFieldOptions(parser, config, FieldOptions(command))
    for name in names:
        parser.add_argument(name, **COMMON_OPTIONS[name])
    if defaults:
        parser.set_defaults(**defaults)


#: Every command that runs something takes these, after its own.
RUN_OPTIONS = ("--config", "--set", "--out")
#: The commands that simulate one scenario in this process take these (drawn by ``MeshcatRecording``).
VIEW_OPTIONS = ("--meshcat", "--meshcat-record")


def _command(sub, name: str, help: str, func, description: str | None = None):
    parser = sub.add_parser(name, help=help, description=description or help)
    parser.set_defaults(func=func)
    return parser


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="basesense", description="Base-sensed force control in pydrake.")
    sub = parser.add_subparsers(dest="command", required=True)
    st = _command(
        sub, "static", "settle at a pose; compare the base wrench with an independent computation", _run_static
    )
    _declare(
        st,
        "--arm",
        *VIEW_OPTIONS,
        *RUN_OPTIONS,
        config=StaticScenario(),
        command="static",
        arm=StaticScenario().station.arm,
    )
    lin = _command(
        sub, "linearize", "linearize a scenario's loop at an operating point (.npz, .mat, plots)", _run_linearize
    )
    lin.add_argument("scenario", help="registered scenario (basesense scenarios lists them) or module:SPEC")
    lin.add_argument("--at", action="append", metavar="KEY=VALUE", help="config field defining the operating point")
    lin.add_argument("--inputs", nargs="*", help="input channels: port, port[i] or port[i:j]")
    lin.add_argument("--outputs", nargs="*", help="output channels: port, port[i] or port[i:j]")
    lin.add_argument("--continuous", action="store_true", help="time_step = 0 build through Drake's Linearize")
    lin.add_argument("--jacobian", default="auto", choices=["auto", "autodiff", "central_difference"])
    _declare(lin, *RUN_OPTIONS)
    sw = _command(sub, "sweep", "run a scenario over a grid or a random sample; results.csv streamed", _run_sweep)
    sw.add_argument("scenario", help="registered scenario or study (basesense scenarios lists them) or module:SPEC")
    sw.add_argument("--grid", action="append", metavar="KEY=START:STOP:N", help="or KEY=v1,v2,...")
    sw.add_argument("--random", type=int, metavar="N", help="N random points (with --range)")
    sw.add_argument("--range", action="append", metavar="KEY=LOW:HIGH", help="uniform range for --random")
    sw.add_argument("--seed", type=int, default=0)
    sw.add_argument(
        "--common-seed",
        action="store_true",
        help="every point runs with --seed itself (common random numbers, for comparing gains)",
    )
    sw.add_argument(
        "--workers", type=int, help="worker processes of the local pool or a LocalCluster (default: one per core)"
    )
    sw.add_argument("--executor", default="local", choices=EXECUTORS)
    sw.add_argument("--scheduler", help="Dask scheduler address (default: a LocalCluster)")
    sw.add_argument("--linearize", action="store_true", help="also record the linearized verdict per point")
    _declare(sw, "--resume", "--no-progress", *RUN_OPTIONS)
    cal = _command(
        sub,
        "calibrate",
        "calibrate a base sensor against the robot model (Gattringer §4)",
        _run_calibrate,
        "calibrate a base sensor against the robot model (Gattringer §4); --short: the reduced grid (q1 in "
        "{-90, 0, 90}, q2 every 15 deg); noise and friction off: --set noise=false, --set friction=false",
    )
    cal.add_argument(
        "--sensor",
        required=True,
        choices=[*(t.KIND for t in BASE_SENSORS), "both"],
        help="the base sensor to identify (both: " + ", ".join(CALIBRATION_SENSORS) + "; the others "
        "are refused with the reason)",
    )
    cal.add_argument(
        "--from-log",
        metavar="FILE",
        help="identify from a recorded log instead of simulating (CSV, a row a sample: the schema is in "
        "basesense.diagrams.studies.calibration_log; a simulated run leaves one in calibration_log.csv)",
    )
    _declare(cal, "--short", "--no-progress", *RUN_OPTIONS, config=CalibrationRunConfig(), command="calibrate")
    es = _command(sub, "estimate", "a known EE wrench during a motion, estimated from the base sensor", _run_estimate)
    es.add_argument(
        "--compensation",
        default="all",
        choices=["all", "dynamic", "quasi_static", "static_offset", "linear"],
        help="the compensation model scored (all: every one applicable to the mount)",
    )
    _declare(es, "--arm", *VIEW_OPTIONS, *RUN_OPTIONS, config=EstimationScenario(), command="estimate", arm="tx90l")
    tr = _command(
        sub,
        "track",
        "friction-dominated tracking: the PUMA under PD, PID and BSC, the Titan II under PI, BSC-based P and "
        "plain P (BSC papers)",
        _run_track,
        "friction-dominated tracking on any arm; its drive kind picks the controller family: the electric arms "
        "(the PUMA: the paper's) under PD, PID and BSC, the hydraulic Titan II under PI, BSC-based P and plain P "
        "(Tables 2-4)",
    )
    electric, hydraulic = FAMILIES["electric"], FAMILIES["hydraulic"]
    tasks = dict.fromkeys((*electric.tasks, *hydraulic.tasks))
    tr.add_argument(
        "--task",
        choices=list(tasks),
        help=f"electric arms: {', '.join(electric.tasks)}; Titan II: {', '.join(hydraulic.tasks)} (default triangle; "
        "torque without --duration runs two periods)",
    )
    tr.add_argument(
        "--controller",
        default="all",
        choices=list(dict.fromkeys(("all", *electric.controllers, *hydraulic.controllers))),
        help=f"electric arms: {', '.join(electric.controllers)}; Titan II: {', '.join(hydraulic.controllers)}",
    )
    tr.add_argument(
        "--pose-correction",
        action="store_true",
        help="electric arms: BSC torque by eq. 23 with the model's proximal-gravity correction",
    )
    _declare(
        tr,
        "--arm",
        *VIEW_OPTIONS,
        *RUN_OPTIONS,
        config=TrackingScenario.ForArm("puma560"),
        command="track",
        arm="puma560",
    )
    ins = _command(sub, "insert", "one tool insertion (subtask 6) with admittance or position control", _run_insert)
    _declare(ins, "--arm", *VIEW_OPTIONS, *RUN_OPTIONS, config=InsertionScenario(), command="insert", arm="tx90l")
    tc = _command(sub, "tool-change", "the nine tool-change subtasks, one cycle", _run_tool_change)
    _declare(tc, *VIEW_OPTIONS, *RUN_OPTIONS, config=ToolChangeScenario(), command="tool-change")
    env = _command(
        sub, "insert-envelope", "misalignment envelope per wrench source, sampling + bisection", _run_insert_envelope
    )
    _declare(env, "--resume", "--no-progress", config=EnvelopeStudyConfig(), command="insert-envelope")
    env.add_argument("--set", action="append", metavar="KEY=VALUE", help=ENVELOPE_SET.help)
    _declare(env, "--config", "--out")
    sen = _command(
        sub,
        "insert-sensitivity",
        "one-at-a-time sensitivity of the lateral insertion envelope to the estimated figures that set it",
        _run_insert_sensitivity,
    )
    _declare(
        sen, "--resume", "--no-progress", *RUN_OPTIONS, config=SensitivityStudyConfig(), command="insert-sensitivity"
    )
    pr = _command(
        sub,
        "press",
        "position-based force control (Lange eq. 23) pressing on a contact: poles and simulation",
        _run_press,
        "position-based force control (Lange eq. 23) pressing on a contact: poles and simulation; the analytic "
        "model's first-order position loop (the paper's footnote 6): --set position_loop=first_order",
    )
    pr.add_argument("--ratio", type=float, help="assumed over true compliance, Ĉ/C (required but with --arm-limits)")
    pr.add_argument("--lag", type=int, default=0, choices=[0, 1], help="1: the force one sample late")
    pr.add_argument(
        "--model",
        default="arm",
        choices=["arm", "analytic"],
        help="arm: the TX90L pressing on a table (diagrams/scenarios/stiff_contact.py); analytic: the loop of §III-B",
    )
    pr.add_argument("--elastic", action="store_true", help="arm model: elastic joints (motor-side encoders)")
    pr.add_argument(
        "--limit",
        type=float,
        nargs=2,
        metavar=("STABLE", "UNSTABLE"),
        help="arm model: bisect the linearized Ĉ/C limit between these ratios, check it by simulation",
    )
    pr.add_argument(
        "--arm-limits",
        action="store_true",
        help="arm model: the limit of every variant (rigid/elastic joints, law held/fed through, "
        "friction locked/off) against the table's and the total compliance (~8 min)",
    )
    _declare(pr, *VIEW_OPTIONS, *RUN_OPTIONS)
    ic = _command(
        sub,
        "identify-compliance",
        "joint and table compliance from the elastic arm's pressing data (Lange eqs. 18, 22)",
        _run_identify_compliance,
    )
    ic.add_argument(
        "--from-log",
        metavar="FILE",
        help="identify from a recorded pressing log instead of simulating (CSV, a row a sample: the schema is in "
        "basesense.diagrams.studies.pressing_log; a simulated run leaves one in pressing_log.csv)",
    )
    ic.add_argument(
        "--arm",
        type=_arm_option,
        help="with --from-log: the arm whose model reads the log's joint positions (a built-in arm, "
        + ", ".join(ARMS)
        + ", or a profile's path; default tx90l)",
    )
    _declare(ic, *RUN_OPTIONS, config=PressingIdentificationScenario(), command="identify-compliance")
    icub = _command(
        sub,
        "icub",
        "the iCub arm paper's experiments on the iCub arm: joint torques and the EE wrench from its proximal F/T "
        "sensor (Figs. 7c-10)",
        _run_icub,
        "the iCub arm paper's experiments on the iCub arm: joint torques and the EE wrench from its proximal F/T "
        "sensor (Figs. 7c-10); --short: a 4 s push, 3 s swings, 4 calibration poses",
    )
    icub.add_argument("--without", nargs="+", metavar="SOURCE", help=f"switch error sources off: {', '.join(SOURCES)}")
    icub.add_argument("--attribute", action="store_true", help="also run each error source alone (7 more runs)")
    _declare(icub, "--short", *RUN_OPTIONS, config=ICubStudyConfig(), command="icub")
    de = _command(
        sub,
        "design",
        "a base sensor's layout over a grid of its family's geometry: strength, modes, sag, noise floor, the "
        "estimate's errors; Pareto fronts against the paper's designs",
        _run_design,
    )
    de.add_argument("--mount", choices=[t.KIND for t in DESIGN_FIELDS], help="the mount family (default spoke_plate)")
    de.add_argument(
        "--grid",
        action="append",
        metavar="FIELD=START:STOP:N",
        help="a design field's values (or FIELD=v1,v2,...): "
        + "; ".join(f"{t.KIND}: {', '.join(f)}" for t, f in DESIGN_FIELDS.items()),
    )
    de.add_argument("--random", type=int, metavar="N", help="N random designs (with --range) instead of a grid")
    de.add_argument("--range", action="append", metavar="FIELD=LOW:HIGH", help="a design field's range for --random")
    _declare(
        de,
        "--arm",
        "--resume",
        "--no-progress",
        *RUN_OPTIONS,
        config=DesignStudyConfig(),
        command="design",
        arm="tx90l",
    )
    _command(sub, "scenarios", "list every registered scenario and study with a one-line description", _run_scenarios)
    run = _command(
        sub, "run", "run any registered scenario or study from its config: metrics.json and its plots", _run_scenario
    )
    run.add_argument("scenario", help="registered scenario or study (basesense scenarios) or module:SPEC")
    _declare(run, *VIEW_OPTIONS, *RUN_OPTIONS)
    demo = _command(
        sub,
        "demo",
        "the main job (make demo): the papers' figures in seven sections; out/report.md with plots",
        _run_demo,
        "the main job (make demo), into out/report.md with plots, in seven sections: the PUMA and the TX90L at rest "
        "on every mount (base wrench against an independent computation, mount modes); BSC against friction on "
        "the PUMA (Table 1, rigid and elastic gears); the tool change with a small insertion envelope; every loop's "
        "stability limit; both base sensors calibrated (reduced grid); the iCub arm's experiments (short version); "
        "the Titan II's 0.5 deg triangle under PI, BSC-based P and plain P. The parts run on two cores, longest first. "
        "--short: short horizons (tests)",
    )
    _declare(demo, "--short")
    demo.add_argument("--out", default="out", help="the folder the report is written into")
    return parser


def _CheckViewOptions(args) -> Path | None:
    """The ``--meshcat-record`` path, checked (None when not given); refuses, before anything runs, a view of a
    run that draws no arm in this process: a study's (its runs are in worker processes) or the analytic press."""
    record_to = getattr(args, "meshcat_record", None)
    if not (record_to or getattr(args, "meshcat", False)):
        return None
    option = "--meshcat-record" if record_to else "--meshcat"
    if args.command == "run" and GetScenario(args.scenario).study:
        raise UsageError(f"{option}: {args.scenario} is a study (many runs in worker processes); view one of its runs")
    if args.command == "press" and (args.model == "analytic" or args.arm_limits or args.limit):
        raise UsageError(
            f"{option}: press draws the arm of one --model arm run (not --arm-limits, --limit or analytic)"
        )
    return CheckRecordPath(record_to) if record_to else None


def main(argv=None) -> int:
    """Entry point; returns the exit code (2 for bad arguments, 1 for a diverged run)."""
    matplotlib.use("Agg")  # the command line writes PNG files; it never opens a window
    parser = _parser()

    def _error(message):
        print(f"basesense: error: {message}", file=sys.stderr)
        raise SystemExit(2)

    parser.error = _error
    for action in parser._subparsers._group_actions[0].choices.values():
        action.error = _error
    args = parser.parse_args(argv)
    try:
        record_to = _CheckViewOptions(args)
        if getattr(args, "out", None) is not None:
            CheckOutFolder(args.out)
        if not (getattr(args, "meshcat", False) or record_to):
            return args.func(args)
        with MeshcatRecording(record_to=record_to, live=args.meshcat):
            code = args.func(args)
            if args.meshcat:
                WaitForEnter()
        return code
    except (UsageError, ConfigError, CalibrationError) as e:  # a config's validate() names the field
        print(f"basesense: error: {e}", file=sys.stderr)
        return 2
    except DivergenceError as e:
        print(f"basesense: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # a study's sweeps keep what they finished: the same command with --resume goes on
        print(f"basesense: interrupted; what finished is in {getattr(args, 'out', '.')}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
