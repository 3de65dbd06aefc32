"""Every loop's limit: the analysis engine against simulation on both sides."""

import numpy as np
import pytest

from basesense.diagrams.scenarios.admittance_contact_loop import AdmittanceContactPoles, AdmittanceContactScenario
from basesense.diagrams.studies.stability_table import StabilityTable, StabilityTableMarkdown


def test_admittance_contact_poles_are_the_hand_written_recurrences():
    # Semi-implicit Euler of M v' = k (x_e - x) - D v with x(k+1) = e(k): states (e, v, x), by hand.
    for M in (2.0, 4.5, 10.0):
        s = AdmittanceContactScenario(mass=M)
        h, D, k = s.period, s.damping, s.contact_stiffness
        a_v = np.array([0.0, 1 - h * D / M, -h * k / M])  # v⁺ as a function of (e, v, x)
        A = np.array([np.array([1.0, 0.0, 0.0]) + h * a_v, a_v, [1.0, 0.0, 0.0]])
        expected = np.sort(np.abs(np.linalg.eigvals(A)))
        got = np.sort(np.abs(AdmittanceContactPoles(s)))[-3:]
        np.testing.assert_allclose(got, expected, atol=1e-9)


def test_every_limit_agrees_with_simulation_five_percent_either_side():
    rows = StabilityTable(include_bsc=False)
    assert len(rows) == 5 and all(r.agree for r in rows), StabilityTableMarkdown(rows)
    for r in rows[:3]:  # the paper's three closed forms
        assert r.limit == pytest.approx(r.paper, rel=1e-6)
    # The admittance's limit is the explicit damping bound h·D/2, nudged by the contact.
    assert rows[4].limit == pytest.approx(4e-4 * 2e4 / 2, rel=0.01)
