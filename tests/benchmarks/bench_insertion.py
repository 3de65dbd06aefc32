"""Benchmark: wall time of the tool change per wrench source, and of its Monte Carlo.

Per source (none, ee_ft, load_cells, spoke_plate): one cycle to subtask 6 computing and caching
subtasks 1-4, then the same cycle restored from the cache (what every Monte Carlo cycle costs:
subtasks 5 and 6). Then a Monte Carlo of ``--cycles`` insertions (load cells, lateral
misalignment uniform in [0, 1.5 mm], random direction) through the sweep runner on every core,
timed, and its cost extrapolated to the paper's 287 cycles.

    python -m tests.benchmarks.bench_insertion --out out/bench_insertion.json [--cycles 287]
"""

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from basesense.diagrams.analysis.sweep import RunSweep, SweepSpec
from basesense.diagrams.scenarios.insertion import MountForSensor
from basesense.diagrams.scenarios.tool_change import RunToolChange, ToolChangeScenario
from basesense.diagrams.studies.insertion_envelope import SampledCases

SUBTASKS_CACHED = ("1_approach", "2_engage", "3_unlock", "4_lift")


def _scenario(sensor: str) -> ToolChangeScenario:
    s = ToolChangeScenario(dx=5e-4, stop_after=6)
    s.insertion.sensor = sensor
    s.insertion.station.mount = MountForSensor(sensor)
    return s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/bench_insertion.json")
    parser.add_argument("--cycles", type=int, default=8, help="Monte Carlo cycles timed (the paper ran 287)")
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    args = parser.parse_args()
    report = {"sources": {}}
    for sensor in ("none", "ee_ft", "load_cells", "spoke_plate"):
        s = _scenario(sensor)
        first = RunToolChange(s)  # computes (or finds) subtasks 1-4
        t0 = time.perf_counter()
        again = RunToolChange(s)
        cycle = time.perf_counter() - t0
        sub = again["subtasks"]
        report["sources"][sensor] = {
            "insert_subtask_wall_s": sub["6_insert"]["wall_s"],
            "insert_subtask_simulated_s": sub["6_insert"]["t_end_s"] - sub["6_insert"]["t_start_s"],
            "restored_cycle_wall_s": cycle, "restored": again["restored_subtasks_1_to_4"],
            "subtasks_1_to_4_wall_s": ({k: first["subtasks"][k]["wall_s"] for k in SUBTASKS_CACHED}
                                       if not first["restored_subtasks_1_to_4"] else "cached before this run"),
            "success_at_0.5mm": again["success"], "max_force_N": again["max_force_N"],
        }  # fmt: skip
        print(f"{sensor:11s}: insertion subtask {sub['6_insert']['wall_s']:.1f} s wall for "
              f"{report['sources'][sensor]['insert_subtask_simulated_s']:.2f} s simulated; "
              f"restored cycle {cycle:.1f} s")
    cases, _ = SampledCases("lateral", 1.5e-3, args.cycles, seed=1)
    spec = SweepSpec(scenario="tool_change", cases=cases, seed=1,
                     base="{insertion: {sensor: load_cells, station: {mount: load_cells}}, stop_after: 6}")
    t0 = time.perf_counter()
    result = RunSweep(spec, Path(tempfile.mkdtemp()) / "mc", workers=args.workers, progress=False)
    wall = time.perf_counter() - t0
    ok = sum(r["status"] == "ok" for r in result.rows)
    report["monte_carlo"] = {"cycles": args.cycles, "workers": args.workers, "wall_s": wall, "completed": ok,
                             "successes": sum(r.get("success") == 1.0 for r in result.rows),
                             "per_cycle_s": wall / args.cycles,
                             "extrapolated_287_cycles_min": wall / args.cycles * 287 / 60,
                             "target_287_cycles_min": 10.0}  # fmt: skip
    print(f"Monte Carlo: {args.cycles} cycles on {args.workers} workers in {wall:.0f} s; "
          f"287 cycles ≈ {report['monte_carlo']['extrapolated_287_cycles_min']:.0f} min (target 10)")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=2))
    print(f"-> {args.out}")


if __name__ == "__main__":
    main()
