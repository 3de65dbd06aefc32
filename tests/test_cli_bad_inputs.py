"""Bad command-line inputs, a row per class: exit 2, one line naming the option or field (its full dotted path, plain
numbers), before any simulation runs and before --out is created. None of these runs a simulation: each is
refused by a check, so the whole file takes seconds."""

import json

import numpy as np
import pytest

from basesense.diagrams.cli import main
from basesense.plants.drive import Drive, DriveConfig
from basesense.plants.station import StationConfig
from basesense.plants.validation import ConfigError
from basesense.systems.arm_model import ArmModel
from basesense.systems.joint_pd_controller import JointPdController


def _refused(capsys, argv: list, *expected: str) -> str:
    """Runs the CLI; asserts exit 2, one stderr line holding each of ``expected``, no traceback."""
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "Traceback" not in err and "np.float64" not in err, err
    for text in expected:
        assert text in err, err
    return err


@pytest.mark.parametrize(
    "command",
    [
        ["static"],
        ["linearize", "hold"],
        ["sweep", "hold", "--grid", "kd_scale=1,2"],
        ["calibrate", "--sensor", "load_cells"],
        ["demo"],
    ],
)
def test_row1_an_out_folder_that_cannot_be_written(capsys, tmp_path, command):
    afile = tmp_path / "afile"
    afile.write_text("")
    _refused(capsys, [*command, "--out", "/sys/basesense_test"], "--out", "cannot be written")
    _refused(capsys, [*command, "--out", str(afile)], "--out", "existing file")
    _refused(capsys, [*command, "--out", str(afile / "sub")], "--out", "under the file")
    _refused(capsys, [*command, "--out", ""], "--out", "empty")


def test_row2_a_continuous_plant_with_friction_is_refused_by_validate(capsys, tmp_path):
    out = tmp_path / "o"
    _refused(capsys, ["static", "--set", "station.time_step=0", "--out", str(out)], "station.friction_enabled")
    assert not out.exists()
    with pytest.raises(ConfigError, match="friction_enabled"):  # the Python API refuses it in validate() too
        StationConfig(time_step=0.0).validate()


def test_row3_a_missing_friction_file(capsys, tmp_path):
    out = tmp_path / "o"
    _refused(
        capsys,
        ["static", "--set", "station.friction_file=/no/such.yaml", "--out", str(out)],
        "station.friction_file",
        "/no/such.yaml",
    )
    assert not out.exists()


def test_row4_workers_below_one_before_anything_is_written(capsys, tmp_path):
    out = tmp_path / "o"
    _refused(capsys, ["sweep", "hold", "--grid", "kd_scale=1,2", "--workers", "-1", "--out", str(out)], "--workers")
    _refused(capsys, ["calibrate", "--sensor", "load_cells", "--workers", "-2", "--out", str(out)], "--workers")
    assert not out.exists()  # so the corrected command is not refused as a resume


def test_row5_a_grid_key_given_twice(capsys, tmp_path):
    _refused(
        capsys,
        ["sweep", "hold", "--grid", "kd_scale=1,2", "--grid", "kd_scale=3,4", "--out", str(tmp_path / "o")],
        "--grid",
        "kd_scale",
        "twice",
    )


def test_row6_random_zero(capsys, tmp_path):
    _refused(
        capsys,
        ["sweep", "hold", "--random", "0", "--range", "kd_scale=1:2", "--out", str(tmp_path / "o")],
        "--random: 0",
    )


@pytest.mark.parametrize("value", ["nan", "-2", "5", "1"])
def test_rows7_8_a_model_mass_error_outside_zero_one(capsys, tmp_path, value):
    out = tmp_path / "o"
    _refused(capsys, ["estimate", "--set", f"model_mass_error={value}", "--out", str(out)], "model_mass_error")
    assert not out.exists()
    with pytest.raises(ValueError, match="mass_error"):  # the model refuses it itself (a mass reaching 0)
        ArmModel("tx90l", mass_error=float(value))


@pytest.mark.parametrize("ratio", ["0", "-1"])
def test_rows9_10_a_ratio_that_is_no_compliance(capsys, tmp_path, ratio):
    _refused(capsys, ["press", f"--ratio={ratio}", "--model", "analytic", "--out", str(tmp_path / "o")], "ratio")


