"""Benchmark: the Titan II's Tables 2-4 and Fig. 13 (BSC 2000 §4), ours beside the paper's, and what sets them.

Runs every task under PI, BSC-based P and plain P with the paper's gain rule (75 % of the onset of oscillation,
searched on each task; the payload's on the unloaded arm), then each [EST] of the valve and the seals x0.5 and x2
on the 1.5 deg triangle (Table 2), the rule's gains searched again on each variant (what the experimenters' tuning
on that arm would give):

- ``bulk_modulus`` (1 GPa; the oil column's stiffness 4βD²/V, the trapped volume V alike);
- ``spool_bandwidth`` (100 Hz);
- ``null_leakage`` (1.5 % of the no-load flow at the supply; the oil column's damping);
- ``valve_gain`` (full opening drives the unloaded joint at 1 rad/s; the null leakage scaled with it);
- ``seal_pressure_friction`` (2 % of the held torque);
- ``friction_level`` (the seals' friction table, ``friction_scale``);
- ``structure``: the opt-in structure of ``plants/titan2_structure.py`` added at its estimate (10 mm sag under the
  rated load; not in the tables).

``--part loop_gain`` asks what PI's gap to the paper on Table 2 follows. It runs the triangle at the rule's
recorded gains with the P gain (and the integrals) at a fraction of the rule's: the paper's plain-P-like max error
points to a loop gain ~7x below the rule's. It also runs the triangle with the valve's null leakage at a
quarter (a less damped oil column: the rule's gains searched on it, the held joints slowed alike). These are
sensitivities, reported beside the tables; the model's defaults are not changed by them.

``--part plant_step`` asks whether the rule's limit is the model's or its time step's: the linear P loop's Kp limit
on Table 2's joint 3 at 8 (the default), 16, 32 and 64 plant steps per control period, on the rigid arm and with the
structure of ``plants/titan2_structure.py`` (a bracket that fails is reported as such, not dropped).

Writes the JSON and a markdown table beside it; ``--part tables`` 71 min on one core shared with four other jobs
(the circle, three 361 s turns, 34 of them; the onset searches run 20 s of each task a point), ``--part
sensitivities`` an hour or more on two, ``--part loop_gain`` about 6 min, ``--part plant_step`` 10 min or more.

    python -m tests.benchmarks.bench_titan2 --out out/bench_titan2.json \
        [--part tables|sensitivities|loop_gain|plant_step]
"""

import argparse
import copy
import json
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

from basesense.diagrams.scenarios.titan2_tracking import (
    ONSET_CUTOFF_HZ,
    RECORDED_RULE_GAINS,
    TASKS,
    CircleStaticPError,
    Headline,
    HydraulicTracking,
    JointHuntCounts,
    LinearKpLimit,
    RunTitan2Controllers,
    Titan2Gains,
    Titan2Markdown,
    Titan2Summary,
)
from basesense.plants.hydraulic_actuator import TITAN2_SEAL_PRESSURE_FRICTION, Titan2Hydraulics
from basesense.plants.titan2_structure import TITAN2_RATED_SAG, Titan2Structure
from basesense.plants.validation import ConfigError


def _scaled_valve(s: HydraulicTracking, k: float) -> None:
    h = s.hydraulics
    s.hydraulics = replace(h, valve_gain=[k * x for x in h.valve_gain], leakage=[k * x for x in h.leakage])


def _friction(s: HydraulicTracking, k: float) -> None:
    s.station.friction_scale = k


#: Each [EST] of the valve and the seals: how its variant changes the triangle's scenario at a factor k.
SENSITIVITIES = {
    "bulk_modulus": lambda s, k: setattr(s, "hydraulics", Titan2Hydraulics(bulk_modulus=1.0e9 * k)),
    "spool_bandwidth": lambda s, k: setattr(s, "hydraulics", Titan2Hydraulics(spool_bandwidth=100.0 * k)),
    "null_leakage": lambda s, k: setattr(s, "hydraulics", Titan2Hydraulics(null_leakage=0.015 * k)),
    "valve_gain": _scaled_valve,
    "seal_pressure_friction": lambda s, k: setattr(s, "seal_pressure_friction", TITAN2_SEAL_PRESSURE_FRICTION * k),
    "friction_level": _friction,
    "structure": lambda s, k: setattr(s.station, "elastic_joints", Titan2Structure(sag=TITAN2_RATED_SAG * k)),
}
#: The factors each [EST] is run at; the structure (opt-in, not in the tables) is added at its estimate.
SENSITIVITY_FACTORS = {**{name: (0.5, 2.0) for name in SENSITIVITIES}, "structure": (1.0,)}


def _sensitivity(job: tuple) -> tuple[dict, float]:
    """(Titan2Summary of the triangle under the three controllers, the rule's Kp / S of joint 3 [1/s]) for one
    [EST] at one factor."""
    name, k = job
    s = HydraulicTracking(task="triangle")
    SENSITIVITIES[name](s, k)
    try:
        summary = Titan2Summary(s, RunTitan2Controllers(s))
        kv = float(Titan2Gains(copy.deepcopy(s))["kp"][2] / s.hydraulic_config().torque_limit()[2])
    except Exception as e:  # a variant whose search or run fails is reported, not dropped
        return {"controllers": {}, "error": repr(e)}, float("nan")
    return summary, kv


#: (P gain factor, integral gain factor) on the rule's recorded triangle gains (``--part loop_gain``).
LOOP_GAIN_POINTS = ((1.0, 1.0), (0.3, 1.0), (0.3, 0.3), (0.3, 0.1))


