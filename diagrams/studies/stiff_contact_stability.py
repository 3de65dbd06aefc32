"""The arm's pressing loop linearized: Ĉ/C's stability limit with the real position loop (Lange et al. §III-B).

The paper's limits (2C, 10C, C) assume a position loop G(z) in closed form. For the arm of
``diagrams/scenarios/stiff_contact.py`` (DLS IK, the joint PI loop, the drives, the base and optionally
elastic joints) there is none, so the analysis engine gives it: the whole diagram's sampled
linearization (``LinearizeSampled``, one 4 ms force period of 10 plant steps, central differences
through the SAP plant) about the pressing equilibrium. The equilibrium does not depend on Ĉ (the
force is f_d and x_d = x there), so one settled run at a stable ratio gives the operating point for
every ratio, and the limit is where the spectral radius crosses 1. ``CompareWithSimulation``
checks the verdict against simulation 5 % either side, started at the equilibrium with a 2 % step of
f_d (the linear question). That limit is about the equilibrium; the approach at 20 mm/s adds an
impact that can bounce the TCP off the unilateral table below it (``StableRatioRange`` in
``diagrams/scenarios/stiff_contact.py`` finds that, the practical range, by simulating the approach).

Examples:
    >>> from basesense.diagrams.scenarios.stiff_contact import StiffContactScenario
    >>> from basesense.diagrams.studies.stiff_contact_stability import PressingStabilityLimit
    >>> limit = PressingStabilityLimit(StiffContactScenario(), 5.0, 40.0)  # doctest: +SKIP
"""

import copy
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import InitializeParams, Simulator

from basesense.diagrams.analysis.divergence import AdvanceChecked, DivergenceError, MonitorDivergence
from basesense.diagrams.analysis.json_output import StrictJson
from basesense.diagrams.analysis.linearize import LinearizeSampled, _set_discrete_vector
from basesense.diagrams.analysis.registry import ScenarioSpec
from basesense.diagrams.analysis.stability import (
    BisectStabilityLimit,
    ConfirmedLimit,
    ConfirmLimit,
    PolesWithoutHeldStates,
    StabilityLimitResult,
)
from basesense.diagrams.scenarios.stiff_contact import (
    ELASTIC_JOINT_PRESS_DURATION,
    MakeStiffContactDiagram,
    PlotStiffContact,
    PressingContext,
    PressingOperatingPoint,
    RunStiffContact,
    StiffContactScenario,
    WithElasticJoints,
)
from basesense.plants.validation import ConfigError, check_scalar, check_vector

#: Plant velocity offset of the central differences [rad/s, m/s]: below the friction actuators' saturation
#: (breakaway / kd = 5e-3 rad/s for the TX90L), above SAP's convergence tolerance (1e-4 and 1e-5 agree).
SAP_VELOCITY_OFFSET = 1e-5


def PressingPoles(s: StiffContactScenario, ratio: float, op: dict) -> np.ndarray:
    """Poles (z) of the pressing loop at Ĉ/C = ``ratio`` about ``op`` (``PressingOperatingPoint``), without
    held states (the table's touch-down anchor, the force law's bookkeeping)."""
    t = copy.deepcopy(s)
    t.ratio = float(ratio)
    diagram, ctx = PressingContext(t, op)
    # One 4 ms law cycle of ten plant ticks (the law's TicksPerCycle). The stuck joints' friction actuators
    # (kd ~ 1e3 N·m·s/rad) would saturate under the default
    # 1e-3 rad/s velocity offset of the central differences (slipping, their damping gone).
    lin = LinearizeSampled(diagram, ctx, [], [], jacobian="central_difference", sap_velocity_offset=SAP_VELOCITY_OFFSET)
    return PolesWithoutHeldStates(lin.A)


def PressingStabilityLimit(
    s: StiffContactScenario,
    stable_ratio: float,
    unstable_ratio: float,
    *,
    rel_tol: float = 1e-3,
    op: dict | None = None,
) -> StabilityLimitResult:
    """The Ĉ/C at which the arm's pressing loop's spectral radius reaches 1, by bisection."""
    op = op or PressingOperatingPoint(s)
    return BisectStabilityLimit(
        lambda r: float(np.max(np.abs(PressingPoles(s, r, op)))),
        stable_ratio,
        unstable_ratio,
        rel_tol=rel_tol,
        name="ratio",
    )


