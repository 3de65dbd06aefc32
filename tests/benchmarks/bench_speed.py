"""Benchmark: every loop's cost against its target (README, "Speed"), each as a ratio to the bare plant.

The bare plant is the same arm on the same mount under Drake's built-in joint PD with the C++-only
("damper") friction: no Python system at all, timed in the same process for the same simulated time.
Single runs take the best of two (the bare plant and the hold: of three), as the machine's speed
varies between runs. Each line ends PASS or MISS against its target:

- one insertion (subtask 6) per wrench source: wall time / simulated time <= 2 and wall time / bare
  plant <= 8 (the targets are set for the load cells; the other sources are reported beside them);
- a restored tool-change cycle (subtasks 5 and 6 from the cached state after the lift) per source;
- the tracking loop (BSC triangle, 20 s): real-time factor >= 5;
- holding a pose under the full stack (drive, friction anchor, joint PD): >= 0.8x the bare plant's speed;
- the paper's 287-cycle Monte Carlo (``--cycles``) per source on every core: < 10 min (``--mc-sources``;
  ``--mc-sources none`` skips it).

    python -m tests.benchmarks.bench_speed --out out/bench_speed.json [--cycles 287] [--mc-sources load_cells]
"""

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from basesense.diagrams.analysis.sweep import RunSweep, SweepSpec
from basesense.diagrams.scenarios.insertion import InsertionScenario, MakeInsertionDiagram, MountForSensor, RunInsertion
from basesense.diagrams.scenarios.static import DEFAULT_GAINS
from basesense.diagrams.scenarios.tool_change import RunToolChange, ToolChangeScenario
from basesense.diagrams.scenarios.tracking import ElectricTracking, IntegralGainLimit, RunTracking
from basesense.diagrams.studies.insertion_envelope import SampledCases
from basesense.plants.station import MakeStation, StationConfig
from tests.benchmarks.bench_hold_pose import bench as bench_hold

SOURCES = ("none", "ee_ft", "load_cells", "spoke_plate")
REPEATS = 3  # best of, for the cheap bare-plant runs (the machine's speed varies between runs)
TARGETS = {
    "insertion_real_time": 2.0,
    "insertion_over_bare": 8.0,
    "mc_287_min": 10.0,
    "tracking_rtf": 5.0,
    "hold_over_builtin": 0.8,
}


def BarePlantWall(arm: str, mount: str, q0, duration: float, time_step: float = 4e-4) -> float:
    """Wall time [s] of ``arm`` on ``mount`` under Drake's built-in PD (damper friction), for ``duration`` [s]."""
    kp, kd = DEFAULT_GAINS[arm]
    cfg = StationConfig(
        arm=arm,
        mount=mount,
        q0=list(q0),
        actuation="builtin_pd",
        builtin_pd_kp=kp,
        builtin_pd_kd=kd,
        time_step=time_step,
    )
    friction = MakeStation(StationConfig(arm=arm, mount=mount, q0=list(q0), time_step=time_step)).friction
    with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as f:
        yaml.safe_dump({**vars(friction), "stick_model": "damper"}, f)
    cfg.friction_file = f.name
    station = MakeStation(cfg)
    b = DiagramBuilder()
    b.AddSystem(station.diagram)
    for name, value in (("desired_position", np.asarray(q0, float)), ("desired_velocity", np.zeros(6))):
        b.Connect(b.AddSystem(ConstantVectorSource(value)).get_output_port(), station.diagram.GetInputPort(name))
    diagram, best = b.Build(), np.inf
    for _ in range(REPEATS):
        sim = Simulator(diagram)
        station.SetInitialState(sim.get_mutable_context())
        sim.Initialize()
        t0 = time.perf_counter()
        sim.AdvanceTo(duration)
        best = min(best, time.perf_counter() - t0)
    return best


def BestWall(run, repeats: int = 2):
    """(least wall time [s] of ``repeats`` calls of ``run()``, the last result): the machine's speed varies."""
    best, result = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = run()
        best = min(best, time.perf_counter() - t0)
    return best, result


def _verdict(ok: bool) -> str:
    return "PASS" if ok else "MISS"


def _insertion(sensor: str) -> dict:
    s = InsertionScenario(sensor=sensor, dx=5e-4)
    s.station.mount = MountForSensor(sensor)
    _, hd = MakeInsertionDiagram(s)
    duration = hd["duration"]
    wall, m = BestWall(lambda: RunInsertion(s).metrics)
    bare = BarePlantWall("tx90l", s.station.mount, hd["q_start"], duration)
    r = {
        "simulated_s": duration,
        "wall_s": wall,
        "bare_plant_wall_s": bare,
        "wall_over_simulated": wall / duration,
        "wall_over_bare": wall / bare,
        "success": m["success"],
        "max_force_N": m["max_force_N"],
    }
    r["verdict"] = _verdict(
        r["wall_over_simulated"] <= TARGETS["insertion_real_time"]
        and r["wall_over_bare"] <= TARGETS["insertion_over_bare"]
    )
    print(
        f"insertion {sensor:11s}: {wall:5.1f} s for {duration:.2f} s simulated ({r['wall_over_simulated']:.1f}x; "
        f"target <= 2), {r['wall_over_bare']:.1f}x the bare plant (target <= 8)  {r['verdict']}",
        flush=True,
    )
    return r


