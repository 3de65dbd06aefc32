"""Checks shared by every config's ``validate()``: each error names the field.

Example:
    >>> from basesense.plants.validation import check_vector
    >>> check_vector("friction.viscous", [1.0, 2.0], size=2, nonnegative=True)
    array([1., 2.])
"""

from __future__ import annotations

import numpy as np


class ConfigError(ValueError):
    """Bad configuration; the message starts with the offending field's name."""


def check_scalar(
    field: str, value, *, positive: bool = False, nonnegative: bool = False
) -> float:
    """Returns ``value`` as float after checking it is finite (and its sign).

    Raises:
        ConfigError: naming ``field``.
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{field}: expected a number, got {value!r}") from None
    if not np.isfinite(x):
        raise ConfigError(f"{field}: must be finite, got {value!r}")
    if positive and not x > 0:
        raise ConfigError(f"{field}: must be > 0, got {x}")
    if nonnegative and x < 0:
        raise ConfigError(f"{field}: must be >= 0, got {x}")
    return x


def check_vector(
    field: str, value, *, size: int, positive: bool = False, nonnegative: bool = False
) -> np.ndarray:
    """Returns ``value`` as a float array after checking size, finiteness and sign.

    Raises:
        ConfigError: naming ``field``.
    """
    try:
        x = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ConfigError(f"{field}: expected {size} numbers, got {value!r}") from None
    if x.size != size:
        raise ConfigError(f"{field}: expected {size} numbers, got {x.size}")
    if not np.all(np.isfinite(x)):
        raise ConfigError(f"{field}: must be finite, got {list(x)}")
    if positive and not np.all(x > 0):
        raise ConfigError(f"{field}: every entry must be > 0, got {list(x)}")
    if nonnegative and not np.all(x >= 0):
        raise ConfigError(f"{field}: every entry must be >= 0, got {list(x)}")
    return x


def check_choice(field: str, value: str, choices) -> str:
    """Checks ``value`` is one of ``choices``.

    Raises:
        ConfigError: naming ``field`` and the allowed values.
    """
    if value not in choices:
        raise ConfigError(f"{field}: '{value}' is not one of {', '.join(choices)}")
    return value
