"""Property-based: a ``--set`` of any field of any registered scenario's or study's config, with any value a user might
type (numbers, NaN, infinities, huge, negative, zero, wrong types, nested scalars), either passes ``validate()`` or
is refused with a ConfigError naming that field, never another exception: what the command line turns into one line
and exit 2 (``tests/test_cli_bad_inputs.py`` checks that path).

Bounded: ``EXAMPLES`` draws per config type, seconds in all (``derandomize``: the same draws on every run, so a
failure reproduces).
"""

import dataclasses
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from basesense.diagrams.analysis.configs import SetField
from basesense.diagrams.analysis.registry import GetScenario, ScenarioNames
from basesense.plants.validation import ConfigError

#: Draws per registered config type.
EXAMPLES = 200
#: What a user might type after ``--set FIELD=`` (as the YAML it is read as).
VALUES = st.one_of(
    st.sampled_from(
        [math.nan, math.inf, -math.inf, 1e300, -1e300, -1, 0, 0.0, 1e-300, 3, 0.5, 10**12, True, None, "", "x", "foo"]
    ),
    st.sampled_from([[1, 2], [], [math.nan] * 6, [0.0] * 6, [-1.0] * 6, {"a": 1}, {}]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**15), max_value=10**15),
)


def _leaf_paths(config, prefix: str = "") -> list[str]:
    """Every field path of ``config``: a nested config's fields (the variant it holds), and the config itself."""
    paths = []
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        path = prefix + f.name
        paths.append(path)
        if dataclasses.is_dataclass(value):
            paths += _leaf_paths(value, path + ".")
    return paths


def _names(error: ConfigError, path: str) -> bool:
    """Whether ``error`` names ``path``: its field is the path, lies under it or contains it, or its message names
    the field's leaf (a check of two fields together, ``dx, dy: ...``)."""
    if error.field is not None and (
        error.field == path
        or error.field.startswith((path + ".", path + "["))
        or path.startswith((error.field + ".", error.field + "["))
    ):
        return True
    return path.rsplit(".", 1)[-1] in str(error)


@pytest.mark.parametrize("name", ScenarioNames())
def test_any_value_of_any_field_is_accepted_or_refused_by_name(name):
    spec = GetScenario(name)
    paths = _leaf_paths(spec.config_type())

    @settings(max_examples=EXAMPLES, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
    @given(path=st.sampled_from(paths), value=VALUES)
    def check(path, value):
        config = spec.config_type()
        try:
            SetField(config, path, value)
            config.validate()
        except ConfigError as e:
            assert _names(e, path), f"--set {path}={value!r}: {e}"

    check()
