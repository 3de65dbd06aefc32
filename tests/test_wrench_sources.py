"""The wrench source as a typed variant: each source holds its own electronics' settings, chosen by tag or name."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from basesense.diagrams.analysis.configs import ApplyOverride, DumpConfig, HeldVariantLacks, LoadConfig
from basesense.diagrams.analysis.registry import GetScenario, MakeConfig
from basesense.diagrams.scenarios.insertion import InsertionScenario
from basesense.diagrams.scenarios.tool_change import ToolChangeScenario, _cache_key
from basesense.plants.station import MakeStation, StationConfig
from basesense.plants.validation import ConfigError
from basesense.systems.arm_model import ArmModel
from basesense.systems.base_sensor_wrench_estimate import AddBaseSensorWrenchEstimate, BaseSensorWrenchEstimateConfig
from basesense.systems.base_sensors import BASE_SENSORS, SOURCE_TYPES
from basesense.systems.wrench_sources import (
    EeFtSource,
    LoadCellCalibration,
    LoadCellSource,
    NoSensor,
    SixAxisSource,
    SpokePlateSource,
)


def test_every_base_sensor_names_a_source_type_of_its_own():
    types = [sensor.source_type for sensor in BASE_SENSORS.values()]
    assert all(t is not None for t in types) and len(set(types)) == len(types)
    assert SOURCE_TYPES[-1] is EeFtSource and len(SOURCE_TYPES) == len(types) + 1


def test_a_source_is_chosen_by_name_or_tag_and_holds_only_its_own_fields():
    # The name is the source at its defaults; selecting the kind held keeps its settings.
    c = BaseSensorWrenchEstimateConfig(source="spoke_plate")
    assert c.source == SpokePlateSource()
    c.source.bridges.seed = 4
    c.source = "spoke_plate"
    assert c.source.bridges.seed == 4
    c.source = "six_axis"
    assert c.source == SixAxisSource() and not hasattr(c.source, "bridges")
    # YAML: a tag with fields, then an untagged mapping that changes the source held.
    c = LoadConfig(BaseSensorWrenchEstimateConfig, "source: !SixAxisSource {noise: [0, 0, 0, 1, 1, 1]}")
    assert c.source.noise == [0, 0, 0, 1, 1, 1]
    c = LoadConfig(BaseSensorWrenchEstimateConfig, "source: {stuck_samples: 7}")  # the default: the load cells
    assert isinstance(c.source, LoadCellSource) and c.source.stuck_samples == 7
    assert LoadConfig(BaseSensorWrenchEstimateConfig, DumpConfig(c)) == c
    # A field of another source, and a kind nobody registered, are refused by name.
    with pytest.raises(ConfigError, match="source.noise: no such field in LoadCellSource"):
        ApplyOverride(BaseSensorWrenchEstimateConfig(), "source.noise=[0, 0, 0, 0, 0, 0]")
    with pytest.raises(ConfigError, match="source: 'piezo' is not one of load_cells, spoke_plate, six_axis"):
        BaseSensorWrenchEstimateConfig(source="piezo")
    with pytest.raises(ConfigError, match="sensor: 'ee_ft_sensor' is not one of ee_ft, none"):
        ApplyOverride(InsertionScenario(), "sensor=ee_ft_sensor")


def test_a_fault_on_a_channel_the_sensor_lacks_is_refused_at_validation_under_its_full_path():
    # Three cells: channel 3 does not exist. Refused by validate() (before any diagram), with the source's path.
    c = BaseSensorWrenchEstimateConfig(source="load_cells")
    ApplyOverride(c, "source.bridges.channel.faults=[{channel: 3, time: 0.1, kind: dead}]")
    with pytest.raises(ConfigError, match=r"^source\.bridges\.channel\.faults\[0\]\.channel: 3 is not below .* 3 "):
        c.validate()
    s = InsertionScenario(sensor="spoke_plate")
    s.station.mount = "spoke_plate"
    ApplyOverride(s, "sensor.bridges.channel.faults=[{channel: 3, time: 0.1, kind: dead}]")
    s.validate()  # the plate has four channels: 3 is its last
    ApplyOverride(s, "sensor.bridges.channel.faults=[{channel: 4, time: 0.1, kind: dead}]")
    with pytest.raises(ConfigError, match=r"^sensor\.bridges\.channel\.faults\[0\]\.channel: 4 is not below"):
        s.validate()


def test_the_sources_own_settings_reach_the_chain():
    """The six-axis source's noise is the only thing between the station's true base wrench and the reading:
    zero noise reads the truth exactly, a unit sigma does not (the settings are not those of another field)."""
    readings = {}
    for sigma in (0.0, 1.0):
        station = MakeStation(StationConfig(arm="puma560", mount="six_axis"))
        b = DiagramBuilder()
        sd = b.AddNamedSystem("station", station.diagram)
        source = SixAxisSource(noise=[sigma] * 6, noise_seed=3)
        est = AddBaseSensorWrenchEstimate(
            b, sd, station, model=ArmModel("puma560"), config=BaseSensorWrenchEstimateConfig(source=source)
        )
        diagram = b.Build()
        ctx = diagram.CreateDefaultContext()
        truth = diagram.GetSubsystemByName("station").GetOutputPort("true_base_wrench")
        true = truth.Eval(diagram.GetSubsystemContext(diagram.GetSubsystemByName("station"), ctx))
        readings[sigma] = est.base_wrench.Eval(diagram.GetSubsystemContext(est.systems["six_axis_noise"], ctx)) - true
    assert np.array_equal(readings[0.0], np.zeros(6))
    assert np.max(np.abs(readings[1.0])) > 0.1  # six standard normal draws: all below 0.1 has probability ~1e-7


def test_a_sweep_seed_reaches_the_noise_of_the_source_held_and_skips_a_source_without_one():
    spec = GetScenario("insertion")
    noisy = MakeConfig(spec, "{sensor: load_cells, station: {mount: load_cells}}", seed=7)
    assert noisy.sensor.bridges.noise_seed == 7 and noisy.sensor.bridges.seed == 0  # the physical sensor stays
    assert MakeConfig(spec, "{sensor: ee_ft}", seed=7).sensor == EeFtSource()  # no noise: nothing to seed
    assert HeldVariantLacks(InsertionScenario(), "sensor.bridges.noise_seed")
    assert not HeldVariantLacks(InsertionScenario(), "sensor.bridges.noise_sed")  # a typo is not skipped


def test_sources_without_fields_keep_their_kind_through_yaml():
    s = InsertionScenario(sensor="none")
    assert isinstance(s.sensor, NoSensor)
    again = LoadConfig(InsertionScenario, DumpConfig(s))
    assert isinstance(again.sensor, NoSensor)


def test_the_tool_change_cache_tells_sources_without_fields_apart():
    """The pre-insertion states are cached by config; ``asdict`` writes both the EE sensor and no sensor as {}."""
    ee, none = ToolChangeScenario(), ToolChangeScenario()
    ee.insertion.sensor, none.insertion.sensor = "ee_ft", "none"
    assert _cache_key(ee) != _cache_key(none)


def _cells_at_rest(calibration_in_source, calibration_passed=None):
    """h_B,red (f_Bz [N], M_Bx, M_By [N·m]) the load cells' chain reads at its first sample, the TX90L at rest."""
    station = MakeStation(StationConfig(arm="tx90l", mount="load_cells"))
    b = DiagramBuilder()
    sd = b.AddNamedSystem("station", station.diagram)
    source = LoadCellSource(calibration=calibration_in_source)
    source.bridges.channel.noise_density = 0.0
    est = AddBaseSensorWrenchEstimate(
        b,
        sd,
        station,
        model=ArmModel("tx90l"),
        config=BaseSensorWrenchEstimateConfig(source=source),
        calibration=calibration_passed,
    )
    diagram = b.Build()
    sim = Simulator(diagram)
    station.SetInitialState(sim.get_mutable_context(), mount_at_rest=True)  # the cells carry the arm
    sim.Initialize()  # the bridges' first sample
    rec = est.systems["reconstruction"]
    return est.base_wrench.Eval(rec.GetMyContextFromRoot(sim.get_context()))


