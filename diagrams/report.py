"""The demo report, with plots, in out/report.md: the static job on every arm and mount, and the
BSC triangle on the PUMA (PD, PID, BSC) beside the paper's Table 1.

Examples:
    >>> from pathlib import Path
    >>> from basesense.diagrams.report import WriteDemoReport
    >>> WriteDemoReport(Path("out"), short=True)  # doctest: +SKIP
"""

import copy
import functools
import json
import multiprocessing
import shutil
import time
from pathlib import Path

import numpy as np

from basesense.diagrams.analysis.json_output import StrictJson
from basesense.diagrams.analysis.sweep import SweepExecution
from basesense.diagrams.scenarios.insertion import InsertionScenario, PlotInsertion, RunInsertion
from basesense.diagrams.scenarios.press_loop import (
    PlotPressLoop,
    PressLoopPoles,
    PressLoopScenario,
    SimulatePressLoop,
)
from basesense.diagrams.scenarios.static import PlotBaseWrench, RunStatic, StaticScenario
from basesense.diagrams.scenarios.stiff_contact import (
    ELASTIC_JOINT_PRESS_DURATION,
    PlotStiffContact,
    RunStiffContact,
    StiffContactScenario,
    WithElasticJoints,
)
from basesense.diagrams.scenarios.titan2_tracking import (
    RECORDED_RULE_GAINS,
    HydraulicTracking,
    PaperJointFigures,
    RunTitan2Controllers,
    Titan2Markdown,
    Titan2Summary,
)
from basesense.diagrams.scenarios.tool_change import RunToolChange, ToolChangeScenario
from basesense.diagrams.scenarios.tracking import (
    PAPER_TRIANGLE,
    ElectricTracking,
    LimitPole,
    RunControllers,
    TrackingSummary,
)
from basesense.diagrams.scenarios.tracking_plots import PlotJointTracking
from basesense.diagrams.studies.calibration_run import (
    DESIGN_COMPLIANCE_OFF,
    CalibrationRunConfig,
    RunCalibration,
)
from basesense.diagrams.studies.icub_arm import ICubMarkdown, ICubStudyConfig, PlotICub, RunICubStudy
from basesense.diagrams.studies.insertion_envelope import (
    PAPER_ENVELOPE,
    EnvelopeStudyConfig,
    InsertionEnvelope,
    PlotEnvelope,
)
from basesense.diagrams.studies.pressing_identification import (
    IdentifyArmCompliance,
    PressingIdentificationScenario,
)
from basesense.diagrams.studies.stability_table import StabilityTable, StabilityTableMarkdown
from basesense.plants.station import StationConfig

#: Demo poses [rad]: a general pose for each arm (TX90L: q2 = 30°, q5 = 35°).
DEMO_POSES = {
    "puma560": [0.3, 0.5, -0.4, 0.2, 0.6, 0.1],
    "tx90l": [0.3, 0.52, 0.3, 0.2, 0.6, 0.1],
}
MOUNTS = ("six_axis", "load_cells", "spoke_plate", "ideal")


def _progress(message: str) -> None:
    """One line per step of the demo, so that six minutes are not silent."""
    print(f"demo: {message}", flush=True)


