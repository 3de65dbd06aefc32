"""A recorded log as a CSV table: a row a sample, a column a quantity, its unit in brackets in the header.

The measured-data schemas (``calibration_log``, ``pressing_log``) are tables of this form: a header of cells
``name [unit]`` (label columns such as ``pose`` carry no unit), then one row per sample. ``LogTable`` reads one,
converts every number to SI by its column's unit, and refuses what breaks the form with a ``LogError`` naming the
file and the column, or the row (the file's line number): a file that is not text or is empty, a header cell that
is not ``name [unit]``, a unit that does not parse, a required column missing, a row of the wrong length, a label
that is not an integer or not one of its choices, a number that is empty, not a number or not finite.

Examples:
    >>> from basesense.diagrams.studies.log_table import ParseHeader
    >>> ParseHeader("q2 [deg]")
    ('q2', 'deg')
"""

import csv
import math
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from basesense.plants.validation import ConfigError

#: Each quantity's accepted units and their factor to SI.
UNITS = {
    "angle": {"rad": 1.0, "deg": math.pi / 180.0},
    "voltage": {"V": 1.0, "mV": 1e-3},
    "force": {"N": 1.0, "kN": 1e3},
    "torque": {"N·m": 1.0, "N*m": 1.0, "Nm": 1.0},
    "current": {"A": 1.0},
    "torque_constant": {"N·m/A": 1.0, "N*m/A": 1.0, "Nm/A": 1.0},
    "mass": {"kg": 1.0},
    "time": {"s": 1.0},
    "ratio": {"-": 1.0, "": 1.0},
}


class LogError(ConfigError):
    """A log that does not follow its schema; the message names the file, and the row or the column."""


def CheckLog(field: str, read) -> None:
    """Raises ConfigError naming ``field`` (the config's path of the log) if ``read()`` finds the log out of its
    schema (a ``LogError``), or the path empty."""
    try:
        read()
    except LogError as e:
        raise ConfigError(f"{field}: {e}", field=field) from None


def ParseHeader(cell: str) -> tuple[str, str]:
    """(name, unit) of a header cell ``name [unit]``; the unit is ``""`` where the cell has none.

    Raises:
        ValueError: the cell is not ``name [unit]`` or ``name``.
    """
    m = re.fullmatch(r"\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[([^\]]*)\])?\s*", cell)
    if m is None:
        raise ValueError(cell)
    return m.group(1), (m.group(2) or "").strip()


@dataclass(frozen=True)
class LogRow:
    """One row of a log.

    Attributes:
        line: Its line in the file (the header is line 1).
        labels: The label columns' values (integers, or text from their choices).
        values: The numeric columns' values in SI units.
    """

    line: int
    labels: dict
    values: dict


class LogTable:
    """A log file's header, read and checked against the quantities its schema knows.

    Args:
        path: The CSV file.
        kinds: Each numeric column's quantity (a key of ``UNITS``); a column of another name is read as a label
            or left unread.
    """

    def __init__(self, path: str | Path, kinds: dict[str, str]):
        self.path = Path(path)
        try:
            text = self.path.read_text()
        except (OSError, UnicodeDecodeError) as e:
            raise LogError(f"cannot read {self.path} as text ({e.__class__.__name__})") from None
        self._reader = csv.reader(text.splitlines())
        header = next(self._reader, None)
        if not header:
            raise LogError(f"{self.path} is empty")
        self._width = len(header)
        self._columns = {}
        for index, cell in enumerate(header):
            try:
                name, unit = ParseHeader(cell)
            except ValueError:
                raise LogError(f"{self.path}: column {index + 1} '{cell}' is not 'name [unit]'") from None
            kind = kinds.get(name)
            if kind is not None and unit not in UNITS[kind]:
                accepted = ", ".join(u for u in UNITS[kind] if u) or "none"
                raise LogError(f"{self.path}: column '{name}': unit '{unit}' does not parse (accepted: {accepted})")
            self._columns[name] = (index, UNITS[kind][unit] if kind else None)

    def has(self, name: str) -> bool:
        """Whether the header holds a column ``name``."""
        return name in self._columns

    def require(self, names: list[str], hints: dict[str, str] | None = None) -> None:
        """Refuses the log if a column of ``names`` is missing (``hints``: a note per column, e.g. its alternative)."""
        for name in names:
            if name not in self._columns:
                raise LogError(f"{self.path}: column '{name}' is missing{(hints or {}).get(name, '')}")

    def rows(self, numeric: list[str], integers: tuple = (), choices: dict | None = None) -> Iterator[LogRow]:
        """The rows under the header, blank lines skipped: ``integers`` and ``choices`` ({column: allowed values})
        as labels, ``numeric`` converted to SI; every column must have been ``require``-d.

        Raises:
            LogError: a row of the wrong length, a label not an integer or not allowed, a number not finite.
        """
        choices = choices or {}
        found = False
        for line, row in enumerate(self._reader, start=2):
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != self._width:
                raise LogError(f"{self.path}: row {line} has {len(row)} fields where the header has {self._width}")
            labels = {}
            for name in integers:
                text = row[self._columns[name][0]].strip()
                try:
                    labels[name] = int(text)
                except ValueError:
                    raise LogError(f"{self.path}: row {line}, column '{name}': '{text}' is not an integer") from None
            for name, allowed in choices.items():
                text = row[self._columns[name][0]].strip()
                if text not in allowed:
                    raise LogError(
                        f"{self.path}: row {line}, column '{name}': '{text}' is not one of {', '.join(allowed)}"
                    )
                labels[name] = text
            values = {}
            for name in numeric:
                index, factor = self._columns[name]
                try:
                    value = float(row[index])
                except ValueError:
                    value = float("nan")
                if not math.isfinite(value):
                    raise LogError(f"{self.path}: row {line}, column '{name}': '{row[index]}' is not a finite number")
                values[name] = value * factor
            found = True
            yield LogRow(line, labels, values)
        if not found:
            raise LogError(f"{self.path}: no rows under the header")
