"""Scenario configs as Drake's typed YAML: load on defaults, dump the minimal diff, set one field by path.

A config is a plain dataclass. It travels between processes, into sweeps and through files as
YAML, never field by field: ``DumpConfig(config)`` is Drake's ``yaml_dump_typed(config,
defaults=type(config)())`` (what differs from the defaults), ``LoadConfig(type, yaml)`` is
``yaml_load_typed(..., defaults=...)`` after a check that names the dotted path of an unknown
field or a value of the wrong kind (Drake's loader refuses both, but does not say where).
``SetField(config, "station.tool.mass", 3.0)`` and ``ApplyOverride(config, "station.tool.mass=3")``
(the command line's ``--set``) go through the same loader; only a list element
(``station.q0[1]=0.5``) is set directly. Values on the command line are read as YAML (``1e-3``,
``true``, ``[0, 0.5, 0, 0, 0, 0]``, ``null`` for an optional field).

Examples:
    >>> from basesense.diagrams.scenarios.static import StaticScenario
    >>> from basesense.diagrams.analysis.configs import ApplyOverride, DumpConfig, LoadConfig
    >>> s = StaticScenario()
    >>> ApplyOverride(s, "station.tool.mass=3")
    >>> s.station.tool.mass
    3.0
    >>> print(DumpConfig(s), end="")
    station:
      tool:
        mass: 3.0
    >>> LoadConfig(StaticScenario, DumpConfig(s)) == s
    True
"""

import copy
import dataclasses
import re
import types
import typing
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from basesense.plants.validation import ConfigError

_LEAF = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?$")


def ChangedFields(config, defaults, prefix: str = "") -> list[str]:
    """The dotted paths where the dataclass ``config`` differs from ``defaults`` (of its type), nested dataclasses
    compared field by field, in declaration order."""
    changed = []
    for f in dataclasses.fields(config):
        mine, theirs = getattr(config, f.name), getattr(defaults, f.name)
        path = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(mine) and type(mine) is type(theirs):
            changed += ChangedFields(mine, theirs, path + ".")
        elif mine != theirs:
            changed.append(path)
    return changed


def DumpConfig(config) -> str:
    """The YAML of ``config``'s fields that differ from its type's defaults (``yaml_dump_typed``), every typed
    variant written with its tag (Drake leaves the first alternative's out, which ``LoadConfig`` would read as
    "the variant held now")."""
    defaults, held = type(config)(), []
    _fill_none_defaults(config, defaults, held)
    text = yaml_dump_typed(config, defaults=defaults)
    data = ReadYamlDocument(text) or {}
    for path in held:  # a dataclass held where the default is None: written even when at its own defaults
        node = data
        for key in path[:-1]:
            node = node.setdefault(key, {})
        node.setdefault(path[-1], {})
    variants = []
    tagged = _tag_variants(config, data, variants)
    if not variants and not held:
        return text  # no variant in the diff: Drake's text as it is
    return yaml.dump(tagged, Dumper=_TagKeepingDumper, sort_keys=False, default_flow_style=None)


def _fill_none_defaults(config, defaults, held: list, prefix: tuple = ()) -> None:
    """Gives ``defaults`` (``config``'s type's defaults) the defaults of the dataclass ``config`` holds wherever its
    own default is None (Drake's ``yaml_dump_typed`` cannot subtract a mapping from a None), recording each such
    field's path in ``held``; recursively."""
    for f in dataclasses.fields(config):
        value, default = getattr(config, f.name), getattr(defaults, f.name)
        if dataclasses.is_dataclass(value) and default is None:
            setattr(defaults, f.name, type(value)())
            held.append((*prefix, f.name))
        elif dataclasses.is_dataclass(value) and type(value) is type(default):
            _fill_none_defaults(value, default, held, (*prefix, f.name))


