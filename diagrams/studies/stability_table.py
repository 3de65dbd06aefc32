"""Every loop's stability limit, from the analysis engine and checked by simulation on both sides.

For each loop the limit of its gain is bisected on the spectral radius of ``LinearizeSampled``
(``diagrams/analysis/stability.py``), then the loop is simulated at ``margin`` inside and outside
it (5 % by default): the row agrees when the inside run converges and
the outside run diverges. Loops:

- Lange's position-based force control (``diagrams/scenarios/press_loop.py``): Ĉ/C behind G(z) = z⁻¹
  (paper: 2), behind 0.2 z⁻¹/(1 − 0.8 z⁻¹) (paper: 10), with the force one tick late (paper: 1),
  and the scale of a diagonal Ĉ on a coupled three-axis C (ρ(I − k Ĉ C⁻¹) = 1);
- the admittance law in contact (``diagrams/scenarios/admittance_contact_loop.py``): the smallest desired
  inertia M at the insertion's damping against the robot's lateral stiffness;
- base sensor control (``diagrams/scenarios/tracking.py``, optional: a minute of simulation): the BSC
  integral gain on the PUMA's joint 1 (``diagrams/studies/limit_confirmation.py``);
- Lange's Ĉ/C on the TX90L pressing on the table (``diagrams/studies/stiff_contact_stability.py``, optional:
  half a minute per row), with rigid and with elastic joints and the force law's x_d held for its 4 ms
  period: the real position loop (DLS IK, joint PI, drives), which has no closed form; simulation starts at
  the pressing equilibrium with a 2 % step of f_d. The limit is given against the table's compliance and
  against the total C the law works against (``PressingCompliance``: table + what the encoders do not see).

Every row is a ``ConfirmedLimit`` (``diagrams/analysis/stability.py``).

Examples:
    >>> from basesense.diagrams.studies.stability_table import StabilityTable
    >>> rows = StabilityTable(include_bsc=False)  # doctest: +SKIP
    >>> all(r.agree for r in rows)  # doctest: +SKIP
    True
"""

import tempfile

import numpy as np

from basesense.diagrams.analysis.stability import BisectStabilityLimit, ConfirmedLimit, ConfirmLimit
from basesense.diagrams.scenarios.admittance_contact_loop import (
    AdmittanceContactPoles,
    AdmittanceContactScenario,
    SimulateAdmittanceContact,
)
from basesense.diagrams.scenarios.press_loop import AnalyticLimit, PressLoopPoles, PressLoopScenario, SimulatePressLoop
from basesense.diagrams.scenarios.tracking import ElectricTracking
from basesense.diagrams.studies.limit_confirmation import ConfirmIntegralGainLimit
from basesense.diagrams.studies.stiff_contact_stability import (
    ArmLimitScenario,
    JointsAtBreakaway,
    PressingCompliance,
    PressingOperatingPoint,
    PressingPoles,
    SimulateFromOperatingPoint,
    SimulationLength,
)

#: The coupled three-axis compliance of the multi-axis row [m/N] (KR16-like: 0.030 mm/N lateral, 0.003
#: vertical, a lateral-vertical coupling) and the diagonal Ĉ identified for it.
C3 = np.array([[3.0e-5, 0.0, 4.0e-6], [0.0, 3.0e-5, 0.0], [4.0e-6, 0.0, 3.0e-6]])
C3_HAT = np.diag([2.5e-5, 2.5e-5, 2.0e-6])


def _row(loop, parameter, radius, make, simulate, stable, unstable, paper, margin, rel_tol=1e-7) -> ConfirmedLimit:
    found = BisectStabilityLimit(radius, stable, unstable, rel_tol=rel_tol, name=parameter)
    stable_below = unstable > stable
    factors = (1 - margin, 1 + margin) if stable_below else (1 + margin, 1 - margin)  # inside first
    return ConfirmLimit(
        found.value,
        lambda values: [simulate(make(v)) for v in values],
        factors,
        stable_below=stable_below,
        parameter=parameter,
        loop=loop,
        paper=paper,
    )


