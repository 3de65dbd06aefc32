"""The value of one config field at which a scenario's sampled loop loses stability.

Bisection on the spectral radius of the sampled linearization (``LinearizeSampled`` at
the scenario's operating point) between a stable and an unstable value of the field:
the computed gain limits of the later scenarios (PID and BSC integral gains, admittance
gains, Lange's Ĉ/C) come from here, and a sweep straddling the result confirms it.

Example:
    >>> from basesense.diagrams.analysis.stability import StabilityLimit
    >>> limit = StabilityLimit("single_joint", "kd", 1.0, 1000.0)
    >>> 200 < limit.value < 300
    True
"""

from dataclasses import dataclass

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


def SpectralRadius(scenario: str, key: str, value: float, base: list[str] | None = None) -> float:
    """max|z| of the scenario's sampled loop with ``key = value`` (other fields from ``base``)."""
    spec = GetScenario(scenario)
    config = MakeConfig(spec, base or [], {key: float(value)})
    diagram, context = spec.operating_point(config, False)
    return LinearizeSampled(diagram, context, [], [], spec.units).stability()["spectral_radius"]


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


def BisectStabilityLimit(radius, stable_value: float, unstable_value: float, rel_tol: float = 1e-4,
                         name: str = "value") -> StabilityLimitResult:  # fmt: skip
    """Bisects a scalar x between a stable and an unstable value of ``radius(x)`` (a spectral radius).

    Raises:
        ConfigError: if the ends do not bracket the boundary (names ``name`` and both radii).
    """
    lo, hi = float(stable_value), float(unstable_value)
    r_lo, r_hi = radius(lo), radius(hi)
    n = 2
    if not (r_lo < 1 < r_hi):
        raise ConfigError(f"{name}: [{lo:g}, {hi:g}] does not bracket the stability limit "
                          f"(spectral radius {r_lo:.6g} and {r_hi:.6g})")  # fmt: skip
    while abs(hi - lo) > rel_tol * max(abs(lo), abs(hi)):
        mid = 0.5 * (lo + hi)
        r = radius(mid)
        n += 1
        if r < 1:
            lo, r_lo = mid, r
        else:
            hi, r_hi = mid, r
    return StabilityLimitResult(0.5 * (lo + hi), lo, hi, r_lo, r_hi, n)


def StabilityLimit(scenario: str, key: str, stable_value: float, unstable_value: float,
                   base: list[str] | None = None, rel_tol: float = 1e-4) -> StabilityLimitResult:  # fmt: skip
    """Bisects ``key`` of a registered scenario between a stable and an unstable value until the bracket
    is ``rel_tol`` wide.

    Raises:
        ConfigError: if the ends do not bracket the boundary (names both radii).
    """
    return BisectStabilityLimit(lambda x: SpectralRadius(scenario, key, x, base), stable_value, unstable_value,
                                rel_tol, key)  # fmt: skip
