"""A study on a Dask cluster started the way a user starts one: ``dask scheduler`` and two ``dask worker`` processes
on 127.0.0.1 (not a LocalCluster inside the test process). One worker is killed while it runs a cycle; the study
must still complete, with the same result as the local executor gives for the same seeds (each point's seed is
derived from the sweep's seed and its index, not from the worker or the order: ``sweep.PointSeed``)."""

import csv
import os
import signal
import threading
import time
from pathlib import Path

import pytest

from basesense.diagrams.analysis.sweep import RESULTS_FILE, SweepExecution
from basesense.diagrams.cli import main
from basesense.diagrams.studies.insertion_envelope import EnvelopeStudyConfig, RunEnvelopeStudy
from basesense.diagrams.studies.mount_design import FIGURES, MountDesignConfig, ScoreDesign
from basesense.plants.mount_spoke_plate import SpokePlateMountConfig
from tests.dask_processes import START_TIMEOUT_S, DaskProcesses

distributed = pytest.importorskip("distributed")


def _study(execution: SweepExecution) -> EnvelopeStudyConfig:
    """Position control (no wrench source: the cheapest cycle), one axis, two cycles a magnitude; a tolerance so
    wide that the bracket's two ends are all it tries: 2 magnitudes, 4 cycles, 2 of them after the kill."""
    return EnvelopeStudyConfig(
        sensors=["none"],
        axes=["lateral"],
        lateral=[2e-4, 2e-3],
        samples=2,
        cycle="insertion",
        chain="ideal",
        rel_tol=0.95,
        seed=3,
        execution=execution,
    )


@pytest.fixture
def cluster():
    """A scheduler and two single-threaded workers, as separate processes; yields (address, {name: process})."""
    with DaskProcesses(workers=2) as running:
        yield running


def _kill_a_busy_worker(address: str, workers: dict, out: Path, stop: threading.Event) -> list:
    """Waits until the study has recorded a cycle and a worker is running one, then kills that worker (SIGKILL: no
    goodbye to the scheduler). Returns [the name killed] (empty if the study ended first)."""
    killed = []
    with distributed.Client(address, timeout=START_TIMEOUT_S) as client:
        while not stop.is_set():
            recorded = any(len(p.read_text().splitlines()) > 1 for p in out.rglob(RESULTS_FILE))
            busy = [a for a, tasks in client.processing().items() if tasks]
            if recorded and busy:
                name = client.scheduler_info()["workers"][busy[0]]["name"]
                os.kill(workers[name].pid, signal.SIGKILL)
                killed.append(name)
                return killed
            time.sleep(0.2)
    return killed


@pytest.mark.slow
def test_an_envelope_on_a_real_cluster_survives_a_killed_worker_and_matches_the_local_run(cluster, tmp_path):
    address, workers = cluster
    out = tmp_path / "dask"
    stop = threading.Event()
    killed: list = []
    killer = threading.Thread(target=lambda: killed.extend(_kill_a_busy_worker(address, workers, out, stop)))
    killer.start()
    try:
        on_cluster = RunEnvelopeStudy(_study(SweepExecution(executor="dask", scheduler=address)), out)
    finally:
        stop.set()
        killer.join()
    assert killed, "the study ended before a worker could be killed mid-cycle"
    assert workers[killed[0]].poll() is not None  # it is dead: its cycle ran again on the other worker
    local = RunEnvelopeStudy(_study(SweepExecution(executor="local", workers=2)), tmp_path / "local")
    for key in ("envelope", "first_failure", "magnitudes_tried", "cycles", "tried"):
        assert on_cluster["none/lateral"][key] == local["none/lateral"][key], key  # the same seeds: identical
    assert on_cluster["none/lateral"]["cycles"] == 4


def test_the_design_study_runs_on_a_real_cluster_with_sweeps_options(cluster, tmp_path, capsys):
    """``basesense design`` with ``--executor dask --scheduler ADDR`` (sweep's options): two plates scored on the
    cluster's workers give the figures the same designs score in this process."""
    address, _ = cluster
    out = tmp_path / "design"
    argv = ["design", "--grid", "thickness=0.008,0.011", "--executor", "dask", "--scheduler", address]
    argv += ["--set", "design.insertion=false", "--set", "design.dynamic=false", "--set", "references=false"]
    assert main([*argv, "--no-progress", "--out", str(out)]) == 0
    capsys.readouterr()
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["status"] for r in rows] == ["ok", "ok"]
    for r, t in zip(rows, (0.008, 0.011), strict=True):
        local = ScoreDesign(MountDesignConfig(mount=SpokePlateMountConfig(thickness=t), insertion=False, dynamic=False))
        for key, unit in FIGURES.items():
            value = float(r[f"{key} [{unit}]"])
            assert value == pytest.approx(local[key], rel=1e-12, nan_ok=True), key
