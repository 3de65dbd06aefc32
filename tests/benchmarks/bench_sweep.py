"""Benchmark: sweep throughput with 1 and 2 workers, and peak memory per worker.

The hold scenario (TX90L on the load-cell mount, 1.5 s of simulated settling per point)
over 16 points, run once with one worker and once with two; elapsed time includes the
pool start (each spawned worker imports pydrake once). Writes points per minute, the
speed-up and the largest worker peak RSS.

    python -m tests.benchmarks.bench_sweep --out out/bench_sweep.json [--points 16]
"""

import argparse
import json
import os
import shutil
import tempfile
from pathlib import Path

from diagrams.sweep import RunSweep, SweepSpec


def run(workers: int, points: int, root: Path) -> dict:
    spec = SweepSpec(scenario="hold", grid={"kd_scale": [0.5 + 0.05 * k for k in range(points)]},
                     base=["settle_time=1.5"])  # fmt: skip
    out = root / f"w{workers}"
    shutil.rmtree(out, ignore_errors=True)
    result = RunSweep(spec, out, workers=workers, progress=False)
    s = result.summary
    return {"workers": workers, "points": s["recorded"], "ok": s["ok"], "elapsed_s": s["elapsed_s"],
            "points_per_minute": 60.0 * s["recorded"] / s["elapsed_s"],
            "worker_peak_rss_mib": s["worker_peak_rss_mib_max"]}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/bench_sweep.json")
    parser.add_argument("--points", type=int, default=16)
    args = parser.parse_args()
    root = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    one, two = run(1, args.points, root), run(2, args.points, root)
    speedup = two["points_per_minute"] / one["points_per_minute"]
    result = {"sweep_hold_tx90l": {"cores": os.cpu_count(), "one_worker": one, "two_workers": two,
                                   "speedup_two_over_one": speedup}}  # fmt: skip
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=2))
    r = result["sweep_hold_tx90l"]
    print(f"1 worker {one['points_per_minute']:.1f} pt/min, 2 workers {two['points_per_minute']:.1f} pt/min: "
          f"speed-up {r['speedup_two_over_one']:.2f}x; peak RSS per worker "
          f"{max(one['worker_peak_rss_mib'], two['worker_peak_rss_mib']):.0f} MiB -> {args.out}")
    shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