def _loop_gain_row(label: str, s: HydraulicTracking, kv: float, report: dict) -> str:
    runs = RunTitan2Controllers(s)
    summary = Titan2Summary(s, runs)
    report[label] = {**summary, "hunt_counts": {c: JointHuntCounts(s, r.logs, 2) for c, r in runs.items()}}
    heads = {c: Headline(summary, c, resolver=True)[:2] for c in ("p", "pi", "bsc")}
    cells = " | ".join(f"{heads[c][0]:.3f} / {heads[c][1]:.3f}" for c in ("p", "pi", "bsc"))
    hunts = " / ".join(f"{report[label]['hunt_counts'][c]:.2f}" for c in ("pi", "bsc"))
    return f"| {label} | {kv:.2f} | {cells} | {heads['pi'][0] / heads['bsc'][0]:.2f} | {hunts} |\n"


def _loop_gain_part() -> tuple[dict, str]:
    """Table 2 at fractions of the rule's gains, and at a quarter of the null leakage (``--part loop_gain``)."""
    rule, report = RECORDED_RULE_GAINS["triangle"], {}
    text = "\n## Table 2 at fractions of the rule's gains (resolver RMS / max [deg]; the paper: PI 0.367 / 0.786, "
    text += "BSC 0.086 / 0.346)\n\n| gains | K_v [1/s] | plain P | PI | BSC-based P | PI / BSC "
    text += f"| hunt PI / BSC [counts above {ONSET_CUTOFF_HZ:g} Hz] |\n|---|---|---|---|---|---|---|\n"
    for fk, fi in LOOP_GAIN_POINTS:
        s = HydraulicTracking(task="triangle", kp=rule["kp"] * fk, ki=rule["pi_ki"] * fi, bsc_ki=rule["bsc_ki"] * fi)
        kv = rule["kp"] * fk / s.hydraulic_config().torque_limit()[2]
        text += _loop_gain_row(f"Kp x{fk:g}, integral x{fi:g}", s, kv, report)
    s = HydraulicTracking(task="triangle", hydraulics=Titan2Hydraulics(null_leakage=0.015 * 0.25), hold_kv=0.225)
    kv = float(Titan2Gains(copy.deepcopy(s))["kp"][2] / s.hydraulic_config().torque_limit()[2])
    text += _loop_gain_row("null leakage x0.25, the rule searched", s, kv, report)
    return report, text


#: Plant steps per control period of ``--part plant_step`` (8: the default).
PLANT_STEPS = (8, 16, 32, 64)


def _plant_step_part() -> tuple[dict, str]:
    """The linear P loop's Kp limit on joint 3 against the plant step, rigid and with the structure."""
    report = {}
    text = "\n## The linear P loop's limit on joint 3 (Table 2's loop) against the plant step (K_v = Kp / S [1/s])\n\n"
    text += "| plant steps per control period | plant step [µs] | rigid arm | with the structure |\n|---|---|---|---|\n"
    for n in PLANT_STEPS:
        row = {}
        for name, structure in (("rigid", None), ("structure", Titan2Structure())):
            s = HydraulicTracking(task="triangle", controller="p", plant_substeps=n)
            if structure is not None:
                s.station.elastic_joints = structure
            t0 = time.perf_counter()
            try:
                row[name] = float(LinearKpLimit(s)[2] / s.hydraulic_config().torque_limit()[2])
            except ConfigError as e:
                row[name] = str(e)
            row[f"{name}_wall_s"] = time.perf_counter() - t0
        report[str(n)] = row
        cells = [
            f"{v:.2f}" if isinstance(v, float) else f"no limit found ({v})" for v in (row["rigid"], row["structure"])
        ]
        text += f"| {n} | {1e6 * s.control_period / n:.0f} | {cells[0]} | {cells[1]} |\n"
        print(text.splitlines()[-1], flush=True)
    return report, text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/bench_titan2.json")
    parser.add_argument(
        "--part",
        default="all",
        choices=["all", "tables", "sensitivities", "loop_gain", "plant_step"],
        help="the four tasks, the [EST]s' sensitivities on the triangle, both, the triangle at fractions of the "
        "rule's gains, or the rule's limit against the plant step",
    )
    args = parser.parse_args()
    report, tables = {}, {}
    if args.part in ("loop_gain", "plant_step"):
        report, text = _loop_gain_part() if args.part == "loop_gain" else _plant_step_part()
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(report, indent=2))
        Path(args.out).with_suffix(".md").write_text(text)
        print(text)
        return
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
        jobs = [(name, k) for name, ks in SENSITIVITY_FACTORS.items() for k in ks]
        with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn")) as pool:
            results = list(pool.map(_sensitivity, jobs))
        text += "\n## Table 2 (the 1.5 deg triangle) with each [EST] x0.5 and x2, the rule's gains searched on each\n\n"
        text += "| [EST] | x | plain P RMS / max [deg] | PI RMS / max | BSC-based P RMS / max | Kp/S [1/s] |\n"
        text += "|---|---|---|---|---|---|\n"
        for (name, k), (summary, kv) in zip(jobs, results, strict=True):
            report[f"{name}_x{k:g}"] = summary
            cells = []
            for c in ("p", "pi", "bsc"):
                rms, mx, _ = Headline(summary, c, resolver=True) if c in summary["controllers"] else (float("nan"),) * 3
                cells.append(f"{rms:.3f} / {mx:.3f}")
            text += f"| {name} | {k:g} | {' | '.join(cells)} | {kv:.2f} |\n"
        print(text, flush=True)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=2))
    Path(args.out).with_suffix(".md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