def _tag_variants(config, data, variants: list):
    """``data`` (a dump of ``config``) with each variant's mapping tagged by the type ``config`` holds; the
    variants' keys are appended to ``variants``."""
    if not isinstance(data, dict) or not dataclasses.is_dataclass(config):
        return data
    out = {}
    for key, value in data.items():
        old = getattr(config, key, None)
        if VariantTypes(type(config), key) and isinstance(value, dict):
            variants.append(key)
            value = _Tagged(getattr(value, "tag", "!" + type(old).__name__), _tag_variants(old, dict(value), variants))
        elif dataclasses.is_dataclass(old):
            value = _tag_variants(old, value, variants)
        out[key] = value
    return out


def _check_fields(config, data, prefix: str, where: str) -> None:
    """ConfigError naming the dotted path of the first key of ``data`` that ``config`` has no field for
    (Drake's loader refuses it too, but without saying where)."""
    if not isinstance(data, dict) or not dataclasses.is_dataclass(config):
        return
    names = {f.name for f in dataclasses.fields(config)}
    for key, value in data.items():
        if key not in names:
            raise ConfigError(f"{where}{prefix}{key}: no such field in {type(config).__name__}")
        old = getattr(config, key)
        alternatives = VariantTypes(type(config), key)
        if alternatives and isinstance(value, str):
            VariantByKind(alternatives, value, f"{where}{prefix}{key}")
            continue
        if alternatives and isinstance(value, _Tagged):
            chosen = _alternative(alternatives, value.tag)
            if chosen is None:
                tags = ", ".join("!" + a.__name__ for a in alternatives)
                raise ConfigError(f"{where}{prefix}{key}: tag {value.tag} is not one of {tags}")
            _check_fields(old if isinstance(old, chosen) else chosen(), value, f"{prefix}{key}.", where)
            continue
        nested, optional = _NestedTypes(type(config), key)
        if nested and not isinstance(value, dict) and (value is not None or not optional):
            raise ConfigError(
                f"{where}{prefix}{key}: {value!r} where a {' or '.join(t.__name__ for t in nested)} belongs; give a "
                f"mapping of its fields, or set one ({prefix}{key}.FIELD=VALUE)"
            )
        if value is not None and not isinstance(value, dict) and _MappingField(type(config), key):
            raise ConfigError(f"{where}{prefix}{key}: {value!r} where a mapping belongs; give key: value pairs")
        element = _ListOfDataclass(type(config), key)
        if element is not None and isinstance(value, list):
            for i, item in enumerate(value):
                if not isinstance(item, dict):
                    raise ConfigError(
                        f"{where}{prefix}{key}[{i}]: {item!r} where a {element.__name__} belongs; give a mapping of "
                        "its fields"
                    )
        if dataclasses.is_dataclass(old):
            _check_fields(old, value, f"{prefix}{key}.", where)
        elif value is not None and not _same_kind(old, value):
            raise ConfigError(f"{where}{prefix}{key}: expected {type(old).__name__}, got {value!r}")
        elif isinstance(value, list) and _numbers_field(config, key, old):
            for i, v in enumerate(value):
                if not _is_number(v):
                    raise ConfigError(f"{where}{prefix}{key}[{i}]: expected a number, got {v!r}")


def _numbers_field(config, key: str, old) -> bool:
    """Whether field ``key`` of ``config`` holds a list of numbers (its annotation ``list[float]``, or its
    present value a list of numbers)."""
    try:
        hint = typing.get_type_hints(type(config)).get(key)
    except Exception:  # an annotation that does not resolve: judge by the value
        hint = None
    if hint is not None and typing.get_origin(hint) is list:
        return typing.get_args(hint) in ((float,), (int,))
    return isinstance(old, list) and bool(old) and all(_is_number(v) for v in old)


def _is_number(value) -> bool:
    if isinstance(value, bool):
        return False
    if isinstance(value, int | float):
        return True
    try:  # YAML 1.1 (PyYAML) reads 5e-8 as a string; Drake's loader reads it as a float
        float(value)
        return isinstance(value, str)
    except (TypeError, ValueError):
        return False


