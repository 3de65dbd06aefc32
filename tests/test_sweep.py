"""Sweeps: determinism across executors, resume after Ctrl-C, worker death, and the hold loop's limit."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

from basesense.diagrams.analysis.configs import DumpConfig
from basesense.diagrams.analysis.plots import PlotSweep1D, PlotSweep2D, StabilityBoundary1D
from basesense.diagrams.analysis.registry import GetScenario, MakeConfig
from basesense.diagrams.analysis.stability import StabilityLimit
from basesense.diagrams.analysis.sweep import (
    LoadSweep,
    ParseGridArgument,
    PointSeed,
    RunSweep,
    SweepExecution,
    SweepSpec,
)
from basesense.diagrams.scenarios.single_joint import SingleJointScenario
from basesense.diagrams.scenarios.static import StaticScenario
from basesense.plants.station import StationConfig
from basesense.plants.validation import ConfigError
from tests.test_linearize import _zoh_closed_form

ROOT = Path(__file__).resolve().parents[1]
# kd from well inside to past the sampled limit 2J/h = 250 N·m·s/rad of this joint.
SINGLE = SweepSpec(
    scenario="single_joint", grid={"kd": [5.0, 120.0, 240.0, 260.0, 400.0], "kp": [100.0, 300.0]}, base="duration: 0.3"
)
SIGNATURE = ("point_id", "status", "seed", "kd", "kp", "final_error_rad", "overshoot", "max_abs_angle_rad")


def _signature(result):
    return [
        tuple((r[k] if not isinstance(r[k], float) or np.isfinite(r[k]) else "nan") for k in SIGNATURE)
        for r in result.rows
    ]


def test_grid_points_seeds_and_arguments():
    assert ParseGridArgument("kd=1:3:3") == ("kd", [1.0, 2.0, 3.0])
    assert ParseGridArgument("station.mount=six_axis,ideal") == ("station.mount", ["six_axis", "ideal"])
    assert len(SINGLE.points()) == 10 and SINGLE.points()[1] == {"kd": 5.0, "kp": 300.0}
    assert PointSeed(7, 3) == PointSeed(7, 3) != PointSeed(7, 4)
    r = SweepSpec(scenario="single_joint", random={"kd": [1.0, 2.0]}, samples=4, seed=5)
    assert r.points() == SweepSpec(scenario="single_joint", random={"kd": [1.0, 2.0]}, samples=4, seed=5).points()
    assert all(1.0 <= p["kd"] <= 2.0 for p in r.points())
    with pytest.raises(ConfigError, match="kd: expected float"):
        SweepSpec(scenario="single_joint", grid={"kd": ["x"]}).validate()
    with pytest.raises(ConfigError, match="scenario: 'nope'"):
        SweepSpec(scenario="nope", grid={"kd": [1.0]}).validate()
    with pytest.raises(ConfigError, match="kq: no such field"):
        MakeConfig(GetScenario("single_joint"), "kq: 1")


def test_same_results_local_pool_and_dask_local_cluster(tmp_path):
    pytest.importorskip("distributed")
    local = RunSweep(SINGLE, tmp_path / "local", executor="local", workers=2, progress=False)
    dask = RunSweep(SINGLE, tmp_path / "dask", executor="dask", workers=2, progress=False)
    assert _signature(local) == _signature(dask)
    statuses = {(r["kd"], r["kp"]): r["status"] for r in local.rows}
    # The simulated verdict follows the sampled loop's limit kd ≈ 2J/h = 250.
    assert all(statuses[(kd, kp)] == "ok" for kd in (5.0, 120.0, 240.0) for kp in (100.0, 300.0))
    assert all(statuses[(kd, kp)] == "unstable" for kd in (260.0, 400.0) for kp in (100.0, 300.0))
    unstable = next(r for r in local.rows if r["status"] == "unstable")
    assert "diverged" in unstable["message"] and "at t =" in unstable["message"]
    header = json.loads((tmp_path / "local" / "sweep.json").read_text())
    assert header["versions"]["drake"] and header["spec"]["grid"]["kd"][0] == 5.0
    assert 0 < local.summary["worker_peak_rss_mib_max"] < 1536


def test_serial_executor_runs_the_points_here_with_the_pools_results(tmp_path):
    """``serial``: every point in this process (a thread beside the caller, one at a time), the local pool's
    figures for the same seeds; a worker count is refused with it (there are none)."""
    local = RunSweep(SINGLE, tmp_path / "local", executor="local", workers=2, progress=False)
    serial = RunSweep(SINGLE, tmp_path / "serial", executor="serial", progress=False)
    assert _signature(serial) == _signature(local)
    assert {r["worker_peak_rss_mib"] for r in serial.rows} and all(r["attempts"] == 1 for r in serial.rows)
    with pytest.raises(ConfigError, match="^workers: serial"):
        SweepExecution(executor="serial", workers=2).validate()


def test_interrupted_sweep_resumes_to_the_same_results(tmp_path):
    full = RunSweep(SINGLE, tmp_path / "full", workers=1, progress=False)
    out = tmp_path / "cut"
    cmd = [
        sys.executable,
        "-m",
        "basesense.diagrams",
        "sweep",
        "single_joint",
        "--grid",
        "kd=5,120,240,260,400",
        "--grid",
        "kp=100,300",
        "--set",
        "duration=0.3",
        "--workers",
        "1",
        "--no-progress",
        "--out",
        str(out),
    ]
    proc = subprocess.Popen(cmd, cwd=ROOT, start_new_session=True, stderr=subprocess.PIPE, text=True)
    results = out / "results.csv"
    t0 = time.time()
    while time.time() - t0 < 120:
        if results.exists() and len(results.read_text().splitlines()) >= 3:  # header + 2 points
            break
        time.sleep(0.05)
    workers = psutil.Process(proc.pid).children(recursive=True)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C reaches the whole process group
    proc.wait(timeout=60)
    err = proc.stderr.read()
    assert proc.returncode == 130 and "interrupted" in err and "--resume continues" in err, err
    assert "Traceback" not in err, err  # neither the main process's nor a worker's
    _, alive = psutil.wait_procs(workers, timeout=10)
    assert not alive, "the workers must end with the sweep"
    partial = LoadSweep(out)
    assert 2 <= len(partial.rows) < 10, "the interruption must leave a partial, readable file"
    assert results.read_text().endswith("\n")
    with pytest.raises(ConfigError, match="already recorded"):
        RunSweep(SINGLE, out, workers=1, progress=False)
    resumed = RunSweep(SINGLE, out, workers=1, resume=True, progress=False)
    assert _signature(resumed) == _signature(full)
    other = SweepSpec(scenario="single_joint", grid={"kd": [5.0]}, base="duration: 0.3")
    with pytest.raises(ConfigError, match="different sweep"):
        RunSweep(other, out, resume=True, progress=False)


def test_workers_of_a_killed_sweep_do_not_outlive_it(tmp_path):
    """SIGKILL of the main process (no cleanup can run): the workers notice their parent is gone and exit
    (within their 0.5 s watch period; 10 s allows for a loaded machine) instead of running on as orphans."""
    cmd = [
        sys.executable,
        "-m",
        "basesense.diagrams",
        "sweep",
        "tests.sweep_crash_scenario:SPEC",
        "--grid",
        "value=1,2,3,4,5,6",
        "--set",
        "sleep=30",
        "--workers",
        "2",
        "--no-progress",
        "--out",
        str(tmp_path / "k"),
    ]
    proc = subprocess.Popen(cmd, cwd=ROOT, start_new_session=True, stderr=subprocess.DEVNULL)
    t0 = time.time()
    workers = []
    while time.time() - t0 < 120 and len(workers) < 2:
        children = psutil.Process(proc.pid).children(recursive=True)
        workers = [c for c in children if "spawn_main" in " ".join(c.cmdline())]
        time.sleep(0.2)
    assert len(workers) >= 2, "the sweep's workers did not start"
    proc.kill()
    proc.wait(timeout=10)
    _, alive = psutil.wait_procs(workers, timeout=10)
    assert not alive, [p.pid for p in alive]


def test_a_worker_that_dies_is_retried_once_then_recorded_failed(tmp_path):
    # Point 4 is still running when point 3 kills the pool: it must not pay for it.
    spec = SweepSpec(
        scenario="tests.sweep_crash_scenario:SPEC",
        grid={"value": [1.0, 2.0, 3.0, 4.0]},
        base="{crash_at: 3.0, sleep: 0.5}",
    )
    result = RunSweep(spec, tmp_path / "crash", workers=2, progress=False)
    by_value = {r["value"]: r for r in result.rows}
    assert by_value[3.0]["status"] == "failed" and by_value[3.0]["attempts"] == 2
    assert "worker died" in by_value[3.0]["message"]
    for v in (1.0, 2.0, 4.0):
        assert by_value[v]["status"] == "ok" and by_value[v]["square"] == v * v


@pytest.mark.slow
def test_hold_sweep_straddling_the_linearized_limit_marks_the_points_past_it_unstable(tmp_path):
    base = DumpConfig(StaticScenario(station=StationConfig(friction_enabled=False), settle_time=1.2))
    limit = StabilityLimit("hold", "kd_scale", 1.0, 8.0, base=base, rel_tol=1e-3)
    factors = 1 + 0.05 * (np.arange(-2, 2) + 0.5)  # 0.925, 0.975, 1.025, 1.075: step 5 % of the limit
    spec = SweepSpec(
        scenario="hold", grid={"kd_scale": [float(limit.value * f) for f in factors]}, base=base, linearize=True
    )
    result = RunSweep(spec, tmp_path / "hold", workers=2, progress=False)
    for r, f in zip(result.rows, factors, strict=True):
        expected = "ok" if f < 1 else "unstable"
        assert r["status"] == expected, (r["kd_scale"], r["message"])
        assert r["lin_verdict"] == ("stable" if f < 1 else "unstable")


def test_sweep_plots_and_the_linearized_boundary_of_the_single_joint(tmp_path):

    spec = SweepSpec(
        scenario="single_joint",
        grid={"kd": [150.0, 230.0, 270.0, 350.0], "kp": [0.0, 200.0]},
        base="{duration: 0.3, damping: 0.0}",
        linearize=True,
    )
    result = RunSweep(spec, tmp_path / "plots", workers=2, progress=False)
    rows = [r for r in result.rows if r["kp"] == 200.0]
    boundary = StabilityBoundary1D([r["kd"] for r in rows], [r["lin_spectral_radius"] for r in rows])

    # The delayed derivative loop's pole leaves |z| = 1 near kd = 2J/h (exactly so for kp = b = 0):
    # the interpolated crossing lies in the grid cell that holds it.
    # Independently: the zero-order-hold closed form of the same loop (tests/test_linearize.py), its spectral
    # radius at the grid's two kd either side, interpolated as the boundary is: equal to 1e-6 (the engine's
    # matrices match the closed form to 1e-9); and the closed form's own crossing inside that cell.
    def radius(kd):
        s = SingleJointScenario(inertia=0.05, damping=0.0, kp=200.0, kd=kd, period=4e-4)
        return np.max(np.abs(np.linalg.eigvals(_zoh_closed_form(s)[0])))

    r_lo, r_hi = radius(230.0), radius(270.0)
    expected = 230.0 + (1.0 - r_lo) / (r_hi - r_lo) * 40.0
    assert len(boundary) == 1 and boundary[0] == pytest.approx(expected, abs=1e-6)
    assert r_lo < 1.0 < r_hi
    assert all((r["status"] == "ok") == (r["lin_verdict"] == "stable") for r in rows)
    # Without kp the angle is a free integrator: z = 1 exactly, "marginal" below the limit.
    free = [r for r in result.rows if r["kp"] == 0.0]
    assert [r["lin_verdict"] for r in free] == ["marginal", "marginal", "unstable", "unstable"]
    fig = PlotSweep1D(result, "kd", "overshoot", path=tmp_path / "curve.png")
    assert fig.axes and (tmp_path / "curve.png").stat().st_size > 1000  # returns the Figure, writes the PNG
    PlotSweep2D(result, "kd", "kp", "overshoot", path=tmp_path / "map.png")
    assert (tmp_path / "map.png").stat().st_size > 1000


def test_a_studys_parts_run_at_once_on_a_cluster_and_one_after_another_locally():
    """RunConcurrently: on a Dask (or any given) executor every part is in flight together, so a part that waits
    for another to start finishes; locally they run in order. A barrier of two parts proves the overlap: run one
    after another, the first would wait forever (here: its 10 s timeout, then BrokenBarrierError)."""
    import threading
    from concurrent.futures import ThreadPoolExecutor

    from basesense.diagrams.analysis.sweep import RunConcurrently

    barrier = threading.Barrier(2, timeout=10.0)
    order = []

    def part(name):
        def run():
            barrier.wait()
            order.append(name)
            return name.upper()

        return run

    with ThreadPoolExecutor(1) as executor:  # stands for the cluster's executor: only its type matters here
        told = []
        done = RunConcurrently({"a": part("a"), "b": part("b")}, executor, lambda k, r: told.append((k, r)))
    assert list(done.items()) == [("a", "A"), ("b", "B")] and sorted(told) == [("a", "A"), ("b", "B")]
    local = []
    assert RunConcurrently({"x": lambda: local.append("x"), "y": lambda: local.append("y")}, "local") == {
        "x": None,
        "y": None,
    }
    assert local == ["x", "y"]


def test_a_cluster_gets_every_point_at_once(tmp_path, monkeypatch):
    """On Dask (or any executor given to RunSweep) every point is submitted at once, so a cluster of many workers has
    work; the local pool gets one a worker, so that a point that kills its worker is known. Ten stand-in points that
    each wait for all ten to be running pass only if all ten were submitted together (a barrier; one a core would
    leave it waiting until its 10 s timeout, and every point failed)."""
    import threading
    from concurrent.futures import ThreadPoolExecutor

    from basesense.diagrams.analysis import sweep

    barrier = threading.Barrier(len(SINGLE.points()), timeout=10.0)

    def waits_for_all(scenario, base, values, seed, linearize=False):
        barrier.wait()
        return {"status": "ok", "message": "", "metrics": {}, "wall_time_s": 0.0, "worker_peak_rss_mib": 1.0}

    monkeypatch.setattr(sweep, "RunPoint", waits_for_all)
    with ThreadPoolExecutor(len(SINGLE.points())) as executor:
        result = RunSweep(SINGLE, tmp_path / "all", executor=executor, progress=False)
    assert [r["status"] for r in result.rows] == ["ok"] * len(SINGLE.points())