def SimulatorAtOperatingPoint(s: StiffContactScenario, ratio: float, op: dict, *, force_desired: float | None = None):
    """(simulator, diagram, handles) of the pressing at Ĉ/C = ``ratio``, initialized at the equilibrium ``op``
    exactly as the linearization sees it; ``force_desired`` [N] replaces f_d from then on.

    Initialization events are suppressed: the friction anchors' would re-zero the stuck joints' presliding
    springs there (on the commit before 2026-12-17 they did: a jolt of the friction torque they held, larger
    than the 2 % step, which let joints slide in the simulation but not in the linearization)."""
    t = copy.deepcopy(s)
    t.ratio = float(ratio)
    diagram, hd = MakeStiffContactDiagram(t)
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    ctx.SetTime(op["time"])
    _set_discrete_vector(ctx, op["state"])
    if force_desired is not None:
        src = diagram.GetSubsystemByName("force_desired")
        src.get_mutable_source_value(src.GetMyMutableContextFromRoot(ctx)).set_value([0.0, 0.0, force_desired])
    sim.Initialize(InitializeParams(suppress_initialization_events=True))
    return sim, diagram, hd


def SimulateFromOperatingPoint(
    s: StiffContactScenario, ratio: float, op: dict, *, duration: float = 1.0, step: float = 0.02
) -> dict:
    """Simulates the pressing at Ĉ/C = ``ratio`` from the equilibrium ``op`` after a small step of f_d
    (``step``·f_d): the linear question, free of the approach's impact, as long as the step keeps the stuck
    joints inside presliding (~1-5 N here: beyond it they slide and the friction-free limit applies).
    Returns {"growth": max|f − f_d| over the last 0.2 s over that of the first 0.2 s, "verdict": "converging"
    (growth < 1, contact kept) or "diverging", "lost_contact", "diverged"} [N, s]."""
    sim, diagram, hd = SimulatorAtOperatingPoint(s, ratio, op, force_desired=s.force_desired * (1 + step))
    ctx, f_d = sim.get_mutable_context(), s.force_desired * (1 + step)
    monitor = MonitorDivergence(sim, diagram, 1e6, check_every=25)
    diverged = False
    try:
        AdvanceChecked(sim, monitor, op["time"] + duration)
    except DivergenceError:
        diverged = True
    lg = hd["log"].FindLog(ctx)
    time, f = lg.sample_times(), lg.data()[2]
    after = time > op["time"]
    time, e = time[after], f[after] - f_d
    first = np.abs(e[time < time[0] + 0.2]).max()
    last = np.abs(e[time > time[-1] - 0.2]).max()
    growth = float(last / first) if not diverged else float("inf")
    lost = bool(np.any(f[after] <= 0.0))  # a growing oscillation meets the unilateral table
    return {
        "ratio": float(ratio),
        "growth": growth,
        "lost_contact": lost,
        "diverged": diverged,
        "verdict": "converging" if growth < 1 and not lost else "diverging",
    }


def SimulationLength(
    s: StiffContactScenario,
    ratio: float,
    op: dict,
    *,
    growth: float = 10.0,
    shortest: float = 1.0,
    longest: float = 8.0,
) -> float:
    """How long [s] a run from ``op`` at Ĉ/C = ``ratio`` must be for the linearization's least stable mode to
    change by ``growth`` (x10 up, or down, after 0.5 s of the step's transient), within [shortest, longest].
    Near a limit the mode is barely unstable: 1.05x the elastic arm's held limit has |z| = 1.0026 per 4 ms,
    which takes 3.6 s to grow tenfold, while a fixed 1 s run showed it "converging"."""
    rho = float(np.max(np.abs(PressingPoles(s, ratio, op))))
    if abs(np.log(rho)) < 1e-12:
        return longest
    return float(np.clip(0.5 + np.log(growth) / abs(np.log(rho)) * s.force_period, shortest, longest))