def _same_kind(old, value) -> bool:
    if old is None:
        return True
    if isinstance(old, bool):
        return isinstance(value, bool)
    if isinstance(old, int | float):
        return _is_number(value)
    if isinstance(old, list | tuple):
        return isinstance(value, list)
    if isinstance(old, str):
        return isinstance(value, str)
    return True


class _Tagged(dict):
    """A YAML mapping with its type tag (``!LoadCellMountConfig {...}``): one alternative of a typed variant."""

    def __init__(self, tag: str, mapping: dict):
        super().__init__(mapping)
        self.tag = tag


class _TagKeepingLoader(yaml.SafeLoader):
    """PyYAML's safe loader that keeps a mapping's ``!Tag`` (Drake's variant tags) instead of refusing it."""


def _construct_tagged(loader, suffix, node):
    if isinstance(node, yaml.MappingNode):
        return _Tagged("!" + suffix, loader.construct_mapping(node, deep=True))
    if isinstance(node, yaml.SequenceNode):
        return loader.construct_sequence(node, deep=True)
    return loader.construct_scalar(node)


_TagKeepingLoader.add_multi_constructor("!", _construct_tagged)


class _TagKeepingDumper(yaml.SafeDumper):
    """Writes a ``_Tagged`` mapping back with its tag."""


_TagKeepingDumper.add_representer(
    _Tagged, lambda dumper, data: dumper.represent_mapping(data.tag, dict(data), flow_style=not data)
)
_TagKeepingDumper.add_representer(
    dict, lambda dumper, data: dumper.represent_mapping("tag:yaml.org,2002:map", data, flow_style=not data)
)


def ReadYamlDocument(text: str):
    """YAML text as plain Python, a typed variant's tagged mapping kept as a dict (``yaml.safe_load`` refuses the
    tags of Drake's variants, ``!LoadCellMountConfig {...}``)."""
    return yaml.load(text, Loader=_TagKeepingLoader)


def WriteYamlDocument(data) -> str:
    """``ReadYamlDocument``'s inverse: plain Python as YAML text, a typed variant's tagged mapping with its tag."""
    return yaml.dump(data, Dumper=_TagKeepingDumper)


def _hint(config_type: type, name: str):
    try:
        return typing.get_type_hints(config_type).get(name)
    except Exception:  # an annotation that does not resolve
        return None


def _NestedTypes(config_type: type, name: str) -> tuple[tuple[type, ...], bool]:
    """(the dataclasses field ``name`` of ``config_type`` may hold: ``X``, ``X | None`` or a typed variant, else ();
    whether it may be None)."""
    hint = _hint(config_type, name)
    if dataclasses.is_dataclass(hint):
        return (hint,), False
    args = typing.get_args(hint) if typing.get_origin(hint) in (typing.Union, types.UnionType) else ()
    kinds = tuple(a for a in args if a is not type(None))
    if kinds and all(dataclasses.is_dataclass(a) for a in kinds):
        return kinds, type(None) in args
    return (), False


def _MappingField(config_type: type, name: str) -> bool:
    """Whether field ``name`` of ``config_type`` is a ``dict`` (or ``dict | None``)."""
    hint = _hint(config_type, name)
    args = typing.get_args(hint) if typing.get_origin(hint) in (typing.Union, types.UnionType) else (hint,)
    return any(typing.get_origin(a) is dict or a is dict for a in args)


def _ListOfDataclass(config_type: type, name: str):
    """The element type of field ``name`` when it is a ``list`` of one dataclass, else None."""
    hint = _hint(config_type, name)
    args = typing.get_args(hint) if typing.get_origin(hint) is list else ()
    return args[0] if len(args) == 1 and dataclasses.is_dataclass(args[0]) else None


def VariantTypes(config_type: type, name: str) -> tuple[type, ...]:
    """The dataclass alternatives of field ``name`` of ``config_type`` when its annotation is a Union of
    dataclasses (a typed variant, chosen in YAML by its tag), else ()."""
    try:
        hint = typing.get_type_hints(config_type).get(name)
    except Exception:  # an annotation that does not resolve: no variant
        return ()
    args = typing.get_args(hint) if typing.get_origin(hint) in (typing.Union, types.UnionType) else ()
    return tuple(a for a in args if dataclasses.is_dataclass(a))


