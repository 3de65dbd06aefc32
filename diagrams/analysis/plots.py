"""Pictures of the analysis engine: eigenvalues, Bode plots, sweep curves and heatmaps.

Where a sweep recorded the linearization's spectral radius, its stability boundary
(radius = 1) is drawn over the simulated results: a vertical line on a 1-D curve, a
contour on a 2-D heatmap.

Examples:
    >>> from basesense.diagrams.scenarios.single_joint import PORT_UNITS, SingleJointOperatingPoint, SingleJointScenario
    >>> from basesense.diagrams.analysis.linearize import LinearizeSampled
    >>> from basesense.diagrams.analysis.plots import PlotEigenvalues
    >>> d, c = SingleJointOperatingPoint(SingleJointScenario())
    >>> PlotEigenvalues(LinearizeSampled(d, c, [], [], units=PORT_UNITS), "out/eig.png")  # doctest: +SKIP
"""

import re
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import PathCollection
from matplotlib.figure import Figure

from basesense.diagrams.analysis.configs import FieldUnit, MetricUnit
from basesense.diagrams.analysis.registry import GetScenario
from basesense.plants.validation import ConfigError

STATUS_COLORS = {"ok": "tab:green", "unstable": "tab:red", "failed": "tab:gray"}


#: A unit in an axis label: ``[unit]`` (``[-]`` for a ratio or a count).
_UNIT = re.compile(r"\[[^\]]+\]")


def _has_data(ax) -> bool:
    return bool(ax.lines or ax.collections or ax.images or ax.patches)


def FigureProblems(fig: Figure) -> list[str]:
    """What keeps ``fig`` from the library's figure standard, one line a fault (none: it meets it).

    The standard: the figure has a title (its own or its top panel's); every panel with data has a y label
    and an x label (or shares its x axis with a labelled panel), each with its unit in brackets (``[N]``,
    ``[-]`` for a ratio or a count, categorical axes excepted); in a panel of more than one line or marker
    set, every one has a legend entry (one entry names the lines drawn alike); a linear y axis is set by its
    data (the named lines span at least a fifth of it).

    Examples:
        >>> import matplotlib.pyplot as plt
        >>> from basesense.diagrams.analysis.plots import FigureProblems
        >>> fig, ax = plt.subplots()
        >>> _ = ax.plot([0, 1], [0, 2], label="f_z")
        >>> FigureProblems(fig)
        ['no title', 'panel 1: no x label', 'panel 1: no y label']
    """
    fig.draw_without_rendering()  # the tick labels, which tell a categorical axis, exist once drawn
    problems = []
    panels = [ax for ax in fig.axes if ax.get_visible() and _has_data(ax) and ax.get_label() != "<colorbar>"]
    if not (fig.get_suptitle() or any(ax.get_title() or ax.get_title(loc="left") for ax in fig.axes)):
        problems.append("no title")
    for k, ax in enumerate(panels, start=1):
        name = f"panel {k}" + (f" ({ax.get_title()[:40]})" if ax.get_title() else "")
        shared = ax.get_shared_x_axes().get_siblings(ax)
        x_label = ax.get_xlabel() or next((a.get_xlabel() for a in shared if a.get_xlabel()), "")
        for axis, label, ticks in (
            ("x", x_label, ax.get_xticklabels()),
            ("y", ax.get_ylabel(), ax.get_yticklabels()),
        ):
            categorical = any(t.get_text() and not _numeric(t.get_text()) for t in ticks)
            if not label:
                problems.append(f"{name}: no {axis} label")
            elif not _UNIT.search(label) and not categorical:
                problems.append(f"{name}: {axis} label '{label}' has no [unit]")
        markers = [c for c in ax.collections if isinstance(c, PathCollection)]  # scatter, not a heatmap or contour
        drawn = [a for a in [*ax.lines, *markers] if _artist_size(a) > 0]
        if len(drawn) > 1:
            named = {_style(a) for a in drawn if not a.get_label().startswith("_")}
            unnamed = [a for a in drawn if a.get_label().startswith("_") and _style(a) not in named]
            if unnamed:
                problems.append(f"{name}: {len(unnamed)} of {len(drawn)} lines or marker sets have no legend entry")
            elif ax.get_legend() is None and not fig.legends and not _named_elsewhere(ax, fig):
                problems.append(f"{name}: no legend")
        if ax.get_yscale() == "linear":
            ys = [np.asarray(line.get_ydata(), float) for line in ax.lines if not line.get_label().startswith("_")]
            ys = [y[np.isfinite(y)] for y in ys if np.size(y) > 1]
            ys = [y for y in ys if y.size]
            if ys:
                lo, hi = min(float(y.min()) for y in ys), max(float(y.max()) for y in ys)
                bottom, top = ax.get_ylim()
                if hi > lo and hi - lo < 0.2 * abs(top - bottom):
                    problems.append(
                        f"{name}: the data span {lo:.3g} to {hi:.3g} of a y axis from {bottom:.3g} to {top:.3g}"
                    )
    return problems


