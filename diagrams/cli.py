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

The named subcommands are presets of the registered scenarios and studies (``diagrams/commands.py``: a
table, a row per command), generated here and run the way ``run`` runs any scenario: the config built
from the preset (the scenario's defaults, or the arm's profile), then ``--config FILE`` (a YAML file of
the config's dataclass, unknown keys refused, or a shipped preset's name), then the few options given
(each row an option and the field it sets, or the fields), then ``--set key=value`` (a field by its
dotted path, the value read as YAML), validated; then the scenario's report into ``--out``
(``config.yaml``, ``metrics.json``, its plots and tables) and its summary printed. Options several
commands share are declared once (``COMMON_OPTIONS``). Bad arguments exit with code 2 and one line
saying what is wrong, naming the option or the field (``ConfigError.field``, never parsed out of a
message); a diverged simulation, or a run that stopped on a sensor fault, exits with code 1.

Examples:
    >>> from basesense.diagrams.cli import main
    >>> main(["static", "--arm", "nope"])  # doctest: +SKIP
    basesense: error: argument --arm: 'nope' is neither a built-in arm (puma560, ...) nor a profile's path
"""

import argparse
import os
import re
import shutil
import sys
import tempfile
from pathlib import Path

import matplotlib

from basesense.diagrams.analysis.configs import ApplyOverrides, DumpConfig, HasField, LoadConfig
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
from basesense.diagrams.commands import COMMANDS, PresetCommand, UniqueKeys
from basesense.diagrams.field_options import AddFieldOptions, ApplyFieldOptions, FieldOption, OptionError, SettingOption
from basesense.diagrams.report import WriteDemoReport
from basesense.plants.arm_profile import LoadArm
from basesense.plants.station import ARMS
from basesense.plants.validation import ConfigError
from basesense.systems.calibration import CalibrationError


class UsageError(Exception):
    """A bad command-line argument; printed as one line, exit code 2."""


def _configure(scenario, args, validate=None, *, options: tuple = (), apply=None, set_row=None, named: tuple = ()):
    """The config a command runs, the same way for every command: its preset ``scenario``, then ``--config FILE``
    (a path or a shipped preset) loaded over it, then the command's options that were given (``options``, rows of
    ``FieldOption``, and ``apply(config)`` for those that are more than one field), then ``--set key=value``
    (with ``set_row``: appended to that list field instead), validated (``validate(config)`` or
    ``config.validate()``). A ConfigError becomes a UsageError naming the option that set the field (or the
    field; ``named``: rows of options given that set a field otherwise, such as ``--arm``). Returns the (new)
    config."""
    given = tuple(o for o in options if getattr(args, o.dest, None) is not None) + named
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


def _validate(config) -> None:
    """A config's ``validate()``, then a study's Dask scheduler reached (within seconds, before ``--out`` is
    made)."""
    config.validate()
    execution = getattr(config, "execution", None)
    if getattr(execution, "scheduler", None) is not None:
        CheckScheduler(execution.scheduler, field="execution.scheduler")


def _claim(out: str, study: str, resume: bool) -> None:
    """``ClaimStudyFolder``'s check before ``--out`` is made (the study marks the folder when it starts)."""
    try:
        ClaimStudyFolder(Path(out).expanduser(), study, resume, write=False)
    except ConfigError as e:
        raise UsageError(str(e)) from None


def _given(args, option) -> bool:
    return getattr(args, option.dest, None) not in (None, False)


def _preset_config(command: PresetCommand, spec, args):
    """The config ``command`` runs for ``args``: its preset, ``--config``, its options given, ``--set``, validated.
    An option that does not apply to the scenario picked (``press --model analytic --limit ...``) is refused."""
    arm = getattr(args, "arm", None)
    if command.start is not None:
        config = command.start(arm if arm is not None else command.arm, args)
    else:
        config = spec.config_type()
        if arm is not None:
            config.station.use_arm(arm)
    options = []
    for o in command.options:
        if isinstance(o, SettingOption):
            applies = o.scenarios is None or spec.name in o.scenarios
        else:
            applies = HasField(config, o.field)
        if applies:
            options.append(o)
        elif _given(args, o):
            picked = [
                f"{s.option}{'' if s.flag else ' ' + getattr(args, s.dest)}"
                for s in command.switches
                if _given(args, s)
            ]
            if picked:
                raise UsageError(f"{o.option}: not an option of {spec.name}, which {', '.join(picked)} runs")
            raise UsageError(
                f"{o.option}: this {spec.name} config has no {getattr(o, 'field', o.option)} (its help says "
                "where it applies)"
            )

    def short(c):
        if getattr(args, "short", False):
            command.short(c)

    set_row = FieldOption("--set", command.set_field, "") if command.set_field else None
    named = (FieldOption("--arm", command.arm_field, ""),) if arm is not None else ()
    return _configure(config, args, _validate, options=tuple(options), apply=short, set_row=set_row, named=named)