def WriteDemoReport(out: Path, short: bool = False) -> dict:
    """Runs the static scenario for both arms on every mount, the BSC triangle, the tool change, the stability table,
    the calibration floor of both base sensors (reduced grid) and the iCub arm's experiments; writes report.md.

    The parts run on two cores: this process and one spawned beside it take the next part from one list, longest
    first, so that the two finish together whatever the machine's speed; each part's result is the same in either.

    Args:
        out: Output folder (created).
        short: Short settling (1 s instead of 8 s), a 5 s triangle instead of 20 s, one insertion instead of
            the tool-change cycle and envelope, and no calibration or iCub section, for tests (all in this process).

    Returns:
        The metrics of every run, keyed "arm/mount".
    """
    t_start = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    for previous in ("envelope", "bsc_confirm"):  # the sweeps of a previous report: this one runs them afresh
        shutil.rmtree(out / previous, ignore_errors=True)
    if short:
        parts, wall = {}, {}
        for name in PARTS:
            if name in FULL_ONLY:
                continue
            t0 = time.perf_counter()
            parts[name] = PARTS[name](out, short)
            wall[name] = time.perf_counter() - t0
    else:
        _progress("the parts run on two cores, longest first (each part's progress as it ends)")
        parts, wall = _RunOnTwoCores(out)
    static, lines = parts["static"]
    results = dict(static)
    tool_change = parts["tool_change"]
    if "envelope" in parts:
        tool_change[0]["envelopes"], envelope_lines = parts["envelope"]
        tool_change[1].extend(envelope_lines)
    calibration = (
        _CalibrationLines({sensor: parts[f"calibration {sensor}"] for sensor in CALIBRATED_SENSORS})
        if not short
        else ({}, [])
    )
    for key, part in (
        ("tracking_triangle", parts["tracking_triangle"]),
        ("tool_change", tool_change),
        ("stability", parts["stability"]),
        ("calibration", calibration),
        ("icub", parts["icub"]),
        ("titan2", parts["titan2"]),
    ):
        results[key], section_lines = part
        lines += section_lines
    results["wall_time_s"] = wall
    lines += [
        "# Wall time of this report",
        "",
        "Each part's wall time on the core that ran it (two at once: the total is the longer core's).",
        "",
        "| part | wall [s] |",
        "|---|---|",
        *[f"| {k} | {v:.0f} |" for k, v in wall.items()],
        f"| total | {time.perf_counter() - t_start:.0f} |",
        "",
    ]
    (out / "metrics.json").write_text(StrictJson(results, indent=2))
    (out / "report.md").write_text(_Titled(lines, short))
    print(f"wrote {out / 'report.md'}")
    return results


