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

Example:
    >>> from basesense.diagrams.scenarios.stiff_contact import StiffContactScenario
    >>> from basesense.diagrams.studies.stiff_contact_stability import PressingStabilityLimit
    >>> limit = PressingStabilityLimit(StiffContactScenario(), 5.0, 40.0)  # doctest: +SKIP
"""

import copy

import numpy as np
from pydrake.systems.analysis import Simulator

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
    # The stuck joints' friction actuators (kd ~ 1e3 N·m·s/rad) would saturate under the default
    # 1e-3 rad/s velocity offset of the central differences (slipping, their damping gone).
    lin = LinearizeSampled(diagram, ctx, [], [], jacobian="central_difference",
                           sap_velocity_offset=SAP_VELOCITY_OFFSET)  # fmt: skip
    return PolesWithoutHeldStates(lin.A)


def PressingStabilityLimit(s: StiffContactScenario, stable_ratio: float, unstable_ratio: float,
                           rel_tol: float = 1e-3, op: dict | None = None) -> StabilityLimitResult:  # fmt: skip
    """The Ĉ/C at which the arm's pressing loop's spectral radius reaches 1, by bisection."""
    op = op or PressingOperatingPoint(s)
    return BisectStabilityLimit(lambda r: float(np.max(np.abs(PressingPoles(s, r, op)))), stable_ratio,
                                unstable_ratio, rel_tol, name="ratio")  # fmt: skip


def SimulateFromOperatingPoint(s: StiffContactScenario, ratio: float, op: dict, duration: float = 1.0,
                               step: float = 0.02) -> dict:  # fmt: skip
    """Simulates the pressing at Ĉ/C = ``ratio`` from the equilibrium ``op`` after a small step of f_d
    (``step``·f_d): the linear question, free of the approach's impact. Returns {"growth": max|f − f_d|
    over the last 0.2 s over that of the first 0.2 s, "verdict": "converging" (growth < 1, contact kept)
    or "diverging", "lost_contact", "diverged"} [N, s]."""
    t = copy.deepcopy(s)
    t.ratio = float(ratio)
    diagram, hd = MakeStiffContactDiagram(t)
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    ctx.SetTime(op["time"])
    _set_discrete_vector(ctx, op["state"])
    f_d = s.force_desired * (1 + step)
    src = diagram.GetSubsystemByName("force_desired")
    src.get_mutable_source_value(src.GetMyMutableContextFromRoot(ctx)).set_value([0.0, 0.0, f_d])
    sim.Initialize()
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
    return {"ratio": float(ratio), "growth": growth, "lost_contact": lost, "diverged": diverged,
            "verdict": "converging" if growth < 1 and not lost else "diverging"}  # fmt: skip


def CompareWithSimulation(s: StiffContactScenario, limit: float, op: dict, margin: float = 0.05,
                          duration: float = 1.0) -> ConfirmedLimit:  # fmt: skip
    """The linear verdict against simulation from the equilibrium at (1 ∓ margin)·limit: a ``ConfirmedLimit``
    whose checks' details are ``SimulateFromOperatingPoint``'s results (agree: converging inside, diverging
    outside)."""

    def simulate(ratios):
        out = []
        for r in ratios:
            v = SimulateFromOperatingPoint(s, r, op, duration)
            out.append({**v, "converged": v["verdict"] == "converging", "diverged": v["verdict"] == "diverging"})
        return out

    return ConfirmLimit(limit, simulate, (1 - margin, 1 + margin), parameter="Ĉ/C",
                        loop="Lange, the arm pressing on the table, from its equilibrium")
