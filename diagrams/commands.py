"""The named subcommands of ``basesense``, as data: each a preset of one registered scenario or study.

A row (``PresetCommand``) names the scenario it presets, its help, the config it starts from (the
scenario's defaults, or the arm's profile with ``--arm``), and its few convenience options: rows of
``FieldOption`` (an option, the field it sets) or ``SettingOption`` (an option that sets several
fields). ``diagrams/cli.py`` turns the table into subcommands and runs every one the same way as
``basesense run``: the config built (preset, ``--config FILE``, the options, ``--set``), validated,
then the scenario's ``report`` into ``--out`` and its ``summary`` printed. Adding a named command is
adding a row here; adding a scenario is its module's ``SPEC`` and a line in the registry.

Examples:
    >>> from basesense.diagrams.commands import COMMANDS
    >>> COMMANDS["insert"].scenario, [o.option for o in COMMANDS["insert"].options][:2]
    ('insertion', ['--sensor', '--dx'])
"""

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

from basesense.diagrams.analysis.configs import GetField, SetField
from basesense.diagrams.analysis.sweep import EXECUTORS, ParseGridArgument, ParseRangeArgument
from basesense.diagrams.field_options import FieldOption, SettingOption
from basesense.diagrams.scenarios.calibration_pose import SENSORS as CALIBRATION_SENSORS
from basesense.diagrams.scenarios.estimation import COMPENSATIONS, EstimationScenario
from basesense.diagrams.scenarios.insertion import SENSORS, InsertionScenario, MountForSensor
from basesense.diagrams.scenarios.stiff_contact import WithElasticJoints
from basesense.diagrams.scenarios.tracking_scenario import ALL_CONTROLLERS, FAMILIES, TrackingScenario
from basesense.diagrams.studies.design_study import DESIGN_FIELDS, DesignStudyConfig
from basesense.diagrams.studies.icub_arm import SOURCES
from basesense.diagrams.studies.insertion_envelope import AXES as ENVELOPE_AXES
from basesense.diagrams.studies.insertion_envelope import CYCLES as ENVELOPE_CYCLES
from basesense.diagrams.studies.insertion_sensitivity import PARAMETERS
from basesense.diagrams.studies.pressing_identification import PressingIdentificationScenario
from basesense.plants.mounts import MOUNTS, ResolveMount
from basesense.plants.validation import ConfigError
from basesense.systems.base_sensors import BASE_SENSORS, SensorFor


@dataclass(frozen=True)
class Switch:
    """An option whose value picks the registered scenario a command presets (``press --model analytic``).

    Attributes:
        option: The option; ``flag`` True: it takes no value (given: ``scenarios[True]``).
        help: One line.
        scenarios: Value -> registered scenario name.
        flag: A flag rather than a choice.
    """

    option: str
    help: str
    scenarios: dict
    flag: bool = False

    @property
    def dest(self) -> str:
        """The argparse destination."""
        return self.option.lstrip("-").replace("-", "_")


@dataclass(frozen=True)
class Each:
    """A keyword value of an option that runs the command once per value (``calibrate --sensor both``): each run
    into ``--out``/VALUE, their scalars side by side in ``comparison.json``.

    Attributes:
        option: The option (a ``FieldOption`` of the command).
        keyword: The value that means "each".
        values: The values run.
        alone: Options that take one value's run only (refused with the keyword).
    """

    option: str
    keyword: str
    values: tuple
    alone: tuple = ()


