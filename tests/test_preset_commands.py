"""The named subcommands as presets of registered scenarios (``diagrams/commands.py``): each runs its scenario's
report the way ``basesense run`` does, with its switches, its multi-field options, its "each" keyword and its
failure exit code. Where a real run would take minutes the scenario's report is replaced by one that records the
config it was given (the command's job is the config, the report's is tested with its scenario)."""

import dataclasses
import json

import pytest

from basesense.diagrams import cli
from basesense.diagrams.analysis.configs import LoadConfig
from basesense.diagrams.analysis.registry import GetScenario
from basesense.diagrams.cli import main
from basesense.diagrams.scenarios.stiff_contact import ELASTIC_JOINT_KI_RATE
from basesense.diagrams.scenarios.tracking_scenario import SPEC as TRACKING
from basesense.diagrams.scenarios.tracking_scenario import TrackingScenario
from basesense.diagrams.studies.calibration_run import CalibrationRunConfig
from basesense.plants.validation import ConfigError


@pytest.fixture
def recorded(monkeypatch):
    """Replaces every scenario's report by one that records its config and returns ``metrics`` (set by the test)."""
    configs, metrics = [], {}

    def get(name):
        spec = GetScenario(name)

        def report(config, out, **_):
            configs.append(config)
            return dict(metrics)

        return dataclasses.replace(spec, report=report, summary=None)

    monkeypatch.setattr(cli, "GetScenario", get)
    return configs, metrics


def _config_yaml(folder, config_type):
    return LoadConfig(config_type, filename=folder / "config.yaml")


def test_calibrate_both_runs_each_sensor_into_its_own_folder(recorded, tmp_path):
    configs, metrics = recorded
    metrics.update(rms_error_M_Bx=0.25, M_x_off_Nm=1.0)
    assert main(["calibrate", "--sensor", "both", "--short", "--out", str(tmp_path)]) == 0
    assert [c.sensor for c in configs] == ["load_cells", "spoke_plate"] and all(c.short for c in configs)
    for sensor in ("load_cells", "spoke_plate"):
        assert _config_yaml(tmp_path / sensor, CalibrationRunConfig).sensor == sensor  # each folder: the config it ran
    comparison = json.loads((tmp_path / "comparison.json").read_text())
    assert comparison == {s: {"rms_error_M_Bx": 0.25, "M_x_off_Nm": 1.0} for s in ("load_cells", "spoke_plate")}


def test_options_that_set_several_fields_and_remove_values(recorded, tmp_path):
    configs, _ = recorded
    assert main(["press", "--ratio", "2.5", "--elastic", "--out", str(tmp_path / "p")]) == 0
    press = configs[-1]
    assert press.ratio == 2.5 and press.station.elastic_joints.enabled  # WithElasticJoints: joints and the loop
    assert press.joint_ki == pytest.approx([ELASTIC_JOINT_KI_RATE * k for k in press.joint_kp])
    assert main(["icub", "--without", "delay", "model", "--attribute", "--short", "--out", str(tmp_path / "i")]) == 0
    icub = configs[-1]
    assert "delay" not in icub.sources and "model" not in icub.sources and "encoders" in icub.sources
    assert icub.attribute and icub.push_duration == 4.0
    assert main(["insert", "--sensor", "load_cells", "--out", str(tmp_path / "s")]) == 0
    assert configs[-1].station.mount.KIND == "load_cells"  # the base sensor's own mount under the arm


def test_a_switch_picks_the_scenario_and_refuses_the_others_options(recorded, tmp_path):
    configs, _ = recorded
    assert main(["press", "--model", "analytic", "--ratio", "1.5", "--out", str(tmp_path / "a")]) == 0
    assert type(configs[-1]).__name__ == "PressLoopScenario" and configs[-1].ratio == [1.5]  # per axis there
    assert main(["press", "--arm-limits", "--out", str(tmp_path / "l")]) == 0
    assert type(configs[-1]).__name__ == "ArmLimitsConfig"


def test_a_fault_exits_1_with_its_line(recorded, tmp_path, capsys):
    _, metrics = recorded
    metrics.update(
        sensor_fault=True,
        sensor_fault_channels=[1],
        sensor_fault_time_s=0.25,
        max_force_N=12.0,
        success=False,
        seated=False,
        max_moment_Nm=0.1,
        max_lateral_force_N=5.0,
        time_lateral_above_25N_s=0.0,
    )
    assert main(["insert", "--out", str(tmp_path)]) == 1
    assert "sensor fault at t = 0.2500 s (channel 2)" in capsys.readouterr().err
    assert json.loads((tmp_path / "metrics.json").read_text())["sensor_fault"] is True  # the run is kept


def test_run_prints_what_the_named_command_prints(tmp_path, capsys):
    """The analytic press through ``press --model analytic`` and through ``run press_loop``: one summary, and
    behind G = z⁻¹ the loop's pole is 1 - Ĉ/C (Lange et al.): |z| = 0.5 at Ĉ = 1.5 C."""
    assert main(["press", "--model", "analytic", "--ratio", "1.5", "--out", str(tmp_path / "a")]) == 0
    named = capsys.readouterr().out.splitlines()[0]
    assert main(["run", "press_loop", "--set", "ratio=[1.5]", "--out", str(tmp_path / "b")]) == 0
    assert capsys.readouterr().out.splitlines()[0] == named
    assert "max|z| 0.500000" in named
    metrics = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert metrics["analytic_limit_ratio"] == pytest.approx(2.0, rel=1e-6)  # the paper's 2C behind one delay


def test_controller_all_is_every_controller_of_the_family():
    titan = TrackingScenario.ForArm("titan2", controller="all")
    assert titan.controllers() == ("pi", "bsc", "p")
    titan.validate()
    with pytest.raises(ConfigError, match="controller: 'all' runs pi, bsc, p; a sweep point runs one"):
        TRACKING.run(titan)
    with pytest.raises(ConfigError, match="controller: 'all' runs pi, bsc, p; a linearization takes one"):
        TRACKING.operating_point(titan, False)
    with pytest.raises(ConfigError, match="controller: 'pid' is not one for the Titan II .*an electric arm takes it"):
        TrackingScenario.ForArm("titan2", controller="pid").validate()
