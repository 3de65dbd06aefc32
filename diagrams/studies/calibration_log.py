"""A user's own recorded calibration data: the log's schema, its reader, and the identification on it
(Gattringer et al. 2021 §4, eqs. 15-17, on the TX90L as the paper's).

A robot on its base sensor is held at poses (the paper's grid: joint 1 in a few positions, joint 2 swept, each
pose approached from both sides so that joint friction cancels), with and without known payloads. What was
recorded goes into one CSV file, a row a sample (or a window's mean), a column a quantity, its unit in brackets
in the header:

| column | unit | what |
|---|---|---|
| ``pose`` | (integer) | the held pose a row belongs to; its rows are averaged |
| ``set`` | (text) | ``calibration`` (identifies the sensor) or ``validation`` (held out, checked against the model) |
| ``time`` | s | when the row was taken (read for order only) |
| ``q1`` ... ``q6`` | rad or deg | joint positions |
| ``payload`` | kg | the known payload at the tool |
| ``gear_ratio_2`` | - | joint 2's gear ratio (joint torque = ratio x motor torque) |
| ``motor_torque_2`` | N·m | joint 2's motor torque, motor side (or ``motor_current_2`` [A], ``torque_constant_2``) |
| ``u1`` ... ``u3`` (cells), ``u1`` ... ``u4`` (plate) | V or mV | the bridge voltages |

A calibration pose needs at least ``MIN_CALIBRATION_ROWS`` rows (both approaches), a validation pose one. A
missing column, a unit that does not parse, a pose with too few rows, a row with an empty or non-finite value:
each is refused by ``LogError`` naming the row (the file's line) or the column (the table's form: ``log_table``).
A log with ``motor_current_2`` [A] gives ``torque_constant_2`` [N·m/A] beside it.
``WriteCalibrationLog`` writes a simulated calibration's measurements in this schema (``basesense calibrate``
leaves one in ``calibration_log.csv``), which is how the round trip is tested.

Examples:
    >>> from basesense.diagrams.studies.calibration_log import BRIDGE_CHANNELS
    >>> BRIDGE_CHANNELS["spoke_plate"]  # the plate's log carries u1 ... u4
    4
"""

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from basesense.diagrams.studies.log_table import LogError, LogTable

#: Rows a calibration pose needs: one from each side (the paper approaches each pose twice against friction).
MIN_CALIBRATION_ROWS = 2
SETS = ("calibration", "validation")
#: The bridge voltages each calibrated sensor's log carries (u1 ... un).
BRIDGE_CHANNELS = {"load_cells": 3, "spoke_plate": 4}
_KIND = {
    **{f"q{i}": "angle" for i in range(1, 7)},
    **{f"u{i}": "voltage" for i in range(1, 5)},
    "motor_torque_2": "torque",
    "motor_current_2": "current",
    "torque_constant_2": "torque_constant",
    "payload": "mass",
    "time": "time",
    "gear_ratio_2": "ratio",
}


@dataclass
class CalibrationLog:
    """A log's poses, each the mean of its rows, in SI units.

    Attributes:
        poses: The pose numbers, in the file's order of first appearance.
        sets: ``calibration`` or ``validation`` per pose.
        q: Joint positions [rad] (poses x 6).
        payload: [kg] per pose.
        joint2_torque: Joint 2's joint-side torque, gear ratio x motor torque [N·m] per pose.
        u: Bridge voltages [V] (poses x 3 or 4).
        rows: Rows averaged per pose.
    """

    poses: list
    sets: list
    q: np.ndarray
    payload: np.ndarray
    joint2_torque: np.ndarray
    u: np.ndarray
    rows: list

    def select(self, which: str) -> dict:
        """The poses of one set: {"q1" [rad], "tau2" [N·m], "payload" [kg], "u" [V]} (arrays)."""
        k = np.array([s == which for s in self.sets])
        return {"q1": self.q[k, 0], "tau2": self.joint2_torque[k], "payload": self.payload[k], "u": self.u[k]}


