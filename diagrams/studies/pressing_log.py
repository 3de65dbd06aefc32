"""A user's own recorded pressing data for the compliance identification (Lange et al. §II-E, eqs. 18, 22): the
log's schema, its reader and its writer.

The robot presses on a fixed contact point under position control: at each contact posture the TCP is stepped
vertically below the contact and, once a step has settled, the motor-side joint positions (the encoders before
the joint compliance) and the sensed contact force are recorded. What was recorded goes into one CSV file, a row a
sample, a column a quantity, its unit in brackets in the header (the table's form: ``log_table``):

| column | unit | what |
|---|---|---|
| ``posture`` | (integer) | the contact posture a row belongs to (eq. 22 needs two or more) |
| ``step`` | (integer) | the step within the posture; its rows (the settled window) are averaged |
| ``time`` | s | when the row was taken (read for order only) |
| ``q1`` ... ``q6`` | rad or deg | motor-side joint positions: motor angle over gear ratio, before the joint springs |
| ``f_x``, ``f_y``, ``f_z`` | N or kN | the contact's force on the TCP, in the robot's base frame B |

A posture needs ``MIN_STEPS`` steps (eq. 18 fits a line through them); the posture's Jacobian is taken at its last
row (the deepest step's end). A missing column, a unit that does not parse, a posture with too few steps, a row with
an empty or non-finite value: each is refused by ``LogError`` naming the row (the file's line) or the column.
``WritePressingLog`` writes a simulated pressing in this schema (``basesense identify-compliance`` leaves one in
``pressing_log.csv``), which is how the round trip is tested.

Examples:
    >>> import numpy as np
    >>> from basesense.diagrams.studies.pressing_log import PressingStep
    >>> step = PressingStep(step=0, time=np.zeros(2), q=np.zeros((2, 6)), f_B=np.array([[0, 0, 10.0], [0, 0, 12.0]]))
    >>> step.mean_force().tolist()
    [0.0, 0.0, 11.0]
"""

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from basesense.diagrams.studies.log_table import LogError, LogTable

#: Steps a posture needs: eq. 18 fits two unknowns, the contact height and the compliance; the third step leaves
#: a residual (``IdentifyContactCompliance`` refuses fewer).
MIN_STEPS = 3
#: Postures a log needs: eq. 22 separates the joints from the environment through different Jacobians.
MIN_POSTURES = 2
_KIND = {
    **{f"q{i}": "angle" for i in range(1, 7)},
    **{f"f_{a}": "force" for a in "xyz"},
    "time": "time",
}
_NUMERIC = ["time", *(f"q{i}" for i in range(1, 7)), "f_x", "f_y", "f_z"]


@dataclass
class PressingStep:
    """One settled step's samples.

    Attributes:
        step: Its number in the log.
        time: Sample times [s] (n).
        q: Motor-side joint positions [rad] (n x 6).
        f_B: The contact's force on the TCP [N] (n x 3), base frame B.
        line: The file's line of its first row (0 for a simulated step).
    """

    step: int
    time: np.ndarray
    q: np.ndarray
    f_B: np.ndarray
    line: int = 0

    def mean_force(self) -> np.ndarray:
        """The step's mean force [N] (B, 3)."""
        return self.f_B.mean(axis=0)


@dataclass
class PressingPosture:
    """One contact posture's steps, in the order recorded.

    Attributes:
        posture: Its number in the log.
        steps: Its steps.
    """

    posture: int
    steps: list[PressingStep]

    def held_q(self) -> np.ndarray:
        """Motor-side joint positions at the posture's last sample [rad] (6): where its Jacobian is taken."""
        return self.steps[-1].q[-1]


def ReadPressingLog(path: str | Path) -> list[PressingPosture]:
    """Reads and checks a pressing log (module docstring): its postures, in the file's order of first appearance.

    Raises:
        LogError: naming the column, or the row (the file's line number), that breaks the schema.
    """
    table = LogTable(path, _KIND)
    table.require(["posture", "step", *_NUMERIC])
    order, rows = [], {}
    for row in table.rows(_NUMERIC, integers=("posture", "step")):
        key = (row.labels["posture"], row.labels["step"])
        if key not in rows:
            order.append(key)
            rows[key] = []
        rows[key].append(row)
    postures = {}
    for posture, step in order:
        r = rows[(posture, step)]
        postures.setdefault(posture, []).append(
            PressingStep(
                step=step,
                time=np.array([x.values["time"] for x in r]),
                q=np.array([[x.values[f"q{i}"] for i in range(1, 7)] for x in r]),
                f_B=np.array([[x.values[f"f_{a}"] for a in "xyz"] for x in r]),
                line=r[0].line,
            )
        )
    for posture, steps in postures.items():
        if len(steps) < MIN_STEPS:
            raise LogError(
                f"{path}: posture {posture} (row {steps[0].line}) has {len(steps)} step(s); eq. 18 needs {MIN_STEPS}"
            )
    if len(postures) < MIN_POSTURES:
        raise LogError(
            f"{path}: {len(postures)} posture(s) in column 'posture'; eq. 22 needs {MIN_POSTURES} to separate the "
            "joints from the environment"
        )
    return [PressingPosture(posture, steps) for posture, steps in postures.items()]


def WritePressingLog(path: str | Path, postures: list[PressingPosture]) -> Path:
    """Writes ``postures`` in the schema, every number as Python's shortest exact repr (a round trip is exact)."""
    header = ["posture", "step", "time [s]", *(f"q{i} [rad]" for i in range(1, 7)), "f_x [N]", "f_y [N]", "f_z [N]"]
    path = Path(path)
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        for p in postures:
            for s in p.steps:
                for t, q, force in zip(s.time, s.q, s.f_B, strict=True):
                    numbers = [t, *q, *force]
                    writer.writerow([p.posture, s.step, *(repr(float(x)) for x in numbers)])
    return path
