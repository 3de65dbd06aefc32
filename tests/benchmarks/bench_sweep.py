"""Benchmark: sweep throughput with 1 and 2 workers, and peak memory per worker.

The hold scenario (TX90L on the load-cell mount, 1.5 s of simulated settling per point)
over 24 points, run with one worker and with two, three times interleaved (this 2-vCPU
machine's speed varies by ±15 % from run to run; medians are reported). Reports points per minute end
to end (including the pool start: each spawned worker imports pydrake once, about 2 s)
and in steady state (workers / mean wall time of a point), the speed-ups, and the
largest worker peak RSS.

    python -m tests.benchmarks.bench_sweep --out out/bench_sweep.json [--points 24 --repeats 3]
"""

import argparse
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from basesense.diagrams.analysis.sweep import RunSweep, SweepSpec


def run(workers: int, points: int, root: Path) -> dict:
    spec = SweepSpec(
        scenario="hold", grid={"kd_scale": [0.5 + 1.4 * k / points for k in range(points)]}, base="settle_time: 1.5"
    )
    out = root / f"w{workers}"
    shutil.rmtree(out, ignore_errors=True)
    result = RunSweep(spec, out, workers=workers, progress=False)
    s = result.summary
    return {
        "workers": workers,
        "points": s["recorded"],
        "ok": s["ok"],
        "elapsed_s": s["elapsed_s"],
        "points_per_minute": 60.0 * s["recorded"] / s["elapsed_s"],
        "steady_points_per_minute": 60.0 * workers / s["mean_point_wall_time_s"],
        "mean_point_wall_time_s": s["mean_point_wall_time_s"],
        "worker_peak_rss_mib": s["worker_peak_rss_mib_max"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/bench_sweep.json")
    parser.add_argument("--points", type=int, default=24)
    parser.add_argument("--repeats", type=int, default=3, help="interleaved 1- and 2-worker runs; medians reported")
    args = parser.parse_args()
    root = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    runs = {1: [], 2: []}
    for _ in range(args.repeats):  # interleaved, so that a slow spell of the machine hits both
        for workers in (1, 2):
            runs[workers].append(run(workers, args.points, root))
    ratios = [b["points_per_minute"] / a["points_per_minute"] for a, b in zip(runs[1], runs[2], strict=True)]
    steady = [
        b["steady_points_per_minute"] / a["steady_points_per_minute"] for a, b in zip(runs[1], runs[2], strict=True)
    ]
    result = {
        "sweep_hold_tx90l": {
            "cores": os.cpu_count(),
            "points": args.points,
            "repeats": args.repeats,
            "one_worker": runs[1],
            "two_workers": runs[2],
            "speedup_two_over_one_median": float(np.median(ratios)),
            "speedup_two_over_one_all": ratios,
            "steady_speedup_median": float(np.median(steady)),
            "points_per_minute_median": {
                "1": float(np.median([r["points_per_minute"] for r in runs[1]])),
                "2": float(np.median([r["points_per_minute"] for r in runs[2]])),
            },
            "worker_peak_rss_mib_max": max(r["worker_peak_rss_mib"] for r in runs[1] + runs[2]),
        }
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=2))
    r = result["sweep_hold_tx90l"]
    ppm = r["points_per_minute_median"]
    print(
        f"median of {args.repeats}: 1 worker {ppm['1']:.1f} pt/min, 2 workers {ppm['2']:.1f} pt/min, speed-up "
        f"{r['speedup_two_over_one_median']:.2f}x (runs: {', '.join(f'{x:.2f}' for x in ratios)}; steady state "
        f"{r['steady_speedup_median']:.2f}x); peak RSS per worker {r['worker_peak_rss_mib_max']:.0f} MiB "
        f"-> {args.out}"
    )
    shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