@dataclass(frozen=True)
class PresetCommand:
    """A named subcommand: a preset of one registered scenario or study.

    Attributes:
        name: The subcommand (``insert``).
        scenario: The registered scenario or study it runs (``insertion``); a ``Switch`` may pick another.
        help: One line (``basesense --help``); ``description`` the longer text (``basesense NAME --help``).
        options: Its convenience options, ``FieldOption`` and ``SettingOption`` rows.
        takes: The shared options it takes besides ``--config``, ``--set`` and ``--out`` (``cli.COMMON_OPTIONS``).
        arm: ``--arm``'s default where it takes ``--arm``.
        start: (arm or None, args) -> the config it starts from (its preset); None: the scenario's defaults with
            the arm put on ``station`` (its profile's home pose).
        short: config -> None: what ``--short`` cuts.
        switches: Options that pick another registered scenario.
        each: An option's keyword that runs every value.
        set_field: ``--set`` appends to this list field instead of setting fields (the envelope's cycles).
        arm_field: The field ``--arm`` sets (its errors are reported under ``--arm``).
    """

    name: str
    scenario: str
    help: str
    description: str | None = None
    options: tuple = ()
    takes: tuple = ()
    arm: str | None = None
    start: Callable | None = None
    short: Callable | None = None
    switches: tuple = ()
    each: Each | None = None
    set_field: str | None = None
    arm_field: str = "station.arm"

    def scenario_for(self, args) -> str:
        """The registered scenario ``args`` pick (a ``Switch`` given, else ``scenario``)."""
        for switch in self.switches:
            value = getattr(args, switch.dest, None)
            if value not in (None, False):
                return switch.scenarios[True if switch.flag else value]
        return self.scenario


#: The options of a study that runs on the sweep engine's executors (``SweepExecution``, the field ``execution``).
EXECUTION_OPTIONS = (
    FieldOption(
        "--workers", "execution.workers", "worker processes of the local pool or a LocalCluster (one per core)"
    ),
    FieldOption(
        "--executor",
        "execution.executor",
        "where the runs go: local (a process pool), dask (a cluster: --scheduler, or a LocalCluster) or serial "
        "(this process, one run after another)",
        choices=EXECUTORS,
    ),
    FieldOption("--scheduler", "execution.scheduler", "the Dask scheduler's address, tcp://HOST:PORT"),
)
SEED = "the run's seed"
VIEW = ("--meshcat", "--meshcat-record")
STUDY = ("--resume", "--no-progress")


def _put_arm(config, arm: str | None, where: str = "station"):
    if arm is not None:
        GetField(config, where).use_arm(arm)
    return config


def _tracking_start(arm, args) -> TrackingScenario:
    s = TrackingScenario.ForArm(arm, controller=ALL_CONTROLLERS)
    if args.task == "torque" and args.duration is None and hasattr(s.family, "torque_period"):
        s.family.duration = 2 * s.family.torque_period  # the free link runs off otherwise (the electric task)
    return s


def _sensor_and_mount(station_path: str, sensor_path: str):
    """``--sensor``'s apply: the wrench source, and its mount under the arm (a base sensor's own mount)."""

    def apply(config, value):
        SetField(config, sensor_path, value)
        GetField(config, station_path).mount = MountForSensor(GetField(config, sensor_path))

    return apply


def _misalignment(where: str, sources: str, dx: str) -> tuple:
    """An insertion's options (``where``: the insertion's path in the config): the wrench source with its mount, and
    the tool's misplacement in the gripper."""
    return (
        SettingOption(
            "--sensor",
            f"the wrench source: {sources} (a base sensor's mount under the arm)",
            _sensor_and_mount(f"{where}station", f"{where}sensor"),
            choices=tuple(SENSORS),
        ),
        FieldOption("--dx", "dx", f"tool displacement in the gripper, {dx}"),
        FieldOption("--dtheta", "dtheta", "tool tilt in the gripper about TCP x [rad]"),
    )


#: The envelope studies' shared options.
ENVELOPE_OPTIONS = (
    FieldOption("--sensor", "sensors", "wrench sources", choices=tuple(SENSORS)),
    FieldOption("--samples", "samples", "cycles per magnitude tried by the bisection"),
    FieldOption("--rel-tol", "rel_tol", "bisection stops at this bracket width / outer end"),
    FieldOption("--seed", "seed", "the run's seed (the directions)"),
)


def _design_mount(config: DesignStudyConfig, value: str) -> None:
    config.design.mount = ResolveMount(value)
    config.design.sensor = SensorFor(config.design.mount).source_type()


def UniqueKeys(option: str, pairs: list) -> dict:
    """{key: value} of repeated ``option`` arguments; a key given twice is an error, not the last one winning."""
    seen = {}
    for key, value in pairs:
        if key in seen:
            raise ConfigError(f"{option}: {key} is given twice; give each key once")
        seen[key] = value
    return seen


def _design_grid(config: DesignStudyConfig, values: list) -> None:
    config.grid = UniqueKeys("--grid", [ParseGridArgument(g) for g in values])


def _design_random(config: DesignStudyConfig, n: int) -> None:
    config.samples = n


