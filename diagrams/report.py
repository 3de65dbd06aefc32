"""The demo report, with plots, in out/report.md: the static job on every arm and mount, and the
BSC triangle on the PUMA (PD, PID, BSC) beside the paper's Table 1.

Example:
    >>> from pathlib import Path
    >>> from diagrams.report import WriteDemoReport
    >>> WriteDemoReport(Path("out"), short=True)  # doctest: +SKIP
"""

import json
from pathlib import Path

import numpy as np

from diagrams.static_scenario import RunStatic, StaticScenario
from plants.station import StationConfig

#: Demo poses [rad]: a general pose for each arm (TX90L: q2 = 30°, q5 = 35°).
DEMO_POSES = {
    "puma560": [0.3, 0.5, -0.4, 0.2, 0.6, 0.1],
    "tx90l": [0.3, 0.52, 0.3, 0.2, 0.6, 0.1],
}
MOUNTS = ("six_axis", "load_cells", "spoke_plate", "ideal")


def PlotBaseWrench(logs: dict, metrics: dict, path: Path) -> None:
    """Writes a PNG of the logged true base wrench with the expected values dotted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, w = logs["true_base_wrench"]
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i, label in enumerate(["τx", "τy", "τz"]):
        axes[0].plot(t, w[i], label=label)
    for i, label in enumerate(["fx", "fy", "fz"]):
        axes[1].plot(t, w[3 + i], label=label)
    expected = metrics["base_wrench_expected"]
    for i in range(3):
        axes[0].axhline(expected[i], ls=":", c="k", lw=0.8)
        axes[1].axhline(expected[3 + i], ls=":", c="k", lw=0.8)
    axes[0].set_ylabel("base torque at Bo in B [N·m]")
    axes[1].set_ylabel("base force in B [N]")
    axes[1].set_xlabel("time [s]")
    axes[0].legend(ncol=3)
    axes[1].legend(ncol=3)
    axes[0].set_title(f"{metrics['arm']} on {metrics['mount']}: true base wrench (dotted: expected)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def WriteDemoReport(out: Path, short: bool = False) -> dict:
    """Runs the static scenario for both arms on every mount and the BSC triangle; writes report.md.

    Args:
        out: Output folder (created).
        short: Short settling (1 s instead of 8 s) and a 5 s triangle instead of 20 s, for tests.

    Returns:
        The metrics of every run, keyed "arm/mount".
    """
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    rows = []
    for arm in ("puma560", "tx90l"):
        for mount in MOUNTS:
            scenario = StaticScenario(station=StationConfig(arm=arm, mount=mount, q0=DEMO_POSES[arm]))
            scenario.settle_time = 1.0 if short else 8.0
            metrics, logs = RunStatic(scenario)
            key = f"{arm}/{mount}"
            results[key] = metrics
            png = f"base_wrench_{arm}_{mount}.png"
            PlotBaseWrench(logs, metrics, out / png)
            f0 = metrics.get("mount_lowest_natural_frequency_hz", float("nan"))
            rows.append((arm, mount, metrics["base_wrench_relative_error"], f0,
                         np.array(metrics["base_wrench_measured"]), png, metrics["saturated_any"]))  # fmt: skip
    lines = [
        "# basesense demo: arms at rest on instrumented bases",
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
        lines.append(f"| {arm} | {mount} | {err:.1e} | {f0:.1f} | {w[5]:.2f} | {w[0]:.2f} | {w[1]:.2f} | {sat} |")
    lines.append("")
    for arm, mount, _, _, _, png, _ in rows:
        lines += [f"## {arm} on {mount}", "", f"![{arm} {mount}]({png})", ""]
    tracking, tracking_lines = _tracking_section(out, short)
    results["tracking_triangle"] = tracking
    lines += tracking_lines
    (out / "metrics.json").write_text(json.dumps(results, indent=2))
    (out / "report.md").write_text("\n".join(lines))
    print(f"wrote {out / 'report.md'}")
    return results


def _tracking_section(out: Path, short: bool) -> tuple[dict, list]:
    """The ±0.1° triangle on the PUMA's joint 1 under PD, PID and BSC, beside BSC 2000 Table 1."""
    from diagrams.tracking import PAPER_TRIANGLE, RunControllers, TrackingScenario, TrackingSummary
    from diagrams.tracking_plots import PlotJointTracking

    scenario = TrackingScenario(task="triangle", duration=5.0 if short else 20.0)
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
        "| controller | RMS error [deg] | paper | max error [deg] | paper | longest recovery after a reversal [s] |",
        "|---|---|---|---|---|---|",
    ]
    for name, m in summary["controllers"].items():
        j = m["joints"]["1"]
        paper = PAPER_TRIANGLE[name]
        lines.append(f"| {name} | {j['rms_error_deg']:.4f} | {paper['rms_error_deg']:.4f} | {j['max_error_deg']:.4f} | "
                     f"{paper['max_error_deg']:.3f} | {max(j['recovery_times_s'] or [0.0]):.2f} |")  # fmt: skip
    lines += ["", "![triangle tracking](tracking_triangle.png)", ""]
    return summary, lines
