"""The linearize and sweep subcommands: files written, numbers right, bad input refused."""

import json

import numpy as np
import pytest

from basesense.diagrams.analysis.linearize import LoadNpz
from basesense.diagrams.cli import main


def test_linearize_command_writes_models_and_plots(tmp_path, capsys):
    out = tmp_path / "lin"
    code = main(["linearize", "single_joint", "--at", "kd=4.0", "--at", "kp=200", "--continuous",
                 "--inputs", "desired_state[0]", "--outputs", "joint_state[0]", "--out", str(out)])  # fmt: skip
    assert code == 0
    lin = LoadNpz(out / "linearization.npz")
    J, b = 0.05, 0.1
    np.testing.assert_allclose(np.sort_complex(lin.eigenvalues()), np.sort_complex(np.roots([J, b + 4.0, 200.0])),
                               atol=1e-9)  # fmt: skip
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
    argv = ["sweep", "single_joint", "--random", "4", "--seed", "2", "--range", "kd=1:100", "--set", "duration=0.1",
            "--workers", "2", "--no-progress", "--out", str(out)]  # fmt: skip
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
