"""Checks shared by every config's ``validate()``: each error names the field.

Examples:
    >>> from basesense.plants.validation import check_vector
    >>> check_vector("friction.viscous", [1.0, 2.0], size=2, nonnegative=True)
    array([1., 2.])
"""

from __future__ import annotations

import re
from contextlib import contextmanager

import numpy as np

#: A config field's dotted path as messages start with it: ``station.mount.cell_stiffness``, ``q0[2]``.
_FIELD_PATH = re.compile(r"^([A-Za-z_][\w]*(?:\[\d+\])?(?:\.[A-Za-z_][\w]*(?:\[\d+\])?)*): ")


class ConfigError(ValueError):
    """Bad configuration; the message starts with the offending field's dotted path.

    Attributes:
        field: That path (``station.mount.cell_stiffness``), or None when the error names no single field. A
            command line maps it to its option (``basesense.diagrams.cli``) without reading the message.
        reason: The message after the path.

    Examples:
        >>> e = ConfigError("station.tool.mass: must be >= 0, got -1.0")
        >>> e.field, e.reason
        ('station.tool.mass', 'must be >= 0, got -1.0')
    """

    def __init__(self, message: str, *, field: str | None = None):
        super().__init__(message)
        if field is None:
            match = _FIELD_PATH.match(message)
            field = match.group(1) if match else None
        self.field = field
        self.reason = message[len(field) + 2 :] if field is not None and message.startswith(field + ": ") else message


def show(value) -> str:
    """``value`` as a message shows it: plain numbers (``1.5``, ``nan``, ``[1.0, 2.0]``), never ``np.float64(…)``."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, list | tuple):
        return "[" + ", ".join(show(v) for v in value) + "]"
    if isinstance(value, np.generic):
        value = value.item()
    return repr(value)


@contextmanager
def field_prefix(prefix: str):
    """Prepends ``prefix`` (a parent's field, e.g. ``"station."``) to the field a nested ``validate()`` names,
    so a message gives the full dotted path (``station.tool.mass: ...``).

    Examples:
        >>> with field_prefix("station."):  # doctest: +SKIP
        ...     station.validate()
    """
    try:
        yield
    except ConfigError as e:
        message = str(e)
        if message.startswith(prefix):
            raise
        raise ConfigError(prefix + message, field=None if e.field is None else prefix + e.field) from None


def check_scalar(field: str, value, *, positive: bool = False, nonnegative: bool = False) -> float:
    """Returns ``value`` as float after checking it is finite (and its sign).

    Raises:
        ConfigError: naming ``field``.
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{field}: expected a number, got {show(value)}") from None
    if not np.isfinite(x):
        raise ConfigError(f"{field}: must be finite, got {show(x)}")
    if positive and not x > 0:
        raise ConfigError(f"{field}: must be > 0, got {x}")
    if nonnegative and x < 0:
        raise ConfigError(f"{field}: must be >= 0, got {x}")
    return x


#: The longest simulated horizon a scenario accepts [s]: every loop here runs at 250 Hz to 5 kHz, so an hour simulated
#: takes hours of wall time; the longest run of the papers is the Titan II's circle, one turn in 361 s.
MAX_SIMULATED_TIME = 3600.0


def check_duration(field: str, value) -> float:
    """Returns ``value`` [s] as float after checking it is a finite positive time no longer than
    ``MAX_SIMULATED_TIME``.

    Raises:
        ConfigError: naming ``field``.
    """
    t = check_scalar(field, value, positive=True)
    if t > MAX_SIMULATED_TIME:
        raise ConfigError(
            f"{field}: {show(t)} s is longer than {MAX_SIMULATED_TIME:g} s of simulated time (the loops run at kHz "
            "rates: an hour simulated takes hours to run)"
        )
    return t


def check_vector(field: str, value, *, size: int, positive: bool = False, nonnegative: bool = False) -> np.ndarray:
    """Returns ``value`` as a float array after checking size, finiteness and sign.

    Raises:
        ConfigError: naming ``field``.
    """
    try:
        x = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ConfigError(f"{field}: expected {size} numbers, got {show(value)}") from None
    if x.size != size:
        raise ConfigError(f"{field}: expected {size} numbers, got {x.size}")
    if not np.all(np.isfinite(x)):
        raise ConfigError(f"{field}: must be finite, got {show(x)}")
    if positive and not np.all(x > 0):
        raise ConfigError(f"{field}: every entry must be > 0, got {show(x)}")
    if nonnegative and not np.all(x >= 0):
        raise ConfigError(f"{field}: every entry must be >= 0, got {show(x)}")
    return x


def check_choice(field: str, value: str, choices) -> str:
    """Checks ``value`` is one of ``choices``.

    Raises:
        ConfigError: naming ``field`` and the allowed values.
    """
    if value not in choices:
        raise ConfigError(f"{field}: {show(value)} is not one of {', '.join(map(str, choices))}")
    return value


def resolve_kind(field: str, value, alternatives: tuple):
    """The typed variant's alternative for ``value``: an instance of one of ``alternatives`` (returned as is; with
    ``type(None)`` among them, None too) or a kind's name (the alternative whose ``KIND`` it is, at its defaults).

    Raises:
        ConfigError: naming ``field`` and the known kinds.
    """
    if isinstance(value, alternatives):
        return value
    kinds = [a for a in alternatives if hasattr(a, "KIND")]  # type(None) among them: None is a value
    if isinstance(value, str):
        for alternative in kinds:
            if alternative.KIND == value:
                return alternative()
    shown = value if isinstance(value, str) else type(value).__name__
    raise ConfigError(f"{field}: {shown!r} is not one of {', '.join(a.KIND for a in kinds)}")


class KindShorthand:
    """Mixin of a config dataclass whose typed-variant fields take a kind's name as shorthand.

    ``KIND_FIELDS`` (a ClassVar) maps each such field to its alternatives. Assigning a name stores that
    alternative at its defaults (``resolve_kind``), or keeps the config held now when it is of that kind already
    (selecting a kind keeps its settings); assigning a config of an alternative stores it as is.

    Examples:
        >>> from basesense.plants.station import StationConfig
        >>> st = StationConfig(mount="load_cells")
        >>> st.mount.cell_depth = 0.07
        >>> st.mount = "load_cells"
        >>> st.mount.cell_depth
        0.07
    """

    KIND_FIELDS: dict = {}

    def __setattr__(self, name, value):
        alternatives = self.KIND_FIELDS.get(name)
        if alternatives is not None:
            current = self.__dict__.get(name)
            if not (isinstance(value, str) and getattr(current, "KIND", None) == value):
                current = resolve_kind(name, value, alternatives)
            value = current
        super().__setattr__(name, value)
