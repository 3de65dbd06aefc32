"""The sensitivity study's overrides (diagrams/studies/insertion_sensitivity.py) scale what they say."""

import re

import numpy as np
import pytest

from basesense.diagrams.analysis.configs import ApplyOverrides, DumpConfig
from basesense.diagrams.scenarios.insertion import InsertionScenario
from basesense.diagrams.studies.insertion_sensitivity import (
    FACTORS,
    PARAMETERS,
    InsertionSensitivity,
    SensitivityOverrides,
    SensitivityStudyConfig,
)
from basesense.plants.validation import ConfigError


@pytest.mark.parametrize("parameter", sorted(PARAMETERS))
def test_each_override_scales_its_default_and_nothing_else(parameter):
    base, scaled = InsertionScenario(), InsertionScenario()
    ApplyOverrides(scaled, SensitivityOverrides(parameter, 3.0))
    scaled.validate()
    value = {
        "cell_transverse_stiffness": lambda s: s.station.mount.transverse_stiffness,
        "joint_stiffness": lambda s: s.station.elastic_joints.resolved("tx90l")[0],
        "servo_bandwidth": lambda s: np.array(
            [
                s.station.servo.speed_bandwidth_hz,
                s.station.servo.position_gain,
                np.sqrt(s.station.servo.position_integral_gain),
            ]
        ),
        "clearance": lambda s: s.toolholder.clearance,
        "bore_depth": lambda s: s.toolholder.bore_depth,
    }[parameter]
    np.testing.assert_allclose(value(scaled), 3.0 * np.asarray(value(base)), rtol=1e-5)  # printed to 6 digits
    # The minimal YAML diff against the defaults: its leaf lines are the fields changed.
    headers = re.compile(r":(\s+![A-Za-z]\w*)?\s*$")  # a key opening a mapping (a typed variant's with its tag)
    changed = {line for line in DumpConfig(scaled).splitlines() if not headers.search(line)}
    keys = {o.split("=")[0].split(".")[-1] for o in SensitivityOverrides(parameter, 3.0)}
    assert changed and all(any(line.strip().startswith(k + ":") for k in keys) for line in changed), changed


def test_bad_parameters_and_factors_are_refused_before_any_cycle(tmp_path):
    with pytest.raises(ConfigError, match="parameter"):
        SensitivityOverrides("stiffness", 2.0)
    with pytest.raises(ConfigError, match="factor"):
        SensitivityOverrides("clearance", -1.0)
    with pytest.raises(ConfigError, match="factors"):
        InsertionSensitivity(SensitivityStudyConfig(factors=[1.0, float("nan")]), tmp_path)
    assert not any(tmp_path.iterdir())


def test_every_scaled_scenario_of_the_default_study_is_valid():
    """The study validates all of them before its first cycle; the defaults must pass (a 3 mm bore keeps its
    bands inside)."""
    for parameter in PARAMETERS:
        for factor in FACTORS:
            for sensor in ("none", "load_cells"):
                s = InsertionScenario(sensor=sensor)
                ApplyOverrides(s, SensitivityOverrides(parameter, factor))
                s.validate()