def StabilityTable(
    include_bsc: bool = False, margin: float = 0.05, out=None, *, include_arm: bool = False
) -> list[ConfirmedLimit]:
    """The rows (module docstring); ``out``: the folder for the BSC confirmation sweep."""
    rows = []
    for loop, kw in (
        ("Lange, G = z⁻¹", {}),
        ("Lange, G = 0.2z⁻¹/(1 − 0.8z⁻¹)", {"position_loop": "first_order"}),
        ("Lange, force one tick late", {"lag": 1}),
    ):

        def make(r, kw=kw):
            return PressLoopScenario(ratio=[r], duration=4.0, **kw)

        paper = AnalyticLimit(kw.get("position_loop", "delay"), 0.8, kw.get("lag", 0))
        rows.append(
            _row(
                loop,
                "Ĉ/C",
                lambda r, make=make: float(np.max(np.abs(PressLoopPoles(make(r))))),
                make,
                lambda s: SimulatePressLoop(s).metrics,
                0.5 * paper,
                1.5 * paper,
                paper,
                margin,
            )
        )

    def make3(k):
        return PressLoopScenario(
            compliance_matrix=C3.tolist(),
            C_hat_matrix=(k * C3_HAT).tolist(),
            contact_pose=[0.0] * 3,
            force_desired=[5.0, -5.0, 40.0],
            start_force=[0.0, 0.0, 10.0],
            duration=4.0,
        )

    rho = float(np.max(np.abs(np.linalg.eigvals(np.eye(3) - C3_HAT @ np.linalg.inv(C3)))))
    rows.append(
        _row(
            "Lange, three coupled axes",
            "scale k of Ĉ",
            lambda k: float(np.max(np.abs(PressLoopPoles(make3(k))))),
            make3,
            lambda s: SimulatePressLoop(s).metrics,
            1.0,
            5.0,
            f"ρ(I − ĈC⁻¹) = {rho:.3f} at k = 1",
            margin,
        )
    )

    def make_adm(M):
        return AdmittanceContactScenario(mass=M)

    rows.append(
        _row(
            "admittance in contact (D = 2e4 N·s/m, k = 1.3e5 N/m)",
            "M [kg]",
            lambda M: float(np.max(np.abs(AdmittanceContactPoles(make_adm(M))))),
            make_adm,
            SimulateAdmittanceContact,
            20.0,
            0.5,
            "h·D/2 = 4.0 (explicit damping)",
            margin,
        )
    )
    if include_bsc:
        rows.append(_bsc_row(margin, out))
    if include_arm:
        rows += _arm_rows(margin)
    return rows


def _arm_rows(margin: float) -> list[ConfirmedLimit]:
    rows = []
    for loop, s, bracket in (
        (
            "Lange, TX90L on the table (rigid joints, force law held 4 ms)",
            ArmLimitScenario("rigid", "held", "locked"),
            (2.0, 40.0),
        ),
        (
            "Lange, TX90L on the table (elastic joints, force law held 4 ms)",
            ArmLimitScenario("elastic", "held", "locked"),
            (2.0, 200.0),
        ),
    ):
        op = PressingOperatingPoint(s)

        def simulate(r, s=s, op=op):  # long enough for the linear mode to grow or decay tenfold
            v = SimulateFromOperatingPoint(s, r, op, duration=SimulationLength(s, r, op))["verdict"]
            return {"converged": v == "converging", "diverged": v == "diverging"}

        row = _row(
            loop,
            "Ĉ/C (C: the table's)",
            lambda r, s=s, op=op: float(np.max(np.abs(PressingPoles(s, r, op)))),
            lambda r: r,
            simulate,
            *bracket,
            "",
            margin,
            rel_tol=5e-3,
        )
        C = PressingCompliance(s, op)
        at_breakaway = JointsAtBreakaway(s, op)
        row.paper = (
            f"— (no closed form); against the total C = table + unseen {C['unseen'] * 1e6:.2f} µm/N: "
            f"Ĉ/C = {row.limit * C['table'] / C['total']:.4g}"
            + (
                f"; joint{'s' if len(at_breakaway) > 1 else ''} {', '.join(map(str, at_breakaway))} at breakaway, "
                "which the "
                "friction-locked linearization does not describe"
                if at_breakaway
                else ""
            )
        )
        rows.append(row)
    return rows


def _bsc_row(margin: float, out) -> ConfirmedLimit:
    s = ElectricTracking(task="triangle", controller="bsc")
    r = ConfirmIntegralGainLimit(s, "bsc", out or tempfile.mkdtemp(), factors=(1 - margin, 1 + margin))
    r.loop, r.parameter, r.paper = "BSC integral loop, PUMA joint 1 on six_axis", "K_I [1/s]", "—"
    return r


def StabilityTableMarkdown(rows: list[ConfirmedLimit]) -> list[str]:
    """The rows as a markdown table."""
    lines = [
        "| loop | gain | limit (linearized) | paper | at the inside step | at the outside step | agree |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        paper = f"{r.paper:.4g}" if isinstance(r.paper, float) else r.paper
        inside, outside = r.inside, r.outside
        lines.append(
            f"| {r.loop} | {r.parameter} | {r.limit:.6g} | {paper} | "
            f"{inside.value:.4g}: {'converges' if inside.converged else 'does not converge'} | "
            f"{outside.value:.4g}: {'diverges' if outside.diverged else 'does not diverge'} | "
            f"{'yes' if r.agree else 'NO'} |"
        )
    return lines