def _alternative(alternatives: tuple[type, ...], tag: str):
    """The alternative a YAML tag (``!LoadCellMountConfig``) names, or None."""
    return next((a for a in alternatives if "!" + a.__name__ == tag), None)


def VariantByKind(alternatives: tuple[type, ...], kind: str, where: str):
    """The alternative whose ``KIND`` is ``kind``, at its defaults (a variant's shorthand, ``mount: load_cells``);
    ConfigError naming ``where`` and the kinds if there is none."""
    for alternative in alternatives:
        if getattr(alternative, "KIND", None) == kind:
            return alternative()
    kinds = [getattr(a, "KIND", a.__name__) for a in alternatives]
    raise ConfigError(f"{where}: {kind!r} is not one of {', '.join(kinds)}")


def _with_variant_tags(config, data, prefix: str):
    """``data`` with every typed variant of ``config`` written as Drake's loader needs it: a kind's name (a
    scalar) becomes that alternative at its defaults, an untagged mapping is taken to modify the variant the
    config holds now; a tagged one stays. Returns the new data."""
    if not isinstance(data, dict) or not dataclasses.is_dataclass(config):
        return data
    out = {}
    for key, value in data.items():
        alternatives = VariantTypes(type(config), key) if key in {f.name for f in dataclasses.fields(config)} else ()
        old = getattr(config, key, None)
        if alternatives and isinstance(value, str):
            value = _Tagged("!" + type(VariantByKind(alternatives, value, prefix + key)).__name__, {})
        elif alternatives and isinstance(value, dict) and not isinstance(value, _Tagged):
            if old is None:
                kinds = ", ".join(getattr(a, "KIND", a.__name__) for a in alternatives)
                raise ConfigError(
                    f"{prefix}{key}: None holds no settings to change; choose one first ({kinds}, or a tag)",
                    field=prefix + key,
                )
            value = _Tagged("!" + type(old).__name__, value)
        if isinstance(value, _Tagged) and alternatives:
            chosen = _alternative(alternatives, value.tag)
            if chosen is not None:
                base = old if isinstance(old, chosen) else chosen()
                value = _Tagged(value.tag, _with_variant_tags(base, dict(value), f"{prefix}{key}."))
        elif dataclasses.is_dataclass(old):
            value = _with_variant_tags(old, value, f"{prefix}{key}.")
        out[key] = value
    return out


def LoadConfig(
    config_type: type, base: str | None = None, filename: str | None = None, *, defaults=None, where: str | None = None
):
    """``config_type`` loaded from YAML text ``base`` or a file on top of ``defaults`` (default: the type's
    defaults); not validated. Bad YAML, unknown keys and wrong types raise ConfigError naming ``where``
    (default: the file, or "config") and the field. A typed variant (a field whose annotation is a Union of
    dataclasses, such as ``station.mount``) takes its kind's name as shorthand (``mount: six_axis``), a tagged
    alternative (``mount: !SixAxisMountConfig {top_mass: 5}``), or an untagged mapping that changes the
    alternative it holds."""
    defaults = copy.deepcopy(defaults) if defaults is not None else config_type()
    if not base and not filename:
        return defaults
    where = where if where is not None else (str(filename) if filename else "config")
    try:
        text = Path(filename).read_bytes().decode("utf-8") if filename else base
        data = yaml.load(text, Loader=_TagKeepingLoader)
        if not isinstance(data, dict):  # a config is a mapping of its fields (an empty file holds none)
            shown = "nothing (an empty document)" if data is None else f"a {_yaml_kind(data)}"
            raise ConfigError(f"{where or 'config'}: holds {shown}; a config is a mapping of its fields (key: value)")
        _check_fields(defaults, data, "", f"{where}: " if where else "")
        if isinstance(data, dict):
            data = _with_variant_tags(defaults, data, f"{where}: " if where else "")
            text = yaml.dump(data, Dumper=_TagKeepingDumper)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        at = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        raise ConfigError(f"{where or 'config'}: not valid YAML{at}: {getattr(e, 'problem', None) or e}") from None
    except OSError as e:
        raise ConfigError(f"{where or 'config'}: cannot read ({e.strerror})") from None
    except UnicodeDecodeError as e:
        raise ConfigError(f"{where or 'config'}: not a text file (byte {e.start} is not UTF-8); give YAML") from None
    try:
        return yaml_load_typed(schema=config_type, data=text, defaults=defaults)
    except (RuntimeError, ValueError, TypeError) as e:  # what the check above lets through (list elements)
        raise ConfigError(f"{where or 'config'}: {str(e).splitlines()[0]}") from None


