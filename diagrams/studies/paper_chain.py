"""The base sensor's chain as Gattringer et al. 2021 ran it, identified for an insertion.

The insertion's ``chain: paper`` needs two things identified, as the paper did before its tool-change cycles:

1. **The sensor's calibration** (eqs. 8, 14, 17): ``IdentifiedCalibration`` runs the calibration run of
   ``diagrams/studies/calibration_run.py`` (the paper's pose grid, the held joint-2 motor torque as the
   reference, least squares) on the physical sensor ``seed`` and caches the result on disk, keyed by the sensor,
   the seed and the source of the modules that define the sensor and the identification (a changed sensor
   model or identification is a new key; other edits reuse it).
2. **The eq. 20 static model along the task's path**: ``FitInsertionStaticModel`` puts the arm (tool in the
   gripper, no contact) at rest at poses along the insertion's path, reads the cells through their bridges
   (noise-free: the paper's measurements were averaged) and the identified calibration, and fits
   h_B,red = S r_BE + h0 (eq. 20 with an intercept, ``systems/calibration.py``) against the model TCP position at
   the encoder angles, as the compensator evaluates it in the loop. The insertion's path is vertical, which
   leaves S's x and y columns unidentified (the fit says so); the admittance moves the TCP sideways, where the
   arm's own base moment changes by m g Δx ≈ 1 N·m per mm, so poses also step ``lateral`` to either side in x and
   y, at three heights from the start up (5 mm apart), where the tool clears the holder (inside the bore a
   lateral step would be a contact): together they span the region the insertion moves through.

Both base sensors: the load cells (eq. 8) and the spoke plate (eq. 14, with the payload poses of correction (b)
that the plate's calibration run adds).

``PaperChainOverrides`` returns both as ``key=value`` overrides of an ``InsertionScenario``.

Examples:
    >>> from basesense.diagrams.scenarios.insertion import InsertionScenario
    >>> from basesense.diagrams.studies.paper_chain import FitInsertionStaticModel
    >>> s = InsertionScenario(sensor="load_cells")
    >>> cal = s.sensor.bridges.true_calibration()
    >>> fit = FitInsertionStaticModel(s, cal, points=5)
    >>> fit.parameters.size
    12
"""

import fcntl
import hashlib
import json
import tempfile
from dataclasses import asdict
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from basesense.diagrams.scenarios.insertion import (
    R_WTCP,
    ControllerModel,
    InsertionScenario,
    MakeInsertionDiagram,
    TcpHeights,
)
from basesense.diagrams.studies.calibration_run import CalibrationRunConfig, RunCalibration
from basesense.plants.validation import ConfigError, check_choice
from basesense.systems.base_wrench_reconstruction import BaseWrenchReconstruction
from basesense.systems.calibration import FitStaticPathModel, LeastSquaresResult, PlateCalibration
from basesense.systems.differential_ik import SolvePose

#: The modules whose source keys the cached calibration (relative to the package root).
_CALIBRATION_SOURCES = (
    "systems/calibration.py",
    "systems/load_cell_bridges.py",
    "systems/strain_gauge_plate.py",
    "systems/bridge_electronics.py",
    "plants/mount_load_cells.py",
    "plants/mount_spoke_plate.py",
    "plants/spoke_plate_fe.py",
    "diagrams/studies/calibration_run.py",
    "diagrams/scenarios/calibration_pose.py",
)

#: The base sensors the paper's chain runs on.
PAPER_CHAIN_SENSORS = ("load_cells", "spoke_plate")


def CalibrationCacheDir() -> Path:
    """Where identified calibrations are kept (the system's temporary folder)."""
    return Path(tempfile.gettempdir()) / "basesense_calibration"


def CalibrationKey(config: CalibrationRunConfig) -> str:
    """The cache key of a calibration run: its config and the source of the modules that define the sensor and the
    identification (``_CALIBRATION_SOURCES``); not where it ran (``execution``: the same poses, the same seeds)."""
    what = {k: v for k, v in asdict(config).items() if k != "execution"}
    digest = hashlib.sha256(json.dumps(what, sort_keys=True).encode())
    root = Path(__file__).resolve().parents[2]
    for name in _CALIBRATION_SOURCES:
        digest.update((root / name).read_bytes())
    return digest.hexdigest()[:20]