def CompareWithSimulation(
    s: StiffContactScenario, limit: float, op: dict, *, margin: float = 0.05, duration: float | None = None
) -> ConfirmedLimit:
    """The linear verdict against simulation from the equilibrium at (1 ∓ margin)·limit: a ``ConfirmedLimit``
    whose checks' details are ``SimulateFromOperatingPoint``'s results (agree: converging inside, diverging
    outside). ``duration`` [s]: None picks each run's length by ``SimulationLength``."""

    def simulate(ratios):
        out = []
        for r in ratios:
            length = duration if duration is not None else SimulationLength(s, r, op)
            v = SimulateFromOperatingPoint(s, r, op, duration=length)
            out.append(
                {
                    **v,
                    "duration_s": length,
                    "converged": v["verdict"] == "converging",
                    "diverged": v["verdict"] == "diverging",
                }
            )
        return out

    return ConfirmLimit(
        limit,
        simulate,
        (1 - margin, 1 + margin),
        parameter="Ĉ/C",
        loop="Lange, the arm pressing on the table, from its equilibrium",
    )


def PressingCompliance(s: StiffContactScenario, op: dict) -> dict:
    """The vertical compliance C the force law works against at the equilibrium ``op`` [m/N].

    Lange's C is the total one between the pose the law measures and the surface: the table's (``compliance``)
    plus what the encoders do not see, at the TCP for a point force: the mount's six springs and, with elastic
    joints, the gears' (J K⁻¹ Jᵀ, ``plants/servo.py``). Rigid joints under the integral loop add nothing (the
    loop holds their angles, which the encoders read). Returns {"table", "unseen", "total"} [m/N].
    """
    diagram, hd = MakeStiffContactDiagram(copy.deepcopy(s))
    ctx = diagram.CreateDefaultContext()
    ctx.SetTime(op["time"])
    _set_discrete_vector(ctx, op["state"])
    st = hd["station"]
    pc = st.plant.GetMyContextFromRoot(ctx)
    J = st.plant.CalcJacobianTranslationalVelocity(
        pc, JacobianWrtVariable.kV, st.tcp_frame, [0, 0, 0], st.plant.world_frame(), st.plant.world_frame()
    )
    cfg = s.station
    joints = st.elastic_motors.stiffness() if st.elastic_motors is not None else np.full(6, np.inf)
    k = np.r_[cfg.mount_config().stiffness().diagonal(), joints] if cfg.mount.COMPLIANT else joints
    unseen = float((J[2] / k) @ J[2])
    return {"table": s.compliance, "unseen": unseen, "total": s.compliance + unseen}


#: Fraction of its effort limit at which a friction actuator counts as at breakaway (``JointsAtBreakaway``).
AT_BREAKAWAY = 1 - 1e-3


def JointsAtBreakaway(s: StiffContactScenario, op: dict) -> list[int]:
    """The joints (1-based) whose friction holds its breakaway torque (within 0.1 %) at the equilibrium ``op``:
    they were sliding when the pressing settled, so a small load change one way slides them on and the other way
    sticks them. The friction-locked linearization (their presliding springs, both ways) describes neither, and
    its verdict need not hold for such a joint. [] with friction off.

    Examples:
        >>> from basesense.diagrams.studies.stiff_contact_stability import ArmLimitScenario, JointsAtBreakaway
        >>> from basesense.diagrams.scenarios.stiff_contact import PressingOperatingPoint
        >>> s = ArmLimitScenario("elastic", "held", "locked")
        >>> JointsAtBreakaway(s, PressingOperatingPoint(s))  # doctest: +SKIP
        [3]
    """
    diagram, ctx = PressingContext(s, op)
    station = diagram.GetSubsystemByName("station")
    if not station.HasSubsystemNamed("friction_effort"):
        return []
    effort = station.GetSubsystemByName("friction_effort")
    u = effort.get_output_port().Eval(effort.GetMyContextFromRoot(ctx))
    e = station.GetSubsystemByName("friction_anchor").effort_limit()
    return [j + 1 for j in range(6) if e[j] > 0 and abs(u[j]) >= AT_BREAKAWAY * e[j]]


#: The arm's pressing-limit variants: (joints, force law, friction) -> what is changed.
ARM_LIMIT_VARIANTS = tuple(
    (joints, law, friction)
    for joints in ("rigid", "elastic")
    for law in ("held", "feedthrough")
    for friction in ("locked", "off")
)


def ArmLimitScenario(joints: str, law: str, friction: str) -> StiffContactScenario:
    """The stiff-contact scenario of one variant of ``ARM_LIMIT_VARIANTS``: rigid or elastic joints, the force
    law held for its period or direct feedthrough (the loop as first built), joint friction on (stuck joints
    linearize friction-locked: their presliding springs, ~2e-5 rad) or off (free joints)."""
    s = StiffContactScenario(hold_force_law=law == "held")
    if joints == "elastic":
        s.duration = ELASTIC_JOINT_PRESS_DURATION
        s = WithElasticJoints(s)
    s.station.friction_enabled = friction == "locked"
    return s


