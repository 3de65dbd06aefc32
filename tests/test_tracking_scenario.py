"""The one tracking scenario for every arm: the arm's drive kind picks the controller family, the family's settings
travel as a typed variant, and a run through it is the family's own run."""

import json

import pytest

from basesense.diagrams.analysis.configs import ApplyOverride, DumpConfig, LoadConfig
from basesense.diagrams.analysis.registry import GetScenario
from basesense.diagrams.cli import main
from basesense.diagrams.scenarios.titan2_tracking import (
    RECORDED_RULE_GAINS,
    HydraulicFamily,
    HydraulicTracking,
    RunTitan2Tracking,
)
from basesense.diagrams.scenarios.tracking import ElectricFamily, ElectricTracking
from basesense.diagrams.scenarios.tracking_scenario import TrackingScenario
from basesense.plants.arm_profile import LoadArm
from basesense.plants.validation import ConfigError


def test_the_arms_drive_kind_picks_the_family():
    """With ``family`` None the station's arm decides: the Titan II's station resolves to the hydraulic family's own
    config, the PUMA's to the electric one's, field for field."""
    assert TrackingScenario().resolved() == ElectricTracking()
    titan = TrackingScenario(station=HydraulicTracking().station)
    assert titan.family is None and titan.resolved() == HydraulicTracking()
    assert TrackingScenario.ForArm("titan2").resolved() == HydraulicTracking()
    assert TrackingScenario.ForArm("puma560").resolved() == ElectricTracking()


def test_another_electric_arm_stands_at_its_home_with_its_encoders():
    profile = LoadArm("ur10").profile
    config = TrackingScenario.ForArm("ur10", task="circle").resolved()
    assert isinstance(config, ElectricTracking) and config.task == "circle"
    assert config.station.q0 == list(profile.home)
    assert config.encoder_resolution == [j.encoder_resolution for j in profile.joints]


def test_a_family_that_does_not_drive_the_arm_is_refused_by_name():
    s = TrackingScenario()
    s.family = "hydraulic"
    with pytest.raises(ConfigError) as e:
        s.validate()
    assert e.value.field == "family" and "electric" in e.value.reason
    s = TrackingScenario.ForArm("titan2")
    s.family = ElectricFamily()
    with pytest.raises(ConfigError, match="family: ElectricFamily is the electric family's"):
        s.validate()


def test_a_family_setting_is_checked_under_family():
    s = TrackingScenario.ForArm("titan2")
    s.family.kp = -1.0
    with pytest.raises(ConfigError) as e:
        s.validate()
    assert e.value.field == "family.kp"
    s = TrackingScenario(task="small_triangle")  # a loop field keeps its own name: the PUMA has no such task
    with pytest.raises(ConfigError) as e:
        s.validate()
    assert e.value.field == "task"


def test_of_is_the_inverse_of_resolved():
    for config in (
        ElectricTracking(task="circle", bsc_ki=300.0, noise_seed=4),
        HydraulicTracking(task="payload", kp=3e4, kick=1e-3),
    ):
        assert TrackingScenario.Of(config).resolved() == config


def test_the_family_travels_as_a_tagged_variant_even_at_its_defaults():
    """A family held where the default is None is written with its tag, at its defaults too (Drake's minimal diff
    cannot subtract a mapping from None), and reads back as itself; a setting of a family not chosen yet is
    refused by name instead of landing in the first alternative."""
    s = TrackingScenario.ForArm("titan2")
    text = DumpConfig(s)
    assert "family: !HydraulicFamily {}" in text
    assert LoadConfig(TrackingScenario, text) == s and isinstance(s.family, HydraulicFamily)
    with pytest.raises(ConfigError) as e:
        ApplyOverride(TrackingScenario(), "family.kp=3")
    assert "choose one first" in str(e.value) and "family" in e.value.field
    held = TrackingScenario()
    ApplyOverride(held, "family=hydraulic")
    ApplyOverride(held, "family.kp=3")
    assert held.family == HydraulicFamily(kp=3.0)


def test_run_tracking_on_the_titan_is_the_hydraulic_familys_run(tmp_path):
    """``basesense run tracking`` from the Titan II's preset: the hydraulic family's report and plots, its headline
    error the family's own run at the same config."""
    out = tmp_path / "run"
    argv = ["run", "tracking", "--config", "titan2_small_triangle", "--set", "family.duration=1.0", "--out", str(out)]
    assert main(argv) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    g = RECORDED_RULE_GAINS["small_triangle"]
    direct = RunTitan2Tracking(
        HydraulicTracking(task="small_triangle", duration=1.0, kp=g["kp"], ki=g["pi_ki"], bsc_ki=g["bsc_ki"])
    ).metrics
    assert metrics["rms_error"] == pytest.approx(direct["joints"]["3"]["rms_error_deg"], rel=1e-12)
    assert (out / "tracking_joint3.png").is_file()
    assert GetScenario("tracking").config_type is TrackingScenario


def test_track_follows_the_arm_its_config_names(tmp_path):
    """``basesense track --config FILE`` whose station is the Titan II runs the hydraulic family (the default --arm is
    the PUMA's): the family is the configured arm's, and --duration overrides the file as every option does."""
    out = tmp_path / "track"
    argv = ["track", "--config", "titan2_small_triangle", "--controller", "bsc", "--duration", "1.0", "--out", str(out)]
    assert main(argv) == 0
    summary = json.loads((out / "metrics.json").read_text())
    assert summary["task"] == "small_triangle" and list(summary["controllers"]) == ["bsc"]
    assert summary["controllers"]["bsc"]["duration_s"] == 1.0
    assert (out / "report.md").is_file()
