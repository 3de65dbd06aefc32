"""Strict JSON for every file the library writes (metrics.json, linearization.json, a study's tables).

Python's ``json`` writes ``NaN`` and ``Infinity``, which strict parsers (JavaScript's ``JSON.parse``, ``jq``, most
languages' standard readers) refuse. Here a non-finite number is written as ``null`` (a margin that is infinite, a
metric a task does not have), numpy scalars and arrays as plain numbers and lists, and anything else JSON cannot
hold is an error, not a silent ``str``.

Examples:
    >>> import numpy as np
    >>> from basesense.diagrams.analysis.json_output import StrictJson
    >>> StrictJson({"margin": float("inf"), "rms": np.float64(0.5), "modes": np.array([1.0, float("nan")])})
    '{"margin": null, "rms": 0.5, "modes": [1.0, null]}'
"""

import json
import math

import numpy as np


def _finite(value):
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, np.ndarray):
        return _finite(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def StrictJson(data, indent: int | None = None) -> str:
    """``data`` as strict JSON text: non-finite floats as null, numpy values as plain ones.

    Raises:
        TypeError: a value JSON cannot hold (an object that is not a number, string, list or mapping).
    """
    return json.dumps(_finite(data), indent=indent, allow_nan=False)