def ArmLimits(
    variants=ARM_LIMIT_VARIANTS, bracket=(2.0, 200.0), rel_tol: float = 1e-3, *, margin: float = 0.05
) -> list[dict]:
    """Ĉ/C limits of the arm's pressing loop per variant, each against the table's and the total compliance and
    checked by simulation from the equilibrium (1 ∓ ``margin``)·limit. Rows: {"joints", "law", "friction",
    "at_breakaway" (``JointsAtBreakaway``), "limit_vs_table", "limit_vs_total", "compliance"
    (``PressingCompliance``), "agree", "inside", "outside"}."""
    rows = []
    for joints, law, friction in variants:
        s = ArmLimitScenario(joints, law, friction)
        op = PressingOperatingPoint(s)
        limit = PressingStabilityLimit(s, *bracket, rel_tol=rel_tol, op=op).value
        C = PressingCompliance(s, op)
        check = CompareWithSimulation(s, limit, op, margin=margin)
        rows.append(
            {
                "joints": joints,
                "law": law,
                "friction": friction,
                "at_breakaway": JointsAtBreakaway(s, op),
                "limit_vs_table": limit,
                "limit_vs_total": limit * C["table"] / C["total"],
                "compliance": C,
                "agree": check.agree,
                "inside": check.inside.detail,
                "outside": check.outside.detail,
            }
        )
    return rows


def ArmLimitsMarkdown(rows: list[dict]) -> list[str]:
    """``ArmLimits``' rows as a markdown table."""
    lines = [
        "| joints | force law | joint friction | Ĉ/C limit, C the table's | Ĉ/C limit, C total (unseen µm/N) "
        "| simulation 5 % inside / outside | joints at breakaway |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['joints']} | {r['law']} | {r['friction']} | {r['limit_vs_table']:.3f} | "
            f"{r['limit_vs_total']:.3f} ({r['compliance']['unseen'] * 1e6:.2f}) | "
            f"{r['inside']['verdict']} / {r['outside']['verdict']} | "
            f"{', '.join(str(j) for j in r['at_breakaway']) or '-'} |"
        )
    return lines


def _run(config: StiffContactScenario) -> dict:
    m = RunStiffContact(config).metrics
    if m["diverged"]:
        raise DivergenceError(
            f"simulation diverged: the pressing at Ĉ/C = {config.ratio:g} within {config.duration:g} s"
        )
    keys = ("impact_peak_N", "overshoot", "settling_time_s", "steady_state_error_N")
    return {
        "contact": float(m["contact"]),
        "settled": float(m.get("settled", False)),
        **{k: float(m.get(k, float("nan"))) for k in keys},
    }


def _operating_point(config: StiffContactScenario, continuous: bool):
    if continuous:
        raise ConfigError("stiff_contact: no continuous build (a SAP plant with stiction); use the sampled one")
    return PressingContext(config, PressingOperatingPoint(config))


def _report(config: StiffContactScenario, out) -> dict:
    run = RunStiffContact(config)
    m = run.metrics
    if config.limit is not None:  # the linearized limit about the equilibrium, checked by simulation
        op = PressingOperatingPoint(config)
        limit = PressingStabilityLimit(config, *config.limit, rel_tol=1e-3, op=op)
        m["linearized_limit_ratio"] = limit.value
        check = CompareWithSimulation(config, limit.value, op)
        nearest = {
            side: {"value": c.value, "detail": c.detail}
            for side, c in (("inside", check.inside), ("outside", check.outside))
        }
        m["limit_check"] = {**check.as_dict(), **nearest}
    if m.get("contact"):
        PlotStiffContact(run, Path(out) / "stiff_contact.png")
    return m


