"""Configuration errors name the field (and the file); the CLI exits 2 with one line."""

from pathlib import Path

import pytest

from basesense.diagrams.analysis.configs import DumpConfig, ReadYamlDocument, WriteYamlDocument
from basesense.diagrams.analysis.registry import GetScenario, MakeConfig, ScenarioNames
from basesense.diagrams.cli import main
from basesense.plants.friction import LoadFrictionConfig
from basesense.plants.station import MakeStation, StationConfig
from basesense.plants.validation import ConfigError


def test_nan_in_friction_file_names_field_and_file(tmp_path):
    path = tmp_path / "f.yaml"
    path.write_text(
        "breakaway_pos: [1, 1, 1, 1, 1, .nan]\nbreakaway_neg: [1, 1, 1, 1, 1, 1]\n"
        "coulomb_pos: [1, 1, 1, 1, 1, 1]\ncoulomb_neg: [1, 1, 1, 1, 1, 1]\n"
    )
    with pytest.raises(ConfigError, match=r"f\.yaml: friction\.breakaway_pos: must be finite"):
        LoadFrictionConfig("puma560", str(path))


def test_unknown_key_refused(tmp_path):
    path = tmp_path / "f.yaml"
    path.write_text("breakaway: [1, 1, 1, 1, 1, 1]\n")
    with pytest.raises(ConfigError, match="breakaway"):
        LoadFrictionConfig("puma560", str(path))


def test_coulomb_above_breakaway_refused(tmp_path):
    path = tmp_path / "f.yaml"
    path.write_text(
        "breakaway_pos: [1, 1, 1, 1, 1, 1]\ncoulomb_pos: [2, 0, 0, 0, 0, 0]\nbreakaway_neg: [1, 1, 1, 1, 1, 1]\n"
    )
    with pytest.raises(ConfigError, match="coulomb_pos: joint 1"):
        LoadFrictionConfig("puma560", str(path))


@pytest.mark.parametrize(
    "field,value,match",
    [
        ("mount", "bogus", "mount: 'bogus'"),
        ("time_step", float("nan"), "time_step: must be finite"),
        ("q0", [0, 3.0, 0, 0, 0, 0], "q0: joint 2"),
    ],
)
def test_station_config_names_field(field, value, match):
    cfg = StationConfig()
    with pytest.raises(ConfigError, match=match):  # a mount's name is refused when assigned, the rest when built
        setattr(cfg, field, value)
        MakeStation(cfg)


def test_mount_parameter_named():
    cfg = StationConfig(mount="spoke_plate")
    cfg.mount.thickness = -1.0
    with pytest.raises(ConfigError, match=r"mount\.thickness"):
        MakeStation(cfg)


@pytest.mark.parametrize(
    "argv,match",
    [
        (["static", "--arm", "nope", "--out", "x"], "--arm: 'nope'"),
        (["static", "--set", "station.bogus=1", "--out", "x"], "station.bogus: no such field in StationConfig"),
        (["static", "--set", "settle_time=-1", "--out", "x"], "settle_time: must be > 0"),
        (["static", "--config", "/no/such.yaml", "--out", "x"], "no such file"),
        (["static", "--q", "1", "--out", "x"], "--q"),
    ],
)
def test_cli_bad_arguments_exit_2_one_line(argv, match, capsys):
    try:
        code = main(argv)
    except SystemExit as e:
        code = e.code
    err = capsys.readouterr().err
    assert code == 2
    assert match in err
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


SCENARIO_CASES = ReadYamlDocument((Path(__file__).parent / "scenarios.yaml").read_text())  # variants' tags kept


def test_every_registered_scenario_has_its_cases():
    assert set(SCENARIO_CASES) == set(ScenarioNames()) and len(ScenarioNames()) >= 11
    assert all(GetScenario(n).name == n for n in ScenarioNames())  # each module's SPEC under its own name
    assert all({"defaults", "everything"} <= set(v) for v in SCENARIO_CASES.values())


@pytest.mark.parametrize("name,case", [(n, c) for n in sorted(SCENARIO_CASES) for c in SCENARIO_CASES[n]])
def test_scenario_configs_round_trip_through_yaml(name, case):
    """dump -> load -> validate: what a sweep, a worker and a --config file rely on (Drake's typed YAML)."""
    spec = GetScenario(name)
    text = WriteYamlDocument(SCENARIO_CASES[name][case])
    config = MakeConfig(spec, text)  # loaded on the defaults, validated
    dumped = DumpConfig(config)
    again = MakeConfig(spec, dumped)
    assert again == config
    assert DumpConfig(again) == dumped
    if case == "defaults":
        assert config == spec.config_type() and dumped.strip() == "{}"
    else:  # every field the case sets is in the minimal diff
        assert set(SCENARIO_CASES[name][case]) <= set(ReadYamlDocument(dumped))


def test_a_mount_is_a_typed_variant_in_yaml_and_in_python():
    from basesense.diagrams.analysis.configs import ApplyOverride, LoadConfig
    from basesense.diagrams.scenarios.static import StaticScenario
    from basesense.plants.mount_six_axis import SixAxisMountConfig

    # Drake writes the Union's first alternative (the six-axis mount) without its tag; DumpConfig tags it, so a
    # dump reads back as what was dumped and not as "the mount held now".
    s = StaticScenario(station=StationConfig(mount="six_axis"))
    s.station.mount.top_mass = 5.0
    dumped = DumpConfig(s)
    assert "!SixAxisMountConfig" in dumped and LoadConfig(StaticScenario, dumped) == s
    # A kind's name is the variant at its defaults; selecting the kind held keeps its parameters.
    cfg = StationConfig(mount="load_cells")
    cfg.mount.cell_depth = 0.07
    cfg.mount = "load_cells"
    assert cfg.mount.cell_depth == 0.07
    cfg.mount = "six_axis"
    assert cfg.mount == SixAxisMountConfig()
    # On the command line: the name, or a field of the mount held.
    s = StaticScenario()
    ApplyOverride(s, "station.mount.cell_depth=0.06")
    assert s.station.mount.cell_depth == 0.06
    ApplyOverride(s, "station.mount=spoke_plate")
    assert s.station.mount_name() == "spoke_plate"
    with pytest.raises(ConfigError, match="station.mount.cell_depth: no such field in SpokePlateMountConfig"):
        ApplyOverride(s, "station.mount.cell_depth=0.06")