def _numeric(text: str) -> bool:
    try:
        float(text.replace("−", "-").replace("$", "").replace("\\mathdefault{", "").replace("}", "").replace("^", "e"))
    except ValueError:
        return False
    return True


def _named_elsewhere(ax, fig) -> bool:
    """Whether another panel's legend names every line of ``ax`` (stacked panels of the same quantities share the
    top panel's legend)."""
    entries = {t.get_text() for other in fig.axes if other.get_legend() for t in other.get_legend().get_texts()}
    labels = {a.get_label() for a in [*ax.lines, *ax.collections] if not a.get_label().startswith("_")}
    return bool(labels) and labels <= entries


def _style(artist) -> tuple:
    """How a line or marker set looks: one legend entry names every artist drawn alike (three dotted limits)."""
    if hasattr(artist, "get_linestyle") and hasattr(artist, "get_marker"):
        return (str(artist.get_color()), artist.get_linestyle(), str(artist.get_marker()))
    return (id(artist),)


def _artist_size(artist) -> int:
    if hasattr(artist, "get_xdata"):
        return int(np.size(artist.get_xdata()))
    if hasattr(artist, "get_offsets"):
        return int(len(artist.get_offsets()))
    return 1


def SaveFigure(fig, path=None, dpi: int = 110) -> Figure:
    """Lays out a matplotlib figure and, with a ``path``, writes it (PNG) and closes it (pyplot forgets it;
    the Figure still displays and saves). Returns the Figure: every Plot function of the library ends here,
    so a notebook shows what it returns and a script passes a path."""
    fig.tight_layout()
    if path is not None:
        fig.savefig(Path(path), dpi=dpi)
        plt.close(fig)
    return fig


def PlotEigenvalues(lin, path=None) -> Figure:
    """z-plane (with the unit circle) or s-plane eigenvalues of a Linearization; writes PNG."""
    lam = lin.eigenvalues()
    fig, ax = plt.subplots(figsize=(5.5, 5))
    if lin.time_step > 0:
        t = np.linspace(0, 2 * np.pi, 400)
        ax.plot(np.cos(t), np.sin(t), "k-", lw=0.8, label="|z| = 1: the stability limit")
        ax.set_xlabel("Re z [-]")
        ax.set_ylabel("Im z [-]")
        ax.set_aspect("equal")
        title = f"discrete eigenvalues (h = {lin.time_step:g} s)"
    else:
        ax.axvline(0, color="k", lw=0.8, label="Re s = 0: the stability limit")
        ax.set_xlabel("Re s [1/s]")
        ax.set_ylabel("Im s [rad/s]")
        title = "continuous eigenvalues"
    ax.plot(lam.real, lam.imag, "x", color="tab:blue", label=f"eigenvalues ({lam.size})")
    ax.legend(fontsize=8, loc="best")
    st = lin.stability()
    ax.set_title(f"{title}\n{st['verdict']}, margin {st['margin']:.3g}", fontsize=9)
    ax.grid(alpha=0.3)
    return SaveFigure(fig, path)


