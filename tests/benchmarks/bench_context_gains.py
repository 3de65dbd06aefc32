"""Benchmark: gains as Context parameters against a rebuild per point, in the same run, with equal results.

Three jobs, each timed twice in this process, first with a build per point (what the code did before the
gains became Context parameters: every gain a new diagram, a new station and a new 0.6 s settle), then on one
build re-gained in fresh Contexts (what it does now); the results of the two must be equal, bit for bit:

- the PUMA's integral-gain search (``IntegralGainLimit``: BSC's K_I and PID's Ki limits on the triangle);
- the Titan II's gain search on the 0.5 deg triangle under BSC (``GainLimits``: the linear P and K_I limits and
  the simulated onsets of oscillation);
- a 16-point gain sweep of the PUMA's BSC triangle (K_I from 50 to 800 1/s, 4 s each, one seed for every point,
  ``sweep --common-seed``), point by point as one sweep worker runs them.

    python -m tests.benchmarks.bench_context_gains --out out/bench_context_gains.json
"""

import argparse
import copy
import json
import time
from pathlib import Path

import numpy as np

from basesense.diagrams.analysis.registry import GetScenario, MakeConfig
from basesense.diagrams.analysis.stability import BisectStabilityLimit
from basesense.diagrams.scenarios import titan2_tracking as titan
from basesense.diagrams.scenarios import tracking
from basesense.diagrams.scenarios import tracking_loop as loop


def _puma_search_rebuilding(scenario: tracking.ElectricTracking, controller: str) -> float:
    """Joint 1's limit by the same bisection as ``IntegralGainLimit``, building the loop for every gain."""
    s = copy.deepcopy(scenario)
    s.controller = controller
    kp, kd, J = tracking.PdGains(s)
    unit = kp * kd / J if controller == "pid" else np.ones(6)
    lo, hi = (0.05, 3.0) if controller == "pid" else (10.0, 8.0 / s.control_period)

    def radius(x):
        ki = np.zeros(6)
        ki[0] = x * unit[0]
        return tracking.LoopSpectralRadius(s, ki)

    return BisectStabilityLimit(radius, lo, hi, rel_tol=2e-3, name="ki").value


class _TitanRebuilding(titan.Titan2Loop):
    """``Titan2Loop`` as the searches used it before: a new diagram (and station) for every gain point."""

    def __init__(self, scenario, quiet: bool = False):
        self.scenario, self.quiet = copy.deepcopy(scenario), quiet

    def radius(self, gains: dict) -> float:
        return titan.LoopSpectralRadius(self.scenario, gains)

    def simulate(self, gains: dict) -> dict:
        diagram, handles = titan.MakeTitan2Diagram(self.scenario, gains)
        logs = loop.SimulateLoop(
            diagram,
            handles,
            self.scenario,
            lambda c: titan._initialize(diagram, handles, self.scenario, c),
            self.scenario.task_duration(),
            1e9,
        )
        loop.CheckLoopRun(self.scenario, logs)
        return logs


def _timed(fn):
    t0 = time.perf_counter()
    value = fn()
    return value, time.perf_counter() - t0


def bench_puma() -> dict:
    s = tracking.ElectricTracking()
    out = {}
    for controller in ("bsc", "pid"):
        before, t_before = _timed(lambda c=controller: _puma_search_rebuilding(s, c))
        tracking._LIMITS.clear()
        after, t_after = _timed(lambda c=controller: float(tracking.IntegralGainLimit(s, c)[0]))
        assert after == before, (controller, before, after)
        out[controller] = {"limit": after, "before_s": t_before, "after_s": t_after, "speedup": t_before / t_after}
    return out


def bench_titan() -> dict:
    s = titan.HydraulicTracking(task="small_triangle", controller="bsc")
    results = {}
    for name, cls in (("before", _TitanRebuilding), ("after", titan.Titan2Loop)):
        titan._LIMITS.clear()
        titan._ONSETS.clear()
        titan._RESTS.clear()
        original = titan.Titan2Loop
        titan.Titan2Loop = cls
        try:
            limits, t = _timed(lambda: titan.GainLimits(s))
        finally:
            titan.Titan2Loop = original
        results[name] = ({k: v.tolist() for k, v in limits.items()}, t)
    assert results["before"][0] == results["after"][0], results
    t_before, t_after = results["before"][1], results["after"][1]
    return {"limits": results["after"][0], "before_s": t_before, "after_s": t_after, "speedup": t_before / t_after}


def bench_sweep(points: int = 16, duration: float = 4.0) -> dict:
    spec = GetScenario("tracking")
    gains = np.linspace(50.0, 800.0, points)
    base = f"family: !ElectricFamily {{duration: {duration}}}\n"

    def run_all():
        rows = []
        for k in gains:
            config = MakeConfig(spec, base, {"family.bsc_ki": float(k)}, seed=0)
            rows.append(spec.run(config)["rms_error"])
        return rows

    built = tracking.BuiltTracking
    tracking.BuiltTracking = lambda scenario: tracking.MakeTrackingDiagram(scenario)
    try:
        before, t_before = _timed(run_all)
    finally:
        tracking.BuiltTracking = built
    tracking._BUILT.clear()
    after, t_after = _timed(run_all)
    assert before == after, (before, after)
    return {
        "points": points,
        "duration_s": duration,
        "rms_error_deg": after,
        "before_s": t_before,
        "after_s": t_after,
        "speedup": t_before / t_after,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="out/bench_context_gains.json")
    args = p.parse_args()
    report = {}
    for name, job in (
        ("puma_gain_search", bench_puma),
        ("titan2_gain_search", bench_titan),
        ("gain_sweep_16", bench_sweep),
    ):
        report[name] = job()
        print(name, json.dumps(report[name], default=float)[:400], flush=True)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=1, default=float))
    print(f"-> {args.out}")


if __name__ == "__main__":
    main()
