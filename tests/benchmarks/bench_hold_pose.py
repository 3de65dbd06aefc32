"""Benchmark: real-time factor of the TX90L holding a pose for 10 s at 400 µs, per mount.

Side by side in one run: (a) our stack (Drive + JointPdController + FrictionAnchor, Python
systems) and (b) the same plant under Drake's built-in joint PD with the C++-only friction
("damper" stick model), no Python systems. Writes the ratio and peak memory.

    python -m tests.benchmarks.bench_hold_pose --out out/bench.json [--duration 10]
"""

import argparse
import json
import resource
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from basesense.diagrams.scenarios.static import DEFAULT_GAINS, FixHoldInputs, MakeStaticDiagram, StaticScenario
from basesense.plants.station import MakeStation, StationConfig

Q = [0.3, 0.52, 0.3, 0.2, 0.6, 0.1]


REPEATS = 3  # best of: the machine's speed varies between runs (seen: the same run 30 % slower)


def _time(diagram, init, duration):
    best = np.inf
    for _ in range(REPEATS):
        sim = Simulator(diagram)
        init(sim.get_mutable_context())
        sim.Initialize()
        t0 = time.perf_counter()
        sim.AdvanceTo(duration)
        best = min(best, time.perf_counter() - t0)
    return duration / best


def bench(mount: str, duration: float) -> dict:
    scenario = StaticScenario(station=StationConfig(arm="tx90l", mount=mount, q0=Q))
    diagram, hd = MakeStaticDiagram(scenario)
    station = hd["station"]

    def init(context):
        FixHoldInputs(diagram, context, scenario)
        station.SetInitialState(context)

    rtf_ours = _time(diagram, init, duration)
    kp, kd = DEFAULT_GAINS["tx90l"]
    cfg = StationConfig(arm="tx90l", mount=mount, q0=Q, actuation="builtin_pd", builtin_pd_kp=kp, builtin_pd_kd=kd)
    cfg_friction = station.friction
    # The damper stick model, so that no Python system remains.
    with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as f:
        data = {k: v for k, v in vars(cfg_friction).items()}
        data["stick_model"] = "damper"
        yaml.safe_dump(data, f)
    cfg.friction_file = f.name
    builtin = MakeStation(cfg)
    builder = DiagramBuilder()
    builder.AddSystem(builtin.diagram)
    qs = builder.AddSystem(ConstantVectorSource(np.array(Q)))
    vs = builder.AddSystem(ConstantVectorSource(np.zeros(6)))
    builder.Connect(qs.get_output_port(), builtin.diagram.GetInputPort("desired_position"))
    builder.Connect(vs.get_output_port(), builtin.diagram.GetInputPort("desired_velocity"))
    d2 = builder.Build()
    ours = ("plants", "systems")
    python_systems = [s.get_name() for s in builtin.diagram.GetSystems() if type(s).__module__.startswith(ours)]
    rtf_builtin = _time(d2, builtin.SetInitialState, duration)
    return {
        "mount": mount,
        "rtf_python_stack": rtf_ours,
        "rtf_builtin_pd": rtf_builtin,
        "ratio_python_over_builtin": rtf_ours / rtf_builtin,
        "python_systems_in_builtin_variant": python_systems,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/bench.json")
    parser.add_argument("--duration", type=float, default=10.0)
    args = parser.parse_args()
    entries = [bench(m, args.duration) for m in ("six_axis", "load_cells", "spoke_plate", "ideal")]
    result = {
        "hold_pose_tx90l_400us": {"duration_s": args.duration, "entries": entries},
        "peak_memory_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=2))
    for e in entries:
        print(
            f"{e['mount']:12s} RTF ours {e['rtf_python_stack']:.2f}  built-in {e['rtf_builtin_pd']:.2f}  "
            f"ratio {e['ratio_python_over_builtin']:.2f}"
        )
    print(f"peak memory {result['peak_memory_mb']:.0f} MB -> {args.out}")


if __name__ == "__main__":
    main()
