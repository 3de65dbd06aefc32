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


@pytest.mark.parametrize(
    "content, expected",
    [
        (b"\x00\x01\xff\xfe", "not a text file"),
        (b"- a\n- b\n", "holds a list"),
        (b"42\n", "holds a number"),
        (b"", "holds nothing"),
    ],
    ids=["binary", "list", "scalar", "empty"],
)
def test_row18_a_config_file_that_is_no_mapping_of_fields(capsys, tmp_path, content, expected):
    """A binary file or a YAML document whose root is no mapping: one line naming the file, nothing written."""
    path = tmp_path / "c.yaml"
    path.write_bytes(content)
    out = tmp_path / "o"
    _refused(capsys, ["static", "--config", str(path), "--out", str(out)], str(path), expected)
    assert not out.exists()


@pytest.mark.parametrize("value", ["foo", "[1, 2]", "3"])
def test_row19_a_scalar_where_a_nested_config_belongs(capsys, tmp_path, value):
    out = tmp_path / "o"
    _refused(capsys, ["run", "static", "--set", f"station={value}", "--out", str(out)], "station: ", "StationConfig")
    _refused(capsys, ["run", "static", "--set", f"station.tool={value}", "--out", str(out)], "station.tool: ")
    assert not out.exists()


@pytest.mark.parametrize(
    "argv, field",
    [
        (["track", "--duration", "1e300"], "--duration"),
        (["track", "--arm", "titan2", "--duration", "1e300"], "--duration"),
        (["track", "--arm", "titan2", "--task", "circle", "--set", "family.circle_rpm=1e-6"], "family.circle_rpm"),
        (["icub", "--set", "push_duration=1e300"], "push_duration"),
        (["estimate", "--duration", "4000"], "--duration"),
        (["run", "press_loop", "--set", "duration=1e5"], "duration"),
        (["tool-change", "--dx", "0.5"], "dx, dy"),
    ],
)
def test_row20_absurd_horizons_and_misalignments_are_refused_before_anything_runs(capsys, tmp_path, argv, field):
    """A horizon beyond an hour of simulated time (MAX_SIMULATED_TIME) or a misalignment off the bore, on every
    command alike (the tool change as the insertion)."""
    out = tmp_path / "o"
    _refused(capsys, [*argv, "--out", str(out)], field)
    assert not out.exists()


def test_row21_an_unreachable_scheduler_and_a_huge_grid_are_refused_in_seconds(capsys, tmp_path):
    import socket
    import time

    with socket.socket() as s:  # a port nothing listens on: bound, never listening
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        out = tmp_path / "o"
        t0 = time.perf_counter()
        argv = ["sweep", "hold", "--grid", "kd_scale=1,2", "--executor", "dask", "--scheduler", f"127.0.0.1:{port}"]
        _refused(capsys, [*argv, "--out", str(out)], "--scheduler", "no Dask scheduler")
        assert time.perf_counter() - t0 < 10.0  # Dask's own client waits 30 s
    _refused(capsys, ["sweep", "hold", "--grid", "kd_scale=1:2:1000000000", "--out", str(out)], "at most 100,000")
    argv = ["sweep", "hold", "--grid", "kd_scale=1:2:1000", "--grid", "settle_time=1:2:1000", "--out", str(out)]
    _refused(capsys, argv, "1,000,000 points")
    assert time.perf_counter() - t0 < 30.0  # nothing built point by point
    assert not out.exists()


def test_row22_linearize_refuses_a_bad_channel_before_out_is_made(capsys, tmp_path):
    out = tmp_path / "o"
    base = ["linearize", "hold", "--at", "station.friction_enabled=false"]
    _refused(capsys, [*base, "--inputs", "nope", "--out", str(out)], "no input port 'nope'")
    _refused(capsys, [*base, "--outputs", "joint_state[0:99]", "--out", str(out)], "outside port 'joint_state'")
    _refused(capsys, [*base, "--continuous", "--at", "station.time_step=0", "--out", str(out)], "station.time_step")
    assert not out.exists()


