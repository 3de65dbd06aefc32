"""Lange et al.'s stability analysis of position-based force control (§III-B), as a diagram.

The TCP presses on a compliant contact: f = C⁻¹ (x_e − x), the environment's wrench on the TCP
(what the sensor reads; pressing down into a table at x_e gives x < x_e and f > 0 upward),
C [m/N] the total compliance of
robot, sensor and environment (eq. 17; the KR16's 0.003 mm/N vertical, 0.030 mm/N lateral by
default). ``PositionBasedForceControl`` computes x_d = x + Ĉ (f − f_d) every ``period``; the
position loop G(z) moves x towards x_d:

- ``delay``: G(z) = z⁻¹ (x follows x_d one tick later, the ideal position loop);
- ``first_order``: G(z) = (1 − a) z⁻¹ / (1 − a z⁻¹) per axis (the paper's footnote 6: a = 0.8);
- ``static_gain`` scales G so that G(1) = ``static_gain`` (not 1: the bias of eq. 27).

Closed forms (G(z) = z⁻¹ unless stated; r = Ĉ/C on one axis):
    pole z = 1 − r                   -> stable for 0 < r < 2;
    first order: z = a + (1 − a)(1 − r) -> stable for 0 < r < 2/(1 − a) (= 10 at a = 0.8);
    force one tick late: z² − z + r = 0 -> |z|² = r: stable for r < 1;
    several axes: the eigenvalues of I − Ĉ C⁻¹ (spectral radius < 1);
    final value x_∞ = x_e − C f_d (eq. 27) when G(1) = I; else
    x_∞ = (I − G(1) C̃)⁻¹ G(1) (Ĉ C⁻¹ x_e − Ĉ f_d), C̃ = I − Ĉ C⁻¹.

``PressLoopPoles`` gets the poles from the analysis engine (``LinearizeSampled`` of the
diagram, bookkeeping states of the controller dropped), ``SimulatePressLoop`` runs it and says
whether it converged or diverged.

Examples:
    >>> from basesense.diagrams.scenarios.press_loop import PressLoopScenario, PressLoopPoles
    >>> poles = PressLoopPoles(PressLoopScenario(ratio=[1.5]))
    >>> round(float(max(abs(poles))), 6)
    0.5
"""

from dataclasses import dataclass, field
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import AffineSystem, ConstantVectorSource, LinearSystem, LogVectorOutput

from basesense.diagrams.analysis.divergence import DivergenceError
from basesense.diagrams.analysis.linearize import LinearizeSampled
from basesense.diagrams.analysis.plots import SaveFigure
from basesense.diagrams.analysis.registry import ScenarioSpec
from basesense.diagrams.analysis.run_result import RunResult
from basesense.diagrams.analysis.stability import PolesWithoutHeldStates
from basesense.plants.validation import ConfigError, check_choice, check_duration, check_scalar, check_vector
from basesense.systems.position_based_force_control import PositionBasedForceControl

POSITION_LOOPS = ("delay", "first_order")


