"""Stability limits: where a sampled loop's spectral radius crosses 1, and that limit checked by simulation.

Bisection on the spectral radius of the sampled linearization (``LinearizeSampled`` at
the scenario's operating point) between a stable and an unstable value of the field:
the computed gain limits of the later scenarios (PID and BSC integral gains, admittance
gains, Lange's Ĉ/C) come from here. ``ConfirmLimit`` then simulates the loop a step inside
and a step outside the limit and returns one ``ConfirmedLimit`` (the stability table, the BSC
gain rule and the arm's pressing limit all report that type). ``BisectEnvelope`` is the
same bisection on a simulated success/failure instead of a spectral radius.

Examples:
    >>> from basesense.diagrams.analysis.stability import StabilityLimit
    >>> limit = StabilityLimit("single_joint", "kd", 1.0, 1000.0)
    >>> 200 < limit.value < 300
    True
"""

from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from basesense.diagrams.analysis.linearize import LinearizeSampled
from basesense.diagrams.analysis.registry import GetScenario, MakeConfig
from basesense.plants.validation import ConfigError


@dataclass
class StabilityLimitResult:
    """Attributes:
    value: The field's value at the boundary (midpoint of the final bracket).
    stable_side, unstable_side: The final bracket (radius < 1 at the first, > 1 at the second).
    radius_stable, radius_unstable: Spectral radii at the bracket ends.
    evaluations: Linearizations computed.
    """

    value: float
    stable_side: float
    unstable_side: float
    radius_stable: float
    radius_unstable: float
    evaluations: int


def SpectralRadius(scenario: str, key: str, value: float, *, base: str | None = None) -> float:
    """max|z| of the scenario's sampled loop with ``key = value`` (other fields from the YAML ``base``)."""
    spec = GetScenario(scenario)
    config = MakeConfig(spec, base, {key: float(value)})
    diagram, context = spec.operating_point(config, False)
    return LinearizeSampled(diagram, context, [], [], units=spec.units).stability()["spectral_radius"]


def PolesWithoutHeldStates(A) -> np.ndarray:
    """Eigenvalues of a sampled A without its held states: those whose row is an exact unit row
    (x_i⁺ = x_i whatever the rest does: flags, counters, position-controlled axes, a stuck joint's
    friction anchor, a contact's touch-down point). A is block triangular in them, so their
    eigenvalue 1 is exactly theirs and says nothing about the loop's stability; the loop's poles
    are the eigenvalues of the rest."""
    A = np.asarray(A, float)
    n = A.shape[0]
    eye = np.eye(n)
    keep = [i for i in range(n) if not np.allclose(A[i], eye[i], atol=1e-12)]
    return np.linalg.eigvals(A[np.ix_(keep, keep)])


def BisectStabilityLimit(
    radius, stable_value: float, unstable_value: float, *, rel_tol: float = 1e-4, name: str = "value"
) -> StabilityLimitResult:
    """Bisects a scalar x between a stable and an unstable value of ``radius(x)`` (a spectral radius).

    Raises:
        ConfigError: if the ends do not bracket the boundary (names ``name`` and both radii).
    """
    lo, hi = float(stable_value), float(unstable_value)
    r_lo, r_hi = radius(lo), radius(hi)
    n = 2
    if not (r_lo < 1 < r_hi):
        raise ConfigError(
            f"{name}: [{lo:g}, {hi:g}] does not bracket the stability limit (spectral radius {r_lo:.6g} and {r_hi:.6g})"
        )
    while abs(hi - lo) > rel_tol * max(abs(lo), abs(hi)):
        mid = 0.5 * (lo + hi)
        r = radius(mid)
        n += 1
        if r < 1:
            lo, r_lo = mid, r
        else:
            hi, r_hi = mid, r
    return StabilityLimitResult(0.5 * (lo + hi), lo, hi, r_lo, r_hi, n)


def StabilityLimit(
    scenario: str,
    key: str,
    stable_value: float,
    unstable_value: float,
    *,
    base: str | None = None,
    rel_tol: float = 1e-4,
) -> StabilityLimitResult:
    """Bisects ``key`` of a registered scenario between a stable and an unstable value until the bracket
    is ``rel_tol`` wide; ``base``: YAML of the other fields (``DumpConfig``).

    Raises:
        ConfigError: if the ends do not bracket the boundary (names both radii).
    """
    return BisectStabilityLimit(
        lambda x: SpectralRadius(scenario, key, x, base=base), stable_value, unstable_value, rel_tol=rel_tol, name=key
    )