@pytest.mark.parametrize("command, study", [("insert-envelope", "insertion_envelope"), ("insert-sensitivity", "x")])
def test_row23_resume_continues_only_a_run_of_the_same_study(capsys, tmp_path, command, study):
    other = tmp_path / "track"
    other.mkdir()
    (other / "metrics.json").write_text("{}")  # another command's output, no study marker
    _refused(capsys, [command, "--resume", "--out", str(other)], "--resume", "holds no")
    (other / ".basesense-study").write_text("calibration_run\n")
    _refused(capsys, [command, "--out", str(other)], "--out", "holds a run of calibration_run")
    assert sorted(p.name for p in other.iterdir()) == [".basesense-study", "metrics.json"]


def test_row24_end_of_input_at_the_meshcat_prompt_closes_it(monkeypatch, capsys):
    import sys

    from basesense.diagrams.analysis.recording import WaitForEnter

    def end_of_input(prompt):
        raise EOFError

    class Terminal:  # a terminal at the end of its input
        closed = False

        def isatty(self):
            return True

    monkeypatch.setattr(sys, "stdin", Terminal())
    monkeypatch.setattr("builtins.input", end_of_input)
    WaitForEnter()  # no EOFError
    monkeypatch.setattr(sys, "stdin", None)  # no standard input at all (its descriptor closed): no prompt
    WaitForEnter()


def test_row26_a_recording_that_cannot_be_written_or_has_nothing_to_draw(capsys, tmp_path):
    out = tmp_path / "o"
    _refused(capsys, ["static", "--meshcat-record", str(tmp_path / "a.png"), "--out", str(out)], "--meshcat-record")
    (tmp_path / "a.html").mkdir()
    _refused(capsys, ["static", "--meshcat-record", str(tmp_path / "a.html"), "--out", str(out)], "is a folder")
    missing = tmp_path / "no" / "a.html"
    _refused(capsys, ["insert", "--meshcat-record", str(missing), "--out", str(out)], "does not exist")
    _refused(capsys, ["run", "calibration_run", "--meshcat", "--out", str(out)], "--meshcat", "study")
    _refused(
        capsys,
        [
            "press",
            "--ratio",
            "1.9",
            "--model",
            "analytic",
            "--meshcat-record",
            str(tmp_path / "p.html"),
            "--out",
            str(out),
        ],
        "--meshcat-record",
        "analytic",
    )
    assert not out.exists()


def test_row25_written_json_is_strict(tmp_path):
    """linearization.json holds infinite time constants as null: strict parsers (no NaN, no Infinity) read it."""
    out = tmp_path / "lin"
    assert main(["linearize", "single_joint", "--out", str(out)]) == 0  # an integrator's infinite time constant

    def refuse(constant):
        raise ValueError(f"non-standard JSON constant {constant}")

    json.loads((out / "linearization.json").read_text(), parse_constant=refuse)