def test_row10_a_diverged_press_exits_1(capsys, tmp_path):
    """Ĉ/C = 2.5 with the force on time is past the analytic loop's limit of 2 (Lange §III-B): it diverges."""
    assert main(["press", "--ratio", "2.5", "--model", "analytic", "--out", str(tmp_path / "o")]) == 1
    assert "diverged" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv",
    [
        ["press", "--ratio", "3", "--limit", "40", "12"],
        ["press", "--ratio", "3", "--limit", "nan", "12"],
        ["insert-envelope", "--lateral", "2e-3", "2e-4"],
        ["insert-envelope", "--lateral", "-1", "2e-3"],
        ["insert-envelope", "--tilt", "0", "3e-2"],
    ],
)
def test_rows11_13_brackets_in_the_wrong_order_or_sign(capsys, tmp_path, argv):
    out = tmp_path / "o"
    _refused(capsys, [*argv, "--out", str(out)], argv[-3])
    assert not out.exists()


@pytest.mark.parametrize(
    "argv, option",
    [
        (["--rel-tol", "0"], "--rel-tol"),
        (["--rel-tol", "-0.1"], "--rel-tol"),
        (["--rel-tol", "1"], "--rel-tol"),
        (["--samples", "0"], "--samples"),
        (["--samples", "-1"], "--samples"),
        (["--cycles", "-3"], "--cycles"),
        (["--workers", "0"], "--workers"),
    ],
)
def test_rows12_13_envelope_options(capsys, tmp_path, argv, option):
    out = tmp_path / "o"
    _refused(capsys, ["insert-envelope", *argv, "--out", str(out)], option)
    assert not out.exists()


def test_row14_calibrate_into_a_folder_of_another_calibration(capsys, tmp_path):
    """The folder's measurements were of another sensor: the message says so and does not offer --resume,
    which calibrate does not have."""
    from basesense.diagrams.analysis.sweep import HEADER_FILE

    measurements = tmp_path / "cal" / "measurements"
    measurements.mkdir(parents=True)
    (measurements / HEADER_FILE).write_text(json.dumps({"spec": {"scenario": "calibration_pose"}, "points": []}))
    err = _refused(
        capsys,
        ["calibrate", "--sensor", "load_cells", "--short", "--out", str(tmp_path / "cal")],
        "another calibration",
    )
    assert "--resume" not in err


def test_row15_negative_numbers_full_paths_plain_numbers(capsys, tmp_path):
    out = tmp_path / "o"
    # -1e-3 is read as a number (argparse alone reads it as an option); dx = 2 m is then refused by the scenario.
    _refused(capsys, ["insert", "--dx", "-1e-3", "--set", "dy=2.0", "--out", str(out)], "dx, dy", "misalignment of 2 m")
    _refused(capsys, ["static", "--set", "station.tool.mass=-1", "--out", str(out)], "station.tool.mass", "-1.0")
    _refused(
        capsys,
        ["static", "--set", "station.servo.speed_bandwidth_hz=.nan", "--out", str(out)],
        "station.servo.speed_bandwidth_hz",
        "nan",
    )
    bad_type = tmp_path / "type.yaml"
    bad_type.write_text("station:\n  q0: [0, 0.5, x, 0, 0, 0]\n")
    _refused(capsys, ["static", "--config", str(bad_type), "--out", str(out)], "station.q0[2]", "'x'")
    bad_yaml = tmp_path / "bad.yaml"
    bad_yaml.write_text("station:\n  time_step: [1\n")
    _refused(capsys, ["static", "--config", str(bad_yaml), "--out", str(out)], "not valid YAML", "line 3")
    assert not out.exists()


@pytest.mark.parametrize(
    "argv, field",
    [
        (["static", "--set", "station.time_step=0.5"], "station.time_step"),
        (["static", "--set", "settle_time=1e9"], "settle_time"),
        (["insert", "--dx", "1.0"], "dx, dy"),
        (["insert", "--dtheta", "1.0"], "dtheta"),
    ],
)
def test_row16_values_no_study_can_mean(capsys, tmp_path, argv, field):
    out = tmp_path / "o"
    _refused(capsys, [*argv, "--out", str(out)], field)
    assert not out.exists()


def test_row17_the_python_api_refuses_non_physical_parameters():
    with pytest.raises(ValueError, match="kp"):
        JointPdController(kp=[-1.0] * 6, kd=[1.0] * 6, gear_ratio=[100.0] * 6, period=4e-4)
    with pytest.raises(ValueError, match="gear_ratio"):
        JointPdController(kp=[1.0] * 6, kd=[1.0] * 6, gear_ratio=[0.0] * 6, period=4e-4)
    with pytest.raises(ValueError, match="gear_ratio"):
        Drive(DriveConfig(), np.zeros(6), np.full(6, 100.0), 4e-4)
    with pytest.raises(ValueError, match=r"arm: 'nope' is neither a built-in arm \(puma560, .*\) nor a profile's path"):
        ArmModel("nope")
    # A negative gear ratio is a motor turning the other way (the PUMA's joints 1 and 3): accepted.
    JointPdController(kp=[1.0] * 6, kd=[1.0] * 6, gear_ratio=[-62.6] + [100.0] * 5, period=4e-4)
