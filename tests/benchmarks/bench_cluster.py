"""Benchmark: the envelope's cycles on the sweep engine, locally and on a Dask cluster, and the 287-cycle study
projected onto 8, 32 and 128 workers.

The cycles are the envelope study's own: insertion cycles (subtask 6) with the tool misplaced laterally in seeded
directions, admittance from the load cells (ideal chain: no calibration to run first). The same ``--cycles``
cycles run as one sweep four ways: the local process pool with 1 and 2 workers, and a Dask cluster started as a
user starts one (``dask scheduler`` and 1 or 2 ``dask worker`` processes on 127.0.0.1). Per way: cycles per minute
end to end, the mean cycle's wall time inside its worker, and the per-task overhead, the end-to-end time a cycle
costs a worker beyond its own wall time (elapsed x workers / cycles - mean cycle time: the pool's start, each worker's
import of pydrake, submission, transfer and the writing of results.csv).

The projection counts the study's serial structure (``insertion_envelope.InsertionEnvelope``): per row (8 rows: 4
wrench sources x 2 axes) a sampled stage of 287 cycles submitted at once, then serial rounds of ``samples`` cycles
(4) each: one that checks the sampled bracket's inner end and the bisection's. With every row on the cluster at once
(``RunConcurrently``), a stage of n cycles on W workers takes ceil(n / W) waves of (cycle + overhead). The rows of
the README's 287-cycle runs ended with no bisection round after the check (their first failures lie within the 10 %
tolerance of their envelopes: 1.18 against 1.12 mm), so the table is given for 0 and for 3 bisection rounds.

    python -m tests.benchmarks.bench_cluster --out out/bench_cluster.json [--cycles 8]
"""

import argparse
import json
import math
import os
import shutil
import tempfile
import time
from pathlib import Path

from basesense.diagrams.analysis.configs import DumpConfig
from basesense.diagrams.analysis.sweep import RunSweep, StudyExecutor, SweepExecution, SweepSpec
from basesense.diagrams.studies.insertion_envelope import EnvelopeCases, EnvelopeStudyConfig
from tests.dask_processes import DaskProcesses

#: The 287-cycle study (README): 4 wrench sources x 2 axes, 287 sampled cycles a row, 4 cycles a round.
ROWS, SAMPLED, SAMPLES = 8, 287, 4
PROJECTED_WORKERS = (2, 8, 32, 128)


def cycles_spec(cycles: int) -> SweepSpec:
    config = EnvelopeStudyConfig(sensors=["load_cells"], axes=["lateral"], chain="ideal", cycle="insertion")
    base = DumpConfig(config.cycle_config("load_cells"))
    cases = EnvelopeCases("lateral", 8e-4, cycles, seed=0)  # inside the load cells' envelope: every cycle seats
    return SweepSpec(scenario="insertion", cases=cases, base=base, seed=0)


def run(way: str, workers: int, cycles: int, root: Path) -> dict:
    out = root / f"{way}_{workers}"
    shutil.rmtree(out, ignore_errors=True)
    spec = cycles_spec(cycles)
    if way == "local":
        t0 = time.perf_counter()  # the pool's start counts: it is the sweep's
        result = RunSweep(spec, out, workers=workers, progress=False)
    else:
        with DaskProcesses(workers) as (address, _):
            t0 = time.perf_counter()  # the cluster's start is the user's, not the study's
            with StudyExecutor(SweepExecution(executor="dask", scheduler=address)) as executor:
                result = RunSweep(spec, out, executor=executor, progress=False)
    elapsed = time.perf_counter() - t0
    s = result.summary
    mean = s["mean_point_wall_time_s"]
    return {
        "way": way,
        "workers": workers,
        "cycles": s["recorded"],
        "ok": s["ok"],
        "elapsed_s": elapsed,
        "cycles_per_minute": 60.0 * s["recorded"] / elapsed,
        "mean_cycle_wall_time_s": mean,
        "overhead_per_cycle_s": elapsed * workers / s["recorded"] - mean,
    }


def Projection(cycle_s: float, overhead_s: float, workers: int, bisection_rounds: int) -> float:
    """Hours for the 287-cycle study's 8 rows on ``workers`` workers (module docstring)."""
    waves = math.ceil(ROWS * SAMPLED / workers) + (1 + bisection_rounds) * math.ceil(ROWS * SAMPLES / workers)
    return waves * (cycle_s + overhead_s) / 3600.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/bench_cluster.json")
    parser.add_argument("--cycles", type=int, default=8)
    args = parser.parse_args()
    root = Path(tempfile.mkdtemp(prefix="bench_cluster_"))
    runs = [run(way, w, args.cycles, root) for way in ("local", "dask") for w in (1, 2)]
    dask2 = next(r for r in runs if r["way"] == "dask" and r["workers"] == 2)
    cycle_s, overhead_s = dask2["mean_cycle_wall_time_s"], max(0.0, dask2["overhead_per_cycle_s"])
    projection = {str(w): {str(b): Projection(cycle_s, overhead_s, w, b) for b in (0, 3)} for w in PROJECTED_WORKERS}
    result = {
        "cores": os.cpu_count(),
        "runs": runs,
        "projection_basis": {"cycle_s": cycle_s, "overhead_s": overhead_s, "from": "dask, 2 workers"},
        "projected_hours": projection,
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=2))
    for r in runs:
        print(
            f"{r['way']:5s} {r['workers']} worker(s): {r['cycles_per_minute']:.1f} cycles/min, cycle "
            f"{r['mean_cycle_wall_time_s']:.2f} s, overhead {r['overhead_per_cycle_s']:.2f} s/cycle ({r['ok']} ok)"
        )
    print("287-cycle study, 8 rows: workers | hours (0 bisection rounds) | hours (3 rounds)")
    for w in PROJECTED_WORKERS:
        print(f"  {w:4d} | {projection[str(w)]['0']:.2f} | {projection[str(w)]['3']:.2f}")
    print(f"-> {args.out}")
    shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
