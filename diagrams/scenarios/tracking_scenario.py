"""One tracking scenario for every arm: the arm's drive kind picks the controller family.

Friction-dominated tracking of tiny, slow references under base sensor control (BSC 2000, 2001) comes
in two controller families, one per drive kind (``plants/arm_profile.py``'s ``drive``):

- ``electric`` (``tracking.py``, the papers' PUMA and any electric arm): PD, PID, BSC + PD, and the
  open loop of the torque task; tasks triangle, circle, payload, torque; gains by the papers' rules
  on the sampled loop's limits;
- ``hydraulic`` (``titan2_tracking.py``, the Titan II's valve-controlled joints): PI and BSC-based
  P, and plain P as the reference; tasks triangle, small_triangle, circle, payload; gains at 75 % of
  the onset of oscillation.

``TrackingScenario`` holds what both share (``tracking_loop.LoopConfig``: the station, task,
controller, periods, noise, kick) and the family's own settings as ``family``: an ``ElectricFamily``
or a ``HydraulicFamily`` (YAML tags ``!ElectricFamily`` / ``!HydraulicFamily``, or the kind's name as
shorthand: ``family: hydraulic``), or None, meaning the family of the station's arm at its defaults.
A family that does not drive the station's arm is refused, naming ``family``. ``resolved()`` is a
run's whole config (``ElectricTracking`` or ``HydraulicTracking``), which the family's functions take.

``ForArm(arm)`` starts a scenario for an arm: the family's station with the arm at its profile's home
pose (the papers' arms at their papers' poses) and, for an arm other than the family's own, its
profile's encoder resolution. ``basesense track --arm ARM`` and ``basesense run tracking`` both run it.

Units: rad, s; the families' metrics in degrees, N·m, µm or mm (the Titan II's circle).

Examples:
    >>> from basesense.diagrams.scenarios.tracking_scenario import TrackingScenario
    >>> s = TrackingScenario.ForArm("titan2", task="small_triangle", controller="bsc")
    >>> s.validate()
    >>> type(s.resolved()).__name__, s.resolved().moved_joints()
    ('HydraulicTracking', [2])
    >>> s.family = "hydraulic"  # a kind's name selects that family (the settings held kept if it is held)
    >>> s.family.kp, s.family.bsc_ki = 2250.64, 13.4993  # the rule's gains on joint 3 (None searches them)
    >>> TrackingScenario().resolved().controller, type(TrackingScenario().resolved()).__name__
    ('bsc', 'ElectricTracking')
"""

import copy
import dataclasses
from dataclasses import dataclass, field
from typing import ClassVar

from basesense.diagrams.analysis.registry import ScenarioSpec
from basesense.diagrams.scenarios import titan2_tracking as hydraulic
from basesense.diagrams.scenarios import tracking as electric
from basesense.diagrams.scenarios import tracking_loop as loop
from basesense.plants.arm_profile import LoadArm
from basesense.plants.station import StationConfig
from basesense.plants.validation import ConfigError, KindShorthand

#: The controller families, one per drive kind (their settings' ``KIND``).
FAMILIES = {f.settings.KIND: f for f in (electric.FAMILY, hydraulic.FAMILY)}
#: The settings types ``TrackingScenario.family`` holds (None: the arm's family at its defaults).
FAMILY_SETTINGS = tuple(f.settings for f in FAMILIES.values())
#: ``controller`` naming every controller the family compares on the task (``basesense track``'s default).
ALL_CONTROLLERS = "all"


def FamilyOfArm(arm: str) -> loop.TrackingFamily:
    """The controller family of ``arm`` (a built-in name or a profile's path), by its profile's drive kind."""
    return FAMILIES[LoadArm(arm).profile.drive]


def _loop_fields() -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(loop.LoopConfig))


