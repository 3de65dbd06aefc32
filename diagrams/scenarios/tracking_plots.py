"""Pictures of the tracking runs: joint tracking and error vs time (BSC 2000 Fig. 8), the XY circle (Fig. 9),
the torque-tracking test (Fig. 6).

Each function takes the runs of ``basesense.diagrams.scenarios.tracking.RunTracking`` (or the Titan II's
``RunTitan2Tracking``) for one or more controllers ({controller name: TrackingRun}) and writes a PNG.

Examples:
    >>> from basesense.diagrams.scenarios.tracking import RunTracking, ElectricTracking
    >>> from basesense.diagrams.scenarios.tracking_plots import PlotJointTracking
    >>> runs = {"bsc": RunTracking(ElectricTracking(duration=2.0, bsc_ki=500.0))}  # doctest: +SKIP
    >>> PlotJointTracking(runs, "out/track.png")  # doctest: +SKIP
"""

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from basesense.diagrams.analysis.plots import SaveFigure

COLORS = {"pd": "tab:gray", "pid": "tab:orange", "pi": "tab:orange", "bsc": "tab:blue", "open": "tab:gray"}


def _series(run, name: str):
    t, x = run.logs[name]
    return np.asarray(t), np.asarray(x)


def PlotJointTracking(runs: dict, path=None, joint: int | None = None, *, paper: dict | None = None) -> Figure:
    """Reference and true angle (offset from the start, deg) above the error (deg), per controller."""
    first = next(iter(runs.values()))
    j = (joint or int(next(iter(first.metrics["joints"])))) - 1
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for k, (name, m) in enumerate(runs.items()):
        t, x = _series(m, "joint_state")
        _, ref = _series(m, "reference")
        q0 = ref[j, 0]
        if k == 0:
            a1.plot(t, np.degrees(ref[j] - q0), "k--", lw=1.0, label="desired")
        a1.plot(t, np.degrees(x[j] - q0), color=COLORS.get(name), lw=1.0, label=name)
        stats = m.metrics["joints"][str(j + 1)]
        label = f"{name}: RMS {stats['rms_error_deg']:.4f}°, max {stats['max_error_deg']:.4f}°"
        if paper and name in paper:
            label += f" (paper {paper[name]['rms_error_deg']:.4f}° / {paper[name]['max_error_deg']:.3f}°)"
        a2.plot(t, np.degrees(ref[j] - x[j]), color=COLORS.get(name), lw=0.8, label=label)
    count = first.metrics["joints"][str(j + 1)]["encoder_count_deg"]
    if count:
        for s in (-1, 1):
            a2.axhline(s * count, color="k", lw=0.6, ls=":", label=f"± one count ({count:.4f}°)" if s > 0 else "_")
    a1.set_ylabel(f"joint {j + 1} - q0 [deg]")
    a2.set_ylabel("error [deg]")
    a2.set_xlabel("t [s]")
    a1.legend(fontsize=8)
    a2.legend(fontsize=7)
    a1.set_title(f"{first.metrics['task']}: joint {j + 1} tracking", fontsize=9)
    for a in (a1, a2):
        a.grid(alpha=0.3)
    return SaveFigure(fig, path)


def _plot_plane(runs: dict, path, *, series: str, unit: str, digits: int, axes: tuple[str, str], title: str) -> Figure:
    """The TCP's path in a plane about the circle's centre, per controller: the circle metrics'
    ``<series>_actual_<unit>`` and ``<series>_desired_<unit>`` point lists and their ``max_error_<unit>`` and
    ``rms_error_<unit>``."""
    fig, ax = plt.subplots(figsize=(6, 6))
    for k, (name, m) in enumerate(runs.items()):
        c = m.metrics["circle"]
        xy = np.asarray(c[f"{series}_actual_{unit}"])
        if k == 0:
            d = np.asarray(c[f"{series}_desired_{unit}"])
            ax.plot(d[:, 0], d[:, 1], "k--", lw=1.0, label="desired")
        shown = unit.replace("um", "µm")
        ax.plot(
            xy[:, 0],
            xy[:, 1],
            color=COLORS.get(name),
            lw=0.8,
            label=f"{name}: max {c[f'max_error_{unit}']:.{digits}f} {shown}, "
            f"RMS {c[f'rms_error_{unit}']:.{digits}f} {shown}",
        )
    ax.set_aspect("equal")
    ax.set_xlabel(axes[0])
    ax.set_ylabel(axes[1])
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return SaveFigure(fig, path)


def PlotCircle(runs: dict, path=None) -> Figure:
    """TCP path in the horizontal plane [µm] about the circle's centre, per controller."""
    return _plot_plane(
        runs,
        path,
        series="xy",
        unit="um",
        digits=0,
        axes=("x [µm]", "y [µm]"),
        title="350 µm circle with joints 1-3 (BSC 2000 Fig. 9 analogue)",
    )


def PlotTorqueTracking(runs: dict, path=None) -> Figure:
    """Desired and transmitted joint-1 torque, and the motor torque [N·m], per controller."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for k, (name, m) in enumerate(runs.items()):
        t, tau = _series(m, "true_joint_torque")
        _, ff = _series(m, "feedforward")
        if k == 0:
            a1.plot(t, ff[0], "k--", lw=1.0, label="desired")
        stats = m.metrics["torque"]
        a1.plot(
            t,
            tau[0],
            color=COLORS.get(name),
            lw=0.9,
            label=f"{name}: transmitted (RMS error {stats['rms_error_Nm']:.2f} N·m)",
        )
        _, motor = _series(m, "measured_motor_torque")
        G = stats.get("gear_ratio", 1.0)
        a2.plot(t, G * motor[0], color=COLORS.get(name), lw=0.9, label=f"{name}: motor (joint side)")
    a1.set_ylabel("joint 1 torque [N·m]")
    a2.set_ylabel("motor torque [N·m]")
    a2.set_xlabel("t [s]")
    a1.set_title("torque tracking against joint friction (BSC 2000 Fig. 6 analogue)", fontsize=9)
    for a in (a1, a2):
        a.legend(fontsize=7)
        a.grid(alpha=0.3)
    return SaveFigure(fig, path)


def PlotTitan2Circle(runs: dict, path=None) -> Figure:
    """The Titan II's TCP in the plane of joints 2 and 3 [mm] about the circle's centre, per controller (the metrics
    of ``basesense.diagrams.scenarios.titan2_tracking.RunTitan2Tracking``; BSC 2000 Fig. 12 analogue)."""
    radius = next(iter(runs.values())).metrics["circle"]["radius_mm"]
    return _plot_plane(
        runs,
        path,
        series="plane",
        unit="mm",
        digits=2,
        axes=("along the reach [mm]", "up [mm]"),
        title=f"{radius:g} mm circle with joints 2-3 (BSC 2000 Fig. 12 analogue)",
    )
