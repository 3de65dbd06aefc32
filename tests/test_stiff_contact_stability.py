"""The arm's pressing loop linearized (issue 8, items 4-5): Ĉ/C's limit with the real position loop,
the analysis engine's verdict against simulation from the equilibrium 5 % either side."""

import numpy as np
import pytest

from basesense.diagrams.scenarios.stiff_contact import StiffContactScenario
from basesense.diagrams.studies.stiff_contact_stability import (
    CompareWithSimulation,
    PressingOperatingPoint,
    PressingPoles,
    PressingStabilityLimit,
)


@pytest.mark.slow
def test_the_linearized_limit_of_the_arm_is_confirmed_by_simulation_either_side():
    s = StiffContactScenario()
    op = PressingOperatingPoint(s)
    assert op["force_N"] == pytest.approx(s.force_desired, rel=0.02)
    limit = PressingStabilityLimit(s, 12.0, 40.0, rel_tol=1e-2, op=op)
    # The paper's ideal loop would allow 2C, its first-order loop 10C; the real loop sits elsewhere.
    assert 12.0 < limit.value < 40.0 and limit.radius_stable < 1 < limit.radius_unstable
    check = CompareWithSimulation(s, limit.value, op)
    assert check.inside.detail["verdict"] == "converging" and check.outside.detail["verdict"] == "diverging", check
    assert check.agree
    # The unstable pair is an oscillation (not a drift): complex, between 50 and 125 Hz at the 4 ms force rate.
    p = PressingPoles(s, 1.05 * limit.value, op)
    top = p[np.argmax(np.abs(p))]
    assert abs(top) > 1 and 50 < abs(np.angle(top)) / (2 * np.pi * s.force_period) <= 125

