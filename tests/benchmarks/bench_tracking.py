"""Benchmark: real-time factor of the 20 s triangle with BSC, and the full tracking figures (BSC 2000 §3).

Runs the ±0.1° triangle (20 s) under PD, PID and BSC with the papers' gain rules, the circle
and the payload task under PID and BSC, and the torque test; times the BSC triangle (simulated
seconds per wall-clock second, gain-limit search excluded: it is timed separately) and writes
every figure beside the papers'.

    python -m tests.benchmarks.bench_tracking --out out/bench_tracking.json
"""

import argparse
import json
import time
from pathlib import Path

from basesense.diagrams.scenarios.tracking import (
    ElectricTracking,
    IntegralGainLimit,
    RunControllers,
    RunTracking,
    TrackingSummary,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/bench_tracking.json")
    parser.add_argument("--quick", action="store_true", help="the BSC triangle only")
    args = parser.parse_args()
    report = {}
    tri = ElectricTracking(task="triangle", controller="bsc")
    t0 = time.perf_counter()
    limits = {c: IntegralGainLimit(tri, c).tolist() for c in ("pid", "bsc")}
    report["gain_limit_search_s"] = time.perf_counter() - t0
    report["integral_gain_limits_triangle"] = limits
    t0 = time.perf_counter()
    m = RunTracking(tri).metrics
    wall = time.perf_counter() - t0
    report["bsc_triangle"] = {
        "simulated_s": tri.duration,
        "wall_s": wall,
        "real_time_factor": tri.duration / wall,
        "rms_error_deg": m["joints"]["1"]["rms_error_deg"],
        "max_error_deg": m["joints"]["1"]["max_error_deg"],
    }
    print(f"BSC triangle: {tri.duration:g} s simulated in {wall:.1f} s (real-time factor {tri.duration / wall:.2f})")
    if not args.quick:
        for task, controllers in (
            ("triangle", None),
            ("circle", ("pid", "bsc")),
            ("payload", ("pid", "bsc")),
            ("torque", None),
        ):
            s = ElectricTracking(task=task, duration=4.0 if task == "torque" else 20.0)
            report[task] = TrackingSummary(s, RunControllers(s, controllers))
            print(
                task,
                {
                    c: (v["joints"] and {j: round(x["rms_error_deg"], 5) for j, x in v["joints"].items()})
                    or v.get("torque", {}).get("rms_error_Nm")
                    for c, v in report[task]["controllers"].items()
                },
            )
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