def _design_range(config: DesignStudyConfig, values: list) -> None:
    config.random = UniqueKeys("--range", [ParseRangeArgument(r) for r in values])


def _elastic(config, value: bool) -> None:
    elastic = WithElasticJoints(config)
    for f in dataclasses.fields(config):
        setattr(config, f.name, getattr(elastic, f.name))


def _press_ratio(config, value: float) -> None:
    config.ratio = [value] if isinstance(config.ratio, list) else value  # the analytic loop's is per axis


def _icub_short(config) -> None:
    config.push_duration, config.motion_duration, config.calibration_poses = 4.0, 3.0, 4


def _short(config) -> None:
    config.short = True


ELECTRIC, HYDRAULIC = FAMILIES["electric"], FAMILIES["hydraulic"]

#: The named subcommands, in ``basesense --help``'s order.
COMMANDS = {
    c.name: c
    for c in (
        PresetCommand(
            "static",
            "static",
            "settle at a pose; compare the base wrench with an independent computation",
            options=(
                FieldOption(
                    "--mount",
                    "station.mount",
                    "the base, at its defaults (--set station.mount.FIELD=VALUE changes one)",
                    choices=tuple(MOUNTS),
                ),
                FieldOption("--q", "station.q0", "joint angles [rad]", metavar=("RAD",) * 6),
            ),
            takes=("--arm", *VIEW),
            arm="tx90l",
        ),
        PresetCommand(
            "calibrate",
            "calibration_run",
            "calibrate a base sensor against the robot model (Gattringer §4)",
            "calibrate a base sensor against the robot model (Gattringer §4); --short: the reduced grid (q1 in "
            "{-90, 0, 90}, q2 every 15 deg); noise and friction off: --set noise=false, --set friction=false",
            options=(
                FieldOption(
                    "--sensor",
                    "sensor",
                    "the base sensor to identify (both: " + ", ".join(CALIBRATION_SENSORS) + "; the others are "
                    "refused with the reason)",
                    choices=(*(t.KIND for t in BASE_SENSORS), "both"),
                    required=True,
                ),
                FieldOption(
                    "--from-log",
                    "from_log",
                    "identify from a recorded log instead of simulating (CSV, a row a sample: the schema is in "
                    "basesense.diagrams.studies.calibration_log; a simulated run leaves one in calibration_log.csv)",
                    metavar="FILE",
                ),
                FieldOption(
                    "--seed", "seed", f"{SEED} (the physical sensor and the held-out poses; not with --from-log)"
                ),
                *EXECUTION_OPTIONS,
            ),
            takes=("--short", "--no-progress"),
            short=_short,
            each=Each("--sensor", "both", CALIBRATION_SENSORS, alone=("--from-log",)),
        ),
        PresetCommand(
            "estimate",
            "estimation",
            "a known EE wrench during a motion, estimated from the base sensor",
            options=(
                FieldOption(
                    "--mount",
                    "station.mount",
                    "the base, at its defaults (--set station.mount.FIELD=VALUE changes one)",
                    choices=tuple(MOUNTS),
                ),
                FieldOption("--motion", "motion", "the arm's motion", choices=("static", "slow", "fast")),
                FieldOption("--duration", "duration", "simulated time [s]"),
                SettingOption(
                    "--compensation",
                    "the compensation model listed first (every one applicable to the mount is scored; all: the "
                    "default order, dynamic first)",
                    lambda c, v: setattr(c, "compensation", EstimationScenario().compensation if v == "all" else v),
                    choices=("all", *COMPENSATIONS),
                ),
            ),
            takes=("--arm", *VIEW),
            arm="tx90l",
        ),
        PresetCommand(
            "track",
            "tracking",
            "friction-dominated tracking: the PUMA under PD, PID and BSC, the Titan II under PI, BSC-based P and "
            "plain P (BSC papers)",
            "friction-dominated tracking on any arm; its drive kind picks the controller family: the electric arms "
            "(the PUMA: the paper's) under PD, PID and BSC, the hydraulic Titan II under PI, BSC-based P and plain P "
            "(Tables 2-4)",
            options=(
                FieldOption(
                    "--task",
                    "task",
                    f"electric arms: {', '.join(ELECTRIC.tasks)}; Titan II: {', '.join(HYDRAULIC.tasks)} (torque "
                    "without --duration runs two periods)",
                    choices=tuple(dict.fromkeys((*ELECTRIC.tasks, *HYDRAULIC.tasks))),
                ),
                FieldOption(
                    "--controller",
                    "controller",
                    f"electric arms: {', '.join(ELECTRIC.controllers)}; Titan II: {', '.join(HYDRAULIC.controllers)}; "
                    "all: every one the family compares on the task (default all)",
                    choices=tuple(dict.fromkeys((ALL_CONTROLLERS, *ELECTRIC.controllers, *HYDRAULIC.controllers))),
                ),
                FieldOption(
                    "--duration",
                    "family.duration",
                    "simulated time [s] (default: PUMA 20 s, its torque task 2 periods; Titan II two periods, its "
                    "circle one turn, 361 s)",
                ),
                FieldOption(
                    "--pose-correction",
                    "family.bsc_pose_correction",
                    "electric arms: BSC torque by eq. 23 with the model's proximal-gravity correction",
                ),
            ),
            takes=("--arm", *VIEW),
            arm="puma560",
            start=_tracking_start,
        ),
        PresetCommand(
            "insert",
            "insertion",
            "one tool insertion (subtask 6) with admittance or position control",
            options=_misalignment("", "the EE sensor, none (position only) or a base sensor", "TCP x [m]"),
            takes=("--arm", *VIEW),
            arm=InsertionScenario().station.arm,
        ),
        PresetCommand(
            "tool-change",
            "tool_change",
            "the nine tool-change subtasks, one cycle",
            options=_misalignment("insertion.", "one of " + ", ".join(SENSORS), "TCP x, subtask 5's [m]"),
            takes=VIEW,
        ),
        PresetCommand(
            "insert-envelope",
            "insertion_envelope",
            "misalignment envelope per wrench source, sampling + bisection",
            options=(
                *ENVELOPE_OPTIONS,
                FieldOption("--axis", "axes", "axes", choices=ENVELOPE_AXES),
                FieldOption(
                    "--cycles",
                    "cycles",
                    "Monte Carlo cycles at random magnitudes before the bisection (the paper: 287)",
                ),
                FieldOption(
                    "--cycle",
                    "cycle",
                    "insertion: subtask 6 alone, the tool misplaced in the gripper; tool_change: subtasks 5-6 from "
                    "the cached state after the lift (its payload switch needs the ideal chain)",
                    choices=ENVELOPE_CYCLES,
                ),
                FieldOption(
                    "--chain",
                    "chain",
                    "the base sensor's chain (load cells, spoke plate): paper (the default with --cycle insertion: "
                    "identified calibration, run once per sensor and cached, ~5 min; eq. 20; minimum norm) or ideal "
                    "(the default with --cycle tool_change: true calibration, quasi-static + tare, tip force)",
                    choices=("ideal", "paper"),
                ),
                FieldOption("--lateral", "lateral", "bracket of the lateral search [m]", metavar=("IN", "OUT")),
                FieldOption("--tilt", "tilt", "bracket of the tilt search [rad]", metavar=("IN", "OUT")),
                *EXECUTION_OPTIONS,
            ),
            takes=STUDY,
            set_field="overrides",
        ),
        PresetCommand(
            "insert-sensitivity",
            "insertion_sensitivity",
            "one-at-a-time sensitivity of the lateral insertion envelope to the estimated figures that set it",
            options=(
                *ENVELOPE_OPTIONS,
                FieldOption("--axis", "axis", "the axis", choices=ENVELOPE_AXES),
                FieldOption("--parameter", "parameters", "the parameters scaled", choices=tuple(PARAMETERS)),
                *EXECUTION_OPTIONS,
            ),
            takes=STUDY,
        ),
        PresetCommand(
            "press",
            "stiff_contact",
            "position-based force control (Lange eq. 23) pressing on a contact: poles and simulation",
            "position-based force control (Lange eq. 23) pressing on a contact: poles and simulation; the analytic "
            "model's first-order position loop (the paper's footnote 6): --set position_loop=first_order",
            options=(
                SettingOption(
                    "--ratio", "assumed over true compliance, Ĉ/C (default 1)", _press_ratio, value_type=float
                ),
                FieldOption("--lag", "lag", "1: the force one sample late", choices=(0, 1)),
                SettingOption(
                    "--elastic",
                    "the arm: elastic joints (motor-side encoders), the joint loop retuned for them",
                    _elastic,
                    value_type=bool,
                    scenarios=("stiff_contact",),
                ),
                FieldOption(
                    "--limit",
                    "limit",
                    "the arm: bisect the linearized Ĉ/C limit between these ratios, check it by simulation",
                    metavar=("STABLE", "UNSTABLE"),
                ),
            ),
            takes=VIEW,
            switches=(
                Switch(
                    "--model",
                    "arm: the TX90L pressing on a table (diagrams/scenarios/stiff_contact.py; default); analytic: the "
                    "loop of §III-B",
                    {"arm": "stiff_contact", "analytic": "press_loop"},
                ),
                Switch(
                    "--arm-limits",
                    "the limit of every variant of the arm (rigid/elastic joints, law held/fed through, friction "
                    "locked/off) against the table's and the total compliance (~8 min)",
                    {True: "arm_limits"},
                    flag=True,
                ),
            ),
        ),
        PresetCommand(
            "identify-compliance",
            "pressing_identification",
            "joint and table compliance from the elastic arm's pressing data (Lange eqs. 18, 22)",
            options=(
                FieldOption(
                    "--from-log",
                    "from_log",
                    "identify from a recorded pressing log instead of simulating (CSV, a row a sample: the schema is "
                    "in basesense.diagrams.studies.pressing_log; a simulated run leaves one in pressing_log.csv)",
                    metavar="FILE",
                ),
                FieldOption(
                    "--joints", "joints", "the joints (1-based) whose compliance eq. 22 identifies; the others rigid"
                ),
            ),
            takes=("--arm",),
            start=lambda arm, args: _put_arm(PressingIdentificationScenario(), arm, "pressing.station"),
            arm_field="pressing.station.arm",
        ),
        PresetCommand(
            "icub",
            "icub_study",
            "the iCub arm paper's experiments on the iCub arm: joint torques and the EE wrench from its proximal "
            "F/T sensor (Figs. 7c-10)",
            "the iCub arm paper's experiments on the iCub arm: joint torques and the EE wrench from its proximal F/T "
            "sensor (Figs. 7c-10); --short: a 4 s push, 3 s swings, 4 calibration poses",
            options=(
                FieldOption("--without", "sources", "switch error sources off", choices=tuple(SOURCES), remove=True),
                FieldOption("--attribute", "attribute", "also run each error source alone (7 more runs)"),
                FieldOption("--seed", "seed", f"{SEED} (noise, raw sensor gains, model errors, the push)"),
                *EXECUTION_OPTIONS,
            ),
            takes=("--short",),
            short=_icub_short,
        ),
        PresetCommand(
            "design",
            "base_sensor_design",
            "a base sensor's layout over a grid of its family's geometry: strength, modes, sag, noise floor, the "
            "estimate's errors; Pareto fronts against the paper's designs",
            options=(
                SettingOption(
                    "--mount",
                    "the mount family, its own sensor at its defaults (default spoke_plate)",
                    _design_mount,
                    choices=tuple(t.KIND for t in DESIGN_FIELDS),
                ),
                SettingOption(
                    "--grid",
                    "a design field's values, FIELD=START:STOP:N or FIELD=v1,v2,...: "
                    + "; ".join(f"{t.KIND}: {', '.join(f)}" for t, f in DESIGN_FIELDS.items()),
                    _design_grid,
                    metavar="FIELD=START:STOP:N",
                    action="append",
                ),
                SettingOption(
                    "--random", "N random designs (with --range) instead of a grid", _design_random, value_type=int
                ),
                SettingOption(
                    "--range",
                    "a design field's range for --random",
                    _design_range,
                    metavar="FIELD=LOW:HIGH",
                    action="append",
                ),
                FieldOption("--seed", "seed", f"{SEED} (the random draw, the noise)"),
                *EXECUTION_OPTIONS,
            ),
            takes=("--arm", *STUDY),
            arm="tx90l",
            start=lambda arm, args: _design_start(arm),
            arm_field="design.arm",
        ),
    )
}


def _design_start(arm: str) -> DesignStudyConfig:
    config = DesignStudyConfig()
    config.design.arm = arm
    return config
