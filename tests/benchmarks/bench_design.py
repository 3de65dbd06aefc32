"""Benchmark: the base-sensor design study as the issue that asked for it measures it, and its optional columns.

1. The acceptance run: ``basesense design --arm tx90l --mount spoke_plate --grid thickness=0.006:0.012:7`` (every
   figure but the optional ones), its wall time (the target: 10 min on this 2-core machine) and its paper's plate's
   figures beside the study page's.
2. The optional columns on the paper's 8 mm plate alone (``calibration`` and ``envelope``: a reduced-grid calibration
   and a lateral envelope in the design's own worker), their wall time and their figures against the same runs made
   directly: ``RunCalibration`` on the short grid and ``RunEnvelopeStudy`` with the design's settings (the same
   seeds: identical).

    python -m tests.benchmarks.bench_design --out out/bench_design.json [--skip-optional]
"""

import argparse
import json
import tempfile
import time
from pathlib import Path

from basesense.diagrams.analysis.sweep import SweepExecution
from basesense.diagrams.cli import main as cli
from basesense.diagrams.studies.calibration_run import CalibrationRunConfig, RunCalibration
from basesense.diagrams.studies.insertion_envelope import EnvelopeStudyConfig, RunEnvelopeStudy
from basesense.diagrams.studies.mount_design import MountDesignConfig, ScoreDesign


def _acceptance(folder: Path) -> dict:
    t0 = time.perf_counter()
    argv = ["design", "--arm", "tx90l", "--mount", "spoke_plate", "--grid", "thickness=0.006:0.012:7"]
    assert cli([*argv, "--no-progress", "--out", str(folder)]) == 0
    wall = time.perf_counter() - t0
    rows = {r["name"]: r for r in json.loads((folder / "design.json").read_text())["rows"]}
    paper = rows["paper 8 mm plate"]
    keep = ("ee_force_floor_N", "lowest_mode_hz", "tcp_sag_stretched_mm", "strength_factor")
    return {"wall_time_s": wall, "designs": len(rows), "paper_8mm": {k: paper[k] for k in keep}}


def _optional(folder: Path) -> dict:
    t0 = time.perf_counter()
    figures = ScoreDesign(MountDesignConfig(insertion=False, dynamic=False, calibration=True, envelope=True))
    wall = time.perf_counter() - t0
    direct_cal = RunCalibration(
        CalibrationRunConfig(sensor="spoke_plate", short=True, execution=SweepExecution("serial")),
        folder / "calibration",
        progress=False,
    )["validation"]["rms_error"]
    direct_env = RunEnvelopeStudy(
        EnvelopeStudyConfig(
            sensors=["spoke_plate"],
            axes=["lateral"],
            samples=2,
            cycle="insertion",
            chain="ideal",
            rel_tol=0.2,
            execution=SweepExecution(workers=2),
        ),
        folder / "envelope",
    )["spoke_plate/lateral"]["envelope"]
    return {
        "wall_time_s": wall,
        "design": {k: figures[k] for k in ("calibration_f_z_rms_N", "calibration_M_rms_Nm", "envelope_lateral_mm")},
        "direct": {
            "calibration_f_z_rms_N": direct_cal["f_Bz"],
            "calibration_M_rms_Nm": max(direct_cal["M_Bx"], direct_cal["M_By"]),
            "envelope_lateral_mm": 1e3 * direct_env,
        },
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/bench_design.json")
    parser.add_argument("--skip-optional", action="store_true", help="the acceptance run alone")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="basesense-bench-design-") as tmp:
        result = {"acceptance": _acceptance(Path(tmp) / "design")}
        if not args.skip_optional:
            result["optional"] = _optional(Path(tmp))
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=1))
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
