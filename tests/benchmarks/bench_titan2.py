"""Benchmark: the Titan II's Tables 2-4 and Fig. 13 (BSC 2000 §4), ours beside the paper's, and what sets them.

Runs every task under PI and BSC-based P with the paper's gain rule (75 % of the onset of oscillation, searched on
each task), then three sensitivities on the 1.5 deg triangle:

- the seal friction at 30 % of the rated torque instead of 8 % (``friction_scale`` 3.75): Lischinsky, Canudas de Wit
  and Morel (1999) report friction up to about 30 % of the nominal torque on this arm (at the default model's
  gains: with this friction the stick-slip alone reads as oscillation to the onset search);
- a valve spool overlapped by 5 % of full opening (``hydraulics.deadband``; the Titan's valves are servo valves,
  critically lapped, in the default): no flow about the null, as in an industrial proportional valve (at the default
  model's gains: inside the deadband the joints without gravity have no position feedback, the linear search none);
- the gains of the linear rule alone (75 % of the sampled linear loop's limits, no simulated onset).

Writes the JSON and a markdown table beside it; about 40 min on one core (the circle is one 361 s turn).

    python -m tests.benchmarks.bench_titan2 --out out/bench_titan2.json [--part tables|sensitivities]
"""

import argparse
import copy
import json
import time
from pathlib import Path

from basesense.diagrams.scenarios.titan2_tracking import (
    GAIN_RULE,
    RECORDED_RULE_GAINS,
    TASKS,
    CircleStaticPError,
    HydraulicTracking,
    LinearGainLimits,
    RunTitan2Controllers,
    Titan2Markdown,
    Titan2Summary,
)
from basesense.plants.hydraulic_actuator import Titan2Hydraulics


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/bench_titan2.json")
    parser.add_argument(
        "--part",
        default="all",
        choices=["all", "tables", "sensitivities"],
        help="the four tasks, the three sensitivities on the triangle, or both",
    )
    args = parser.parse_args()
    report, tables = {}, {}
    for task in TASKS if args.part != "sensitivities" else ():
        t0 = time.perf_counter()
        s = HydraulicTracking(task=task)
        tables[task] = Titan2Summary(s, RunTitan2Controllers(s))
        report[task] = {**tables[task], "wall_s": time.perf_counter() - t0}
        if task == "circle":
            static = CircleStaticPError(s, tables[task]["controllers"]["bsc"]["kp_Nm_per_rad"])
            report[task]["bsc_static_p_error"] = static
            print(
                f"circle, BSC-based P's static stand-off (model, eq. 23): RMS {static['rms_error_mm']:.3f} mm, "
                f"max {static['max_error_mm']:.3f} mm"
            )
        print(Titan2Markdown({task: tables[task]}), flush=True)
    text = ""
    if tables:
        text = "## Tables 2-4 and Fig. 13 (rule: 75 % of the onset of oscillation)\n\n" + Titan2Markdown(tables)
    if args.part != "tables":
        rule = RECORDED_RULE_GAINS["triangle"]

        def at_rule_gains(s: HydraulicTracking) -> HydraulicTracking:
            s.kp, s.ki, s.bsc_ki = rule["kp"], rule["pi_ki"], rule["bsc_ki"]
            return s

        cases = {
            "friction_30_percent": (
                "seal friction at 30 % of rated torque, the default model's gains",
                at_rule_gains(HydraulicTracking(task="triangle")),
            ),
            "valve_deadband_5_percent": (
                "a 5 % valve deadband, the default model's gains",
                at_rule_gains(HydraulicTracking(task="triangle", hydraulics=Titan2Hydraulics(deadband=0.05))),
            ),
        }
        cases["friction_30_percent"][1].station.friction_scale = 3.75
        for key, (title, s) in cases.items():
            summary = Titan2Summary(s, RunTitan2Controllers(s))
            report[key] = summary
            part = f"\n## The 1.5 deg triangle with {title}\n\n" + Titan2Markdown({"triangle": summary})
            text += part
            print(part, flush=True)
        linear = {}
        for c in ("pi", "bsc"):
            s = HydraulicTracking(task="triangle", controller=c)
            lim = LinearGainLimits(s)
            s.kp, integral = GAIN_RULE * lim["kp"][2], GAIN_RULE * lim["ki"][2]
            if c == "pi":
                s.ki = integral
            else:
                s.bsc_ki = integral
            linear.update(RunTitan2Controllers(copy.deepcopy(s), (c,)))
        report["linear_rule"] = Titan2Summary(s, linear)
        text += "\n## The 1.5 deg triangle with the linear rule's gains\n\n" + Titan2Markdown(
            {"triangle": report["linear_rule"]}
        )
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=2))
    Path(args.out).with_suffix(".md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