def PlotBode(lin, path=None, max_pairs: int = 6) -> Figure:
    """Magnitude and phase from each input channel to each output channel (first pairs); PNG."""
    pairs = [(i, j) for j in range(len(lin.inputs)) for i in range(len(lin.outputs))][:max_pairs]
    fmax = 0.5 / lin.time_step if lin.time_step > 0 else 1e3
    f = np.logspace(-1, np.log10(fmax * 0.999), 400)
    H = lin.frequency_response(f) if pairs else None
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    styles = ("-", "--", "-.", ":")  # pairs with the same curve (a phase shared by two outputs) stay visible
    for k, (i, j) in enumerate(pairs):
        h = H[:, i, j]
        label = f"{lin.inputs[j].name} -> {lin.outputs[i].name} [{lin.outputs[i].units}/{lin.inputs[j].units}]"
        style = {"color": f"C{k}", "ls": styles[k % len(styles)], "lw": 1.6 - 0.2 * (k % len(styles))}
        a1.loglog(f, np.maximum(np.abs(h), 1e-300), label=label, **style)
        a2.semilogx(f, np.degrees(np.unwrap(np.angle(h))), label=label, **style)
    a1.set_ylabel("|H| [output units / input units]")
    a2.set_ylabel("phase [deg]")
    a2.set_xlabel("frequency [Hz]")
    if pairs:
        a1.legend(fontsize=7)
        a2.legend(fontsize=7)
    a1.set_title("Bode" + (f" (sampled, Nyquist {fmax:g} Hz)" if lin.time_step > 0 else " (continuous)"), fontsize=9)
    for a in (a1, a2):
        a.grid(alpha=0.3, which="both")
    return SaveFigure(fig, path)


def StabilityBoundary1D(x: np.ndarray, radius: np.ndarray) -> list[float]:
    """Values of x where the linearized spectral radius crosses 1 (linear interpolation)."""
    x, r = np.asarray(x, float), np.asarray(radius, float)
    order = np.argsort(x)
    x, r = x[order], r[order]
    out = []
    for k in range(len(x) - 1):
        a, b = r[k] - 1, r[k + 1] - 1
        if np.isfinite(a) and np.isfinite(b) and a * b < 0:
            out.append(float(x[k] - a * (x[k + 1] - x[k]) / (b - a)))
    return out


def PlotSweep1D(result, key: str, metric: str, *, path=None) -> Figure:
    """A metric along one swept field, coloured by status, with the linearized boundary; PNG."""
    rows = [r for r in result.rows if isinstance(r[key], int | float)]
    x = np.array([r[key] for r in rows], float)
    y = np.array([r.get(metric, np.nan) for r in rows], float)
    fig, ax = plt.subplots(figsize=(7, 4))
    for status, color in STATUS_COLORS.items():
        sel = [r["status"] == status for r in rows]
        if any(sel):
            yy = np.where(np.isfinite(y), y, 0.0)
            ax.plot(x[sel], yy[sel], "o", color=color, label=f"simulated: {status}")
    ok = np.isfinite(y)
    if ok.any():
        ax.plot(x[ok], y[ok], "-", color="tab:blue", lw=0.8, alpha=0.6, label="simulated (finite values)")
    if rows and "lin_spectral_radius" in rows[0]:
        radius = np.array([r["lin_spectral_radius"] for r in rows], float)
        for b in StabilityBoundary1D(x, radius):
            ax.axvline(b, color="k", ls="--", label=f"linearized limit {b:.4g}")
        ax2 = ax.twinx()
        ax2.plot(x, radius, "k:", lw=1, label="linearized spectral radius")
        ax2.axhline(1.0, color="k", lw=0.5, label="radius 1: the stability limit")
        ax2.set_ylabel("linearized spectral radius [-]")
        ax2.legend(fontsize=8, loc="lower right")
    ax.set_xlabel(_swept_label(result, key))
    ax.set_ylabel(_metric_label(metric, result))
    ax.set_title(f"{_scenario_name(result)}: {metric} along {key}", fontsize=9)
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    return SaveFigure(fig, path)