def _summary(config: StiffContactScenario, m: dict) -> str:
    lines = []
    if "limit_check" in m:
        check = m["limit_check"]
        inside, outside = check["inside"], check["outside"]
        lines.append(
            f"press: linearized Ĉ/C limit {m['linearized_limit_ratio']:.3f}; from the equilibrium, simulation at "
            f"{inside['value']:.3f} {inside['detail']['verdict']}, at {outside['value']:.3f} "
            f"{outside['detail']['verdict']} ({'agrees' if check['agree'] else 'DISAGREES'})"
        )
    if not m.get("contact"):
        return "\n".join([*lines, f"press (arm, Ĉ/C {config.ratio:g}): the TCP never touched the table"])
    verdict = "diverged" if m["diverged"] else "settled" if m["settled"] else "not settled"
    lines.append(
        f"press ({config.station.arm} on the table, Ĉ/C {config.ratio:g}, lag {config.lag}): {verdict}; overshoot "
        f"{100 * m['overshoot']:.0f} %, settling {m['settling_time_s']:.3f} s, steady-state error "
        f"{m['steady_state_error_N']:.3f} N, impact peak {m['impact_peak_N']:.1f} N"
    )
    return "\n".join(lines)


def _failure(config: StiffContactScenario, m: dict) -> str | None:
    return f"simulation diverged (press, the arm at Ĉ/C {config.ratio:g})" if m.get("diverged") else None


#: The pressing scenario for the engine (``basesense press``, ``run``, ``sweep``, ``linearize stiff_contact``).
SPEC = ScenarioSpec(
    name="stiff_contact",
    description="the TX90L pressing on a stiff table under position-based force control (DLS IK, joint PI loop); "
    "limit=[STABLE, UNSTABLE]: its linearized Ĉ/C limit too",
    config_type=StiffContactScenario,
    run=_run,
    operating_point=_operating_point,
    units={},
    metrics=("contact", "settled", "impact_peak_N", "overshoot", "settling_time_s", "steady_state_error_N"),
    report=_report,
    summary=_summary,
    failure=_failure,
)


@dataclass
class ArmLimitsConfig:
    """The arm's pressing limits over ``ARM_LIMIT_VARIANTS`` (``ArmLimits``).

    Attributes:
        bracket: [stable, unstable] Ĉ/C between which each variant's limit is bisected [-].
        rel_tol: The bisection stops at this bracket width over its outer end [-].
        margin: The simulation checks at (1 ∓ margin)·limit [-].
    """

    bracket: list[float] = field(default_factory=lambda: [2.0, 200.0])
    rel_tol: float = 1e-3
    margin: float = 0.05

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        check_vector("bracket", self.bracket, size=2, positive=True)
        if not self.bracket[0] < self.bracket[1]:
            raise ConfigError("bracket: needs STABLE < UNSTABLE")
        check_scalar("rel_tol", self.rel_tol, positive=True)
        check_scalar("margin", self.margin, positive=True)
        if self.margin >= 1:
            raise ConfigError("margin: must be below 1 (a fraction of the limit)")


def _arm_limits_rows(config: ArmLimitsConfig) -> list[dict]:
    config.validate()
    return ArmLimits(bracket=tuple(config.bracket), rel_tol=config.rel_tol, margin=config.margin)


def _arm_limits_scalars(rows: list[dict]) -> dict:
    return {f"limit_{r['joints']}_{r['law']}_{r['friction']}": float(r["limit_vs_table"]) for r in rows}


def _arm_limits_report(config: ArmLimitsConfig, out, *, progress: bool = True, resume: bool = False) -> dict:
    rows = _arm_limits_rows(config)
    out = Path(out)
    (out / "arm_limits.json").write_text(StrictJson(rows, indent=2))
    (out / "arm_limits.md").write_text("\n".join(ArmLimitsMarkdown(rows)) + "\n")
    return {**_arm_limits_scalars(rows), "rows": rows}


#: Every variant's pressing limit (``basesense press --arm-limits``, ``basesense run arm_limits``; ~8 min).
ARM_LIMITS_SPEC = ScenarioSpec(
    name="arm_limits",
    description="the pressing loop's Ĉ/C limit of every variant of the arm (rigid/elastic joints, law held/fed "
    "through, friction locked/off), against the table's and the total compliance",
    config_type=ArmLimitsConfig,
    run=lambda config: _arm_limits_scalars(_arm_limits_rows(config)),
    operating_point=None,
    units={},
    metrics=tuple(f"limit_{j}_{law}_{f}" for j, law, f in ARM_LIMIT_VARIANTS),
    seed_fields=(),
    report=_arm_limits_report,
    study=True,
    summary=lambda config, metrics: "\n".join(ArmLimitsMarkdown(metrics["rows"])),
    viewable=False,
)
