"""Pictures of the analysis engine: eigenvalues, Bode plots, sweep curves and heatmaps.

Where a sweep recorded the linearization's spectral radius, its stability boundary
(radius = 1) is drawn over the simulated results: a vertical line on a 1-D curve, a
contour on a 2-D heatmap.

Examples:
    >>> from basesense.diagrams.scenarios.single_joint import PORT_UNITS, SingleJointOperatingPoint, SingleJointScenario
    >>> from basesense.diagrams.analysis.linearize import LinearizeSampled
    >>> from basesense.diagrams.analysis.plots import PlotEigenvalues
    >>> d, c = SingleJointOperatingPoint(SingleJointScenario())
    >>> PlotEigenvalues(LinearizeSampled(d, c, [], [], PORT_UNITS), "out/eig.png")  # doctest: +SKIP
"""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

STATUS_COLORS = {"ok": "tab:green", "unstable": "tab:red", "failed": "tab:gray"}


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
        ax.plot(np.cos(t), np.sin(t), "k-", lw=0.8, label="|z| = 1")
        ax.set_xlabel("Re z")
        ax.set_ylabel("Im z")
        ax.set_aspect("equal")
        title = f"discrete eigenvalues (h = {lin.time_step:g} s)"
    else:
        ax.axvline(0, color="k", lw=0.8)
        ax.set_xlabel("Re s [1/s]")
        ax.set_ylabel("Im s [rad/s]")
        title = "continuous eigenvalues"
    ax.plot(lam.real, lam.imag, "x", color="tab:blue")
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


def PlotSweep1D(result, key: str, metric: str, path=None) -> Figure:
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
        ax.plot(x[ok], y[ok], "-", color="tab:blue", lw=0.8, alpha=0.6)
    if rows and "lin_spectral_radius" in rows[0]:
        radius = np.array([r["lin_spectral_radius"] for r in rows], float)
        for b in StabilityBoundary1D(x, radius):
            ax.axvline(b, color="k", ls="--", label=f"linearized limit {b:.4g}")
        ax2 = ax.twinx()
        ax2.plot(x, radius, "k:", lw=1)
        ax2.axhline(1.0, color="k", lw=0.5)
        ax2.set_ylabel("linearized spectral radius")
    ax.set_xlabel(key)
    ax.set_ylabel(metric)
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    return SaveFigure(fig, path)


def PlotSweep2D(result, key_x: str, key_y: str, metric: str, path=None) -> Figure:
    """Heatmap of a metric over two swept fields, unstable/failed points marked, boundary contour; PNG."""
    rows = result.rows
    xs = sorted({r[key_x] for r in rows})
    ys = sorted({r[key_y] for r in rows})
    Z = np.full((len(ys), len(xs)), np.nan)
    R = np.full((len(ys), len(xs)), np.nan)
    fig, ax = plt.subplots(figsize=(7, 5))
    for r in rows:
        i, j = ys.index(r[key_y]), xs.index(r[key_x])
        Z[i, j] = r.get(metric, np.nan) if r["status"] == "ok" else np.nan
        R[i, j] = r.get("lin_spectral_radius", np.nan)
        if r["status"] != "ok":
            ax.plot(r[key_x], r[key_y], "x", color=STATUS_COLORS[r["status"]], ms=8)
    mesh = ax.pcolormesh(xs, ys, Z, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=metric)
    if np.isfinite(R).sum() >= 4 and np.nanmin(R) < 1 < np.nanmax(R):
        ax.contour(xs, ys, R, levels=[1.0], colors="w", linestyles="--")
    ax.set_xlabel(key_x)
    ax.set_ylabel(key_y)
    ax.set_title("x: unstable (red) / failed (grey); dashed: linearized boundary", fontsize=9)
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
    ax.set_ylabel("singular value (N·m and N per unit EE wrench)")
    ax.set_title(title or "what each sensor layout sees of the EE wrench", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    return SaveFigure(fig, path)