def _restored_cycle(sensor: str) -> dict:
    s = ToolChangeScenario(dx=5e-4, stop_after=6)
    s.insertion.sensor, s.insertion.station.mount = sensor, MountForSensor(sensor)
    RunToolChange(s)  # computes (or finds) the cached state after the lift
    wall, m = BestWall(lambda: RunToolChange(s).metrics)
    sub = m["subtasks"]
    simulated = sum(sub[k]["t_end_s"] - sub[k]["t_start_s"] for k in ("5_displace", "6_insert"))
    bare = BarePlantWall("tx90l", s.insertion.station.mount, s.insertion.station.q0, simulated)
    r = {
        "simulated_s": simulated,
        "wall_s": wall,
        "wall_over_simulated": wall / simulated,
        "wall_over_bare": wall / bare,
        "restored": m["restored_subtasks_1_to_4"],
        "success": m["success"],
    }
    print(
        f"restored cycle {sensor:11s}: {wall:5.1f} s for {simulated:.2f} s simulated "
        f"({r['wall_over_simulated']:.1f}x), {r['wall_over_bare']:.1f}x the bare plant",
        flush=True,
    )
    return r


def _monte_carlo(sensor: str, cycles: int, workers: int) -> dict:
    cases, _ = SampledCases("lateral", 1.5e-3, cycles, seed=1)
    base = f"{{insertion: {{sensor: {sensor}, station: {{mount: {MountForSensor(sensor)}}}}}, stop_after: 6}}"
    spec = SweepSpec(scenario="tool_change", cases=cases, seed=1, base=base)
    t0 = time.perf_counter()
    result = RunSweep(spec, Path(tempfile.mkdtemp()) / "mc", workers=workers, progress=False)
    wall = time.perf_counter() - t0
    minutes_287 = wall / cycles * 287 / 60
    r = {
        "cycles": cycles,
        "workers": workers,
        "wall_s": wall,
        "per_cycle_s": wall / cycles,
        "completed": sum(row["status"] == "ok" for row in result.rows),
        "successes": sum(row.get("success") == 1.0 for row in result.rows),
        "minutes_for_287": minutes_287,
        "verdict": _verdict(minutes_287 < TARGETS["mc_287_min"]),
    }
    print(
        f"Monte Carlo {sensor:11s}: {cycles} cycles on {workers} workers in {wall:.0f} s: 287 cycles "
        f"{'take' if cycles == 287 else '~'} {minutes_287:.1f} min (target < 10)  {r['verdict']}",
        flush=True,
    )
    return r


def _tracking() -> dict:
    s = ElectricTracking(task="triangle", controller="bsc")
    for controller in ("pid", "bsc"):  # the gain rule's limit search, outside the timing (as bench_tracking)
        IntegralGainLimit(s, controller)
    wall, _ = BestWall(lambda: RunTracking(s))
    st = s.plant_config()
    bare = BarePlantWall(st.arm, st.mount, st.q0, s.duration, st.time_step)
    r = {
        "simulated_s": s.duration,
        "wall_s": wall,
        "real_time_factor": s.duration / wall,
        "wall_over_bare": wall / bare,
        "verdict": _verdict(s.duration / wall >= TARGETS["tracking_rtf"]),
    }
    print(
        f"tracking (BSC triangle): {s.duration:g} s simulated in {wall:.1f} s: {r['real_time_factor']:.2f}x real "
        f"time (target >= 5), {r['wall_over_bare']:.1f}x the bare plant  {r['verdict']}",
        flush=True,
    )
    return r


def _hold(duration: float) -> list:
    rows = []
    for mount in ("six_axis", "load_cells", "spoke_plate", "ideal"):
        e = bench_hold(mount, duration)
        e["verdict"] = _verdict(e["ratio_python_over_builtin"] >= TARGETS["hold_over_builtin"])
        print(
            f"hold {mount:11s}: {e['ratio_python_over_builtin']:.2f}x the built-in PD's speed (target >= 0.8)  "
            f"{e['verdict']}",
            flush=True,
        )
        rows.append(e)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/bench_speed.json")
    parser.add_argument("--cycles", type=int, default=287, help="Monte Carlo cycles (the paper ran 287)")
    parser.add_argument(
        "--mc-sources",
        nargs="+",
        default=list(SOURCES),
        choices=[*SOURCES, "none_skip"],
        help="wrench sources of the Monte Carlo ('none_skip' alone: no Monte Carlo)",
    )
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--hold-duration", type=float, default=10.0)
    args = parser.parse_args()
    if args.cycles < 1 or args.workers < 1 or not args.hold_duration > 0:
        parser.error("--cycles and --workers need >= 1, --hold-duration > 0")
    report = {"targets": TARGETS, "insertion": {}, "restored_cycle": {}, "monte_carlo": {}}
    for sensor in SOURCES:
        report["insertion"][sensor] = _insertion(sensor)
    for sensor in SOURCES:
        report["restored_cycle"][sensor] = _restored_cycle(sensor)
    report["tracking"] = _tracking()
    report["hold"] = _hold(args.hold_duration)
    for sensor in [s for s in args.mc_sources if s != "none_skip"]:
        report["monte_carlo"][sensor] = _monte_carlo(sensor, args.cycles, args.workers)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=2))
    print(f"-> {args.out}")


if __name__ == "__main__":
    main()