@dataclass
class TrackingScenario(KindShorthand, loop.LoopConfig):
    """A tracking task on any arm under one controller of its family (module docstring).

    Attributes:
        station: The physical world (the PUMA on six_axis by default: the electric family's station); the arm's
            drive kind picks the family.
        task, controller: The family's names (electric: triangle, circle, payload, torque; pd, pid, bsc, open;
            hydraulic: triangle, small_triangle, circle, payload; pi, bsc, p); controller ``all``: every controller
            the family compares on the task, one run each (a report's; a sweep point runs one).
        family: The family's settings (``ElectricFamily`` or ``HydraulicFamily``: gains, task sizes, encoders,
            model errors or hydraulics), or None: the station's arm's family at its defaults.
        (the others): ``tracking_loop.LoopConfig``'s.
    """

    KIND_FIELDS: ClassVar[dict] = {"family": (*FAMILY_SETTINGS, type(None))}

    station: StationConfig = field(default_factory=lambda: electric.ElectricTracking().station)
    family: electric.ElectricFamily | hydraulic.HydraulicFamily | None = None

    @classmethod
    def ForArm(cls, arm: str, **fields) -> "TrackingScenario":
        """A scenario for ``arm`` (a built-in name or a profile's path) with ``fields`` set: its family's station
        with the arm at its profile's home pose where the profile gives one (its family's own arm keeps the paper's
        pose), the family's settings at their defaults, for another arm with its profile's encoder resolution where
        the profile gives it."""
        family = FamilyOfArm(arm)
        station, settings = family.config().station, family.settings()
        if arm != station.arm:
            station.use_arm(arm)
            joints = LoadArm(arm).profile.joints
            if any(j.encoder_resolution for j in joints):
                settings.encoder_resolution = [j.encoder_resolution for j in joints]
        return cls(station=station, family=settings, **fields)

    @classmethod
    def Of(cls, config) -> "TrackingScenario":
        """The scenario of a family's whole config (an ``ElectricTracking`` or ``HydraulicTracking``)."""
        family = next(f for f in FAMILIES.values() if isinstance(config, f.config))
        names = {f.name for f in dataclasses.fields(family.settings)}
        settings = family.settings(**{n: copy.deepcopy(getattr(config, n)) for n in names})
        return cls(**{n: copy.deepcopy(getattr(config, n)) for n in _loop_fields()}, family=settings)

    def Family(self) -> loop.TrackingFamily:
        """The controller family of the station's arm.

        Raises:
            ConfigError: ``family`` holds another family's settings (naming ``family``), or the arm is unknown.
        """
        family = FamilyOfArm(self.station.arm)
        if self.family is not None and not isinstance(self.family, family.settings):
            raise ConfigError(
                f"family: {type(self.family).__name__} is the {self.family.KIND} family's; station.arm "
                f"{self.station.arm!r} is {family.settings.KIND} (family: {family.settings.KIND}, or leave it None)"
            )
        return family

    def controllers(self) -> tuple[str, ...]:
        """The controllers a report runs: ``controller``, or with ``all`` every one the family compares on the
        task."""
        return tuple(self.Family().each(self.task)) if self.controller == ALL_CONTROLLERS else (self.controller,)

    def resolved(self):
        """The run's whole config: the family's (``ElectricTracking``, ``HydraulicTracking``) with this scenario's
        loop fields and its family's settings (the defaults where ``family`` is None); with controller ``all``, the
        first of ``controllers()``."""
        family = self.Family()
        settings = self.family if self.family is not None else family.settings()
        values = {n: copy.deepcopy(getattr(self, n)) for n in _loop_fields()}
        if self.controller == ALL_CONTROLLERS and self.task in family.tasks:
            values["controller"] = self.controllers()[0]
        values.update({f.name: copy.deepcopy(getattr(settings, f.name)) for f in dataclasses.fields(settings)})
        return family.config(**values)

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field (a family setting under ``family.``; a task or a
        controller of the other family with where it belongs)."""
        family = self.Family()
        for name, value, known in (
            ("task", self.task, family.tasks),
            ("controller", self.controller, (*family.controllers, ALL_CONTROLLERS)),
        ):
            if value not in known:
                other = next(f for f in FAMILIES.values() if f is not family)
                takes = value in other.tasks + other.controllers
                where = f"; {other.name} takes it (station.arm {other.paper_arm})" if takes else ""
                raise ConfigError(f"{name}: '{value}' is not one for {family.name} ({', '.join(known)}){where}")
        for controller in self.controllers():
            config = self.resolved()
            config.controller = controller
            try:
                config.validate()
            except ConfigError as e:
                own = {f.name for f in dataclasses.fields(type(config))} - set(_loop_fields())
                if e.field is None or e.field.split(".")[0].split("[")[0] not in own:
                    raise
                raise ConfigError(f"family.{e}", field=f"family.{e.field}") from None


def _one_controller(config: TrackingScenario, what: str) -> None:
    if config.controller == ALL_CONTROLLERS:
        raise ConfigError(f"controller: 'all' runs {', '.join(config.controllers())}; {what} one of them")


def _run(config: TrackingScenario) -> dict:
    _one_controller(config, "a sweep point runs")
    family, c = config.Family(), config.resolved()
    return family.scalars(c, family.run_each(c, (c.controller,))[c.controller])


def _report(config: TrackingScenario, out) -> dict:
    family, c = config.Family(), config.resolved()
    runs = family.run_each(c, config.controllers())
    summary = family.summary(c, runs)
    family.write(c, runs, summary, out)
    return {**family.scalars(c, runs[c.controller]), **summary}


def _summary(config: TrackingScenario, metrics: dict) -> str:
    return "\n".join(config.Family().lines(config.resolved(), metrics))


def _operating_point(config: TrackingScenario, continuous: bool):
    if continuous:
        raise ConfigError("tracking: no continuous build (a SAP plant with stiction); use the sampled linearization")
    _one_controller(config, "a linearization takes")
    return config.Family().operating_point(config.resolved())


SPEC = ScenarioSpec(
    name="tracking",
    description="friction-dominated tracking on any arm, its drive kind picking the controller family: PD, PID, "
    "BSC (electric: the PUMA) or PI, BSC-based P (hydraulic: the Titan II)",
    config_type=TrackingScenario,
    run=_run,
    operating_point=_operating_point,
    units=loop.PORT_UNITS,
    metrics=("rms_error", "max_error", "saturated_any"),
    seed_fields=("noise_seed",),
    report=_report,
    summary=_summary,
    # A joint's error; the Titan II's circle reports its TCP's.
    metric_units={"rms_error": "deg; mm on the Titan II's circle", "max_error": "deg; mm on the Titan II's circle"},
)