def ReadCalibrationLog(path: str | Path, sensor: str) -> CalibrationLog:
    """Reads and checks a log (module docstring) for ``sensor`` (``load_cells``: u1-u3; ``spoke_plate``: u1-u4).

    Raises:
        LogError: naming the column, or the row (the file's line number), that breaks the schema.
    """
    n_u = BRIDGE_CHANNELS.get(sensor)
    if n_u is None:
        raise LogError(f"sensor: '{sensor}' has no calibration from a log ({', '.join(BRIDGE_CHANNELS)})")
    table = LogTable(path, _KIND)
    torque = ["motor_torque_2"] if table.has("motor_torque_2") else ["motor_current_2", "torque_constant_2"]
    needed = ["pose", "set", "time", *(f"q{i}" for i in range(1, 7)), "payload", "gear_ratio_2", *torque]
    needed += [f"u{i}" for i in range(1, n_u + 1)]
    hint = " (or motor_torque_2)"
    table.require(needed, hints={"motor_current_2": hint, "torque_constant_2": hint})
    numeric = [n for n in needed if n not in ("pose", "set")]
    order, by_pose = [], {}
    for row in table.rows(numeric, integers=("pose",), choices={"set": SETS}):
        pose, which, line = row.labels["pose"], row.labels["set"], row.line
        if pose not in by_pose:
            order.append(pose)
            by_pose[pose] = {"set": which, "line": line, "rows": []}
        elif by_pose[pose]["set"] != which:
            raise LogError(
                f"{path}: row {line}: pose {pose} is in set '{which}' here and '{by_pose[pose]['set']}' at row "
                f"{by_pose[pose]['line']}"
            )
        by_pose[pose]["rows"].append(row.values)
    for pose in order:
        entry = by_pose[pose]
        least = MIN_CALIBRATION_ROWS if entry["set"] == "calibration" else 1
        if len(entry["rows"]) < least:
            raise LogError(
                f"{path}: pose {pose} (row {entry['line']}) has {len(entry['rows'])} row(s); a calibration pose needs "
                f"{MIN_CALIBRATION_ROWS}, one from each side"
            )

    def mean(pose, name):
        return float(np.mean([r[name] for r in by_pose[pose]["rows"]]))

    def torque_of(r):
        motor = r["motor_torque_2"] if "motor_torque_2" in r else r["motor_current_2"] * r["torque_constant_2"]
        return r["gear_ratio_2"] * motor

    return CalibrationLog(
        poses=order,
        sets=[by_pose[p]["set"] for p in order],
        q=np.array([[mean(p, f"q{i}") for i in range(1, 7)] for p in order]),
        payload=np.array([mean(p, "payload") for p in order]),
        joint2_torque=np.array([float(np.mean([torque_of(r) for r in by_pose[p]["rows"]])) for p in order]),
        u=np.array([[mean(p, f"u{i}") for i in range(1, n_u + 1)] for p in order]),
        rows=[len(by_pose[p]["rows"]) for p in order],
    )


def WriteCalibrationLog(path: str | Path, entries: list[dict], sensor: str, gear_ratio_2: float) -> Path:
    """Writes poses in the schema: ``entries`` of {"pose", "set", "rows": [{"time", "q" (6) [rad], "payload" [kg],
    "motor_torque_2" [N·m, motor side], "u" [V]}]}, every number as Python's shortest exact repr."""
    n_u = BRIDGE_CHANNELS[sensor]
    header = ["pose", "set", "time [s]", *(f"q{i} [rad]" for i in range(1, 7)), "payload [kg]", "gear_ratio_2 [-]"]
    header += ["motor_torque_2 [N·m]", *(f"u{i} [V]" for i in range(1, n_u + 1))]
    path = Path(path)
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        for e in entries:
            for r in e["rows"]:
                writer.writerow(
                    [e["pose"], e["set"], repr(float(r["time"])), *(repr(float(x)) for x in r["q"])]
                    + [repr(float(r["payload"])), repr(float(gear_ratio_2)), repr(float(r["motor_torque_2"]))]
                    + [repr(float(x)) for x in r["u"][:n_u]]
                )
    return path