def test_row21b_a_real_scheduler_passes_the_check(tmp_path):
    """The scheduler check refuses no real scheduler: ``dask scheduler`` started as a user starts it, on 127.0.0.1."""
    import shutil
    import socket
    import subprocess
    import sys
    import time
    from pathlib import Path

    from basesense.diagrams.analysis.sweep import CheckScheduler

    dask = shutil.which("dask") or str(Path(sys.executable).with_name("dask"))
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = subprocess.Popen(
        [dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 60.0  # a scheduler starts in seconds
        while True:
            try:
                CheckScheduler(f"tcp://127.0.0.1:{port}")
                break
            except ConfigError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def _log(tmp_path, poses=3, rows=2):
    """A log in the schema (numbers plausible, not identifying anything: each case below is refused earlier)."""
    from basesense.diagrams.studies.calibration_log import WriteCalibrationLog

    entries = [
        {
            "pose": p,
            "set": "calibration",
            "rows": [
                {
                    "time": 0.1 * k,
                    "q": [0.1 * p, 0.5, 0, 0, 0, 0],
                    "payload": 0.0,
                    "motor_torque_2": -3.0,
                    "u": [5e-3] * 4,
                }
                for k in range(rows)
            ],
        }
        for p in range(poses)
    ]
    return WriteCalibrationLog(tmp_path / "log.csv", entries, "load_cells", 100.0)


def test_row27_a_malformed_calibration_log_names_the_row_or_the_column(capsys, tmp_path):
    out = tmp_path / "o"
    log = _log(tmp_path)
    text = log.read_text().splitlines()
    cases = {
        "missing column": ([text[0].replace("u3 [V]", "u9 [V]")] + text[1:], "column 'u3' is missing"),
        "unit": ([text[0].replace("q2 [rad]", "q2 [furlong]")] + text[1:], "column 'q2': unit 'furlong'"),
        "NaN row": (text[:3] + [text[3].replace("-3.0", "nan")] + text[4:], "row 4, column 'motor_torque_2'"),
        "too few rows": (text[:-1], "pose 2 (row 6) has 1 row(s)"),
        "not a number": (text[:2] + [text[2].replace("0.5", "half")] + text[3:], "row 3, column 'q2'"),
    }
    for name, (lines, expected) in cases.items():
        bad = tmp_path / f"{name.replace(' ', '_')}.csv"
        bad.write_text("\n".join(lines) + "\n")
        _refused(capsys, ["calibrate", "--sensor", "load_cells", "--from-log", str(bad), "--out", str(out)], expected)
    _refused(capsys, ["calibrate", "--sensor", "both", "--from-log", str(log), "--out", str(out)], "--from-log")
    for option, field in ((["--short"], "short"), (["--seed", "3"], "--seed"), (["--set", "noise=false"], "noise")):
        argv = ["calibrate", "--sensor", "load_cells", "--from-log", str(log), *option, "--out", str(out)]
        _refused(capsys, argv, "from_log", field)  # they set a simulation that never runs: the field named
    binary = tmp_path / "binary.csv"
    binary.write_bytes(b"\xff\xfe\x00\x81")
    _refused(capsys, ["calibrate", "--sensor", "load_cells", "--from-log", str(binary), "--out", str(out)], "as text")
    assert not out.exists()


def _pressing_log(tmp_path, postures=2, steps=3, rows=2):
    """A pressing log in the schema (numbers plausible, identifying nothing: each case below is refused earlier)."""
    from basesense.diagrams.studies.pressing_log import PressingPosture, PressingStep, WritePressingLog

    q = np.array([0.0, 0.6, 1.6, 0.0, 0.9, 0.0])
    made = [
        PressingPosture(
            p,
            [
                PressingStep(s, 0.1 * np.arange(rows), np.tile(q, (rows, 1)), np.tile([0.0, 0.0, 20.0 * s], (rows, 1)))
                for s in range(steps)
            ],
        )
        for p in range(postures)
    ]
    return WritePressingLog(tmp_path / "pressing.csv", made)


def test_row28_a_malformed_pressing_log_names_the_row_or_the_column(capsys, tmp_path):
    out = tmp_path / "o"
    log = _pressing_log(tmp_path)
    text = log.read_text().splitlines()  # posture 0: rows 2-7 (steps 0-2, two rows each), posture 1: rows 8-13
    cases = {
        "missing column": ([text[0].replace("f_z [N]", "f_w [N]")] + text[1:], "column 'f_z' is missing"),
        "unit": ([text[0].replace("q3 [rad]", "q3 [grad]")] + text[1:], "column 'q3': unit 'grad'"),
        "NaN row": (text[:4] + [text[4].replace("20.0", "nan")] + text[5:], "row 5, column 'f_z'"),
        "too few steps": (text[:5] + text[7:], "posture 0 (row 2) has 2 step(s)"),
        "one posture": (text[:7], "1 posture(s) in column 'posture'"),
        "not an integer": (text[:2] + [text[2].replace("0,0,", "0,one,", 1)] + text[3:], "row 3, column 'step'"),
    }
    for name, (lines, expected) in cases.items():
        bad = tmp_path / f"{name.replace(' ', '_')}.csv"
        bad.write_text("\n".join(lines) + "\n")
        _refused(capsys, ["identify-compliance", "--from-log", str(bad), "--out", str(out)], expected)
    for option, field in ((["--set", "step_time=1"], "step_time"), (["--config", "x.yaml"], "--config")):
        _refused(capsys, ["identify-compliance", "--from-log", str(log), *option, "--out", str(out)], field)
    _refused(
        capsys, ["identify-compliance", "--from-log", str(log), "--joints", "2", "2", "--out", str(out)], "--joints"
    )
    _refused(capsys, ["identify-compliance", "--arm", "titan2", "--out", str(out)], "--arm", "from_log")
    # Every posture with the same joint positions: eq. 22 cannot separate the joints from the environment.
    _refused(capsys, ["identify-compliance", "--from-log", str(log), "--out", str(out)], "rank deficient")
    assert not out.exists()