def _yaml_kind(data) -> str:
    """What a YAML document's root is, in words."""
    if isinstance(data, list):
        return "list"
    return "string" if isinstance(data, str) else "number" if _is_number(data) else type(data).__name__


def ReadValue(key: str, text: str):
    """Reads ``text`` as YAML; ConfigError naming ``key`` if it cannot."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        raise ConfigError(f"{key}: cannot read value '{text}'") from None


def _plain(value):
    """``value`` as YAML-safe Python (numpy scalars and arrays from a sweep's grid)."""
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def HeldVariantLacks(obj, key: str) -> bool:
    """Whether dotted path ``key`` of dataclass ``obj`` leads through a typed variant whose alternative held now has
    no such field, though another alternative has (a noise seed under ``sensor`` when it holds the EE sensor): such
    a path does not apply to this config. False for a path that exists, or that no alternative has (a typo)."""
    parts, target = key.split("."), obj
    for i, part in enumerate(parts):
        if not dataclasses.is_dataclass(target) or part not in {f.name for f in dataclasses.fields(target)}:
            return False
        alternatives = VariantTypes(type(target), part)
        target = getattr(target, part)
        rest = parts[i + 1 :]
        if alternatives and rest and not _has_path(target, rest):
            return any(_has_path(a(), rest) for a in alternatives)
    return False


def _has_path(obj, parts: list[str]) -> bool:
    for part in parts:
        if not dataclasses.is_dataclass(obj) or part not in {f.name for f in dataclasses.fields(obj)}:
            return False
        obj = getattr(obj, part)
    return True


def HasField(obj, key: str) -> bool:
    """Whether the dataclass ``obj`` has a field at dotted path ``key`` (through the alternatives it holds now)."""
    return _has_path(obj, key.split("."))


def GetField(obj, key: str):
    """The value at dotted path ``key`` (``a.b``) of ``obj``."""
    for part in key.split("."):
        obj = getattr(obj, part)
    return obj


def SetField(obj, key: str, value) -> None:
    """Sets the field at dotted path ``key`` (``a.b``, ``a.b[2]``) of dataclass ``obj``, in place, through
    Drake's loader (``LoadConfig``); ConfigError naming ``key`` if there is no such field or the value
    does not fit it."""
    parts = key.split(".")
    m = _LEAF.match(parts[-1])
    if m is None:
        raise ConfigError(f"{key}: no field '{parts[-1]}'")
    leaf, index = m.group(1), m.group(2)
    path = [*parts[:-1], leaf]
    if index is None:
        doc = _plain(value)
        for part in reversed(path):
            doc = {part: doc}
        try:
            new = LoadConfig(type(obj), yaml.safe_dump(doc), defaults=obj, where="")
        except ConfigError as e:
            message = str(e)
            raise ConfigError(message if message.startswith(key) else f"{key}: {message}") from None
        for f in dataclasses.fields(obj):
            setattr(obj, f.name, getattr(new, f.name))
        return
    target = obj
    for part in path[:-1]:
        if not dataclasses.is_dataclass(target) or part not in {f.name for f in dataclasses.fields(target)}:
            raise ConfigError(f"{key}: no field '{part}'")
        target = getattr(target, part)
    if not dataclasses.is_dataclass(target) or leaf not in {f.name for f in dataclasses.fields(target)}:
        raise ConfigError(f"{key}: no field '{leaf}'")
    old = getattr(target, leaf)
    if not isinstance(old, list):
        raise ConfigError(f"{key}: '{leaf}' is not a list")
    i = int(index)
    if i >= len(old):
        raise ConfigError(f"{key}: index {i} outside '{leaf}' of length {len(old)} (set the whole list first)")
    if not _is_number(value):
        raise ConfigError(f"{key}: expected a number, got {value!r}")
    old[i] = float(value)


def ApplyOverrides(obj, assignments) -> None:
    """Applies each ``key=value`` of ``assignments`` (a list, or None) in order, in place."""
    for assignment in assignments or []:
        ApplyOverride(obj, assignment)


def ApplyOverride(obj, assignment: str) -> None:
    """Applies one ``key=value`` assignment to dataclass ``obj`` in place (see the module docstring)."""
    if "=" not in assignment:
        raise ConfigError(f"{assignment}: expected key=value")
    key, text = assignment.split("=", 1)
    SetField(obj, key.strip(), ReadValue(key, text))


def FieldUnit(config_type: type, path: str) -> str | None:
    """The unit a config field is documented in: the first ``[unit]`` of field ``path``'s entry (dotted, through
    nested configs; a list index is ignored) in its dataclass's ``Attributes:`` docstring, or None.

    Examples:
        >>> from basesense.diagrams.analysis.configs import FieldUnit
        >>> from basesense.diagrams.scenarios.static import StaticScenario
        >>> FieldUnit(StaticScenario, "kd")
        'N·m·s/rad'
    """
    *parents, leaf = [_LEAF.match(part).group(1) if _LEAF.match(part) else part for part in path.split(".")]
    for part in parents:
        try:
            hint = typing.get_type_hints(config_type).get(part)
        except (NameError, TypeError):
            return None
        nested = [a for a in (typing.get_args(hint) or (hint,)) if dataclasses.is_dataclass(a)]
        if not nested:
            return None
        config_type = nested[0]
    doc = config_type.__doc__ or ""
    entry = re.search(rf"^(\s+){re.escape(leaf)}(?: \([^)]*\))?:(.*(?:\n\1\s+\S.*)*)", doc, re.MULTILINE)
    unit = re.search(r"\[([^\]]+)\]", entry.group(2)) if entry else None
    return unit.group(1) if unit else None


#: A metric's unit from its name's suffix (``settling_time_s``, ``rms_error_deg``), the longest suffix first.
_METRIC_SUFFIXES = (
    ("_rad_s", "rad/s"),
    ("_m_per_N", "m/N"),
    ("_Nm", "N·m"),
    ("_deg", "deg"),
    ("_rad", "rad"),
    ("_mm", "mm"),
    ("_um", "µm"),
    ("_hz", "Hz"),
    ("_Hz", "Hz"),
    ("_s", "s"),
    ("_N", "N"),
    ("_m", "m"),
)
#: Metrics without a suffix that are ratios, fractions or flags (unit ``-``).
_DIMENSIONLESS = ("overshoot", "relative", "ratio", "radius", "converged", "saturated", "fraction", "margin")


def MetricUnit(name: str) -> str | None:
    """A metric's unit read off its name (``settling_time_s``: ``s``; ``overshoot``: ``-``), or None if the name
    does not say.

    Examples:
        >>> from basesense.diagrams.analysis.configs import MetricUnit
        >>> MetricUnit("settling_time_s"), MetricUnit("overshoot"), MetricUnit("rms_error_f_Bz")
        ('s', '-', None)
    """
    for suffix, unit in _METRIC_SUFFIXES:
        if name.endswith(suffix):
            return unit
    return "-" if any(word in name for word in _DIMENSIONLESS) else None
