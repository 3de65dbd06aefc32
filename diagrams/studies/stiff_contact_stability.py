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

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import InitializeParams, Simulator

from basesense.diagrams.analysis.divergence import AdvanceChecked, DivergenceError, MonitorDivergence
from basesense.diagrams.analysis.linearize import LinearizeSampled, _set_discrete_vector
from basesense.diagrams.analysis.stability import (
    BisectStabilityLimit,
    ConfirmedLimit,
    ConfirmLimit,
    PolesWithoutHeldStates,
    StabilityLimitResult,
)
from basesense.diagrams.scenarios.stiff_contact import (
    MakeStiffContactDiagram,
    PressingContext,
    PressingOperatingPoint,
    StiffContactScenario,
    WithElasticJoints,
)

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
        s = WithElasticJoints(StiffContactScenario(hold_force_law=law == "held", duration=1.5))
    s.station.friction_enabled = friction == "locked"
    return s


def ArmLimits(
    variants=ARM_LIMIT_VARIANTS, bracket=(2.0, 200.0), rel_tol: float = 1e-3, *, margin: float = 0.05
) -> list[dict]:
    """Ĉ/C limits of the arm's pressing loop per variant, each against the table's and the total compliance and
    checked by simulation from the equilibrium (1 ∓ ``margin``)·limit. Rows: {"joints", "law", "friction",
    "limit_vs_table", "limit_vs_total", "compliance" (``PressingCompliance``), "agree", "inside", "outside"}."""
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
        "| simulation 5 % inside / outside |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['joints']} | {r['law']} | {r['friction']} | {r['limit_vs_table']:.3f} | "
            f"{r['limit_vs_total']:.3f} ({r['compliance']['unseen'] * 1e6:.2f}) | "
            f"{r['inside']['verdict']} / {r['outside']['verdict']} |"
        )
    return lines
