"""Setting one field of a scenario config by its dotted path: ``station.tool.mass=3.0`` (``--set``).

This edits a config object in place; a config travels between processes and into sweeps
as YAML (``registry.DumpConfig`` / ``registry.LoadConfig``, Drake's ``yaml_dump_typed`` /
``yaml_load_typed``), never re-serialized field by field.

The value is read as YAML (``1e-3``, ``true``, ``[0, 0.5, 0, 0, 0, 0]``); a list element
is addressed as ``station.q0[1]=0.5``. The type must match the field's current value
(an int is accepted for a float). Errors name the path.

Example:
    >>> from basesense.diagrams.scenarios.static import StaticScenario
    >>> from basesense.diagrams.analysis.config_overrides import ApplyOverride
    >>> s = StaticScenario()
    >>> ApplyOverride(s, "station.tool.mass=3")
    >>> s.station.tool.mass
    3.0
"""

import dataclasses
import re
import types
import typing

import yaml

from basesense.plants.validation import ConfigError

_LEAF = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?$")


def ReadValue(key: str, text: str):
    """Reads ``text`` as YAML; ConfigError naming ``key`` if it cannot."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        raise ConfigError(f"{key}: cannot read value '{text}'") from None


def _coerce(key: str, old, value):
    if isinstance(old, bool) or isinstance(value, bool):
        if isinstance(old, bool) and isinstance(value, bool):
            return value
        raise ConfigError(f"{key}: expected {type(old).__name__}, got {value!r}")
    if isinstance(old, float) and isinstance(value, int):
        return float(value)
    if isinstance(old, float) and isinstance(value, str):
        try:  # YAML 1.1 reads 5e-8 (no dot) as a string
            return float(value)
        except ValueError:
            pass
    if isinstance(old, list) and isinstance(value, list):
        try:
            return [float(v) for v in value]
        except (TypeError, ValueError):
            raise ConfigError(f"{key}: expected a list of numbers, got {value!r}") from None
    if old is not None and not isinstance(value, type(old)):
        raise ConfigError(f"{key}: expected {type(old).__name__}, got {value!r}")
    return value


def _union_args(cls, leaf: str) -> tuple:
    hint = typing.get_type_hints(cls).get(leaf)
    union = isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union
    return typing.get_args(hint) if union else ()


def _optional(cls, leaf: str) -> bool:
    return type(None) in _union_args(cls, leaf)


def _default_of(cls, leaf: str):
    """A value of the non-None type an optional field is annotated with (to coerce to it), else None."""
    kinds = [a for a in _union_args(cls, leaf) if a is not type(None)]
    return kinds[0]() if len(kinds) == 1 and kinds[0] in (float, int, str, bool) else None


def SetField(obj, key: str, value) -> None:
    """Sets the field at dotted path ``key`` (``a.b``, ``a.b[2]``) of dataclass ``obj``."""
    target = obj
    parts = key.split(".")
    for part in parts[:-1]:
        if not dataclasses.is_dataclass(target) or part not in {f.name for f in dataclasses.fields(target)}:
            raise ConfigError(f"{key}: no field '{part}'")
        target = getattr(target, part)
    m = _LEAF.match(parts[-1])
    if m is None or not dataclasses.is_dataclass(target):
        raise ConfigError(f"{key}: no field '{parts[-1]}'")
    leaf, index = m.group(1), m.group(2)
    if leaf not in {f.name for f in dataclasses.fields(target)}:
        raise ConfigError(f"{key}: no field '{leaf}'")
    old = getattr(target, leaf)
    if index is None:
        if value is None and _optional(type(target), leaf):
            setattr(target, leaf, None)
            return
        if old is None:  # an optional field (``float | None``) now None: its annotation says the type
            old = _default_of(type(target), leaf)
        setattr(target, leaf, _coerce(key, old, value))
        return
    if not isinstance(old, list):
        raise ConfigError(f"{key}: '{leaf}' is not a list")
    i = int(index)
    if i >= len(old):
        raise ConfigError(f"{key}: index {i} outside '{leaf}' of length {len(old)} (set the whole list first)")
    old[i] = _coerce(key, float(old[i]), value)


def ApplyOverrides(obj, assignments) -> None:
    """Applies each ``key=value`` of ``assignments`` (a list, or None) in order."""
    for assignment in assignments or []:
        ApplyOverride(obj, assignment)


def ApplyOverride(obj, assignment: str) -> None:
    """Applies one ``key=value`` assignment to dataclass ``obj`` (see the module docstring)."""
    if "=" not in assignment:
        raise ConfigError(f"{assignment}: expected key=value")
    key, text = assignment.split("=", 1)
    SetField(obj, key.strip(), ReadValue(key, text))