def _scenario_name(result) -> str:
    return str(result.header.get("spec", {}).get("scenario", "sweep"))


def _swept_label(result, key: str) -> str:
    """A swept field's axis label with its documented unit (``FieldUnit``) where the scenario's config gives one."""
    try:
        unit = FieldUnit(GetScenario(_scenario_name(result)).config_type, key)
    except ConfigError:  # a sweep read back without its scenario registered: the name alone
        unit = None
    return f"{key} [{unit}]" if unit else key


def _metric_label(metric: str, result=None) -> str:
    """A metric's axis label with its unit: the scenario's ``metric_units``, else read off the name."""
    unit = None
    if result is not None:
        try:
            unit = GetScenario(_scenario_name(result)).metric_units.get(metric)
        except ConfigError:  # a sweep read back without its scenario registered
            pass
    unit = unit or MetricUnit(metric)
    return f"{metric} [{unit}]" if unit else metric


def PlotSweep2D(result, key_x: str, key_y: str, metric: str, *, path=None) -> Figure:
    """Heatmap of a metric over two swept fields, unstable/failed points marked, boundary contour; PNG."""
    rows = result.rows
    xs = sorted({r[key_x] for r in rows})
    ys = sorted({r[key_y] for r in rows})
    Z = np.full((len(ys), len(xs)), np.nan)
    R = np.full((len(ys), len(xs)), np.nan)
    fig, ax = plt.subplots(figsize=(7, 5))
    marked = set()
    for r in rows:
        i, j = ys.index(r[key_y]), xs.index(r[key_x])
        Z[i, j] = r.get(metric, np.nan) if r["status"] == "ok" else np.nan
        R[i, j] = r.get("lin_spectral_radius", np.nan)
        if r["status"] != "ok":
            label = "_" if r["status"] in marked else f"simulated: {r['status']}"
            marked.add(r["status"])
            ax.plot(r[key_x], r[key_y], "x", color=STATUS_COLORS[r["status"]], ms=8, label=label)
    mesh = ax.pcolormesh(xs, ys, Z, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=_metric_label(metric, result))
    if np.isfinite(R).sum() >= 4 and np.nanmin(R) < 1 < np.nanmax(R):
        ax.contour(xs, ys, R, levels=[1.0], colors="w", linestyles="--")
    ax.set_xlabel(_swept_label(result, key_x))
    ax.set_ylabel(_swept_label(result, key_y))
    ax.set_title(f"{_scenario_name(result)}: {metric} (dashed: the linearized boundary)", fontsize=9)
    if marked:
        ax.legend(fontsize=8, loc="best")
    return SaveFigure(fig, path)


def PlotObservability(results: dict, path=None, title: str = "") -> Figure:
    """Bar chart of the singular values of each sensor layout's map from the EE wrench; PNG.

    Args:
        results: Layout name -> ``basesense.systems.observability.Observability``.
    """
    fig, ax = plt.subplots(figsize=(8, 4))
    width = 0.8 / max(len(results), 1)
    for i, (name, obs) in enumerate(results.items()):
        s = np.zeros(6)
        s[: obs.singular_values.size] = obs.singular_values
        ax.bar(np.arange(6) + i * width, np.maximum(s, 1e-12), width, label=f"{name} (rank {obs.rank})")
    ax.set_yscale("log")
    ax.set_ylim(1e-8, None)
    ax.set_xticks(np.arange(6) + 0.4 - width / 2)
    ax.set_xticklabels([f"σ{i + 1}" for i in range(6)])
    ax.set_ylabel("singular value [N·m, N per N·m, N of EE wrench]")
    ax.set_title(title or "what each sensor layout sees of the EE wrench", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    return SaveFigure(fig, path)
