"""Recordings: ``--meshcat-record`` writes a self-contained animation that draws the arm (rendered in headless
Chromium where one is installed), recording does not change the run, a command with several runs keeps the last,
and ``--meshcat`` survives a closed standard input."""

import base64
import json
import os
import re
import shutil
import subprocess
import sys

import msgpack
import numpy as np
import pytest
from matplotlib import image
from pydrake.geometry import StartMeshcat

from basesense.diagrams.analysis.recording import CAMERA, MeshcatRecording
from basesense.diagrams.cli import main
from basesense.diagrams.scenarios.static import RunStatic, StaticScenario

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
#: How the project's machine check starts Chromium headless (no GPU: WebGL through SwiftShader), with no network.
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=800,600",
    "--virtual-time-budget=5000",
]


def _animation_seconds(html) -> float:
    """The length of the animation a static page holds [s]: its last key frame over the clip's rate (the page's
    commands are base64 msgpack, Meshcat's wire format)."""
    text = html.read_text()
    for data in re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", text):
        command = msgpack.unpackb(base64.b64decode(data), raw=False, strict_map_key=False)
        if command.get("type") == "set_animation":
            clips = [a["clip"] for a in command["animations"]]
            return max(track["keys"][-1]["time"] / clip["fps"] for clip in clips for track in clip["tracks"])
    raise AssertionError(f"{html}: no animation")


def _render(html, png, profile) -> np.ndarray:
    """The page at ``html`` as Chromium draws it: 600 x 800 x 3 in [0, 1]."""
    flags = [*CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--screenshot={png}", html.as_uri()]
    subprocess.run([CHROMIUM, *flags], check=True, capture_output=True, timeout=120)
    return image.imread(png)[..., :3]


@pytest.mark.skipif(CHROMIUM is None, reason="no Chromium on this machine (Debian: apt-get install chromium)")
def test_the_recording_of_an_insertion_opens_offline_and_shows_the_arm(tmp_path, capsys):
    html = tmp_path / "insertion.html"
    assert main(["insert", "--dx", "5e-4", "--meshcat-record", str(html), "--out", str(tmp_path / "run")]) == 0
    text = html.read_text()
    # Offline: no script or style is fetched (the viewer is inlined); the render below runs with no network.
    assert not re.search(r'<(script|link)[^>]+(src|href)="https?://', text)
    empty = tmp_path / "empty.html"
    meshcat = StartMeshcat()
    meshcat.SetCameraPose(*CAMERA)
    empty.write_text(meshcat.StaticHtml())
    drawn = _render(html, tmp_path / "insertion.png", tmp_path / "profile_a")
    blank = _render(empty, tmp_path / "empty.png", tmp_path / "profile_b")
    differs = np.abs(drawn - blank).max(axis=2) > 0.15  # the yellow arm on the grey floor: > 0.3 in blue
    # From this camera the TX90L, its tool and the toolholder cover 2.6 % of the view (measured once); the rest
    # of the two pages is the same scene, pixel for pixel. 1 % leaves room for another pose or renderer.
    assert differs.mean() > 0.01, differs.mean()


def test_recording_does_not_change_the_run(tmp_path):
    """The visualizer publishes on the station's step grid: the run is the same to the last bit."""
    args = ["run", "hold", "--set", "settle_time=0.3"]  # the static loop, without its modes
    assert main([*args, "--out", str(tmp_path / "plain")]) == 0
    assert main([*args, "--meshcat-record", str(tmp_path / "a.html"), "--out", str(tmp_path / "recorded")]) == 0
    plain, recorded = (json.loads((tmp_path / d / "metrics.json").read_text()) for d in ("plain", "recorded"))
    assert plain == recorded
    assert (tmp_path / "a.html").stat().st_size > 1e6  # the viewer's scripts and the arm's meshes, inlined


def _per_step_samples(recording: bool) -> np.ndarray:
    """Sample times of a per-step logger on the TX90L's held station over 0.1 s [s]."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

    from basesense.plants.station import MakeStation, StationConfig

    def run():
        station = MakeStation(StationConfig(arm="tx90l", friction_enabled=False))
        builder = DiagramBuilder()
        sd = builder.AddNamedSystem("station", station.diagram)
        hold = builder.AddSystem(ConstantVectorSource(np.zeros(6)))
        builder.Connect(hold.get_output_port(), sd.GetInputPort("motor_torque_command"))
        logger = LogVectorOutput(sd.GetOutputPort("joint_state"), builder)  # per step: no period
        diagram = builder.Build()
        simulator = Simulator(diagram)
        simulator.AdvanceTo(0.1)
        return logger.FindLog(simulator.get_context()).sample_times()

    if not recording:
        return run()
    with MeshcatRecording():
        return run()


def test_the_visualizer_adds_no_step_to_a_run():
    """A publish between two plant steps would be a step of its own: a per-step logger (or event) would see it. The
    visualizer publishes on the station's step grid, so the run has the same steps drawn or not."""
    np.testing.assert_array_equal(_per_step_samples(True), _per_step_samples(False))


def test_a_command_with_several_runs_keeps_the_last(tmp_path, capsys):
    long, short = StaticScenario(), StaticScenario()
    long.settle_time, short.settle_time = 0.6, 0.2
    with MeshcatRecording(record_to=tmp_path / "two.html") as recording:
        RunStatic(long, with_modes=False)
        RunStatic(short, with_modes=False)
    assert recording.stations == 2 and recording.runs == 2
    with MeshcatRecording(record_to=tmp_path / "one.html"):
        RunStatic(long, with_modes=False)
    # The animation spans the second run only (one publish period, 1/32 s, of rounding): without the restart it
    # would keep the first's longer run, as the recording of that run alone does.
    short_run, long_run = _animation_seconds(tmp_path / "two.html"), _animation_seconds(tmp_path / "one.html")
    assert long_run - short_run == pytest.approx(0.4, abs=1 / 32), (short_run, long_run)


def test_meshcat_survives_a_closed_standard_input(tmp_path):
    out = tmp_path / "run"
    command = [sys.executable, "-m", "basesense.diagrams", "static", "--meshcat", "--set", "settle_time=0.2"]
    done = subprocess.run(
        [*command, "--out", str(out)], capture_output=True, text=True, timeout=300, preexec_fn=lambda: os.close(0)
    )
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr and "meshcat: http" in done.stdout