def CachedCalibrationRun(config: CalibrationRunConfig, cache_dir=None, *, progress: bool = False) -> tuple[dict, Path]:
    """``RunCalibration(config)``'s metrics (as ``metrics.json`` holds them) and its folder, run once per key
    (``CalibrationKey``) under ``cache_dir`` (default ``CalibrationCacheDir()``) and read back after.

    Processes that ask for the same key at once (parallel tests, a notebook beside them) take turns on a lock file
    beside the folder: the first runs it, the others read its result.
    """
    config.validate()
    folder = Path(cache_dir or CalibrationCacheDir()) / f"{config.sensor}_seed{config.seed}_{CalibrationKey(config)}"
    folder.parent.mkdir(parents=True, exist_ok=True)
    metrics = folder / "metrics.json"
    with open(folder.with_name(folder.name + ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes, or the process ends
        if not metrics.exists():
            RunCalibration(config, folder, progress=progress)
    return json.loads(metrics.read_text()), folder


def IdentifiedCalibration(sensor: str = "load_cells", seed: int = 0, cache_dir=None, *, progress: bool = False) -> dict:
    """A base sensor's calibration identified by the paper's calibration run on physical sensor ``seed``.

    Returns, for the load cells, {"k_w": gains [N/V] (3), "d_w": offsets [N] (3)}, for the plate {"S_m": sensor
    matrix (3 x 4) [N/V, N·m/V], "h_off": offsets (3) [N, N·m], "parameters": the 15 of ``PLATE_NAMES``}; both
    with "validation_rms": the run's held-out RMS error per component [N, N·m] and "folder": where the run lives.
    The first call runs the calibration (minutes on two cores; the plate's grid is larger); later calls read the
    cache.
    """
    check_choice("sensor", sensor, PAPER_CHAIN_SENSORS)
    report, folder = CachedCalibrationRun(
        CalibrationRunConfig(sensor=sensor, seed=int(seed)), cache_dir, progress=progress
    )
    p = np.asarray(report["fit"]["parameters"], float)
    common = {"validation_rms": report["validation"]["rms_error"], "folder": str(folder)}
    if sensor == "load_cells":
        return {"k_w": p[0:6:2], "d_w": p[1:6:2], **common}
    return {**PlateCalibration(p), "parameters": p[:15], **common}


def FitInsertionStaticModel(
    s: InsertionScenario, calibration: dict, points: int = 5, *, lateral: float = 2e-3
) -> LeastSquaresResult:
    """Eq. 20 fitted along the insertion's path: ``points`` heights from the start to the seated height, and at the
    start and 5 and 10 mm above it four points ``lateral`` [m] beside the path in ±x, ±y (module docstring);
    ``calibration`` reads the sensor: the cells' {"k_w", "d_w"} or the plate's {"S_m", "h_off"}."""
    if s.sensor.KIND not in PAPER_CHAIN_SENSORS:
        raise ConfigError(
            f"sensor: the eq. 20 path model is fitted on a base sensor {PAPER_CHAIN_SENSORS}, not {s.sensor.KIND!r}"
        )
    if points < 2 or not lateral > 0:
        raise ConfigError(f"points: {points}, lateral: {lateral}; eq. 20 needs two heights and a lateral step > 0")
    diagram, hd = MakeInsertionDiagram(s)
    station, taught = hd["station"], hd["taught"]
    model = ControllerModel(s)  # its own: the diagram's systems set the loop's model while they initialize
    if s.sensor.KIND == "load_cells":
        bridges, load = s.sensor.bridges.bridge_model(), "true_cell_forces"
        rec = BaseWrenchReconstruction.ForLoadCells(calibration["k_w"], calibration["d_w"], s.station.mount.theta1())
    else:
        bridges, load = s.sensor.bridges.bridge_voltages, "true_gauge_strains"
        rec = BaseWrenchReconstruction.ForPlate(calibration["S_m"], calibration["h_off"])
    rec_ctx = rec.CreateDefaultContext()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    sd = diagram.GetSubsystemByName("station")
    z0, z1 = TcpHeights(s)
    q, r_BE, h = hd["q_start"], [], []
    steps = [(lateral, 0.0), (-lateral, 0.0), (0.0, lateral), (0.0, -lateral)]
    poses = [(z, (0.0, 0.0)) for z in np.linspace(z0, z1, points)]
    poses += [(z0 + dz, d) for dz in (0.0, 5e-3, 10e-3) for d in steps]
    for z, (dx, dy) in poses:
        q = SolvePose(model, np.r_[s.holder_position[0] + dx, s.holder_position[1] + dy, z] + taught, R_WTCP, q)
        station.SetInitialState(ctx, q0=q, mount_at_rest=True)
        sim.Initialize()  # the friction anchors take the rest pose (else their presliding springs pull to 0)
        u, _ = bridges(sd.GetOutputPort(load).Eval(sd.GetMyContextFromRoot(ctx)))
        rec.GetInputPort("voltages").FixValue(rec_ctx, u)
        h.append(rec.GetOutputPort("h_B_red").Eval(rec_ctx))
        model.set_q(q)  # the encoders: the motors stand at q
        r_BE.append(model.p_BoEo())
    return FitStaticPathModel(np.array(r_BE), np.array(h))


def PaperChainOverrides(s: InsertionScenario, cache_dir=None, points: int = 5, *, progress: bool = False) -> list[str]:
    """``key=value`` overrides that put ``s`` (load cells or spoke plate) on the paper's chain: ``chain=paper``,
    the identified calibration of its physical sensor (``s.sensor.bridges.seed``) and the eq. 20 model along its
    path."""
    check_choice("sensor", s.sensor.KIND, PAPER_CHAIN_SENSORS)
    cal = IdentifiedCalibration(s.sensor.KIND, s.sensor.bridges.seed, cache_dir, progress=progress)
    fit = FitInsertionStaticModel(s, cal, points)

    def vec(x) -> str:
        return "[" + ", ".join(f"{v:.12g}" for v in np.asarray(x, float)) + "]"

    if s.sensor.KIND == "load_cells":
        calibration = f"sensor.calibration={{k_w: {vec(cal['k_w'])}, d_w: {vec(cal['d_w'])}}}"
    else:
        calibration = f"sensor.calibration={vec(cal['parameters'])}"
    return ["chain=paper", calibration, f"static_model={vec(fit.parameters)}"]