@dataclass
class PressLoopScenario:
    """The pressing loop of §III-B.

    Attributes:
        compliance: C per axis [m/N] (diagonal), or ``compliance_matrix`` for a full one.
        compliance_matrix: Full C (n x n) [m/N], rows; empty: diag(compliance).
        ratio: Ĉ = diag(ratio) C (per axis) [-]; or ``C_hat_matrix``.
        C_hat_matrix: Full Ĉ (n x n) [m/N], rows; empty: from ``ratio``.
        position_loop: ``delay`` or ``first_order``.
        pole: a of the first-order loop [-] (0 <= a < 1).
        static_gain: G(1) [-] (1: an industrial loop reaches its command).
        lag: 1 to use the wrench of the previous tick (condition 2 violated).
        period: Control period [s] (the KR C4's 4 ms).
        contact_pose: x_e [m] per axis.
        force_desired: f_d [N] per axis.
        start_force: The force at the start, in contact [N] per axis (a step of f_d − this).
        duration: Simulated time [s] (at most ``MAX_SIMULATED_TIME``, 3600 s).
        divergence_limit: |f| beyond this [N] means diverged.
    """

    compliance: list[float] = field(default_factory=lambda: [3e-6])
    compliance_matrix: list[list[float]] = field(default_factory=list)
    ratio: list[float] = field(default_factory=lambda: [1.0])
    C_hat_matrix: list[list[float]] = field(default_factory=list)
    position_loop: str = "delay"
    pole: float = 0.8
    static_gain: float = 1.0
    lag: int = 0
    period: float = 4e-3
    contact_pose: list[float] = field(default_factory=lambda: [0.0])
    force_desired: list[float] = field(default_factory=lambda: [50.0])
    start_force: list[float] = field(default_factory=lambda: [10.0])
    duration: float = 2.0
    divergence_limit: float = 1e5

    def C(self) -> np.ndarray:
        """The true compliance [m/N] (n x n)."""
        return np.array(self.compliance_matrix, float) if self.compliance_matrix else np.diag(self.compliance)

    def C_hat(self) -> np.ndarray:
        """The assumed compliance [m/N] (n x n)."""
        return np.array(self.C_hat_matrix, float) if self.C_hat_matrix else np.diag(self.ratio) @ self.C()

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        check_choice("position_loop", self.position_loop, POSITION_LOOPS)
        name = "compliance_matrix" if self.compliance_matrix else "compliance"
        try:
            C = self.C()
        except (TypeError, ValueError):
            raise ConfigError(f"{name}: expected numbers (compliance_matrix: n rows of n) [m/N]") from None
        n = C.shape[0] if C.ndim else 0
        if n == 0 or C.shape != (n, n):
            raise ConfigError(f"{name}: C must be square (n x n) with n >= 1, got shape {list(C.shape)}")
        if np.any(~np.isfinite(C)) or np.any(np.linalg.eigvals(C + C.T).real <= 0):
            raise ConfigError(f"{name}: C must be finite and positive definite")
        per_axis = ("contact_pose", "force_desired", "start_force") + (() if self.C_hat_matrix else ("ratio",))
        for field_name in per_axis:
            given = getattr(self, field_name)
            if isinstance(given, list) and len(given) != n:  # the axes are C's: say so
                raise ConfigError(f"{field_name}: {len(given)} values for the {n} axes of {name}")
            check_vector(field_name, given, size=n, positive=field_name == "ratio")  # an assumed compliance is > 0
        if self.C_hat_matrix:
            try:
                C_hat = np.array(self.C_hat_matrix, float)
            except (TypeError, ValueError):
                raise ConfigError("C_hat_matrix: expected n rows of n numbers [m/N]") from None
            if C_hat.shape != (n, n):
                raise ConfigError(f"C_hat_matrix: must be {n} x {n} as C is, got shape {list(C_hat.shape)}")
            if np.any(~np.isfinite(C_hat)) or abs(np.linalg.det(C_hat)) < 1e-300:
                raise ConfigError("C_hat_matrix: Ĉ must be finite and invertible")
        check_scalar("pole", self.pole, nonnegative=True)
        if self.pole >= 1:
            raise ConfigError("pole: a must be < 1 (a stable position loop)")
        for name in ("static_gain", "period", "duration", "divergence_limit"):
            check_scalar(name, getattr(self, name), positive=True)
        check_duration("duration", self.duration)
        if self.lag not in (0, 1):
            raise ConfigError(f"lag: {self.lag!r} is not 0 or 1")


def MakePressLoop(s: PressLoopScenario):
    """(diagram, handles): controller -> position loop -> contact -> controller; exported input
    ``force_desired``, outputs ``pose`` and ``force``."""
    s.validate()
    C, C_hat = s.C(), s.C_hat()
    n = C.shape[0]
    K = np.linalg.inv(C)
    x_e = np.asarray(s.contact_pose, float)
    x0 = x_e - C @ np.asarray(s.start_force, float)
    a = s.pole if s.position_loop == "first_order" else 0.0
    b = DiagramBuilder()
    ctrl = b.AddNamedSystem(
        "force_control", PositionBasedForceControl(C_hat, s.period, x0, lag=s.lag, impact_handling=False)
    )
    eye = np.eye(n)
    loop = b.AddNamedSystem(
        "position_loop", LinearSystem(a * eye, (1 - a) * s.static_gain * eye, eye, 0 * eye, s.period)
    )
    contact = b.AddNamedSystem("contact", AffineSystem(D=-K, y0=K @ x_e))  # f = C⁻¹ (x_e − x)
    b.Connect(ctrl.GetOutputPort("pose_desired"), loop.get_input_port())
    b.Connect(loop.get_output_port(), contact.get_input_port())
    b.Connect(loop.get_output_port(), ctrl.GetInputPort("pose"))
    b.Connect(contact.get_output_port(), ctrl.GetInputPort("wrench"))
    ref = b.AddNamedSystem("reference", ConstantVectorSource(x0))
    b.Connect(ref.get_output_port(), ctrl.GetInputPort("reference"))
    b.ExportInput(ctrl.GetInputPort("wrench_desired"), "force_desired")
    b.ExportOutput(loop.get_output_port(), "pose")
    b.ExportOutput(contact.get_output_port(), "force")
    logs = {"pose": LogVectorOutput(loop.get_output_port(), b), "force": LogVectorOutput(contact.get_output_port(), b)}
    diagram = b.Build()
    return diagram, {"controller": ctrl, "loop": loop, "x0": x0, "logs": logs}


