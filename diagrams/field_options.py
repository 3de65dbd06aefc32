"""Command-line options generated from a config's fields: one table row per option, its type from the field.

A subcommand's convenience options are rows of ``FieldOption`` (the option, the dotted field it sets, a help
line, optionally its choices): ``AddFieldOptions`` declares them with argparse, reading each one's type from the
field's annotation (``int``, ``float``, ``str``, a ``list`` of them taking one or more values, a fixed count
with ``metavar`` a tuple, ``X | None`` as ``X``) and showing the field's default; ``ApplyFieldOptions`` sets the
fields of the options given, leaving the others as the config (its defaults, or a ``--config`` file) has them;
``OptionError`` reports a ``ConfigError`` under the option that sets its field (``ConfigError.field``), so a
message never has to be parsed back into an option name. A bool field is a flag; ``remove=True`` takes the values
given out of a list field (``--without``). ``SettingOption`` is the row of an option that sets several fields
(``apply(config, value)``: ``--elastic``, the elastic joints and the loop retuned for them).

Examples:
    >>> import argparse
    >>> from basesense.diagrams.field_options import AddFieldOptions, ApplyFieldOptions, FieldOption
    >>> from basesense.diagrams.studies.insertion_envelope import EnvelopeStudyConfig
    >>> rows = (FieldOption("--samples", "samples", "cycles per magnitude"),)
    >>> parser = argparse.ArgumentParser()
    >>> AddFieldOptions(parser, EnvelopeStudyConfig(), rows)
    >>> config = EnvelopeStudyConfig()
    >>> ApplyFieldOptions(config, parser.parse_args(["--samples", "7"]), rows)
    >>> config.samples
    7
"""

import argparse
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass

from basesense.diagrams.analysis.configs import GetField, SetField
from basesense.plants.validation import ConfigError, show


@dataclass(frozen=True)
class FieldOption:
    """One command-line option that sets one config field.

    Attributes:
        option: The option (``--rel-tol``); its argparse destination is the name without dashes (``rel_tol``).
        field: The dotted path of the field it sets (``station.mount``, ``rel_tol``).
        help: One line; the field's default is appended.
        choices: The values it takes, where the field is one of a few names.
        metavar: A tuple gives a fixed number of values (a bracket: ``("IN", "OUT")``).
        remove: The values given are removed from the (list) field instead of replacing it (``--without``).
        required: The command needs it.
    """

    option: str
    field: str
    help: str
    choices: tuple | None = None
    metavar: tuple | str | None = None
    remove: bool = False
    required: bool = False

    @property
    def dest(self) -> str:
        """The argparse destination."""
        return self.option.lstrip("-").replace("-", "_")


def FieldType(config, path: str):
    """The annotation of the field at dotted ``path`` of the dataclass instance ``config``, ``X | None`` read as
    ``X``; a typed variant's field is the one of the alternative ``config`` holds."""
    *parents, leaf = path.split(".")
    for part in parents:
        config = getattr(config, part)
    hint = typing.get_type_hints(type(config))[leaf]
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    if (isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union) and len(args) == 1:
        hint = args[0]
    return hint


def AddFieldOptions(parser: argparse.ArgumentParser, config, options: tuple) -> None:
    """Declares ``options`` (FieldOption rows) on ``parser``, each typed by its field of ``config`` (a config
    instance: its values are the defaults shown). An option left out parses as None."""
    for o in options:
        if isinstance(o, SettingOption):
            o.declare(parser)
            continue
        hint = FieldType(config, o.field)
        kwargs = {"dest": o.dest, "default": None}
        element = hint
        if typing.get_origin(hint) is list:
            element = typing.get_args(hint)[0]
            kwargs["nargs"] = len(o.metavar) if isinstance(o.metavar, tuple) else "+"
        if element is bool:  # a flag: given, the field is True
            parser.add_argument(o.option, dest=o.dest, default=None, action="store_true", help=o.help)
            continue
        if o.required:
            kwargs["required"] = True
        if element in (int, float):
            kwargs["type"] = element
        if o.choices is not None:
            kwargs["choices"] = list(o.choices)
        if o.metavar is not None:
            kwargs["metavar"] = o.metavar
        default = GetField(config, o.field)
        shown = default if not hasattr(default, "KIND") else default.KIND  # a typed variant by its kind's name
        help_text = o.help if default is None or "default" in o.help else f"{o.help} (default {show(shown)})"
        parser.add_argument(o.option, help=help_text, **kwargs)


@dataclass(frozen=True)
class SettingOption:
    """A command-line option that sets more than one field (or one in a way a field's type does not say):
    ``apply(config, value)`` sets them, in place (``--elastic``: the elastic joints with the loop retuned for them;
    ``--mount``: a mount and its own sensor).

    Attributes:
        option, help, choices, metavar: As ``FieldOption``'s.
        apply: (config, value) -> None.
        value_type: The value's type (``float``), or ``bool``: a flag (value True).
        nargs: argparse's ``nargs``; ``action="append"``: the option repeats, the value is the list.
        action: None, or ``"append"``.
        scenarios: The registered scenarios it applies to (None: every one the command presets).
    """

    option: str
    help: str
    apply: Callable
    choices: tuple | None = None
    metavar: tuple | str | None = None
    value_type: type | None = None
    nargs: str | int | None = None
    action: str | None = None
    scenarios: tuple | None = None

    @property
    def dest(self) -> str:
        """The argparse destination."""
        return self.option.lstrip("-").replace("-", "_")

    def declare(self, parser: argparse.ArgumentParser) -> None:
        """Declares the option on ``parser`` (left out, it parses as None)."""
        if self.value_type is bool:
            parser.add_argument(self.option, dest=self.dest, default=None, action="store_true", help=self.help)
            return
        kwargs = {
            k: v
            for k, v in (
                ("choices", None if self.choices is None else list(self.choices)),
                ("metavar", self.metavar),
                ("type", self.value_type),
                ("nargs", self.nargs),
                ("action", self.action),
            )
            if v is not None
        }
        parser.add_argument(self.option, dest=self.dest, default=None, help=self.help, **kwargs)


def ApplyFieldOptions(config, args: argparse.Namespace, options: tuple) -> None:
    """Sets the field of every option in ``options`` that ``args`` gives (not None), in place: a ``FieldOption``'s
    field (with ``remove``: the values taken out of it), a ``SettingOption``'s fields by its ``apply``."""
    for o in options:
        value = getattr(args, o.dest, None)
        if value is None:
            continue
        if isinstance(o, SettingOption):
            o.apply(config, value)
        elif o.remove:
            SetField(config, o.field, [v for v in GetField(config, o.field) if v not in value])
        else:
            SetField(config, o.field, value)


def OptionError(error: ConfigError, options: tuple) -> str:
    """``error``'s message under the option that sets its field (the longest field path it lies under; a field
    inside it keeps its full path: ``--sensor: sensor.bridges.channel...: ...``), else as it is."""
    if error.field is not None:
        fields = [o for o in options if isinstance(o, FieldOption)]
        matches = [
            o for o in fields if error.field == o.field or error.field.startswith((o.field + ".", o.field + "["))
        ]
        if matches:
            option = max(matches, key=lambda o: len(o.field))
            inside = "" if error.field == option.field else f"{error.field}: "
            return f"{option.option}: {inside}{error.reason}"
    return str(error)
