"""The linearize and sweep subcommands: files written, numbers right, bad input refused."""

import json

import numpy as np
import pytest

from basesense.diagrams.analysis.linearize import LoadNpz
from basesense.diagrams.analysis.registry import ScenarioNames
from basesense.diagrams.cli import main


def test_linearize_command_writes_models_and_plots(tmp_path, capsys):
    out = tmp_path / "lin"
    code = main(
        [
            "linearize",
            "single_joint",
            "--at",
            "kd=4.0",
            "--at",
            "kp=200",
            "--continuous",
            "--inputs",
            "desired_state[0]",
            "--outputs",
            "joint_state[0]",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    lin = LoadNpz(out / "linearization.npz")
    J, b = 0.05, 0.1
    np.testing.assert_allclose(
        np.sort_complex(lin.eigenvalues()), np.sort_complex(np.roots([J, b + 4.0, 200.0])), atol=1e-9
    )
    summary = json.loads((out / "linearization.json").read_text())
    assert summary["stability"]["verdict"] == "stable" and summary["inputs"] == [["desired_state[0]", "rad"]]
    for name in ("linearization.mat", "eigenvalues.png", "bode.png"):
        assert (out / name).stat().st_size > 0
    assert "continuous" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["linearize", "nope", "--out", "x"], "scenario: 'nope' is not one of"),
        (["linearize", "single_joint", "--at", "kd=abc", "--out", "x"], "kd: expected float"),
        (["linearize", "single_joint", "--outputs", "joint_state[9]", "--out", "x"], "index 9 outside"),
        (["sweep", "single_joint", "--out", "x"], "either a grid or a random sample"),
        (["sweep", "single_joint", "--grid", "kd=1:2", "--out", "x"], "--grid kd=1:2"),
        (["sweep", "single_joint", "--random", "3", "--out", "x"], "--random needs at least one --range"),
        (["sweep", "single_joint", "--random", "3", "--range", "kd=5:1", "--out", "x"], "low < high"),
    ],
)
def test_bad_analysis_arguments_exit_2_with_one_line(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_sweep_command_random_sample(tmp_path):
    out = tmp_path / "mc"
    argv = [
        "sweep",
        "single_joint",
        "--random",
        "4",
        "--seed",
        "2",
        "--range",
        "kd=1:100",
        "--set",
        "duration=0.1",
        "--workers",
        "2",
        "--no-progress",
        "--out",
        str(out),
    ]
    assert main(argv) == 0
    lines = (out / "results.csv").read_text().splitlines()
    assert len(lines) == 5 and lines[0].startswith("point_id,status")
    assert (out / "sweep_overshoot.png").exists()


def test_bad_calibrate_arguments_exit_2(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exit_info:
        main(["calibrate", "--sensor", "ideal", "--out", "x"])
    assert exit_info.value.code == 2 and "--sensor" in capsys.readouterr().err
    assert main(["calibrate", "--sensor", "load_cells", "--seed", "-3", "--out", "x"]) == 2
    err = capsys.readouterr().err.strip()
    assert "seed" in err and len(err.splitlines()) == 1


def test_scenarios_lists_every_registered_scenario(capsys):
    assert main(["scenarios"]) == 0
    lines = capsys.readouterr().out.splitlines()
    entries = [line.split()[0] for line in lines if line.startswith("  ")]  # one indented line each, in two groups
    assert sorted(entries) == ScenarioNames() and len(entries) == len(set(entries)) >= 16


def test_run_drives_any_scenario_from_a_config_file(tmp_path, capsys):
    config = tmp_path / "press.yaml"
    config.write_text("ratio: [1.5]\nduration: 1.0\n")
    assert main(["run", "press_loop", "--config", str(config), "--set", "lag=0", "--out", str(tmp_path / "p")]) == 0
    metrics = json.loads((tmp_path / "p" / "metrics.json").read_text())
    # Lange et al.: behind G = z⁻¹ the loop's poles are those of 1 - Ĉ/C: |z| = 0.5 at Ĉ = 1.5 C.
    assert metrics["spectral_radius"] == pytest.approx(0.5, abs=1e-6)
    assert (tmp_path / "p" / "press_force.png").is_file()
    assert "ratio" in (tmp_path / "p" / "config.yaml").read_text()
    assert "press (Ĉ/C 1.5, delay loop, lag 0)" in capsys.readouterr().out  # the scenario's own summary


def test_run_reports_a_diverged_scenario_with_exit_1(tmp_path, capsys):
    assert main(["run", "press_loop", "--set", "ratio=[2.5]", "--out", str(tmp_path / "d")]) == 1
    assert "diverged" in capsys.readouterr().err


def test_config_errors_name_the_field_on_every_subcommand(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("toolholder: {clearence: 1.0e-4}\n")
    assert main(["insert", "--config", str(bad), "--out", str(tmp_path / "i")]) == 2
    assert "toolholder.clearence: no such field" in capsys.readouterr().err
    assert main(["run", "nope", "--out", str(tmp_path / "n")]) == 2
    assert "scenario: 'nope' is not one of" in capsys.readouterr().err
    assert main(["run", "single_joint", "--config", str(tmp_path / "missing.yaml"), "--out", str(tmp_path)]) == 2
    assert "no such file" in capsys.readouterr().err