def _static_section(out: Path, short: bool) -> tuple[dict, list]:
    """Both arms held at their demo poses on every mount: ({"arm/mount": metrics}, the section's lines)."""
    results = {}
    rows = []
    for arm in ("puma560", "tx90l"):
        for mount in MOUNTS:
            scenario = StaticScenario(station=StationConfig(arm=arm, mount=mount, q0=DEMO_POSES[arm]))
            scenario.settle_time = 1.0 if short else 8.0
            t0 = time.perf_counter()
            run = RunStatic(scenario)
            metrics = run.metrics
            _progress(
                f"static {arm} on {mount}: relative error {metrics['base_wrench_relative_error']:.1e} "
                f"({time.perf_counter() - t0:.0f} s)"
            )
            key = f"{arm}/{mount}"
            results[key] = metrics
            png = f"base_wrench_{arm}_{mount}.png"
            PlotBaseWrench(run, out / png)
            f0 = metrics.get("mount_lowest_natural_frequency_hz", float("nan"))
            rows.append(
                (
                    arm,
                    mount,
                    metrics["base_wrench_relative_error"],
                    f0,
                    np.array(metrics["base_wrench_measured"]),
                    png,
                    metrics["saturated_any"],
                )
            )
    lines = [
        "# Arms at rest on instrumented bases",
        "",
        "Each arm holds a pose under joint PD (400 µs) on each mount until it settles; the true",
        "base wrench (wrench the arm exerts on the sensor, at Bo, in B, from the plant's",
        "reaction forces) is compared with an independent numpy computation (forward",
        "kinematics of the deflected pose from the published tables, total mass and COM).",
        "The lowest mount frequency comes from linearizing the continuous model with the",
        "arm held at the settled pose.",
        "",
        "| arm | mount | rel. error | lowest mode [Hz] | f_z [N] | τ_x [N·m] | τ_y [N·m] | saturated |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for arm, mount, err, f0, w, _, sat in rows:
        mode = f"{f0:.1f}" if np.isfinite(f0) else "none (rigid weld)"
        lines.append(f"| {arm} | {mount} | {err:.1e} | {mode} | {w[5]:.2f} | {w[0]:.2f} | {w[1]:.2f} | {sat} |")
    mounts = list(dict.fromkeys(row[1] for row in rows))
    lines += [
        "",
        "The true base wrench while each arm settles (dotted: the independent computation), a row an arm:",
        "",
        "| arm | " + " | ".join(mounts) + " |",
        "|---|" + "---|" * len(mounts),
    ]
    for arm in dict.fromkeys(row[0] for row in rows):
        cells = {mount: png for a, mount, _, _, _, png, _ in rows if a == arm}
        lines.append(
            f"| {arm} | " + " | ".join(f"![{arm} on {m}]({cells[m]})" if m in cells else "" for m in mounts) + " |"
        )
    lines.append("")
    return results, lines


def _Titled(lines: list[str], short: bool) -> str:
    """The report's text: one title and a list of its sections over the sections' own text, each section's
    headings one level down (a section is written with a top-level heading of its own)."""
    body, fenced = [], False
    for line in "\n".join(lines).split("\n"):
        fenced ^= line.startswith("```")
        body.append("#" + line if line.startswith("#") and not fenced else line)
    sections = [line[3:] for line in body if line.startswith("## ")]
    head = [
        "# basesense demo report" + (" (short horizons)" if short else ""),
        "",
        "What `make demo` ran, each figure beside the paper's where the paper gives one; the documentation's study "
        "pages give the full studies and the commands that run them.",
        "",
        *[f"{k + 1}. {title}" for k, title in enumerate(sections)],
        "",
    ]
    return "\n".join(head + body)


def _RunOnTwoCores(out: Path) -> tuple[dict, dict]:
    """Every part of ``PARTS`` (full horizons) on two cores: this process and one spawned process take the next
    part of ``LONGEST_FIRST`` in turn from one shared counter until none is left. Returns ({part: (dict, lines)},
    {part label: wall time [s]}), the spawned process's parts labelled so. A part that fails there raises here,
    naming it."""
    ctx = multiprocessing.get_context("spawn")
    counter = ctx.Value("i", 0)
    folder = out / ".demo_parts"
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir()
    helper = ctx.Process(target=_TakeParts, args=(out, counter, folder))  # not a daemon: it may start workers
    helper.start()
    try:
        mine = _TakeParts(out, counter, None)
    except BaseException:  # this core's part failed (or Ctrl-C): the other core's work is moot
        helper.terminate()
        helper.join()
        raise
    helper.join()
    theirs = {}
    for name in LONGEST_FIRST:
        path = folder / f"{name}.json"
        if name not in mine and not path.exists():
            raise RuntimeError(
                f"demo: {name} failed in the second process (exit code {helper.exitcode}); see the output above"
            )
        if path.exists():
            theirs[name] = json.loads(path.read_text())
    shutil.rmtree(folder, ignore_errors=True)
    parts = {name: mine[name][0] if name in mine else theirs[name]["result"] for name in LONGEST_FIRST}
    wall = {}
    for name in PARTS:
        if name in mine:
            wall[name] = mine[name][1]
        else:
            wall[f"{name} (second core)"] = theirs[name]["wall_s"]
    return parts, wall


def _TakeParts(out: Path, counter, folder: Path | None) -> dict:
    """Runs the next part of ``LONGEST_FIRST`` that ``counter`` hands out until none is left: {part: (its (dict,
    lines), wall time [s])}; with ``folder`` (the spawned process) each part's result is written there as JSON
    instead (Python's own JSON, NaN kept: only the demo's own process reads it back; not a pickle, so that nothing
    read back from disk can run code)."""
    done = {}
    while True:
        with counter.get_lock():
            k = counter.value
            counter.value += 1
        if k >= len(LONGEST_FIRST):
            return done
        name = LONGEST_FIRST[k]
        _progress(f"{name} ...{' (second core)' if folder is not None else ''}")
        t0 = time.perf_counter()
        result = PARTS[name](out, False)
        wall = time.perf_counter() - t0
        _progress(f"{name} done ({wall:.0f} s)")
        if folder is None:
            done[name] = (result, wall)
        else:
            (folder / f"{name}.json").write_text(json.dumps({"result": result, "wall_s": wall}, default=_plain))


def _plain(value):
    """A numpy value as JSON's (a number or a list)."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"demo: {type(value).__name__} does not go to JSON")


def _icub_section(out: Path, short: bool) -> tuple[dict, list]:
    """The iCub arm paper's experiments on the iCub arm, a short version (4 s push, 3 s swings, 4 calibration poses);
    the full one, with a run per error source, is ``basesense icub --attribute``."""
    if short:
        return {}, []
    metrics = RunICubStudy(ICubStudyConfig(push_duration=4.0, motion_duration=3.0, calibration_poses=4))
    PlotICub(metrics, out / "icub.png")
    text = ICubMarkdown(metrics).replace("### iCub arm", "# The iCub arm", 1)
    note = (
        "A short version (4 s of pushing, 3 s per elbow speed, 4 calibration poses per weight); "
        "`basesense icub --attribute --out DIR` runs the full one and each error source alone, "
        "the documentation (docs/studies/icub.md) gives its figures and the causes of the differences from the paper."
    )
    head, rest = text.split("\n", 1)
    return metrics, [head, "", note, *rest.splitlines(), "", "![iCub Figs. 8 and 9](icub.png)", ""]


def _titan2_section(out: Path, short: bool) -> tuple[dict, list]:
    """The Titan II's 0.5 deg triangle (BSC 2000 Table 3) under PI, BSC-based P and plain P for one period, at the
    rule's gains as ``basesense track --arm titan2`` records them (``RECORDED_RULE_GAINS``; its search takes minutes
    per task)."""
    if short:
        return {}, []
    scenario = HydraulicTracking(task="small_triangle", duration=10.0)
    g = RECORDED_RULE_GAINS["small_triangle"]
    scenario.kp, scenario.ki, scenario.bsc_ki = g["kp"], g["pi_ki"], g["bsc_ki"]
    runs = RunTitan2Controllers(scenario)
    summary = Titan2Summary(scenario, runs)
    PlotJointTracking(runs, out / "titan2_small_triangle.png", joint=3, paper=PaperJointFigures(scenario.task))
    lines = [
        "# The hydraulic Titan II: PI against BSC-based P, plain P beside (BSC 2000 §4)",
        "",
        "Joint 3 of the Titan II (servo valves: orifice flow, a 100 Hz spool, a servo valve's null leakage; seal "
        "friction with stiction, rising with the held pressure; 0.0873° counts; the six-axis "
        "base sensor) follows the 0.5° triangle at 0.1 Hz for one period (the paper's Table 3 is over its whole "
        "run). Gains at 75 % of the onset of oscillation, as `basesense track --arm titan2` searches them "
        f"(Kp {g['kp']:.0f} N·m/rad, PI Ki {g['pi_ki']:.3g} N·m/(rad·s), BSC K_I {g['bsc_ki']:.3g} 1/s; plain P "
        "at the same Kp). "
        "`basesense track --arm titan2 --task triangle|small_triangle|circle|payload` runs each table in full; "
        "the documentation (docs/studies/titan2.md) gives them all and what sets the differences.",
        "",
        Titan2Markdown({"small_triangle": summary}),
        "![Titan II, 0.5 deg triangle](titan2_small_triangle.png)",
        "",
    ]
    return summary, lines


#: The base sensors the demo calibrates, in the report's order.
CALIBRATED_SENSORS = ("load_cells", "spoke_plate")


def _calibrate_sensor(out: Path, short: bool, *, sensor: str) -> tuple[dict, list]:
    """One base sensor's part of the calibration section: (its calibration's report, its table rows), on the
    reduced grid (a full-horizon part only: ``short`` is the parts' common signature)."""
    r = RunCalibration(
        # In this process, a pose at a time (the demo's two cores are both busy: a pool would only add its start)
        CalibrationRunConfig(sensor=sensor, short=True, execution=SweepExecution(executor="serial")),
        out / "calibration" / sensor,
        progress=False,
    )
    v, t = r["validation"], r["tilt_aware"]
    c = t["compliance_rad_per_Nm"]
    fmt = lambda d: " | ".join(f"{d[k]:.3f}" for k in ("f_Bz", "M_Bx", "M_By"))  # noqa: E731
    sets = " + ".join(r["calibration_sets"])
    rows = [f"| {sensor} | rigid eq. 15 (corrected), {sets} | {fmt(v['rms_error'])} | |"]
    if r["calibration_sets"] != t["calibration_sets"]:
        rows.append(f"| {sensor} | rigid, grid + extension | {fmt(t['rigid_rms_error'])} | |")
    rows += [
        f"| {sensor} | tilt-aware, grid + extension | {fmt(t['rms_error'])} | "
        f"{c['identified'][0] * 1e6:.2f} ± {c['standard_error'][0] * 1e6:.2f}, "
        f"{c['identified'][1] * 1e6:.2f} ± {c['standard_error'][1] * 1e6:.2f} "
        f"(mount: {c['mount_true'][0] * 1e6:.2f}, {c['mount_true'][1] * 1e6:.2f}) |",
        f"| {sensor} | tilt-aware, the mount's design compliance ({c['design_source']}) | "
        f"{fmt(t['design_compliance_rms_error'])} | {c['design'][0] * 1e6:.2f}, {c['design'][1] * 1e6:.2f} "
        f"(given) |",
        *(
            f"| {sensor} | tilt-aware, the design compliance x{k:g} | "
            f"{fmt(t[f'design_compliance_x{k:g}_rms_error'])} | {c['design'][0] * k * 1e6:.2f}, "
            f"{c['design'][1] * k * 1e6:.2f} (given, {100 * (k - 1):+.0f} %) |"
            for k in DESIGN_COMPLIANCE_OFF
        ),
        f"| {sensor} | the injected noise alone predicts | {fmt(v['predicted_rms_from_noise'])} | |",
    ]
    return {"validation": v, "tilt_aware": t}, rows


def _CalibrationLines(per_sensor: dict) -> tuple[dict, list]:
    """The calibration section (its reports by sensor, its markdown lines) from ``_calibrate_sensor``'s parts."""
    reports = {sensor: per_sensor[sensor][0] for sensor in CALIBRATED_SENSORS}
    rows = [row for sensor in CALIBRATED_SENSORS for row in per_sensor[sensor][1]]
    lines = [
        "# Base-sensor calibration floor (Gattringer et al. 2021 §4)",
        "",
        "Both sensors calibrated on the reduced grid (q1 in {-90, 0, 90}°, q2 in 15° steps, each pose approached "
        "from both sides, the base standing loaded before each measurement) plus the payload and elbow/wrist poses; "
        "held-out RMS error against the plant's true reduced base wrench about the sensing point. The tilt-aware "
        "reference adds the lean of the arm on the mount's rotational compliance C_Bx, C_By (identified with the "
        "rest; the mount's design value beside it). With a fifth of the full grid's poses the held joint-2 "
        "torque's friction scatter averages out less, so these floors sit above the full grid's; those are "
        "`basesense calibrate --sensor both`, in the documentation (docs/studies/calibration.md).",
        "",
        "| sensor | reference, calibration poses | f_Bz [N] | M_Bx [N·m] | M_By [N·m] | C_Bx, C_By [µrad/(N·m)] |",
        "|---|---|---|---|---|---|",
        *rows,
        "",
    ]
    return reports, lines


def _table1(summary: dict) -> list[str]:
    """The triangle's rows beside BSC 2000 Table 1, as markdown lines."""
    lines = [
        "| controller | RMS error [deg] | paper | max error [deg] | paper | longest recovery after a reversal [s] |",
        "|---|---|---|---|---|---|",
    ]
    for name, m in summary["controllers"].items():
        j, paper = m["joints"]["1"], PAPER_TRIANGLE[name]
        lines.append(
            f"| {name} | {j['rms_error_deg']:.4f} | {paper['rms_error_deg']:.4f} | {j['max_error_deg']:.4f} | "
            f"{paper['max_error_deg']:.3f} | {max(j['recovery_times_s'] or [0.0]):.2f} |"
        )
    return lines


def _tracking_section(out: Path, short: bool) -> tuple[dict, list]:
    """The ±0.1° triangle on the PUMA's joint 1 under PD, PID and BSC, beside BSC 2000 Table 1."""

    scenario = ElectricTracking(task="triangle", duration=5.0 if short else 20.0)
    runs = RunControllers(scenario)
    summary = TrackingSummary(scenario, runs)
    PlotJointTracking(runs, out / "tracking_triangle.png", paper=PAPER_TRIANGLE)
    lines = [
        "# Base sensor control against joint friction (PUMA 560 on the six-axis base sensor)",
        "",
        f"Joint 1 follows a ±0.1° triangle of 10 s period ({scenario.duration:g} s simulated, 300 Hz, "
        "0.00583° encoder counts, noisy base sensor). PD for 5 Hz and ζ = 0.5; PID integral gain at 80 % "
        "and BSC integral gain at 75 % of the limits of the sampled linearization "
        f"(PID {summary['integral_gain_limits'].get('pid', [float('nan')])[0]:.3f} × Kp·Kd/J, "
        f"BSC {summary['integral_gain_limits'].get('bsc', [float('nan')])[0]:.0f} 1/s). "
        "True joint angle against the reference; the paper's figures are BSC 2000 Table 1 "
        "(PD from Morel & Dubowsky 1996 Table I).",
        "",
        *_table1(summary),
        "",
        "![triangle tracking](tracking_triangle.png)",
        "",
    ]
    if short:
        return summary, lines
    # The gain rules on the structure: the limits above are the sampling's (the unstable pole
    # at 150 Hz, the same on a 100x stiffer base); the papers raised K_I to the onset of structural oscillation.
    rigid_pole = LimitPole(scenario, "bsc")
    elastic = copy.deepcopy(scenario)
    elastic.station.elastic_joints.enabled = True
    runs_e = RunControllers(elastic)
    summary_e = TrackingSummary(elastic, runs_e)
    pole = LimitPole(elastic, "bsc")
    summary["structural"] = {"summary": summary_e, "bsc_limit_pole": pole, "rigid_bsc_limit_pole": rigid_pole}
    lines += [
        "The same table with the PUMA's gears elastic (`station.elastic_joints`, K = 1e5 N·m/rad on joint 1 "
        "[EST]), so that the gain rules meet a structure: the BSC limit falls from "
        f"{summary['integral_gain_limits'].get('bsc', [float('nan')])[0]:.0f} 1/s (its unstable pole at "
        f"{rigid_pole['frequency_hz']:.0f} Hz, the sampling's Nyquist frequency) to "
        f"{summary_e['integral_gain_limits'].get('bsc', [float('nan')])[0]:.1f} 1/s (pole at "
        f"{pole['frequency_hz']:.1f} Hz, the joint's gear mode); K_I at 75 % of that. PID at 80 % of its own "
        f"limit there ({summary_e['integral_gain_limits'].get('pid', [float('nan')])[0]:.3f} × Kp·Kd/J). "
        "The paper's recovery after a reversal: PID ~2.5 s, BSC ~50 ms (BSC 2000 §3.3).",
        "",
        *_table1(summary_e),
        "",
    ]
    return summary, lines


def _insertion_section(out: Path, short: bool) -> tuple[dict, list]:
    """One tool-change cycle on the load cells, beside Gattringer et al. 2021 §7.2 (``_envelope_section`` adds
    the envelope).

    Short mode: one insertion subtask (0.5 mm, load cells) instead.
    """

    lines = ["# Tool change with admittance control from the base load cells (TX90L)", ""]
    if short:
        run = RunInsertion(InsertionScenario(sensor="load_cells", dx=5e-4, gap=5e-4, speed=0.02, hold=0.05))
        PlotInsertion(run, out / "insertion_wrench.png")
        m = run.metrics
        lines += [
            f"Short mode: one insertion (subtask 6), 0.5 mm off: {'success' if m['success'] else 'failure'}, "
            f"peak |F| {m['max_force_N']:.1f} N.",
            "",
            "![insertion](insertion_wrench.png)",
            "",
        ]
        return {"insertion": m}, lines
    s = ToolChangeScenario(dx=8e-4)
    s.insertion.sensor = "load_cells"
    run = RunToolChange(s)
    PlotInsertion(run, out / "tool_change_wrench.png", subtasks=run.metrics["subtasks"])
    m = run.metrics
    lines += [
        "The nine subtasks of §7.1 with the tool displaced 0.8 mm in subtask 5 (eight times the 0.1 mm clearance); "
        "admittance in x, y from the load cells' estimate in subtasks 1, 4 and 6. True contact wrench at the TCP "
        f"(2 ms low-pass): {'success' if m['success'] else 'failure'}, peak |F| {m['max_force_N']:.1f} N "
        f"(limit 100 N), peak |M| {m['max_moment_Nm']:.2f} N·m (limit 20 N·m).",
        "",
        "| subtask | simulated [s] | wall [s] | peak |F| [N] | peak lateral [N] | estimate's peak [N] |",
        "|---|---|---|---|---|---|",
    ]
    for name, v in m["subtasks"].items():
        lines.append(
            f"| {name} | {v['t_end_s'] - v['t_start_s']:.2f} | {v['wall_s']:.1f} | {v['max_force_N']:.1f} | "
            f"{v['max_lateral_force_N']:.1f} | {v['max_measured_force_N']:.1f} |"
        )
    lines += ["", "![tool change](tool_change_wrench.png)", ""]
    return {"cycle": m}, lines


def _envelope_section(out: Path, short: bool) -> tuple[dict, list]:
    """A small envelope, position only against admittance from the load cells, lateral and tilt (full mode only)."""

    envelopes = {}
    config = EnvelopeStudyConfig(
        sensors=["none", "load_cells"],
        axes=["lateral", "tilt"],
        lateral=[4e-4, 2.4e-3],
        tilt=[2e-3, 3e-2],
        samples=1,
        rel_tol=0.4,
        cycle="tool_change",
        chain="ideal",
        execution=SweepExecution(executor="serial"),  # its cycles in this process (both cores are busy)
    )
    for axis in config.axes:
        for sensor in config.sensors:
            key = f"{sensor}/{axis}"
            envelopes[key] = InsertionEnvelope(
                config, sensor, axis, out / "envelope" / f"{sensor}_{axis}", progress=True
            )
            r = envelopes[key]
            unit, scale = ("mm", 1e3) if axis == "lateral" else ("deg", np.degrees(1.0))
            _progress(f"envelope {key}: ±{r['envelope'] * scale:.2f} {unit} ({r['cycles']} cycles)")
    PlotEnvelope(envelopes, out / "envelope_scatter.png")
    lines = [
        "Small envelope (1 random direction per magnitude, bisection to 40 %; `basesense insert-envelope` runs the "
        "full study, `basesense insert-sensitivity` its sensitivity to the estimated figures): the largest "
        "misalignment at which every cycle succeeded. The TX90L under the industrial servo (`plants/servo.py`: "
        "integral action on the motor encoders, elastic joints; 0.16 N/µm laterally at the TCP), point contact of "
        "the tool's rim spheres on the clamp's boxes (`plants/toolholder.py`). At this resolution the sampled "
        "joint PD of the first studies read the same lateral rows (±0.90 mm, first failure 1.40 mm, position only; "
        "±1.40 mm, 1.90 mm, with admittance; both contact models). The finer insertion-cycle study "
        "(`basesense insert-envelope --cycle insertion`, 4 directions per magnitude, bisection to 10 %) tells them "
        "apart by how they fail: beyond ±0.76 mm position only the PD stalls below the force limit (unseated at "
        "45 N), the servo reaches the force limit (~100 N). The tilt's limit is the seat: a tool held at its tilt "
        "rests on its rim (`tests/test_insertion_tilt.py`).",
        "",
        "| control | axis | envelope | first failure | cycles | paper |",
        "|---|---|---|---|---|---|",
    ]
    for axis in ("lateral", "tilt"):
        unit, scale, k = ("mm", 1e3, 0) if axis == "lateral" else ("deg", np.degrees(1.0), 1)
        for sensor, name, paper in (
            ("none", "position only", "position"),
            ("load_cells", "admittance, load cells", "admittance"),
        ):
            r = envelopes[f"{sensor}/{axis}"]
            lines.append(
                f"| {name} | {axis} | ±{r['envelope'] * scale:.2f} {unit} | {r['first_failure'] * scale:.2f} "
                f"{unit} | {r['cycles']} | ±{PAPER_ENVELOPE[paper][k] * scale:.2f} {unit} |"
            )
    lines += ["", "![envelope](envelope_scatter.png)", ""]
    return envelopes, lines


def _stability_section(out: Path, short: bool) -> tuple[dict, list]:
    """Lange's pressing loop at Ĉ/C = 1.9 and every loop's limit checked by simulation (the BSC row not in short)."""

    press = PressLoopScenario(ratio=[1.9])
    run = SimulatePressLoop(press)
    run.metrics["spectral_radius"] = float(max(abs(PressLoopPoles(press))))
    PlotPressLoop(run, press, out / "press_force.png")
    m = run.metrics

    run = RunStiffContact(StiffContactScenario(ratio=3.0, duration=0.7 if short else 1.0))
    PlotStiffContact(run, out / "stiff_contact.png")
    arm = run.metrics
    run = RunStiffContact(
        WithElasticJoints(StiffContactScenario(ratio=3.0, duration=2.0 if short else ELASTIC_JOINT_PRESS_DURATION))
    )
    PlotStiffContact(run, out / "stiff_contact_elastic.png")
    elastic = run.metrics
    identification = None
    if not short:
        identification = IdentifyArmCompliance(PressingIdentificationScenario())
    rows = StabilityTable(include_bsc=not short, out=out / "bsc_confirm", include_arm=not short)
    lines = [
        "# Position-based force control (Lange et al.) and every loop's stability",
        "",
        "x_d = x + Ĉ(f − f_d) pressing on a 0.003 mm/N contact (the KR16's vertical compliance) behind an ideal "
        f"position loop, Ĉ = 1.9 C: max|z| = {m['spectral_radius']:.3f}, final force "
        f"{m['final_force_N'][0]:.3f} N for f_d = 50 N (the paper: stable for Ĉ < 2C, final value f_d).",
        "",
        "![press](press_force.png)",
        "",
        "The TX90L pressing on a table (0.003 mm/N vertical, 0.030 mm/N lateral, the KR16's figures) from a "
        "20 mm/s approach, f_d = 50 N, Ĉ = 3 C, the force law at 4 ms through DLS IK and a PI joint loop: "
        f"impact peak {arm['impact_peak_N']:.1f} N, overshoot {100 * arm['overshoot']:.0f} %, settling "
        f"{arm['settling_time_s']:.2f} s (±2 %), steady-state error {arm['steady_state_error_N']:.2f} N.",
        "",
        "![stiff contact](stiff_contact.png)",
        "",
        "The same with elastic joints (motor-side encoders, joint springs; the joint loop retuned for them, "
        "Ĉ still 3 × the table's compliance): "
        f"impact peak {elastic['impact_peak_N']:.1f} N, overshoot {100 * elastic['overshoot']:.0f} %, settling "
        f"{elastic['settling_time_s']:.2f} s, steady-state error {elastic['steady_state_error_N']:.2f} N.",
        "",
        "![stiff contact, elastic joints](stiff_contact_elastic.png)",
        "",
    ]
    if identification is not None:
        r = identification
        lines += [
            "Compliance identification from pressing data (eqs. 18, 22; elastic joints, motor-side encoders, "
            "the gears' friction off as the method assumes, three postures of five settled steps): "
            f"joints {r['joints']}: c_q = "
            + ", ".join(f"{1e6 * c:.3f}" for c in r["c_q_identified_rad_per_Nm"])
            + " µrad/(N·m) (true "
            + ", ".join(f"{1e6 * c:.3f}" for c in r["c_q_true_rad_per_Nm"])
            + "); the table "
            f"{1e3 * r['c_e_identified_m_per_N']:.5f} mm/N (true {1e3 * r['c_e_true_m_per_N']:.5f}).",
            "",
        ]
    lines += [
        "Each loop's limit from the sampled linearization, and simulation 5 % inside and outside it:",
        "",
        *StabilityTableMarkdown(rows),
        "",
    ]
    return {
        "press": m,
        "stiff_contact": arm,
        "stiff_contact_elastic": elastic,
        "identification": identification,
        "table": [r.as_dict() for r in rows],
    }, lines


#: The demo's parts by name, in the report's order: each (out, short) -> (its JSON-ready results, its lines).
PARTS = {
    "static": _static_section,
    "tracking_triangle": _tracking_section,
    "tool_change": _insertion_section,
    "envelope": _envelope_section,
    "stability": _stability_section,
    **{f"calibration {sensor}": functools.partial(_calibrate_sensor, sensor=sensor) for sensor in CALIBRATED_SENSORS},
    "icub": _icub_section,
    "titan2": _titan2_section,
}
#: The parts the short version leaves out.
FULL_ONLY = ("envelope", "calibration load_cells", "calibration spoke_plate")
#: The order in which the two cores take the parts: longest first (their wall times on this 2-core machine, two
#: parts at once: envelope 160-200 s, stability 95-137, each calibration 80-135, tracking 80-90, static 30-38, the
#: rest under 20), so that the last to start are the shortest.
LONGEST_FIRST = (
    "envelope",
    "stability",
    "calibration spoke_plate",
    "calibration load_cells",
    "tracking_triangle",
    "static",
    "titan2",
    "icub",
    "tool_change",
)