def test_an_identified_calibration_in_the_source_is_what_the_reconstruction_uses():
    """Eq. 2 is linear in the gains: with the offsets at 0, twice the gains read twice the wrench. The source's
    calibration reads as the same calibration passed to the builder does, and unlike the true one."""
    true = LoadCellSource().bridges.true_calibration()
    k, d = [float(v) for v in true["k_w"]], [float(v) for v in true["d_w"]]
    once = _cells_at_rest(LoadCellCalibration(k_w=k, d_w=[0.0] * 3))
    twice = _cells_at_rest(LoadCellCalibration(k_w=[2 * v for v in k], d_w=[0.0] * 3))
    np.testing.assert_allclose(twice, 2 * once, rtol=1e-12)
    assert abs(once[0]) > 500.0  # the arm's weight on the cells: a reading, not zeros
    identified = LoadCellCalibration(k_w=[1.01 * v for v in k], d_w=d)
    passed = {"k_w": np.array(identified.k_w), "d_w": np.array(d)}
    np.testing.assert_array_equal(_cells_at_rest(identified), _cells_at_rest(None, calibration_passed=passed))
    assert abs(_cells_at_rest(identified)[0] - _cells_at_rest(None)[0]) > 5.0  # 1 % of ~1.2 kN: not the true one
