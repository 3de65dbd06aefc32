"""The tracking tasks as data: what each asks of the arm, and the papers' figures it is compared with.

One table, ``TRACKING_TASKS``, holds every task of both controller families (``tracking_loop.TrackingFamily``): the
electric arms' (the PUMA's tasks of BSC 2000 §3 and Morel & Dubowsky 1996 §4) and the hydraulic Titan II's (BSC 2000
§4). Each ``TrackingTask`` names its family, the joints it moves, its reference in one line, where the paper reports
it, and the paper's figures per controller (RMS and maximum error, in the table's unit), or the paper's remark where
it gives no table. A family's task names, the figures its summaries print beside the runs and its plots' paper
markers are all read from here.

Examples:
    >>> from basesense.diagrams.scenarios.tracking_tasks import Task, TaskNames
    >>> TaskNames("hydraulic")
    ('triangle', 'small_triangle', 'circle', 'payload')
    >>> t = Task("hydraulic", "small_triangle")
    >>> t.source, t.figures["bsc"].rms, t.unit
    ('BSC 2000 Table 3', 0.0845, 'deg')
"""

from dataclasses import dataclass, field

from basesense.plants.validation import ConfigError

#: The controller families, by the drive kind of the arm they run on.
FAMILIES = ("electric", "hydraulic")


@dataclass(frozen=True)
class PaperFigures:
    """One controller's errors in a paper's table, in the task's ``unit``.

    Attributes:
        rms: The RMS tracking error.
        max: The largest tracking error.
    """

    rms: float
    max: float


@dataclass(frozen=True)
class TrackingTask:
    """A tracking task and what the papers report for it.

    Attributes:
        family: ``electric`` or ``hydraulic`` (``FAMILIES``).
        name: The task's name (``--task``).
        joints: The joints it moves, 1-based.
        reference: What the arm follows, in one line (units in it).
        source: The paper and table (or figure) the task comes from.
        unit: The unit of ``figures``: deg (joint error), mm or µm (TCP error), N·m (torque error).
        figures: The paper's errors per controller; empty where the paper gives no table.
        table: The table's number in the paper, where it has one.
        remark: What the paper says where its figures stop (times to zero error, a figure without a table).
    """

    family: str
    name: str
    joints: tuple[int, ...]
    reference: str
    source: str
    unit: str
    figures: dict[str, PaperFigures] = field(default_factory=dict)
    table: int | None = None
    remark: str = ""


TRACKING_TASKS = (
    TrackingTask(
        "electric",
        "triangle",
        (1,),
        "a ±0.1° triangle on joint 1, 10 s period",
        "BSC 2000 Table 1 (Morel & Dubowsky 1996 Table I)",
        "deg",
        {"pd": PaperFigures(0.059, 0.12), "pid": PaperFigures(0.020, 0.056), "bsc": PaperFigures(0.0042, 0.012)},
        table=1,
    ),
    TrackingTask(
        "electric",
        "circle",
        (1, 2, 3),
        "a 350 µm radius horizontal circle of the TCP on joints 1-3, wrist locked",
        "BSC 2000 Fig. 9",
        "µm",
        remark="BSC's maximum error below 30 µm (no table)",
    ),
    TrackingTask(
        "electric",
        "payload",
        (2,),
        "the triangle on joint 2 with a payload at the tool",
        "none: this library's check (the papers' payload is the Titan II's)",
        "deg",
        remark="not in the papers for the PUMA; BSC should keep its accuracy with the payload",
    ),
    TrackingTask(
        "electric",
        "torque",
        (1,),
        "a ±3 N·m triangle of desired torque on joint 1 against more than 5 N·m of friction",
        "BSC 2000 Fig. 6",
        "N·m",
        remark=(
            "Fig. 6, no table: the torque error peaks near 1 N·m (20 % of the Coulomb friction) where the friction "
            "changes sign, and is quickly removed; without torque feedback the link would not move"
        ),
    ),
    TrackingTask(
        "hydraulic",
        "triangle",
        (3,),
        "a 1.5° triangle on joint 3 at 0.1 Hz (17 counts)",
        "BSC 2000 Table 2",
        "deg",
        {"pi": PaperFigures(0.3671, 0.7860), "bsc": PaperFigures(0.0861, 0.3460)},
        table=2,
        remark="PI needs ~6 s to reach zero-error tracking, BSC ~0.5 s",
    ),
    TrackingTask(
        "hydraulic",
        "small_triangle",
        (3,),
        "a 0.5° triangle on joint 3 at 0.1 Hz",
        "BSC 2000 Table 3",
        "deg",
        {"pi": PaperFigures(0.1863, 0.4480), "bsc": PaperFigures(0.0845, 0.2520)},
        table=3,
        remark="BSC needs ~1 s to compensate friction at velocity reversals",
    ),
    TrackingTask(
        "hydraulic",
        "circle",
        (2, 3),
        "the TCP on a 15 mm radius circle in the plane of joints 2 and 3 at 0.166 rpm (one turn in 361 s)",
        "BSC 2000 Table 4",
        "mm",
        {"pi": PaperFigures(3.033, 4.643), "bsc": PaperFigures(0.776, 1.365)},
        table=4,
    ),
    TrackingTask(
        "hydraulic",
        "payload",
        (3,),
        "a 1° sine at 0.1 Hz on joint 3 with 210 N at the tool, which the controller is not told of",
        "BSC 2000 Fig. 13",
        "deg",
        remark="Fig. 13, no table: PI 'substantially degraded' by the payload; BSC zero-error tracking",
    ),
)


def TaskNames(family: str) -> tuple[str, ...]:
    """The names of ``family``'s tasks, in the table's order."""
    if family not in FAMILIES:
        raise ConfigError(f"family: '{family}' is not one of {', '.join(FAMILIES)}")
    return tuple(t.name for t in TRACKING_TASKS if t.family == family)


def Task(family: str, name: str) -> TrackingTask:
    """The task ``name`` of ``family``.

    Raises:
        ConfigError: naming ``task`` and the family's tasks.
    """
    for t in TRACKING_TASKS:
        if t.family == family and t.name == name:
            return t
    raise ConfigError(f"task: '{name}' is not one of {', '.join(TaskNames(family))} ({family} family)")