def _run_preset(args) -> int:
    command = COMMANDS[args.command]
    spec = GetScenario(command.scenario_for(args))
    runs = {None: args}
    if command.each is not None:
        option = next(o for o in command.options if o.option == command.each.option)
        if getattr(args, option.dest) == command.each.keyword:
            for alone in command.each.alone:
                if getattr(args, alone.lstrip("-").replace("-", "_"), None) is not None:
                    raise UsageError(
                        f"{alone}: one {option.dest}'s; {command.each.option} {command.each.keyword} "
                        f"runs {', '.join(command.each.values)}"
                    )
            runs = {v: argparse.Namespace(**{**vars(args), option.dest: v}) for v in command.each.values}
    configs = {value: _preset_config(command, spec, a) for value, a in runs.items()}
    if "--resume" in command.takes:
        _claim(args.out, spec.name, args.resume)
    out = Path(args.out).expanduser()
    codes, scalars = [], {}
    for value, config in configs.items():
        code, metrics = _report(spec, config, out if value is None else out / value, args)
        codes.append(code)
        scalars[value] = {k: metrics[k] for k in spec.metrics if k in metrics}
    if len(configs) > 1:
        (out / "comparison.json").write_text(StrictJson(scalars, indent=1))
    return max(codes)


def _report(spec, config, out: Path, args) -> tuple[int, dict]:
    """Runs ``spec``'s report of ``config`` into ``out`` (made here; its config.yaml and metrics.json beside its
    plots), prints its summary; returns (exit code, metrics): 1 with a line on
    stderr if the run failed (``spec.failed``). A bad input only the run finds (a log that identifies nothing)
    leaves no folder behind that this call made."""
    made = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    try:
        metrics = spec.write_report(
            config, out, progress=not getattr(args, "no_progress", False), resume=getattr(args, "resume", False)
        )
    except (ConfigError, CalibrationError) as e:
        if made:
            shutil.rmtree(out, ignore_errors=True)
        raise UsageError(OptionError(e, _options_of(args))) from None
    (out / "config.yaml").write_text(DumpConfig(config))
    (out / "metrics.json").write_text(StrictJson(metrics, indent=2))  # a study's: its scalars and its whole result
    print(spec.summarize(config, metrics))
    print(f"-> {out}")
    failure = spec.failed(config, metrics)
    if failure is None:
        return 0, metrics
    print(f"basesense: {failure} ({out / 'metrics.json'} holds the run)", file=sys.stderr)
    return 1, metrics


def _options_of(args) -> tuple:
    command = COMMANDS.get(args.command)
    return command.options if command is not None else ()


def _scenario_config(args, assignments):
    """(spec, config) of ``args.scenario``: its defaults, ``--config FILE``, then the ``key=value``
    assignments, validated (a study's Dask scheduler reached)."""
    try:
        spec = GetScenario(args.scenario)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    config = _configure(spec.config_type(), argparse.Namespace(config=args.config, set=assignments), _validate)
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
        grid = UniqueKeys("--grid", [ParseGridArgument(g) for g in args.grid or []])
        ranges = UniqueKeys("--range", [ParseRangeArgument(r) for r in args.range or []])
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
    named = ", ".join(
        f"{c.name} ({'/'.join(dict.fromkeys([c.scenario, *(n for s in c.switches for n in s.scenarios.values())]))})"
        for c in COMMANDS.values()
    )
    print(f"named commands (presets of the above): {named}")
    print("presets (--config NAME): " + ", ".join(PresetNames()))
    return 0


def _run_scenario(args) -> int:
    spec, config = _scenario_config(args, args.set)
    return _report(spec, config, Path(args.out).expanduser(), args)[0]


def _run_demo(args) -> int:
    WriteDemoReport(Path(args.out), short=args.short)
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse that reads ``-1e-3`` as a number (argparse's own pattern knows ``-1`` and ``-.5`` only), so
    ``--dx -1e-3`` works as ``--dx=-1e-3`` does."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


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


def _declare(parser, *names: str, **defaults) -> None:
    """Declares the shared options ``names`` (``COMMON_OPTIONS``) on ``parser``; ``defaults`` are the command's own
    defaults (``arm="tx90l"``)."""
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


def _add_preset(sub, command: PresetCommand) -> None:
    """The subcommand of one ``COMMANDS`` row: its switches, its options (typed by the fields of the config it
    starts from), the shared options it takes, ``--config``, ``--set``, ``--out``."""
    parser = _command(sub, command.name, command.help, _run_preset, command.description)
    for switch in command.switches:
        if switch.flag:
            parser.add_argument(switch.option, action="store_true", help=switch.help)
        else:
            parser.add_argument(switch.option, choices=list(switch.scenarios), help=switch.help)
    start = command.start(command.arm, argparse.Namespace(task=None, duration=None)) if command.start else None
    AddFieldOptions(parser, start or GetScenario(command.scenario).config_type(), command.options)
    _declare(parser, *command.takes, *RUN_OPTIONS, **({"arm": command.arm} if "--arm" in command.takes else {}))
    if command.set_field is not None:
        parser._option_string_actions[
            "--set"
        ].help = f"override of every run's scenario (appended to {command.set_field})"


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="basesense", description="Base-sensed force control in pydrake.")
    sub = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS.values():
        _add_preset(sub, command)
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
    _command(sub, "scenarios", "list every registered scenario and study with a one-line description", _run_scenarios)
    run = _command(
        sub, "run", "run any registered scenario or study from its config: metrics.json and its plots", _run_scenario
    )
    run.add_argument("scenario", help="registered scenario or study (basesense scenarios) or module:SPEC")
    _declare(run, "--no-progress", *VIEW_OPTIONS, *RUN_OPTIONS)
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
    name = args.scenario if args.command == "run" else COMMANDS[args.command].scenario_for(args)
    if not GetScenario(name).viewable:
        raise UsageError(
            f"{option}: {name} draws no arm in this process (a study's runs are in worker processes; "
            "the analytic press has none); view one run of an arm"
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