@dataclass
class LimitCheck:
    """One simulation beside a limit.

    Attributes:
        value: The parameter's value simulated.
        side: "inside" (the stable side of the limit) or "outside".
        converged: The run settled (the scenario's own criterion).
        diverged: The run diverged (or grew).
        detail: What the simulation returned (JSON-ready).
    """

    value: float
    side: str
    converged: bool
    diverged: bool
    detail: dict = field(default_factory=dict)

    @property
    def as_expected(self) -> bool:
        """Converged without diverging inside; diverged outside."""
        return (self.converged and not self.diverged) if self.side == "inside" else self.diverged


@dataclass
class ConfirmedLimit:
    """A stability limit from the linearization, checked by simulation on both sides.

    Attributes:
        parameter: The parameter's name (with its unit).
        limit: The linearized limit.
        checks: The simulations, in the order of ``factors``.
        loop: What loop this is (one line).
        paper: The paper's value or a note (None: none).
    """

    parameter: str
    limit: float
    checks: list
    loop: str = ""
    paper: float | str | None = None

    @property
    def agree(self) -> bool:
        """Every inside run converged and every outside run diverged."""
        return bool(self.checks) and all(c.as_expected for c in self.checks)

    def _first(self, side: str) -> LimitCheck:
        return min((c for c in self.checks if c.side == side), key=lambda c: abs(c.value - self.limit))

    @property
    def inside(self) -> LimitCheck:
        """The inside check nearest to the limit."""
        return self._first("inside")

    @property
    def outside(self) -> LimitCheck:
        """The outside check nearest to the limit."""
        return self._first("outside")

    def as_dict(self) -> dict:
        """JSON-ready, with ``agree``."""
        return {**asdict(self), "agree": self.agree}


def ConfirmLimit(
    limit: float,
    simulate: Callable[[list], list],
    factors=(0.95, 1.05),
    *,
    stable_below: bool = True,
    parameter: str = "value",
    loop: str = "",
    paper=None,
) -> ConfirmedLimit:
    """Simulates a loop at ``factors`` x ``limit`` and returns the ``ConfirmedLimit``.

    Args:
        limit: The linearized limit.
        simulate: values -> one dict per value with bool "converged" and "diverged" (and anything else
            worth keeping); it gets every value at once, so it may run them in parallel (a sweep).
        factors: Multiples of the limit simulated (positive).
        stable_below: The loop is stable below the limit (a gain), else above it (a desired inertia).

    Examples:
        >>> r = ConfirmLimit(2.0, lambda xs: [{"converged": x < 2, "diverged": x > 2} for x in xs])
        >>> r.agree, r.inside.value, r.outside.value
        (True, 1.9, 2.1)
    """
    values = [float(f * limit) for f in factors]
    results = simulate(values)
    checks = []
    for f, v, r in zip(factors, values, results, strict=True):
        side = "inside" if (f < 1) == stable_below else "outside"
        checks.append(LimitCheck(v, side, bool(r["converged"]), bool(r["diverged"]), dict(r)))
    return ConfirmedLimit(parameter, float(limit), checks, loop, paper)


def BisectEnvelope(
    succeeds, inside: float, outside: float, *, rel_tol: float = 0.1, check_outside: bool = True
) -> tuple[float, float, int]:
    """Bisects the boundary of ``succeeds(magnitude) -> bool`` between a magnitude that succeeds and one
    that does not, until the bracket is ``rel_tol`` of the outside end wide. ``check_outside=False``: the
    outside end is already known to fail (not evaluated again).

    Returns:
        (largest magnitude found to succeed, smallest found to fail, evaluations).

    Raises:
        ConfigError: if the ends do not bracket the boundary.

    Examples:
        >>> lo, hi, n = BisectEnvelope(lambda a: a < 0.3, 0.1, 1.0, rel_tol=0.01)
        >>> lo < 0.3 <= hi, round(hi - lo, 3) <= 0.01
        (True, True)
    """
    n = 1 + int(check_outside)
    if not succeeds(inside):
        raise ConfigError(f"envelope: the inner end {inside:g} already fails; lower it")
    if check_outside and succeeds(outside):
        raise ConfigError(f"envelope: the outer end {outside:g} still succeeds; raise it")
    while outside - inside > rel_tol * outside:
        mid = 0.5 * (inside + outside)
        n += 1
        if succeeds(mid):
            inside = mid
        else:
            outside = mid
    return inside, outside, n