def _initial_context(s: PressLoopScenario, diagram, hd):
    ctx = diagram.CreateDefaultContext()
    diagram.GetInputPort("force_desired").FixValue(ctx, np.asarray(s.force_desired, float))
    # At rest at x0 in contact with the start force: the loop's state is its output x0, and the controller's
    # previous wrench is that force (the lagged law's operating point).
    hd["loop"].GetMyMutableContextFromRoot(ctx).SetDiscreteState(hd["x0"])
    hd["controller"].SetState(
        hd["controller"].GetMyMutableContextFromRoot(ctx), hd["x0"], hd["x0"], np.asarray(s.start_force, float)
    )
    return ctx


def PressLoopPoles(s: PressLoopScenario) -> np.ndarray:
    """The closed loop's poles (z) from ``LinearizeSampled``, without the controller's bookkeeping states
    (flags and counters that neither act on nor follow the loop: an exact unit row and column of A)."""

    diagram, hd = MakePressLoop(s)
    ctx = _initial_context(s, diagram, hd)
    lin = LinearizeSampled(diagram, ctx, ["force_desired"], ["force"], jacobian="central_difference")
    return PolesWithoutHeldStates(lin.A)


def SimulatePressLoop(s: PressLoopScenario) -> RunResult:
    """Runs the loop: JSON-ready metrics (converged/diverged, final force [N] and pose [m], their predictions) and
    the logs ``t`` [s] (k) and ``force`` (n x k, the contact force [N])."""
    diagram, hd = MakePressLoop(s)
    sim = Simulator(diagram, _initial_context(s, diagram, hd))
    ctx = sim.get_mutable_context()
    diverged, t = False, 0.0
    while t < s.duration - 1e-12:
        t = min(s.duration, t + 50 * s.period)
        sim.AdvanceTo(t)
        f = diagram.GetOutputPort("force").Eval(ctx)
        if not np.all(np.isfinite(f)) or np.max(np.abs(f)) > s.divergence_limit:
            diverged = True
            break
    F = hd["logs"]["force"].FindLog(ctx).data()
    f_d = np.asarray(s.force_desired, float)
    x_inf = PredictedFinalPose(s)
    f_inf = np.linalg.inv(s.C()) @ (np.asarray(s.contact_pose) - x_inf)
    err = np.max(np.abs(F - f_inf[:, None]), axis=0)
    k = max(3, F.shape[1] // 10)
    converged = bool(not diverged and err[-k:].max() < 1e-2 * err[:k].max())  # the error has decayed 100-fold
    out = {
        "diverged": diverged,
        "converged": converged,
        "time_s": float(t),
        "final_force_N": F[:, -1].tolist(),
        "force_desired_N": f_d.tolist(),
        "final_pose_m": hd["logs"]["pose"].FindLog(ctx).data()[:, -1].tolist(),
        "predicted_final_force_N": f_inf.tolist(),
        "max_abs_force_N": float(np.max(np.abs(F))),
    }
    return RunResult(out, {"t": np.array(hd["logs"]["force"].FindLog(ctx).sample_times()), "force": np.array(F)})


def PredictedFinalPose(s: PressLoopScenario) -> np.ndarray:
    """Eq. (27) generalized to G(1) = g I: x_∞ = (I − g C̃)⁻¹ g (Ĉ C⁻¹ x_e − Ĉ f_d) [m]."""
    C, C_hat = s.C(), s.C_hat()
    n = C.shape[0]
    Ct = np.eye(n) - C_hat @ np.linalg.inv(C)
    x_bar = C_hat @ np.linalg.inv(C) @ np.asarray(s.contact_pose, float) - C_hat @ np.asarray(s.force_desired, float)
    g = s.static_gain
    return np.linalg.solve(np.eye(n) - g * Ct, g * x_bar)


def AnalyticLimit(position_loop: str = "delay", pole: float = 0.8, lag: int = 0) -> float:
    """The largest stable Ĉ/C on one axis: 2 (delay), 2/(1 − a) (first order), 1 (delay, force a tick late)."""
    if lag:
        if position_loop != "delay":
            raise ConfigError("AnalyticLimit: the lagged case has a closed form for the delay loop only")
        return 1.0
    return 2.0 / (1.0 - (pole if position_loop == "first_order" else 0.0))


def PlotPressLoop(run: RunResult, scenario: PressLoopScenario, path=None) -> Figure:
    """The contact force vs time against f_d of a ``SimulatePressLoop`` run (its metrics with the loop's
    ``spectral_radius`` added, as the report and the command line do)."""

    metrics, t, F = run.metrics, np.asarray(run.logs["t"]), np.asarray(run.logs["force"])
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for i in range(F.shape[0]):
        ax.step(t, F[i], where="post", lw=0.9, label=f"f[{i}]")
        ax.axhline(metrics["force_desired_N"][i], color=f"C{i}", ls="--", lw=0.7, label=f"f_d[{i}]")
    verdict = "diverged" if metrics["diverged"] else ("converged" if metrics["converged"] else "not settled")
    ratio = np.diag(scenario.C_hat() @ np.linalg.inv(scenario.C()))
    ax.set_title(
        f"x_d = x + Ĉ(f − f_d), Ĉ/C = {np.round(ratio, 3).tolist()}, {scenario.position_loop} loop, "
        f"lag {scenario.lag}: {verdict} (max|z| = {metrics['spectral_radius']:.4f})",
        fontsize=9,
    )
    ax.set_xlabel("t [s]")
    ax.set_ylabel("contact force [N]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return SaveFigure(fig, path)


def _run(config: PressLoopScenario) -> dict:
    m = SimulatePressLoop(config).metrics
    if m["diverged"]:
        raise DivergenceError(
            f"simulation diverged: the contact force left ±{config.divergence_limit:g} N within {config.duration:g} s"
        )
    return {
        "spectral_radius": float(np.max(np.abs(PressLoopPoles(config)))),
        "converged": float(m["converged"]),
        "final_force_error_N": float(np.max(np.abs(np.subtract(m["final_force_N"], config.force_desired)))),
    }


def _operating_point(config: PressLoopScenario, continuous: bool):
    if continuous:
        raise ConfigError("press_loop: the loop is sampled (the controller's 4 ms period); no continuous build")
    diagram, hd = MakePressLoop(config)
    return diagram, _initial_context(config, diagram, hd)


def _report(config: PressLoopScenario, out) -> dict:
    run = SimulatePressLoop(config)
    poles = PressLoopPoles(config)
    m = run.metrics
    m["spectral_radius"] = float(np.max(np.abs(poles)))
    m["poles"] = [[float(p.real), float(p.imag)] for p in poles]
    try:
        m["analytic_limit_ratio"] = AnalyticLimit(config.position_loop, config.pole, config.lag)
    except ConfigError:  # a loop without a closed-form limit
        m["analytic_limit_ratio"] = None
    PlotPressLoop(run, config, Path(out) / "press_force.png")
    return m


def _summary(config: PressLoopScenario, m: dict) -> str:
    verdict = "diverged" if m["diverged"] else ("converged" if m["converged"] else "not settled")
    ratios = ", ".join(f"{r:g}" for r in config.ratio)
    return (
        f"press (Ĉ/C {ratios}, {config.position_loop} loop, lag {config.lag}): max|z| {m['spectral_radius']:.6f}, "
        f"{verdict}; final force {np.round(m['final_force_N'], 3).tolist()} N (f_d {m['force_desired_N']})"
    )


def _failure(config: PressLoopScenario, m: dict) -> str | None:
    if not m.get("diverged"):
        return None
    return f"simulation diverged (press, Ĉ/C {', '.join(f'{r:g}' for r in config.ratio)})"


SPEC = ScenarioSpec(
    name="press_loop",
    description="Lange's position-based force control through G(z) on a compliant contact",
    config_type=PressLoopScenario,
    run=_run,
    operating_point=_operating_point,
    units={"force_desired": ["N"] * 3, "pose": ["m"] * 3, "force": ["N"] * 3},
    metrics=("spectral_radius", "converged", "final_force_error_N"),
    default_inputs=("force_desired",),
    default_outputs=("force",),
    report=_report,
    summary=_summary,
    failure=_failure,
    viewable=False,  # the analytic loop draws no arm
)
