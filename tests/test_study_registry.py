"""Every study is registered beside the scenarios and reached by ``basesense run`` and ``sweep`` from its YAML;
the shipped presets load; a config error carries its field as data, and the study commands report it under the
option that set it."""

import csv

import numpy as np
import pytest

from basesense.diagrams.analysis.registry import BUILTIN_STUDIES, GetScenario, ScenarioNames
from basesense.diagrams.cli import PresetNames, main
from basesense.diagrams.scenarios.titan2_tracking import RECORDED_RULE_GAINS, HydraulicTracking, RunTitan2Tracking
from basesense.diagrams.studies.insertion_envelope import EnvelopeStudyConfig
from basesense.plants.validation import ConfigError, check_scalar, field_prefix


def test_studies_are_registered_and_listed_apart_from_the_scenarios(capsys):
    assert main(["scenarios"]) == 0
    text = capsys.readouterr().out
    scenarios, studies = text.split("studies (")
    for name in BUILTIN_STUDIES:
        assert GetScenario(name).study and name in studies and name not in scenarios
    for name in ("tracking", "static"):
        assert not GetScenario(name).study and name in scenarios
    assert set(BUILTIN_STUDIES) <= set(ScenarioNames())
    assert all(p in text for p in PresetNames())


@pytest.mark.parametrize("preset", PresetNames())
def test_every_preset_loads_and_validates_for_what_it_names(tmp_path, preset):
    """A preset names its command in its first comment (``basesense run NAME``); its config loads and validates for
    that scenario or study."""
    from basesense.diagrams.analysis.configs import LoadConfig
    from basesense.diagrams.cli import ConfigFile

    path = ConfigFile(preset)
    words = path.read_text().split()
    name = words[words.index("run") + 1]
    assert name in ScenarioNames(), name
    LoadConfig(GetScenario(name).config_type, filename=path).validate()


def test_titan2_table_from_its_preset_runs_the_scenario_it_names(tmp_path):
    """``basesense run titan2_tables --config titan2_table3`` runs the Table 3 task at the preset's gains: the same
    errors as the scenario run directly with those gains (not the rule's search, which would take minutes)."""
    out = tmp_path / "t3"
    assert (
        main(
            [
                "run",
                "titan2_tables",
                "--config",
                "titan2_table3",
                "--set",
                "controllers=[bsc]",
                "--set",
                "scenario.duration=1.0",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    import json

    metrics = json.loads((out / "metrics.json").read_text())
    g = RECORDED_RULE_GAINS["small_triangle"]
    direct = RunTitan2Tracking(
        HydraulicTracking(task="small_triangle", controller="bsc", duration=1.0, kp=g["kp"], bsc_ki=g["bsc_ki"])
    ).metrics
    assert metrics["rms_small_triangle_bsc"] == pytest.approx(direct["joints"]["3"]["rms_error_deg"], rel=1e-12)
    assert (out / "report.md").read_text().count("small_triangle | bsc") == 1
    assert (out / "small_triangle_tracking_joint3.png").is_file()


def test_sweep_reaches_a_titan2_gain(tmp_path):
    """``basesense sweep tracking`` from the Titan II's preset over BSC's K_I: the hydraulic family runs, each point
    with its gain (the errors differ), the first one as the scenario run directly at that gain (--common-seed: the
    noise seed 0 at every point, as in the direct run)."""
    out = tmp_path / "sw"
    argv = ["sweep", "tracking", "--config", "titan2_small_triangle", "--grid", "family.bsc_ki=5,14.086"]
    argv += ["--set", "family.duration=1.0", "--common-seed", "--workers", "1", "--no-progress", "--out", str(out)]
    assert main(argv) == 0
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["status"] for r in rows] == ["ok", "ok"]
    rms = [float(r["rms_error"]) for r in rows]
    assert np.all(np.isfinite(rms)) and rms[0] != rms[1]
    g = RECORDED_RULE_GAINS["small_triangle"]
    direct = RunTitan2Tracking(
        HydraulicTracking(task="small_triangle", controller="bsc", duration=1.0, kp=g["kp"], ki=g["pi_ki"], bsc_ki=5.0)
    ).metrics
    assert rms[0] == pytest.approx(direct["joints"]["3"]["rms_error_deg"], rel=1e-12)  # the same run, so equal


def test_a_config_error_carries_its_field_through_nesting():
    with pytest.raises(ConfigError) as e:
        with field_prefix("station."), field_prefix("tool."):
            check_scalar("mass", -1.0, nonnegative=True)
    assert e.value.field == "station.tool.mass" and e.value.reason == "must be >= 0, got -1.0"
    with pytest.raises(ConfigError) as e:
        EnvelopeStudyConfig(overrides=["no_such_field=1"]).validate()
    assert e.value.field == "overrides" and "no_such_field" in e.value.reason


def _refused(capsys, argv, *expected):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for text in expected:
        assert text in err, err


def test_study_options_config_and_set_are_read_and_refused_by_name(capsys, tmp_path):
    """The study commands read every option they offer: ``--config`` and ``--set`` of insert-sensitivity,
    ``--config`` of insert-envelope; a bad value is refused under the name the user gave it (the option typed, or
    the field a file or --set set), nothing written."""
    out = tmp_path / "o"
    bad = tmp_path / "bad.yaml"
    bad.write_text("samples: 0\n")
    _refused(capsys, ["insert-sensitivity", "--samples", "0", "--out", str(out)], "--samples: 0")
    _refused(capsys, ["insert-sensitivity", "--set", "samples=0", "--out", str(out)], "error: samples: 0")
    _refused(capsys, ["insert-sensitivity", "--config", str(bad), "--out", str(out)], "error: samples: 0")
    _refused(capsys, ["insert-envelope", "--config", str(bad), "--out", str(out)], "error: samples: 0")
    ok = tmp_path / "ok.yaml"
    ok.write_text("samples: 3\n")  # the option given overrides the file
    _refused(capsys, ["insert-envelope", "--config", str(ok), "--samples", "0", "--out", str(out)], "--samples: 0")
    _refused(capsys, ["insert-envelope", "--set", "no_such_field=1", "--out", str(out)], "--set", "no_such_field")
    _refused(capsys, ["insert-envelope", "--chain", "paper", "--cycle", "tool_change", "--out", str(out)], "--chain")
    assert not out.exists()


def test_a_study_spec_runs_in_a_temporary_folder_and_reports_into_the_runs_folder(tmp_path):
    """``StudySpec``: ``run`` gives the scalars of a study written into a folder that is gone afterwards; ``report``
    writes into the run's folder and gives the scalars with the whole result."""
    from dataclasses import dataclass
    from pathlib import Path

    from basesense.diagrams.analysis.registry import StudySpec

    @dataclass
    class Config:
        n: int = 3

    folders = []

    def study(config, out, progress, resume):
        folders.append(Path(out))
        (Path(out) / "table.md").write_text("x" * config.n)
        return {"rows": list(range(config.n)), "progress": progress}

    spec = StudySpec(
        name="toy",
        description="",
        config_type=Config,
        study=study,
        scalars=lambda r: {"count": float(len(r["rows"]))},
        metrics=("count",),
        result_key="table",
    )
    assert spec.study and spec.run(Config(n=4)) == {"count": 4.0}
    assert not folders[-1].exists()  # the temporary folder is removed
    report = spec.report(Config(n=2), tmp_path)
    assert report == {"count": 2.0, "table": {"rows": [0, 1], "progress": True}}
    assert (tmp_path / "table.md").read_text() == "xx"
