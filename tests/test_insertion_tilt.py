"""What limits the tilt a tool may have in the gripper, as an argument in three insertions.

A tool tilted by θ in the gripper and held at its orientation (position control of the tilts) cannot sit flat:
it rests on its bottom rim. Tilted toward one of the seat's three pads (at 90°, 210°, 330°: the test's -θ about
x leans toward the pad on +y) its bottom centre stays (R − ρ) sin θ above the seat (R the tool's radius, ρ its rim
spheres'), so the insertion's success, "seated within seat_tolerance", ends at θ_seat = asin(tol / (R − ρ)) =
0.87° there; tilted between two pads it rests on both at R cos 60° and the limit doubles (1.74°). The envelopes'
random directions see both: ±0.84-0.98° (first failures 0.89-1.07°, all toward a pad) for every source. A deeper
clamp ends it earlier by jamming: x3 depth (30 mm, rim rings 25.75 mm apart) jams at 0.45°, and the tilt
envelope fell to ±0.43° (the sensitivity study's table); the robot's stiffness does not move it with admittance
(x0.3, x3: ±0.98°). Orientation admittance from a sensor that measures the EE moment aligns the tool on its
seat and goes past it; the paper's ±1° from the base load cells would need the same, but their reduced sensor
gives no EE moment (only the minimum-norm split, eqs. 25-27) and the eq. 20 model ignores the orientation the
admittance changes: tilt admittance through that chain failed (D = 200 N·m·s/rad) or diverged (50, 10) in this
model.
"""

import numpy as np
import pytest

from basesense.diagrams.scenarios.insertion import InsertionScenario, RunInsertion


def _theta_seat(s: InsertionScenario) -> float:
    h = s.toolholder
    return float(np.arcsin(s.seat_tolerance / (h.tool_radius - h.rim_radius)))


@pytest.mark.slow
@pytest.mark.parametrize("factor", [0.9, 1.1])
def test_a_tool_held_at_its_tilt_rests_on_its_rim_beyond_the_seat_angle(factor):
    s = InsertionScenario(sensor="none")
    s.dtheta = -factor * _theta_seat(s)
    m = RunInsertion(s).metrics
    h = s.toolholder
    rests = (h.tool_radius - h.rim_radius) * np.sin(abs(s.dtheta))  # the bottom centre over the lowest rim point
    # 0.02 mm: the rim sphere's sinking into the seat at the seating force (~µm at 1e7 N/m) and the
    # robot's own tilt under the rim's moment (1 N·m on the wrist's 1e4 N·m/rad: 0.1 mrad x 20 mm = 2 µm).
    assert m["tool_bottom_above_seat_m"] == pytest.approx(rests, abs=2e-5)
    assert m["seated"] == (factor < 1)


@pytest.mark.slow
def test_orientation_admittance_from_an_ee_sensor_aligns_the_tool_past_the_seat_angle():
    """1.5 θ_seat: with the tilts compliant (ee_ft measures the moment) and a rotational damping that lets the
    seating moment (~1 N·m) turn the tool by θ within the insertion (10 N·m·s/rad: 0.1 rad/s), it seats."""
    s = InsertionScenario(sensor="ee_ft")
    s.dtheta = -1.5 * _theta_seat(s)
    s.admittance.damping = [10.0, 10.0, 10.0] + list(s.admittance.damping[3:])
    m = RunInsertion(s).metrics
    assert m["seated"] and m["success"]
    h = s.toolholder
    assert m["tool_bottom_above_seat_m"] < 0.5 * (h.tool_radius - h.rim_radius) * np.sin(abs(s.dtheta))  # aligned
